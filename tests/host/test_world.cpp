// End-to-end behaviour of the world loop with MPM objects: free fall, energy after landing,
// substepping past an unstable cap, walls that nothing crosses, guards, plan-driven construction.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "plan/plan.hpp"
#include "support/scene_world.hpp"
#include "scene/scene.hpp"
#include "solvers/mpm/mpm_keys.hpp"
#include "solvers/mpm/mpm_solver.hpp"
#include "kernels/mpm/diagnostics.hpp"
#include "world/world.hpp"

using namespace splatsim;

namespace {
std::string scene_text(const std::string& sim_extra, const std::string& object_extra,
                       const std::string& boundary = "slip", const std::string& material_extra = "") {
  return R"(
[simulation]
duration = 0.5
fps = 20
max_dt = 1e-3
gravity = [0, 0, -9.81]
)" + sim_extra + R"(
[domain]
min = [0, 0, 0]
max = [0.6, 0.6, 0.6]
boundary = ")" + boundary + R"("
[mpm]
cell_size = 0.03
[[object]]
name = "block"
shape = "box"
size = [0.12, 0.12, 0.12]
)" + object_extra + R"(
[object.material]
model = "fixed_corotated"
density = 1000
)" + (material_extra.empty() ? "youngs_modulus = 2e4\npoisson_ratio = 0.3\n" : material_extra);
}

struct SceneRun : test::SceneWorld {
  explicit SceneRun(const std::string& text) : SceneWorld(text, "test.toml") {}
  MpmSolver& mpm() { return solver<MpmSolver>("mpm"); }
};

void centre_of_mass_velocity(const MpmSolver& s, double v[3]) {
  auto hv = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), s.particles().v);
  auto hm = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), s.particles().mass);
  double m = 0;
  v[0] = v[1] = v[2] = 0;
  for (size_t i = 0; i < hm.extent(0); ++i) {
    m += hm(i);
    for (int a = 0; a < 3; ++a) v[a] += hm(i) * hv(i, a);
  }
  for (int a = 0; a < 3; ++a) v[a] /= m;
}
}  // namespace

TEST(World, FreeFallCentreOfMassVelocityIsGTimesT) {
  SceneRun r(scene_text("", "center = [0.3, 0.3, 0.4]\nvelocity = [0.2, -0.1, 0.0]"));
  r.world->advance_to(0.1);  // falls 4.9 cm: touches nothing
  double v[3];
  centre_of_mass_velocity(r.mpm(), v);
  const double t = r.world->time();
  EXPECT_NEAR(t, 0.1, 1e-12);
  EXPECT_NEAR(v[0], 0.2, 1e-12);
  EXPECT_NEAR(v[1], -0.1, 1e-12);
  EXPECT_NEAR(v[2], -9.81 * t, 1e-11);
}

TEST(World, LandingNeverGainsEnergyAndSettles) {
  SceneRun r(scene_text("", "center = [0.3, 0.3, 0.2]", "sticky"));
  const EnergyBudget e0 = r.world->energy();
  double mass = 0;
  {
    auto hm = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), r.mpm().particles().mass);
    for (size_t i = 0; i < hm.extent(0); ++i) mass += hm(i);
  }
  EXPECT_NEAR(mass, 1000 * 0.12 * 0.12 * 0.12, 1e-9);
  const double drop_energy = mass * 9.81 * 0.14;  // m g h to the floor
  const double tolerance = 0.01 * drop_energy;     // 1 % of the energy released by the fall
  double max_excess = -1e30, min_height = 1e30;
  double m[8];
  for (int f = 1; f <= 60; ++f) {  // 3 s: falls, bounces (jelly), settles on the sticky floor
    r.world->advance_to(f * 0.05);
    const EnergyBudget e = r.world->energy();
    ASSERT_TRUE(std::isfinite(e.total()));
    max_excess = std::max(max_excess, e.total() - e0.total());
    mpm::particle_moments(ExecSpace(), r.mpm().particles(), m);
    min_height = std::min(min_height, m[7] / m[0]);
  }
  EXPECT_LT(max_excess, tolerance) << "energy rose by " << max_excess << " J (drop energy " << drop_energy << " J)";
  // The impacts dissipated energy, the block came to rest on the floor: its centre of mass sits
  // half a block (0.06 m) up, plus at most one cell of the grid's wall layer, and never sank below.
  EXPECT_LT(r.world->energy().total(), e0.total() - 0.5 * drop_energy);
  EXPECT_LT(r.world->energy().kinetic, 0.01 * drop_energy);
  EXPECT_GT(m[7] / m[0], 0.05);
  EXPECT_LT(m[7] / m[0], 0.06 + 0.03);
  EXPECT_GT(min_height, 0.04);
}

