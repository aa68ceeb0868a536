#pragma once
// Logarithm of a symmetric positive definite 3x3 matrix near the identity, without an
// eigendecomposition: log b = 2 atanh Z = 2 (Z + Z^3/3 + Z^5/5 + ...), Z = (b - I)(b + I)^-1
// (Z is a function of b, so symmetric, with eigenvalues (l - 1)/(l + 1) of b's l). The series
// is cut where the next term is below round-off relative to |Z|; beyond |Z|_F = max_z it returns
// false and the caller takes the SVD. Elastoplastic materials use it for the Hencky strain
// log(F F^T) / 2 of a trial F that stays inside the yield surface, the common case at rest.
#include "kernels/math/small_matrix.hpp"

namespace splatsim {

template <class T>
KOKKOS_INLINE_FUNCTION bool log_spd_near_identity(const Mat3<T>& b, Mat3<T>& L, T max_z = T(0.1)) {
  Mat3<T> bp = b, bm = b;
  for (int a = 0; a < 3; ++a) {
    bp(a, a) += T(1);
    bm(a, a) -= T(1);
  }
  const T d = det(bp);
  if (!(d > T(0))) return false;
  const Mat3<T> inv = (T(1) / d) * transpose(cofactor(bp));
  Mat3<T> Z = bm * inv;
  for (int a = 0; a < 3; ++a)
    for (int c = a + 1; c < 3; ++c) Z(a, c) = Z(c, a) = T(0.5) * (Z(a, c) + Z(c, a));
  const T z2 = ddot(Z, Z);  // |Z|_F^2 bounds the spectral norm squared
  if (!(z2 <= max_z * max_z)) return false;
  // Odd terms up to Z^(2n+1) with |Z|^(2n) <= eps: the rest is below round-off.
  int n = 0;
  for (T p = T(1); p > kmath::Eps<T>::value && n < 40; p *= z2) ++n;
  const Mat3<T> Z2 = Z * Z;
  Mat3<T> S = (T(1) / T(2 * n + 1)) * identity3<T>();
  for (int k = n - 1; k >= 0; --k) {  // Horner in Z^2: S = 1/(2k+1) + Z^2 S
    S = Z2 * S;
    const T c = T(1) / T(2 * k + 1);
    S(0, 0) += c; S(1, 1) += c; S(2, 2) += c;
  }
  L = T(2) * (Z * S);
  for (int a = 0; a < 3; ++a)
    for (int c = a + 1; c < 3; ++c) L(a, c) = L(c, a) = T(0.5) * (L(a, c) + L(c, a));
  return true;
}

}  // namespace splatsim
