// Joint limits as one-sided PGS rows (SPEC §5.1, rigid/contact_limits.hpp): a pendulum swinging
// into its limit stops there without overshoot or energy gain, a slide joint rests on its
// bound, a ball joint in its cone, and MuJoCo 2.2.2 agrees on the resting angles of the same
// MJCF (its soft limits sink in by a few mrad).
#include <gtest/gtest.h>

#include "support/mujoco_reference.hpp"
#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include "rigid/contacts.hpp"
#include "rigid/dynamics.hpp"
#include "rigid/integrator.hpp"
#include "rigid/mjcf_loader.hpp"

using namespace splatsim::rigid;
using splatsim::test::Mj;

namespace {

constexpr double kPi = 3.14159265358979323846;

// One link of 1 kg on a joint at the world origin; COM 0.5 m along x (horizontal at q = 0).
ArticulationModel single(JointType t, const V3& axis, double lo, double hi) {
  ArticulationModel m;
  m.body_names = {"world", "arm"};
  m.body_link = {-1, 0};
  Link L;
  L.type = t;
  L.body = 1;
  L.axis = axis;
  L.mass = 1;
  L.com = V3{{t == JointType::Slide ? 0.0 : 0.5, 0, 0}};
  L.inertia = splatsim::diag3(1e-3, 1e-2, 1e-2);
  L.limited = true;
  L.range[0] = lo;
  L.range[1] = hi;
  m.links.push_back(L);
  m.link_names.push_back("j");
  m.timestep = 1e-3;
  m.finalize_addresses();
  return m;
}

std::string write(const std::string& name, const std::string& text) {
  const std::string p = ::testing::TempDir() + "/" + name;
  std::ofstream(p) << text;
  return p;
}

}  // namespace

// Released horizontal (q = 0), the arm swings down (+q about y) into the limit at 1 rad, short
// of the bottom (pi/2), and stays pressed there.
TEST(RigidLimits, PendulumStopsAtLimit) {
  const ArticulationModel m = single(JointType::Hinge, V3{{0, 1, 0}}, -1.0, 1.0);
  ContactStepper s(m, std::vector<CollisionShape>{});
  std::vector<double> q = m.qpos0, v(1, 0.0);
  const double e0 = kinetic_energy(m, q, v) + potential_energy(m, q);
  double qmax = -1, gain = -1e9, vlate = 0;
  int hit = -1;
  for (int k = 0; k < 3000; ++k) {
    ASSERT_TRUE(s.step(q, v));
    qmax = std::max(qmax, q[0]);
    gain = std::max(gain, kinetic_energy(m, q, v) + potential_energy(m, q) - e0);
    if (hit < 0 && q[0] > 1.0 - 1e-6) hit = k;
    if (k >= 2000) vlate = std::max(vlate, std::abs(v[0]));
  }
  std::printf("pendulum: hit the limit at step %d, overshoot %.3g rad, energy gain %.3g J, final q %.6f, |v| %.3g\n",
              hit, qmax - 1.0, gain, q[0], vlate);
  EXPECT_GT(hit, 0);
  EXPECT_LT(qmax - 1.0, 1e-3);
  EXPECT_LT(gain, 1e-6);
  EXPECT_NEAR(q[0], 1.0, 1e-3);
  EXPECT_LT(vlate, 1e-3);
  ASSERT_FALSE(s.limits().empty());
  EXPECT_EQ(s.limits()[0].side, 1);
  // At rest the limit impulse per step carries the gravity torque m g l cos(1) dt.
  EXPECT_NEAR(s.limits()[0].impulse, 9.81 * 0.5 * std::cos(1.0) * m.timestep, 1e-6);
}

// The lower bound: about -y, gravity drives q negative, into the bound at -0.5; with limits
// off the arm swings through.
TEST(RigidLimits, LowerBoundAndLimitsOff) {
  const ArticulationModel m = single(JointType::Hinge, V3{{0, -1, 0}}, -0.5, 0.5);
  ContactStepper s(m, std::vector<CollisionShape>{});
  std::vector<double> q = m.qpos0, v(1, 0.0);
  double qmin = 0;
  for (int k = 0; k < 2000; ++k) {
    ASSERT_TRUE(s.step(q, v));
    qmin = std::min(qmin, q[0]);
  }
  EXPECT_GT(qmin, -0.5 - 1e-3);
  EXPECT_NEAR(q[0], -0.5, 1e-3);
  EXPECT_EQ(s.limits().at(0).side, 0);
  ContactParams p;
  p.limits = false;
  ContactStepper free(m, std::vector<CollisionShape>{}, p);
  q = m.qpos0;
  v.assign(1, 0.0);
  for (int k = 0; k < 500; ++k) ASSERT_TRUE(free.step(q, v));
  EXPECT_LT(q[0], -1.0);  // swung past where the limit would have been
}

