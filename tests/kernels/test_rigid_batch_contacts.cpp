// Ground contacts in the ArticulationBatch kernel (kernels/rigid/ground_contacts.hpp):
//  - 32 free boxes, spheres and capsules dropped from different heights and tilts come to rest
//    on the floor (height = the half extent / radius on which they rest within 1 mm, speeds
//    below 1 mm/s) and never sink deeper than 2 mm on the way;
//  - the kernel reproduces the host ContactStepper (same model, state, parameters, PGS
//    iterations) for a sphere, a capsule, a box and an iiwa arm pressing a tip sphere into the
//    floor under PD, over 1 s (0.5 s for the arm): within 1e-9 (bit for bit on the host
//    backends with semi-implicit Euler; implicit-fast differs by rounding in the free velocity,
//    bounded by 1e-9 too);
//  - a sliding box stops within 1% of v^2 / (2 mu g), along its initial direction (the friction
//    disc, not a pyramid);
//  - the KUKA iiwa's mesh shapes are skipped and counted (or rejected with reject_unsupported);
//  - instances that touch nothing are bit-identical to the contact-free batch; overflow of
//    max_contacts is counted; bad settings are InputErrors.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "common/errors.hpp"
#include "rigid/batch.hpp"
#include "rigid/contacts.hpp"
#include "rigid/urdf_loader.hpp"
#include "support/rigid_batch_support.hpp"

using namespace splatsim;
using namespace splatsim::rigid;
using splatsim::test::TestExecSpace;
using Batch = ArticulationBatch<TestExecSpace>;

namespace {

using test::iiwa;
using test::kRobots;
constexpr double kBitTol = test::kBatchTol;  // GPUs may contract multiply-adds

// One free body with one shape, origin at its centre of mass.
ArticulationModel free_body(ShapeType type, const V3& size, double mass, const char* name) {
  ArticulationModel m;
  m.name = name;
  Link L;
  L.type = JointType::Free;
  L.body = 1;
  L.mass = mass;
  const double r = size[0];
  switch (type) {
    case ShapeType::Sphere: L.inertia = diag3(0.4 * mass * r * r, 0.4 * mass * r * r, 0.4 * mass * r * r); break;
    case ShapeType::Box: L.inertia = box_inertia(mass, size); break;
    default: {  // capsule ~ cylinder of length 2 (h + r)
      const double l = 2 * (size[1] + r), ix = mass * (3 * r * r + l * l) / 12;
      L.inertia = diag3(ix, ix, 0.5 * mass * r * r);
    }
  }
  m.links = {L};
  m.link_names = {"body"};
  m.body_names = {"world", "body"};
  m.body_link = {-1, 0};
  m.finalize_addresses();
  CollisionShape s;
  s.type = type;
  s.link = 0;
  s.size = size;
  m.shapes = {s};
  m.timestep = 0.002;
  return m;
}

const V3 kSphere{{0.1, 0, 0}}, kCapsule{{0.05, 0.15, 0}}, kBox{{0.15, 0.1, 0.05}};

std::vector<double> free_state(const V3& x, const double quat[4]) {
  return {x[0], x[1], x[2], quat[0], quat[1], quat[2], quat[3]};
}

void random_quat(std::mt19937_64& rng, double q[4]) {
  std::normal_distribution<double> n(0, 1);
  double s = 0;
  for (int k = 0; k < 4; ++k) { q[k] = n(rng); s += q[k] * q[k]; }
  s = std::sqrt(s);
  for (int k = 0; k < 4; ++k) q[k] /= s;
}

// World points of a free body's shape: the lowest z of its surface.
double lowest_point(ShapeType t, const V3& size, const std::vector<double>& q) {
  const M3 R = quat_to_mat(q.data() + 3);
  const V3 c{{q[0], q[1], q[2]}};
  switch (t) {
    case ShapeType::Sphere: return c[2] - size[0];
    case ShapeType::Capsule: {
      const double az = size[1] * R(2, 2);
      return std::min(c[2] - az, c[2] + az) - size[0];
    }
    default: {
      double z = 1e30;
      for (int i = 0; i < 8; ++i) {
        const V3 l{{(i & 1) ? size[0] : -size[0], (i & 2) ? size[1] : -size[1], (i & 4) ? size[2] : -size[2]}};
        z = std::min(z, (c + R * l)[2]);
      }
      return z;
    }
  }
}

double max_abs_diff(const std::vector<double>& a, const std::vector<double>& b) {
  EXPECT_EQ(a.size(), b.size());
  double e = 0;
  for (std::size_t k = 0; k < a.size() && k < b.size(); ++k) e = std::max(e, std::abs(a[k] - b[k]));
  return e;
}

ContactParams host_params() {
  ContactParams p;
  p.limits = false;  // the kernel has no joint-limit rows
  return p;
}

}  // namespace

