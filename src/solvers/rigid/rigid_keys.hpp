#pragma once
// The rigid solver's scene keys: the [rigid] table and what a solver = "rigid" object takes
// (docs/scene-format.md, "Rigid objects"), with the typed accessors of what the parser stored.
#include <string>
#include <vector>

#include "scene/keys.hpp"
#include "scene/scene.hpp"

namespace splatsim {

// A joint value named in the scene (joint name as in the robot file, value in rad or m).
struct JointValue {
  std::string joint;
  double value = 0;
  SourceLoc loc;
};

// PD targets (and motor controls) at a time; between keyframes both are linear in time.
struct Keyframe {
  double time = 0;  // s
  std::vector<JointValue> q;     // joint -> target, rad / m
  std::vector<JointValue> ctrl;  // MJCF motor actuator -> control (torque = gear x control)
  SourceLoc loc;
};

// What a `solver = "rigid"` object adds to the common object keys (docs/scene-format.md).
struct RigidObjectSpec {
  std::string robot;              // URDF (.urdf) or MJCF (.xml) file, resolved; empty: a body from `shape`
  SourceLoc robot_loc;
  Vec3d position{0, 0, 0};        // robot base position, m
  Vec3d rotation_deg{0, 0, 0};    // orientation (robot base or shape body), extrinsic x-y-z Euler, degrees
  bool floating_base = false;     // URDF robots: a free joint at the root instead of a weld
  bool fixed = false;             // shape bodies: welded to the world (a static obstacle)
  Vec3d angular_velocity{0, 0, 0};  // rad/s, world frame (shape bodies and floating bases)
  double friction = -1;           // Coulomb coefficient of its shapes; < 0: rigid.friction
  double gaussian_spacing = 0.005;  // m: surfel Gaussians on its shapes in the 3DGS export; 0: none
  std::vector<JointValue> initial;  // initial joint positions (rad / m); others: the file's reference
  std::string initial_key;          // initial = "name": an MJCF <keyframe><key>'s qpos instead
  SourceLoc initial_loc;
  // PD controller (absent: joints are passive). Gains per joint or one value for every joint.
  bool controlled = false;
  double kp = 0, kd = 0;          // N m/rad and N m s/rad (slide joints: N/m, N s/m)
  bool kp_set = false, kd_set = false;  // given in the scene (else the file's actuator gains, else 0)
  std::vector<JointValue> joint_kp, joint_kd;
  std::vector<Keyframe> keyframes;  // none: hold the initial configuration
  bool gravity_compensation = false;  // add the gravity torque g(q) to the PD torque
  SourceLoc controller_loc;
  double density = 0;             // kg/m^3, [object.material] of shape and splat bodies (robots: none)
};

// [rigid]: settings of the articulated rigid-body solver (SPEC 5.1).
struct RigidSettings {
  std::string integrator = "implicit_fast";  // implicit_fast | semi_implicit_euler (the contact stepper's)
  double dt = 0;                  // s; 0: simulation.max_dt caps the step
  int iterations = 50;            // PGS sweeps per step (upper bound)
  double tolerance = 1e-10;       // PGS stops when the largest impulse change is below this, N s
  double friction = 0.5;          // Coulomb coefficient (default for every shape)
  double restitution = 0;         // normal restitution coefficient in [0, 1]
  std::string correction = "split_impulse";  // split_impulse | baumgarte | none
  double erp = 0.2;               // fraction of penetration removed per step
  double slop = 1e-4;             // m, penetration left alone
  double margin = 0.005;          // m, contacts are generated for gaps below this
  bool ground = true;             // a ground plane z = 0
  bool self_collision = true;     // shapes of different links of one robot collide
  // The guard's physical bounds (exit 3 beyond them): slide and free-body linear speed, m/s, and
  // hinge, ball and free-body angular speed, rad/s.
  double max_speed = 1e3;
  double max_angular_speed = 1e4;
  SourceLoc loc;
};

// The [rigid] settings (defaults when the scene has none).
const RigidSettings& rigid_settings(const Scene& scene);
void set_rigid_settings(Scene& scene, const RigidSettings& settings);
// A rigid object's block (throws std::logic_error if the object is not a rigid object).
const RigidObjectSpec& rigid_spec(const ObjectSpec& o);
void set_rigid_spec(ObjectSpec& o, RigidObjectSpec spec);

void register_rigid_keys(KeyRegistry& keys);

}  // namespace splatsim
