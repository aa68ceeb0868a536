// Rigid-body contacts (SPEC §5.1, issue 5): boxes and spheres on the ground plane and on each
// other through Projected Gauss-Seidel in generalised coordinates (rigid/contacts.hpp): a box
// at rest, a stack of five, a drop, Coulomb sliding distance, restitution, MuJoCo's pair filters,
// and the dense and sparse factorisations agreeing.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "rigid/contacts.hpp"
#include "rigid/dynamics.hpp"
#include "common/errors.hpp"

using namespace splatsim::rigid;

namespace {

const V3 kHalf{{0.1, 0.1, 0.1}};  // 0.2 m box

// n free boxes (1 kg, 0.2 m) stacked with their centres at z0 + 0.2 i.
ArticulationModel boxes(int n, double z0, double dt = 1e-3) {
  ArticulationModel m;
  m.name = "boxes";
  m.body_names.push_back("world");
  m.body_link.push_back(-1);
  for (int i = 0; i < n; ++i) {
    Link L = free_box_link(1.0, kHalf);
    L.body = i + 1;
    m.links.push_back(L);
    m.link_names.push_back("box" + std::to_string(i));
    m.body_names.push_back("box" + std::to_string(i));
    m.body_link.push_back(i);
  }
  m.timestep = dt;
  m.finalize_addresses();
  for (int i = 0; i < n; ++i) m.qpos0[7 * i + 2] = z0 + 0.2 * i;
  return m;
}

std::vector<CollisionShape> box_shapes(int n) {
  std::vector<CollisionShape> s(n);
  for (int i = 0; i < n; ++i) {
    s[i].type = ShapeType::Box;
    s[i].link = i;
    s[i].size = kHalf;
  }
  return s;
}

double lowest_vertex(const ArticulationModel& m, const std::vector<double>& q, int link, const V3& h) {
  const std::vector<LinkState> st = forward_kinematics(m, q);
  double lo = 1e9;
  for (int i = 0; i < 8; ++i) {
    const V3 l{{(i & 1) ? h[0] : -h[0], (i & 2) ? h[1] : -h[1], (i & 4) ? h[2] : -h[2]}};
    lo = std::min(lo, (st[link].pw + st[link].Rw * l)[2]);
  }
  return lo;
}

double speed(const std::vector<double>& v, int link) {
  return std::sqrt(v[6 * link] * v[6 * link] + v[6 * link + 1] * v[6 * link + 1] + v[6 * link + 2] * v[6 * link + 2]);
}

}  // namespace

TEST(RigidContacts, BoxGroundContactPoints) {
  ArticulationModel m = boxes(1, 0.099);
  std::vector<Contact> c;
  ContactParams p;
  find_contacts(m, box_shapes(1), forward_kinematics(m, m.qpos0), p, c);
  ASSERT_EQ(c.size(), 4u);
  for (const Contact& k : c) {
    EXPECT_NEAR(k.depth, 0.001, 1e-12);
    EXPECT_NEAR(k.normal[2], 1.0, 1e-15);
    EXPECT_NEAR(std::abs(k.point[0]), 0.1, 1e-12);
  }
  // Two stacked boxes: 4 ground contacts + 4 box-box contacts with normal +z.
  ArticulationModel m2 = boxes(2, 0.1);
  find_contacts(m2, box_shapes(2), forward_kinematics(m2, m2.qpos0), p, c);
  int up = 0;
  for (const Contact& k : c)
    if (k.link_a == 0 && k.link_b == 1 && k.normal[2] < -0.999) ++up;  // from b (upper) to a
  EXPECT_EQ(up, 4);
  EXPECT_EQ(c.size(), 8u);
}

