// Defects found with real robot files (issue 9): a scene whose rigid objects emit no Gaussians,
// world-fixed surfels kept through the host mirror, the guard on finite but absurd states,
// starting outside joint limits, visual-only geometry (drawn, never baked), SDF bake progress.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "assets/sdf_cache.hpp"
#include "plan/plan.hpp"
#include "support/scene_world.hpp"
#include "scene/scene.hpp"
#include "solvers/rigid/rigid_solver.hpp"
#include "world/world.hpp"

using namespace splatsim;
using rigid::M3;
using rigid::V3;
namespace fs = std::filesystem;

namespace {
const std::string kShared = SPLATSIM_SHARED_DIR;
const std::string kIiwa = kShared + "/data/robots/pybullet_kuka_iiwa/model.urdf";

struct SceneRun : test::SceneWorld {
  explicit SceneRun(const std::string& text, const std::string& path = "rigid_defects.toml") : SceneWorld(text, path) {}
  RigidSolver& rigid() { return solver<RigidSolver>("rigid"); }
};

std::string header(double duration, const std::string& rigid_extra, const std::string& gravity = "[0, 0, -9.81]") {
  return "[simulation]\nduration = " + std::to_string(duration) + "\nfps = 10\nmax_dt = 2e-3\ngravity = " + gravity +
         "\n[rigid]\n" + rigid_extra + "\n";
}

std::string crate(const std::string& extra) {
  return R"(
[[object]]
name = "crate"
solver = "rigid"
shape = "box"
center = [0, 0, 1]
size = [0.2, 0.3, 0.1]
material = { density = 500 }
)" + extra;
}

