// Rigid <-> XPBD two-way coupling by position projection (SPEC section 6, item 2; issue 13):
// the ground carries a box and the cloth draped on it, momentum is exchanged exactly, a robot
// drags a cloth attached to its end effector, and far-apart objects launch no kernel.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "couplers/position_projection/position_projection_coupler.hpp"
#include "solvers/rigid/rigid_solver.hpp"
#include "solvers/xpbd/xpbd_solver.hpp"
#include "support/scene_world.hpp"

using namespace splatsim;
using rigid::M3;
using rigid::V3;

namespace {
const std::string kIiwa = std::string(SPLATSIM_SHARED_DIR) + "/data/robots/pybullet_kuka_iiwa/model.urdf";

struct SceneRun : test::SceneWorld {
  explicit SceneRun(const std::string& text) : SceneWorld(text, "coupling_xpbd_test.toml") {}
  XpbdSolver& xpbd() { return solver<XpbdSolver>("xpbd"); }
  RigidSolver& rigid() { return solver<RigidSolver>("rigid"); }
  const PositionProjectionCoupler& coupler() {
    for (const auto& c : world->couplers())
      if (auto* p = dynamic_cast<const PositionProjectionCoupler*>(c.coupler.get())) return *p;
    throw std::logic_error("no position_projection coupler");
  }
};

// Mass, linear momentum and centre of mass of the free cloth particles.
struct ClothMoments {
  double mass = 0, P[3] = {0, 0, 0}, com[3] = {0, 0, 0};
};
ClothMoments cloth_moments(const XpbdSolver& s) {
  const std::vector<Vec3d> x = s.positions(), v = s.velocities();
  ClothMoments m;
  for (size_t i = 0; i < x.size(); ++i) {
    const double w = s.model().inv_mass[i];
    if (!(w > 0)) continue;
    const double mi = 1 / w;
    m.mass += mi;
    for (int a = 0; a < 3; ++a) {
      m.P[a] += mi * v[i][a];
      m.com[a] += mi * x[i][a];
    }
  }
  for (int a = 0; a < 3; ++a) m.com[a] /= m.mass;
  return m;
}

// Linear momentum of every link of the rigid solver.
void rigid_momentum(RigidSolver& r, double P[3]) {
  for (int a = 0; a < 3; ++a) P[a] = 0;
  const rigid::ArticulationModel& m = r.model();
  for (int l = 0; l < m.nlinks(); ++l) {
    const rigid::Link& link = m.links[size_t(l)];
    if (link.mass <= 0) continue;
    V3 p;
    M3 R;
    r.link_pose(l, p, R);
    const V3 vc = r.point_velocity(l, p + R * link.com);
    for (int a = 0; a < 3; ++a) P[a] += link.mass * vc[a];
  }
}

double norm3(const double v[3]) { return std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]); }

std::string cloth(const std::string& name, const std::string& center, const std::string& size, const std::string& res,
                  const std::string& extra = "") {
  return "[[object]]\nname = \"" + name + "\"\nsolver = \"xpbd\"\nshape = \"grid\"\ncenter = " + center +
         "\nsize = " + size + "\nresolution = " + res + "\n" + extra + "\n";
}
}  // namespace

// A heavy cloth (1 kg/m^2) dropped onto a light free box standing on the rigid ground drapes
// over it without reaching the ground: averaged over a settled window, the ground's normal
// force carries the box's weight plus the cloth's.
TEST(CouplingRigidXpbd, GroundCarriesTheBoxAndTheClothDrapedOnIt) {
  SceneRun r(R"(
[simulation]
duration = 1.6
fps = 10
max_dt = 2e-3
[domain]
min = [0, 0, 0]
max = [1, 1, 0.6]
[xpbd]
substeps = 8
damping = 2
[rigid]
ground = true
[[object]]
name = "box"
solver = "rigid"
shape = "box"
center = [0.5, 0.5, 0.1]
size = [0.2, 0.2, 0.2]
material = { density = 50 }
)" + cloth("cloth", "[0.5, 0.5, 0.23]", "[0.34, 0.34, 0]", "[18, 18, 1]",
           "density = 1.0\nstretch_compliance = 1e-7\nbending_compliance = 2\nthickness = 0.006"));
  ASSERT_EQ(r.world->couplers().size(), 1u);
  const double g = 9.81;
  const double m_box = r.rigid().model().links[0].mass, m_cloth = cloth_moments(r.xpbd()).mass;
  EXPECT_NEAR(m_box, 50 * 0.2 * 0.2 * 0.2, 1e-9);
  EXPECT_NEAR(m_cloth, 0.34 * 0.34, 1e-6);
  for (int f = 1; f <= 11; ++f) r.world->advance_to(0.1 * f);
  double impulse = 0, time = 0;
  while (r.world->time() < 1.6 - 1e-9) {
    const double dt = r.world->substep(1.6 - r.world->time());
    for (const rigid::Contact& c : r.rigid().stepper().contacts())
      if (c.link_b == -1 || c.link_a == -1) impulse += c.impulse[0];
    time += dt;
  }
  const double force = impulse / time, expected = (m_box + m_cloth) * g;
  const ClothMoments m = cloth_moments(r.xpbd());
  double lowest = 1e30;
  for (const Vec3d& x : r.xpbd().positions()) lowest = std::min(lowest, x[2]);
  std::printf("ground force %.4f N, box %.4f N + cloth %.4f N = %.4f N (error %.3f %%); cloth lowest %.3f m, com z %.3f m\n",
              force, m_box * g, m_cloth * g, expected, 100 * (force - expected) / expected, lowest, m.com[2]);
  EXPECT_NEAR(force, expected, 0.02 * expected);
  EXPECT_GT(lowest, 0.02) << "the cloth hangs free of the ground";
  EXPECT_GT(m.com[2], 0.15) << "the cloth stays on the box";
  EXPECT_GT(r.coupler().particles_moved(), 1000);
}

