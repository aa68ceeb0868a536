// Rigid objects in scenes (issue 5): mesh mass properties, assembling several articulations
// into one model, keyframed PD targets, the scene keys and the rigid solver in the World loop
// (resting, free flight, scripted robot, the couplers' force input), and bad input.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "plan/plan.hpp"
#include "rigid/assemble.hpp"
#include "rigid/dynamics.hpp"
#include "rigid/mass_properties.hpp"
#include "rigid/mjcf_loader.hpp"
#include "rigid/pd_schedule.hpp"
#include "rigid/urdf_loader.hpp"
#include "scene/scene.hpp"
#include "solvers/rigid/rigid_solver.hpp"
#include "support/scene_world.hpp"
#include "support/test_meshes.hpp"
#include "world/world.hpp"

using namespace splatsim;
using rigid::M3;
using rigid::V3;

namespace {
const std::string kShared = SPLATSIM_SHARED_DIR;
const std::string kIiwa = kShared + "/data/robots/pybullet_kuka_iiwa/model.urdf";
const std::string kAcrobot = kShared + "/data/robots/dm_control_acrobot/acrobot.xml";

struct SceneRun : test::SceneWorld {
  explicit SceneRun(const std::string& text, const std::string& path = "rigid_test.toml") : SceneWorld(text, path) {}
  RigidSolver& rigid() { return solver<RigidSolver>("rigid"); }
};

std::string header(double duration, const std::string& rigid_extra = "", const std::string& gravity = "[0, 0, -9.81]") {
  return "[simulation]\nduration = " + std::to_string(duration) + "\nfps = 10\nmax_dt = 2e-3\ngravity = " + gravity +
         "\n[rigid]\n" + rigid_extra + "\n";
}

double max_abs_diff(const M3& a, const M3& b) {
  double e = 0;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) e = std::max(e, std::abs(a(i, j) - b(i, j)));
  return e;
}
}  // namespace

TEST(RigidScene, MeshMassPropertiesMatchSolids) {
  // A box mesh off the origin: exact volume, centre of mass and inertia.
  const V3 h{{0.3, 0.2, 0.1}};
  const TriMesh box = test::box_mesh({h[0], h[1], h[2]}, {1.0, -2.0, 0.5});
  const rigid::MassProperties mp = rigid::mesh_mass_properties(box, 800, "box");
  const double vol = 8 * h[0] * h[1] * h[2];
  EXPECT_NEAR(mp.volume, vol, 1e-14);
  EXPECT_NEAR(mp.mass, 800 * vol, 1e-11);
  EXPECT_NEAR(mp.com[0], 1.0, 1e-14);
  EXPECT_NEAR(mp.com[1], -2.0, 1e-14);
  EXPECT_NEAR(mp.com[2], 0.5, 1e-14);
  EXPECT_LT(max_abs_diff(mp.inertia, rigid::solid_box_inertia(mp.mass, h)), 1e-13);
  // A fine icosphere tends to the solid sphere (polyhedron inside the sphere: a little less).
  const TriMesh ball = test::icosphere(5, 0.25);
  const rigid::MassProperties ms = rigid::mesh_mass_properties(ball, 1000, "ball");
  const double m_exact = 1000 * 4.0 / 3.0 * M_PI * std::pow(0.25, 3);
  EXPECT_NEAR(ms.mass / m_exact, 1.0, 2e-3);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(ms.inertia(k, k) / (0.4 * m_exact * 0.0625), 1.0, 4e-3);
  EXPECT_LT(std::abs(ms.inertia(0, 1)) + std::abs(ms.inertia(0, 2)) + std::abs(ms.inertia(1, 2)), 1e-9);
  // Inside-out or open surfaces have no mass.
  TriMesh flipped = box;
  for (auto& f : flipped.faces) std::swap(f[1], f[2]);
  EXPECT_THROW(rigid::mesh_mass_properties(flipped, 800, "flipped"), InputError);
}

