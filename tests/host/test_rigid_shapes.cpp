// Rigid collision shapes (SPEC §5.1, rigid/contact_geometry.hpp): capsule and cylinder contacts
// against hand-computed normals and depths, capsules and cylinders resting on the ground,
// spheres and boxes on static SDF colliders (a baked bowl and box mesh, an analytic box),
// a mesh shape on a link, and the MJCF/URDF loaders' shapes (humanoid.xml, iiwa).
#include <gtest/gtest.h>

#include "support/mujoco_reference.hpp"
#include "support/test_meshes.hpp"
#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "assets/mesh.hpp"
#include "common/errors.hpp"
#include "geometry/sdf_factory.hpp"
#include "rigid/contacts.hpp"
#include "rigid/dynamics.hpp"
#include "rigid/mass_properties.hpp"
#include "rigid/mjcf_loader.hpp"
#include "rigid/urdf_loader.hpp"

using namespace splatsim::rigid;
using splatsim::test::Mj;

namespace {

const std::string kRobots = std::string(SPLATSIM_SHARED_DIR) + "/data/robots/";
constexpr double kPi = 3.14159265358979323846;

// n free bodies of 1 kg with the given inertia, at the origin.
ArticulationModel free_bodies(int n, const M3& inertia, double dt = 1e-3) {
  ArticulationModel m;
  m.body_names.push_back("world");
  m.body_link.push_back(-1);
  for (int i = 0; i < n; ++i) {
    Link L;
    L.type = JointType::Free;
    L.body = i + 1;
    L.mass = 1;
    L.inertia = inertia;
    m.links.push_back(L);
    m.link_names.push_back("b" + std::to_string(i));
    m.body_names.push_back("b" + std::to_string(i));
    m.body_link.push_back(i);
  }
  m.timestep = dt;
  m.finalize_addresses();
  return m;
}

void set_pose(std::vector<double>& q, int body, const V3& p, const double quat[4]) {
  for (int k = 0; k < 3; ++k) q[7 * body + k] = p[k];
  for (int k = 0; k < 4; ++k) q[7 * body + 3 + k] = quat[k];
}

CollisionShape shape(ShapeType t, int link, const V3& size) {
  CollisionShape s;
  s.type = t;
  s.link = link;
  s.size = size;
  return s;
}

// Quaternion of a rotation by `ang` about the unit axis (x, y, z).
std::vector<double> qaxis(double x, double y, double z, double ang) {
  return {std::cos(ang / 2), x * std::sin(ang / 2), y * std::sin(ang / 2), z * std::sin(ang / 2)};
}

std::vector<Contact> contacts_at(const ArticulationModel& m, const std::vector<CollisionShape>& sh,
                                 const std::vector<double>& q, double margin = 0) {
  ContactParams p;
  p.margin = margin;
  p.ground = false;
  std::vector<Contact> c;
  find_contacts(m, sh, forward_kinematics(m, q), p, c);
  return c;
}

void expect_v3(const V3& a, const V3& b, double tol, const char* what) {
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(a[k], b[k], tol) << what << " component " << k;
}

double speed(const std::vector<double>& v, int body) {
  return std::sqrt(v[6 * body] * v[6 * body] + v[6 * body + 1] * v[6 * body + 1] + v[6 * body + 2] * v[6 * body + 2]);
}

}  // namespace

