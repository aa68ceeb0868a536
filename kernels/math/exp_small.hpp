#pragma once
// Exponential of a small symmetric 3x3 matrix by its Taylor series (Horner), cut where the
// next term is below round-off; beyond |A|_F = max_norm it returns false and the caller takes
// another route. With log_spd.hpp it lets an elastoplastic return in Hencky strain move a
// trial F along its own principal axes, F_new = exp(eps_new - eps) F, without an SVD.
#include "kernels/math/small_matrix.hpp"

namespace splatsim {

template <class T>
KOKKOS_INLINE_FUNCTION bool exp_small_symmetric(const Mat3<T>& A, Mat3<T>& E, T max_norm = T(0.5)) {
  const T a = kmath::sqrt(ddot(A, A));
  if (!(a <= max_norm)) return false;
  // Terms up to A^n / n! with a^n / n! <= eps (a <= 0.5: at most 18).
  int n = 0;
  for (T t = T(1); t > kmath::Eps<T>::value && n < 40;) t *= a / T(++n);
  E = identity3<T>();
  for (int k = n; k >= 1; --k) {  // Horner: E = I + A E / k
    E = (T(1) / T(k)) * (A * E);
    E(0, 0) += T(1); E(1, 1) += T(1); E(2, 2) += T(1);
  }
  for (int r = 0; r < 3; ++r)
    for (int c = r + 1; c < 3; ++c) E(r, c) = E(c, r) = T(0.5) * (E(r, c) + E(c, r));
  return true;
}

}  // namespace splatsim
