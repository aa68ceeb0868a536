#pragma once
// Grid-to-particle: APIC velocity and affine matrix, advection, deformation update (F, or J for
// the F-less materials) with the material's return mapping, and the boundary clamp that keeps
// every particle on the grid.
// Returns max |v|^2 over the particles for the next CFL step, or kNonFinite if any particle's
// state is NaN/Inf (the driver then locates it with first_nonfinite()).
#include "kernels/mpm/interpolate.hpp"

namespace splatsim::mpm {

template <class T>
KOKKOS_INLINE_FUNCTION constexpr T non_finite_flag() { return T(1e30); }

// Particles [begin, end) are all of material Model, with parameters mp.
template <class Model, class Exec, class T, class Device>
T g2p(const Exec& exec, int begin, int end, const Particles<T, Device>& p, const GridNodes<T, Device>& grid,
      const GridGeom<T>& g, T dt, const typename Model::template Params<T>& mp) {
  const auto plastic = p.plastic;
  const auto x = p.x;
  const auto v = p.v;
  const auto F = p.F;
  const auto J = p.J;
  const int j_begin = p.j_begin;
  const auto C = p.C;
  T max_v2 = 0;
  Kokkos::parallel_reduce(
      "splatsim::mpm::g2p", Kokkos::RangePolicy<Exec>(exec, begin, end),
      KOKKOS_LAMBDA(const int pi, T& local_max) {
        const T xp[3] = {x(pi, 0), x(pi, 1), x(pi, 2)};
        T gx[3];
        if (!grid_coords(g, xp, gx)) {
          local_max = non_finite_flag<T>();
          return;
        }
        T vp[3];
        Mat3<T> Cp;
        interpolate_apic(grid, g, gx, vp, Cp);
        T check = T(0);
        for (int a = 0; a < 3; ++a) {
          T xa = x(pi, a) + dt * vp[a];
          if (xa < g.lo[a]) { xa = g.lo[a]; if (vp[a] < T(0)) vp[a] = T(0); }
          if (xa > g.hi[a]) { xa = g.hi[a]; if (vp[a] > T(0)) vp[a] = T(0); }
          x(pi, a) = xa;
          v(pi, a) = vp[a];
          check += xa + vp[a];
        }
        T state[kStateArray<Model>] = {};
        for (int k = 0; k < Model::state_slots; ++k) state[k] = plastic(pi, k);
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
        } else {  // F-less (fluid): only the volume ratio, J <- J (1 + dt tr C) (Hu et al. 2018)
          (void)Fv;
          const T Jn = Model::project(mpv, Jv(pi - jb) * (T(1) + dt * trace(Cp)), state);
          Jv(pi - jb) = Jn;
          check += Jn;
        }
        for (int k = 0; k < Model::state_slots; ++k) plastic(pi, k) = state[k];
        for (int a = 0; a < 3; ++a)
          for (int b = 0; b < 3; ++b) {
            C(pi, a, b) = Cp(a, b);
            check += Cp(a, b);
          }
        const T v2 = vp[0] * vp[0] + vp[1] * vp[1] + vp[2] * vp[2];
        const T value = kmath::isfinite(check) ? v2 : non_finite_flag<T>();
        if (value > local_max) local_max = value;
      },
      Kokkos::Max<T>(max_v2));
  return max_v2;
}

}  // namespace splatsim::mpm