// (1) 32 bodies dropped from 0.05-1.0 m with random tilts; 4 s, one step per call so the
// deepest penetration of the whole fall is seen.
TEST(RigidBatchContacts, DroppedBodiesComeToRest) {
  const ArticulationModel sphere = free_body(ShapeType::Sphere, kSphere, 1.0, "sphere");
  // A capsule that tips over picks up a small spin about its axis (ContactStepper does the same,
  // bit for bit) and, with no rolling resistance, rolls on at 0.5-8 mm/s forever; a little joint
  // damping (0.01 N s/m, N m s/rad: 1.4% of its weight at 1 m/s) lets it come to rest.
  ArticulationModel capsule = free_body(ShapeType::Capsule, kCapsule, 0.7, "capsule");
  capsule.links[0].damping = 0.01;
  const ArticulationModel box = free_body(ShapeType::Box, kBox, 2.0, "box");
  const std::vector<const ArticulationModel*> models = {&sphere, &capsule, &box};
  const ShapeType types[3] = {ShapeType::Sphere, ShapeType::Capsule, ShapeType::Box};
  const V3 sizes[3] = {kSphere, kCapsule, kBox};
  const std::vector<int> counts = {10, 11, 11};
  for (Integrator integ : {Integrator::SemiImplicitEuler, Integrator::ImplicitFast}) {
    SCOPED_TRACE(integ == Integrator::ImplicitFast ? "ImplicitFast" : "SemiImplicitEuler");
    Batch b(models, counts, integ);
    b.enable_ground_contacts();
    ASSERT_EQ(b.ground_shapes_report()[2].used, 1);
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<double> u01(0, 1);
    for (int i = 0; i < b.size(); ++i) {
      double q[4];
      random_quat(rng, q);
      const int k = b.model_of(i);
      std::vector<double> s = free_state(V3{{0, 0, 1}}, q);
      s[2] += 0.05 + 0.95 * u01(rng) - lowest_point(types[k], sizes[k], s);  // lowest point 5 cm - 1 m up
      b.set_state(i, s, std::vector<double>(6, 0.0));
    }
    const int steps = 2000;
    std::vector<double> deepest(b.size(), 0.0);
    int touched = 0;
    for (int s = 0; s < steps; ++s) {
      ASSERT_TRUE(b.step(1).ok());
      for (int i = 0; i < b.size(); ++i) {
        const int k = b.model_of(i);
        deepest[i] = std::min(deepest[i], lowest_point(types[k], sizes[k], b.qpos(i)));
      }
    }
    double worst = 0, worst_h = 0, worst_v = 0;
    for (int i = 0; i < b.size(); ++i) {
      SCOPED_TRACE("instance " + std::to_string(i));
      const int k = b.model_of(i);
      const std::vector<double> q = b.qpos(i), v = b.qvel(i);
      touched += b.ground_contacts(i) > 0;
      EXPECT_GT(deepest[i], -2e-3);
      worst = std::min(worst, deepest[i]);
      // Rest height: the half extent along the body axis that points up (box), else the radius.
      double h = sizes[k][0];
      if (types[k] == ShapeType::Box) {
        const M3 R = quat_to_mat(q.data() + 3);
        int up = 0;
        for (int a = 1; a < 3; ++a)
          if (std::abs(R(2, a)) > std::abs(R(2, up))) up = a;
        h = sizes[k][up];
        EXPECT_GT(std::abs(R(2, up)), 1 - 1e-4);  // flat on a face
      } else if (types[k] == ShapeType::Capsule) {
        EXPECT_LT(std::abs(quat_to_mat(q.data() + 3)(2, 2)), 1e-2);  // lying on its side
      }
      EXPECT_NEAR(q[2], h, 1e-3);
      worst_h = std::max(worst_h, std::abs(q[2] - h));
      const double bound = norm(sizes[k]) + (types[k] == ShapeType::Capsule ? sizes[k][0] : 0.0);
      const double lin = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
      const double ang = std::sqrt(v[3] * v[3] + v[4] * v[4] + v[5] * v[5]) * bound;
      EXPECT_LT(lin, 1e-3);
      EXPECT_LT(ang, 1e-3);
      worst_v = std::max(worst_v, std::max(lin, ang));
    }
    EXPECT_EQ(touched, b.size());
    EXPECT_EQ(b.ground_contacts_dropped_total(), 0);
    std::printf("[ drop ] deepest penetration %.3e m, worst rest-height error %.3e m, worst speed %.3e m/s\n",
                -worst, worst_h, worst_v);
  }
}

