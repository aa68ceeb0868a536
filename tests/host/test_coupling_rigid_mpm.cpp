// Rigid <-> MPM two-way coupling by SDF impulses (SPEC section 6, item 1; issue 9): momentum
// exchanged exactly, bodies resting on jelly and jelly resting on bodies, a robot pushing a
// jelly, and the order of objects in the file never changing the result.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>

#include "couplers/sdf_impulse/sdf_impulse_coupler.hpp"
#include "kernels/mpm/diagnostics.hpp"
#include "plan/plan.hpp"
#include "support/scene_world.hpp"
#include "scene/scene.hpp"
#include "solvers/mpm/mpm_solver.hpp"
#include "solvers/rigid/rigid_solver.hpp"
#include "world/run.hpp"
#include "world/world.hpp"

using namespace splatsim;
using rigid::M3;
using rigid::V3;

namespace {
const std::string kIiwa = std::string(SPLATSIM_SHARED_DIR) + "/data/robots/pybullet_kuka_iiwa/model.urdf";

struct SceneRun : test::SceneWorld {
  explicit SceneRun(const std::string& text) : SceneWorld(text, "coupling_test.toml") {}
  MpmSolver& mpm() { return solver<MpmSolver>("mpm"); }
  RigidSolver& rigid() { return solver<RigidSolver>("rigid"); }
  const SdfImpulseCoupler& coupler() {
    return *dynamic_cast<const SdfImpulseCoupler*>(world->couplers().at(0).coupler.get());
  }
};

// Linear and angular momentum (about `o`) of the MPM particles, with APIC's affine part
// (m dx^2/4 eps : C for quadratic B-splines).
void mpm_momentum(const MpmSolver& s, const double o[3], double P[3], double L[3]) {
  auto hx = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), s.particles().x);
  auto hv = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), s.particles().v);
  auto hC = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), s.particles().C);
  auto hm = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), s.particles().mass);
  const double d = 0.25 * double(s.geometry().dx) * double(s.geometry().dx);
  for (int a = 0; a < 3; ++a) P[a] = L[a] = 0;
  for (size_t p = 0; p < hm.extent(0); ++p) {
    const double m = hm(p);
    const double r[3] = {hx(p, 0) - o[0], hx(p, 1) - o[1], hx(p, 2) - o[2]};
    const double v[3] = {hv(p, 0), hv(p, 1), hv(p, 2)};
    for (int a = 0; a < 3; ++a) P[a] += m * v[a];
    L[0] += m * (r[1] * v[2] - r[2] * v[1]) + m * d * (hC(p, 2, 1) - hC(p, 1, 2));
    L[1] += m * (r[2] * v[0] - r[0] * v[2]) + m * d * (hC(p, 0, 2) - hC(p, 2, 0));
    L[2] += m * (r[0] * v[1] - r[1] * v[0]) + m * d * (hC(p, 1, 0) - hC(p, 0, 1));
  }
}

// Momentum of every link of the rigid solver (link origins at their centres of mass here).
void rigid_momentum(RigidSolver& r, const double o[3], double P[3], double L[3]) {
  for (int a = 0; a < 3; ++a) P[a] = L[a] = 0;
  const rigid::ArticulationModel& m = r.model();
  for (int l = 0; l < m.nlinks(); ++l) {
    const rigid::Link& link = m.links[size_t(l)];
    if (link.mass <= 0) continue;
    V3 p;
    M3 R;
    r.link_pose(l, p, R);
    const V3 c = p + R * link.com;
    const V3 vc = r.point_velocity(l, c);
    // World angular velocity from two point velocities: v(c + e) - v(c) = w x e.
    const V3 dx = r.point_velocity(l, c + V3{{1, 0, 0}}) - vc, dy = r.point_velocity(l, c + V3{{0, 1, 0}}) - vc;
    const V3 w{{dy[2], -dx[2], dx[1]}};
    const V3 Iw = R * (link.inertia * (transpose(R) * w));
    const double rc[3] = {c[0] - o[0], c[1] - o[1], c[2] - o[2]};
    for (int a = 0; a < 3; ++a) P[a] += link.mass * vc[a];
    L[0] += Iw[0] + link.mass * (rc[1] * vc[2] - rc[2] * vc[1]);
    L[1] += Iw[1] + link.mass * (rc[2] * vc[0] - rc[0] * vc[2]);
    L[2] += Iw[2] + link.mass * (rc[0] * vc[1] - rc[1] * vc[0]);
  }
}

