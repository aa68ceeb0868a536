#pragma once
// atan2 for device code, as a branch-light rational approximation (Cephes atan: range reduction to
// |x| <= 0.66 about 0, pi/4 and pi/2, a (4, 5) rational in x^2; for |x| < 0.1 a Taylor polynomial
// without division; within 4.5e-16 rad of the C library atan2, tests/host/test_xpbd_constraints.cpp).
// About 5x faster than the library call, and the same on every backend (kmath has no atan2 yet).
#include "backends/kokkos_compat.hpp"

namespace splatsim::xpbd::detail {

// atan(t) for |t| < 0.1: the Taylor series to t^15, truncation below |t| t^16 / 17 < 6e-19 |t|;
// no division, Estrin's scheme keeps the dependency chain short.
template <class T>
KOKKOS_FORCEINLINE_FUNCTION T atan_small(T t) {
  const T z = t * t;
  const T z2 = z * z, z4 = z2 * z2;
  const T q = (T(-1.0 / 3) + T(1.0 / 5) * z) + z2 * (T(-1.0 / 7) + T(1.0 / 9) * z) +
              z4 * ((T(-1.0 / 11) + T(1.0 / 13) * z) + z2 * T(-1.0 / 15));
  return t + t * (z * q);
}

template <class T>
KOKKOS_INLINE_FUNCTION T atan_cephes(T x) {
  const T P0 = T(-8.750608600031904122785E-1), P1 = T(-1.615753718733365076637E1), P2 = T(-7.500855792314704667340E1),
          P3 = T(-1.228866684490136173410E2), P4 = T(-6.485021904942025371773E1);
  const T Q0 = T(2.485846490142306297962E1), Q1 = T(1.650270098316988542046E2), Q2 = T(4.328810604912902668951E2),
          Q3 = T(4.853903996359136964868E2), Q4 = T(1.945506571482613964425E2);
  const T more_bits = T(6.123233995736765886130E-17), tan_3pi_8 = T(2.41421356237309504880);
  const T half_pi = T(1.57079632679489661923), quarter_pi = T(0.785398163397448309616);
  const T sign = x < T(0) ? T(-1) : T(1);
  x = x < T(0) ? -x : x;
  T y = T(0), extra = T(0);
  if (x > tan_3pi_8) {
    y = half_pi;
    extra = more_bits;
    x = T(-1) / x;
  } else if (x > T(0.66)) {
    y = quarter_pi;
    extra = T(0.5) * more_bits;
    x = (x - T(1)) / (x + T(1));
  }
  const T z = x * x;
  if (y == T(0) && x < T(0.1)) return sign * atan_small(x);  // a bending constraint near its rest angle: the common case
  const T r = z * ((((P0 * z + P1) * z + P2) * z + P3) * z + P4) / (((((z + Q0) * z + Q1) * z + Q2) * z + Q3) * z + Q4);
  return sign * (y + (x * r + x + extra));
}

template <class T>
KOKKOS_INLINE_FUNCTION T atan2(T y, T x) {
  const T pi = T(3.14159265358979323846);
  if (x > T(0)) return atan_cephes(y / x);
  if (x < T(0)) return y >= T(0) ? atan_cephes(y / x) + pi : atan_cephes(y / x) - pi;
  return y > T(0) ? T(0.5) * pi : (y < T(0) ? T(-0.5) * pi : T(0));
}

}  // namespace splatsim::xpbd::detail