// A fresh directory under the temporary directory for this test's files.
fs::path scratch() {
  const auto* info = testing::UnitTest::GetInstance()->current_test_info();
  const fs::path d = fs::temp_directory_path() / ("splatsim_rigid_defects_" + std::string(info->name()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

void write_box_obj(const fs::path& p, double h) {
  std::ofstream o(p);
  for (int i = 0; i < 8; ++i) o << "v " << ((i & 1) ? h : -h) << " " << ((i & 2) ? h : -h) << " " << ((i & 4) ? h : -h) << "\n";
  const int q[6][4] = {{0, 4, 6, 2}, {1, 3, 7, 5}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 2, 3, 1}, {4, 5, 7, 6}};
  for (const auto& s : q) o << "f " << s[0] + 1 << " " << s[1] + 1 << " " << s[2] + 1 << "\nf " << s[0] + 1 << " " << s[2] + 1 << " " << s[3] + 1 << "\n";
}

}  // namespace

TEST(RigidDefects, SceneWithoutGaussiansExportsAnEmptyCloud) {
  // gaussian_spacing = 0 ("none") and no splat body: nothing rides a link. Exporting used to
  // read the links' start rotations, which exist only with riders (segmentation fault).
  SceneRun run(header(0.2, "ground = true") + crate("gaussian_spacing = 0\n"));
  EXPECT_EQ(run.world->gaussians().count, 0u);
  run.world->advance_to(0.2);
  EXPECT_EQ(run.world->gaussians().count, 0u);
  EXPECT_LT(run.rigid().qpos()[2], 1.0);  // it did fall
}

TEST(RigidDefects, WorldFixedSurfelsKeepTheirPlace) {
  // The iiwa's base is welded to the world: its surfels ride link -1 and are skipped when the
  // links' surfels are moved; they must come back unchanged (a bare host mirror copied back
  // whole zeroes them on a GPU), while the arm's move.
  SceneRun run(header(0.5, "ground = false\nself_collision = false") + R"(
[[object]]
name = "arm"
solver = "rigid"
robot = ")" + kIiwa + R"("
gaussian_spacing = 0.02
[object.initial]
lbr_iiwa_joint_2 = 0.6
)");
  const GaussianCloud g0 = run.world->gaussians();
  ASSERT_GT(g0.count, 500u);
  run.world->advance_to(0.5);  // no controller: the arm falls from joint 2 = 0.6
  const GaussianCloud g1 = run.world->gaussians();
  ASSERT_EQ(g1.count, g0.count);
  std::size_t fixed = 0, moved = 0, at_origin = 0;
  for (std::size_t i = 0; i < g0.count; ++i) {
    bool same = true;
    for (int a = 0; a < 3; ++a) same = same && g0.xyz[3 * i + a] == g1.xyz[3 * i + a];
    (same ? fixed : moved) += 1;
    if (g1.xyz[3 * i] == 0 && g1.xyz[3 * i + 1] == 0 && g1.xyz[3 * i + 2] == 0) ++at_origin;
  }
  EXPECT_GT(fixed, 20u);  // the base's surfels
  EXPECT_GT(moved, g0.count / 2);
  EXPECT_EQ(at_origin, 0u);
}

TEST(RigidDefects, FiniteButAbsurdSpeedTripsTheGuard) {
  // A 3 kg crate hit by 1e9 N for 1 ms flies off at 3.3e5 m/s: finite, but beyond the guard's
  // 1e3 m/s bound, so check() throws naming object, joint and time. 100 m/s passes.
  for (double force : {3e5, 1e9}) {
    SceneRun run(header(1.0, "ground = false", "[0, 0, 0]") + crate(""));
    RigidSolver& r = run.rigid();
    StepContext ctx;
    ctx.t = 0.25;
    ctx.dt = 1e-3;
    r.predict(ctx);
    V3 x;
    M3 R;
    r.link_pose(0, x, R);
    r.apply_force(0, V3{{force, 0, 0}}, x);
    r.finish(ctx);
    const double v = r.qvel()[0];
    EXPECT_NEAR(v, force * 1e-3 / 3.0, 1e-6 * v);
    if (force < 1e6) {
      EXPECT_NO_THROW(r.check(ctx));
      continue;
    }
    try {
      r.check(ctx);
      FAIL() << "no numerical failure at v = " << v;
    } catch (const NumericalError& e) {
      const std::string m = e.what();
      EXPECT_NE(m.find("rigid object \"crate\", joint \"crate/freejoint\""), std::string::npos) << m;
      EXPECT_NE(m.find("exceeds the physical bound 1000 m/s"), std::string::npos) << m;
      EXPECT_NE(m.find("at t = 0.251 s"), std::string::npos) << m;
    }
  }
}

TEST(RigidDefects, StartOutsideJointLimitsWarnsNamingTheJoint) {
  // The iiwa's joint 4 is limited to +-2.094 rad: 2.5 is accepted with a warning naming it.
  SceneRun run(header(0.1, "ground = false") + R"(
[[object]]
name = "arm"
solver = "rigid"
robot = ")" + kIiwa + R"("
gaussian_spacing = 0
[object.initial]
lbr_iiwa_joint_4 = 2.5
lbr_iiwa_joint_2 = 0.3
)");
  std::string all;
  for (const std::string& w : run.rigid().warnings()) all += w + "\n";
  EXPECT_NE(all.find("joint \"lbr_iiwa_joint_4\" starts at 2.5 rad, outside its limits [-2.0"), std::string::npos) << all;
  EXPECT_EQ(all.find("lbr_iiwa_joint_2\" starts"), std::string::npos) << all;
}

TEST(RigidDefects, VisualOnlyGeomsAreDrawnAndNeverBaked) {
  // An MJCF body with a visual-only mesh (contype = conaffinity = 0, half size 0.2) and a
  // collision sphere (r = 0.05): the surfels cover the visual box, the sphere is not drawn, and
  // only colliding meshes get an SDF (here none; a second body's colliding mesh does).
  const fs::path d = scratch();
  write_box_obj(d / "look.obj", 0.2);
  write_box_obj(d / "hull.obj", 0.1);
  {
    std::ofstream x(d / "robot.xml");
    x << R"(<mujoco model="looks">
  <asset><mesh name="look" file="look.obj"/><mesh name="hull" file="hull.obj"/></asset>
  <worldbody>
    <body name="ball" pos="0 0 1">
      <freejoint/>
      <geom type="mesh" mesh="look" contype="0" conaffinity="0" mass="0"/>
      <geom type="sphere" size="0.05" mass="1"/>
    </body>
    <body name="block" pos="2 0 1">
      <freejoint/>
      <geom type="mesh" mesh="hull" mass="1"/>
    </body>
  </worldbody>
</mujoco>
)";
  }
  SceneRun run(header(0.1, "ground = false", "[0, 0, 0]") + "[[object]]\nname = \"r\"\nsolver = \"rigid\"\nrobot = \"" +
               (d / "robot.xml").string() + "\"\ngaussian_spacing = 0.01\n");
  const GaussianCloud g = run.world->gaussians();
  const RigidSolver& r = run.rigid();
  const rigid::ArticulationModel& m = r.stepper().model();
  ASSERT_EQ(m.meshes.size(), 2u);
  EXPECT_TRUE(m.meshes[0].sdf.empty()) << "visual-only mesh was baked";
  EXPECT_FALSE(m.meshes[1].sdf.empty()) << "colliding mesh was not baked";
  // ball: a 0.4 m box, 0.96 m^2 of surface at 1 cm; block: a 0.2 m box, 0.24 m^2; no sphere.
  std::size_t on_look = 0, on_hull = 0, other = 0;
  for (std::size_t i = 0; i < g.count; ++i) {
    const double x = g.xyz[3 * i], y = g.xyz[3 * i + 1], z = g.xyz[3 * i + 2] - 1;
    const double cheb_ball = std::max({std::abs(x), std::abs(y), std::abs(z)});
    const double cheb_block = std::max({std::abs(x - 2), std::abs(y), std::abs(z)});
    if (std::abs(cheb_ball - 0.2) < 1e-5) ++on_look;
    else if (std::abs(cheb_block - 0.1) < 1e-5) ++on_hull;
    else ++other;
  }
  EXPECT_NEAR(double(on_look), 0.96 / 1e-4, 10);
  EXPECT_NEAR(double(on_hull), 0.24 / 1e-4, 10);
  EXPECT_EQ(other, 0u);
  fs::remove_all(d);
}

