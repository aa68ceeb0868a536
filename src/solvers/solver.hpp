#pragma once
// The interface every solver driver implements. A substep runs the same stages for every
// solver, with coupler slots between them (src/world/world.cpp, docs/architecture.md):
//
//   predict   (every solver)   e.g. MPM P2G + grid forces; rigid PD targets + body face
//   couple    CouplingSlot::AfterPredict
//   project   (every solver)   e.g. XPBD constraints, DFSPH pressure solves
//   couple    CouplingSlot::AfterProject
//   finish    (every solver)   e.g. MPM G2P; rigid step with the couplers' wrenches
//   check     (every solver)   guards at the end of the substep
//
// A solver implements the stages it needs (the others do nothing) and exposes to couplers the
// faces it has (grid, particles, bodies: solvers/faces.hpp); a coupler never casts a solver.
// Host-side interface: virtual calls happen once per stage, never inside kernels.
#include <cstddef>
#include <string>
#include <utility>
#include <vector>

#include "world/checkpoint.hpp"
#include "io/gaussian_cloud.hpp"
#include "io/state_frame.hpp"
#include "solvers/step_context.hpp"

namespace splatsim {

struct GridFace;
struct ParticleFace;
class BodyFace;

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

  // ---- the stages of one substep (ctx.t is the substep's start)
  virtual void predict(const StepContext&) {}
  virtual void project(const StepContext&) {}
  virtual void finish(const StepContext&) {}
  // At the end of the substep (time ctx.t_end()): throws NumericalError naming object,
  // particle or joint, the time and ctx.dt if the state is not finite or not physical.
  virtual void check(const StepContext& ctx) const = 0;

  // ---- faces for couplers (null: this solver has none of that kind)
  virtual GridFace* grid_face() { return nullptr; }
  virtual ParticleFace* particle_face() { return nullptr; }
  virtual BodyFace* body_face() { return nullptr; }

  virtual void append_state(StateFrame& frame) const = 0;
  virtual void append_gaussians(GaussianCloud& cloud) const = 0;
  virtual EnergyBudget energy() const = 0;
  // Lists every piece of state the next substep reads (world/checkpoint.hpp): the same call saves
  // and loads, and a resumed run continues bit for bit. A solver without it cannot be
  // checkpointed (the default throws CheckpointError naming it; runs then write no checkpoints).
  virtual void checkpoint(Checkpoint&) {
    throw CheckpointError("the " + name() + " solver cannot be checkpointed yet");
  }
  // Files the solver's objects were built from besides the scene's splat and shape files (e.g.
  // robot files): a resume checks that none changed.
  virtual std::vector<std::string> asset_files() const { return {}; }
  // Things the user should know, e.g. skipped file elements (printed as warnings before the run);
  // entries added during the run (e.g. MPM's inverted particles) are printed after their frame.
  virtual std::vector<std::string> warnings() const { return {}; }
  // What the run summary reports for this solver (name, value), e.g. solver iterations.
  virtual std::vector<std::pair<std::string, double>> counters() const { return {}; }
};

}  // namespace splatsim
