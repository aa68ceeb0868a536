#pragma once
// Host preparation of a scene's rigid objects (solver = "rigid"): every robot file and shape
// body becomes one articulation of a combined model (rigid/assemble.hpp), with its initial
// state and PD controller. Bad input (unknown joint, unreadable robot, open mesh) throws a
// SceneError at the object's key.
#include <string>
#include <vector>

#include "assets/assets.hpp"
#include "rigid/assemble.hpp"
#include "rigid/integrator.hpp"
#include "rigid/pd_schedule.hpp"
#include "scene/scene.hpp"
#include "solvers/rigid/rigid_keys.hpp"
#include "solvers/rigid/surface_gaussians.hpp"

namespace splatsim {

struct RigidObjectInit {
  int scene_index = 0;
  rigid::ArticulationRange range;
  std::vector<int> controlled_dofs;  // global dof indices the PD controller drives
  bool gravity_compensation = false;
  std::vector<int> motors;         // indices into model.actuators of its motor actuators
  rigid::PdSchedule motor_schedule;  // their controls over time (empty: zero)
  rigid::PdSchedule schedule;        // targets for controlled_dofs (empty: fixed targets in pd)
  // A body made of splat Gaussians: which ones, and its frame at the start (centre of mass,
  // principal axes) so that they move with it.
  std::vector<std::uint32_t> gaussians;
  rigid::V3 c0{{0, 0, 0}};
  rigid::M3 R0 = identity3<double>();
};

struct RigidSetup {
  rigid::ArticulationModel model;  // the forest of all the scene's rigid objects
  std::vector<RigidObjectInit> objects;
  std::vector<double> qpos, qvel;  // initial state
  std::vector<rigid::PdController> pd;  // nv: gains and initial targets
  std::vector<std::string> warnings;    // e.g. elements of a robot file that were skipped
  SurfaceGaussians surfels;             // virtual assets as Gaussians (rigid.gaussian_spacing)
};

RigidSetup prepare_rigid_objects(const Scene& scene, const Assets& assets, const std::vector<int>& ids);

// The robot file of a rigid object (`robot` key) as a model, its warnings appended; bad input
// throws a SceneError at `key`.robot. prepare_rigid_objects uses it; so does the memory estimate.
rigid::ArticulationModel load_robot_model(const ObjectSpec& o, const std::string& key, std::vector<std::string>& warnings);

// What `splatsim plan` checks (SolverInfo::validate): prepare_rigid_objects, which loads every
// robot file and checks every key and collision mesh a run checks, without baking SDFs or
// building a solver. Returns the warnings the solver would print.
std::vector<std::string> validate_rigid_objects(const Scene& scene, const Assets& assets, const std::vector<int>& ids);

}  // namespace splatsim
