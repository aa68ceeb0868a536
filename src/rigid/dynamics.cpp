#include "rigid/dynamics.hpp"

#include <string>

#include "common/errors.hpp"

namespace splatsim::rigid {

namespace {
void check_size(const char* what, std::size_t got, int want) {
  if (static_cast<int>(got) != want)
    throw InputError(std::string("rigid dynamics: ") + what + " has " + std::to_string(got) + " entries, model needs " +
                     std::to_string(want));
}
}  // namespace

std::vector<LinkState> forward_kinematics(const ArticulationModel& m, const std::vector<double>& qpos) {
  check_size("qpos", qpos.size(), m.nq);
  std::vector<LinkState> st(m.links.size());
  forward_kinematics(m.links.data(), m.nlinks(), qpos.data(), st.data());
  return st;
}

void body_pose(const ArticulationModel& m, const std::vector<LinkState>& st, int body, V3& pos, double quat[4]) {
  const int l = (body >= 0 && body < static_cast<int>(m.body_link.size())) ? m.body_link[body] : -1;
  if (l < 0) {
    pos = V3{{0, 0, 0}};
    quat[0] = 1; quat[1] = quat[2] = quat[3] = 0;
    return;
  }
  pos = st[l].pw;
  mat_to_quat(st[l].Rw, quat);
}

V3 body_com(const ArticulationModel& m, const std::vector<LinkState>& st, int body) {
  const int l = (body >= 0 && body < static_cast<int>(m.body_link.size())) ? m.body_link[body] : -1;
  if (l < 0) return V3{{0, 0, 0}};
  return st[l].pw + st[l].Rw * m.links[l].com;
}

std::vector<double> inverse_dynamics(const ArticulationModel& m, const std::vector<double>& qpos,
                                     const std::vector<double>& qvel, const std::vector<double>& qacc) {
  check_size("qvel", qvel.size(), m.nv);
  if (!qacc.empty()) check_size("qacc", qacc.size(), m.nv);
  std::vector<LinkState> st = forward_kinematics(m, qpos);
  std::vector<double> work(3 * 6 * m.links.size());
  std::vector<double> tau(m.nv, 0.0);
  rnea(m.links.data(), m.nlinks(), st.data(), qvel.data(), qacc.empty() ? nullptr : qacc.data(), m.gravity, nullptr,
       reinterpret_cast<double(*)[6]>(work.data()), tau.data());
  return tau;
}

std::vector<double> bias_forces(const ArticulationModel& m, const std::vector<double>& qpos,
                                const std::vector<double>& qvel) {
  return inverse_dynamics(m, qpos, qvel, {});
}

std::vector<double> mass_matrix(const ArticulationModel& m, const std::vector<double>& qpos) {
  std::vector<LinkState> st = forward_kinematics(m, qpos);
  std::vector<double> Ic(36 * m.links.size());
  std::vector<double> M(static_cast<std::size_t>(m.nv) * m.nv);
  crba(m.links.data(), m.nlinks(), st.data(), m.nv, Ic.data(), M.data());
  return M;
}

}  // namespace splatsim::rigid
