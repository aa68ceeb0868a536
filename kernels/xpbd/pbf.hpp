#pragma once
// Position-based fluids (Macklin & Mueller 2013; SPEC 5.3), on the particles flagged `fluid`, with
// the neighbours from the shared cell list (cells of size >= h). In number-density form: rho_i =
// sum_j W_poly6(|x_i - x_j|, h), C_i = max(rho_i / rho0 - 1, 0) (rho0 the number density at rest;
// only compression is corrected, so a free surface does not clump), gradients with W_spiky,
//   lambda_i = -C_i / (sum_k |grad_k C_i|^2 + eps),
//   dx_i = (1 / rho0) sum_j (lambda_i + lambda_j + s_corr) grad W_spiky(x_i - x_j),
//   s_corr = -k (W_poly6(r) / W_poly6(dq))^4 / D0 (artificial pressure against clustering, dq = 0.2 h;
//   scaled by the denominator D0 of a resting interior particle so that k is a density fraction
//   whatever the units: Macklin's k = 0.1 is for his mass-1 units and blows a metre-scale block apart),
// and after the velocity update XSPH viscosity v_i += c sum_j (v_j - v_i) W_poly6(|x_ij|) / rho0
// (Macklin's c ~ 0.01).
// Each kernel reads a snapshot and writes only its own particle (no races, any thread count).
#include "kernels/spatial/cell_list.hpp"
#include "kernels/xpbd/state.hpp"