TEST(RigidScene, AssembledModelsKeepTheirDynamics) {
  // Two acrobots in one model: FK of each placed copy, and a block-diagonal mass matrix whose
  // blocks are the single acrobot's.
  const rigid::ArticulationModel a = rigid::load_mjcf(kAcrobot).model;
  rigid::ArticulationModel w = rigid::empty_world();
  rigid::Placement p1, p2;
  p1.pos = V3{{1, 0, 0}};
  p2.pos = V3{{0, 2, 0.5}};
  const double s = std::sqrt(0.5);
  p2.quat[0] = s;
  p2.quat[3] = s;  // 90 degrees about z
  const rigid::ArticulationRange r1 = rigid::append_articulation(w, a, p1, "one");
  const rigid::ArticulationRange r2 = rigid::append_articulation(w, a, p2, "two");
  ASSERT_EQ(w.nv, 2 * a.nv);
  EXPECT_EQ(r2.v_begin, a.nv);
  EXPECT_EQ(w.link_index("two/" + a.link_names[1]), r2.link_begin + 1);
  std::vector<double> q = {0.3, -0.7, -1.1, 0.4};
  const std::vector<double> M = rigid::mass_matrix(w, q);
  const std::vector<double> Ma = rigid::mass_matrix(a, {0.3, -0.7}), Mb = rigid::mass_matrix(a, {-1.1, 0.4});
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 2; ++j) {
      EXPECT_NEAR(M[i * 4 + j], Ma[i * 2 + j], 1e-14);
      EXPECT_NEAR(M[(i + 2) * 4 + j + 2], Mb[i * 2 + j], 1e-14);
      EXPECT_EQ(M[i * 4 + j + 2], 0.0);
    }
  // The second copy's tip: the single model's tip rotated 90 degrees about z and moved.
  const auto st = rigid::forward_kinematics(w, q);
  const auto sa = rigid::forward_kinematics(a, {-1.1, 0.4});
  const V3 tip = st[r2.link_end - 1].pw, ta = sa[a.nlinks() - 1].pw;
  EXPECT_NEAR(tip[0], -ta[1], 1e-14);
  EXPECT_NEAR(tip[1], 2 + ta[0], 1e-14);
  EXPECT_NEAR(tip[2], 0.5 + ta[2], 1e-14);
}

TEST(RigidScene, PdScheduleInterpolatesAndHolds) {
  const rigid::PdSchedule s({0.5, 1.5}, {{0.0, 1.0}, {2.0, -1.0}});
  double q[2], qd[2];
  s.at(0.0, q, qd);
  EXPECT_EQ(q[0], 0.0);
  EXPECT_EQ(qd[0], 0.0);
  s.at(1.0, q, qd);
  EXPECT_DOUBLE_EQ(q[0], 1.0);
  EXPECT_DOUBLE_EQ(q[1], 0.0);
  EXPECT_DOUBLE_EQ(qd[0], 2.0);
  EXPECT_DOUBLE_EQ(qd[1], -2.0);
  s.at(9.0, q, qd);
  EXPECT_EQ(q[1], -1.0);
  EXPECT_EQ(qd[1], 0.0);
}

TEST(RigidScene, BoxDroppedOnGroundComesToRest) {
  SceneRun run(header(2.0) + R"(
[[object]]
name = "crate"
solver = "rigid"
shape = "box"
center = [0.2, 0.3, 0.4]
size = [0.2, 0.3, 0.1]
rotation = [0, 0, 30]
[object.material]
density = 600
)");
  EXPECT_EQ(run.plan.solvers.size(), 1u);  // no MPM solver is built for a rigid-only scene
  EXPECT_EQ(run.world->find("mpm"), nullptr);
  run.world->advance_to(2.0);
  const RigidSolver& r = run.rigid();
  const auto& q = r.qpos();
  EXPECT_NEAR(q[2], 0.05, 1e-3);  // resting on its 0.1 m side
  EXPECT_NEAR(q[0], 0.2, 1e-6);   // dropped flat: no sideways motion
  double v = 0;
  for (double x : r.qvel()) v = std::max(v, std::abs(x));
  EXPECT_LT(v, 1e-3);
  // Its yaw is kept: quaternion about z by 30 degrees.
  EXPECT_NEAR(std::abs(q[6]), std::sin(M_PI / 12), 1e-6);
  const StateFrame f = run.world->state(1);
  ASSERT_EQ(f.objects.size(), 1u);
  EXPECT_EQ(f.objects[0].count, 1u);
  EXPECT_EQ(f.objects[0].qpos.size(), 7u);
}

