// What a resumed rigid run reads: joint positions and velocities, pending external wrenches,
// the guard's last checked positions, and the contact solver's warm start. Link poses follow
// from the positions; PD targets and keyframe phases from the World's clock.
#include "solvers/rigid/rigid_solver.hpp"

namespace splatsim {

void RigidSolver::checkpoint(Checkpoint& c) {
  c.vector("qpos", qpos_);
  c.vector("qvel", qvel_);
  c.vector("fext", fext_);
  c.vector("q_checked", q_checked_);
  c.value("failed", failed_);
  stepper_->checkpoint(c);
  if (c.loading()) update_poses();
}

}  // namespace splatsim
