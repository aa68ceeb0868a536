#pragma once
// Device-side SDF sampler: one value type answers distance(x) and distance_normal(x, n) in WORLD
// coordinates for a baked grid (SdfKind::Grid) or an analytic primitive, dispatched by a switch
// on the kind (no dynamic dispatch, no exceptions, nothing from the standard library in device code). Copy it by value into
// kernels.
//
// Conventions (see sdf.hpp): negative inside; x_body = R^T (x_world - t); normals are unit, point
// out of the solid (the direction of increasing distance) and are returned in the world frame.
//
// Grid kind: nodes at origin + (i, j, k) dx, box B = [origin, origin + (n - 1) dx].
//  - inside B: trilinear interpolation of dist;
//  - gradient: central differences of the trilinear interpolant with step dx, which equals the
//    trilinear interpolation of the nodal central differences (one-sided at the first/last node)
//    and is therefore continuous across cell faces (the raw derivative of the trilinear
//    interpolant jumps there); distance_normal normalises it;
//  - outside B: the query is clamped to B, sampled there, and |x - clamp(x)| is added, so far
//    queries are a consistent upper bound of the true distance (to interpolation error) and never
//    garbage (finite at 1e6 m); the normal there is (x - clamp(x)) / |x - clamp(x)|, pointing from
//    the box toward the query.
//  - a degenerate gradient (zero, e.g. at a sphere's centre) gives the body +z axis.
// Analytic kinds (exact distances, exact gradients away from the medial axis):
//  Plane: unit normal a (body +z if a is zero) through the body origin, d = a . x_b;
//  Box: half extents a; Sphere: radius a[0]; Capsule: radius a[0], segment z in [-a[1], a[1]];
//  Cylinder: radius a[0], capped at z = +-a[1].
//
// Samplers are built on the host by src/geometry/sdf_factory.hpp (make_sdf_sampler, sdf_plane,
// sdf_box, sdf_sphere, sdf_capsule, sdf_cylinder, sdf_place).
#include "kernels/geometry/sdf.hpp"

namespace splatsim::geometry {

template <class T, class Device>
struct SdfSampler {
  using value_type = T;
  using device_type = Device;

  SdfShape<T> shape;
  // Grid kind only (empty otherwise): the baked field and its geometry in the body frame.
  Kokkos::View<const float***, Kokkos::LayoutRight, Device> dist;
  T origin[3] = {0, 0, 0};
  T hi[3] = {0, 0, 0};  // origin + (n - 1) dx
  T dx = 0;
  T inv_dx = 0;
  int n[3] = {0, 0, 0};
  long stride[2] = {0, 0};  // element strides of i and j (k is contiguous)

  KOKKOS_INLINE_FUNCTION T distance(const T x[3]) const {
    T p[3];
    to_body(x, p);
    switch (shape.kind) {
      case SdfKind::Grid: return grid_distance(p);
      case SdfKind::Plane: return plane(p, nullptr);
      case SdfKind::Box: return box(p, nullptr);
      case SdfKind::Sphere: return sphere(p, nullptr);
      case SdfKind::Capsule: return capsule(p, nullptr);
      case SdfKind::Cylinder: return cylinder(p, nullptr);
    }
    return T(0);
  }

  // Distance and unit outward normal (world frame).
  KOKKOS_INLINE_FUNCTION T distance_normal(const T x[3], T nrm[3]) const {
    T p[3], g[3];
    to_body(x, p);
    T d = T(0);
    g[0] = g[1] = T(0);
    g[2] = T(1);
    switch (shape.kind) {
      case SdfKind::Grid: {  // the analytic kinds below give unit gradients already
        d = grid_distance_gradient(p, g);
        const T len2 = g[0] * g[0] + g[1] * g[1] + g[2] * g[2];
        if (len2 > T(0) && len2 < T(1e300)) {
          const T inv = T(1) / kmath::sqrt(len2);
          for (int a = 0; a < 3; ++a) g[a] *= inv;
        } else {
          g[0] = g[1] = T(0);
          g[2] = T(1);
        }
        break;
      }
      case SdfKind::Plane: d = plane(p, g); break;
      case SdfKind::Box: d = box(p, g); break;
      case SdfKind::Sphere: d = sphere(p, g); break;
      case SdfKind::Capsule: d = capsule(p, g); break;
      case SdfKind::Cylinder: d = cylinder(p, g); break;
    }
    to_world_dir(g, nrm);
    return d;
  }

