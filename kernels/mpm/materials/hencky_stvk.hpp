#pragma once
// St. Venant-Kirchhoff elasticity in Hencky strain, shared by the plastic materials that return
// on the SVD of F_E = U diag(s) V^T (von_mises, sand): with eps = log s,
//   Psi = mu |eps|^2 + lambda/2 (tr eps)^2,   tau = U diag(2 mu eps + lambda tr eps) U^T,
// and the 6-slot packing of a symmetric tau into a particle's plastic state (the stress the
// return computes anyway, cached for P2G so a particle-step takes one SVD, not two).
#include "kernels/math/small_matrix.hpp"

namespace splatsim::mpm::hencky_stvk {

template <class T>
KOKKOS_INLINE_FUNCTION T energy(T mu, T lambda, T e0, T e1, T e2) {
  const T tr = e0 + e1 + e2;
  return mu * (e0 * e0 + e1 * e1 + e2 * e2) + T(0.5) * lambda * tr * tr;
}

template <class T>
KOKKOS_INLINE_FUNCTION Mat3<T> kirchhoff(T mu, T lambda, const Mat3<T>& U, T e0, T e1, T e2) {
  const T lt = lambda * (e0 + e1 + e2);
  const T t[3] = {T(2) * mu * e0 + lt, T(2) * mu * e1 + lt, T(2) * mu * e2 + lt};
  Mat3<T> tau;
  for (int a = 0; a < 3; ++a)
    for (int b = a; b < 3; ++b) {
      tau(a, b) = U(a, 0) * t[0] * U(b, 0) + U(a, 1) * t[1] * U(b, 1) + U(a, 2) * t[2] * U(b, 2);
      tau(b, a) = tau(a, b);
    }
  return tau;
}

// The same tau from the tensor L = log(F F^T) = 2 U diag(eps) U^T: mu L + lambda/2 tr(L) I.
template <class T>
KOKKOS_INLINE_FUNCTION Mat3<T> kirchhoff_from_log(T mu, T lambda, const Mat3<T>& L) {
  Mat3<T> tau = mu * L;
  const T lt = T(0.5) * lambda * trace(L);
  tau(0, 0) += lt; tau(1, 1) += lt; tau(2, 2) += lt;
  return tau;
}

// s[0..5] = xx yy zz xy xz yz.
template <class T>
KOKKOS_INLINE_FUNCTION void store_symmetric(const Mat3<T>& tau, T* s) {
  s[0] = tau(0, 0); s[1] = tau(1, 1); s[2] = tau(2, 2);
  s[3] = tau(0, 1); s[4] = tau(0, 2); s[5] = tau(1, 2);
}
template <class T>
KOKKOS_INLINE_FUNCTION Mat3<T> load_symmetric(const T* s) {
  Mat3<T> tau;
  tau(0, 0) = s[0]; tau(1, 1) = s[1]; tau(2, 2) = s[2];
  tau(0, 1) = tau(1, 0) = s[3];
  tau(0, 2) = tau(2, 0) = s[4];
  tau(1, 2) = tau(2, 1) = s[5];
  return tau;
}

}  // namespace splatsim::mpm::hencky_stvk
