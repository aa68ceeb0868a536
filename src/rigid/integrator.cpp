#include "rigid/integrator.hpp"

#include <string>

#include "common/errors.hpp"

namespace splatsim::rigid {

namespace {
void check_size(const char* what, std::size_t got, std::size_t want) {
  if (got != want)
    throw InputError(std::string("rigid integrator: ") + what + " has " + std::to_string(got) +
                     " entries, model needs " + std::to_string(want));
}
}  // namespace

ArticulationIntegrator::ArticulationIntegrator(const ArticulationModel& m, Integrator integ)
    : integrator(integ), dt(m.timestep), model_(m) {
  const std::size_t n = m.links.size(), nv = m.nv, nq = m.nq;
  tau.assign(nv, 0.0);
  fext.assign(6 * n, 0.0);
  springref.assign(nv, 0.0);
  pd.assign(nv, PdController{});
  dof_parent_.assign(nv, -1);
  dof_parents(model_.links.data(), model_.nlinks(), dof_parent_.data());
  st_.resize(n);
  buf_.assign(step_work_doubles(static_cast<int>(n), static_cast<int>(nq), static_cast<int>(nv)), 0.0);
}

StepConfig ArticulationIntegrator::config() {
  check_size("tau", tau.size(), model_.nv);
  check_size("fext", fext.size(), 6 * model_.links.size());
  check_size("springref", springref.size(), model_.nv);
  check_size("pd", pd.size(), model_.nv);
  StepConfig c;
  c.links = model_.links.data();
  c.n = model_.nlinks();
  c.nq = model_.nq;
  c.nv = model_.nv;
  c.gravity = model_.gravity;
  c.dt = dt;
  c.integrator = integrator;
  c.euler_implicit_damping = euler_implicit_damping;
  c.dense = dense;
  c.dof_parent = dof_parent_.data();
  c.tau = tau.data();
  c.fext = fext.data();
  c.pd = pd.data();
  c.springref = springref.data();
  return c;
}

StepWork ArticulationIntegrator::work() {
  return carve_step_work(st_.data(), buf_.data(), model_.nlinks(), model_.nq, model_.nv);
}

bool ArticulationIntegrator::step(std::vector<double>& qpos, std::vector<double>& qvel) {
  check_size("qpos", qpos.size(), model_.nq);
  check_size("qvel", qvel.size(), model_.nv);
  return rigid::step(config(), qpos.data(), qvel.data(), work());
}

std::vector<double> ArticulationIntegrator::forward(const std::vector<double>& qpos, const std::vector<double>& qvel) {
  check_size("qpos", qpos.size(), model_.nq);
  check_size("qvel", qvel.size(), model_.nv);
  std::vector<double> a(model_.nv, 0.0);
  if (!forward_dynamics(config(), qpos.data(), qvel.data(), work(), a.data()))
    throw InputError("rigid integrator: mass matrix is not positive definite");
  return a;
}

double kinetic_energy(const ArticulationModel& m, const std::vector<double>& qpos, const std::vector<double>& qvel) {
  const std::vector<double> M = mass_matrix(m, qpos);
  if (qvel.size() != static_cast<std::size_t>(m.nv)) throw InputError("kinetic_energy: qvel size");
  double e = 0;
  for (int i = 0; i < m.nv; ++i)
    for (int j = 0; j < m.nv; ++j) e += qvel[i] * M[i * m.nv + j] * qvel[j];
  return 0.5 * e;
}

double potential_energy(const ArticulationModel& m, const std::vector<double>& qpos) {
  const std::vector<LinkState> st = forward_kinematics(m, qpos);
  double e = 0;
  for (int i = 0; i < m.nlinks(); ++i) {
    const Link& L = m.links[i];
    const V3 c = st[i].pw + st[i].Rw * L.com;
    e -= L.mass * (m.gravity[0] * c[0] + m.gravity[1] * c[1] + m.gravity[2] * c[2]);
    if (L.type == JointType::Hinge || L.type == JointType::Slide) e += 0.5 * L.stiffness * qpos[L.qadr] * qpos[L.qadr];
  }
  return e;
}

}  // namespace splatsim::rigid
