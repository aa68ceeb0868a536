#pragma once
// Boundaries without boundary particles: the domain walls and the scene's SDF colliders add to
// each particle's density the volume fraction Psi of the solid inside its kernel support, and
// their gradient grad Psi enters the pressure force (pressure mirrored: p_b = p_i) and the
// density rate. For a locally planar boundary at signed distance d (positive in the fluid),
// Psi and dPsi/dd depend on d only (the density maps of Koschier & Bender 2017 / volume maps of
// Bender et al. 2019 for a plane); they are tabulated once per kernel (src/solvers/sph/
// sph_boundary.cpp) and looked up here: grad Psi = -A(d) n with A = -dPsi/dd, n the SDF's
// outward normal.
#include "kernels/geometry/sdf_sampler.hpp"
#include "kernels/sph/state.hpp"

namespace splatsim::sph {

// Psi(d) and A(d) = -dPsi/dd at d = -h + k step, k = 0 .. n-1 (n >= 2, step = 2h / (n-1)).
template <class T, class Device>
struct BoundaryTable {
  Kokkos::View<T* [2], Device> f;
  T h = T(0);
  T inv_step = T(0);
  int n = 0;
  KOKKOS_INLINE_FUNCTION void eval(T d, T& psi, T& a) const {
    if (!(d < h)) {
      psi = T(0);
      a = T(0);
      return;
    }
    T s = (d + h) * inv_step;
    if (!(s > T(0))) s = T(0);  // deep inside the solid (or NaN): the full support
    int k = static_cast<int>(s);
    if (k > n - 2) k = n - 2;
    const T w = s - T(k);
    psi = (T(1) - w) * f(k, 0) + w * f(k + 1, 0);
    a = (T(1) - w) * f(k, 1) + w * f(k + 1, 1);
  }
};

// Psi and grad Psi of the six domain walls of [lo, hi] (overwrites p.psi, p.gpsi). Where walls
// meet, the axes' fractions P_a combine by inclusion-exclusion with the overlap factors k2, k3
// (src/solvers/sph/sph_setup.hpp): Psi = sum P_a - k2 sum_{a<b} P_a P_b + k3 P_0 P_1 P_2, so an
// edge or corner region is not counted twice.
template <class Exec, class T, class Device>
void wall_boundary(const Exec& exec, const Particles<T, Device>& p, const BoundaryTable<T, Device>& table,
                   const T lo[3], const T hi[3], T k2, T k3) {
  const auto x = p.x;
  const auto psi = p.psi;
  const auto gpsi = p.gpsi;
  const T l0 = lo[0], l1 = lo[1], l2 = lo[2], h0 = hi[0], h1 = hi[1], h2 = hi[2];
  Kokkos::parallel_for(
      "splatsim::sph::wall_boundary", Kokkos::RangePolicy<Exec>(exec, 0, p.size()), KOKKOS_LAMBDA(const int i) {
        const T lo_[3] = {l0, l1, l2}, hi_[3] = {h0, h1, h2};
        T P[3], dP[3];  // each axis' walls: fraction, and its derivative along the axis
        for (int c = 0; c < 3; ++c) {
          T ps, a, ps2, a2;
          table.eval(x(i, c) - lo_[c], ps, a);    // low wall, normal +e_c: dPsi/dx = -a
          table.eval(hi_[c] - x(i, c), ps2, a2);  // high wall, normal -e_c: dPsi/dx = +a2
          P[c] = ps + ps2;
          dP[c] = a2 - a;
        }
        psi(i) = P[0] + P[1] + P[2] - k2 * (P[0] * P[1] + P[1] * P[2] + P[0] * P[2]) + k3 * P[0] * P[1] * P[2];
        for (int c = 0; c < 3; ++c) {
          const T o1 = P[(c + 1) % 3], o2 = P[(c + 2) % 3];
          gpsi(i, c) = dP[c] * (T(1) - k2 * (o1 + o2) + k3 * o1 * o2);
        }
      });
}

// Adds Psi and grad Psi of one SDF collider (negative inside the solid).
template <class Exec, class T, class Device, class Sdf>
void sdf_boundary(const Exec& exec, const Particles<T, Device>& p, const BoundaryTable<T, Device>& table, const Sdf& sdf) {
  const auto x = p.x;
  const auto psi = p.psi;
  const auto gpsi = p.gpsi;
  const T h = table.h;
  Kokkos::parallel_for(
      "splatsim::sph::sdf_boundary", Kokkos::RangePolicy<Exec>(exec, 0, p.size()), KOKKOS_LAMBDA(const int i) {
        const T xi[3] = {x(i, 0), x(i, 1), x(i, 2)};
        if (!(sdf.distance(xi) < h)) return;
        T n[3];
        const T d = sdf.distance_normal(xi, n);
        T ps, a;
        table.eval(d, ps, a);
        psi(i) += ps;
        for (int c = 0; c < 3; ++c) gpsi(i, c) -= a * n[c];
      });
}

}  // namespace splatsim::sph
