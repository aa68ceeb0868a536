#pragma once
// Passive points carried by the MPM velocity field (the original Gaussians of a splat object,
// as PhysGaussian moves them): each gets the material's velocity and velocity gradient at its
// position (interpolate_material), x += dt v, F = (I + dt grad v) F. They add no mass.
#include "kernels/mpm/interpolate.hpp"

namespace splatsim::mpm {

template <class T, class Device>
struct Tracers {
  Kokkos::View<T* [3], Device> x;     // position, m
  Kokkos::View<T* [3][3], Device> F;  // deformation gradient since the start, -
  int size() const { return static_cast<int>(x.extent(0)); }
};

template <class Exec, class T, class Device>
void g2p_tracers(const Exec& exec, const Tracers<T, Device>& tr, const GridNodes<T, Device>& grid,
                 const GridGeom<T>& g, T dt) {
  const auto x = tr.x;
  const auto F = tr.F;
  Kokkos::parallel_for(
      "splatsim::mpm::g2p_tracers", Kokkos::RangePolicy<Exec>(exec, 0, tr.size()), KOKKOS_LAMBDA(const int pi) {
        const T xp[3] = {x(pi, 0), x(pi, 1), x(pi, 2)};
        T gx[3];
        if (!grid_coords(g, xp, gx)) return;  // non-finite: the particles' guard reports the run
        T vp[3];
        Mat3<T> L;
        if (!interpolate_material(grid, g, gx, vp, L)) return;  // no material near: stays put
        for (int a = 0; a < 3; ++a) {
          T xa = x(pi, a) + dt * vp[a];
          xa = xa < g.lo[a] ? g.lo[a] : (xa > g.hi[a] ? g.hi[a] : xa);
          x(pi, a) = xa;
        }
        Mat3<T> Fp;
        for (int a = 0; a < 3; ++a)
          for (int b = 0; b < 3; ++b) Fp(a, b) = F(pi, a, b);
        const Mat3<T> Fn = (identity3<T>() + dt * L) * Fp;
        for (int a = 0; a < 3; ++a)
          for (int b = 0; b < 3; ++b) F(pi, a, b) = Fn(a, b);
      });
}

}  // namespace splatsim::mpm