// (2) The same sphere / capsule / box against the host ContactStepper, 500 steps (1 s).
TEST(RigidBatchContacts, AgreesWithContactStepper) {
  struct Body {
    ShapeType type;
    V3 size;
    double mass;
    const char* name;
  };
  const Body bodies[] = {{ShapeType::Sphere, kSphere, 1.0, "sphere"},
                         {ShapeType::Capsule, kCapsule, 0.7, "capsule"},
                         {ShapeType::Box, kBox, 2.0, "box"}};
  for (const Body& bd : bodies)
    for (Integrator integ : {Integrator::SemiImplicitEuler, Integrator::ImplicitFast})
      for (PositionCorrection corr : {PositionCorrection::SplitImpulse, PositionCorrection::Baumgarte}) {
        SCOPED_TRACE(std::string(bd.name) + (integ == Integrator::ImplicitFast ? " ImplicitFast" : " SemiImplicitEuler") +
                     (corr == PositionCorrection::Baumgarte ? " Baumgarte" : " SplitImpulse"));
        const ArticulationModel m = free_body(bd.type, bd.size, bd.mass, bd.name);
        ContactParams hp = host_params();
        hp.correction = corr;
        hp.iterations = 30;
        ContactStepper ref(m, hp);
        ref.integrator = integ;
        Batch b(m, 3, integ);
        b.enable_ground_contacts(batch_contact_params(hp));
        // Tilted, spinning, moving sideways: lands on an end / corner, tips over, rolls or slides.
        const double quat[4] = {std::cos(0.3), std::sin(0.3) * 0.6, std::sin(0.3) * 0.8, 0};
        std::vector<double> q0 = free_state(V3{{0.1, -0.2, 0.35}}, quat), v0 = {0.4, -0.3, 0.0, 1.5, -0.7, 2.0};
        for (int i = 0; i < 3; ++i) b.set_state(i, q0, v0);
        std::vector<double> q = q0, v = v0;
        double diff = 0;
        int contact_steps = 0, iters = 0;
        for (int s = 0; s < 500; ++s) {
          ASSERT_TRUE(ref.step(q, v));
          ASSERT_TRUE(b.step(1).ok());
          for (int i = 0; i < 3; ++i) diff = std::max(diff, std::max(max_abs_diff(b.qpos(i), q), max_abs_diff(b.qvel(i), v)));
          ASSERT_EQ(b.ground_contacts(1), static_cast<int>(ref.contacts().size())) << "step " << s;
          ASSERT_EQ(b.ground_contact_iterations(1), ref.last_iterations()) << "step " << s;
          if (s % 25 == 0) {  // the contacts themselves: points, depths, impulses
            const std::vector<Contact> cs = b.ground_contact_list(1);
            ASSERT_EQ(cs.size(), ref.contacts().size());
            for (std::size_t k = 0; k < cs.size(); ++k) {
              const Contact& h = ref.contacts()[k];
              EXPECT_LE(norm(cs[k].point - h.point), 1e-9);
              EXPECT_NEAR(cs[k].depth, h.depth, 1e-9);
              for (int e = 0; e < 3; ++e) EXPECT_NEAR(cs[k].impulse[e], h.impulse[e], 1e-9);
            }
          }
          contact_steps += !ref.contacts().empty();
          iters = std::max(iters, ref.last_iterations());
        }
        EXPECT_GT(contact_steps, 300);  // lands after ~0.2 s and stays
        EXPECT_LT(diff, 1e-9);
        if (test::kBatchOnHost && integ == Integrator::SemiImplicitEuler) EXPECT_EQ(diff, 0.0);  // same operations
        std::printf("[ agree ] %-8s %-18s %-13s max |diff| %.3e over 500 steps (%d with contacts, <= %d sweeps)\n",
                    bd.name, integ == Integrator::ImplicitFast ? "ImplicitFast" : "SemiImplicitEuler",
                    corr == PositionCorrection::Baumgarte ? "Baumgarte" : "SplitImpulse", diff, contact_steps, iters);
      }
}

