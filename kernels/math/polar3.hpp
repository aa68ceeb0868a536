#pragma once
// Rotation of the polar decomposition F = R S (R proper, S symmetric) by Higham's scaled
// Newton iteration X <- (zeta X + X^-T / zeta) / 2, zeta = sqrt(|X^-1| / |X|) (Frobenius).
// About 4 cheap iterations (one division each) for the small strains of a substep, against
// ~4 Jacobi sweeps of 15 square roots and divisions for the SVD. Only for det F > 0, where
// the orthogonal polar factor is the rotation; inverted or degenerate F take the SVD path.
#include "kernels/math/svd3.hpp"

namespace splatsim {

template <class T>
KOKKOS_INLINE_FUNCTION Mat3<T> rotation_of(const Mat3<T>& F) {
  const T eps = kmath::Eps<T>::value;
  const T detF = det(F);
  const T fn = frobenius(F);
  if (detF > T(1e-3) * fn * fn * fn) {  // well-conditioned and not inverted
    Mat3<T> X = F;
    // Converged to sqrt(eps) means the next (quadratic) step reaches round-off.
    const T switch_tol = kmath::sqrt(eps);
    // Near a rotation (|F|^2 within 10 % of 3, as in most MPM substeps) scaling changes nothing
    // the quadratic convergence would not: skip its two square roots per iteration.
    const bool scale = !(kmath::fabs(fn * fn - T(3)) < T(0.3));
    for (int it = 0; it < 20; ++it) {
      const Mat3<T> cof = cofactor(X);  // det(X) X^-T
      const T d = X(0, 0) * cof(0, 0) + X(0, 1) * cof(0, 1) + X(0, 2) * cof(0, 2);
      if (!(d > T(0))) break;
      const T inv_d = T(1) / d;
      // Scaling only pays while far from orthogonal; near it zeta -> 1 anyway.
      T zeta = T(1);
      if (scale && it < 2) zeta = kmath::sqrt(kmath::sqrt(ddot(cof, cof) * inv_d * inv_d / ddot(X, X)));
      const T a = T(0.5) * zeta, b = T(0.5) * inv_d / zeta;
      T delta = 0;
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) {
          const T next = a * X(i, j) + b * cof(i, j);
          delta += (next - X(i, j)) * (next - X(i, j));
          X(i, j) = next;
        }
      if (delta <= switch_tol * switch_tol * T(3)) {
        if (delta <= T(16) * eps * eps) return X;
        // one more unscaled step lands on round-off
        const Mat3<T> c2 = cofactor(X);
        const T d2 = X(0, 0) * c2(0, 0) + X(0, 1) * c2(0, 1) + X(0, 2) * c2(0, 2);
        return T(0.5) * (X + (T(1) / d2) * c2);
      }
    }
  }
  return polar_rotation(svd3(F));
}

}  // namespace splatsim
