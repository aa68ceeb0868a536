#pragma once
// Host wrappers of the rigid-body dynamics (kernels/rigid/dynamics.hpp: FK, RNEA, CRBA on raw
// arrays) over an ArticulationModel and std::vector state.
#include <vector>

#include "kernels/rigid/dynamics.hpp"
#include "rigid/model.hpp"

namespace splatsim::rigid {

// ---------------------------------------------------------------- host wrappers
std::vector<LinkState> forward_kinematics(const ArticulationModel& m, const std::vector<double>& qpos);
// World pose of a body (MuJoCo xpos / xquat); body 0 (world) gives the identity.
void body_pose(const ArticulationModel& m, const std::vector<LinkState>& st, int body, V3& pos, double quat[4]);
// Centre of mass of a body in the world frame (MuJoCo xipos).
V3 body_com(const ArticulationModel& m, const std::vector<LinkState>& st, int body);
// tau = M qacc + C qdot + g (qacc empty = 0; M with armature), without passive
// (damping/stiffness) forces.
std::vector<double> inverse_dynamics(const ArticulationModel& m, const std::vector<double>& qpos,
                                     const std::vector<double>& qvel, const std::vector<double>& qacc = {});
// h = C(q, qdot) qdot + g(q), MuJoCo's qfrc_bias.
std::vector<double> bias_forces(const ArticulationModel& m, const std::vector<double>& qpos,
                                const std::vector<double>& qvel);
// M(q), row-major nv x nv, armature included.
std::vector<double> mass_matrix(const ArticulationModel& m, const std::vector<double>& qpos);

}  // namespace splatsim::rigid