TEST(RigidScene, FreeFlightConservesMomentumAndEnergy) {
  // No gravity, no ground: a spinning, moving cylinder keeps its linear momentum exactly; its
  // energy and world angular momentum drift at first order in dt (the explicit gyroscopic
  // term of semi-implicit Euler), so halving dt halves the drift.
  double drift_L[2], drift_E[2];
  for (int k = 0; k < 2; ++k) {
    const std::string dt = k == 0 ? "2e-3" : "1e-3";
    SceneRun run(header(1.0, "ground = false\nintegrator = \"semi_implicit_euler\"\ndt = " + dt, "[0, 0, 0]") + R"(
[[object]]
name = "can"
solver = "rigid"
shape = "cylinder"
center = [0, 0, 1]
radius = 0.05
height = 0.3
axis = "x"
velocity = [1.5, -0.5, 0.25]
angular_velocity = [0.3, 2.0, -1.0]
[object.material]
density = 2700
)");
    auto angular_momentum = [&]() {  // R I w_body
      const auto& q = run.rigid().qpos();
      const auto& v = run.rigid().qvel();
      const M3 R = rigid::quat_to_mat(q.data() + 3);
      return R * (run.rigid().model().links[0].inertia * V3{{v[3], v[4], v[5]}});
    };
    const double e0 = run.world->energy().kinetic;
    const V3 L0 = angular_momentum();
    run.world->advance_to(1.0);
    const auto& q = run.rigid().qpos();
    EXPECT_NEAR(q[0], 1.5, 1e-12);
    EXPECT_NEAR(q[1], -0.5, 1e-12);
    EXPECT_NEAR(q[2], 1.25, 1e-12);
    drift_E[k] = std::abs(run.world->energy().kinetic / e0 - 1);
    drift_L[k] = norm(angular_momentum() - L0) / norm(L0);
  }
  std::printf("free flight drift, dt 2 ms / 1 ms: energy %.2e / %.2e, angular momentum %.2e / %.2e\n", drift_E[0],
              drift_E[1], drift_L[0], drift_L[1]);
  EXPECT_LT(drift_E[0], 1e-5);
  EXPECT_LT(drift_L[0], 1e-3);
  EXPECT_NEAR(drift_L[0] / drift_L[1], 2.0, 0.3);  // first order
}

TEST(RigidScene, CouplerForceCancelsGravityAndTorqueSpins) {
  SceneRun run(header(0.5, "ground = false") + R"(
[[object]]
name = "ball"
solver = "rigid"
shape = "sphere"
center = [0, 0, 1]
radius = 0.1
[object.material]
density = 1000
)");
  RigidSolver& r = run.rigid();
  const int link = r.link_index("ball", "freejoint");
  ASSERT_GE(link, 0);
  const double m = 1000 * 4.0 / 3.0 * M_PI * 1e-3;
  const double I = 0.4 * m * 0.01;
  // Each substep a coupler holds it up through its centre and adds a torque about z.
  StepContext ctx;
  ctx.dt = 1e-3;
  for (int s = 0; s < 100; ++s, ctx.t += ctx.dt, ++ctx.step) {
    r.predict(ctx);
    V3 x;
    M3 R;
    r.link_pose(link, x, R);
    r.apply_force(link, V3{{0, 0, m * 9.81}}, x, V3{{0, 0, 0.01}});
    r.finish(ctx);
  }
  EXPECT_NEAR(r.qpos()[2], 1.0, 1e-12);
  EXPECT_NEAR(r.qvel()[2], 0.0, 1e-12);
  EXPECT_NEAR(r.qvel()[5], 0.01 / I * 0.1, 1e-9);  // omega_z = tau t / I
  // An off-centre force: the same linear acceleration and a torque r x f.
  r.predict(ctx);
  V3 x;
  M3 R;
  r.link_pose(link, x, R);
  const double w0 = r.qvel()[4];
  r.apply_force(link, V3{{0, 0, m * 9.81}}, x, V3{{0, 0, 0}});
  r.apply_force(link, V3{{0, 0, 1.0}}, x + V3{{0.1, 0, 0}});
  r.finish(ctx);
  EXPECT_NEAR(r.qvel()[2], 1.0 / m * 1e-3, 1e-12);
  // torque about -y: r x f = (0.1, 0, 0) x (0, 0, 1) = (0, -0.1, 0), in the body frame after the spin
  EXPECT_NEAR(std::hypot(r.qvel()[3], r.qvel()[4] - w0), 0.1 / I * 1e-3, 1e-9);
}