TEST(RigidShapes, CapsuleCapsuleContactsMatchHandComputed) {
  ArticulationModel m = free_bodies(2, solid_cylinder_inertia(1, 0.05, 0.2));
  std::vector<double> q = m.qpos0;
  std::vector<CollisionShape> sh = {shape(ShapeType::Capsule, 0, V3{{0.05, 0.2, 0}}),
                                    shape(ShapeType::Capsule, 1, V3{{0.05, 0.2, 0}})};
  // Crossed: A along x at z = 0.15 over B along y at z = 0.06: one contact, depth 0.01, +z.
  set_pose(q, 0, V3{{0, 0, 0.15}}, qaxis(0, 1, 0, kPi / 2).data());
  set_pose(q, 1, V3{{0, 0, 0.06}}, qaxis(1, 0, 0, -kPi / 2).data());
  std::vector<Contact> c = contacts_at(m, sh, q);
  ASSERT_EQ(c.size(), 1u);
  EXPECT_EQ(c[0].link_a, 0);
  EXPECT_EQ(c[0].link_b, 1);
  EXPECT_NEAR(c[0].depth, 0.01, 1e-12);
  expect_v3(c[0].normal, V3{{0, 0, 1}}, 1e-12, "crossed normal");
  expect_v3(c[0].point, V3{{0, 0, 0.105}}, 1e-12, "crossed point");
  // Skewed: A along x at z = 0.2 (r 0.08), B along (0, 1, 1)/sqrt2 through the origin (r 0.08):
  // closest points (0, 0, 0.2) and (0, 0.1, 0.1), distance 0.1 sqrt2.
  sh[0].size = V3{{0.08, 0.2, 0}};
  sh[1].size = V3{{0.08, 0.3, 0}};
  set_pose(q, 0, V3{{0, 0, 0.2}}, qaxis(0, 1, 0, kPi / 2).data());
  set_pose(q, 1, V3{{0, 0, 0}}, qaxis(1, 0, 0, -kPi / 4).data());
  c = contacts_at(m, sh, q);
  ASSERT_EQ(c.size(), 1u);
  const double depth = 0.16 - 0.1 * std::sqrt(2.0);
  EXPECT_NEAR(c[0].depth, depth, 1e-12);
  const V3 n{{0, -std::sqrt(0.5), std::sqrt(0.5)}};
  expect_v3(c[0].normal, n, 1e-12, "skewed normal");
  expect_v3(c[0].point, V3{{0, 0.1, 0.1}} + (0.08 - 0.5 * depth) * n, 1e-12, "skewed point");
  // Parallel, overlapping over x in [-0.1, 0.2]: one contact at each end of the overlap.
  sh[0].size = sh[1].size = V3{{0.05, 0.2, 0}};
  set_pose(q, 0, V3{{0.1, 0, 0.095}}, qaxis(0, 1, 0, kPi / 2).data());
  set_pose(q, 1, V3{{0, 0, 0}}, qaxis(0, 1, 0, kPi / 2).data());
  c = contacts_at(m, sh, q);
  ASSERT_EQ(c.size(), 2u);
  std::vector<double> xs;
  for (const Contact& k : c) {
    EXPECT_NEAR(k.depth, 0.005, 1e-12);
    expect_v3(k.normal, V3{{0, 0, 1}}, 1e-12, "parallel normal");
    xs.push_back(k.point[0]);
  }
  std::sort(xs.begin(), xs.end());
  EXPECT_NEAR(xs[0], -0.1, 1e-12);
  EXPECT_NEAR(xs[1], 0.2, 1e-12);
}

TEST(RigidShapes, CapsuleBoxContactsMatchHandComputed) {
  ArticulationModel m = free_bodies(2, solid_box_inertia(1, V3{{0.1, 0.1, 0.1}}));
  std::vector<double> q = m.qpos0;
  std::vector<CollisionShape> sh = {shape(ShapeType::Capsule, 0, V3{{0.05, 0.05, 0}}),
                                    shape(ShapeType::Box, 1, V3{{0.1, 0.1, 0.1}})};
  const double id[4] = {1, 0, 0, 0};
  // Lying on the top face (1 mm deep), wholly over it: a contact at each end of the segment.
  set_pose(q, 0, V3{{0, 0, 0.149}}, qaxis(0, 1, 0, kPi / 2).data());
  set_pose(q, 1, V3{{0, 0, 0}}, id);
  std::vector<Contact> c = contacts_at(m, sh, q);
  ASSERT_EQ(c.size(), 2u);
  for (const Contact& k : c) {
    EXPECT_EQ(k.link_a, 0);  // the capsule; the normal points from the box to it
    EXPECT_NEAR(k.depth, 0.001, 1e-12);
    expect_v3(k.normal, V3{{0, 0, 1}}, 1e-12, "face normal");
    EXPECT_NEAR(std::abs(k.point[0]), 0.05, 1e-12);
  }
  // Across the box edge x = z = 0.1 (axis along y, 0.03 out in x and z): contacts where the
  // segment leaves the edge's span, y = +-0.1, depth 0.05 - 0.03 sqrt2, normal (1, 0, 1)/sqrt2.
  sh[0].size = V3{{0.05, 0.2, 0}};
  set_pose(q, 0, V3{{0.13, 0, 0.13}}, qaxis(1, 0, 0, -kPi / 2).data());
  c = contacts_at(m, sh, q);
  ASSERT_EQ(c.size(), 2u);
  for (const Contact& k : c) {  // the stretch ends are found by bisection to ~1e-6 m
    EXPECT_NEAR(k.depth, 0.05 - 0.03 * std::sqrt(2.0), 1e-9);
    expect_v3(k.normal, V3{{std::sqrt(0.5), 0, std::sqrt(0.5)}}, 1e-4, "edge normal");
    EXPECT_NEAR(std::abs(k.point[1]), 0.1, 1e-5);
  }
  // Tilted 30 degrees about y, lower end 2 mm into the top face: one contact at that end.
  const double a = kPi / 6, h = 0.05, r = 0.05;
  sh[0].size = V3{{r, h, 0}};
  const double zc = 0.1 + r - 0.002 + h * std::sin(a);  // centre height for the lower end sphere
  set_pose(q, 0, V3{{0, 0, zc}}, qaxis(0, 1, 0, kPi / 2 - a).data());
  c = contacts_at(m, sh, q);
  ASSERT_EQ(c.size(), 1u);
  EXPECT_NEAR(c[0].depth, 0.002, 1e-9);
  expect_v3(c[0].normal, V3{{0, 0, 1}}, 1e-12, "tilted normal");
  EXPECT_NEAR(c[0].point[0], -h * std::cos(a), 1e-9);
}