// Zero gravity, a cloth thrown off-centre at a free box: every particle's momentum change goes
// to the box, so cloth + box keep their linear momentum to round-off.
TEST(CouplingRigidXpbd, ThrownClothConservesMomentumThroughTheImpact) {
  SceneRun r(R"(
[simulation]
duration = 0.4
fps = 10
max_dt = 1e-3
gravity = [0, 0, 0]
[domain]
min = [-1, -1, -1]
max = [2, 2, 2]
[xpbd]
substeps = 4
[rigid]
ground = false
[[object]]
name = "box"
solver = "rigid"
shape = "box"
center = [0.62, 0.5, 0.5]
size = [0.12, 0.2, 0.12]
material = { density = 300 }
)" + cloth("cloth", "[0.4, 0.54, 0.5]", "[0, 0.16, 0.16]", "[1, 12, 12]",
           "velocity = [2.0, 0.0, 0.0]\ndensity = 2.0\nstretch_compliance = 1e-7\nthickness = 0.005"));
  auto total = [&](double P[3]) {
    const ClothMoments c = cloth_moments(r.xpbd());
    double Pr[3];
    rigid_momentum(r.rigid(), Pr);
    for (int a = 0; a < 3; ++a) P[a] = c.P[a] + Pr[a];
  };
  double P0[3];
  total(P0);
  double worst = 0;
  for (int f = 1; f <= 4; ++f) {
    r.world->advance_to(0.1 * f);
    double P[3], d[3];
    total(P);
    for (int a = 0; a < 3; ++a) d[a] = P[a] - P0[a];
    worst = std::max(worst, norm3(d) / norm3(P0));
  }
  double Pr[3];
  rigid_momentum(r.rigid(), Pr);
  std::printf("linear momentum drift %.3e (relative); the box took %.3f of the momentum\n", worst, Pr[0] / P0[0]);
  EXPECT_GT(Pr[0], 0.2 * P0[0]) << "the impact happened";
  EXPECT_LT(worst, 1e-10);
  EXPECT_NEAR(r.coupler().total_impulse()[0], Pr[0], 1e-12 * std::abs(P0[0]));
}

namespace {
// The iiwa holding its end effector up, and a scripted sweep of the base joint.
std::string arm(bool sweep) {
  return R"(
[[object]]
name = "arm"
solver = "rigid"
robot = ")" + kIiwa + R"("
gaussian_spacing = 0
[object.initial]
lbr_iiwa_joint_1 = -0.8
lbr_iiwa_joint_2 = 0.6
lbr_iiwa_joint_4 = -1.2
lbr_iiwa_joint_6 = -0.6
[object.controller]
kp = 2000
kd = 80
gravity_compensation = true
[[object.controller.keyframe]]
time = 0.1
q = { lbr_iiwa_joint_1 = -0.8 }
[[object.controller.keyframe]]
time = 0.9
q = { lbr_iiwa_joint_1 = )" + std::string(sweep ? "0.4" : "-0.8") + R"( }
)";
}
const char* kArmHeader = R"(
[simulation]
duration = 1.4
fps = 10
max_dt = 1e-3
[domain]
min = [-1.2, -1.2, 0]
max = [1.2, 1.2, 1.5]
[xpbd]
substeps = 4
damping = 0
[rigid]
ground = false
self_collision = false
)";
}  // namespace