namespace splatsim::xpbd {

template <class T>
struct PbfParams {
  T h = T(0.04);        // kernel radius, m
  T rho0 = T(1);        // rest number density, 1/m^3
  T eps = T(1e-6);      // relaxation of the denominator
  T k_corr = T(1e-3);   // s_corr strength, as a density fraction
  T d0 = T(1);          // denominator sum |grad C|^2 of a resting interior particle
  T dq = T(0.2);        // s_corr reference distance, in units of h
  T xsph = T(0.01);     // XSPH viscosity coefficient
};

template <class T>
KOKKOS_INLINE_FUNCTION T poly6(T r2, T h) {
  const T h2 = h * h;
  if (!(r2 < h2)) return T(0);
  const T d = h2 - r2;
  return T(315) / (T(64) * T(3.14159265358979323846) * h2 * h2 * h2 * h2 * h) * d * d * d;
}

// Gradient of W_spiky at x_ij (d = x_i - x_j, r = |d|): -45 / (pi h^6) (h - r)^2 d / r.
template <class T>
KOKKOS_INLINE_FUNCTION void spiky_grad(const T d[3], T r, T h, T g[3]) {
  if (!(r < h) || !(r > T(0))) {
    g[0] = g[1] = g[2] = T(0);
    return;
  }
  const T h3 = h * h * h;
  const T s = T(-45) / (T(3.14159265358979323846) * h3 * h3) * (h - r) * (h - r) / r;
  for (int a = 0; a < 3; ++a) g[a] = s * d[a];
}

// Calls f(j) for every particle j != i in the 27 cells around x.
template <class T, class Device, class F>
KOKKOS_INLINE_FUNCTION void for_neighbours(const spatial::CellGrid<T>& g, const Kokkos::View<int*, Device>& start,
                                           const Kokkos::View<int*, Device>& order, const T x[3], int i, F&& f) {
  int c[3];
  for (int a = 0; a < 3; ++a) c[a] = g.axis_cell(a, x[a]);
  for (int di = -1; di <= 1; ++di)
    for (int dj = -1; dj <= 1; ++dj)
      for (int dk = -1; dk <= 1; ++dk) {
        const int ci = c[0] + di, cj = c[1] + dj, ck = c[2] + dk;
        if (ci < 0 || cj < 0 || ck < 0 || ci >= g.n[0] || cj >= g.n[1] || ck >= g.n[2]) continue;
        const int cell = g.flat(ci, cj, ck);
        for (int s = start(cell); s < start(cell + 1); ++s) {
          const int j = order(s);
          if (j != i) f(j);
        }
      }
}

// lambda_i (and rho_i) from the snapshot.
template <class Exec, class T, class Device>
void pbf_lambda(const Exec& exec, const Kokkos::View<T* [3], Device>& snap, const Kokkos::View<int*, Device>& fluid,
                const spatial::CellList<Device>& list, const spatial::CellGrid<T>& g, const PbfParams<T>& p,
                const Kokkos::View<T*, Device>& lambda, const Kokkos::View<T*, Device>& rho) {
  const auto start = list.start;
  const auto order = list.order;
  const T h2 = p.h * p.h;
  Kokkos::parallel_for(
      "splatsim::xpbd::pbf_lambda", Kokkos::RangePolicy<Exec>(exec, 0, static_cast<int>(snap.extent(0))),
      KOKKOS_LAMBDA(const int i) {
        if (!fluid(i)) return;
        const T xi[3] = {snap(i, 0), snap(i, 1), snap(i, 2)};
        T density = poly6(T(0), p.h), gi[3] = {T(0), T(0), T(0)}, sum2 = T(0);
        for_neighbours<T, Device>(g, start, order, xi, i, [&](int j) {
          if (!fluid(j)) return;
          T d[3], r2 = T(0);
          for (int a = 0; a < 3; ++a) {
            d[a] = xi[a] - snap(j, a);
            r2 += d[a] * d[a];
          }
          // Out of range every term is exactly 0 (sqrt(fl(h h)) = h): skip the sqrt and the divisions.
          if (!(r2 < h2)) return;
          density += poly6(r2, p.h);
          T gw[3];
          spiky_grad(d, kmath::sqrt(r2), p.h, gw);
          for (int a = 0; a < 3; ++a) gi[a] += gw[a] / p.rho0;
          sum2 += (gw[0] * gw[0] + gw[1] * gw[1] + gw[2] * gw[2]) / (p.rho0 * p.rho0);
        });
        rho(i) = density;
        const T C = kmath::max(density / p.rho0 - T(1), T(0));
        lambda(i) = -C / (sum2 + gi[0] * gi[0] + gi[1] * gi[1] + gi[2] * gi[2] + p.eps);
      });
}

// x_i = snap_i + dx_i.
template <class Exec, class T, class Device>
void pbf_move(const Exec& exec, const Kokkos::View<T* [3], Device>& x, const Kokkos::View<T* [3], Device>& snap,
              const Kokkos::View<T*, Device>& w, const Kokkos::View<int*, Device>& fluid, const spatial::CellList<Device>& list,
              const spatial::CellGrid<T>& g, const PbfParams<T>& p, const Kokkos::View<T*, Device>& lambda) {
  const auto start = list.start;
  const auto order = list.order;
  const T w_dq = poly6(p.dq * p.h * p.dq * p.h, p.h);
  const T h2 = p.h * p.h;
  Kokkos::parallel_for(
      "splatsim::xpbd::pbf_move", Kokkos::RangePolicy<Exec>(exec, 0, static_cast<int>(x.extent(0))),
      KOKKOS_LAMBDA(const int i) {
        if (!fluid(i) || !(w(i) > T(0))) return;
        const T xi[3] = {snap(i, 0), snap(i, 1), snap(i, 2)};
        T dx[3] = {T(0), T(0), T(0)};
        for_neighbours<T, Device>(g, start, order, xi, i, [&](int j) {
          if (!fluid(j)) return;
          T d[3], r2 = T(0);
          for (int a = 0; a < 3; ++a) {
            d[a] = xi[a] - snap(j, a);
            r2 += d[a] * d[a];
          }
          // Out of range every term is exactly 0 (sqrt(fl(h h)) = h): skip the sqrt and the divisions.
          if (!(r2 < h2)) return;
          const T ratio = poly6(r2, p.h) / w_dq;
          const T s_corr = -p.k_corr * ratio * ratio * ratio * ratio / p.d0;
          T gw[3];
          spiky_grad(d, kmath::sqrt(r2), p.h, gw);
          const T f = (lambda(i) + lambda(j) + s_corr) / p.rho0;
          for (int a = 0; a < 3; ++a) dx[a] += f * gw[a];
        });
        for (int a = 0; a < 3; ++a) x(i, a) = xi[a] + dx[a];
      });
}

// XSPH: v_i += c sum_j (v_j - v_i) W_poly6(|x_ij|) / rho0, from a snapshot of the velocities.
template <class Exec, class T, class Device>
void pbf_xsph(const Exec& exec, const Kokkos::View<T* [3], Device>& x, const Kokkos::View<T* [3], Device>& v,
              const Kokkos::View<T* [3], Device>& vsnap, const Kokkos::View<int*, Device>& fluid,
              const spatial::CellList<Device>& list, const spatial::CellGrid<T>& g, const PbfParams<T>& p) {
  const auto start = list.start;
  const auto order = list.order;
  const T h2 = p.h * p.h;
  Kokkos::parallel_for(
      "splatsim::xpbd::pbf_xsph", Kokkos::RangePolicy<Exec>(exec, 0, static_cast<int>(x.extent(0))),
      KOKKOS_LAMBDA(const int i) {
        if (!fluid(i)) return;
        const T xi[3] = {x(i, 0), x(i, 1), x(i, 2)};
        T dv[3] = {T(0), T(0), T(0)};
        for_neighbours<T, Device>(g, start, order, xi, i, [&](int j) {
          if (!fluid(j)) return;
          T r2 = T(0);
          for (int a = 0; a < 3; ++a) r2 += (xi[a] - x(j, a)) * (xi[a] - x(j, a));
          if (!(r2 < h2)) return;  // W = 0
          const T wgt = poly6(r2, p.h) / p.rho0;
          for (int a = 0; a < 3; ++a) dv[a] += (vsnap(j, a) - vsnap(i, a)) * wgt;
        });
        for (int a = 0; a < 3; ++a) v(i, a) = vsnap(i, a) + p.xsph * dv[a];
      });
}

}  // namespace splatsim::xpbd
