#pragma once
// Grid-to-particle: APIC velocity and affine matrix, advection, deformation update (F, or J for
// the F-less materials) with the material's return mapping, and the boundary clamp that keeps
// every particle on the grid.
// Returns G2pStats: max |v|^2 and max |v - v_before|^2 over the particles for the next time
// step (max_v2 = non_finite_flag() and first_bad the least such particle if any particle's state
// is NaN/Inf, or its |v|^2 or |v - v_before|^2 reaches the flag), and the volume ratios J = det F
// (or J) after the update: how many are inverted (J <= 0) or collapsed (0 < J < kCollapsedJ), the least.
#include "kernels/mpm/interpolate.hpp"

namespace splatsim::mpm {

template <class T>
KOKKOS_INLINE_FUNCTION constexpr T non_finite_flag() { return T(1e30); }

// A particle whose volume shrank below a thousandth of its rest volume has collapsed: no material
// here compacts that far (snow hardens, sand and fluids keep their volume to a few per cent).
constexpr double kCollapsedJ = 1e-3;

// The reduction of one G2P pass (Kokkos joins it with +=; the volatile overload is Kokkos 3's).
template <class T>
struct G2pStats {
  T max_v2 = T(0), max_dv2 = T(0);
  T min_J = non_finite_flag<T>();
  int inverted = 0, collapsed = 0;
  int first_bad = kNoParticle;  // the least index of a flagged particle
  static constexpr int kNoParticle = 2147483647;
  KOKKOS_INLINE_FUNCTION G2pStats() {}
  KOKKOS_INLINE_FUNCTION void join(const G2pStats& o) {
    if (o.max_v2 > max_v2) max_v2 = o.max_v2;
    if (o.max_dv2 > max_dv2) max_dv2 = o.max_dv2;
    if (o.min_J < min_J) min_J = o.min_J;
    if (o.first_bad < first_bad) first_bad = o.first_bad;
    inverted += o.inverted;
    collapsed += o.collapsed;
  }
  KOKKOS_INLINE_FUNCTION G2pStats& operator+=(const G2pStats& o) {
    join(o);
    return *this;
  }
  KOKKOS_INLINE_FUNCTION void operator+=(const volatile G2pStats& o) volatile {
    if (o.max_v2 > max_v2) max_v2 = o.max_v2;
    if (o.max_dv2 > max_dv2) max_dv2 = o.max_dv2;
    if (o.min_J < min_J) min_J = o.min_J;
    if (o.first_bad < first_bad) first_bad = o.first_bad;
    inverted += o.inverted;
    collapsed += o.collapsed;
  }
};

// Particles [begin, end) are all of material Model, with parameters mp.
template <class Model, class Exec, class T, class Device>
G2pStats<T> g2p(const Exec& exec, int begin, int end, const Particles<T, Device>& p, const GridNodes<T, Device>& grid,
                const GridGeom<T>& g, T dt, const typename Model::template Params<T>& mp) {
  const auto plastic = p.plastic;
  const auto x = p.x;
  const auto v = p.v;
  const auto F = p.F;
  const auto J = p.J;
  const int j_begin = p.j_begin;
  const auto C = p.C;
  const T collapsed_J = T(kCollapsedJ);
  G2pStats<T> stats;
  Kokkos::parallel_reduce(
      "splatsim::mpm::g2p", Kokkos::RangePolicy<Exec>(exec, begin, end),
      KOKKOS_LAMBDA(const int pi, G2pStats<T>& local) {
        const T xp[3] = {x(pi, 0), x(pi, 1), x(pi, 2)};
        T gx[3];
        if (!grid_coords(g, xp, gx)) {  // only non-finite input leaves the grid
          local.max_v2 = non_finite_flag<T>();
          if (pi < local.first_bad) local.first_bad = pi;
          return;
        }
        T vp[3];
        Mat3<T> Cp;
        interpolate_apic(grid, g, gx, vp, Cp);
        T check = T(0), dv2 = T(0);
        for (int a = 0; a < 3; ++a) {
          T xa = x(pi, a) + dt * vp[a];
          if (xa < g.lo[a]) { xa = g.lo[a]; if (vp[a] < T(0)) vp[a] = T(0); }
          if (xa > g.hi[a]) { xa = g.hi[a]; if (vp[a] > T(0)) vp[a] = T(0); }
          const T dva = vp[a] - v(pi, a);  // the substep's velocity change, the boundary's stop included
          dv2 += dva * dva;
          x(pi, a) = xa;
          v(pi, a) = vp[a];
          check += xa + vp[a];
        }
        T state[kStateArray<Model>] = {};
        for (int k = 0; k < Model::state_slots; ++k) state[k] = plastic(pi, k);
        T Jp = T(1);
        // Both branches are captured above, outside the if constexpr (nvcc's extended lambdas).
        const auto& Fv = F;
        const auto& Jv = J;
        const int jb = j_begin;
        const auto& mpv = mp;
        (void)Jv;
        (void)jb;
        if constexpr (kStoresF<Model>) {
          Mat3<T> Fp;
          for (int a = 0; a < 3; ++a)
            for (int b = 0; b < 3; ++b) Fp(a, b) = Fv(pi, a, b);
          const Mat3<T> Fn = Model::project(mpv, (identity3<T>() + dt * Cp) * Fp, state);
          for (int a = 0; a < 3; ++a)
            for (int b = 0; b < 3; ++b) {
              Fv(pi, a, b) = Fn(a, b);
              check += Fn(a, b);
            }
          Jp = det(Fn);
        } else {  // F-less (fluid): only the volume ratio, J <- J (1 + dt tr C) (Hu et al. 2018)
          (void)Fv;
          const T Jn = Model::project(mpv, Jv(pi - jb) * (T(1) + dt * trace(Cp)), state);
          Jv(pi - jb) = Jn;
          check += Jn;
          Jp = Jn;
        }
        if (Jp < local.min_J) local.min_J = Jp;
        if (Jp <= T(0)) ++local.inverted;
        else if (Jp < collapsed_J) ++local.collapsed;
        for (int k = 0; k < Model::state_slots; ++k) plastic(pi, k) = state[k];
        for (int a = 0; a < 3; ++a)
          for (int b = 0; b < 3; ++b) {
            C(pi, a, b) = Cp(a, b);
            check += Cp(a, b);
          }
        const T v2 = vp[0] * vp[0] + vp[1] * vp[1] + vp[2] * vp[2];
        // NaN, inf, or a speed (or a velocity change) whose square overflows or reaches the flag:
        // the flag and the particle, never a comparison that NaN fails silently.
        const bool bad = !kmath::isfinite(check + v2 + dv2) || !(v2 < non_finite_flag<T>()) ||
                         !(dv2 < non_finite_flag<T>());
        const T value = bad ? non_finite_flag<T>() : v2;
        if (value > local.max_v2) local.max_v2 = value;
        if (!bad && dv2 > local.max_dv2) local.max_dv2 = dv2;
        if (bad && pi < local.first_bad) local.first_bad = pi;
      },
      stats);
  return stats;
}

}  // namespace splatsim::mpm
