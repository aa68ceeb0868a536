// What a resumed SPH run reads: the particles in their current (sorted) order with the map back
// to construction order, the pressure solves' warm starts, this substep's densities and factors
// (exported with the frame), the velocity bound of the next time step, and the solve counters.
// Neighbour lists, boundary fractions and the moving boundaries' distance maps are rebuilt.
#include "solvers/sph/sph_solver.hpp"

namespace splatsim {

void SphSolver::checkpoint(Checkpoint& c) {
  c.view("x", p_.x);
  c.view("v", p_.v);
  c.view("mass", p_.mass);
  c.view("rho0", p_.rho0);
  c.view("object", p_.object);
  c.view("original", p_.original);
  c.view("rho", p_.rho);
  c.view("alpha", p_.alpha);
  c.view("pi", p_.pi);
  c.view("pi_v", p_.pi_v);
  c.value("max_v2", max_v2_);
  c.value("max_density_ratio", max_density_ratio_);
  c.value("counters", counters_);
}

}  // namespace splatsim
