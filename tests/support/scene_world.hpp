#pragma once
// A scene parsed from TOML text, planned, its assets loaded and its World built: the set-up of
// every engine-level test. Tests add typed accessors for the solvers they look into.
#include <memory>
#include <string>

#include "plan/plan.hpp"
#include "scene/scene.hpp"
#include "world/world.hpp"

namespace splatsim::test {

struct SceneWorld {
  Scene scene;
  Plan plan;
  Assets assets;
  std::unique_ptr<World> world;
  explicit SceneWorld(const std::string& text, const std::string& path = "test.toml") {
    scene = parse_scene(text, path);
    plan = make_plan(scene, SolverRegistry::builtin());
    assets = load_assets(scene);
    world = std::make_unique<World>(scene, assets, plan);
  }
  // The planned solver `name` as its driver type (the test knows which it is).
  template <class S>
  S& solver(const std::string& name) const {
    return *dynamic_cast<S*>(world->find(name));
  }
};

}  // namespace splatsim::test