std::string arm_scene(bool compensate) {
  return header(2.0, "integrator = \"implicit_fast\"\nself_collision = false\nground = false") + R"(
[[object]]
name = "arm"
solver = "rigid"
robot = ")" + kIiwa + R"("
position = [0, 0, 0]
[object.initial]
lbr_iiwa_joint_2 = 0.3
[object.controller]
kp = 800
kd = 60
gravity_compensation = )" + (compensate ? "true" : "false") + R"(
[[object.controller.keyframe]]
time = 0.0
q = { lbr_iiwa_joint_2 = 0.3 }
[[object.controller.keyframe]]
time = 1.0
q = { lbr_iiwa_joint_2 = -0.4, lbr_iiwa_joint_4 = 1.0 }
)";
}

TEST(RigidScene, KeyframedArmTracksItsScript) {
  for (bool compensate : {false, true}) {
    SceneRun run(arm_scene(compensate));
    RigidSolver& r = run.rigid();
    run.world->advance_to(2.0);
    const int j2 = r.link_index("arm", "lbr_iiwa_joint_2"), j4 = r.link_index("arm", "lbr_iiwa_joint_4");
    ASSERT_GE(j2, 0);
    ASSERT_GE(j4, 0);
    const int d2 = r.model().links[j2].dadr, d4 = r.model().links[j4].dadr;
    const double e2 = -0.4 - r.qpos()[r.model().links[j2].qadr], e4 = 1.0 - r.qpos()[r.model().links[j4].qadr];
    if (compensate) {
      EXPECT_LT(std::abs(e2), 1e-4);
      EXPECT_LT(std::abs(e4), 1e-4);
    } else {
      // At rest the PD torque holds gravity: kp (q* - q) = g(q), joint by joint.
      const std::vector<double> g = rigid::bias_forces(r.model(), r.qpos(), std::vector<double>(r.qvel().size(), 0.0));
      EXPECT_GT(std::abs(e2), 0.01);  // it does sag
      EXPECT_NEAR(800 * e2, g[d2], 1e-3 * std::abs(g[d2]) + 1e-3);
      EXPECT_NEAR(800 * e4, g[d4], 1e-3 * std::abs(g[d4]) + 1e-3);
    }
    const StateFrame f = run.world->state(20);
    ASSERT_EQ(f.objects.size(), 1u);
    EXPECT_EQ(f.objects[0].qpos.size(), 7u);
    EXPECT_GE(f.objects[0].count, 7u);
  }
}