// (3) A box resting on a face, launched at 2 m/s along (0.6, 0.8): it slides v^2 / (2 mu g)
// (0.40775 m for mu = 0.5) along that direction and stops.
TEST(RigidBatchContacts, SlidingBoxStopsAtCoulombDistance) {
  const ArticulationModel m = free_body(ShapeType::Box, V3{{0.2, 0.15, 0.1}}, 2.0, "slider");
  for (Integrator integ : {Integrator::SemiImplicitEuler, Integrator::ImplicitFast}) {
    Batch b(m, 2, integ);
    BatchContactParams p;
    p.friction = 0.5;
    b.enable_ground_contacts(p);
    const double quat[4] = {1, 0, 0, 0};
    for (int i = 0; i < 2; ++i)
      b.set_state(i, free_state(V3{{0, 0, 0.1}}, quat), {i == 0 ? 1.2 : 2.0, i == 0 ? 1.6 : 0.0, 0, 0, 0, 0});
    ASSERT_TRUE(b.step(1000).ok());  // 2 s; stops after v / (mu g) = 0.41 s
    const double g = 9.81, mu = 0.5, v0 = 2.0, expect = v0 * v0 / (2 * mu * g);
    for (int i = 0; i < 2; ++i) {
      const std::vector<double> q = b.qpos(i), v = b.qvel(i);
      const double d = std::hypot(q[0], q[1]);
      EXPECT_NEAR(d, expect, 0.01 * expect) << "instance " << i;
      const double dir[2] = {i == 0 ? 0.6 : 1.0, i == 0 ? 0.8 : 0.0};
      // Sideways drift. Along x it is zero; along the diagonal it is ContactStepper's too (the
      // kernel is bit-identical to it): each tangent row is updated with its own W (W_t1 != W_t2 for
      // a box corner) before the disc clamp, which biases the friction direction: 35 mm over 0.41 m
      // (4.9 deg) here, with no yaw. Bounded, not hidden.
      const double lateral = std::abs(q[0] * dir[1] - q[1] * dir[0]);
      if (i == 1) EXPECT_LT(lateral, 1e-6);
      else EXPECT_LT(lateral, 0.1 * d);
      EXPECT_LT(std::abs(q[6]), 1e-6);  // no yaw
      EXPECT_NEAR(q[2], 0.1, 1e-3);
      EXPECT_LT(std::hypot(v[0], v[1]), 1e-4);
      EXPECT_EQ(b.ground_contacts(i), 4);
      std::printf("[ slide ] %s instance %d: distance %.5f m, expected %.5f m (%+.3f%%), sideways %.2e m\n",
                  integ == Integrator::ImplicitFast ? "ImplicitFast" : "SemiImplicitEuler", i, d, expect,
                  100 * (d - expect) / expect, lateral);
    }
  }
}

