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
// Neighbours: pbf_neighbours lists, once per substep after the prediction, each fluid particle's
// fluid neighbours within h (from the shared cell list, in its walk order, so sums over a list do
// not depend on the thread count); the lambda, move and XSPH passes of that substep read the list
// and test r < h again (a pair that leaves the range drops out; one that enters it during the
// substep is found from the next substep, at the kernel's edge where W and grad W vanish).
// Each kernel reads a snapshot and writes only its own particle (no races, any thread count).
#include "kernels/spatial/cell_list.hpp"
#include "kernels/xpbd/state.hpp"

namespace splatsim::xpbd {

template <class T>
struct PbfParams {
  T h = T(0.04);        // kernel radius, m
  T rho0 = T(1);        // rest number density, 1/m^3
  T eps = T(1e-6);      // relaxation of the denominator (the solver sets it to a multiple of d0)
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

// Calls f(j) for every particle j != i in the (2 reach + 1)^3 cells around x (cells of size >=
// h / reach cover the kernel radius h). A row of cells along z is consecutive in the flat index,
// and so are its members in `order`: one range per row (reach 2, cells of h/2: 15.6 h^3 of
// candidates against 27 h^3 for the 27 cells of size h).
template <class T, class Device, class F>
KOKKOS_INLINE_FUNCTION void for_neighbours(const spatial::CellGrid<T>& g, const Kokkos::View<int*, Device>& start,
                                           const Kokkos::View<int*, Device>& order, const T x[3], int i, int reach,
                                           F&& f) {
  const int ci = g.axis_cell(0, x[0]), cj = g.axis_cell(1, x[1]), ck = g.axis_cell(2, x[2]);
  const int k0 = ck - reach > 0 ? ck - reach : 0, k1 = ck + reach < g.n[2] ? ck + reach : g.n[2] - 1;
  for (int a = ci - reach; a <= ci + reach; ++a) {
    if (a < 0 || a >= g.n[0]) continue;
    for (int b = cj - reach; b <= cj + reach; ++b) {
      if (b < 0 || b >= g.n[1]) continue;
      const int s1 = start(g.flat(a, b, k1) + 1);
      for (int s = start(g.flat(a, b, k0)); s < s1; ++s) {
        const int j = order(s);
        if (j != i) f(j);
      }
    }
  }
}

// nbr(i, 0 .. count(i) - 1): the fluid particles j != i with |x_i - x_j| < h, for every fluid
// particle i (count 0 for the others), from a cell list with cells of size >= h / reach. Returns the largest count found: the lists keep at most
// nbr.extent(1) entries, so a larger return value means the caller must grow nbr and rerun.
template <class Exec, class T, class Device>
int pbf_neighbours(const Exec& exec, const Kokkos::View<T* [3], Device>& x, const Kokkos::View<int*, Device>& fluid,
                   const spatial::CellList<Device>& list, const spatial::CellGrid<T>& g, int reach, T h,
                   const Kokkos::View<int**, Device>& nbr, const Kokkos::View<int*, Device>& count) {
  const auto start = list.start;
  const auto order = list.order;
  const int cap = static_cast<int>(nbr.extent(1));
  const T h2 = h * h;
  int most = 0;
  Kokkos::parallel_reduce(
      "splatsim::xpbd::pbf_neighbours", Kokkos::RangePolicy<Exec>(exec, 0, static_cast<int>(x.extent(0))),
      KOKKOS_LAMBDA(const int i, int& m) {
        int k = 0;
        if (fluid(i)) {
          const T xi[3] = {x(i, 0), x(i, 1), x(i, 2)};
          for_neighbours<T, Device>(g, start, order, xi, i, reach, [&](int j) {
            if (!fluid(j)) return;
            T r2 = T(0);
            for (int a = 0; a < 3; ++a) r2 += (xi[a] - x(j, a)) * (xi[a] - x(j, a));
            if (!(r2 < h2)) return;
            if (k < cap) nbr(i, k) = j;
            ++k;
          });
        }
        count(i) = k < cap ? k : cap;
        if (k > m) m = k;
      },
      Kokkos::Max<int>(most));
  return most;
}

// The kernels' constants, hoisted out of the pair loops: W_poly6(r) = poly6 (h^2 - r^2)^3 and
// grad W_spiky = spiky (h - r)^2 d / r, so a pair costs one square root and one division.
template <class T>
struct PbfCoefficients {
  T h, h2, poly6, spiky, inv_rho0;
  explicit PbfCoefficients(const PbfParams<T>& p)
      : h(p.h), h2(p.h * p.h), poly6(T(315) / (T(64) * T(3.14159265358979323846) * h2 * h2 * h2 * h2 * h)),
        spiky(T(-45) / (T(3.14159265358979323846) * h2 * h2 * h2)), inv_rho0(T(1) / p.rho0) {}
};

// lambda_i (and rho_i) from the snapshot.
template <class Exec, class T, class Device>
void pbf_lambda(const Exec& exec, const Kokkos::View<T* [3], Device>& snap, const Kokkos::View<int*, Device>& fluid,
                const Kokkos::View<int**, Device>& nbr, const Kokkos::View<int*, Device>& count, const PbfParams<T>& p,
                const Kokkos::View<T*, Device>& lambda, const Kokkos::View<T*, Device>& rho) {
  const PbfCoefficients<T> c(p);
  const T eps = p.eps;
  Kokkos::parallel_for(
      "splatsim::xpbd::pbf_lambda", Kokkos::RangePolicy<Exec>(exec, 0, static_cast<int>(snap.extent(0))),
      KOKKOS_LAMBDA(const int i) {
        if (!fluid(i)) return;
        const T xi[3] = {snap(i, 0), snap(i, 1), snap(i, 2)};
        // sums without the constant factors: (h^2 - r^2)^3, s d and s^2 r^2 with s = (h - r)^2 / r
        T w = c.h2 * c.h2 * c.h2, gi[3] = {T(0), T(0), T(0)}, sum2 = T(0);
        const int m = count(i);
        for (int k = 0; k < m; ++k) {
          const int j = nbr(i, k);
          T d[3], r2 = T(0);
          for (int a = 0; a < 3; ++a) {
            d[a] = xi[a] - snap(j, a);
            r2 += d[a] * d[a];
          }
          if (!(r2 < c.h2)) continue;  // out of range: every term is 0
          const T q = c.h2 - r2;
          w += q * q * q;
          if (!(r2 > T(0))) continue;  // coincident: no gradient
          const T r = kmath::sqrt(r2);
          const T s = (c.h - r) * (c.h - r) / r;
          for (int a = 0; a < 3; ++a) gi[a] += s * d[a];
          sum2 += s * s * r2;
        }
        const T density = c.poly6 * w, g = c.spiky * c.inv_rho0;
        rho(i) = density;
        const T C = kmath::max(density * c.inv_rho0 - T(1), T(0));
        lambda(i) = -C / (g * g * (sum2 + gi[0] * gi[0] + gi[1] * gi[1] + gi[2] * gi[2]) + eps);
      });
}

// x_i = snap_i + dx_i.
template <class Exec, class T, class Device>
void pbf_move(const Exec& exec, const Kokkos::View<T* [3], Device>& x, const Kokkos::View<T* [3], Device>& snap,
              const Kokkos::View<T*, Device>& w, const Kokkos::View<int*, Device>& fluid, const Kokkos::View<int**, Device>& nbr,
              const Kokkos::View<int*, Device>& count, const PbfParams<T>& p, const Kokkos::View<T*, Device>& lambda) {
  const PbfCoefficients<T> c(p);
  // s_corr = -k_corr / d0 ((h^2 - r^2)^3 / (h^2 - dq^2)^3)^4
  const T q_dq = c.h2 - p.dq * p.h * p.dq * p.h;
  const T inv_w_dq = T(1) / (q_dq * q_dq * q_dq);
  const T corr = p.k_corr / p.d0;
  const T g = c.spiky * c.inv_rho0;
  Kokkos::parallel_for(
      "splatsim::xpbd::pbf_move", Kokkos::RangePolicy<Exec>(exec, 0, static_cast<int>(x.extent(0))),
      KOKKOS_LAMBDA(const int i) {
        if (!fluid(i) || !(w(i) > T(0))) return;
        const T xi[3] = {snap(i, 0), snap(i, 1), snap(i, 2)};
        const T li = lambda(i);
        T dx[3] = {T(0), T(0), T(0)};
        const int m = count(i);
        for (int k = 0; k < m; ++k) {
          const int j = nbr(i, k);
          T d[3], r2 = T(0);
          for (int a = 0; a < 3; ++a) {
            d[a] = xi[a] - snap(j, a);
            r2 += d[a] * d[a];
          }
          if (!(r2 < c.h2) || !(r2 > T(0))) continue;  // grad W = 0
          const T q = c.h2 - r2;
          const T ratio = q * q * q * inv_w_dq;
          const T ratio2 = ratio * ratio;
          const T r = kmath::sqrt(r2);
          const T f = (li + lambda(j) - corr * ratio2 * ratio2) * (c.h - r) * (c.h - r) / r;
          for (int a = 0; a < 3; ++a) dx[a] += f * d[a];
        }
        for (int a = 0; a < 3; ++a) x(i, a) = xi[a] + g * dx[a];
      });
}

// XSPH: v_i += c sum_j (v_j - v_i) W_poly6(|x_ij|) / rho0, from a snapshot of the velocities.
template <class Exec, class T, class Device>
void pbf_xsph(const Exec& exec, const Kokkos::View<T* [3], Device>& x, const Kokkos::View<T* [3], Device>& v,
              const Kokkos::View<T* [3], Device>& vsnap, const Kokkos::View<int*, Device>& fluid,
              const Kokkos::View<int**, Device>& nbr, const Kokkos::View<int*, Device>& count, const PbfParams<T>& p) {
  const PbfCoefficients<T> c(p);
  const T scale = p.xsph * c.poly6 * c.inv_rho0;
  Kokkos::parallel_for(
      "splatsim::xpbd::pbf_xsph", Kokkos::RangePolicy<Exec>(exec, 0, static_cast<int>(x.extent(0))),
      KOKKOS_LAMBDA(const int i) {
        if (!fluid(i)) return;
        const T xi[3] = {x(i, 0), x(i, 1), x(i, 2)};
        const T vi[3] = {vsnap(i, 0), vsnap(i, 1), vsnap(i, 2)};
        T dv[3] = {T(0), T(0), T(0)};
        const int m = count(i);
        for (int k = 0; k < m; ++k) {
          const int j = nbr(i, k);
          T r2 = T(0);
          for (int a = 0; a < 3; ++a) r2 += (xi[a] - x(j, a)) * (xi[a] - x(j, a));
          if (!(r2 < c.h2)) continue;  // W = 0
          const T q = c.h2 - r2;
          const T wq = q * q * q;
          for (int a = 0; a < 3; ++a) dv[a] += (vsnap(j, a) - vi[a]) * wq;
        }
        for (int a = 0; a < 3; ++a) v(i, a) = vi[a] + scale * dv[a];
      });
}

}  // namespace splatsim::xpbd