TEST(RigidScene, BadRigidInputNamesTheKey) {
  auto error_of = [](const std::string& text) {
    try {
      SceneRun run(text);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  const std::string arm = "[[object]]\nname = \"arm\"\nsolver = \"rigid\"\nrobot = \"" + kIiwa + "\"\n";
  EXPECT_NE(error_of(header(0.1) + arm + "[object.initial]\nelbow = 0.3\n").find("object[0].initial.elbow: no hinge or slide joint named \"elbow\""),
            std::string::npos);
  EXPECT_NE(error_of(header(0.1) + "[[object]]\nname = \"a\"\nsolver = \"rigid\"\nrobot = \"missing.urdf\"\n").find("object[0].robot"),
            std::string::npos);
  EXPECT_NE(error_of(header(0.1) + "[[object]]\nname = \"b\"\nsolver = \"rigid\"\nshape = \"box\"\ncenter = [0, 0, 1]\nsize = [1, 1, 1]\n")
                .find("object[0].material: missing required key"),
            std::string::npos);
  EXPECT_NE(error_of(header(0.1) + arm + "center = [0, 0, 0]\n").find("object[0].center: not allowed with `robot`"),
            std::string::npos);
  EXPECT_NE(error_of(header(0.1, "integrator = \"verlet\"") + arm).find("rigid.integrator: must be one of"),
            std::string::npos);
  EXPECT_NE(error_of(header(0.1) + arm + "[object.controller]\nkp = 10\n[[object.controller.keyframe]]\ntime = 1\nq = {}\n"
                                         "[[object.controller.keyframe]]\ntime = 0.5\nq = {}\n")
                .find("keyframes must be in increasing time"),
            std::string::npos);
}

namespace {
std::string donut_body(const std::string& rigid_extra, const std::string& body_extra, const std::string& gravity,
                       double duration = 0.5) {
  return header(duration, rigid_extra, gravity) + R"(
[mpm]
cell_size = 0.01
[splat]
file = ")" + kShared + R"(/data/gs/gshairlod_donut_fused.ply"
[[object]]
name = "donut"
solver = "rigid"
)" + body_extra + R"(
[object.select]
shape = "box"
center = [0, 0, 0.05]
size = [0.4, 0.4, 0.3]
[object.material]
density = 900
)";
}
}  // namespace

TEST(RigidScene, SplatBodyCarriesItsGaussiansRigidly) {
  // Spinning and flying in zero gravity: every Gaussian keeps its distance to every other
  // (sampled pairs), its scales (a rotation does not stretch), and the body's centre moves
  // in a straight line.
  SceneRun run(donut_body("ground = false", "velocity = [0.2, 0, 0.1]\nangular_velocity = [1.0, 3.0, -2.0]", "[0, 0, 0]"));
  const GaussianCloud g0 = run.world->gaussians();
  const auto& sel = run.assets.object_gaussians[0];
  ASSERT_EQ(g0.count, sel.size());
  ASSERT_GT(g0.count, 1000u);
  // Frame 0 is the splat as it was.
  double e0 = 0;
  for (std::size_t i = 0; i < g0.count; ++i)
    for (int a = 0; a < 3; ++a) e0 = std::max(e0, double(std::abs(g0.xyz[3 * i + a] - run.assets.splat->xyz[3 * sel[i] + a])));
  EXPECT_LT(e0, 1e-6);
  run.world->advance_to(0.5);
  const GaussianCloud g1 = run.world->gaussians();
  double dist_err = 0, scale_err = 0;
  for (std::size_t i = 0; i + 97 < g0.count; i += 13) {
    const std::size_t j = i + 97;
    double d0 = 0, d1 = 0;
    for (int a = 0; a < 3; ++a) {
      d0 += std::pow(g0.xyz[3 * i + a] - g0.xyz[3 * j + a], 2);
      d1 += std::pow(g1.xyz[3 * i + a] - g1.xyz[3 * j + a], 2);
      scale_err = std::max(scale_err, double(std::abs(g1.scale[3 * i + a] - g0.scale[3 * i + a])));
    }
    dist_err = std::max(dist_err, std::abs(std::sqrt(d1) - std::sqrt(d0)));
  }
  EXPECT_LT(dist_err, 2e-6);   // m, float storage
  EXPECT_LT(scale_err, 1e-4);  // log sigma (the eigen-decomposition of R S^2 R^T in float)
  const RigidSolver& r = run.rigid();
  const auto& q = r.qpos();
  const RigidObjectInit& o = r.objects()[0];
  EXPECT_NEAR(q[0], o.c0[0] + 0.1, 1e-12);
  EXPECT_NEAR(q[2], o.c0[2] + 0.05, 1e-12);
  // Mass from the fill: density x enclosed volume, a torus's worth (a few hundred grams).
  EXPECT_GT(r.model().links[0].mass, 0.05);
  EXPECT_LT(r.model().links[0].mass, 5.0);
}

TEST(RigidScene, SplatBodyFallsAndRestsOnTheGround) {
  // The floor is a plane [[collider]] 10 cm below the donut (the scene's colliders are
  // obstacles for rigid bodies too); the default ground is off.
  SceneRun run(donut_body("ground = false", "", "[0, 0, -9.81]", 1.0) + R"(
[[collider]]
name = "floor"
shape = "plane"
center = [0, 0, -0.1]
boundary = "friction"
friction = 0.8
)");
  const RigidSolver& r = run.rigid();
  const double z0 = r.qpos()[2];
  run.world->advance_to(1.0);
  // Its collision shape is the filled volume's field plus surface points (shape frame = the
  // world at the start): it comes to rest with its lowest surface point on the floor.
  const rigid::CollisionShape& sh = r.model().shapes[0];
  ASSERT_EQ(sh.type, rigid::ShapeType::Mesh);
  const rigid::ShapeMesh& surface = r.model().meshes[static_cast<std::size_t>(sh.mesh)];
  EXPECT_GT(surface.vertices.size(), 50u);
  V3 p;
  M3 R;
  r.link_pose(0, p, R);
  const M3 Rs = R * rigid::quat_to_mat(sh.quat);
  const V3 c = p + R * sh.pos;
  double lowest = 1e9;
  for (const V3& v : surface.vertices) lowest = std::min(lowest, (c + Rs * v)[2]);
  EXPECT_LT(r.qpos()[2], z0);
  EXPECT_NEAR(lowest, -0.1, 2e-3);
  double v = 0;
  for (double x : r.qvel()) v = std::max(v, std::abs(x));
  EXPECT_LT(v, 1e-3);  // at rest, no jitter
  // The Gaussians came down with it: none below the floor by more than a Gaussian's size.
  const GaussianCloud g = run.world->gaussians();
  double zmin = 1e9;
  for (std::size_t i = 0; i < g.count; ++i) zmin = std::min(zmin, double(g.xyz[3 * i + 2]));
  EXPECT_GT(zmin, -0.1 - 0.01);
  EXPECT_LT(zmin, -0.1 + 0.02);
}

TEST(RigidScene, ArmSweepKnocksTheStackOver) {
  // scenes/arm_sweep.toml: the arm's collision meshes (baked SDFs) hit the crates.
  SceneRun run([] {
    std::ifstream in(std::string(SPLATSIM_SOURCE_DIR) + "/scenes/arm_sweep.toml");
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
  }(), std::string(SPLATSIM_SOURCE_DIR) + "/scenes/arm_sweep.toml");
  RigidSolver& r = run.rigid();
  const auto crate_q = [&](const std::string& name) {
    for (const RigidObjectInit& o : r.objects())
      if (o.range.name == name) return std::vector<double>(r.qpos().begin() + o.range.q_begin, r.qpos().begin() + o.range.q_end);
    return std::vector<double>();
  };
  const std::vector<double> top0 = crate_q("crate_top");
  ASSERT_EQ(top0.size(), 7u);
  run.world->advance_to(2.0);
  const std::vector<double> top = crate_q("crate_top");
  const int j1 = r.link_index("arm", "lbr_iiwa_joint_1");
  EXPECT_NEAR(r.qpos()[r.model().links[j1].qadr], 1.0, 0.02);  // the arm finished its sweep
  EXPECT_GT(std::hypot(top[0] - top0[0], top[1] - top0[1]), 0.1);  // the top crate was knocked away
  EXPECT_LT(top[2], 0.2);  // and fell off the stack
  for (const char* c : {"crate_low", "crate_mid", "crate_top"}) {
    const std::vector<double> q = crate_q(c);
    EXPECT_GT(q[2], 0.05 * 0.99) << c << " sank into the ground";  // centre >= half the edge (lying on a face)
  }
}

TEST(RigidScene, MjcfActuatorsDriveTheRobot) {
  // The acrobot's elbow motor (gear 2, ctrlrange [-1, 1]) scripted at u = 3 (clamped to 1):
  // the same trajectory as the integrator with a constant 2 N m on the elbow, contact-free.
  SceneRun run(header(0.5, "ground = false\nintegrator = \"semi_implicit_euler\"\ndt = 1e-3") + R"(
[[object]]
name = "acro"
solver = "rigid"
robot = ")" + kAcrobot + R"("
[object.initial]
shoulder = 0.4
[object.controller]
[[object.controller.keyframe]]
time = 0
ctrl = { elbow = 3.0 }
)");
  run.world->advance_to(0.5);
  const rigid::ArticulationModel a = rigid::load_mjcf(kAcrobot).model;
  ASSERT_EQ(a.actuators.size(), 1u);
  EXPECT_EQ(a.actuators[0].gear, 2.0);
  rigid::ArticulationIntegrator integ(a, rigid::Integrator::SemiImplicitEuler);
  integ.dt = 1e-3;
  integ.tau[static_cast<std::size_t>(a.links[a.actuators[0].link].dadr)] = 2.0;
  std::vector<double> q = {0.4, 0.0}, v = {0.0, 0.0};
  for (int s = 0; s < 500; ++s) ASSERT_TRUE(integ.step(q, v));
  EXPECT_NEAR(run.rigid().qpos()[0], q[0], 1e-10);
  EXPECT_NEAR(run.rigid().qpos()[1], q[1], 1e-10);
  EXPECT_GT(std::abs(q[1]), 0.05);  // the motor did move the elbow
}

TEST(RigidScene, PositionAndVelocityActuatorsGiveTheGains) {
  const std::string path = (std::filesystem::temp_directory_path() / "splatsim_pd_arm.xml").string();
  std::ofstream(path) << "<mujoco><worldbody><body name='a' pos='0 0 1'><joint name='j0' type='hinge' axis='0 1 0'/>"
                         "<geom type='capsule' size='0.05' fromto='0 0 0 0 0 -0.5'/></body></worldbody>"
                         "<actuator><position joint='j0' kp='40' gear='2'/><velocity joint='j0' kv='3'/></actuator></mujoco>";
  const std::string body = "[[object]]\nname = \"arm\"\nsolver = \"rigid\"\nrobot = \"" + path + "\"\n[object.controller]\n";
  SceneRun file_gains(header(0.1) + body);
  EXPECT_EQ(file_gains.rigid().stepper().pd[0].kp, 160.0);  // kp gear^2
  EXPECT_EQ(file_gains.rigid().stepper().pd[0].kd, 3.0);
  SceneRun scene_gains(header(0.1) + body + "kp = 10\n");
  EXPECT_EQ(scene_gains.rigid().stepper().pd[0].kp, 10.0);  // the scene's value wins
  EXPECT_EQ(scene_gains.rigid().stepper().pd[0].kd, 3.0);
  std::filesystem::remove(path);
}

TEST(RigidScene, VirtualBodiesAreDrawnAsSurfelsThatRideThem) {
  // A tumbling box with surfels every 1 cm: about area / s^2 of them, all on its surface at the
  // start and after it has flown and turned, oriented along the face normals.
  SceneRun run(header(0.4, "ground = false", "[0, 0, -9.81]") + R"(
[[object]]
name = "crate"
solver = "rigid"
shape = "box"
center = [0, 0, 1]
size = [0.2, 0.3, 0.1]
angular_velocity = [2.0, -3.0, 1.0]
velocity = [0.5, 0, 0]
color = [0.9, 0.2, 0.1]
gaussian_spacing = 0.01
material = { density = 500 }
)");
  const RigidSolver& r = run.rigid();
  const auto on_surface_error = [&](const GaussianCloud& g) {
    V3 p;
    M3 R;
    r.link_pose(0, p, R);
    double worst = 0, normal_worst = 0;
    for (std::size_t i = 0; i < g.count; ++i) {
      const V3 l = rigid::mtv(R, V3{{g.xyz[3 * i], g.xyz[3 * i + 1], g.xyz[3 * i + 2]}} - p);
      const double h[3] = {0.1, 0.15, 0.05};
      double out = -1e9;  // box SDF inside / on the surface
      int face = 0;
      for (int a = 0; a < 3; ++a)
        if (std::abs(l[a]) - h[a] > out) { out = std::abs(l[a]) - h[a]; face = a; }
      worst = std::max(worst, std::abs(out));
      // The surfel's thin axis (its local z) is the face normal.
      const double q[4] = {g.rot[4 * i], g.rot[4 * i + 1], g.rot[4 * i + 2], g.rot[4 * i + 3]};
      const V3 zl = rigid::mtv(R, rigid::quat_to_mat(q) * V3{{0, 0, 1}});
      normal_worst = std::max(normal_worst, 1 - std::abs(zl[face]));
    }
    return std::make_pair(worst, normal_worst);
  };
  const GaussianCloud g0 = run.world->gaussians();
  EXPECT_NEAR(double(g0.count), 0.22 / 1e-4, 10);
  EXPECT_NEAR(0.5 + kShC0 * g0.f_dc[0], 0.9, 1e-6);
  const auto e0 = on_surface_error(g0);
  run.world->advance_to(0.4);
  const auto e1 = on_surface_error(run.world->gaussians());
  EXPECT_LT(e0.first, 1e-6);
  EXPECT_LT(e1.first, 1e-5);  // float storage of positions 1 m from the origin
  EXPECT_LT(e0.second, 1e-5);
  EXPECT_LT(e1.second, 1e-5);
}

TEST(RigidScene, DivergingRobotIsReportedWithObjectJointAndTime) {
  // kp = 1e9 with explicit (semi-implicit Euler) PD at dt = 2 ms diverges: the guard names the
  // object, the joint and the time, as a NumericalError (exit code 3 in the CLI).
  SceneRun run(header(2.0, "integrator = \"semi_implicit_euler\"\nground = false\nself_collision = false") + R"(
[[object]]
name = "arm"
solver = "rigid"
robot = ")" + kIiwa + R"("
gaussian_spacing = 0
[object.initial]
lbr_iiwa_joint_2 = 0.3
[object.controller]
kp = 1e9
)");
  try {
    run.world->advance_to(2.0);
    FAIL() << "no numerical failure";
  } catch (const NumericalError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("rigid object \"arm\""), std::string::npos) << m;
    EXPECT_NE(m.find("joint \"arm/lbr_iiwa_joint_"), std::string::npos) << m;
    EXPECT_NE(m.find(" at t = "), std::string::npos) << m;
    EXPECT_LT(run.world->time(), 2.0);
  }
}