double norm3(const double v[3]) { return std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]); }

// Centre of mass of the MPM particles.
void mpm_com(const MpmSolver& s, double c[3]) {
  double m[8];
  mpm::particle_moments(ExecSpace(), s.particles(), m);
  for (int a = 0; a < 3; ++a) c[a] = m[5 + a] / m[0];
}

std::string jelly(const std::string& name, const std::string& center, const std::string& size,
                  const std::string& extra = "", double youngs = 5e4, double damping = 0) {
  return "[[object]]\nname = \"" + name + "\"\nsolver = \"mpm\"\nshape = \"box\"\ncenter = " + center +
         "\nsize = " + size + "\n" + extra + "\n[object.material]\nmodel = \"fixed_corotated\"\ndensity = 1000\n" +
         "youngs_modulus = " + std::to_string(youngs) + "\npoisson_ratio = 0.3\ndamping = " + std::to_string(damping) + "\n";
}
}  // namespace

// Zero gravity, a jelly thrown off-centre at a free box: every node's momentum change goes to the
// box, so jelly + box keep their linear momentum to round-off and their angular momentum about
// the common centre of mass to the transfers' own (APIC) accuracy.
TEST(CouplingRigidMpm, ThrownJellyConservesMomentumThroughTheImpact) {
  SceneRun r(R"(
[simulation]
duration = 0.4
fps = 10
max_dt = 1e-3
gravity = [0, 0, 0]
[domain]
min = [0, 0, 0]
max = [1, 1, 1]
[mpm]
cell_size = 0.025
[rigid]
ground = false
[[object]]
name = "box"
solver = "rigid"
shape = "box"
center = [0.62, 0.5, 0.5]
size = [0.12, 0.2, 0.12]
material = { density = 800 }
)" + jelly("jelly", "[0.35, 0.54, 0.5]", "[0.14, 0.14, 0.14]", "velocity = [2.0, 0.0, 0.0]"));
  ASSERT_EQ(r.world->couplers().size(), 1u);
  double P0m[3], L0m[3], P0r[3], L0r[3];
  // The common centre of mass moves uniformly: take angular momentum about it at each time.
  auto centre = [&](double c[3]) {
    double cm[3];
    mpm_com(r.mpm(), cm);
    double m[8];
    mpm::particle_moments(ExecSpace(), r.mpm().particles(), m);
    const double mj = m[0];
    V3 p;
    M3 R;
    r.rigid().link_pose(0, p, R);
    const double mb = r.rigid().model().links[0].mass;
    for (int a = 0; a < 3; ++a) c[a] = (mj * cm[a] + mb * p[a]) / (mj + mb);
  };
  double c0[3];
  centre(c0);
  mpm_momentum(r.mpm(), c0, P0m, L0m);
  rigid_momentum(r.rigid(), c0, P0r, L0r);
  double P0[3], L0[3];
  for (int a = 0; a < 3; ++a) {
    P0[a] = P0m[a] + P0r[a];
    L0[a] = L0m[a] + L0r[a];
  }
  double worst_P = 0, worst_L = 0;
  for (int f = 1; f <= 4; ++f) {
    r.world->advance_to(0.1 * f);
    double c[3], Pm[3], Lm[3], Pr[3], Lr[3];
    centre(c);
    mpm_momentum(r.mpm(), c, Pm, Lm);
    rigid_momentum(r.rigid(), c, Pr, Lr);
    double dP[3], dL[3];
    for (int a = 0; a < 3; ++a) {
      dP[a] = Pm[a] + Pr[a] - P0[a];
      dL[a] = Lm[a] + Lr[a] - L0[a];
    }
    worst_P = std::max(worst_P, norm3(dP) / norm3(P0));
    worst_L = std::max(worst_L, norm3(dL) / norm3(L0));
  }
  double Pr[3], Lr[3];
  rigid_momentum(r.rigid(), c0, Pr, Lr);
  // The impact happened: the box carries a good share of the momentum and spins.
  EXPECT_GT(Pr[0], 0.2 * P0[0]);
  EXPECT_GT(std::abs(Lr[2]), 1e-4);
  EXPECT_GT(r.coupler().nodes_touched(), 100);
  std::printf("linear momentum drift %.3e, angular %.3e (relative), box took %.3f of the momentum\n", worst_P,
              worst_L, Pr[0] / P0[0]);
  EXPECT_LT(worst_P, 1e-10);
  EXPECT_LT(worst_L, 1e-4) << "angular momentum about the common centre of mass";
  EXPECT_NEAR(r.coupler().total_impulse()[0], Pr[0] - P0r[0], 1e-12 * std::abs(P0[0]));
}