TEST(RigidDefects, UrdfVisualElementsAreWhatIsDrawn) {
  // A URDF link with a <visual> box (0.3 m) and a <collision> sphere (r = 0.05): the surfels
  // lie on the box; the contacts still see only the sphere (the box never collides).
  const fs::path d = scratch();
  {
    std::ofstream u(d / "bot.urdf");
    u << R"(<robot name="bot">
  <link name="base">
    <inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><geometry><box size="0.3 0.3 0.3"/></geometry></visual>
    <collision><geometry><sphere radius="0.05"/></geometry></collision>
  </link>
</robot>
)";
  }
  SceneRun run(header(0.3, "ground = true") + "[[object]]\nname = \"bot\"\nsolver = \"rigid\"\nrobot = \"" +
               (d / "bot.urdf").string() + "\"\nfloating_base = true\nposition = [0, 0, 0.2]\ngaussian_spacing = 0.01\n");
  const GaussianCloud g = run.world->gaussians();
  ASSERT_NEAR(double(g.count), 0.54 / 1e-4, 10);
  for (std::size_t i = 0; i < g.count; ++i) {
    const double c = std::max({std::abs(double(g.xyz[3 * i])), std::abs(double(g.xyz[3 * i + 1])),
                               std::abs(double(g.xyz[3 * i + 2]) - 0.2)});
    ASSERT_NEAR(c, 0.15, 1e-5) << i;
  }
  // It falls 0.15 m onto its sphere (a box collision would stop it 0.1 m higher).
  run.world->advance_to(0.3);
  const RigidSolver& r = run.rigid();
  EXPECT_NEAR(r.qpos()[2], 0.05, 5e-3);
  fs::remove_all(d);
}

TEST(RigidDefects, BakingAnSdfReportsProgress) {
  // A bake that misses the cache prints "baking SDF for <label> (...) ... <t> s" on the
  // progress stream; a cache hit and a null stream print nothing.
  const fs::path d = scratch();
  setenv("SPLATSIM_CACHE_DIR", (d / "cache").string().c_str(), 1);
  TriMesh box;
  for (int i = 0; i < 8; ++i) box.vertices.push_back({(i & 1) ? 0.1 : -0.1, (i & 2) ? 0.1 : -0.1, (i & 4) ? 0.1 : -0.1});
  const std::uint32_t q[6][4] = {{0, 4, 6, 2}, {1, 3, 7, 5}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 2, 3, 1}, {4, 5, 7, 6}};
  for (const auto& s : q) {
    box.faces.push_back({s[0], s[1], s[2]});
    box.faces.push_back({s[0], s[2], s[3]});
  }
  SdfBakeOptions o;
  o.resolution = 16;
  std::ostringstream log;
  set_sdf_bake_progress(&log);
  bool cached = true;
  bake_sdf_cached(box, o, &cached, "box.obj (1/2)");
  EXPECT_FALSE(cached);
  EXPECT_NE(log.str().find("splatsim: baking SDF for box.obj (1/2) (12 triangles) ... "), std::string::npos) << log.str();
  EXPECT_NE(log.str().find(" s\n"), std::string::npos) << log.str();
  const std::string first = log.str();
  bake_sdf_cached(box, o, &cached, "box.obj (1/2)");
  EXPECT_TRUE(cached);
  EXPECT_EQ(log.str(), first);  // a cache hit is silent
  set_sdf_bake_progress(nullptr);
  o.resolution = 17;
  bake_sdf_cached(box, o, &cached, "box.obj");
  EXPECT_FALSE(cached);
  EXPECT_EQ(log.str(), first);  // no stream: silent
  unsetenv("SPLATSIM_CACHE_DIR");
  fs::remove_all(d);
}
