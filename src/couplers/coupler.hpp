#pragma once
// A coupler joins two solvers through their faces (solvers/faces.hpp) in one stage slot of the
// substep. Couplers are registered like solvers (couplers/registry.hpp); the Plan builds only
// those whose two solvers are both present.
#include <string>

#include <nlohmann/json.hpp>

#include "world/checkpoint.hpp"
#include "solvers/step_context.hpp"

namespace splatsim {

// Where in the substep a coupler runs (see solvers/solver.hpp for the stage order).
enum class CouplingSlot : int { AfterPredict = 0, AfterProject = 1 };
const char* slot_name(CouplingSlot slot);

class Coupler {
 public:
  virtual ~Coupler() = default;
  virtual void couple(const StepContext& ctx) = 0;
  // Largest substep the coupling is accurate with (e.g. a body's surface must not cross more
  // than a cell per substep), s; infinity when it sets no limit.
  virtual double stable_dt(double cfl) const = 0;
  // Totals since the start, for summary.json (e.g. nodes touched, impulse exchanged).
  virtual nlohmann::json counters() const = 0;
  // State a resumed run needs (world/checkpoint.hpp; the same call saves and loads): its counters,
  // and anything the next substep reads. A coupler that keeps nothing between substeps but its
  // counters may leave it out (its counters then restart at a resume).
  virtual void checkpoint(Checkpoint&) {}
};

}  // namespace splatsim