// A heavy ball set down on a damped jelly slab lying on the floor comes to rest on top of it: it
// neither sinks in (penetration below a cell) nor drifts, and its ringing dies down.
TEST(CouplingRigidMpm, HeavyBallComesToRestOnJelly) {
  SceneRun r(R"(
[simulation]
duration = 2
fps = 10
max_dt = 1e-3
[domain]
min = [0, 0, 0]
max = [0.4, 0.4, 0.3]
boundary = "sticky"
[mpm]
cell_size = 0.02
[rigid]
ground = false
[[object]]
name = "ball"
solver = "rigid"
shape = "sphere"
center = [0.2, 0.2, 0.152]
radius = 0.05
material = { density = 3000 }
)" + jelly("slab", "[0.2, 0.2, 0.05]", "[0.3, 0.3, 0.1]", "", 2e4, 30));
  const double dx = 0.02, radius = 0.05, top = 0.1;  // the slab's undeformed top
  const double g = 9.81, max_dt = 1e-3;
  double late_speed = 0, late_frame_speed = 0, z_mid = 0, z_prev = 0;
  V3 c;
  M3 R;
  for (int f = 1; f <= 20; ++f) {
    r.world->advance_to(0.1 * f);
    r.rigid().link_pose(0, c, R);
    const V3 v = r.rigid().point_velocity(0, c);
    const double speed = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    const double frame_speed = std::abs(c[2] - z_prev) / 0.1;  // mean over the frame, what a viewer sees
    if (f == 10) z_mid = c[2];
    if (f > 10) late_speed = std::max(late_speed, speed);
    if (f > 12) late_frame_speed = std::max(late_frame_speed, frame_speed);
    z_prev = c[2];
    std::printf("t = %.1f s: ball bottom %.5f m, speed %.2e m/s, mean over the frame %.2e m/s\n", r.world->time(),
                c[2] - radius, speed, frame_speed);
  }
  // Deepest particle inside the ball: the jelly holds it up at its surface, less than a cell deep.
  auto hx = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), r.mpm().particles().x);
  double deepest = 1e30;
  for (size_t p = 0; p < hx.extent(0); ++p) {
    const double d = std::sqrt(std::pow(hx(p, 0) - c[0], 2) + std::pow(hx(p, 1) - c[1], 2) + std::pow(hx(p, 2) - c[2], 2)) - radius;
    deepest = std::min(deepest, d);
  }
  std::printf("deepest particle %.4f m inside the ball; mean drift over the last second %.2e m/s\n", -deepest,
              std::abs(c[2] - z_mid));
  EXPECT_GT(deepest, -dx) << "penetration of the jelly into the ball";
  EXPECT_LT(std::abs(c[2] - z_mid) / 1.0, 1e-3) << "the ball neither sinks nor rises";
  // Settled: from t = 1.2 s the ball moves less than 1 mm/s on average over every frame (impact
  // speed ~0.3 m/s; measured: <= 0.57 mm/s, a slow steady rise of the ball). Within a frame its substep velocity chatters about zero by a fraction of g dt, the
  // explicit coupling's signature (gravity acts for a substep before the jelly's impulse answers).
  EXPECT_LT(late_frame_speed, 1e-3) << "the ball settles";
  EXPECT_LT(late_speed, 0.5 * g * max_dt) << "substep chatter bounded by half of g dt";
  EXPECT_GT(c[2] - radius, top - 0.04) << "the ball rests on the slab, not sunk through it";
  EXPECT_LT(c[2] - radius, top + dx);
}

