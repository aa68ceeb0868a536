// Every scene in scenes/ parses, finds its assets and plans the solvers its comment promises:
// the shipped examples cannot drift from the scene format.
#include <gtest/gtest.h>

#include <filesystem>
#include <set>

#include "assets/assets.hpp"
#include "plan/plan.hpp"

using namespace splatsim;
namespace fs = std::filesystem;

TEST(ShippedScenes, ParseLoadAndPlan) {
  std::set<std::string> seen;
  for (const auto& e : fs::directory_iterator(fs::path(SPLATSIM_SOURCE_DIR) / "scenes")) {
    if (e.path().extension() != ".toml") continue;
    SCOPED_TRACE(e.path().string());
    const Scene s = load_scene(e.path().string());
    const Assets a = load_assets(s);
    const Plan p = make_plan(s, SolverRegistry::builtin());
    ASSERT_FALSE(p.solvers.empty());
    std::string solvers;
    for (const SolverPlan& sp : p.solvers) solvers += sp.solver + " ";
    seen.insert(e.path().filename().string() + ": " + solvers);
  }
  // The examples the README lists, with their solvers.
  for (const char* want : {"jelly_drop.toml: mpm ", "donut_jelly.toml: mpm ", "jelly_bowl.toml: mpm ",
                           "arm_sweep.toml: rigid ", "donut_toss.toml: rigid ",
                           "sand_onto_donut.toml: mpm ", "snowball_and_metal_bar.toml: mpm ",
                           "cloth_over_dome.toml: xpbd "})
    EXPECT_TRUE(seen.count(want)) << want;
}