  // Distance and the raw (not normalised) gradient in the world frame. For analytic kinds it is
  // unit up to round-off; for a grid it is the interpolated central difference, whose length
  // departs from 1 by the discretisation error (a check on the baked field).
  KOKKOS_INLINE_FUNCTION T distance_gradient(const T x[3], T grad[3]) const {
    if (shape.kind != SdfKind::Grid) return distance_normal(x, grad);
    T p[3], g[3];
    to_body(x, p);
    const T d = grid_distance_gradient(p, g);
    to_world_dir(g, grad);
    return d;
  }

  // ---- placement ----
  KOKKOS_INLINE_FUNCTION void to_body(const T x[3], T p[3]) const {
    const T r[3] = {x[0] - shape.t[0], x[1] - shape.t[1], x[2] - shape.t[2]};
    for (int a = 0; a < 3; ++a) p[a] = shape.R[0][a] * r[0] + shape.R[1][a] * r[1] + shape.R[2][a] * r[2];
  }
  KOKKOS_INLINE_FUNCTION void to_world_dir(const T g[3], T w[3]) const {
    for (int a = 0; a < 3; ++a) w[a] = shape.R[a][0] * g[0] + shape.R[a][1] * g[1] + shape.R[a][2] * g[2];
  }

  // ---- analytic primitives in the body frame; g (if not null) gets the gradient ----
  KOKKOS_INLINE_FUNCTION T plane(const T p[3], T* g) const {
    T nx = shape.a[0], ny = shape.a[1], nz = shape.a[2];
    const T len2 = nx * nx + ny * ny + nz * nz;
    if (!(kmath::fabs(len2 - T(1)) < T(64) * kmath::Eps<T>::value)) {  // not unit as given: normalise
      if (len2 > T(0)) {
        const T inv = T(1) / kmath::sqrt(len2);
        nx *= inv; ny *= inv; nz *= inv;
      } else {
        nx = ny = T(0);
        nz = T(1);
      }
    }
    if (g) { g[0] = nx; g[1] = ny; g[2] = nz; }
    return nx * p[0] + ny * p[1] + nz * p[2];
  }

