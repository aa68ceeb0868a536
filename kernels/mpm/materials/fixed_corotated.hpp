#pragma once
// Fixed-corotated elasticity (Stomakhin et al. 2012), inversion-safe through the signed SVD:
//   Psi(F) = mu sum_i (s_i - 1)^2 + lambda/2 (J - 1)^2,   P = 2 mu (F - R) + lambda (J - 1) J F^-T
// with R = U V^T the polar rotation. J F^-T is the cofactor matrix, finite when F is singular.
// Elastic: no plastic state, the return mapping keeps the trial F. Optional Kelvin-Voigt damping
// (key `damping`, Pa s): the viscous Kirchhoff stress J eta (C + C^T) added in P2G, so a jelly's
// vibrations die out as a real one's do.
#include "kernels/math/polar3.hpp"
#include "kernels/mpm/materials/material.hpp"

namespace splatsim::mpm {

struct FixedCorotated {
  static constexpr const char* name = "fixed_corotated";
  static constexpr MaterialKey keys[] = {
      {"youngs_modulus", "Pa", 0, kUnbounded, true, false, true, 0},
      {"poisson_ratio", "-", -1, 0.5, true, true, true, 0},
      {"damping", "Pa s", 0, kUnbounded, false, false, false, 0},
  };
  static constexpr int num_keys = 3;
  static constexpr int state_slots = 0;
  static constexpr bool viscous = true;

  template <class T>
  struct Params {
    T mu, lambda;  // Lame parameters, Pa
    T eta;         // Kelvin-Voigt damping viscosity, Pa s
  };
  // Lame parameters from E and nu (double, so every Real sees the same rounding).
  static double lame_mu(double E, double nu) { return E / (2 * (1 + nu)); }
  static double lame_lambda(double E, double nu) { return E * nu / ((1 + nu) * (1 - 2 * nu)); }
  template <class T>
  static Params<T> params(const double* v) {
    return {T(lame_mu(v[0], v[1])), T(lame_lambda(v[0], v[1])), T(v[2])};
  }
  static double viscosity(const double* v) { return v[2]; }
  // P-wave speed sqrt((lambda + 2 mu) / rho).
  static double wave_speed(const double* v, double density) {
    return kmath::sqrt((lame_lambda(v[0], v[1]) + 2 * lame_mu(v[0], v[1])) / density);
  }

  template <class T>
  KOKKOS_INLINE_FUNCTION static void init_state(const Params<T>&, T*) {}

  template <class T>
  KOKKOS_INLINE_FUNCTION static T energy_density(const Params<T>& p, const Mat3<T>& F, const T*) {
    const Svd3<T> d = svd3(F);
    const T J = d.s[0] * d.s[1] * d.s[2];
    const T a = d.s[0] - T(1), b = d.s[1] - T(1), c = d.s[2] - T(1);
    return p.mu * (a * a + b * b + c * c) + T(0.5) * p.lambda * (J - T(1)) * (J - T(1));
  }

  // First Piola-Kirchhoff stress.
  template <class T>
  KOKKOS_INLINE_FUNCTION static Mat3<T> piola(const Params<T>& p, const Mat3<T>& F) {
    const Mat3<T> R = rotation_of(F);
    const T J = det(F);
    return T(2) * p.mu * (F - R) + (p.lambda * (J - T(1))) * cofactor(F);
  }

  // Kirchhoff stress tau = P F^T, what the MLS-MPM P2G needs.
  template <class T>
  KOKKOS_INLINE_FUNCTION static Mat3<T> kirchhoff(const Params<T>& p, const Mat3<T>& F, const T*) {
    const Mat3<T> R = rotation_of(F);
    const T J = det(F);
    Mat3<T> tau = T(2) * p.mu * mul_abt(F - R, F);
    const T pr = p.lambda * (J - T(1)) * J;
    tau(0, 0) += pr; tau(1, 1) += pr; tau(2, 2) += pr;
    return tau;
  }

  // Elastic: the trial state is the new state.
  template <class T>
  KOKKOS_INLINE_FUNCTION static Mat3<T> project(const Params<T>&, const Mat3<T>& F_trial, T*) { return F_trial; }
};

}  // namespace splatsim::mpm
