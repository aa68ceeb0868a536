#pragma once
// Density by summation, rho_i = m_i W(0) + sum_j m_j W_ij + rho0_i Psi_i, and the DFSPH factor
// alpha_i = 1 / D_i (Bender & Koschier 2017, eq. 9, with the boundary term): a pressure value
// pi_i (= p_i / rho_i^2) moves particle i by dv_i = -dt pi_i Gt_i with Gt_i = sum_j m_j grad W_ij
// + 2 rho0_i grad Psi_i (the boundary mirrors the pressure), its neighbours by dt m_i pi_i grad W_ij,
// so the density rate changes by -dt pi_i D_i with
//   D_i = Gt_i . G_i + m_i sum_j m_j |grad W_ij|^2,   G_i = sum_j m_j grad W_ij + rho0_i grad Psi_i.
#include "kernels/sph/smoothing_kernel.hpp"
#include "kernels/sph/state.hpp"

namespace splatsim::sph {

// Fills p.rho and p.gw (and p.alpha when with_factor); returns max_i rho_i / rho0_i (NaN-safe: a
// non-finite density returns +inf).
template <class Exec, class T, class Device>
T density_and_factor(const Exec& exec, const Particles<T, Device>& p, const SmoothingKernel<T>& K, bool with_factor) {
  const auto x = p.x;
  const auto mass = p.mass;
  const auto rho0 = p.rho0;
  const auto rho = p.rho;
  const auto alpha = p.alpha;
  const auto psi = p.psi;
  const auto gpsi = p.gpsi;
  const auto nbr = p.nbr;
  const auto count = p.nbr_count;
  const auto gw = p.gw;
  const T W0 = K.W(T(0));
  T most = T(0);
  Kokkos::parallel_reduce(
      "splatsim::sph::density", Kokkos::RangePolicy<Exec>(exec, 0, p.size()),
      KOKKOS_LAMBDA(const int i, T& m) {
        const T xi = x(i, 0), yi = x(i, 1), zi = x(i, 2);
        const T mi = mass(i);
        T r = mi * W0;
        T G[3] = {T(0), T(0), T(0)};
        T sum2 = T(0);
        const int c = count(i);
        for (int k = 0; k < c; ++k) {
          const int j = nbr(i, k);
          const T d[3] = {xi - x(j, 0), yi - x(j, 1), zi - x(j, 2)};
          const T len = kmath::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
          const T mj = mass(j);
          r += mj * K.W(len);
          const T gf = mj * K.grad_factor(len);
          gw(i, k) = gf;
          if (with_factor) {
            for (int a = 0; a < 3; ++a) G[a] += gf * d[a];
            sum2 += gf * gf * len * len / mj;
          }
        }
        const T r0 = rho0(i);
        r += r0 * psi(i);
        rho(i) = r;
        if (with_factor) {
          T GtG = T(0);
          for (int a = 0; a < 3; ++a) {
            const T b = r0 * gpsi(i, a);
            GtG += (G[a] + T(kMirror) * b) * (G[a] + b);
          }
          const T D = (GtG > T(0) ? GtG : T(0)) + mi * sum2;
          alpha(i) = D > T(0) ? T(1) / D : T(0);
        }
        const T ratio = kmath::isfinite(r) ? r / r0 : T(1e30);
        if (ratio > m) m = ratio;
      },
      Kokkos::Max<T>(most));
  return most;
}

}  // namespace splatsim::sph
