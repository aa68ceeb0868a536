#pragma once
// Grid-to-point interpolation shared by particles and tracers: the APIC velocity and the
// velocity gradient C = (4/dx^2) sum_i N_i v_i (x_i - x_p)^T at a point.
#include "kernels/mpm/bspline.hpp"
#include "kernels/mpm/state.hpp"

namespace splatsim::mpm {

// Grid coordinates of x; false when the stencil would leave the grid (non-finite x).
template <class T>
KOKKOS_INLINE_FUNCTION bool grid_coords(const GridGeom<T>& g, const T x[3], T gx[3]) {
  for (int a = 0; a < 3; ++a) {
    gx[a] = (x[a] - g.origin[a]) * g.inv_dx;
    if (!(gx[a] >= T(0.5) && gx[a] < T(g.n[a]) - T(1.5))) return false;
  }
  return true;
}

template <class T, class Grid>
KOKKOS_INLINE_FUNCTION void interpolate_apic(const Grid& grid, const GridGeom<T>& g, const T gx[3], T v[3],
                                             Mat3<T>& C) {
  const Bspline1d<T> bx = quadratic_bspline(gx[0]), by = quadratic_bspline(gx[1]), bz = quadratic_bspline(gx[2]);
  // Separable sums: with w = wx_i wy_j wz_k and d = ((i - fx), (j - fy), (k - fz)) dx, each (i, j)
  // row of three z-nodes gives r = sum_k wz_k v_k and q = sum_k wz_k d_k v_k, and then
  // v += wij r, B(:, 0) += wij d_i r, B(:, 1) += wij d_j r, B(:, 2) += wij q.
  T wdz[3];
  for (int k = 0; k < 3; ++k) wdz[k] = bz.w[k] * ((T(k) - bz.fx) * g.dx);
  v[0] = v[1] = v[2] = T(0);
  Mat3<T> B = zero3<T>();
  for (int i = 0; i < 3; ++i) {
    const T di = (T(i) - bx.fx) * g.dx;
    for (int j = 0; j < 3; ++j) {
      const T dj = (T(j) - by.fx) * g.dx;
      const T wij = bx.w[i] * by.w[j];
      const int row = g.flat(bx.base + i, by.base + j, bz.base);  // nodes row, row + 1, row + 2 along z
      T r[3] = {T(0), T(0), T(0)}, q[3] = {T(0), T(0), T(0)};
      for (int k = 0; k < 3; ++k)
        for (int a = 0; a < 3; ++a) {
          const T gv = grid(row + k, a + 1);
          r[a] += bz.w[k] * gv;
          q[a] += wdz[k] * gv;
        }
      for (int a = 0; a < 3; ++a) {
        const T wr = wij * r[a];
        v[a] += wr;
        B(a, 0) += di * wr;
        B(a, 1) += dj * wr;
        B(a, 2) += wij * q[a];
      }
    }
  }
  C = (T(4) * g.inv_dx * g.inv_dx) * B;
}

// For points near or outside the material's edge (a splat's surface Gaussians): interpolate
// over the nodes that carry mass only, with renormalised weights, so a Gaussian at the edge
// moves with the material instead of being slowed by empty nodes. C uses v_i - v so uniform
// motion gives C = 0 exactly. Returns false when no node in the stencil has mass.
template <class T, class Grid>
KOKKOS_INLINE_FUNCTION bool interpolate_material(const Grid& grid, const GridGeom<T>& g, const T gx[3], T v[3],
                                                 Mat3<T>& C) {
  const Bspline1d<T> bx = quadratic_bspline(gx[0]), by = quadratic_bspline(gx[1]), bz = quadratic_bspline(gx[2]);
  T wsum = T(0);
  v[0] = v[1] = v[2] = T(0);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      for (int k = 0; k < 3; ++k) {
        const int node = g.flat(bx.base + i, by.base + j, bz.base + k);
        if (!(grid(node, 0) > T(0))) continue;
        const T w = bx.w[i] * by.w[j] * bz.w[k];
        wsum += w;
        for (int a = 0; a < 3; ++a) v[a] += w * grid(node, a + 1);
      }
  C = zero3<T>();
  if (!(wsum > T(0))) return false;
  for (int a = 0; a < 3; ++a) v[a] /= wsum;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      for (int k = 0; k < 3; ++k) {
        const int node = g.flat(bx.base + i, by.base + j, bz.base + k);
        if (!(grid(node, 0) > T(0))) continue;
        const T w = bx.w[i] * by.w[j] * bz.w[k] / wsum;
        const T d[3] = {(T(i) - bx.fx) * g.dx, (T(j) - by.fx) * g.dx, (T(k) - bz.fx) * g.dx};
        for (int a = 0; a < 3; ++a) {
          const T dv = w * (grid(node, a + 1) - v[a]);
          C(a, 0) += dv * d[0];
          C(a, 1) += dv * d[1];
          C(a, 2) += dv * d[2];
        }
      }
  C = (T(4) * g.inv_dx * g.inv_dx) * C;
  return true;
}

}  // namespace splatsim::mpm