TEST(RigidShapes, SphereCylinderAndCylinderGroundPoints) {
  ArticulationModel m = free_bodies(2, solid_cylinder_inertia(1, 0.1, 0.05));
  std::vector<double> q = m.qpos0;
  const double id[4] = {1, 0, 0, 0};
  std::vector<CollisionShape> sh = {shape(ShapeType::Sphere, 0, V3{{0.04, 0, 0}}),
                                    shape(ShapeType::Cylinder, 1, V3{{0.1, 0.05, 0}})};
  // Sphere beside the side (exact distance): centre 0.13 from the axis at mid height.
  set_pose(q, 0, V3{{0.13, 0, 0.01}}, id);
  set_pose(q, 1, V3{{0, 0, 0}}, id);
  std::vector<Contact> c = contacts_at(m, sh, q);
  ASSERT_EQ(c.size(), 1u);
  EXPECT_NEAR(c[0].depth, 0.01, 1e-12);
  expect_v3(c[0].normal, V3{{1, 0, 0}}, 1e-12, "side normal");
  // Over the cap: centre 0.085 above the top face's plane... 0.035 above it, inside the rim.
  set_pose(q, 0, V3{{0.03, 0.02, 0.085}}, id);
  c = contacts_at(m, sh, q);
  ASSERT_EQ(c.size(), 1u);
  EXPECT_NEAR(c[0].depth, 0.005, 1e-12);
  expect_v3(c[0].normal, V3{{0, 0, 1}}, 1e-12, "cap normal");
  // Off the rim: the closest point is the rim circle edge.
  set_pose(q, 0, V3{{0.12, 0, 0.07}}, id);
  c = contacts_at(m, sh, q);
  ASSERT_EQ(c.size(), 1u);
  EXPECT_NEAR(c[0].depth, 0.04 - std::sqrt(0.02 * 0.02 + 0.02 * 0.02), 1e-12);
  expect_v3(c[0].normal, V3{{std::sqrt(0.5), 0, std::sqrt(0.5)}}, 1e-12, "rim normal");
  // Cylinder on the ground: standing 1 mm deep gives the 4 rim points of its bottom face;
  // lying on its side, the lowest rim point of each cap.
  ContactParams p;
  p.margin = 0;
  std::vector<CollisionShape> cyl = {shape(ShapeType::Cylinder, 1, V3{{0.1, 0.05, 0}})};
  set_pose(q, 1, V3{{0, 0, 0.049}}, id);
  find_contacts(m, cyl, forward_kinematics(m, q), p, c);
  ASSERT_EQ(c.size(), 4u);
  for (const Contact& k : c) {
    EXPECT_NEAR(k.depth, 0.001, 1e-12);
    EXPECT_NEAR(std::hypot(k.point[0], k.point[1]), 0.1, 1e-12);
  }
  set_pose(q, 1, V3{{0, 0, 0.099}}, qaxis(1, 0, 0, kPi / 2).data());
  find_contacts(m, cyl, forward_kinematics(m, q), p, c);
  ASSERT_EQ(c.size(), 2u);
  for (const Contact& k : c) {
    EXPECT_NEAR(k.depth, 0.001, 1e-12);
    EXPECT_NEAR(std::abs(k.point[1]), 0.05, 1e-12);
  }
}