// A jelly block resting on a free box on the rigid ground: the ground carries both weights.
TEST(CouplingRigidMpm, BoxCarriesTheJellysWeight) {
  SceneRun r(R"(
[simulation]
duration = 1.5
fps = 10
max_dt = 1e-3
[domain]
min = [0, 0, 0]
max = [0.6, 0.6, 0.5]
boundary = "slip"
[mpm]
cell_size = 0.02
[rigid]
ground = true
[[object]]
name = "box"
solver = "rigid"
shape = "box"
center = [0.3, 0.3, 0.06]
size = [0.3, 0.3, 0.12]
material = { density = 500 }
)" + jelly("jelly", "[0.3, 0.3, 0.19]", "[0.16, 0.16, 0.12]", "", 1e5));
  const double g = 9.81;
  double m[8];
  mpm::particle_moments(ExecSpace(), r.mpm().particles(), m);
  const double m_jelly = m[0], m_box = r.rigid().model().links[0].mass;
  EXPECT_NEAR(m_box, 500 * 0.3 * 0.3 * 0.12, 1e-9);
  for (int f = 1; f <= 12; ++f) r.world->advance_to(0.1 * f);
  // Average the ground's normal force over the last 0.3 s (jelly still rings a little).
  double impulse = 0, time = 0;
  while (r.world->time() < 1.5 - 1e-9) {
    const double dt = r.world->substep(1.5 - r.world->time());
    for (const rigid::Contact& c : r.rigid().stepper().contacts())
      if (c.link_b == -1 || c.link_a == -1) impulse += c.impulse[0];
    time += dt;
  }
  const double force = impulse / time, expected = (m_box + m_jelly) * g;
  EXPECT_NEAR(force, expected, 0.02 * expected) << "box " << m_box * g << " N, jelly " << m_jelly * g << " N";
  double cm[3];
  mpm_com(r.mpm(), cm);
  EXPECT_GT(cm[2], 0.12 + 0.04) << "the jelly stays on the box";
}

namespace {
std::string arm_and_jelly(bool with_jelly, bool jelly_first) {
  const std::string header = R"(
[simulation]
duration = 1.0
fps = 10
max_dt = 1e-3
[domain]
min = [0.2, -0.5, 0.0]
max = [1.0, 0.5, 0.5]
boundary = "friction"
friction = 0.5
[mpm]
cell_size = 0.025
[rigid]
integrator = "implicit_fast"
ground = true
self_collision = false
)";
  const std::string arm = R"(
[[object]]
name = "arm"
solver = "rigid"
robot = ")" + kIiwa + R"("
gaussian_spacing = 0
[object.initial]
lbr_iiwa_joint_1 = -1.0
lbr_iiwa_joint_2 = 1.2
lbr_iiwa_joint_4 = -1.2
lbr_iiwa_joint_6 = 0.6
[object.controller]
kp = 2000
kd = 80
gravity_compensation = true
[[object.controller.keyframe]]
time = 0.1
q = { lbr_iiwa_joint_1 = -1.0 }
[[object.controller.keyframe]]
time = 0.9
q = { lbr_iiwa_joint_1 = 0.6 }
)";
  const std::string block = with_jelly ? jelly("jelly", "[0.54, -0.3, 0.08]", "[0.14, 0.14, 0.16]", "", 5e4) : "";
  return header + (jelly_first ? block + arm : arm + block);
}

// Sum over controlled joints of |tau_PD| at the current state.
double pd_effort(RigidSolver& r) {
  const rigid::ContactStepper& st = r.stepper();
  double e = 0;
  for (int d = 0; d < r.model().nv; ++d) {
    const rigid::PdController& pd = st.pd[size_t(d)];
    e += std::abs(pd.kp * (pd.q_target - r.qpos()[size_t(d)]) + pd.kd * (pd.qd_target - r.qvel()[size_t(d)]));
  }
  return e;
}
}  // namespace

