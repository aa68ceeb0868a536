#pragma once
// Articulated rigid-body model in reduced coordinates (SPEC §5.1), MuJoCo's conventions:
//  - links are in topological order (parent index < own index, -1 = world);
//  - one joint per link; a file body with k > 1 joints becomes a chain of k links, the first
//    k-1 massless with an identity pose, the last carrying the body's inertia (same frames as
//    MuJoCo's sequential joint composition); a body without joints is one Fixed link;
//  - hinge/slide: qpos 1, dof 1 (angle or displacement minus `ref`);
//    ball: qpos = quat (w x y z), dofs = angular velocity in the link (body) frame;
//    free: qpos = position (3, parent = world frame) + quat (w x y z), dofs = linear velocity
//    of the body origin in the world frame (3) + angular velocity in the body frame (3);
//  - link frame = body frame after its joint; pose in parent = (pos, quat) applied before the
//    joint; joint anchor `jpos` and `axis` are in the link frame.
// Link and CollisionShape (kernels/rigid/link.hpp) are trivially copyable, so they can be
// mirrored into Kokkos Views; names and meshes live here beside them.
// Collision shapes (rigid/contacts.hpp collides them) are posed in their link's frame; link -1
// = fixed in the world (pose in the world frame).
#include <array>
#include <string>
#include <vector>

#include "kernels/rigid/link.hpp"

namespace splatsim::rigid {

struct Site {
  std::string name;
  int body = 0;
  V3 pos{{0, 0, 0}};
  double quat[4] = {1, 0, 0, 0};
};


// A triangle mesh collision shape, in the shape frame (file coordinates times `scale`).
// The signed distance field is baked on first use (ContactStepper, bake_shape_meshes in
// rigid/contact_sdf.hpp) and kept here as a host array: sdf[(i * n1 + j) * n2 + k] at node
// sdf_origin + (i, j, k) sdf_dx, shape frame (negative inside).
struct ShapeMesh {
  std::string file;
  V3 scale{{1, 1, 1}};
  std::vector<V3> vertices;
  std::vector<int> triangles;  // 3 per triangle, counter-clockwise seen from outside
  std::vector<float> sdf;
  int sdf_n[3] = {0, 0, 0};
  V3 sdf_origin{{0, 0, 0}};
  double sdf_dx = 0;
};

// The ground plane z = 0 of a model file (MJCF: a worldbody plane geom at z = 0 facing +z).
struct GroundPlane {
  bool present = false;
  double friction = -1;  // < 0: ContactParams::friction
  unsigned contype = 1, conaffinity = 1;
};

// An MJCF actuator on a hinge/slide joint (MuJoCo's semantics, gear g, control u):
//   motor:    tau = g u
//   position: tau = g kp (u - g q)
//   velocity: tau = g kv (u - g qdot)
// with u clamped to ctrlrange when ctrllimited and the actuator force to forcerange when
// forcelimited. The scene turns position/velocity gains into PD gains (kp g^2, targets u / g).
enum class ActuatorType : int { Motor = 0, Position = 1, Velocity = 2 };

struct Actuator {
  std::string name;
  ActuatorType type = ActuatorType::Motor;
  int link = -1;  // the joint's link
  double gear = 1, kp = 0, kv = 0;
  bool ctrllimited = false, forcelimited = false;
  double ctrlrange[2] = {0, 0}, forcerange[2] = {0, 0};
};

// A shape with contype = conaffinity = 0 meets no bitmask: it never collides (MJCF's visual-only
// geoms, a URDF's <visual> elements). It gets no SDF; it is what the splat output draws
// (solvers/rigid/surface_gaussians.hpp).
inline bool shape_collides(const CollisionShape& s) { return s.contype != 0 || s.conaffinity != 0; }

struct ArticulationModel {
  std::string name;
  std::vector<Link> links;
  std::vector<std::string> link_names;  // joint name (or body name for a Fixed link)
  std::vector<std::string> body_names;  // body 0 = "world"
  std::vector<int> body_link;           // last link of each body (-1 for world)
  std::vector<Site> sites;
  int nq = 0, nv = 0;
  std::vector<double> qpos0;  // reference configuration (free joint: the body's file pose)
  V3 gravity{{0, 0, -9.81}};
  double timestep = 0.002;
  std::vector<CollisionShape> shapes;
  std::vector<ShapeMesh> meshes;
  std::vector<Actuator> actuators;
  GroundPlane ground;
  std::vector<std::array<int, 2>> contact_excludes;  // body pairs that never collide (MJCF <exclude>)

  int nlinks() const { return static_cast<int>(links.size()); }
  int nbodies() const { return static_cast<int>(body_names.size()); }
  // Index of the body / link named `n`, or -1.
  int body_index(const std::string& n) const {
    for (int i = 0; i < nbodies(); ++i)
      if (body_names[i] == n) return i;
    return -1;
  }
  int link_index(const std::string& n) const {
    for (int i = 0; i < nlinks(); ++i)
      if (link_names[i] == n) return i;
    return -1;
  }
  // Recomputes qadr/dadr/nq/nv and qpos0 size from the joint types (keeps existing qpos0
  // entries when the size is unchanged).
  void finalize_addresses() {
    int q = 0, d = 0;
    for (auto& l : links) {
      l.nq = joint_nq(l.type);
      l.nv = joint_nv(l.type);
      l.qadr = q;
      l.dadr = d;
      q += l.nq;
      d += l.nv;
    }
    nq = q;
    nv = d;
    if (static_cast<int>(qpos0.size()) != nq) {
      qpos0.assign(nq, 0.0);
      for (auto& l : links) {
        if (l.type == JointType::Ball) qpos0[l.qadr] = 1;
        if (l.type == JointType::Free) qpos0[l.qadr + 3] = 1;
        if (l.type == JointType::Hinge || l.type == JointType::Slide) qpos0[l.qadr] = l.ref;
      }
    }
  }
};

}  // namespace splatsim::rigid