// Resting on the ground for 10 s: drift and speed after the first second.
struct Rest {
  double drift = 0, jitter = 0, tilt = 0;
};

Rest rest_on_ground(const CollisionShape& s, const V3& p0, const std::vector<double>& quat, const M3& inertia) {
  ArticulationModel m = free_bodies(1, inertia);
  set_pose(m.qpos0, 0, p0, quat.data());
  ContactStepper st(m, std::vector<CollisionShape>{s});
  std::vector<double> q = m.qpos0, v(m.nv, 0.0);
  Rest r;
  for (int k = 0; k < 10000; ++k) {
    EXPECT_TRUE(st.step(q, v));
    for (int i = 0; i < 3; ++i) r.drift = std::max(r.drift, std::abs(q[i] - p0[i]));
    if (k >= 1000) r.jitter = std::max(r.jitter, speed(v, 0));
  }
  double dq = 0;
  for (int k = 0; k < 4; ++k) dq += q[3 + k] * quat[k];
  r.tilt = 2 * std::acos(std::min(1.0, std::abs(dq)));
  return r;
}

TEST(RigidShapes, CapsuleRestsOnGroundLyingAndStanding) {
  const CollisionShape s = shape(ShapeType::Capsule, 0, V3{{0.05, 0.15, 0}});
  const M3 I = solid_cylinder_inertia(1, 0.05, 0.2);
  const Rest lying = rest_on_ground(s, V3{{0, 0, 0.05}}, qaxis(0, 1, 0, kPi / 2), I);
  const Rest standing = rest_on_ground(s, V3{{0, 0, 0.2}}, {1, 0, 0, 0}, I);
  std::printf("capsule lying: drift %.3g m, speed %.3g m/s; standing: drift %.3g m, speed %.3g m/s\n", lying.drift,
              lying.jitter, standing.drift, standing.jitter);
  EXPECT_LT(lying.drift, 1e-3);
  EXPECT_LT(lying.jitter, 1e-3);
  EXPECT_LT(lying.tilt, 1e-3);
  EXPECT_LT(standing.drift, 1e-3);
  EXPECT_LT(standing.jitter, 1e-3);
  EXPECT_LT(standing.tilt, 1e-3);
}

TEST(RigidShapes, CylinderRestsOnItsFaceAndLandsFlat) {
  const CollisionShape s = shape(ShapeType::Cylinder, 0, V3{{0.1, 0.05, 0}});
  const M3 I = solid_cylinder_inertia(1, 0.1, 0.05);
  const Rest face = rest_on_ground(s, V3{{0, 0, 0.05}}, {1, 0, 0, 0}, I);
  std::printf("cylinder on its face: drift %.3g m, speed %.3g m/s, tilt %.3g rad\n", face.drift, face.jitter, face.tilt);
  EXPECT_LT(face.drift, 1e-3);
  EXPECT_LT(face.jitter, 1e-3);
  EXPECT_LT(face.tilt, 1e-3);
  // Dropped from 0.2 m tilted 0.2 rad: lands and settles on its face.
  ArticulationModel m = free_bodies(1, I);
  set_pose(m.qpos0, 0, V3{{0, 0, 0.25}}, qaxis(1, 0, 0, 0.2).data());
  ContactStepper st(m, std::vector<CollisionShape>{s});
  std::vector<double> q = m.qpos0, v(m.nv, 0.0);
  for (int k = 0; k < 3000; ++k) ASSERT_TRUE(st.step(q, v));
  std::printf("cylinder dropped tilted: z %.5f, w %.6f, speed %.3g\n", q[2], q[3], speed(v, 0));
  EXPECT_NEAR(q[2], 0.05, 1e-3);
  EXPECT_GT(std::abs(q[3]), std::cos(0.5e-3));  // flat within 1 mrad
  EXPECT_LT(speed(v, 0), 1e-3);
}