TEST(RigidContacts, PointJacobianMatchesFreeBodyVelocity) {
  ArticulationModel m = boxes(1, 0.3);
  std::vector<double> q = m.qpos0;
  q[3] = std::cos(0.3); q[4] = std::sin(0.3) * 0.6; q[5] = std::sin(0.3) * 0.8;
  const std::vector<LinkState> st = forward_kinematics(m, q);
  const double v[6] = {0.3, -0.2, 0.5, 1.0, -2.0, 0.7};  // world linear, body angular
  const V3 p{{0.05, 0.2, 0.1}};
  std::vector<double> Jp(18);
  point_jacobian(m, st, 0, p, Jp.data());
  const V3 wb{{v[3], v[4], v[5]}}, w = st[0].Rw * wb;
  const V3 expect = V3{{v[0], v[1], v[2]}} + cross(w, p - st[0].pw);
  for (int r = 0; r < 3; ++r) {
    double t = 0;
    for (int i = 0; i < 6; ++i) t += Jp[r * 6 + i] * v[i];
    EXPECT_NEAR(t, expect[r], 1e-12);
  }
}

class RigidContactsCorrection : public ::testing::TestWithParam<PositionCorrection> {};

TEST_P(RigidContactsCorrection, BoxRestsOnGround) {
  ArticulationModel m = boxes(1, 0.1);
  ContactParams p;
  p.correction = GetParam();
  ContactStepper s(m, box_shapes(1), p);
  std::vector<double> q = m.qpos0, v(m.nv, 0.0);
  double drift = 0, vmax = 0;
  for (int k = 0; k < 10000; ++k) {  // 10 s at 1 ms
    ASSERT_TRUE(s.step(q, v));
    for (int i = 0; i < 3; ++i) drift = std::max(drift, std::abs(q[i] - m.qpos0[i]));
    if (k >= 1000) vmax = std::max(vmax, speed(v, 0));
  }
  std::printf("resting box: drift %.3g m, speed %.3g m/s, %d PGS sweeps\n", drift, vmax, s.last_iterations());
  EXPECT_LT(drift, 1e-3);
  EXPECT_LT(vmax, 1e-3);
}

TEST(RigidContacts, StackOfFiveStands) {
  ArticulationModel m = boxes(5, 0.1);
  ContactStepper s(m, box_shapes(5));  // default: 50 sweeps, warm-started
  std::vector<double> q = m.qpos0, v(m.nv, 0.0);
  double drift = 0, zerr = 0;
  for (int k = 0; k < 5000; ++k) {  // 5 s
    ASSERT_TRUE(s.step(q, v));
    drift = std::max(drift, std::hypot(q[7 * 4] - m.qpos0[7 * 4], q[7 * 4 + 1] - m.qpos0[7 * 4 + 1]));
    for (int i = 0; i < 5; ++i) zerr = std::max(zerr, std::abs(q[7 * i + 2] - m.qpos0[7 * i + 2]));
  }
  std::printf("stack of 5: top drift %.3g m, worst height change %.3g m, %zu contacts\n", drift, zerr,
              s.contacts().size());
  EXPECT_LT(drift, 5e-3);
  EXPECT_LT(zerr, 5e-3);  // none fell
  for (int i = 0; i < 5; ++i) EXPECT_GT(q[7 * i + 3], 0.999);  // upright (quaternion w)
}

TEST_P(RigidContactsCorrection, DroppedBoxComesToRest) {
  ArticulationModel m = boxes(1, 0.6);  // bottom face 0.5 m above the ground
  ContactParams p;
  p.correction = GetParam();
  ContactStepper s(m, box_shapes(1), p);
  std::vector<double> q = m.qpos0, v(m.nv, 0.0);
  double pen = 0;
  for (int k = 0; k < 3000; ++k) {
    ASSERT_TRUE(s.step(q, v));
    pen = std::max(pen, -lowest_vertex(m, q, 0, kHalf));
  }
  std::printf("drop: max penetration %.3g m, final z %.6f, speed %.3g\n", pen, q[2], speed(v, 0));
  EXPECT_LT(pen, 2e-3);
  EXPECT_NEAR(q[2], 0.1, 2e-3);
  EXPECT_LT(speed(v, 0), 1e-3);
}

