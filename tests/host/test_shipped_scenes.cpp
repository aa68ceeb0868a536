// Every scene in scenes/ parses, finds its assets and plans the solvers its comment promises:
// the shipped examples cannot drift from the scene format.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "assets/assets.hpp"
#include "plan/plan.hpp"
#include "support/scene_world.hpp"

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
                           "cloth_over_dome.toml: xpbd ", "dam_break_pillar.toml: sph ",
                           "water_over_arm.toml: rigid sph ",
                           "jelly_into_water.toml: mpm sph ", "sand_on_bunny.toml: mpm xpbd "})
    EXPECT_TRUE(seen.count(want)) << want;
}

namespace {
std::string read_scene(const std::string& name) {
  std::ifstream in(std::string(SPLATSIM_SOURCE_DIR) + "/scenes/" + name);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}
}  // namespace

// scenes/dam_break_pillar.toml, coarse (particle radius 1 cm instead of 6 mm: 2,250 particles; max_dt 5e-4 s),
// through the impact on the pillar (t = 0.6 s): it runs without a numerical failure, the front
// gets past the pillar on both sides, no particle is inside the pillar, and the kinetic energy
// stays below the potential energy released (a blown-up impact would create energy).
TEST(ShippedScenes, DamBreakPillarCoarse) {
  std::string text = read_scene("dam_break_pillar.toml");
  const auto set = [&](const std::string& from, const std::string& to) {
    const size_t at = text.find(from);
    ASSERT_NE(at, std::string::npos) << from;
    text.replace(at, from.size(), to);
  };
  set("particle_radius = 0.006", "particle_radius = 0.01 ");
  set("max_dt = 2.5e-4", "max_dt = 5e-4  ");  // enough at this resolution, and keeps the test short
  test::SceneWorld run(text, std::string(SPLATSIM_SOURCE_DIR) + "/scenes/dam_break_pillar.toml");
  const auto mean_z = [](const ObjectState& o) {
    double z = 0;
    for (size_t q = 0; q < o.count; ++q) z += o.x[q * 3 + 2];
    return z / double(o.count);
  };
  const StateFrame f0 = run.world->state(0);
  ASSERT_EQ(f0.objects.size(), 1u);
  ASSERT_EQ(f0.objects[0].count, 10u * 15u * 15u);
  const double z0 = mean_z(f0.objects[0]);
  run.world->advance_to(0.6);
  const ObjectState o = run.world->state(0).objects[0];
  const double cx = 0.5, cy = 0.15, radius = 0.04;  // the pillar (the scene's [[collider]])
  double nearest = 1e9, front = -1e9, ke = 0;
  int past_left = 0, past_right = 0;
  for (size_t q = 0; q < o.count; ++q) {
    const double x = o.x[q * 3], y = o.x[q * 3 + 1];
    nearest = std::min(nearest, std::hypot(x - cx, y - cy));
    front = std::max(front, x);
    if (x > cx + radius) ++(y < cy ? past_left : past_right);
    for (int a = 0; a < 3; ++a) ke += 0.5 * o.v[q * 3 + a] * o.v[q * 3 + a];
  }
  ke /= double(o.count);                      // per unit mass, J/kg
  const double released = 9.81 * (z0 - mean_z(o));  // J/kg
  std::printf("t = 0.6 s: front x %.3f m, nearest to the pillar axis %.4f m (radius %.3f m), past it %d left %d "
              "right, kinetic %.4f J/kg, potential released %.4f J/kg\n",
              front, nearest, radius, past_left, past_right, ke, released);
  EXPECT_GE(nearest, radius);                 // no particle inside the pillar
  EXPECT_GT(front, 0.7);                      // the front reached the far side
  EXPECT_GT(past_left, 50);                   // and went round the pillar on both sides
  EXPECT_GT(past_right, 50);
  EXPECT_GT(released, 0.1);                   // the column did collapse
  EXPECT_LT(ke, released);                    // no energy made by the impact
}