// A ball (r 3 cm) dropped into the bowl (scenes/assets/bowl.obj: inner radius 0.10 m, rim at
// its z = 0) placed at z = 0.2: rests at the bottom, centre 0.2 - (0.10 - 0.03) = 0.13.
TEST(RigidShapes, SphereComesToRestInStaticBowl) {
  const splatsim::LoadedMesh bowl = splatsim::load_mesh(std::string(SPLATSIM_SOURCE_DIR) + "/scenes/assets/bowl.obj");
  ArticulationModel m = free_bodies(1, solid_sphere_inertia(0.1, 0.03));
  const double id[4] = {1, 0, 0, 0};
  set_pose(m.qpos0, 0, V3{{0, 0, 0.3}}, id);
  ContactParams p;
  p.ground = false;
  ContactStepper st(m, std::vector<CollisionShape>{shape(ShapeType::Sphere, 0, V3{{0.03, 0, 0}})}, p);
  st.statics.push_back(static_mesh_collider(bowl.mesh, splatsim::geometry::sdf_translate(
                                                          splatsim::geometry::SdfShape<double>{}, 0.0, 0.0, 0.2)));
  std::vector<double> q = m.qpos0, v(m.nv, 0.0);
  double zmin = 1;
  for (int k = 0; k < 2000; ++k) {
    ASSERT_TRUE(st.step(q, v));
    zmin = std::min(zmin, q[2]);
  }
  std::printf("ball in bowl: z %.5f (analytic 0.13), lowest %.5f, speed %.3g, %zu contacts\n", q[2], zmin, speed(v, 0),
              st.contacts().size());
  EXPECT_NEAR(q[2], 0.13, 2e-3);
  EXPECT_GT(zmin, 0.13 - 2e-3);
  EXPECT_LT(speed(v, 0), 1e-3);
}

// Static box slab (half extents 0.2 0.2 0.05 at z = 0.1, top at 0.15) as a baked mesh and as an
// analytic sampler: a sphere rests at 0.15 + r, a box (a link shape) at 0.15 + its half height.
TEST(RigidShapes, SphereAndBoxRestOnStaticSlab) {
  const splatsim::TriMesh slab = splatsim::test::box_mesh({0.2, 0.2, 0.05});
  const auto at = splatsim::geometry::sdf_translate(splatsim::geometry::SdfShape<double>{}, 0.0, 0.0, 0.1);
  StaticSdf analytic;
  analytic.sdf = splatsim::geometry::make_sdf_sampler<double, HostDevice>(
      splatsim::geometry::sdf_translate(splatsim::geometry::sdf_box(0.2, 0.2, 0.05), 0.0, 0.0, 0.1));
  StaticSdf baked = static_mesh_collider(slab, at);
  const double id[4] = {1, 0, 0, 0};
  for (const StaticSdf* col : {&baked, &analytic}) {
    ContactParams p;
    p.ground = false;
    ArticulationModel m = free_bodies(2, solid_box_inertia(1, V3{{0.05, 0.05, 0.05}}));
    set_pose(m.qpos0, 0, V3{{-0.1, 0, 0.3}}, id);
    set_pose(m.qpos0, 1, V3{{0.1, 0.05, 0.25}}, id);
    ContactStepper st(m, {shape(ShapeType::Sphere, 0, V3{{0.04, 0, 0}}), shape(ShapeType::Box, 1, V3{{0.05, 0.05, 0.05}})},
                      p);
    st.statics.push_back(*col);
    std::vector<double> q = m.qpos0, v(m.nv, 0.0);
    for (int k = 0; k < 2000; ++k) ASSERT_TRUE(st.step(q, v));
    std::printf("%s slab: sphere z %.5f (0.19), box z %.5f (0.20), w %.6f\n", col == &baked ? "baked" : "analytic", q[2],
                q[7 + 2], q[7 + 3]);
    EXPECT_NEAR(q[2], 0.19, 2e-3);
    EXPECT_NEAR(q[7 + 2], 0.20, 2e-3);
    EXPECT_GT(std::abs(q[7 + 3]), 0.9999);
    EXPECT_LT(speed(v, 0), 1e-3);
    EXPECT_LT(speed(v, 1), 1e-3);
  }
}

