// What a resumed rigid run reads: joint positions and velocities, pending external wrenches,
// the guard's last checked positions, and the contact solver's warm start. Link poses follow
// from the positions; PD targets and keyframe phases from the World's clock. The body face is
// saved as the last predict left it (couplers' time-step limits read it).
#include "solvers/rigid/rigid_solver.hpp"

#include <string>

#include "solvers/faces.hpp"

namespace splatsim {

void RigidSolver::checkpoint(Checkpoint& c) {
  c.vector("qpos", qpos_);
  c.vector("qvel", qvel_);
  c.vector("fext", fext_);
  c.vector("q_checked", q_checked_);
  c.value("failed", failed_);
  stepper_->checkpoint(c);
  if (c.loading()) update_poses();
  // The body face as the last predict left it: couplers' stable_dt reads it before the next one.
  c.view("face_links", face_.links);
  for (std::size_t k = 0; k < face_.shapes.size(); ++k) {
    BodyShape& s = face_.shapes[k];
    const std::string key = "face_shape." + std::to_string(k);
    c.value(key + ".lo", s.lo);
    c.value(key + ".hi", s.hi);
    c.value(key + ".placement", s.sdf.shape);
  }
}

}  // namespace splatsim