// (4) The iiwa URDF: its collision shapes are meshes, which the kernel does not support.
TEST(RigidBatchContacts, IiwaMeshShapesSkippedAndCounted) {
  const ArticulationModel& arm = iiwa();
  int meshes = 0;
  for (const CollisionShape& s : arm.shapes) meshes += s.type == ShapeType::Mesh && s.link >= 0;
  ASSERT_GT(meshes, 0);
  {  // rejected on request, with a message naming the problem
    Batch b(arm, 2, Integrator::ImplicitFast);
    BatchContactParams p;
    p.reject_unsupported = true;
    try {
      b.enable_ground_contacts(p);
      ADD_FAILURE() << "mesh shapes accepted";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("mesh"), std::string::npos) << e.what();
    }
    EXPECT_FALSE(b.ground_contacts_enabled());
  }
  // Skipped and counted: the arm steps exactly as without contacts, next to spheres that land.
  const ArticulationModel sphere = free_body(ShapeType::Sphere, kSphere, 1.0, "sphere");
  Batch with({&arm, &sphere}, {3, 2}, Integrator::ImplicitFast), without({&arm, &sphere}, {3, 2}, Integrator::ImplicitFast);
  with.enable_ground_contacts();
  EXPECT_EQ(with.ground_shapes_report()[0].meshes_skipped, meshes);
  EXPECT_EQ(with.ground_shapes_report()[0].used, 0);
  EXPECT_EQ(with.ground_shapes_report()[1].used, 1);
  EXPECT_EQ(with.ground_meshes_skipped(), meshes);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int i = 0; i < 5; ++i) {
    std::vector<double> q = with.qpos(i), v(with.instance(i).nv, 0.0);
    if (i < 3) {
      for (double& x : q) x = u(rng);
      for (double& x : v) x = u(rng);
      std::vector<PdController> pd(arm.nv);
      for (PdController& c : pd) { c.q_target = 0.5 * u(rng); c.kp = 300; c.kd = 10; }
      with.set_pd(i, pd);
      without.set_pd(i, pd);
    } else {
      q[2] = 0.5;
    }
    with.set_state(i, q, v);
    without.set_state(i, q, v);
  }
  ASSERT_TRUE(with.step(300).ok());
  ASSERT_TRUE(without.step(300).ok());
  for (int i = 0; i < 3; ++i) {
    EXPECT_LE(max_abs_diff(with.qpos(i), without.qpos(i)), kBitTol);
    EXPECT_LE(max_abs_diff(with.qvel(i), without.qvel(i)), kBitTol);
    EXPECT_EQ(with.ground_contacts(i), 0);
  }
  for (int i = 3; i < 5; ++i) {
    EXPECT_NEAR(with.qpos(i)[2], kSphere[0], 1e-3);  // landed and rests
    EXPECT_LT(without.qpos(i)[2], -1.0);             // fell through
    EXPECT_EQ(with.ground_contacts(i), 1);
  }
}

