#pragma once
// MJCF (MuJoCo XML) loader for the subset robots use: <include file>, <compiler angle,
// eulerseq, inertiafromgeom>, <option timestep gravity>, <default> classes (joint, geom, site)
// with childclass/class, <worldbody>/<body> (pos, quat/axisangle/euler/xyaxes/zaxis),
// <joint> (hinge, slide, ball, free), <freejoint>, <inertial> (pos, orientation, mass,
// diaginertia/fullinertia), <geom> (sphere, capsule, cylinder, box, ellipsoid; size or
// fromto; mass or density) for inertia inferred from geoms as MuJoCo does, and <site>.
// Elements outside the subset are skipped and listed in `unsupported` of the result.
// Malformed input throws InputError naming the file, element and line.
#include <string>
#include <vector>

#include "rigid/model.hpp"

namespace splatsim::rigid {

struct MjcfLoadResult {
  ArticulationModel model;
  std::vector<std::string> unsupported;  // "tag" of each element kind skipped (deduplicated)
};

MjcfLoadResult load_mjcf(const std::string& path);

}  // namespace splatsim::rigid
