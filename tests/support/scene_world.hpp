#pragma once
// A scene parsed from TOML text, planned, its assets loaded and its World built: the set-up of
// every engine-level test. Tests add typed accessors for the solvers they look into.
#include <cmath>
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

// Sets particle i's y coordinate to NaN on the device (a guard test's bad particle). A free
// function: nvcc rejects extended lambdas inside a gtest body.
template <class View>
void poison_y(const View& x, int i) {
  const double nan = std::nan("");
  Kokkos::parallel_for(Kokkos::RangePolicy<typename View::execution_space>(i, i + 1),
                       KOKKOS_LAMBDA(int k) { x(k, 1) = nan; });
}

}  // namespace splatsim::test