// The KUKA iiwa sweeps its forearm through a jelly block: the block is pushed, and holding the
// scripted motion costs the arm's PD controller more effort than sweeping through empty space.
TEST(CouplingRigidMpm, IiwaSweepPushesJelly) {
  SceneRun with(arm_and_jelly(true, false));
  SceneRun without(arm_and_jelly(false, false));
  ASSERT_EQ(with.world->couplers().size(), 1u);
  double c0[3];
  mpm_com(with.mpm(), c0);
  // PD effort at every frame, with and without the jelly in the arm's way.
  double worst_ratio = 0, at = 0;
  for (int f = 1; f <= 10; ++f) {
    with.world->advance_to(0.1 * f);
    without.world->advance_to(0.1 * f);
    const double e1 = pd_effort(with.rigid()), e0 = pd_effort(without.rigid());
    std::printf("t = %.1f s: PD effort %.1f N m with the jelly, %.1f without\n", 0.1 * f, e1, e0);
    if (e1 / e0 > worst_ratio) {
      worst_ratio = e1 / e0;
      at = 0.1 * f;
    }
  }
  double c1[3];
  mpm_com(with.mpm(), c1);
  const double moved = std::hypot(c1[0] - c0[0], c1[1] - c0[1]);
  EXPECT_GT(moved, 0.05) << "the jelly's centre of mass moved " << moved << " m";
  EXPECT_GT(with.coupler().nodes_touched(), 1000);
  EXPECT_GT(worst_ratio, 1.2) << "largest rise of the PD effort, at t = " << at << " s";
  EXPECT_GT(at, 0.2) << "the effort rises while the arm is in the jelly, not before";
}

// Listing the objects in the other order gives bit-identical particles and joint states.
TEST(CouplingRigidMpm, ObjectOrderInTheFileDoesNotChangeTheResult) {
  SceneRun a(arm_and_jelly(true, false));
  SceneRun b(arm_and_jelly(true, true));
  a.world->advance_to(0.4);
  b.world->advance_to(0.4);
  ASSERT_EQ(a.world->steps(), b.world->steps());
  auto xa = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), a.mpm().particles().x);
  auto xb = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), b.mpm().particles().x);
  ASSERT_EQ(xa.extent(0), xb.extent(0));
  EXPECT_EQ(std::memcmp(xa.data(), xb.data(), xa.span() * sizeof(Real)), 0);
  ASSERT_EQ(a.rigid().qpos().size(), b.rigid().qpos().size());
  EXPECT_EQ(std::memcmp(a.rigid().qpos().data(), b.rigid().qpos().data(), a.rigid().qpos().size() * sizeof(double)), 0);
  EXPECT_GT(a.coupler().nodes_touched(), 0);
}

// The plan lists the coupler with its slot; without a coupler for the pair it warns instead,
// naming the objects, and says so in the JSON.
TEST(CouplingRigidMpm, PlanListsCouplerOrWarnsThatObjectsWillNotInteract) {
  const Scene s = parse_scene(arm_and_jelly(true, false), "plan_test.toml");
  const Plan p = make_plan(s, SolverRegistry::builtin());
  ASSERT_EQ(p.couplers.size(), 1u);
  EXPECT_EQ(p.couplers[0].mechanism, "sdf_impulse");
  EXPECT_EQ(p.couplers[0].slot, CouplingSlot::AfterPredict);
  EXPECT_TRUE(p.warnings.empty());
  const CouplerRegistry none;
  const Plan q = make_plan(s, SolverRegistry::builtin(), none);
  EXPECT_TRUE(q.couplers.empty());
  ASSERT_EQ(q.uncoupled.size(), 1u);
  ASSERT_EQ(q.warnings.size(), 1u);
  EXPECT_NE(q.warnings[0].find("'jelly'"), std::string::npos) << q.warnings[0];
  EXPECT_NE(q.warnings[0].find("'arm'"), std::string::npos) << q.warnings[0];
  EXPECT_NE(q.warnings[0].find("will not interact"), std::string::npos) << q.warnings[0];
  const nlohmann::json j = plan_json(s, q);
  ASSERT_EQ(j["uncoupled"].size(), 1u);
  EXPECT_EQ(j["uncoupled"][0]["first_objects"][0], "jelly");
  EXPECT_EQ(j["uncoupled"][0]["second_objects"][0], "arm");
  EXPECT_NE(plan_text(s, q).find("will not interact"), std::string::npos);
}

