#include "rigid/contact_limits.hpp"

#include <algorithm>
#include <cmath>

namespace splatsim::rigid {

void find_limits(const ArticulationModel& m, const double* qpos, const double* qvel, double dt, double margin,
                 std::vector<JointLimit>& out) {
  out.clear();
  for (int i = 0; i < m.nlinks(); ++i) {
    const Link& L = m.links[i];
    if (!L.limited) continue;
    auto add = [&](JointLimit r) {
      double rate = 0;
      for (int k = 0; k < r.ndof; ++k) rate += r.J[k] * qvel[r.dof + k];
      if (std::min(r.gap, r.gap + dt * rate) < margin) out.push_back(r);
    };
    if (L.type == JointType::Hinge || L.type == JointType::Slide) {
      const double q = qpos[L.qadr];
      JointLimit r;
      r.link = i;
      r.dof = L.dadr;
      r.J[0] = 1;
      r.gap = q - L.range[0];
      add(r);
      r.J[0] = -1;
      r.gap = L.range[1] - q;
      r.side = 1;
      add(r);
    } else if (L.type == JointType::Ball && L.range[1] > 0) {
      const double* q = qpos + L.qadr;
      const double s = q[0] < 0 ? -1.0 : 1.0;  // the shorter rotation
      const double v[3] = {s * q[1], s * q[2], s * q[3]};
      const double sn = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
      if (sn < 1e-12) continue;  // identity: far from any bound > 0
      JointLimit r;
      r.link = i;
      r.dof = L.dadr;
      r.ndof = 3;
      r.side = 1;
      for (int k = 0; k < 3; ++k) r.J[k] = -v[k] / sn;
      r.gap = L.range[1] - 2 * std::atan2(sn, s * q[0]);
      add(r);
    }
  }
}

}  // namespace splatsim::rigid