// Position correction pushes out a box started 5 mm into the ground.
TEST_P(RigidContactsCorrection, InitialPenetrationResolved) {
  ArticulationModel m = boxes(1, 0.095);
  ContactParams p;
  p.correction = GetParam();
  ContactStepper s(m, box_shapes(1), p);
  std::vector<double> q = m.qpos0, v(m.nv, 0.0);
  double zmax = 0;
  for (int k = 0; k < 1000; ++k) {
    ASSERT_TRUE(s.step(q, v));
    zmax = std::max(zmax, q[2]);
  }
  std::printf("initial 5 mm penetration: final z %.6f, max z %.6f, speed %.3g\n", q[2], zmax, speed(v, 0));
  EXPECT_NEAR(q[2], 0.1, 2e-4);  // within slop
  // Split impulse does not keep the push-out velocity; Baumgarte does (the box hops ~4 cm
  // with erp = 0.2), which is why split impulse is the default.
  if (GetParam() == PositionCorrection::SplitImpulse) EXPECT_LT(zmax, 0.1 + 1e-3);
  else EXPECT_GT(zmax, 0.1 + 1e-3);
  EXPECT_LT(speed(v, 0), 1e-3);
}

INSTANTIATE_TEST_SUITE_P(Both, RigidContactsCorrection,
                         ::testing::Values(PositionCorrection::SplitImpulse, PositionCorrection::Baumgarte));

TEST(RigidContacts, CoulombSlidingDistance) {
  ArticulationModel m = boxes(1, 0.1);
  ContactParams p;
  p.friction = 0.5;
  ContactStepper s(m, box_shapes(1), p);
  std::vector<double> q = m.qpos0, v(m.nv, 0.0);
  v[0] = 1.0;
  int k = 0;
  for (; k < 2000 && (k < 10 || speed(v, 0) > 1e-6); ++k) ASSERT_TRUE(s.step(q, v));
  const double d = q[0] - m.qpos0[0], expect = 1.0 / (2 * 0.5 * 9.81);
  std::printf("sliding: %.5f m in %d steps, v^2/(2 mu g) = %.5f\n", d, k, expect);
  EXPECT_NEAR(d, expect, 0.1 * expect);
  EXPECT_LT(speed(v, 0), 1e-3);
}

TEST(RigidContacts, SphereRestitution) {
  ArticulationModel m = boxes(1, 1.1);  // sphere of radius 0.1 falling 1 m
  std::vector<CollisionShape> sh(1);
  sh[0].type = ShapeType::Sphere;
  sh[0].size = V3{{0.1, 0, 0}};
  ContactParams p;
  p.restitution = 0.5;
  ContactStepper s(m, sh, p);
  std::vector<double> q = m.qpos0, v(m.nv, 0.0);
  bool bounced = false;
  double apex = 0;
  for (int k = 0; k < 1500; ++k) {
    ASSERT_TRUE(s.step(q, v));
    if (v[2] > 0) bounced = true;
    if (bounced) apex = std::max(apex, q[2] - 0.1);
  }
  std::printf("restitution 0.5: apex %.4f m (expect 0.25)\n", apex);
  EXPECT_NEAR(apex, 0.25, 0.025);
}

// A box dropped tilted onto another box (box-box contact off the face centre) settles on it
// without sinking in; a sphere resting on a box stays put.
TEST(RigidContacts, TiltedBoxOnBoxAndSphereOnBox) {
  ArticulationModel m = boxes(2, 0.1);
  m.qpos0[7 + 2] = 0.35;
  m.qpos0[7 + 0] = 0.03;
  m.qpos0[7 + 3] = std::cos(0.05); m.qpos0[7 + 4] = std::sin(0.05);  // 0.1 rad about x
  ContactStepper s(m, box_shapes(2));
  std::vector<double> q = m.qpos0, v(m.nv, 0.0);
  for (int k = 0; k < 3000; ++k) ASSERT_TRUE(s.step(q, v));
  std::printf("tilted box on box: z %.5f, w %.6f, speed %.3g\n", q[7 + 2], q[7 + 3], speed(v, 1));
  EXPECT_NEAR(q[7 + 2], 0.3, 2e-3);
  EXPECT_GT(q[7 + 3], 0.9999);  // landed flat
  EXPECT_LT(speed(v, 1), 1e-3);

  std::vector<CollisionShape> sh = box_shapes(2);
  sh[1].type = ShapeType::Sphere;
  sh[1].size = V3{{0.05, 0, 0}};
  ArticulationModel m2 = boxes(2, 0.1);
  m2.qpos0[7 + 2] = 0.25;
  ContactStepper s2(m2, sh);
  q = m2.qpos0;
  v.assign(m2.nv, 0.0);
  for (int k = 0; k < 2000; ++k) ASSERT_TRUE(s2.step(q, v));
  std::printf("sphere on box: z %.6f\n", q[7 + 2]);
  EXPECT_NEAR(q[7 + 2], 0.25, 1e-3);
  EXPECT_LT(speed(v, 1), 1e-3);
}