// The iiwa sweeps its base joint (0.8 m of end-effector travel in 0.8 s) with a cloth hanging
// from its end effector, the cloth's top edge attached to the link like a flag to its pole: the
// cloth's centre of mass follows the link round the arc, and the cloth's momentum balance closes
// through the link (impulse to the arm = -(dP + m g T): no damping, nothing else touches it).
TEST(CouplingRigidXpbd, RobotDragsAClothAttachedToItsEndEffector) {
  // Where the end effector starts (lbr_iiwa_joint_7's frame at the initial joint angles; checked below).
  const V3 ee{{0.4895, -0.5040, 0.645}};
  const double top = ee[2] - 0.08;  // the cloth's top edge, below the gripper
  auto vec = [](double x, double y, double z) {
    return "[" + std::to_string(x) + ", " + std::to_string(y) + ", " + std::to_string(z) + "]";
  };
  const std::string attach = "[coupling.position_projection]\n[[coupling.position_projection.attach]]\n"
                             "object = \"flag\"\nbody = \"arm\"\nlink = \"lbr_iiwa_joint_7\"\nmin = " +
                             vec(ee[0] - 0.11, ee[1] - 0.01, top - 0.005) + "\nmax = " +
                             vec(ee[0] + 0.11, ee[1] + 0.01, top + 0.005) + "\n";
  const std::string flag = cloth("flag", vec(ee[0], ee[1], top - 0.1), "[0.2, 0, 0.2]", "[11, 1, 11]",
                                 "density = 0.3\nstretch_compliance = 1e-7\nthickness = 0.005");
  SceneRun r(std::string(kArmHeader) + arm(true) + attach + flag);
  ASSERT_EQ(r.coupler().attached(), 11);
  const int ee_link = r.rigid().link_index("arm", "lbr_iiwa_joint_7");
  {
    V3 p;
    M3 R;
    r.rigid().link_pose(ee_link, p, R);
    ASSERT_LT(std::hypot(p[0] - ee[0], p[1] - ee[1], p[2] - ee[2]), 2e-3) << p[0] << " " << p[1] << " " << p[2];
  }
  const ClothMoments c0 = cloth_moments(r.xpbd());
  const double offset0[3] = {c0.com[0] - ee[0], c0.com[1] - ee[1], c0.com[2] - ee[2]};
  double worst_lag = 0, last_lag = 0;
  V3 p;
  M3 R;
  for (int f = 1; f <= 14; ++f) {
    r.world->advance_to(0.1 * f);
    r.rigid().link_pose(ee_link, p, R);
    const ClothMoments c = cloth_moments(r.xpbd());
    // Horizontal distance of the cloth's centre of mass from the end effector (it starts below it).
    const double lag = std::hypot(c.com[0] - p[0] - offset0[0], c.com[1] - p[1] - offset0[1]);
    worst_lag = std::max(worst_lag, lag);
    std::printf("t = %.1f s: end effector (%.3f, %.3f, %.3f), cloth com (%.3f, %.3f, %.3f), horizontal lag %.3f m\n",
                0.1 * f, p[0], p[1], p[2], c.com[0], c.com[1], c.com[2], lag);
    last_lag = lag;
  }
  const ClothMoments c1 = cloth_moments(r.xpbd());
  const double ee_moved = std::hypot(p[0] - ee[0], p[1] - ee[1]);
  const double com_moved = std::hypot(c1.com[0] - c0.com[0], c1.com[1] - c0.com[1]);
  std::printf("end effector moved %.3f m, cloth com %.3f m; worst horizontal lag %.3f m\n", ee_moved, com_moved,
              worst_lag);
  EXPECT_GT(ee_moved, 0.3) << "the arm swept";
  EXPECT_NEAR(com_moved, ee_moved, 0.1 * ee_moved) << "the cloth came along";
  // Measured: 7.6 cm at most during the 1 m/s sweep, 1.2 cm half a second after it stopped.
  EXPECT_LT(worst_lag, 0.1) << "the cloth's centre of mass trails the end effector by less than 10 cm";
  EXPECT_LT(last_lag, 0.03) << "and catches up once the arm stops";
  EXPECT_LT(std::abs(c1.com[2] - p[2] - offset0[2]), 0.03) << "still hanging below it";
  // The arm carried the cloth: impulse to the bodies = -(cloth momentum change + m g T) (nothing else touches it).
  const double T = r.world->time(), Jz = r.coupler().total_impulse()[2];
  const double expected = -((c1.P[2] - c0.P[2]) + c1.mass * 9.81 * T);
  std::printf("impulse to the arm %.6e N s, expected %.6e N s\n", Jz, expected);
  EXPECT_NEAR(Jz, expected, 1e-9 * std::abs(expected));
}

