#pragma once
// Quadratic B-spline weights for a particle at grid coordinate gx (position / dx, measured
// from the grid origin): the 3 nodes base, base+1, base+2 with base = floor(gx - 0.5).
#include "backends/kokkos_compat.hpp"

namespace splatsim::mpm {

template <class T>
struct Bspline1d {
  int base;
  T fx;      // gx - base, in [0.5, 1.5)
  T w[3];    // weights, sum to 1
  T dw[3];   // d w / d gx, sum to 0
};

template <class T>
KOKKOS_INLINE_FUNCTION Bspline1d<T> quadratic_bspline(T gx) {
  Bspline1d<T> b;
  b.base = static_cast<int>(kmath::floor(gx - T(0.5)));
  b.fx = gx - T(b.base);
  const T d0 = T(1.5) - b.fx, d1 = b.fx - T(1), d2 = b.fx - T(0.5);
  b.w[0] = T(0.5) * d0 * d0;
  b.w[1] = T(0.75) - d1 * d1;
  b.w[2] = T(0.5) * d2 * d2;
  b.dw[0] = -d0;
  b.dw[1] = T(-2) * d1;
  b.dw[2] = d2;
  return b;
}

}  // namespace splatsim::mpm