// A mesh shape on a link (a 0.2 m box mesh) dropped on the ground rests on a face; a sphere
// dropped on it (through its baked SDF) rests on its top.
TEST(RigidShapes, MeshShapeOnLinkRestsOnGroundAndCarriesSphere) {
  const splatsim::TriMesh box = splatsim::test::box_mesh({0.1, 0.1, 0.1});
  ArticulationModel m = free_bodies(2, solid_box_inertia(1, V3{{0.1, 0.1, 0.1}}));
  ShapeMesh sm;
  sm.file = "box_mesh";
  for (const auto& v : box.vertices) sm.vertices.push_back(V3{{v[0], v[1], v[2]}});
  for (const auto& f : box.faces)
    for (int k = 0; k < 3; ++k) sm.triangles.push_back(static_cast<int>(f[k]));
  m.meshes.push_back(sm);
  CollisionShape ms = shape(ShapeType::Mesh, 0, V3{{0, 0, 0}});
  ms.mesh = 0;
  m.shapes = {ms, shape(ShapeType::Sphere, 1, V3{{0.03, 0, 0}})};
  const double id[4] = {1, 0, 0, 0};
  set_pose(m.qpos0, 0, V3{{0, 0, 0.15}}, id);
  set_pose(m.qpos0, 1, V3{{0.02, -0.03, 0.4}}, id);
  ContactStepper st(m);
  EXPECT_GT(st.model().meshes[0].sdf.size(), 0u);  // baked at construction
  std::vector<double> q = m.qpos0, v(m.nv, 0.0);
  for (int k = 0; k < 3000; ++k) ASSERT_TRUE(st.step(q, v));
  std::printf("mesh box on ground: z %.5f (0.1), w %.6f; sphere on it: z %.5f (0.23)\n", q[2], q[3], q[7 + 2]);
  EXPECT_NEAR(q[2], 0.1, 2e-3);
  EXPECT_GT(std::abs(q[3]), 0.9999);
  EXPECT_NEAR(q[7 + 2], 0.23, 2e-3);
  EXPECT_LT(speed(v, 0), 1e-3);
  EXPECT_LT(speed(v, 1), 1e-3);
  // An unloaded mesh is refused, naming it.
  ArticulationModel bad = m;
  bad.meshes[0].vertices.clear();
  EXPECT_THROW(ContactStepper{bad}, splatsim::InputError);
}

TEST(RigidShapes, HumanoidShapesMatchMujoco) {
  const std::string path = kRobots + "mujoco_humanoid/humanoid.xml";
  const MjcfLoadResult r = load_mjcf(path);
  const ArticulationModel& m = r.model;
  Mj mj(path);
  ASSERT_NE(mj.m, nullptr);
  ASSERT_EQ(static_cast<int>(m.shapes.size()), mj.m->ngeom - 1);  // the floor is the ground
  EXPECT_TRUE(m.ground.present);
  EXPECT_DOUBLE_EQ(m.ground.friction, 1.0);
  ASSERT_EQ(m.contact_excludes.size(), 2u);
  int capsules = 0, spheres = 0;
  for (int g = 1; g < mj.m->ngeom; ++g) {
    const CollisionShape& s = m.shapes[g - 1];
    const int type = mj.m->geom_type[g];
    EXPECT_EQ(static_cast<int>(s.type), type == mjGEOM_CAPSULE ? 2 : type == mjGEOM_SPHERE ? 0 : -1) << g;
    capsules += s.type == ShapeType::Capsule;
    spheres += s.type == ShapeType::Sphere;
    EXPECT_EQ(m.links[s.link].body, mj.m->geom_bodyid[g]) << g;
    EXPECT_NEAR(s.size[0], mj.m->geom_size[3 * g], 1e-12) << g;
    if (s.type == ShapeType::Capsule) EXPECT_NEAR(s.size[1], mj.m->geom_size[3 * g + 1], 1e-12) << g;
    EXPECT_DOUBLE_EQ(s.friction, mj.m->geom_friction[3 * g]) << g;
  }
  EXPECT_EQ(capsules, 16);
  EXPECT_EQ(spheres, 3);
  // Body pairs in contact at the keyframes lying on the floor: ours (margin 0) and MuJoCo's.
  ContactParams p;
  p.margin = 0;
  for (int key = 0; key < mj.m->nkey; ++key) {
    std::vector<double> q(mj.m->key_qpos + key * mj.m->nq, mj.m->key_qpos + (key + 1) * mj.m->nq);
    mj_resetDataKeyframe(mj.m, mj.d, key);
    mj_forward(mj.m, mj.d);
    std::set<std::pair<int, int>> theirs, ours;
    for (int i = 0; i < mj.d->ncon; ++i) {
      const int b1 = mj.m->geom_bodyid[mj.d->contact[i].geom1], b2 = mj.m->geom_bodyid[mj.d->contact[i].geom2];
      if (mj.d->contact[i].dist < 0) theirs.insert({std::min(b1, b2), std::max(b1, b2)});
    }
    std::vector<Contact> c;
    find_contacts(m, m.shapes, forward_kinematics(m, q), p, c);
    for (const Contact& k : c) {
      const int b1 = m.links[k.link_a].body, b2 = k.link_b >= 0 ? m.links[k.link_b].body : 0;
      if (k.depth > 0) ours.insert({std::min(b1, b2), std::max(b1, b2)});
    }
    std::printf("keyframe %d: %zu body pairs in contact (MuJoCo %zu)\n", key, ours.size(), theirs.size());
    EXPECT_EQ(ours, theirs) << "keyframe " << key;
  }
}

