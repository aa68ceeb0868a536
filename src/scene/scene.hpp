#pragma once
// The validated scene: plain host data, no Kokkos. Produced by load_scene(), read by the
// Plan and the World. Every value is in SI units (m, s, kg, Pa); see docs/scene-format.md.
#include <array>
#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <typeinfo>
#include <utility>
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

// An owner's parsed keys, type-erased so the Scene need not know the owner's types: immutable,
// shared by copies of the Scene. The owner reads it back with get<T>() (null on a type mismatch).
class Params {
 public:
  Params() = default;
  template <class T>
  static Params of(T value) {
    Params p;
    p.data_ = std::make_shared<const T>(std::move(value));
    p.type_ = &typeid(T);
    return p;
  }
  template <class T>
  const T* get() const {
    return type_ && *type_ == typeid(T) ? static_cast<const T*>(data_.get()) : nullptr;
  }
  explicit operator bool() const { return data_ != nullptr; }

 private:
  std::shared_ptr<const void> data_;
  const std::type_info* type_ = nullptr;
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

// How a splat object's volume is filled with particles (SPEC 2).
struct FillSpec {
  double threshold = 0.3;           // opacity-field threshold sigma_th: inside where d(x) > threshold
  bool interior_gaussians = false;  // filled particles are exported as Gaussians too (tearing objects)
  double ghost_spacing = 0;         // ghost particle spacing in units of mpm.cell_size; 0 = no ghosts
};

struct ObjectSpec {
  std::string name;
  std::string solver = "mpm";
  SourceLoc solver_loc;           // where `solver` was given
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
  Params params;                  // the solver's own keys (e.g. rigid_spec(o), mpm_spec(o) in its folder)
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

struct OutputSpec {
  std::string dir;                // empty: out/<scene file stem>
  bool ply = true;                // 3DGS .ply per frame
  bool hdf5 = true;               // HDF5 state per frame + XDMF index
  int every = 1;                  // write every n-th frame
  int checkpoint_every = 1;       // frames between checkpoints for --resume (0: none)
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

// The splat's static background (Gaussians no object takes) as a collider for every solver: the
// signed distance field of its opacity occupancy inside a region of interest.
struct BackgroundColliderSpec {
  bool enabled = false;
  Vec3d min{0, 0, 0}, max{0, 0, 0};  // m, simulation frame: the region (default: the domain)
  double cell_size = 0;           // m, occupancy grid; 0: mpm.cell_size if the scene has one, else 1/64 of the region's longest side
  double threshold = 0.3;         // opacity field d(x) above which a cell is solid
  double thickness = 0;           // m: the surface is moved this far out of the occupied cells (seals thin or holey surfaces)
  WallKind boundary = WallKind::Friction;
  double friction = 0.5;
  SourceLoc loc;
};

struct SplatSpec {
  std::string file;               // the 3DGS .ply (resolved against the scene file's directory); empty: none
  bool static_every_frame = false;  // Gaussians no object takes: written once (static.ply) or every frame
  // Placement of the capture in the simulation frame, x_sim = scale R x_capture + translation.
  double scale = 1;               // capture units -> m
  Vec3d rotation_deg{0, 0, 0};    // extrinsic x-y-z Euler angles
  Vec3d translation{0, 0, 0};     // m
  BackgroundColliderSpec collider;
  SourceLoc loc;
};

struct Scene {
  std::string path;               // the scene file, as given
  Simulation sim;
  Domain domain;
  // Tables owned by solvers and couplers ([mpm], [rigid], [coupling.<mechanism>]), by dotted
  // path, each as its owner parsed it (defaults when the file omits it); see scene/keys.hpp.
  std::vector<std::pair<std::string, Params>> tables;
  const Params* table(const std::string& path) const;
  void set_table(const std::string& path, Params p);
  OutputSpec output;
  SplatSpec splat;
  std::vector<ObjectSpec> objects;
  std::vector<ColliderSpec> colliders;
};

// Parses and validates; throws SceneError (file, line, key) on any bad input.
Scene load_scene(const std::string& path);
Scene parse_scene(const std::string& toml_text, const std::string& path_for_messages);

}  // namespace splatsim
