#pragma once
// SPH smoothing kernels in 3-D with compact support radius h (SPlisHSPlasH's convention: W is
// zero for r >= h; the particle radius r_p gives h = 4 r_p by default). Cubic spline (Monaghan
// 1992, normalised 8 / (pi h^3)) and Wendland C2 (Wendland 1995, 21 / (2 pi h^3)). Copied by
// value into kernels; the kind is a runtime switch (one instantiation, no dynamic dispatch).
#include "backends/kokkos_compat.hpp"

namespace splatsim::sph {

enum KernelKind : int { kCubicSpline = 0, kWendlandC2 = 1 };

template <class T>
struct SmoothingKernel {
  int kind = kCubicSpline;
  T h = T(0);      // support radius, m
  T inv_h = T(0);
  T sigma = T(0);  // normalisation, 1/m^3

  static SmoothingKernel make(int kind, T h) {
    SmoothingKernel k;
    k.kind = kind;
    k.h = h;
    k.inv_h = T(1) / h;
    const T pi = T(3.14159265358979323846);
    k.sigma = kind == kWendlandC2 ? T(21) / (T(2) * pi * h * h * h) : T(8) / (pi * h * h * h);
    return k;
  }

  // W(r), 1/m^3.
  KOKKOS_INLINE_FUNCTION T W(T r) const {
    const T q = r * inv_h;
    if (!(q < T(1))) return T(0);
    if (kind == kWendlandC2) {
      const T a = T(1) - q;
      return sigma * a * a * a * a * (T(4) * q + T(1));
    }
    if (q <= T(0.5)) return sigma * (T(6) * q * q * (q - T(1)) + T(1));
    const T a = T(1) - q;
    return sigma * T(2) * a * a * a;
  }

  // dW/dr divided by r, 1/m^5: grad_i W(x_i - x_j) = grad_factor(r) (x_i - x_j). Zero at r = 0.
  KOKKOS_INLINE_FUNCTION T grad_factor(T r) const {
    const T q = r * inv_h;
    if (!(q < T(1)) || !(r > T(1e-9) * h)) return T(0);
    T dWdr;
    if (kind == kWendlandC2) {
      const T a = T(1) - q;
      dWdr = -T(20) * sigma * q * a * a * a * inv_h;
    } else if (q <= T(0.5)) {
      dWdr = T(6) * sigma * q * (T(3) * q - T(2)) * inv_h;
    } else {
      const T a = T(1) - q;
      dWdr = -T(6) * sigma * a * a * inv_h;
    }
    return dWdr / r;
  }
};

}  // namespace splatsim::sph
