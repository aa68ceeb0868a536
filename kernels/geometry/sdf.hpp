#pragma once
// Signed distance functions as device values (negative inside). A kernel asks any of them the
// same two questions, distance(x) and normal(x), and does not care which it has:
//  - SdfGrid: a distance field baked on a regular grid in the body's own frame (from a mesh,
//    by the host Embree backend), sampled trilinearly, with a correct far field.
//  - analytic primitives: plane, box, sphere, capsule, cylinder.
// The sampler implementations live in kernels/geometry/sdf_sampler.hpp.
#include "kernels/math/small_matrix.hpp"

namespace splatsim::geometry {

// Baked field: dist(i, j, k) at node origin + (i, j, k) * dx, in the body frame, m.
// Nodes span the mesh bounds plus `band` on every side; beyond the grid the sampler adds the
// distance to the grid box to the clamped value, so far queries are never garbage.
template <class Device>
struct SdfGrid {
  Kokkos::View<float***, Kokkos::LayoutRight, Device> dist;
  double origin[3] = {0, 0, 0};  // m
  double dx = 0;                 // m
  int n[3] = {0, 0, 0};          // nodes per axis
  double band = 0;               // padding beyond the mesh bounds, m
  // Optional (empty if not baked): unit gradient of the signed distance at each node,
  // grad(i, j, k, c), exact from the closest point (sign * (x - closest) / |x - closest|).
  Kokkos::View<float****, Kokkos::LayoutRight, Device> grad;
};

enum class SdfKind : int { Grid = 0, Plane, Box, Sphere, Capsule, Cylinder };

// Body placement: x_body = R^T (x_world - t). Analytic shapes are centred at the body origin.
template <class T>
struct SdfShape {
  SdfKind kind = SdfKind::Sphere;
  T R[3][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};  // body-to-world rotation
  T t[3] = {0, 0, 0};                              // body origin in the world, m
  T a[3] = {0, 0, 0};  // Box: half extents; Sphere: a[0] radius; Capsule: a[0] radius, a[1] half length (z);
                       // Cylinder: a[0] radius, a[1] half height (z); Plane: unit normal (z = 0 plane of the body if zero)
};

}  // namespace splatsim::geometry