// summary.json says what ran: the coupler, its slot and its counters, with the impulse it gave
// the bodies equal to the momentum the ball gained from the jelly.
TEST(CouplingRigidMpm, SummaryListsTheCouplerThatRanWithItsCounters) {
  const std::string out = (std::filesystem::temp_directory_path() / "splatsim_coupling_summary").string();
  std::filesystem::remove_all(out);
  const Scene scene = parse_scene(R"(
[simulation]
duration = 0.2
fps = 10
max_dt = 1e-3
gravity = [0, 0, 0]
[domain]
min = [0, 0, 0]
max = [0.4, 0.4, 0.4]
[mpm]
cell_size = 0.025
[rigid]
ground = false
[output]
ply = false
hdf5 = false
[[object]]
name = "ball"
solver = "rigid"
shape = "sphere"
center = [0.2, 0.2, 0.3]
radius = 0.04
velocity = [0, 0, -1.5]
material = { density = 2000 }
)" + jelly("slab", "[0.2, 0.2, 0.12]", "[0.2, 0.2, 0.1]"), "summary_test.toml");
  RunOptions options;
  options.out_dir = out;
  run_scene(scene, options);
  std::ifstream in(out + "/summary.json");
  const nlohmann::json j = nlohmann::json::parse(in);
  ASSERT_EQ(j["couplers"].size(), 1u);
  const nlohmann::json& c = j["couplers"][0];
  EXPECT_EQ(c["mechanism"], "sdf_impulse");
  EXPECT_EQ(c["pair"], "mpm-rigid");
  EXPECT_EQ(c["slot"], "after_predict");
  EXPECT_GT(c["counters"]["substeps_in_contact"].get<long long>(), 10);
  EXPECT_GT(c["counters"]["node_updates"].get<long long>(), 100);
  EXPECT_EQ(c["counters"]["substeps"].get<long long>(), j["substeps"].get<long long>());
  // The ball was stopped and thrown back by the elastic jelly: an upward impulse between a fifth
  // of its initial momentum (0.54 kg x 1.5 m/s) and twice it (a perfect bounce).
  const double Jz = c["counters"]["impulse_to_bodies_Ns"][2].get<double>();
  const double p0 = 2000 * 4.0 / 3.0 * M_PI * 0.04 * 0.04 * 0.04 * 1.5;
  EXPECT_GT(Jz, 0.2 * p0);
  EXPECT_LT(Jz, 2 * p0);
  std::filesystem::remove_all(out);
}

// Broad phase: a box far from the jelly never launches the coupler's kernel (every substep skips
// it); thrown at the jelly, it launches once it is near and the two exchange momentum.
TEST(CouplingRigidMpm, FarApartObjectsNeverLaunchTheCoupler) {
  auto scene = [](const std::string& box_velocity) {
    return R"(
[simulation]
duration = 0.3
fps = 10
max_dt = 1e-3
gravity = [0, 0, 0]
[domain]
min = [0, 0, 0]
max = [2, 1, 1]
[mpm]
cell_size = 0.05
[rigid]
ground = false
[[object]]
name = "box"
solver = "rigid"
shape = "box"
center = [1.7, 0.5, 0.5]
size = [0.12, 0.2, 0.12]
velocity = )" + box_velocity + R"(
material = { density = 800 }
)" + jelly("jelly", "[0.3, 0.5, 0.5]", "[0.2, 0.2, 0.2]");
  };
  SceneRun still(scene("[0, 0, 0]"));
  still.world->advance_to(0.1);
  EXPECT_EQ(still.coupler().launches(), 0);
  EXPECT_EQ(still.coupler().launches_skipped(), still.world->steps());  // one shape, skipped every substep
  EXPECT_EQ(still.coupler().nodes_touched(), 0);
  SceneRun thrown(scene("[-5, 0, 0]"));  // reaches the jelly after about 0.25 s
  thrown.world->advance_to(0.3);
  EXPECT_GT(thrown.coupler().launches(), 0);
  EXPECT_GT(thrown.coupler().launches_skipped(), thrown.coupler().launches());
  EXPECT_GT(thrown.coupler().nodes_touched(), 0);
  EXPECT_GT(thrown.coupler().total_impulse()[0], 0.0);  // the jelly pushes the box back (+x)
}
