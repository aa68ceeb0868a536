#pragma once
// The plain (trivially copyable) parts of an articulated model that device code reads: joint
// types and their coordinate counts, a link (pose in its parent, joint, inertia, qpos/dof
// addresses) and a collision shape. Conventions: src/rigid/model.hpp, which holds the rest
// (names, sites, meshes, actuators) in host containers.
#include "kernels/math/small_matrix.hpp"

namespace splatsim::rigid {

using V3 = Vec3<double>;
using M3 = Mat3<double>;

enum class JointType : int { Fixed = 0, Hinge = 1, Slide = 2, Ball = 3, Free = 4 };

constexpr int kMaxDofPerLink = 6;

KOKKOS_INLINE_FUNCTION constexpr int joint_nq(JointType t) {
  return t == JointType::Free ? 7 : t == JointType::Ball ? 4 : t == JointType::Fixed ? 0 : 1;
}
KOKKOS_INLINE_FUNCTION constexpr int joint_nv(JointType t) {
  return t == JointType::Free ? 6 : t == JointType::Ball ? 3 : t == JointType::Fixed ? 0 : 1;
}

struct Link {
  int parent = -1;  // link index, -1 = world
  int body = 0;     // index into ArticulationModel::body_names (0 = world)
  JointType type = JointType::Fixed;
  // Pose of this link's (pre-joint) frame in the parent link frame.
  V3 pos{{0, 0, 0}};
  double quat[4] = {1, 0, 0, 0};  // w x y z
  // Joint, in the link frame.
  V3 jpos{{0, 0, 0}};
  V3 axis{{0, 0, 1}};  // unit (hinge/slide)
  double ref = 0;      // hinge/slide reference position (MuJoCo qpos0)
  double armature = 0, damping = 0, stiffness = 0;
  bool limited = false;
  double range[2] = {0, 0};  // radians / metres (ball: range[1] = max angle)
  // Inertia: mass, centre of mass and inertia about the centre of mass, in the link frame.
  double mass = 0;
  V3 com{{0, 0, 0}};
  M3 inertia{};
  // Addresses in qpos / qvel.
  int qadr = 0, dadr = 0, nq = 0, nv = 0;
};

enum class ShapeType : int { Sphere = 0, Box = 1, Capsule = 2, Cylinder = 3, Mesh = 4 };

struct CollisionShape {
  ShapeType type = ShapeType::Box;
  int link = 0;                   // link index in the model (-1: fixed in the world)
  V3 pos{{0, 0, 0}};              // pose in the link frame
  double quat[4] = {1, 0, 0, 0};  // w x y z
  // box: half extents; sphere: size[0] = radius; capsule/cylinder: size[0] = radius,
  // size[1] = half length along the shape's local z
  V3 size{{0.1, 0.1, 0.1}};
  double friction = -1;  // < 0: ContactParams::friction
  // MuJoCo's collision bitmasks: a pair collides if (a.contype & b.conaffinity) || (b.contype & a.conaffinity)
  unsigned contype = 1, conaffinity = 1;
  int mesh = -1;  // Mesh: index into ArticulationModel::meshes
  // Which articulation of a combined model (rigid/assemble.hpp) the shape came from: a robot's
  // base merged into the world keeps its robot's group (ContactParams::filter_base).
  int group = 0;
};

}  // namespace splatsim::rigid
