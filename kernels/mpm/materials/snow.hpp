#pragma once
// Snow (Stomakhin, Schroeder, Chai, Teran & Selle 2013, "A material point method for snow
// simulation", §5-6): F is the elastic part F_E; its singular values are clamped to
// [1 - theta_c, 1 + theta_s] after every F update, what the clamp removes goes into the plastic
// part, of which only its volume Jp = det F_P is kept (state slot 0). The elastic part is
// fixed-corotated with Lame parameters hardened by the plastic compaction,
//   mu = mu0 h, lambda = lambda0 h,   h = exp(xi (1 - Jp)),
// so compacted snow (Jp < 1) stiffens and stretched snow (Jp > 1) softens and breaks. h is
// capped at max_hardening (the explicit time step is bounded with the hardest snow the cap
// allows; taichi's mpm99 caps it at 5 the same way, and also floors it at 0.1, which this does
// not: stretched snow softens all the way and comes apart). The return keeps the total volume:
// Jp det F_E before = after.
#include "kernels/math/svd3.hpp"
#include "kernels/mpm/materials/fixed_corotated.hpp"
#include "kernels/mpm/materials/material.hpp"

namespace splatsim::mpm {

struct Snow {
  static constexpr const char* name = "snow";
  // Defaults: the paper's reference snow (its Table 2 first row, E0 = 1.4e5 Pa, nu = 0.2).
  static constexpr MaterialKey keys[] = {
      {"youngs_modulus", "Pa", 0, kUnbounded, true, false, false, 1.4e5},
      {"poisson_ratio", "-", -1, 0.5, true, true, false, 0.2},
      {"critical_compression", "-", 0, 1, true, true, false, 2.5e-2},
      {"critical_stretch", "-", 0, kUnbounded, true, false, false, 7.5e-3},
      {"hardening", "-", 0, kUnbounded, false, false, false, 10},
      {"max_hardening", "-", 1, kUnbounded, false, false, false, 5},
  };
  static constexpr int num_keys = 6;
  static constexpr int state_slots = 1;  // Jp: volume ratio of the plastic part, -
  static constexpr bool viscous = false;

  template <class T>
  struct Params {
    T mu0, lambda0;     // Lame parameters of uncompacted snow, Pa
    T lo, hi;           // clamp of F_E's singular values: 1 - theta_c, 1 + theta_s
    T xi;               // hardening coefficient
    T max_hardening;    // cap on exp(xi (1 - Jp))
  };
  template <class T>
  static Params<T> params(const double* v) {
    return {T(FixedCorotated::lame_mu(v[0], v[1])), T(FixedCorotated::lame_lambda(v[0], v[1])), T(1 - v[2]),
            T(1 + v[3]), T(v[4]), T(v[5])};
  }
  static double viscosity(const double*) { return 0; }
  // The P-wave speed of the hardest snow the cap allows.
  static double wave_speed(const double* v, double density) {
    return kmath::sqrt(v[5] * (FixedCorotated::lame_lambda(v[0], v[1]) + 2 * FixedCorotated::lame_mu(v[0], v[1])) /
                       density);
  }

  template <class T>
  KOKKOS_INLINE_FUNCTION static void init_state(const Params<T>&, T* s) { s[0] = T(1); }

  // h = exp(xi (1 - Jp)), capped at max_hardening.
  template <class T>
  KOKKOS_INLINE_FUNCTION static T hardening_factor(const Params<T>& p, T Jp) {
    return kmath::min(kmath::exp(p.xi * (T(1) - Jp)), p.max_hardening);
  }

  // The fixed-corotated parameters of snow with plastic volume Jp.
  template <class T>
  KOKKOS_INLINE_FUNCTION static FixedCorotated::Params<T> elastic(const Params<T>& p, T Jp) {
    const T h = hardening_factor(p, Jp);
    return {p.mu0 * h, p.lambda0 * h, T(0)};
  }

  template <class T>
  KOKKOS_INLINE_FUNCTION static T energy_density(const Params<T>& p, const Mat3<T>& F, const T* state) {
    return FixedCorotated::energy_density(elastic(p, state[0]), F, state);
  }

  template <class T>
  KOKKOS_INLINE_FUNCTION static Mat3<T> kirchhoff(const Params<T>& p, const Mat3<T>& F, const T* state) {
    return FixedCorotated::kirchhoff(elastic(p, state[0]), F, state);
  }

  // Whether every singular value of F surely lies in [lo, hi], without an SVD: the eigenvalues
  // of b = F F^T (the squared singular values) lie within q -+ 2 p, q = tr b / 3 and
  // p = |b - q I| / sqrt 6 (Smith 1961's bounds, cos in [-1, 1]). Conservative: a false "no" only
  // costs the SVD. Not for inverted F (det <= 0), whose s[2] is negative.
  template <class T>
  KOKKOS_INLINE_FUNCTION static bool surely_inside(const Mat3<T>& F, T lo, T hi) {
    if (!(det(F) > T(0))) return false;
    const Mat3<T> b = mul_abt(F, F);
    const T q = (b(0, 0) + b(1, 1) + b(2, 2)) / T(3);
    const T d0 = b(0, 0) - q, d1 = b(1, 1) - q, d2 = b(2, 2) - q;
    const T p2 = (d0 * d0 + d1 * d1 + d2 * d2 + T(2) * (b(0, 1) * b(0, 1) + b(0, 2) * b(0, 2) + b(1, 2) * b(1, 2))) / T(6);
    const T r = T(2) * kmath::sqrt(p2);
    return q - r >= lo * lo && q + r <= hi * hi;
  }

  // Clamp the singular values; the removed volume moves to Jp (total J = Jp det F_E kept). An
  // inverted F_trial (s[2] < 0) is clamped to 1 - theta_c and counted by its volume |det|. A
  // trial state inside the band (snow at rest, or loaded within its elastic range) is kept as
  // it is without an SVD.
  template <class T>
  KOKKOS_INLINE_FUNCTION static Mat3<T> project(const Params<T>& p, const Mat3<T>& F_trial, T* state) {
    if (surely_inside(F_trial, p.lo, p.hi)) return F_trial;
    const Svd3<T> d = svd3(F_trial);
    T c[3];
    for (int i = 0; i < 3; ++i) c[i] = kmath::clamp(d.s[i], p.lo, p.hi);
    state[0] *= kmath::fabs(d.s[0] * d.s[1] * d.s[2]) / (c[0] * c[1] * c[2]);
    Mat3<T> Ud = d.U;
    for (int i = 0; i < 3; ++i)
      for (int r = 0; r < 3; ++r) Ud(r, i) *= c[i];
    return mul_abt(Ud, d.V);
  }
};

}  // namespace splatsim::mpm