TEST(World, UnstableCapIsSubsteppedToTheStableLimit) {
  // Stiff block: the wave-speed limit cfl dx / c is ~1.4e-4 s, the user cap 10x that.
  const std::string stiff = "youngs_modulus = 1e7\npoisson_ratio = 0.3\n";
  SceneRun r(scene_text("", "center = [0.3, 0.3, 0.2]", "slip", stiff));
  const MpmMaterialSpec& mat = mpm_spec(r.scene.objects[0]).material;
  const double stable = r.scene.sim.cfl * mpm_settings(r.scene).cell_size / mat.wave_speed();
  r.scene.sim.max_dt = 10 * stable;
  r.world = std::make_unique<World>(r.scene, r.assets, r.plan);
  EXPECT_LE(r.world->next_dt(), stable * (1 + 1e-12));
  r.world->advance_to(0.15);
  EXPECT_GE(r.world->steps(), static_cast<long long>(0.15 / stable));
  EXPECT_TRUE(std::isfinite(r.world->energy().total()));
  EXPECT_LE(r.world->last_dt(), stable * (1 + 1e-12));
}

TEST(World, FastObjectNeverLeavesTheDomain) {
  SceneRun r(scene_text("", "center = [0.3, 0.3, 0.3]\nvelocity = [40.0, 0.0, -25.0]", "slip"));
  r.world->advance_to(0.2);
  auto hx = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), r.mpm().particles().x);
  double lo = 1e30, hi = -1e30;
  for (size_t i = 0; i < hx.extent(0); ++i)
    for (int a = 0; a < 3; ++a) {
      ASSERT_TRUE(std::isfinite(hx(i, a)));
      lo = std::min(lo, hx(i, a));
      hi = std::max(hi, hx(i, a));
    }
  EXPECT_GE(lo, 0.0);
  EXPECT_LE(hi, 0.6);
  // CFL followed the speed: dt <= cfl dx / |v| at launch
  EXPECT_LE(r.world->steps(), 100000);
}

TEST(World, GuardNamesObjectParticleAndTime) {
  SceneRun r(scene_text("", "center = [0.3, 0.3, 0.3]"));
  r.world->advance_to(0.01);
  // A NaN position scatters nothing (its stencil is off the grid), so only particle 17 goes bad.
  test::poison_y(r.mpm().particles().x, 17);
  try {
    r.world->substep(1e-3);
    FAIL() << "a NaN velocity was not detected";
  } catch (const NumericalError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("'block'"), std::string::npos) << msg;
    EXPECT_NE(msg.find("particle 17"), std::string::npos) << msg;
    EXPECT_NE(msg.find("t = 0.01"), std::string::npos) << msg;
    EXPECT_NE(msg.find("dt = "), std::string::npos) << msg;
  }
}

TEST(Plan, MpmOnlySceneConstructsNoOtherSolver) {
  // A registry with a second solver that counts its constructions.
  static int probe_constructed = 0;
  SolverRegistry registry;
  register_mpm_solver(registry);
  SolverInfo probe;
  probe.name = "probe";
  probe.effects = [](const Scene&, const std::vector<int>&) { return std::vector<std::string>{"probe"}; };
  probe.create = [](const Scene& s, const Assets& a, const std::vector<int>& o) -> std::unique_ptr<Solver> {
    ++probe_constructed;
    return std::make_unique<MpmSolver>(s, a, prepare_mpm_objects(s, a, o));
  };
  registry.add(probe);

  const Scene scene = parse_scene(scene_text("", "center = [0.3, 0.3, 0.3]"), "test.toml");
  const Plan plan = make_plan(scene, registry);
  ASSERT_EQ(plan.solvers.size(), 1u);
  EXPECT_EQ(plan.solvers[0].solver, "mpm");
  EXPECT_EQ(plan.find("probe"), nullptr);
  EXPECT_TRUE(plan.couplers.empty());
  const Assets assets = load_assets(scene);
  World world(scene, assets, plan, registry);
  EXPECT_EQ(world.solvers().size(), 1u);
  EXPECT_EQ(probe_constructed, 0);

  // The same scene with its object moved to the probe solver builds it, and only it.
  Scene probe_scene = scene;
  probe_scene.objects[0].solver = "probe";
  const Plan p2 = make_plan(probe_scene, registry);
  World w2(probe_scene, assets, p2, registry);
  EXPECT_EQ(probe_constructed, 1);
  EXPECT_EQ(w2.solvers().size(), 1u);
}

TEST(Plan, UnknownSolverIsABadInputAtItsKey) {
  // The parser rejects it (it has no keys registered for that solver) ...
  try {
    parse_scene(scene_text("", "center = [0.3, 0.3, 0.3]\nsolver = \"fem\""), "test.toml");
    FAIL();
  } catch (const SceneError& e) {
    EXPECT_EQ(e.key(), "object[0].solver");
    EXPECT_GT(e.loc().line, 0);
    EXPECT_NE(std::string(e.what()).find("unknown solver 'fem' (this build has: mpm, rigid"), std::string::npos) << e.what();
  }
  // ... and so does the Plan, for a scene built in code.
  Scene scene = parse_scene(scene_text("", "center = [0.3, 0.3, 0.3]"), "test.toml");
  scene.objects[0].solver = "fem";
  try {
    make_plan(scene, SolverRegistry::builtin());
    FAIL();
  } catch (const SceneError& e) {
    EXPECT_EQ(e.key(), "object[0].solver");
  }
}
