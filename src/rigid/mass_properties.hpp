#pragma once
// Mass properties of a homogeneous solid bounded by a closed triangle mesh (free rigid bodies
// from a mesh and a density, issue 5): the volume integrals of 1, x, x x^T over the solid, by the
// divergence theorem as a sum of signed tetrahedra (origin, v0, v1, v2) — exact for a closed,
// consistently outward-oriented surface (Tonon 2004's closed forms for a tetrahedron).
#include "assets/mesh.hpp"
#include "rigid/model.hpp"

namespace splatsim::rigid {

struct MassProperties {
  double volume = 0;  // m^3
  double mass = 0;    // kg
  V3 com{{0, 0, 0}};  // centre of mass, mesh coordinates, m
  M3 inertia{};       // about the centre of mass, mesh axes, kg m^2
};

// Throws InputError (naming `what`) if the enclosed volume is not positive (open, inside-out
// or flat meshes) or the density is not.
MassProperties mesh_mass_properties(const TriMesh& mesh, double density, const std::string& what);

// Solid primitives about their centre, axes of the primitive (cylinder axis = z).
M3 solid_box_inertia(double mass, const V3& half_extents);
M3 solid_sphere_inertia(double mass, double radius);
M3 solid_cylinder_inertia(double mass, double radius, double half_length);

}  // namespace splatsim::rigid
