#pragma once
// The interface every solver driver implements (MPM now; SPH, XPBD, rigid bodies later).
// A substep is split in two stages so couplers can act between them on shared quantities
// (e.g. MPM grid velocities); the World calls the stages of all solvers in order.
#include <cstddef>
#include <string>
#include <vector>

#include "io/gaussian_cloud.hpp"
#include "io/state_frame.hpp"

namespace splatsim {

struct EnergyBudget {
  double kinetic = 0;    // J
  double potential = 0;  // J, gravitational, relative to the origin: -sum m g.x
  double elastic = 0;    // J, stored strain energy
  double total() const { return kinetic + potential + elastic; }
};

class Solver {
 public:
  virtual ~Solver() = default;
  virtual std::string name() const = 0;
  virtual std::size_t particle_count() const = 0;
  virtual std::size_t device_bytes() const = 0;  // memory this solver allocated on the device
  // Largest stable substep for the current state, s (CFL and material limits, times cfl).
  virtual double stable_dt(double cfl) const = 0;
  virtual void advance_pre_coupling(double dt) = 0;
  virtual void advance_post_coupling(double dt) = 0;
  // Throws NumericalError naming object, particle, time t (s) and the last dt if the state is not finite.
  virtual void check(double t, double dt) const = 0;
  virtual void append_state(StateFrame& frame) const = 0;
  virtual void append_gaussians(GaussianCloud& cloud) const = 0;
  virtual EnergyBudget energy() const = 0;
  // Things the user should know (printed as warnings before the run), e.g. skipped file elements.
  virtual std::vector<std::string> warnings() const { return {}; }
};

}  // namespace splatsim
