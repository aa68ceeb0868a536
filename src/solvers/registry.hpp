#pragma once
// Solvers are registered by name; the Plan looks them up and the World constructs only those
// the scene uses, so a solver with no object is never built and allocates nothing.
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "assets/assets.hpp"
#include "scene/scene.hpp"
#include "solvers/solver.hpp"

namespace splatsim {

struct SolverInfo {
  std::string name;
  std::string description;
  // Effects (kernels, memory) the given objects need, e.g. "elasticity:fixed_corotated".
  std::function<std::vector<std::string>(const Scene&, const std::vector<int>& objects)> effects;
  std::function<std::unique_ptr<Solver>(const Scene&, const Assets&, const std::vector<int>& objects)> create;
};

class SolverRegistry {
 public:
  static const SolverRegistry& builtin();  // every solver compiled into this build
  void add(SolverInfo info);
  const SolverInfo* find(const std::string& name) const;
  std::vector<std::string> names() const;

 private:
  std::vector<SolverInfo> solvers_;
};

// Defined next to each solver driver; called once by SolverRegistry::builtin().
void register_mpm_solver(SolverRegistry& registry);
void register_rigid_solver(SolverRegistry& registry);

}  // namespace splatsim
