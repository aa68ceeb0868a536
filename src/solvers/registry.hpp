#pragma once
// Solvers are registered by name; the Plan looks them up and the World constructs only those
// the scene uses, so a solver with no object is never built and allocates nothing.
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