// The humanoid falls from qpos0 onto the floor: 3 s without NaN, contacts at most a few mm deep,
// no body below -1 cm.
TEST(RigidShapes, HumanoidDropSettles) {
  const ArticulationModel m = load_mjcf(kRobots + "mujoco_humanoid/humanoid.xml").model;
  ContactStepper st(m);
  st.euler_implicit_damping = true;
  std::vector<double> q = m.qpos0, v(m.nv, 0.0);
  double deepest = 0, lowest = 1;
  const int steps = static_cast<int>(3.0 / m.timestep);
  for (int k = 0; k < steps; ++k) {
    ASSERT_TRUE(st.step(q, v));
    for (double x : q) ASSERT_TRUE(std::isfinite(x)) << "step " << k;
    for (const Contact& c : st.contacts()) deepest = std::max(deepest, c.depth);
    const std::vector<LinkState> ls = forward_kinematics(m, q);
    for (const CollisionShape& s : m.shapes) {  // lowest surface point of each shape
      const M3 R = ls[s.link].Rw * quat_to_mat(s.quat);
      const V3 c = ls[s.link].pw + ls[s.link].Rw * s.pos;
      const double half = s.type == ShapeType::Capsule ? s.size[1] * std::abs(R(2, 2)) : 0.0;
      lowest = std::min(lowest, c[2] - half - s.size[0]);
    }
  }
  double vmax = 0;
  for (double x : v) vmax = std::max(vmax, std::abs(x));
  std::printf("humanoid drop: deepest contact %.3g m, lowest surface %.4g m, torso z %.3f, max |qvel| %.3g\n", deepest,
              lowest, q[2], vmax);
  EXPECT_LT(deepest, 2e-3);
  EXPECT_GT(lowest, -0.01);
  EXPECT_LT(q[2], 0.5);  // it fell
  EXPECT_LT(vmax, 1.0);  // and lies nearly still
}

TEST(RigidShapes, UrdfIiwaCollisionMeshes) {
  const UrdfLoadResult r = load_urdf(kRobots + "pybullet_kuka_iiwa/model.urdf");
  const ArticulationModel& m = r.model;
  ASSERT_EQ(m.shapes.size(), 8u);
  ASSERT_EQ(m.meshes.size(), 8u);
  EXPECT_EQ(m.shapes[0].link, -1);  // link_0 is welded to the world
  for (int i = 0; i < 8; ++i) {
    const CollisionShape& s = m.shapes[i];
    EXPECT_EQ(s.type, ShapeType::Mesh);
    if (i > 0) EXPECT_EQ(s.link, m.body_link[m.body_index("lbr_iiwa_link_" + std::to_string(i))]);
    ASSERT_GE(s.mesh, 0);
    EXPECT_GT(m.meshes[s.mesh].vertices.size(), 10u) << m.meshes[s.mesh].file;
    EXPECT_EQ(m.meshes[s.mesh].triangles.size() % 3, 0u);
  }
  for (const std::string& u : r.unsupported) EXPECT_EQ(u.find("collision mesh"), std::string::npos) << u;
  // Without loading meshes: the same shapes, no vertices.
  UrdfLoadOptions o;
  o.collision_meshes = false;
  const UrdfLoadResult r2 = load_urdf(kRobots + "pybullet_kuka_iiwa/model.urdf", o);
  ASSERT_EQ(r2.model.meshes.size(), 8u);
  EXPECT_TRUE(r2.model.meshes[3].vertices.empty());
}