// Broad phase: a cloth far from a box launches no projection kernel (each substep counts the
// skipped pair); thrown at it, the pair comes within reach and they interact.
TEST(CouplingRigidXpbd, FarApartLaunchesNothingUntilTheyApproach) {
  SceneRun r(R"(
[simulation]
duration = 0.8
fps = 10
max_dt = 2e-3
gravity = [0, 0, 0]
[domain]
min = [-1, -1, -1]
max = [3, 2, 2]
[xpbd]
substeps = 2
[rigid]
ground = false
[[object]]
name = "box"
solver = "rigid"
shape = "box"
center = [1.6, 0.5, 0.5]
size = [0.12, 0.2, 0.12]
material = { density = 300 }
)" + cloth("cloth", "[0.4, 0.5, 0.5]", "[0, 0.16, 0.16]", "[1, 8, 8]",
           "velocity = [2.0, 0.0, 0.0]\ndensity = 1.0\nthickness = 0.005"));
  r.world->advance_to(0.3);  // the cloth is at x = 1.0, 0.54 m from the box's face
  EXPECT_EQ(r.coupler().launches(), 0);
  EXPECT_EQ(r.coupler().particles_moved(), 0);
  EXPECT_EQ(r.coupler().skipped(), r.world->steps()) << "one shape, one skipped launch per substep";
  r.world->advance_to(0.8);
  EXPECT_GT(r.coupler().launches(), 0);
  EXPECT_GT(r.coupler().particles_moved(), 10);
  double Pr[3];
  rigid_momentum(r.rigid(), Pr);
  EXPECT_GT(Pr[0], 0.05 * cloth_moments(r.xpbd()).mass * 2.0) << "the box was hit";
  const nlohmann::json j = r.coupler().counters();
  EXPECT_EQ(j["skipped_launches"].get<long long>(), r.coupler().skipped());
  EXPECT_GT(j["skipped_launches"].get<long long>(), 0);
}

// A free 4 mm plate (thinner than two particle radii) thrown at 20 m/s at a cloth at rest: the
// plate picks the cloth up and carries it along; no particle is left behind it. (Measured: the
// same without the coupler's time-step limit, the contact zone being 10 mm thick and the plate
// moving 6.7 mm per XPBD substep before XPBD's own limit sees the cloth move; at 40 m/s the plate
// passes through the cloth with or without the limit: a known limit, stated in architecture.md.)
TEST(CouplingRigidXpbd, FastPlateDoesNotTunnelThroughACloth) {
  SceneRun r(R"(
[simulation]
duration = 0.1
fps = 10
max_dt = 3.333e-3
gravity = [0, 0, 0]
[domain]
min = [-2, -1, -1]
max = [4, 2, 2]
[xpbd]
substeps = 10
[rigid]
ground = false
[[object]]
name = "plate"
solver = "rigid"
shape = "box"
center = [0.8, 0.5, 0.5]
size = [0.004, 0.3, 0.3]
velocity = [-20, 0, 0]
material = { density = 5000 }
)" + cloth("cloth", "[0.4, 0.5, 0.5]", "[0, 0.2, 0.2]", "[1, 11, 11]",
           "density = 0.2\nstretch_compliance = 1e-7\nthickness = 0.003"));
  r.world->advance_to(0.1);
  V3 p;
  M3 R;
  r.rigid().link_pose(0, p, R);
  int passed = 0;
  for (const Vec3d& x : r.xpbd().positions()) passed += x[0] > p[0];
  const ClothMoments c = cloth_moments(r.xpbd());
  std::printf("plate at x = %.3f m; %d of 121 particles behind it; cloth velocity %.3f m/s in %ld substeps\n", p[0],
              passed, c.P[0] / c.mass, long(r.world->steps()));
  EXPECT_LT(p[0], 0.4) << "the plate reached the cloth";
  EXPECT_EQ(passed, 0);
  EXPECT_LT(c.P[0] / c.mass, -15) << "the cloth is carried along";
}

// An attachment naming a link the body lacks is a bad-input error at that key, listing the links.
TEST(CouplingRigidXpbd, AttachmentToAMissingLinkIsASceneError) {
  const std::string text = R"(
[simulation]
duration = 0.1
[domain]
min = [0, 0, 0]
max = [1, 1, 1]
[rigid]
ground = false
[coupling.position_projection]
[[coupling.position_projection.attach]]
object = "cloth"
body = "box"
link = "gripper"
point = [0.5, 0.5, 0.8]
[[object]]
name = "box"
solver = "rigid"
shape = "box"
center = [0.5, 0.5, 0.5]
size = [0.1, 0.1, 0.1]
material = { density = 300 }
)" + cloth("cloth", "[0.5, 0.5, 0.8]", "[0.2, 0.2, 0]", "[5, 5, 1]");
  try {
    SceneRun r(text);
    FAIL() << "no error";
  } catch (const SceneError& e) {
    EXPECT_NE(std::string(e.what()).find("link"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("freejoint"), std::string::npos) << e.what();
  }
}
