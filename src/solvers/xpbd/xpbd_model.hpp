#pragma once
// The host-side description of an XPBD system before it goes to the device: particles,
// constraints per type (in the order of XpbdConstraints), triangles for the export, objects.
// Built from the scene (build_xpbd_model) or in code (tests, bench). Host only: no Kokkos.
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "assets/mesh.hpp"
#include "common/geometry.hpp"

namespace splatsim {

struct XpbdHostConstraints {
  std::string name;  // the type's name ("distance", ...)
  int arity = 0, num_params = 0, rows = 1;
  std::vector<int> idx;            // size() * arity particle indices
  std::vector<double> params;      // size() * num_params rest values
  std::vector<double> compliance;  // size() * rows: alpha per constraint row
  std::vector<int> object;         // owning object per constraint
  std::vector<int> colour_start;   // after colour(): constraints of colour k are [start[k], start[k+1])
  int size() const { return static_cast<int>(object.size()); }
};

struct XpbdObject {
  std::string name;
  std::string kind = "cloth";  // "cloth" | "soft_body" | "fluid"
  int tet_begin = 0, tet_end = 0;  // soft bodies: their tets in XpbdModel::tets
  int begin = 0, end = 0;          // particle range
  int tri_begin = 0, tri_end = 0;  // triangle range
  Vec3d color{0.8, 0.8, 0.8};
  double opacity = 0.95;
  bool self_collision = false;  // cloth: its particles collide with each other (and other such cloth)
  double spacing = 0;           // fluid: lattice spacing s, m
  double rest_density = 0;      // fluid: kg/m^3
  double xsph = 0;              // fluid: XSPH coefficient
};

struct XpbdModel {
  std::vector<Vec3d> x, v;
  std::vector<double> inv_mass;   // 1/kg, 0: kinematic
  std::vector<double> radius;     // m
  std::vector<XpbdHostConstraints> constraints;  // one per type of XpbdConstraints
  std::vector<std::array<int, 3>> triangles;      // global particle indices (cloth; soft bodies' surfaces)
  std::vector<std::array<int, 4>> tets;           // soft bodies, positively oriented
  std::vector<XpbdObject> objects;

  XpbdModel();  // one empty set per constraint type
  int add_particle(const Vec3d& x, const Vec3d& v, double mass, double radius);  // mass 0: kinematic
  // Appends a constraint of the type named `type` (throws std::logic_error for an unknown type or wrong sizes).
  void add_constraint(const std::string& type, const std::vector<int>& particles, const std::vector<double>& params,
                      double compliance, int object);
  // A constraint of several rows (e.g. neo_hookean): one compliance per row.
  void add_constraint(const std::string& type, const std::vector<int>& particles, const std::vector<double>& params,
                      const std::vector<double>& compliances, int object);
  XpbdHostConstraints& set(const std::string& type);
  const XpbdHostConstraints& set(const std::string& type) const;
  int particle_count() const { return static_cast<int>(x.size()); }
};

// A flat grid of res[a] particles along each axis (one axis 1: its normal), edge lengths size,
// centred at `center` and turned by the extrinsic x-y-z Euler angles rotation_deg; two triangles
// per cell (alternating diagonals), wound counter-clockwise seen from +normal.
TriMesh make_grid_mesh(const Vec3d& center, const Vec3d& size, const int res[3], const Vec3d& rotation_deg);

struct ClothParams {
  double density = 0.1;             // kg/m^2
  double stretch_compliance = 0;    // m/N
  double bending_compliance = 1;    // 1/(N m)
  bool isometric_bending = false;   // Bergou et al.'s isometric bending instead of the dihedral angle
  double thickness = 0.005;         // m
  Vec3d velocity{0, 0, 0};          // m/s
  bool self_collision = false;      // particle-particle collisions at distance thickness
  struct Pin {
    Vec3d point;
    double compliance = 0;
  };
  std::vector<Pin> pins;
};

// Adds a cloth object: a particle per vertex (mass: density times a third of each adjacent
// triangle's area), a distance constraint per edge, a dihedral bending constraint per edge shared
// by two triangles (rest angle from the mesh; or, with isometric_bending, an isometric_bending
// constraint with Q from the mesh's rest shape), the pins (the nearest particle to each point:
// kinematic at the point, or an attachment constraint). Returns the object's index.
int add_cloth(XpbdModel& model, const std::string& name, const TriMesh& mesh, const ClothParams& params,
              const Vec3d& color, double opacity);

struct SoftBodyParams {
  double density = 1000;          // kg/m^3
  double youngs_modulus = 1e5;    // Pa
  double poisson_ratio = 0.3;     // in [0, 0.5]; 0.5: incompressible (hydrostatic row with alpha = 0)
  double thickness = 0.005;       // m
  Vec3d velocity{0, 0, 0};        // m/s
};

// Adds a soft body: a lattice of res[a] >= 2 particles along each axis filling the box (center,
// size), six tetrahedra per cell (Kuhn subdivision, conforming), a particle's mass a quarter of each
// adjacent tet's volume times density; per tet the stable Neo-Hookean deviatoric row
// (alpha = 1 / (mu V0)) and hydrostatic row (alpha = 1 / (lambda V0), gamma = 1 + mu / lambda)
// (one two-row neo_hookean constraint, solved together); for poisson_ratio = 0.5 the hydrostatic row has
// alpha = 0 and gamma = 1 (incompressible: det F = 1).
// The boundary faces become the object's triangles (export). Returns the object's index.
int add_soft_body(XpbdModel& model, const std::string& name, const Vec3d& center, const Vec3d& size, const int res[3],
                  const SoftBodyParams& params, const Vec3d& color, double opacity);
// The same over the lattice cells with keep[cell] != 0 only (cell (i, j, k) of the
// (res[0]-1) x (res[1]-1) x (res[2]-1) cells at index (i (res[1]-1) + j) (res[2]-1) + k), with a
// particle for every lattice vertex a kept cell uses: a closed mesh cut out of its bounding box.
int add_soft_body(XpbdModel& model, const std::string& name, const Vec3d& center, const Vec3d& size, const int res[3],
                  const std::vector<std::uint8_t>& keep, const SoftBodyParams& params, const Vec3d& color, double opacity);

struct FluidParams {
  double density = 1000;   // rest density, kg/m^3
  double xsph = 0.01;      // XSPH viscosity coefficient c
  Vec3d velocity{0, 0, 0}; // m/s
};

// Adds a position-based fluid block: a lattice of res[a] >= 2 particles along each axis filling
// the box (equal spacing s along every axis required), mass density * s^3 each, radius s / 2
// (kept from walls and colliders). The solver's PBF kernel radius is h = 2 s. Returns the object.
int add_fluid_block(XpbdModel& model, const std::string& name, const Vec3d& center, const Vec3d& size, const int res[3],
                    const FluidParams& params, const Vec3d& color, double opacity);

// Greedy graph colouring of every constraint set (constraints sharing a particle get different
// colours), then a stable sort by colour; fills colour_start. Deterministic.
void colour_constraints(XpbdModel& model);

}  // namespace splatsim