  KOKKOS_INLINE_FUNCTION T sphere(const T p[3], T* g) const {
    const T len = kmath::sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]);
    if (g) {
      if (len > T(0)) {
        const T inv = T(1) / len;
        for (int a = 0; a < 3; ++a) g[a] = p[a] * inv;
      } else {
        g[0] = g[1] = T(0); g[2] = T(1);
      }
    }
    return len - shape.a[0];
  }

  KOKKOS_INLINE_FUNCTION T box(const T p[3], T* g) const {
    T q[3], qp[3];
    int amax = 0;
    for (int a = 0; a < 3; ++a) {
      q[a] = kmath::fabs(p[a]) - shape.a[a];
      qp[a] = kmath::fmax(q[a], T(0));
      if (q[a] > q[amax]) amax = a;
    }
    const T out = kmath::sqrt(qp[0] * qp[0] + qp[1] * qp[1] + qp[2] * qp[2]);
    if (out > T(0)) {
      if (g) {
        const T inv = T(1) / out;
        for (int a = 0; a < 3; ++a) g[a] = (p[a] < T(0) ? -qp[a] : qp[a]) * inv;
      }
      return out;
    }
    if (g) {
      g[0] = g[1] = g[2] = T(0);
      g[amax] = p[amax] < T(0) ? T(-1) : T(1);
    }
    return q[amax];
  }

  KOKKOS_INLINE_FUNCTION T capsule(const T p[3], T* g) const {
    const T h = shape.a[1];
    const T cz = kmath::clamp(p[2], -h, h);
    const T r[3] = {p[0], p[1], p[2] - cz};
    const T len = kmath::sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]);
    if (g) {
      if (len > T(0)) {
        const T inv = T(1) / len;
        for (int a = 0; a < 3; ++a) g[a] = r[a] * inv;
      } else {  // on the axis segment: any radial direction
        g[0] = T(1); g[1] = g[2] = T(0);
      }
    }
    return len - shape.a[0];
  }

  KOKKOS_INLINE_FUNCTION T cylinder(const T p[3], T* g) const {
    const T rxy = kmath::sqrt(p[0] * p[0] + p[1] * p[1]);
    const T irxy = rxy > T(0) ? T(1) / rxy : T(0);
    const T ux = rxy > T(0) ? p[0] * irxy : T(1);
    const T uy = p[1] * irxy;
    const T sz = p[2] < T(0) ? T(-1) : T(1);
    const T dr = rxy - shape.a[0];
    const T dz = kmath::fabs(p[2]) - shape.a[1];
    const T er = kmath::fmax(dr, T(0)), ez = kmath::fmax(dz, T(0));
    const T out = kmath::sqrt(er * er + ez * ez);
    if (out > T(0)) {
      if (g) {
        const T inv = T(1) / out;
        g[0] = ux * er * inv; g[1] = uy * er * inv; g[2] = sz * ez * inv;
      }
      return out;
    }
    if (dr > dz) {
      if (g) { g[0] = ux; g[1] = uy; g[2] = T(0); }
      return dr;
    }
    if (g) { g[0] = g[1] = T(0); g[2] = sz; }
    return dz;
  }

  // ---- baked grid ----
  // Clamp p to the box; returns |p - c| and writes c. Also writes e = p - c.
  KOKKOS_INLINE_FUNCTION T clamp_to_box(const T p[3], T c[3], T e[3]) const {
    T s = T(0);
    for (int a = 0; a < 3; ++a) {
      c[a] = kmath::clamp(p[a], origin[a], hi[a]);
      e[a] = p[a] - c[a];
      s += e[a] * e[a];
    }
    return s > T(0) ? kmath::sqrt(s) : T(0);
  }
  // Cell index and fraction of a point inside the box.
  KOKKOS_INLINE_FUNCTION void locate(const T c[3], int idx[3], T f[3]) const {
    for (int a = 0; a < 3; ++a) {
      const T u = (c[a] - origin[a]) * inv_dx;
      int i = u >= T(0) ? static_cast<int>(u) : 0;  // a NaN query stays in bounds (and gives NaN)
      i = i < 0 ? 0 : (i > n[a] - 2 ? n[a] - 2 : i);
      idx[a] = i;
      f[a] = kmath::clamp(u - T(i), T(0), T(1));
    }
  }
  KOKKOS_INLINE_FUNCTION T at(int i, int j, int k) const {
    return static_cast<T>(dist.data()[i * stride[0] + j * stride[1] + k]);
  }

  KOKKOS_INLINE_FUNCTION T grid_distance(const T p[3]) const {
    T c[3], e[3], f[3];
    int id[3];
    const T out = clamp_to_box(p, c, e);
    locate(c, id, f);
    const float* b = dist.data() + id[0] * stride[0] + id[1] * stride[1] + id[2];
    const long si = stride[0], sj = stride[1];
    const T c00 = T(b[0]) + f[2] * (T(b[1]) - T(b[0]));
    const T c01 = T(b[sj]) + f[2] * (T(b[sj + 1]) - T(b[sj]));
    const T c10 = T(b[si]) + f[2] * (T(b[si + 1]) - T(b[si]));
    const T c11 = T(b[si + sj]) + f[2] * (T(b[si + sj + 1]) - T(b[si + sj]));
    const T c0 = c00 + f[1] * (c01 - c00);
    const T c1 = c10 + f[1] * (c11 - c10);
    return c0 + f[0] * (c1 - c0) + out;
  }

  KOKKOS_INLINE_FUNCTION T grid_distance_gradient(const T p[3], T g[3]) const {
    T c[3], e[3], f[3];
    int id[3];
    const T out = clamp_to_box(p, c, e);
    locate(c, id, f);
    const long si = stride[0], sj = stride[1];
    const float* b = dist.data() + id[0] * si + id[1] * sj + id[2];
    // Corners v[4 a + 2 bb + cc] = dist(i + a, j + bb, k + cc).
    const long off[8] = {0, 1, sj, sj + 1, si, si + 1, si + sj, si + sj + 1};
    T v[8];
    for (int q = 0; q < 8; ++q) v[q] = T(b[off[q]]);
    const T c00 = v[0] + f[2] * (v[1] - v[0]);
    const T c01 = v[2] + f[2] * (v[3] - v[2]);
    const T c10 = v[4] + f[2] * (v[5] - v[4]);
    const T c11 = v[6] + f[2] * (v[7] - v[6]);
    const T c0 = c00 + f[1] * (c01 - c00);
    const T c1 = c10 + f[1] * (c11 - c10);
    const T d = c0 + f[0] * (c1 - c0);
    if (out > T(0)) {  // outside the box: the normal points from the box toward the query
      for (int a = 0; a < 3; ++a) g[a] = e[a] / out;
      return d + out;
    }
    // Nodal central differences, one-sided at the first/last node: for axis a and the cell's two
    // nodes m = id, id + 1: (dist(m + 1) - dist(m - 1)) / (span dx), indices clamped to the grid.
    // Interpolated: (1 - f) (v[id+1] - v[lo]) / span0 + f (v[hi] - v[id]) / span1.
    const long st[3] = {si, sj, 1};
    long olo[3], ohi[3];
    T A[3], B[3];
    for (int a = 0; a < 3; ++a) {
      const bool has_lo = id[a] > 0, has_hi = id[a] + 2 < n[a];
      olo[a] = has_lo ? -st[a] : 0;
      ohi[a] = has_hi ? 2 * st[a] : st[a];
      A[a] = (T(1) - f[a]) * (has_lo ? T(0.5) * inv_dx : inv_dx);
      B[a] = f[a] * (has_hi ? T(0.5) * inv_dx : inv_dx);
    }
    const T wy[2] = {T(1) - f[1], f[1]}, wz[2] = {T(1) - f[2], f[2]}, wx[2] = {T(1) - f[0], f[0]};
    T gx = T(0), gy = T(0), gz = T(0);
    for (int q = 0; q < 4; ++q) {  // x: the (bb, cc) edges, q = 2 bb + cc
      const long o = off[q];
      const T vlo = T(b[olo[0] + o]), vhi = T(b[ohi[0] + o]);
      gx += wy[q >> 1] * wz[q & 1] * (A[0] * (v[4 + q] - vlo) + B[0] * (vhi - v[q]));
    }
    for (int q = 0; q < 4; ++q) {  // y: the (a, cc) edges, corners 4 a + cc and 4 a + 2 + cc
      const int q0 = 4 * (q >> 1) + (q & 1);
      const long o = off[q0];
      const T vlo = T(b[olo[1] + o]), vhi = T(b[ohi[1] + o]);
      gy += wx[q >> 1] * wz[q & 1] * (A[1] * (v[q0 + 2] - vlo) + B[1] * (vhi - v[q0]));
    }
    for (int q = 0; q < 4; ++q) {  // z: the (a, bb) edges, corners 2 q and 2 q + 1
      const int q0 = 2 * q;
      const long o = off[q0];
      const T vlo = T(b[olo[2] + o]), vhi = T(b[ohi[2] + o]);
      gz += wx[q >> 1] * wy[q & 1] * (A[2] * (v[q0 + 1] - vlo) + B[2] * (vhi - v[q0]));
    }
    g[0] = gx; g[1] = gy; g[2] = gz;
    return d;
  }
};

}  // namespace splatsim::geometry
