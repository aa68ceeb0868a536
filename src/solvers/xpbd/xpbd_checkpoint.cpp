// What a resumed XPBD run reads: positions, the last substep's start positions, velocities and
// inverse masses of every particle, the velocity bound of the next time step and the last XPBD
// substep (the constraint forces' scale). Multipliers, snapshots and neighbour lists are per
// substep and rebuilt.
#include "solvers/xpbd/xpbd_solver.hpp"

namespace splatsim {

void XpbdSolver::checkpoint(Checkpoint& c) {
  c.view("x", particles_.x);
  c.view("x_prev", particles_.x_prev);
  c.view("v", particles_.v);
  c.view("w", particles_.w);
  c.view("pbf_rho", pbf_rho_);  // the fluid densities a frame exports
  c.value("max_v2", max_v2_);
  c.value("last_h", last_h_);
}

}  // namespace splatsim
