// A solver left out of the build (CMake SPLATSIM_WITH_<NAME>=OFF) is a bad input naming the
// option that builds it, at the object's `solver` key, both where the scene is parsed and where
// the plan is made. Runs in the default build with registries that lack MPM.
#include <gtest/gtest.h>

#include <string>

#include "plan/plan.hpp"
#include "scene/keys.hpp"
#include "scene/not_built.hpp"
#include "solvers/registry.hpp"
#include "solvers/rigid/rigid_keys.hpp"

namespace splatsim {
namespace {

const char* kMpmScene = R"(
[simulation]
duration = 0.1
fps = 10
[domain]
min = [0, 0, 0]
max = [0.6, 0.6, 0.6]
[[object]]
name = "jelly"
solver = "mpm"
shape = "box"
size = [0.1, 0.1, 0.1]
center = [0.3, 0.3, 0.3]
[object.material]
model = "fixed_corotated"
density = 1000
youngs_modulus = 2e4
poisson_ratio = 0.3
)";

bool has(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

const NotBuiltSolver kNoMpm{"mpm", "SPLATSIM_WITH_MPM"};

TEST(BuildOptions, PlanNamesTheOptionOfASolverLeftOut) {
#if SPLATSIM_WITH_MPM
  const Scene scene = parse_scene(kMpmScene, "jelly.toml");  // this build parses MPM objects
  SolverRegistry registry;  // as SolverRegistry::builtin() is in a build with SPLATSIM_WITH_MPM=OFF
  register_rigid_solver(registry);
  registry.add_not_built(kNoMpm);
  try {
    make_plan(scene, registry);
    FAIL() << "a plan for a solver this registry has not";
  } catch (const InputError& ie) {  // exit 2
    const auto* e = dynamic_cast<const SceneError*>(&ie);
    ASSERT_NE(e, nullptr);
    EXPECT_EQ(e->key(), "object[0].solver");
    EXPECT_EQ(e->loc().line, 10);
    const std::string msg = e->what();
    EXPECT_TRUE(has(msg, "solver 'mpm' is not in this build")) << msg;
    EXPECT_TRUE(has(msg, "this build has: rigid)")) << msg;
    EXPECT_TRUE(has(msg, "rebuild with -DSPLATSIM_WITH_MPM=ON")) << msg;
  }
#else
  GTEST_SKIP() << "this build has no MPM to parse the scene with; the parser test covers it";
#endif
}

TEST(BuildOptions, ParserNamesTheOptionOfASolverLeftOut) {
  KeyRegistry keys;  // the scene keys of a build with rigid only
  register_rigid_keys(keys);
  keys.add_not_built(kNoMpm);
  try {
    parse_scene(kMpmScene, "jelly.toml", keys);
    FAIL() << "parsed an object of a solver left out";
  } catch (const SceneError& e) {
    EXPECT_EQ(e.key(), "object[0].solver");
    EXPECT_EQ(e.loc().line, 10);
    const std::string msg = e.what();
    EXPECT_TRUE(has(msg, "solver 'mpm' is not in this build (it was configured with -DSPLATSIM_WITH_MPM=OFF"))
        << msg;
    EXPECT_TRUE(has(msg, "rebuild with -DSPLATSIM_WITH_MPM=ON")) << msg;
  }
  // A name that is no solver of the project stays an unknown solver.
  std::string typo = kMpmScene;
  typo.replace(typo.find("solver = \"mpm\""), 14, "solver = \"mmp\"");
  try {
    parse_scene(typo, "jelly.toml", keys);
    FAIL();
  } catch (const SceneError& e) {
    EXPECT_TRUE(has(e.what(), "unknown solver 'mmp'")) << e.what();
    EXPECT_FALSE(has(e.what(), "not in this build")) << e.what();
  }
}

TEST(BuildOptions, BuiltinRegistriesListWhatThisBuildLeftOut) {
  const auto& missing = SolverRegistry::builtin().not_built();
  EXPECT_EQ(missing.size(), static_cast<size_t>(!SPLATSIM_WITH_MPM) + static_cast<size_t>(!SPLATSIM_WITH_RIGID) +
                                static_cast<size_t>(!SPLATSIM_WITH_SPH));
  EXPECT_EQ(SolverRegistry::builtin().find("mpm") != nullptr, bool(SPLATSIM_WITH_MPM));
  EXPECT_EQ(SolverRegistry::builtin().not_built("mpm") != nullptr, !SPLATSIM_WITH_MPM);
  EXPECT_EQ(KeyRegistry::builtin().not_built("mpm") != nullptr, !SPLATSIM_WITH_MPM);
}

// The solver's own table ([mpm] in a build without MPM) fails the same way, before "unknown key".
TEST(BuildOptions, TableOfASolverLeftOutNamesTheOption) {
  KeyRegistry keys;
  register_rigid_keys(keys);
  keys.add_not_built(kNoMpm);
  try {
    parse_scene("[simulation]\nduration = 0.1\n[mpm]\ncell_size = 0.02\n", "table.toml", keys);
    FAIL() << "parsed a table of a solver left out";
  } catch (const SceneError& e) {
    EXPECT_EQ(e.key(), "mpm");
    EXPECT_EQ(e.loc().line, 3);
    const std::string msg = e.what();
    EXPECT_TRUE(has(msg, "this table belongs to a solver left out of this build: solver 'mpm'")) << msg;
    EXPECT_TRUE(has(msg, "rebuild with -DSPLATSIM_WITH_MPM=ON")) << msg;
  }
}

}  // namespace
}  // namespace splatsim
