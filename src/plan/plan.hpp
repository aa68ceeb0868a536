#pragma once
// The Plan: computed from the Scene before anything is allocated. It says which solvers have
// objects, which couplers join them, and which effects each solver's materials use.
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "scene/scene.hpp"
#include "solvers/registry.hpp"

namespace splatsim {

struct SolverPlan {
  std::string solver;
  std::vector<int> objects;          // indices into Scene::objects
  std::vector<std::string> effects;  // what the materials need, nothing else is built
};

struct CouplerPlan {
  std::string first, second;  // solver names
  std::string mechanism;      // sdf_impulse | position_projection | grid_momentum_exchange
};

struct Plan {
  std::vector<SolverPlan> solvers;
  std::vector<CouplerPlan> couplers;
  const SolverPlan* find(const std::string& solver) const;
};

// Throws SceneError (at the object's `solver` key) for a solver this build does not have.
Plan make_plan(const Scene& scene, const SolverRegistry& registry);
// With assets, also how many splat Gaussians each object took and how many stay static.
std::string plan_text(const Scene& scene, const Plan& plan, const Assets* assets = nullptr);
nlohmann::json plan_json(const Scene& scene, const Plan& plan, const Assets* assets = nullptr);

}  // namespace splatsim