// A slide joint along z with a bound at -0.3: falls and rests on it.
TEST(RigidLimits, SlideRestsOnLimitUnderGravity) {
  for (PositionCorrection pc : {PositionCorrection::SplitImpulse, PositionCorrection::Baumgarte}) {
    const ArticulationModel m = single(JointType::Slide, V3{{0, 0, 1}}, -0.3, 0.3);
    ContactParams p;
    p.correction = pc;
    ContactStepper s(m, std::vector<CollisionShape>{}, p);
    std::vector<double> q = m.qpos0, v(1, 0.0);
    double qmin = 0;
    for (int k = 0; k < 2000; ++k) {
      ASSERT_TRUE(s.step(q, v));
      qmin = std::min(qmin, q[0]);
    }
    std::printf("slide: lowest %.6f, final %.6f, v %.3g\n", qmin, q[0], v[0]);
    EXPECT_GT(qmin, -0.3 - 1e-3);
    EXPECT_NEAR(q[0], -0.3, 1e-4);
    EXPECT_LT(std::abs(v[0]), 1e-6);
  }
}

// Ball joint, cone of 0.6 rad: the horizontal arm falls and is held 0.6 rad from its start.
TEST(RigidLimits, BallJointStaysInCone) {
  ArticulationModel m = single(JointType::Ball, V3{{0, 0, 1}}, 0, 0.6);
  m.links[0].inertia = splatsim::diag3(1e-3, 1e-2, 1e-2);
  ContactStepper s(m, std::vector<CollisionShape>{});
  std::vector<double> q = m.qpos0, v(3, 0.0);
  double amax = 0;
  auto angle = [&]() { return 2 * std::atan2(std::sqrt(q[1] * q[1] + q[2] * q[2] + q[3] * q[3]), std::abs(q[0])); };
  for (int k = 0; k < 3000; ++k) {
    ASSERT_TRUE(s.step(q, v));
    amax = std::max(amax, angle());
  }
  std::printf("ball cone: max angle %.6f, final %.6f (limit 0.6)\n", amax, angle());
  EXPECT_LT(amax, 0.6 + 1e-3);
  EXPECT_NEAR(angle(), 0.6, 1e-3);
  EXPECT_LT(std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]), 1e-3);
}

// The same limited hinge and ball pendulums in MJCF: MuJoCo's resting angle after 4 s (joint
// damping settles both) against ours, from our loader of the same file. MuJoCo's limits are
// soft (they sink in by ~ g (timeconst)^2): its stiffest solreflimit keeps that below 2 mrad.
TEST(RigidLimits, RestingAnglesAgreeWithMujoco) {
  const std::string path = write("limits.xml", R"(<mujoco>
  <option timestep="0.002"/>
  <worldbody>
    <body name="arm" pos="0 0 1">
      <joint name="hinge" type="hinge" axis="0 1 0" limited="true" range="-90 30" damping="0.5" solreflimit="0.004 1"/>
      <geom type="capsule" fromto="0 0 0 0.5 0 0" size="0.03" contype="0" conaffinity="0"/>
    </body>
    <body name="ball" pos="2 0 1">
      <joint name="ball" type="ball" limited="true" range="0 40" damping="0.5" solreflimit="0.004 1"/>
      <geom type="capsule" fromto="0 0 0 0.5 0 0" size="0.03" contype="0" conaffinity="0"/>
    </body>
  </worldbody></mujoco>)");
  Mj mj(path);
  ASSERT_NE(mj.m, nullptr);
  const int steps = 2000;  // 4 s
  for (int k = 0; k < steps; ++k) mj_step(mj.m, mj.d);
  const double mj_hinge = mj.d->qpos[0];
  const double* bq = mj.d->qpos + 1;
  const double mj_ball = 2 * std::atan2(std::sqrt(bq[1] * bq[1] + bq[2] * bq[2] + bq[3] * bq[3]), std::abs(bq[0]));
  const ArticulationModel m = load_mjcf(path).model;
  ASSERT_TRUE(m.links[0].limited);
  ASSERT_TRUE(m.links[1].limited);
  ContactStepper s(m);
  s.euler_implicit_damping = true;  // MuJoCo's Euler
  std::vector<double> q = m.qpos0, v(m.nv, 0.0);
  for (int k = 0; k < steps; ++k) ASSERT_TRUE(s.step(q, v));
  const double ours_ball = 2 * std::atan2(std::sqrt(q[2] * q[2] + q[3] * q[3] + q[4] * q[4]), std::abs(q[1]));
  std::printf("resting: hinge ours %.5f MuJoCo %.5f (limit %.5f); ball ours %.5f MuJoCo %.5f (limit %.5f)\n", q[0],
              mj_hinge, 30 * kPi / 180, ours_ball, mj_ball, 40 * kPi / 180);
  EXPECT_NEAR(q[0], 30 * kPi / 180, 1e-3);
  EXPECT_NEAR(ours_ball, 40 * kPi / 180, 1e-3);
  EXPECT_NEAR(q[0], mj_hinge, 2e-3);
  EXPECT_NEAR(ours_ball, mj_ball, 2e-3);
}
