#pragma once
// Grid-to-particle: APIC velocity and affine matrix, advection, deformation update with the
// material's return mapping, and the boundary clamp that keeps every particle on the grid.
// Returns max |v|^2 over the particles for the next CFL step, or kNonFinite if any particle's
// state is NaN/Inf (the driver then locates it with first_nonfinite()).
#include "kernels/mpm/bspline.hpp"
#include "kernels/mpm/state.hpp"

namespace splatsim::mpm {

template <class T>
KOKKOS_INLINE_FUNCTION constexpr T non_finite_flag() { return T(1e30); }

template <class Model, class Exec, class T, class Device>
T g2p(const Exec& exec, int begin, int end, const Particles<T, Device>& p, const GridNodes<T, Device>& grid,
      const GridGeom<T>& g, T dt) {
  const auto x = p.x;
  const auto v = p.v;
  const auto F = p.F;
  const auto C = p.C;
  T max_v2 = 0;
  Kokkos::parallel_reduce(
      "splatsim::mpm::g2p", Kokkos::RangePolicy<Exec>(exec, begin, end),
      KOKKOS_LAMBDA(const int pi, T& local_max) {
        T gx[3];
        for (int a = 0; a < 3; ++a) gx[a] = (x(pi, a) - g.origin[a]) * g.inv_dx;
        for (int a = 0; a < 3; ++a)
          if (!(gx[a] >= T(0.5) && gx[a] < T(g.n[a]) - T(1.5))) {
            local_max = non_finite_flag<T>();
            return;
          }
        const Bspline1d<T> bx = quadratic_bspline(gx[0]), by = quadratic_bspline(gx[1]),
                           bz = quadratic_bspline(gx[2]);
        T vp[3] = {T(0), T(0), T(0)};
        Mat3<T> B = zero3<T>();  // sum_i N_i v_i (x_i - x_p)^T
        for (int i = 0; i < 3; ++i)
          for (int j = 0; j < 3; ++j)
            for (int k = 0; k < 3; ++k) {
              const T w = bx.w[i] * by.w[j] * bz.w[k];
              const T d[3] = {(T(i) - bx.fx) * g.dx, (T(j) - by.fx) * g.dx, (T(k) - bz.fx) * g.dx};
              const int node = g.flat(bx.base + i, by.base + j, bz.base + k);
              for (int a = 0; a < 3; ++a) {
                const T wv = w * grid(node, a + 1);
                vp[a] += wv;
                B(a, 0) += wv * d[0];
                B(a, 1) += wv * d[1];
                B(a, 2) += wv * d[2];
              }
            }
        const Mat3<T> Cp = (T(4) * g.inv_dx * g.inv_dx) * B;
        T check = T(0);
        for (int a = 0; a < 3; ++a) {
          T xa = x(pi, a) + dt * vp[a];
          if (xa < g.lo[a]) { xa = g.lo[a]; if (vp[a] < T(0)) vp[a] = T(0); }
          if (xa > g.hi[a]) { xa = g.hi[a]; if (vp[a] > T(0)) vp[a] = T(0); }
          x(pi, a) = xa;
          v(pi, a) = vp[a];
          check += xa + vp[a];
        }
        Mat3<T> Fp;
        for (int a = 0; a < 3; ++a)
          for (int b = 0; b < 3; ++b) Fp(a, b) = F(pi, a, b);
        const Mat3<T> Fn = Model::project((identity3<T>() + dt * Cp) * Fp);
        for (int a = 0; a < 3; ++a)
          for (int b = 0; b < 3; ++b) {
            F(pi, a, b) = Fn(a, b);
            C(pi, a, b) = Cp(a, b);
            check += Fn(a, b) + Cp(a, b);
          }
        const T v2 = vp[0] * vp[0] + vp[1] * vp[1] + vp[2] * vp[2];
        const T value = kmath::isfinite(check) ? v2 : non_finite_flag<T>();
        if (value > local_max) local_max = value;
      },
      Kokkos::Max<T>(max_v2));
  return max_v2;
}

}  // namespace splatsim::mpm
