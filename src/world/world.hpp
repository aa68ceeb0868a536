#pragma once
// The World owns the solvers and couplers the Plan names (and only those) and steps them:
// substeps with dt = min(user cap, every solver's and coupler's limit, time left in the frame);
// each substep runs the stages of solvers/solver.hpp with the couplers in their slots, then
// the guards. The World's clock is the only one.
#include <cstdint>
#include <functional>
#include <string>
#include <memory>
#include <vector>

#include "plan/memory.hpp"
#include "plan/plan.hpp"
#include "solvers/registry.hpp"

namespace splatsim {

class World {
 public:
  // Refuses (ResourceError, exit 4) a plan whose estimated device memory (plan/memory.hpp) exceeds
  // the free memory, before any solver allocates.
  World(const Scene& scene, const Assets& assets, const Plan& plan,
        const SolverRegistry& registry = SolverRegistry::builtin());

  // Substeps until time() == t_end; throws NumericalError on a non-finite state or when the
  // time step falls below min_dt() (the run would never finish). tick, when given, is called
  // every 1024 substeps (progress lines for frames that take many substeps).
  void advance_to(double t_end, const std::function<void()>& tick = {});
  // One substep of at most dt_limit; returns the dt taken.
  double substep(double dt_limit);
  double next_dt() const;  // min(max_dt, stability limits)
  // The smallest time step a run accepts: 1e-8 of the frame interval (more than 1e8 substeps
  // per frame is a run that cannot finish; a stiffness, density or speed is absurd).
  double min_dt() const { return 1e-8 / sim_.fps; }
  // Who sets next_dt(): "simulation.max_dt", a solver's or a coupler's name (for messages).
  std::string dt_limiter() const;

  double time() const { return time_; }
  std::int64_t steps() const { return steps_; }
  double last_dt() const { return last_dt_; }
  std::size_t particle_count() const;
  const std::vector<std::unique_ptr<Solver>>& solvers() const { return solvers_; }
  Solver* find(const std::string& name) const;
  struct PlannedCoupler {
    CouplerPlan plan;
    std::unique_ptr<Coupler> coupler;
  };
  const std::vector<PlannedCoupler>& couplers() const { return couplers_; }
  // Wall time spent in each solver (its stages and stable_dt) and coupler since the start, s,
  // in the order of solvers() and couplers(); each call is fenced, so kernels count where they run.
  const std::vector<double>& solver_seconds() const { return solver_seconds_; }
  const std::vector<double>& coupler_seconds() const { return coupler_seconds_; }
  // What the solvers were estimated to allocate before they did (summary.json beside device_bytes).
  const PlanMemory& memory_estimate() const { return memory_; }

  // The clock, every solver's and coupler's state (world/checkpoint.hpp): saves or loads. Throws
  // CheckpointError when a planned solver cannot be checkpointed.
  void checkpoint(Checkpoint& c);
  StateFrame state(int frame) const;
  GaussianCloud gaussians() const;  // every moving Gaussian the solvers export
  EnergyBudget energy() const;

 private:
  Simulation sim_;
  GaussianCloud layout_;  // empty cloud with the export's SH degree, normals and extra properties
  std::vector<std::unique_ptr<Solver>> solvers_;
  std::vector<PlannedCoupler> couplers_;  // in (slot, order) order
  PlanMemory memory_;
  void couple(CouplingSlot slot, const StepContext& ctx);
  double dt_and_limiter(std::string* who) const;  // next_dt(), and who sets it when who != null
  mutable std::vector<double> solver_seconds_, coupler_seconds_;  // s (stable_dt is const)
  double time_ = 0;
  double last_dt_ = 0;
  std::int64_t steps_ = 0;
};

}  // namespace splatsim
