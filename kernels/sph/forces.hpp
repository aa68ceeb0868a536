#pragma once
// Accelerations of one substep: gravity, viscosity (Morris, Fox & Zhu 1997, eq. 8: a_i =
// sum_j m_j (mu_i + mu_j) / (rho_i rho_j) (x_ij . grad W_ij) / (r^2 + 0.01 h^2) v_ij), and for
// WCSPH the symmetric pressure force a_i = -sum_j m_j (p_i/rho_i^2 + p_j/rho_j^2) grad W_ij with
// the boundary's mirrored pressure -2 rho0_i (p_i/rho_i^2) grad Psi_i, from the Tait equation
// p = (kappa rho0 / gamma)((rho/rho0)^gamma - 1), gamma = 7, clamped at 0 (no tension).
#include "kernels/sph/smoothing_kernel.hpp"
#include "kernels/sph/state.hpp"

namespace splatsim::sph {

// p.pi = p_i / rho_i^2 from the Tait equation (stiffness kappa per object, m^2/s^2).
template <class Exec, class T, class Device>
void tait_pressure(const Exec& exec, const Particles<T, Device>& p, const Kokkos::View<T*, Device>& stiffness) {
  const auto rho = p.rho;
  const auto rho0 = p.rho0;
  const auto pi = p.pi;
  const auto obj = p.object;
  Kokkos::parallel_for(
      "splatsim::sph::tait", Kokkos::RangePolicy<Exec>(exec, 0, p.size()), KOKKOS_LAMBDA(const int i) {
        const T r0 = rho0(i), q = rho(i) / r0;
        const T q2 = q * q, q4 = q2 * q2, q7 = q4 * q2 * q;
        const T pr = stiffness(obj(i)) * r0 / T(7) * (q7 - T(1));
        pi(i) = pr > T(0) ? pr / (rho(i) * rho(i)) : T(0);
      });
}

// p.a = g + viscosity (+ the pressure force of p.pi when with_pressure).
template <class Exec, class T, class Device>
void accelerations(const Exec& exec, const Particles<T, Device>& p, const ObjectParams<T, Device>& op,
                   const SmoothingKernel<T>& K, const T g[3], bool viscous, bool with_pressure) {
  const auto x = p.x;
  const auto v = p.v;
  const auto acc = p.a;
  const auto rho = p.rho;
  const auto rho0 = p.rho0;
  const auto pi = p.pi;
  const auto gpsi = p.gpsi;
  const auto obj = p.object;
  const auto nbr = p.nbr;
  const auto count = p.nbr_count;
  const auto gw = p.gw;
  const auto mu = op.mu;
  const T g0 = g[0], g1 = g[1], g2 = g[2];
  const T eps_h2 = T(0.01) * K.h * K.h;
  Kokkos::parallel_for(
      "splatsim::sph::accelerations", Kokkos::RangePolicy<Exec>(exec, 0, p.size()), KOKKOS_LAMBDA(const int i) {
        T ai[3] = {g0, g1, g2};
        const T xi[3] = {x(i, 0), x(i, 1), x(i, 2)};
        const T vi[3] = {v(i, 0), v(i, 1), v(i, 2)};
        const T mui = mu(obj(i)), rhoi = rho(i), pii = pi(i);
        const int c = count(i);
        for (int k = 0; k < c; ++k) {
          const int j = nbr(i, k);
          const T d[3] = {xi[0] - x(j, 0), xi[1] - x(j, 1), xi[2] - x(j, 2)};
          const T r2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
          const T gf = gw(i, k);  // m_j grad W_ij = gf d
          T s = T(0);
          if (viscous) {
            const T muj = mu(obj(j));
            s += (mui + muj) / (rhoi * rho(j)) * gf * r2 / (r2 + eps_h2);  // times v_ij
            for (int a = 0; a < 3; ++a) ai[a] += s * (vi[a] - v(j, a));
          }
          if (with_pressure) {
            const T f = -(pii + pi(j)) * gf;
            for (int a = 0; a < 3; ++a) ai[a] += f * d[a];
          }
        }
        if (with_pressure) {
          const T f = -T(kMirror) * rho0(i) * pii;
          for (int a = 0; a < 3; ++a) ai[a] += f * gpsi(i, a);
        }
        for (int a = 0; a < 3; ++a) acc(i, a) = ai[a];
      });
}

// v += dt a.
template <class Exec, class T, class Device>
void kick(const Exec& exec, const Particles<T, Device>& p, T dt) {
  const auto v = p.v;
  const auto acc = p.a;
  Kokkos::parallel_for(
      "splatsim::sph::kick", Kokkos::RangePolicy<Exec>(exec, 0, p.size()), KOKKOS_LAMBDA(const int i) {
        for (int a = 0; a < 3; ++a) v(i, a) += dt * acc(i, a);
      });
}

}  // namespace splatsim::sph
