#pragma once
// The two solves of DFSPH (Bender & Koschier 2015, 2017) as Jacobi sweeps over the neighbour
// lists, in the pressure variable pi = p / rho^2 (see density.hpp for alpha):
//   density rate      e_i = sum_j m_j (v_i - v_j) . grad W_ij + rho0_i (v_i - v_b) . grad Psi_i
//                     (v_b = 0 for walls and colliders, a moving body's velocity for its part)
//   divergence solve  pi_i = max(e_i, 0) alpha_i / dt          (drives D rho / D t to 0)
//   density solve     pi_i = max(rho_i + dt e_i - rho0_i, 0) alpha_i / dt^2  (drives rho* to rho0)
//   velocity change   v_i -= dt [sum_j m_j (pi_i + pi_j) grad W_ij + 2 rho0_i pi_i grad Psi_i]
// Errors are summed in 64-bit fixed point, so the sum (and with it the iteration count) is the
// same for any thread count.
#include "kernels/sph/smoothing_kernel.hpp"
#include "kernels/sph/state.hpp"

namespace splatsim::sph {

constexpr double kErrorScale = 4294967296.0;  // 2^32: fixed-point units of a relative error
constexpr double kErrorCap = 100.0;           // a particle's relative error counts at most this

// Per particle into p.err, and the mean relative error sum_i err_i / rho0_i / n:
//   mode 0 (divergence): err = max(e_i, 0), 0 for a particle with fewer than min_neighbours
//     fluid neighbours and no boundary nearby (SPlisHSPlasH's particle-deficiency rule);
//   mode 1 (density):    err = max(rho_i + dt e_i - rho0_i, 0).
template <class Exec, class T, class Device>
double density_error(const Exec& exec, const Particles<T, Device>& p, const SmoothingKernel<T>& K, T dt, int mode,
                     int min_neighbours) {
  const auto x = p.x;
  const auto v = p.v;
  const auto rho = p.rho;
  const auto rho0 = p.rho0;
  const auto gpsi = p.gpsi;
  const auto psi = p.psi;
  const auto vpsi = p.vpsi;
  const bool moving = vpsi.extent(0) > 0;
  const auto err = p.err;
  const auto nbr = p.nbr;
  const auto count = p.nbr_count;
  const auto gw = p.gw;
  const int n = p.size();
  long long sum = 0;
  Kokkos::parallel_reduce(
      "splatsim::sph::density_error", Kokkos::RangePolicy<Exec>(exec, 0, n),
      KOKKOS_LAMBDA(const int i, long long& s) {
        const T xi[3] = {x(i, 0), x(i, 1), x(i, 2)};
        const T vi[3] = {v(i, 0), v(i, 1), v(i, 2)};
        const T r0 = rho0(i);
        T e = r0 * (vi[0] * gpsi(i, 0) + vi[1] * gpsi(i, 1) + vi[2] * gpsi(i, 2));
        if (moving) e -= r0 * vpsi(i);  // relative to moving boundaries (moving_boundary.hpp)
        const int c = count(i);
        for (int k = 0; k < c; ++k) {
          const int j = nbr(i, k);
          const T d[3] = {xi[0] - x(j, 0), xi[1] - x(j, 1), xi[2] - x(j, 2)};
          const T gf = gw(i, k);
          e += gf * ((vi[0] - v(j, 0)) * d[0] + (vi[1] - v(j, 1)) * d[1] + (vi[2] - v(j, 2)) * d[2]);
        }
        T out;
        if (mode == 0) {
          out = e > T(0) ? e : T(0);
          if (c < min_neighbours && !(psi(i) > T(0))) out = T(0);
        } else {
          const T pred = rho(i) + dt * e - r0;
          out = pred > T(0) ? pred : T(0);
        }
        if (!kmath::isfinite(out)) out = T(kErrorCap) * r0;
        err(i) = out;
        const double rel = double(out / r0);
        s += static_cast<long long>((rel < kErrorCap ? rel : kErrorCap) * kErrorScale);
      },
      sum);
  return n > 0 ? double(sum) / kErrorScale / double(n) : 0.0;
}

// One Jacobi sweep (err is overwritten): pi_i = err_i alpha_i scale (scale omega/dt for the divergence solve,
// omega/dt^2 for the density solve, omega the relaxation), the velocity change above, and acc_i += pi_i.
template <class Exec, class T, class Device>
void pressure_sweep(const Exec& exec, const Particles<T, Device>& p, const SmoothingKernel<T>& K, T dt, T scale,
                    const Kokkos::View<T*, Device>& acc) {
  const auto x = p.x;
  const auto v = p.v;
  const auto rho0 = p.rho0;
  const auto gpsi = p.gpsi;
  const auto err = p.err;
  const auto alpha = p.alpha;
  const auto nbr = p.nbr;
  const auto count = p.nbr_count;
  const auto gw = p.gw;
  (void)K;
  // err becomes this sweep's pressure increment pi_i (density_error refills it afterwards).
  Kokkos::parallel_for(
      "splatsim::sph::pressure_increment", Kokkos::RangePolicy<Exec>(exec, 0, p.size()), KOKKOS_LAMBDA(const int i) {
        const T pii = err(i) * alpha(i) * scale;
        err(i) = pii;
        acc(i) += pii;
      });
  Kokkos::parallel_for(
      "splatsim::sph::pressure_sweep", Kokkos::RangePolicy<Exec>(exec, 0, p.size()), KOKKOS_LAMBDA(const int i) {
        const T pii = err(i);
        const T xi[3] = {x(i, 0), x(i, 1), x(i, 2)};
        T dv[3] = {T(0), T(0), T(0)};
        const int c = count(i);
        for (int k = 0; k < c; ++k) {
          const int j = nbr(i, k);
          const T pij = pii + err(j);
          if (pij == T(0)) continue;
          const T d[3] = {xi[0] - x(j, 0), xi[1] - x(j, 1), xi[2] - x(j, 2)};
          const T f = pij * gw(i, k);
          for (int a = 0; a < 3; ++a) dv[a] += f * d[a];
        }
        const T b = T(kMirror) * rho0(i) * pii;
        for (int a = 0; a < 3; ++a) v(i, a) -= dt * (dv[a] + b * gpsi(i, a));
      });
}

// The velocity change of given pressure values factor * pv (the warm start).
template <class Exec, class T, class Device>
void apply_pressure(const Exec& exec, const Particles<T, Device>& p, const SmoothingKernel<T>& K, T dt, T factor,
                    const Kokkos::View<T*, Device>& pv) {
  const auto x = p.x;
  const auto v = p.v;
  const auto rho0 = p.rho0;
  const auto gpsi = p.gpsi;
  const auto nbr = p.nbr;
  const auto count = p.nbr_count;
  const auto gw = p.gw;
  Kokkos::parallel_for(
      "splatsim::sph::apply_pressure", Kokkos::RangePolicy<Exec>(exec, 0, p.size()), KOKKOS_LAMBDA(const int i) {
        const T pii = factor * pv(i);
        const T xi[3] = {x(i, 0), x(i, 1), x(i, 2)};
        T dv[3] = {T(0), T(0), T(0)};
        const int c = count(i);
        for (int k = 0; k < c; ++k) {
          const int j = nbr(i, k);
          const T pij = pii + factor * pv(j);
          if (pij == T(0)) continue;
          const T d[3] = {xi[0] - x(j, 0), xi[1] - x(j, 1), xi[2] - x(j, 2)};
          const T f = pij * gw(i, k);
          for (int a = 0; a < 3; ++a) dv[a] += f * d[a];
        }
        const T b = T(kMirror) * rho0(i) * pii;
        for (int a = 0; a < 3; ++a) v(i, a) -= dt * (dv[a] + b * gpsi(i, a));
      });
}

// pv_i = factor pv_i where err_i > 0 (density_error's value: compressing, or predicted above rest
// density) and the particle has at least min_neighbours fluid neighbours, else 0: the warm start
// keeps the pressure where it is needed and drops it where a particle has come free. A lone
// particle (no fluid neighbour) is left out: its factor is set by the boundary alone,
// 1 / (2 rho0^2 |grad Psi|^2), so a value from a substep near the support's edge (|grad Psi| tiny,
// pi huge) applied one step closer to the wall would fling it off at many times its speed.
template <class Exec, class T, class Device>
void warm_start_where_compressed(const Exec& exec, const Particles<T, Device>& p, const Kokkos::View<T*, Device>& pv,
                                 T factor, int min_neighbours = 0) {
  const auto err = p.err;
  const auto count = p.nbr_count;
  Kokkos::parallel_for(
      "splatsim::sph::warm_start_compressed", Kokkos::RangePolicy<Exec>(exec, 0, p.size()), KOKKOS_LAMBDA(const int i) {
        pv(i) = err(i) > T(0) && count(i) >= min_neighbours ? factor * pv(i) : T(0);
      });
}

}  // namespace splatsim::sph
