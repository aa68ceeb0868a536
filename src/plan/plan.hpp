#pragma once
// The Plan: computed from the Scene before anything is allocated. It says which solvers have
// objects, which couplers join them, and which effects each solver's materials use.
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "couplers/registry.hpp"
#include "scene/scene.hpp"
#include "solvers/registry.hpp"

namespace splatsim {

struct SolverPlan {
  std::string solver;
  std::vector<int> objects;          // indices into Scene::objects
  std::vector<std::string> effects;  // what the materials need, nothing else is built
};

// A coupler that exists in this build and will run: its two solvers are both planned.
struct CouplerPlan {
  std::string first, second;  // solver names, in the registry's order
  std::string mechanism;      // e.g. sdf_impulse
  CouplingSlot slot = CouplingSlot::AfterPredict;
  int order = 0;
  const CouplerInfo* info = nullptr;
};

// Two planned solvers that no coupler of this build joins: their objects will not interact.
struct UncoupledPair {
  std::string first, second;
  std::vector<int> first_objects, second_objects;
  std::string warning;  // names the objects and says they will not interact
};

struct Plan {
  std::vector<SolverPlan> solvers;    // in the solver registry's order
  std::vector<CouplerPlan> couplers;  // in (slot, order) order: the order they run in
  std::vector<UncoupledPair> uncoupled;
  std::vector<std::string> warnings;  // printed by `plan` and `run`
  const SolverPlan* find(const std::string& solver) const;
};

// Throws SceneError (at the object's `solver` key) for a solver this build does not have.
// Solvers come in registry order and each solver's objects in name order, so the order of
// objects in the scene file never changes what runs.
Plan make_plan(const Scene& scene, const SolverRegistry& registry,
               const CouplerRegistry& couplers = CouplerRegistry::builtin());
// With assets, also how many splat Gaussians each object took and how many stay static.
std::string plan_text(const Scene& scene, const Plan& plan, const Assets* assets = nullptr);
nlohmann::json plan_json(const Scene& scene, const Plan& plan, const Assets* assets = nullptr);

}  // namespace splatsim
