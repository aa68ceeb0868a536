#pragma once
// URDF loader (issue 5): urdfdom (Debian liburdfdom-dev) parses the XML; the kinematic tree
// becomes an ArticulationModel with MuJoCo's conventions (rigid/model.hpp):
//  - revolute -> Hinge (limited to <limit lower upper>), continuous -> Hinge (unlimited),
//    prismatic -> Slide (limited), floating -> Free (only below the world body),
//    fixed -> merged into the parent body: mass added, COM combined, inertia about the combined
//    COM by the parallel-axis theorem (what MuJoCo's fusestatic does); planar -> InputError;
//  - link frame = URDF joint frame: Link::pos/quat = joint <origin> (composed with any fixed
//    joints above it), jpos = 0, axis = normalised <axis>; <dynamics damping> -> Link::damping;
//  - inertia: com = <inertial><origin xyz>, the tensor rotated into the link frame by the
//    inertial origin's rpy (URDF rpy: R = Rz(y) Ry(p) Rx(r));
//  - the root link is welded to the world (merged into body 0) unless `floating_base`, which
//    gives it a free joint (qpos0 = identity pose); a joint whose parent is the undeclared
//    link "world" (Drake style) attaches to the world too;
//  - every URDF link merged by a fixed joint (and the root) becomes a Site of the body it was
//    merged into, so end-effector frames stay addressable;
//  - every <collision> geometry becomes an ArticulationModel::shapes entry on its body's link
//    (link -1 when the body is welded to the world): box (half extents), sphere, cylinder
//    (radius, half length along z) and mesh (model.meshes, loaded with its scale when
//    UrdfLoadOptions::collision_meshes; a mesh that cannot be read is listed in `unsupported`
//    and left without vertices, which ContactStepper rejects naming the file);
//  - with UrdfLoadOptions::visual_shapes, every <visual> geometry too, as a shape that never
//    collides (contype = conaffinity = 0), listed before its link's collision shapes;
//  - visual and collision geometry is also listed in `geoms`, with mesh
//    filenames resolved to absolute paths: relative to the URDF's directory, `file://` as is,
//    `package://pkg/rest` to the nearest ancestor directory named `pkg` (or containing pkg/),
//    else to the URDF's directory + rest.
//  - ignored physics is listed in `unsupported` with its element and count: a link's <contact>
//    (PyBullet's lateral_friction, ...), a joint's non-zero <dynamics friction>.
// Unreadable or malformed files throw InputError naming the file and the reason.
#include <string>
#include <vector>

#include "rigid/model.hpp"

namespace splatsim::rigid {

struct UrdfGeom {
  enum class Kind : int { Box, Sphere, Cylinder, Mesh };
  std::string link;       // URDF link that declared it
  int body = 0;           // model body it is attached to (after fixed-joint merging)
  bool collision = false;  // false = visual
  Kind kind = Kind::Box;
  V3 pos{{0, 0, 0}};              // pose in the body frame
  double quat[4] = {1, 0, 0, 0};  // w x y z
  double size[3] = {0, 0, 0};     // box: full extents; sphere: radius; cylinder: radius, length
  std::string filename;           // mesh: absolute path
  V3 scale{{1, 1, 1}};            // mesh scale
};

struct UrdfLoadOptions {
  bool floating_base = false;  // free joint at the root link instead of welding it to the world
  bool collision_meshes = true;  // load collision mesh vertices and triangles (assimp)
  // Also every <visual> geometry as a shape with contype = conaffinity = 0: drawn in the splat
  // output (solvers/rigid/surface_gaussians.hpp), never collided, no SDF; its mesh is loaded
  // like a collision mesh (one that cannot be read is listed in `unsupported`).
  bool visual_shapes = false;
};

struct UrdfLoadResult {
  ArticulationModel model;
  std::vector<UrdfGeom> geoms;
  std::vector<std::string> unsupported;  // e.g. "mimic", "transmission" (deduplicated)
  std::vector<std::string> inferred_inertia;  // links without <inertial>: from their collision geometry at 1000 kg/m^3
};

UrdfLoadResult load_urdf(const std::string& path, const UrdfLoadOptions& opt = {});

// Resolves a URDF mesh filename against the URDF file's directory (see above).
std::string resolve_urdf_filename(const std::string& filename, const std::string& urdf_dir);

}  // namespace splatsim::rigid
