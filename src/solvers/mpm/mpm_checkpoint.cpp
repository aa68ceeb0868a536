// What a resumed MPM run reads: the particles (every kinematic and plastic field, in their
// current sorted order with the map back to construction order), the driven Gaussians' tracers,
// the motion bound of the next time step (last |v|^2, |dv|^2, dt) and the degenerate-particle
// counters. The grid is rebuilt every substep.
#include "solvers/mpm/mpm_solver.hpp"

namespace splatsim {

void MpmSolver::checkpoint(Checkpoint& c) {
  c.view("x", particles_.x);
  c.view("v", particles_.v);
  c.view("F", particles_.F);
  c.view("J", particles_.J);
  c.view("C", particles_.C);
  c.view("mass", particles_.mass);
  c.view("vol0", particles_.vol0);
  c.view("plastic", particles_.plastic);
  c.view("object", particles_.object);
  c.view("original_index", original_);  // allocated at the first re-sort
  c.vector("ghost", ghost_);
  c.vector("colour_source", colour_source_);
  c.view("tracer_x", tracers_.x);
  c.view("tracer_F", tracers_.F);
  c.value("max_v2", max_v2_);
  c.value("max_dv2", max_dv2_);
  c.value("last_dt", last_dt_);
  c.vector("degenerate", degenerate_);
}

}  // namespace splatsim
