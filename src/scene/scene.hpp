#pragma once
// The validated scene: plain host data, no Kokkos. Produced by load_scene(), read by the
// Plan and the World. Every value is in SI units (m, s, kg, Pa); see docs/scene-format.md.
#include <array>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "common/errors.hpp"
#include "common/geometry.hpp"
#include "splat/selection.hpp"

namespace splatsim {

// Where a value came from, for error messages: "scene.toml:12:3".
struct SourceLoc {
  std::string file;
  int line = 0;
  int column = 0;
};

// Bad input: names the file, line and key. The CLI maps it to exit code 2.
class SceneError : public InputError {
 public:
  SceneError(const SourceLoc& loc, const std::string& key, const std::string& what);
  const SourceLoc& loc() const { return loc_; }
  const std::string& key() const { return key_; }

 private:
  SourceLoc loc_;
  std::string key_;
};

enum class ShapeKind { Box, Sphere, Cylinder, Mesh, Plane, Capsule };

struct Shape {
  ShapeKind kind = ShapeKind::Box;
  Vec3d center{0, 0, 0};       // m
  Vec3d size{0, 0, 0};         // box edge lengths, m
  double radius = 0;           // sphere, cylinder; m
  double height = 0;           // cylinder length along `axis`, m
  int axis = 2;                // cylinder axis: 0 = x, 1 = y, 2 = z
  std::string file;            // mesh: triangle mesh file (resolved against the scene's directory)
  double scale = 1;            // mesh: uniform scale of the file's coordinates to m
  Vec3d rotation_deg{0, 0, 0}; // mesh and colliders: extrinsic x-y-z Euler angles, degrees
  Vec3d normal{0, 0, 1};       // plane collider: outward unit normal
  // Box, sphere, cylinder only (meshes are measured from their file):
  bool contains(const Vec3d& p) const;
  Aabb bounds() const;
  double volume() const;       // m^3
};

struct Material {
  std::string model = "fixed_corotated";  // constitutive model name
  double density = 1000;                  // kg/m^3
  double youngs_modulus = 1e5;            // Pa
  double poisson_ratio = 0.3;             // -
  double mu() const { return youngs_modulus / (2 * (1 + poisson_ratio)); }
  double lambda() const {
    return youngs_modulus * poisson_ratio / ((1 + poisson_ratio) * (1 - 2 * poisson_ratio));
  }
  // P-wave speed sqrt((lambda + 2 mu) / rho), m/s: bounds the explicit time step.
  double wave_speed() const;
};

// How a splat object's volume is filled with particles (SPEC 2).
struct FillSpec {
  double threshold = 0.3;           // opacity-field threshold sigma_th: inside where d(x) > threshold
  bool interior_gaussians = false;  // filled particles are exported as Gaussians too (tearing objects)
  double ghost_spacing = 0;         // ghost particle spacing in units of mpm.cell_size; 0 = no ghosts
};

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
  // PD controller (absent: joints are passive). Gains per joint or one value for every joint.
  bool controlled = false;
  double kp = 0, kd = 0;          // N m/rad and N m s/rad (slide joints: N/m, N s/m)
  bool kp_set = false, kd_set = false;  // given in the scene (else the file's actuator gains, else 0)
  std::vector<JointValue> joint_kp, joint_kd;
  std::vector<Keyframe> keyframes;  // none: hold the initial configuration
  bool gravity_compensation = false;  // add the gravity torque g(q) to the PD torque
  SourceLoc controller_loc;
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
  SourceLoc loc;
};

struct ObjectSpec {
  std::string name;
  std::string solver = "mpm";
  SourceLoc solver_loc;           // where `solver` was given (the Plan reports unknown solvers)
  Material material;
  Shape shape;                    // for shape objects
  bool from_splat = false;        // true: the object is the splat's Gaussians inside `select`
  Selection select;
  SourceLoc select_loc;
  FillSpec fill;
  Vec3d velocity{0, 0, 0};        // initial velocity, m/s
  Vec3d color{0.8, 0.8, 0.8};     // exported Gaussian colour, linear RGB in [0, 1]
  double opacity = 0.95;          // exported Gaussian opacity in (0, 1)
  double sample_spacing = 0.5;    // Poisson-disk minimum distance, in units of mpm.cell_size
  std::uint64_t seed = 1;         // sampler seed (same seed, same particles)
  RigidObjectSpec rigid;          // solver = "rigid" only
  SourceLoc loc;                  // where the [[object]] table starts
};

enum class WallKind { Sticky, Slip, Friction };

struct Domain {
  Vec3d min{0, 0, 0};             // m
  Vec3d max{1, 1, 1};             // m
  WallKind boundary = WallKind::Slip;
  double friction = 0.0;          // Coulomb coefficient for WallKind::Friction
};

struct Simulation {
  double duration = 1.0;          // s
  double fps = 30;                // frames per simulated second
  double max_dt = 1e-3;           // substep cap, s
  double cfl = 0.4;               // safety factor on the CFL and wave-speed limits
  Vec3d gravity{0, 0, -9.81};     // m/s^2
};

struct MpmSettings {
  double cell_size = 0.02;        // grid spacing dx, m
};

struct OutputSpec {
  std::string dir;                // empty: out/<scene file stem>
  bool ply = true;                // 3DGS .ply per frame
  bool hdf5 = true;               // HDF5 state per frame + XDMF index
  int every = 1;                  // write every n-th frame
};

// A static boundary for MPM: its signed distance field acts on grid nodes like a domain wall.
struct ColliderSpec {
  std::string name;
  Shape shape;                    // Mesh, Plane, Box, Sphere, Cylinder or Capsule (axis: body z)
  WallKind boundary = WallKind::Slip;
  double friction = 0;
  int resolution = 64;            // mesh SDF: cells along the longest side of the mesh
  SourceLoc loc;
};

struct SplatSpec {
  std::string file;               // the 3DGS .ply (resolved against the scene file's directory); empty: none
  bool static_every_frame = false;  // Gaussians no object takes: written once (static.ply) or every frame
  SourceLoc loc;
};

struct Scene {
  std::string path;               // the scene file, as given
  Simulation sim;
  Domain domain;
  MpmSettings mpm;
  RigidSettings rigid;
  OutputSpec output;
  SplatSpec splat;
  std::vector<ObjectSpec> objects;
  std::vector<ColliderSpec> colliders;
};

// Parses and validates; throws SceneError (file, line, key) on any bad input.
Scene load_scene(const std::string& path);
Scene parse_scene(const std::string& toml_text, const std::string& path_for_messages);

}  // namespace splatsim
