#pragma once
// Fixed-corotated elasticity (Stomakhin et al. 2012), inversion-safe through the signed SVD:
//   Psi(F) = mu sum_i (s_i - 1)^2 + lambda/2 (J - 1)^2,   P = 2 mu (F - R) + lambda (J - 1) J F^-T
// with R = U V^T the polar rotation. J F^-T is the cofactor matrix, finite when F is singular.
#include "kernels/math/polar3.hpp"

namespace splatsim::mpm {

struct FixedCorotated {
  static constexpr const char* name = "fixed_corotated";
  static constexpr bool has_plasticity = false;

  template <class T>
  KOKKOS_INLINE_FUNCTION static T energy_density(const Mat3<T>& F, T mu, T lambda) {
    const Svd3<T> d = svd3(F);
    const T J = d.s[0] * d.s[1] * d.s[2];
    const T a = d.s[0] - T(1), b = d.s[1] - T(1), c = d.s[2] - T(1);
    return mu * (a * a + b * b + c * c) + T(0.5) * lambda * (J - T(1)) * (J - T(1));
  }

  // First Piola-Kirchhoff stress.
  template <class T>
  KOKKOS_INLINE_FUNCTION static Mat3<T> piola(const Mat3<T>& F, T mu, T lambda) {
    const Mat3<T> R = rotation_of(F);
    const T J = det(F);
    return T(2) * mu * (F - R) + (lambda * (J - T(1))) * cofactor(F);
  }

  // Kirchhoff stress tau = P F^T, what the MLS-MPM P2G needs.
  template <class T>
  KOKKOS_INLINE_FUNCTION static Mat3<T> kirchhoff(const Mat3<T>& F, T mu, T lambda) {
    const Mat3<T> R = rotation_of(F);
    const T J = det(F);
    Mat3<T> tau = T(2) * mu * mul_abt(F - R, F);
    const T p = lambda * (J - T(1)) * J;
    tau(0, 0) += p; tau(1, 1) += p; tau(2, 2) += p;
    return tau;
  }

  // Elastic: the trial state is the new state.
  template <class T>
  KOKKOS_INLINE_FUNCTION static Mat3<T> project(const Mat3<T>& F_trial) { return F_trial; }
};

}  // namespace splatsim::mpm