TEST(RigidScene, InfoDescribesRobotFiles) {
  // `splatsim info` on a URDF and an MJCF file: joints, dofs and actuators, as JSON.
  const std::string out = (std::filesystem::temp_directory_path() / "splatsim_robot_info.json").string();
  const std::string cmd = std::string("\"") + SPLATSIM_EXE + "\" info --json \"" + kAcrobot + "\" > \"" + out + "\"";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  std::ifstream in(out);
  std::stringstream text;
  text << in.rdbuf();
  const std::string j = text.str();
  EXPECT_NE(j.find("\"nv\": 2"), std::string::npos) << j;
  EXPECT_NE(j.find("\"type\": \"motor\""), std::string::npos) << j;
  EXPECT_NE(j.find("\"gear\": 2.0"), std::string::npos) << j;
  const std::string cmd2 = std::string("\"") + SPLATSIM_EXE + "\" info \"" + kIiwa + "\" > \"" + out + "\"";
  ASSERT_EQ(std::system(cmd2.c_str()), 0);
  std::ifstream in2(out);
  std::stringstream t2;
  t2 << in2.rdbuf();
  EXPECT_NE(t2.str().find("nq 7, nv 7"), std::string::npos) << t2.str();
  EXPECT_NE(t2.str().find("8 mesh"), std::string::npos) << t2.str();
  std::filesystem::remove(out);
}
