#pragma once
// Host-side construction of SDF samplers (kernels/geometry/sdf_sampler.hpp): analytic shapes,
// placement, and samplers over a baked SdfGrid. Bad arguments throw std::invalid_argument.
#include <cmath>
#include <stdexcept>

#include "kernels/geometry/sdf_sampler.hpp"

namespace splatsim::geometry {

template <class T>
SdfShape<T> sdf_place(SdfShape<T> s, const T R[3][3], const T t[3]) {
  for (int i = 0; i < 3; ++i) {
    s.t[i] = t[i];
    for (int j = 0; j < 3; ++j) s.R[i][j] = R[i][j];
  }
  return s;
}
template <class T>
SdfShape<T> sdf_translate(SdfShape<T> s, T tx, T ty, T tz) {
  s.t[0] = tx; s.t[1] = ty; s.t[2] = tz;
  return s;
}
// Half-space below the plane through `point` with outward normal (nx, ny, nz) (normalised here).
template <class T>
SdfShape<T> sdf_plane(T nx, T ny, T nz, T px = T(0), T py = T(0), T pz = T(0)) {
  const T len = kmath::sqrt(nx * nx + ny * ny + nz * nz);
  if (!(len > T(0))) throw std::invalid_argument("sdf_plane: zero normal");
  SdfShape<T> s;
  s.kind = SdfKind::Plane;
  s.a[0] = nx / len; s.a[1] = ny / len; s.a[2] = nz / len;
  return sdf_translate(s, px, py, pz);
}
template <class T>
SdfShape<T> sdf_box(T hx, T hy, T hz) {
  if (!(hx >= T(0) && hy >= T(0) && hz >= T(0))) throw std::invalid_argument("sdf_box: negative half extent");
  SdfShape<T> s;
  s.kind = SdfKind::Box;
  s.a[0] = hx; s.a[1] = hy; s.a[2] = hz;
  return s;
}
template <class T>
SdfShape<T> sdf_sphere(T radius) {
  if (!(radius >= T(0))) throw std::invalid_argument("sdf_sphere: negative radius");
  SdfShape<T> s;
  s.kind = SdfKind::Sphere;
  s.a[0] = radius;
  return s;
}
template <class T>
SdfShape<T> sdf_capsule(T radius, T half_length) {
  if (!(radius >= T(0) && half_length >= T(0))) throw std::invalid_argument("sdf_capsule: negative size");
  SdfShape<T> s;
  s.kind = SdfKind::Capsule;
  s.a[0] = radius; s.a[1] = half_length;
  return s;
}
template <class T>
SdfShape<T> sdf_cylinder(T radius, T half_height) {
  if (!(radius >= T(0) && half_height >= T(0))) throw std::invalid_argument("sdf_cylinder: negative size");
  SdfShape<T> s;
  s.kind = SdfKind::Cylinder;
  s.a[0] = radius; s.a[1] = half_height;
  return s;
}

// Analytic sampler (shape.kind must not be Grid).
template <class T, class Device>
SdfSampler<T, Device> make_sdf_sampler(const SdfShape<T>& shape) {
  if (shape.kind == SdfKind::Grid) throw std::invalid_argument("make_sdf_sampler: a Grid shape needs an SdfGrid");
  SdfSampler<T, Device> s;
  s.shape = shape;
  return s;
}

// Grid sampler: the baked field with the body placement of `placement` (its R and t; kind and a
// are ignored). The View is shared, not copied.
template <class T, class Device>
SdfSampler<T, Device> make_sdf_sampler(const SdfGrid<Device>& grid, const SdfShape<T>& placement = SdfShape<T>()) {
  for (int a = 0; a < 3; ++a)
    if (grid.n[a] < 2) throw std::invalid_argument("make_sdf_sampler: an SdfGrid needs at least 2 nodes per axis");
  if (!(grid.dx > 0)) throw std::invalid_argument("make_sdf_sampler: SdfGrid dx must be positive");
  for (int a = 0; a < 3; ++a)
    if (static_cast<int>(grid.dist.extent(a)) != grid.n[a])
      throw std::invalid_argument("make_sdf_sampler: SdfGrid n does not match its dist View");
  if (grid.dist.stride(2) != 1) throw std::invalid_argument("make_sdf_sampler: SdfGrid dist must be contiguous in k");
  SdfSampler<T, Device> s;
  s.shape = placement;
  s.shape.kind = SdfKind::Grid;
  s.dist = grid.dist;
  s.dx = static_cast<T>(grid.dx);
  s.inv_dx = static_cast<T>(1.0 / grid.dx);
  for (int a = 0; a < 3; ++a) {
    s.n[a] = grid.n[a];
    s.origin[a] = static_cast<T>(grid.origin[a]);
    s.hi[a] = static_cast<T>(grid.origin[a] + (grid.n[a] - 1) * grid.dx);
  }
  s.stride[0] = static_cast<long>(grid.dist.stride(0));
  s.stride[1] = static_cast<long>(grid.dist.stride(1));
  return s;
}

}  // namespace splatsim::geometry