// MuJoCo's pair filters: shapes on a parent and its child body (a hinge between them) do not
// collide unless filter_parent is off; a body welded to its parent (no joint) counts as the
// parent; contype/conaffinity that do not meet, and excluded body pairs, never collide.
TEST(RigidContacts, PairFilters) {
  ArticulationModel m;
  m.body_names = {"world", "base", "arm", "tip", "other"};
  m.body_link = {-1, 0, 1, 2, 3};
  Link base = free_box_link(1.0, kHalf);
  base.body = 1;
  Link arm;
  arm.type = JointType::Hinge;
  arm.parent = 0;
  arm.body = 2;
  arm.mass = 1;
  arm.inertia = box_inertia(1.0, kHalf);
  Link tip = arm;  // welded to the arm
  tip.type = JointType::Fixed;
  tip.parent = 1;
  tip.body = 3;
  Link other = base;
  other.body = 4;
  m.links = {base, arm, tip, other};
  m.link_names = {"base", "arm", "tip", "other"};
  m.finalize_addresses();
  std::vector<CollisionShape> s = box_shapes(4);
  auto pairs = [&](const ContactParams& p) {
    std::vector<std::pair<int, int>> out;
    for (const auto& pr : collision_pairs(m, s, p)) out.push_back({pr[0], pr[1]});
    return out;
  };
  ContactParams p;
  // base-arm: parent/child; arm-tip: one weld body; base-tip: tip's weld (arm) is base's child.
  EXPECT_EQ(pairs(p), (std::vector<std::pair<int, int>>{{0, 3}, {1, 3}, {2, 3}}));
  p.filter_parent = false;
  EXPECT_EQ(pairs(p), (std::vector<std::pair<int, int>>{{0, 1}, {0, 2}, {0, 3}, {1, 3}, {2, 3}}));
  p.filter_parent = true;
  s[3].contype = 2;
  s[3].conaffinity = 2;  // meets nobody (the others have contype = conaffinity = 1)
  EXPECT_TRUE(pairs(p).empty());
  s[3].conaffinity = 1;  // the others' contype 1 meets its conaffinity 1
  EXPECT_EQ(pairs(p).size(), 3u);
  m.contact_excludes.push_back({4, 2});
  EXPECT_EQ(pairs(p), (std::vector<std::pair<int, int>>{{0, 3}, {2, 3}}));
  s[0].link = 7;
  EXPECT_THROW(collision_pairs(m, s, p), splatsim::InputError);
}

// The sparse (LTDL) and dense (LDL^T) factorisations drive the same contact solve: a stack of
// three boxes, one tilted, agrees to round-off over 300 steps.
TEST(RigidContacts, DenseAndSparseFactorisationsAgree) {
  ArticulationModel m = boxes(3, 0.12);
  m.qpos0[7 + 3] = std::cos(0.1);
  m.qpos0[7 + 4] = std::sin(0.1);
  ContactStepper sparse(m, box_shapes(3)), dense(m, box_shapes(3));
  dense.dense = true;
  std::vector<double> q1 = m.qpos0, v1(m.nv, 0.0), q2 = q1, v2 = v1;
  double diff = 0;
  for (int k = 0; k < 300; ++k) {
    ASSERT_TRUE(sparse.step(q1, v1));
    ASSERT_TRUE(dense.step(q2, v2));
    for (int i = 0; i < m.nq; ++i) diff = std::max(diff, std::abs(q1[i] - q2[i]));
  }
  std::printf("dense vs sparse: max |dq| %.3g over 300 steps, %zu contacts\n", diff, sparse.contacts().size());
  EXPECT_LT(diff, 1e-9);
  EXPECT_GT(sparse.contacts().size(), 4u);
}