// (4b) The same arm with a supported shape: a sphere on its last link, pressed into the floor by
// stiff PD on the shoulder. Every joint's column enters the rows; against ContactStepper.
TEST(RigidBatchContacts, IiwaTipSphereAgreesWithContactStepper) {
  ArticulationModel arm = iiwa();
  arm.shapes.clear();
  CollisionShape tip;
  tip.type = ShapeType::Sphere;
  tip.link = arm.nlinks() - 1;
  tip.size = V3{{0.06, 0, 0}};
  arm.shapes.push_back(tip);
  std::vector<double> q0 = arm.qpos0;
  std::vector<PdController> pd(arm.nv);
  int hinge = 0;
  for (const Link& L : arm.links) {
    if (L.type != JointType::Hinge) continue;
    PdController& c = pd[L.dadr];
    if (hinge == 1 || hinge == 3) {  // shoulder past horizontal: the tip into the floor (heavy
      c.kp = 400;                    // links only: explicit PD on the light wrist links would be
      c.kd = 20;                     // unstable with semi-implicit Euler)
      c.q_target = hinge == 1 ? 2.0 : -0.3;
    }
    q0[L.qadr] = hinge == 1 ? 1.2 : 0.0;
    ++hinge;
  }
  for (Integrator integ : {Integrator::SemiImplicitEuler, Integrator::ImplicitFast}) {
    SCOPED_TRACE(integ == Integrator::ImplicitFast ? "ImplicitFast" : "SemiImplicitEuler");
    ContactStepper ref(arm, host_params());
    ref.integrator = integ;
    ref.pd = pd;
    Batch b(arm, 2, integ);
    b.enable_ground_contacts(batch_contact_params(host_params()));
    for (int i = 0; i < 2; ++i) {
      b.set_state(i, q0, std::vector<double>(arm.nv, 0.0));
      b.set_pd(i, pd);
    }
    std::vector<double> q = q0, v(arm.nv, 0.0);
    double diff = 0, deepest = 0;
    int contact_steps = 0;
    for (int s = 0; s < 250; ++s) {
      ASSERT_TRUE(ref.step(q, v));
      const BatchStepResult r = b.step(1);
      ASSERT_TRUE(r.ok()) << batch_failure_message(r, b.layout());
      diff = std::max(diff, std::max(max_abs_diff(b.qpos(1), q), max_abs_diff(b.qvel(1), v)));
      ASSERT_EQ(b.ground_contacts(1), static_cast<int>(ref.contacts().size())) << "step " << s;
      contact_steps += !ref.contacts().empty();
      const std::vector<LinkState> st = forward_kinematics(arm, b.qpos(1));
      const double z = (st[tip.link].pw + st[tip.link].Rw * tip.pos)[2] - tip.size[0];
      deepest = std::min(deepest, z);
    }
    EXPECT_GT(contact_steps, 100);
    EXPECT_GT(deepest, -2e-3);
    EXPECT_LT(diff, 1e-9);
    if (test::kBatchOnHost && integ == Integrator::SemiImplicitEuler) EXPECT_EQ(diff, 0.0);
    std::printf("[ iiwa tip ] %s: max |diff| %.3e over 250 steps (%d with contact), deepest %.3e m\n",
                integ == Integrator::ImplicitFast ? "ImplicitFast" : "SemiImplicitEuler", diff, contact_steps, -deepest);
  }
}

// (5) Instances that never reach the floor are bit-identical to the contact-free batch; those
// that do are not (and differ from free fall).
TEST(RigidBatchContacts, InstancesWithoutContactMatchContactFreeBatch) {
  const ArticulationModel sphere = free_body(ShapeType::Sphere, kSphere, 1.0, "sphere");
  const ArticulationModel box = free_body(ShapeType::Box, kBox, 2.0, "box");
  for (Integrator integ : {Integrator::SemiImplicitEuler, Integrator::ImplicitFast})
    for (bool dense : {false, true}) {
      Batch with({&sphere, &box}, {4, 4}, integ), without({&sphere, &box}, {4, 4}, integ);
      with.dense = without.dense = dense;
      with.enable_ground_contacts();
      std::mt19937_64 rng(11);
      std::uniform_real_distribution<double> u(-1, 1);
      for (int i = 0; i < 8; ++i) {
        double quat[4];
        random_quat(rng, quat);
        const bool high = i % 2 == 0;
        const std::vector<double> q = free_state(V3{{u(rng), u(rng), high ? 50.0 : 0.4}}, quat);
        const std::vector<double> v = {u(rng), u(rng), u(rng), u(rng), u(rng), u(rng)};
        with.set_state(i, q, v);
        without.set_state(i, q, v);
      }
      ASSERT_TRUE(with.step(250).ok());  // 0.5 s: the high ones fall ~1.2 m
      ASSERT_TRUE(without.step(250).ok());
      for (int i = 0; i < 8; ++i) {
        const double dq = max_abs_diff(with.qpos(i), without.qpos(i)), dv = max_abs_diff(with.qvel(i), without.qvel(i));
        if (i % 2 == 0) {
          EXPECT_LE(dq, kBitTol) << "instance " << i;
          EXPECT_LE(dv, kBitTol) << "instance " << i;
          EXPECT_EQ(with.ground_contacts(i), 0);
        } else {
          EXPECT_GT(dq, 0.1) << "instance " << i;  // held by the floor
          EXPECT_GT(with.qpos(i)[2], 0.0);
        }
      }
    }
}

