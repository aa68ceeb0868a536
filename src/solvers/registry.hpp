#pragma once
// Solvers are registered by name; the Plan looks them up and the World constructs only those
// the scene uses, so a solver with no object is never built and allocates nothing.
#include <cstddef>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "assets/assets.hpp"
#include "scene/keys.hpp"
#include "scene/not_built.hpp"
#include "scene/scene.hpp"
#include "solvers/solver.hpp"

namespace splatsim {

// Memory a solver's `create` would allocate on the device, estimated from the scene and its assets
// alone (no sampling, no allocation) so that a plan beyond the free memory is refused before
// anything is built (src/plan/memory.hpp). `detail` says what it is made of, e.g.
// "grid 1005^3 nodes x 3 copies 97 GB, ~5600 particles 2.1 MB".
struct MemoryEstimate {
  std::size_t bytes = 0;
  std::string detail;
};

struct SolverInfo {
  std::string name;
  std::string description;
  // Effects (kernels, memory) the given objects need, e.g. "material:fixed_corotated".
  std::function<std::vector<std::string>(const Scene&, const std::vector<int>& objects)> effects;
  std::function<std::unique_ptr<Solver>(const Scene&, const Assets&, const std::vector<int>& objects)> create;
  // Everything `create` checks, without allocating a simulation (`splatsim plan` calls it): loads
  // and prepares the objects' inputs, throws the same InputError / SceneError, returns the
  // warnings the solver would print. Empty: nothing beyond the scene and its assets to check.
  std::function<std::vector<std::string>(const Scene&, const Assets&, const std::vector<int>& objects)> validate;
  // Device memory `create` would allocate for these objects (what device_bytes() then reports,
  // within tens of percent). Empty: not estimated (counted as 0).
  std::function<MemoryEstimate(const Scene&, const Assets&, const std::vector<int>& objects)> memory;
  // Registers the solver's scene keys (its table, object and material keys; scene/keys.hpp).
  std::function<void(KeyRegistry&)> scene_keys;
};

class SolverRegistry {
 public:
  static const SolverRegistry& builtin();  // every solver compiled into this build
  void add(SolverInfo info);
  const SolverInfo* find(const std::string& name) const;
  std::vector<std::string> names() const;
  // Solvers this build left out (CMake SPLATSIM_WITH_<NAME>=OFF): make_plan names the option.
  void add_not_built(NotBuiltSolver s) { not_built_.push_back(std::move(s)); }
  const NotBuiltSolver* not_built(const std::string& name) const { return find_not_built(not_built_, name); }
  const std::vector<NotBuiltSolver>& not_built() const { return not_built_; }

 private:
  std::vector<SolverInfo> solvers_;
  std::vector<NotBuiltSolver> not_built_;
};

// Defined next to each solver driver; called once by SolverRegistry::builtin().
void register_mpm_solver(SolverRegistry& registry);
void register_rigid_solver(SolverRegistry& registry);
void register_sph_solver(SolverRegistry& registry);
void register_xpbd_solver(SolverRegistry& registry);

}  // namespace splatsim