// A small MJCF with every primitive, a mesh asset, class defaults, fromto, bitmasks, friction,
// a world-fixed box and the ground plane.
TEST(RigidShapes, MjcfShapesDefaultsAndMeshes) {
  const std::string dir = ::testing::TempDir();
  {
    std::ofstream o(dir + "/cube.obj");
    o << "v -1 -1 -1\nv 1 -1 -1\nv 1 1 -1\nv -1 1 -1\nv -1 -1 1\nv 1 -1 1\nv 1 1 1\nv -1 1 1\n"
         "f 1 4 3\nf 1 3 2\nf 5 6 7\nf 5 7 8\nf 1 2 6\nf 1 6 5\nf 2 3 7\nf 2 7 6\nf 3 4 8\nf 3 8 7\nf 4 1 5\nf 4 5 8\n";
  }
  {
    std::ofstream o(dir + "/shapes.xml");
    o << R"(<mujoco><compiler meshdir="."/>
  <asset><mesh file="cube.obj" scale="0.1 0.2 0.3"/></asset>
  <default><geom contype="2" friction="0.3 0.1 0.1"/><default class="c"><geom type="cylinder" size="0.05 0.1"/></default></default>
  <worldbody>
    <geom type="plane" size="0 0 1" friction="0.8"/>
    <geom name="table" type="box" pos="1 0 0.5" size="0.5 0.5 0.02" contype="1"/>
    <body name="a" pos="0 0 1"><freejoint/>
      <geom type="sphere" size="0.1" conaffinity="4"/>
      <geom type="capsule" fromto="0 0 0 0 0 0.4" size="0.03"/>
      <geom class="c" pos="0.2 0 0"/>
      <geom type="box" size="0.1 0.2 0.3" friction="0.6"/>
      <geom type="mesh" mesh="cube"/>
      <geom type="ellipsoid" size="0.1 0.2 0.3"/>
    </body>
  </worldbody></mujoco>)";
  }
  const MjcfLoadResult r = load_mjcf(dir + "/shapes.xml");
  const ArticulationModel& m = r.model;
  EXPECT_TRUE(m.ground.present);
  EXPECT_DOUBLE_EQ(m.ground.friction, 0.8);
  ASSERT_EQ(m.shapes.size(), 6u);
  EXPECT_EQ(m.shapes[0].type, ShapeType::Box);  // the table, fixed in the world
  EXPECT_EQ(m.shapes[0].link, -1);
  EXPECT_DOUBLE_EQ(m.shapes[0].pos[0], 1.0);
  EXPECT_EQ(m.shapes[1].type, ShapeType::Sphere);
  EXPECT_EQ(m.shapes[1].contype, 2u);
  EXPECT_EQ(m.shapes[1].conaffinity, 4u);
  EXPECT_DOUBLE_EQ(m.shapes[1].friction, 0.3);
  EXPECT_EQ(m.shapes[2].type, ShapeType::Capsule);
  EXPECT_NEAR(m.shapes[2].size[1], 0.2, 1e-15);  // half length of the fromto
  EXPECT_NEAR(m.shapes[2].pos[2], 0.2, 1e-15);
  EXPECT_EQ(m.shapes[3].type, ShapeType::Cylinder);
  EXPECT_DOUBLE_EQ(m.shapes[3].size[1], 0.1);
  EXPECT_DOUBLE_EQ(m.shapes[4].friction, 0.6);
  ASSERT_EQ(m.shapes[5].type, ShapeType::Mesh);
  ASSERT_EQ(m.meshes.size(), 1u);
  double xmax = 0, zmax = 0;
  for (const V3& v : m.meshes[0].vertices) { xmax = std::max(xmax, v[0]); zmax = std::max(zmax, v[2]); }
  EXPECT_NEAR(xmax, 0.1, 1e-12);  // scaled
  EXPECT_NEAR(zmax, 0.3, 1e-12);
  EXPECT_NE(std::find(r.unsupported.begin(), r.unsupported.end(), "geom type=ellipsoid (no collision shape)"),
            r.unsupported.end());
  // Filters: the sphere (contype 2, conaffinity 4) and the table (contype 1, conaffinity 1) do
  // not meet (1 & 4 = 0, 2 & 1 = 0); the other body shapes (contype 2, conaffinity 1) meet the
  // table (1 & 1); shapes of the same body never collide.
  const auto pairs = collision_pairs(m, m.shapes, ContactParams{});
  std::set<std::pair<int, int>> ps;
  for (const auto& pr : pairs) ps.insert({pr[0], pr[1]});
  const std::set<std::pair<int, int>> expect = {{0, 2}, {0, 3}, {0, 4}, {0, 5}};
  EXPECT_EQ(ps, expect);
  // Bad input names the file.
  std::ofstream(dir + "/badmesh.xml") << "<mujoco><worldbody><body><geom type='mesh' mesh='nope'/></body></worldbody></mujoco>";
  EXPECT_THROW(load_mjcf(dir + "/badmesh.xml"), splatsim::InputError);
}
