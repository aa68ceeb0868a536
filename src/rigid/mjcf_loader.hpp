#pragma once
// MJCF (MuJoCo XML) loader for the subset robots use: <include file>, <compiler angle,
// eulerseq, inertiafromgeom>, <option timestep gravity>, <default> classes (joint, geom, site)
// with childclass/class, <worldbody>/<body> (pos, quat/axisangle/euler/xyaxes/zaxis),
// <joint> (hinge, slide, ball, free), <freejoint>, <inertial> (pos, orientation, mass,
// diaginertia/fullinertia), <geom> (sphere, capsule, cylinder, box, ellipsoid; size or
// fromto; mass or density) for inertia inferred from geoms as MuJoCo does, <site>, and
// <actuator> motor/position/velocity on hinge/slide joints (ArticulationModel::actuators).
// Collision: every <geom> of type sphere, capsule (size or fromto), cylinder, box or mesh
// (<asset><mesh file scale>, <compiler meshdir>) becomes an ArticulationModel::shapes entry on
// its body's (last) link, with contype/conaffinity and the first friction value (MuJoCo's
// default 1 when absent; condim and the other solver attributes are ignored); worldbody geoms
// are world-fixed shapes (link -1), except a plane at z = 0 facing +z, which is the model's
// ground (only one). <contact><exclude body1 body2> fills contact_excludes. Mesh geoms give
// their mass properties (as a closed solid) when the inertia comes from geoms.
// <keyframe><key name qpos> are kept (MjcfLoadResult::keyframes; a scene's `initial = "name"`
// starts the robot there); a key's qvel, act, mocap and ctrl are listed as skipped.
// Elements outside the subset are skipped and listed in `unsupported` of the result, and so are
// attributes that change MuJoCo's physics but not this model's, with their element and how many
// elements carry them (defaults included): joint frictionloss, margin and the limit and friction
// solref/solimp; geom solref, solimp, condim other than 3, margin and gap.
// Malformed input throws InputError naming the file, element and line.
#include <string>
#include <vector>

#include "rigid/model.hpp"

namespace splatsim::rigid {

// A <keyframe><key>: a named configuration in MuJoCo's qpos layout (ArticulationModel::qpos0's).
struct MjcfKeyframe {
  std::string name;
  std::vector<double> qpos;  // model.nq values (rad, m; free joints: position, then quaternion w x y z)
  int line = 0;
  std::string problem;       // non-empty: qpos is not nq numbers (file, line, both counts); unusable
};

struct MjcfLoadResult {
  ArticulationModel model;
  std::vector<std::string> unsupported;  // "tag" of each element kind skipped (deduplicated), and
                                         // "<tag attribute> (N tags)" for ignored attributes
  std::vector<MjcfKeyframe> keyframes;   // in file order
};

MjcfLoadResult load_mjcf(const std::string& path);

}  // namespace splatsim::rigid
