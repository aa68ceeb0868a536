#pragma once
// Bounding box and largest speed of a particle set, for the couplers' broad phase (a coupler
// skips a pair whose boxes, grown by the substep's reach, do not overlap). Any views indexable
// as x(i, a), v(i, a) over [0, n). An empty set gives lo > hi (an empty box) and speed 0.
#include "backends/kokkos_compat.hpp"

namespace splatsim {

template <class Exec, class X, class V, class T>
void particle_bounds(const Exec& exec, int n, const X& x, const V& v, T lo[3], T hi[3], T& max_speed) {
  for (int a = 0; a < 3; ++a) {
    Kokkos::MinMaxScalar<T> mm;
    Kokkos::parallel_reduce(
        "splatsim::particle_bounds", Kokkos::RangePolicy<Exec>(exec, 0, n),
        KOKKOS_LAMBDA(const int i, Kokkos::MinMaxScalar<T>& r) {
          const T xi = x(i, a);
          if (xi < r.min_val) r.min_val = xi;
          if (xi > r.max_val) r.max_val = xi;
        },
        Kokkos::MinMax<T>(mm));
    lo[a] = n > 0 ? mm.min_val : T(1);
    hi[a] = n > 0 ? mm.max_val : T(-1);
  }
  T v2 = 0;
  Kokkos::parallel_reduce(
      "splatsim::particle_max_speed", Kokkos::RangePolicy<Exec>(exec, 0, n),
      KOKKOS_LAMBDA(const int i, T& m) {
        const T s = v(i, 0) * v(i, 0) + v(i, 1) * v(i, 1) + v(i, 2) * v(i, 2);
        if (s > m) m = s;
      },
      Kokkos::Max<T>(v2));
  max_speed = kmath::sqrt(v2);
}

// Whether two boxes, each grown by its margin (m), overlap.
template <class T>
bool boxes_overlap(const T alo[3], const T ahi[3], T amargin, const T blo[3], const T bhi[3], T bmargin) {
  for (int a = 0; a < 3; ++a)
    if (alo[a] - amargin > bhi[a] + bmargin || blo[a] - bmargin > ahi[a] + amargin) return false;
  return true;
}

}  // namespace splatsim
