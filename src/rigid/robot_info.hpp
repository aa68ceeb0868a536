#pragma once
// A summary of a robot file (what `splatsim info ROBOT.urdf|.xml` prints), as text or JSON:
// the joint tree, dofs, masses, limits, collision shapes, actuators and what the loader skipped.
#include <string>

namespace splatsim::rigid {

// Loads the URDF or MJCF file (InputError if it is malformed) and describes it.
std::string robot_info_text(const std::string& path);
std::string robot_info_json(const std::string& path);
bool looks_like_robot_path(const std::string& path);  // .urdf, or .xml / .mjcf

}  // namespace splatsim::rigid