// max_contacts: a bar of three boxes on one link, tilted about y so that its left box is the
// highest, has 12 corners within the margin; with room for 8 the left box's four are dropped
// (the deepest kept) and counted; the impulses still carry its weight and the bar comes to rest.
TEST(RigidBatchContacts, OverflowCountedDeepestKept) {
  ArticulationModel bar = free_body(ShapeType::Box, V3{{0.1, 0.1, 0.05}}, 3.0, "bar");
  bar.links[0].inertia = box_inertia(3.0, V3{{0.3, 0.1, 0.05}});
  CollisionShape s = bar.shapes[0];
  s.pos = V3{{-0.2, 0, 0}};
  bar.shapes.insert(bar.shapes.begin(), s);  // the left box first: its corners come first
  s.pos = V3{{0.2, 0, 0}};
  bar.shapes.push_back(s);
  Batch b(bar, 1, Integrator::SemiImplicitEuler);
  BatchContactParams p;
  p.max_contacts = 8;
  b.enable_ground_contacts(p);
  const double a = 0.004;  // left end 2.4 mm higher than the right one
  const double quat[4] = {std::cos(a / 2), 0, std::sin(a / 2), 0};
  std::vector<double> q0 = free_state(V3{{0, 0, 0.05}}, quat);
  q0[2] -= lowest_point(ShapeType::Box, V3{{0.3, 0.1, 0.05}}, q0) + 1e-4;  // right end 0.1 mm deep
  b.set_state(0, q0, std::vector<double>(6, 0.0));
  ASSERT_TRUE(b.step(1).ok());
  EXPECT_EQ(b.ground_contacts(0), 8);
  EXPECT_EQ(b.ground_contacts_dropped(0), 4);
  EXPECT_EQ(b.ground_overflow_steps(0), 1);
  const std::vector<Contact> cs = b.ground_contact_list(0);
  ASSERT_EQ(cs.size(), 8u);
  double jn = 0;
  for (const Contact& c : cs) {
    EXPECT_GT(c.point[0], -0.1 - 1e-3);  // none of the left box's corners
    EXPECT_EQ(c.link_a, 0);
    jn += c.impulse[0];
  }
  EXPECT_GT(jn, 0.0);
  ASSERT_TRUE(b.step(999).ok());
  EXPECT_GE(b.ground_contacts_dropped(0), 3L * b.ground_overflow_steps(0));  // 11-12 corners found per step
  EXPECT_LE(b.ground_contacts_dropped(0), 4L * b.ground_overflow_steps(0));
  EXPECT_GT(b.ground_overflow_steps(0), 900);
  EXPECT_EQ(b.ground_contacts_dropped_total(), b.ground_contacts_dropped(0));
  const std::vector<double> q = b.qpos(0), v = b.qvel(0);
  EXPECT_NEAR(q[2], 0.05, 1e-3);
  double sp = 0;
  for (double x : v) sp = std::max(sp, std::abs(x));
  EXPECT_LT(sp, 1e-3);
  std::printf("[ overflow ] dropped %ld over %d steps; rest height %.5f m\n", b.ground_contacts_dropped(0),
              b.ground_overflow_steps(0), q[2]);
}

TEST(RigidBatchContacts, RejectsBadSettings) {
  const ArticulationModel m = free_body(ShapeType::Sphere, kSphere, 1.0, "sphere");
  Batch b(m, 2, Integrator::ImplicitFast);
  BatchContactParams p;
  p.max_contacts = 0;
  EXPECT_THROW(b.enable_ground_contacts(p), InputError);
  p = BatchContactParams{};
  p.erp = 1.5;
  EXPECT_THROW(b.enable_ground_contacts(p), InputError);
  ContactParams cp;
  cp.restitution = 0.5;
  EXPECT_THROW(batch_contact_params(cp), InputError);
  EXPECT_FALSE(b.ground_contacts_enabled());
  b.enable_ground_contacts();
  b.integrator = Integrator::RK4;
  EXPECT_THROW(b.step(1), InputError);
  b.integrator = Integrator::ImplicitFast;
  EXPECT_TRUE(b.step(1).ok());
  b.disable_ground_contacts();
  b.integrator = Integrator::RK4;
  EXPECT_TRUE(b.step(1).ok());
  EXPECT_EQ(b.ground_contacts(0), 0);
}
