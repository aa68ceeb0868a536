#pragma once
// The XPBD solver's scene keys (docs/scene-format.md, "XPBD objects"): the [xpbd] table and what a
// solver = "xpbd" object takes, with the typed accessors of what the parser stored.
#include <string>
#include <vector>

#include "scene/keys.hpp"
#include "scene/scene.hpp"

namespace splatsim {

// [xpbd]
struct XpbdSettings {
  int substeps = 20;      // XPBD substeps per World substep ("small steps", Macklin et al. 2019)
  int iterations = 1;     // constraint sweeps per XPBD substep
  bool pbd = false;       // formulation = "pbd": lambda not accumulated (alpha acts as a stiffness per iteration)
  bool jacobi = false;    // parallel = "jacobi": atomics + averaging instead of graph colouring
  double damping = 0;     // 1/s, linear velocity damping v /= (1 + damping h)
  double max_strain = 10; // guard: a distance constraint stretched by more than this (|C| / l0) is a NumericalError
};

struct XpbdPin {
  Vec3d point{0, 0, 0};   // m; the object's particle nearest to it is attached there
  double compliance = 0;  // m/N; 0: the particle is fixed (kinematic) at the point
  SourceLoc loc;
};

// What a `solver = "xpbd"` object adds to the common keys.
struct XpbdObjectSpec {
  std::string kind = "cloth";   // "cloth" | "soft_body" | "fluid"
  bool grid = false;            // cloth: shape = "grid" (generated); else shape = "mesh" (o.shape). Soft bodies: shape = "box" (o.shape)
  Vec3d size{1, 1, 0};          // grid: edge lengths along x, y, z (exactly one 0: the grid's normal axis), m
  int resolution[3] = {2, 2, 1};  // grid: particles along x, y, z (1 along the normal axis); soft box: lattice particles per axis
  Vec3d rotation_deg{0, 0, 0};  // grid: extrinsic x-y-z Euler angles about `center`, degrees
  double density = 0.1;         // cloth: areal density, kg/m^2; soft bodies: kg/m^3 (default 1000)
  double youngs_modulus = 1e5;  // soft bodies, Pa
  double poisson_ratio = 0.3;   // soft bodies, [0, 0.5]; 0.5: incompressible
  double stretch_compliance = 0;     // m/N (distance constraints on the triangle edges)
  double bending_compliance = 1;     // 1/(N m): rad^2/J (dihedral) or 1/J (isometric) per edge shared by two triangles
  bool isometric_bending = false;    // bending = "isometric" (Bergou et al. 2006) instead of "dihedral"
  double thickness = 0.005;     // m, distance kept from walls and colliders (and, with self_collision, between particles)
  bool self_collision = false;  // cloth: particle-particle collisions within the cloth and with other such cloth
  double xsph = 0.01;           // fluid: XSPH viscosity coefficient
  std::vector<XpbdPin> pins;
};

const XpbdSettings& xpbd_settings(const Scene& scene);
void set_xpbd_settings(Scene& scene, const XpbdSettings& settings);
const XpbdObjectSpec& xpbd_spec(const ObjectSpec& o);
void set_xpbd_spec(ObjectSpec& o, XpbdObjectSpec spec);

void register_xpbd_keys(KeyRegistry& keys);

}  // namespace splatsim
