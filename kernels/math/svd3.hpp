#pragma once
// Robust 3x3 SVD, F = U diag(s) V^T with U, V proper rotations (det = +1).
// One-sided (Hestenes) Jacobi: rotate the columns of B = F V until orthogonal. It keeps
// relative accuracy for tiny singular values (no F^T F squaring), reconstructs F to
// round-off even when F is singular, and puts the sign of det F on s[2] (s[0] >= s[1] >= |s[2]|),
// which is the convention inversion-safe hyperelasticity needs.
#include "kernels/math/small_matrix.hpp"

namespace splatsim {

template <class T>
struct Svd3 {
  Mat3<T> U;
  Vec3<T> s;
  Mat3<T> V;
};

namespace detail {
template <class T>
KOKKOS_INLINE_FUNCTION void swap_cols(Mat3<T>& A, int i, int j) {
  for (int r = 0; r < 3; ++r) {
    T t = A(r, i); A(r, i) = A(r, j); A(r, j) = t;
  }
}
template <class T>
KOKKOS_INLINE_FUNCTION Vec3<T> col(const Mat3<T>& A, int j) { return vec3(A(0, j), A(1, j), A(2, j)); }
template <class T>
KOKKOS_INLINE_FUNCTION void set_col(Mat3<T>& A, int j, const Vec3<T>& c) {
  A(0, j) = c[0]; A(1, j) = c[1]; A(2, j) = c[2];
}
// A unit vector orthogonal to unit a.
template <class T>
KOKKOS_INLINE_FUNCTION Vec3<T> any_orthogonal(const Vec3<T>& a) {
  Vec3<T> e = kmath::fabs(a[0]) < T(0.57) ? vec3(T(1), T(0), T(0)) : vec3(T(0), T(1), T(0));
  Vec3<T> c = cross(a, e);
  return (T(1) / norm(c)) * c;
}
}  // namespace detail

namespace detail {
// One Jacobi rotation of columns I, J of B (and V) making them orthogonal. Compile-time
// indices keep B and V in registers. Returns false when the pair is already orthogonal.
template <int I, int J, class T>
KOKKOS_INLINE_FUNCTION bool jacobi_rotate(Mat3<T>& B, Mat3<T>& V) {
  const T alpha = B(0, I) * B(0, I) + B(1, I) * B(1, I) + B(2, I) * B(2, I);
  const T beta = B(0, J) * B(0, J) + B(1, J) * B(1, J) + B(2, J) * B(2, J);
  const T gamma = B(0, I) * B(0, J) + B(1, I) * B(1, J) + B(2, I) * B(2, J);
  const T eps = kmath::Eps<T>::value;
  if (gamma * gamma <= eps * eps * alpha * beta) return false;
  const T zeta = (beta - alpha) / (T(2) * gamma);
  const T t = (zeta >= T(0) ? T(1) : T(-1)) / (kmath::fabs(zeta) + kmath::sqrt(T(1) + zeta * zeta));
  const T c = T(1) / kmath::sqrt(T(1) + t * t);
  const T s = c * t;
  for (int r = 0; r < 3; ++r) {
    const T bi = B(r, I), bj = B(r, J);
    B(r, I) = c * bi - s * bj;
    B(r, J) = s * bi + c * bj;
    const T vi = V(r, I), vj = V(r, J);
    V(r, I) = c * vi - s * vj;
    V(r, J) = s * vi + c * vj;
  }
  return true;
}
}  // namespace detail

template <class T>
KOKKOS_INLINE_FUNCTION Svd3<T> svd3(const Mat3<T>& F) {
  using detail::col;
  Mat3<T> B = F;
  Mat3<T> V = identity3<T>();
  for (int sweep = 0; sweep < 12; ++sweep) {
    const bool r01 = detail::jacobi_rotate<0, 1>(B, V);
    const bool r02 = detail::jacobi_rotate<0, 2>(B, V);
    const bool r12 = detail::jacobi_rotate<1, 2>(B, V);
    if (!(r01 || r02 || r12)) break;
  }
  // Sort columns by norm, descending (B and V together keep F = B V^T).
  T n[3] = {dot(col(B, 0), col(B, 0)), dot(col(B, 1), col(B, 1)), dot(col(B, 2), col(B, 2))};
  for (int a = 0; a < 2; ++a)
    for (int b = 0; b < 2 - a; ++b)
      if (n[b] < n[b + 1]) {
        T t = n[b]; n[b] = n[b + 1]; n[b + 1] = t;
        detail::swap_cols(B, b, b + 1);
        detail::swap_cols(V, b, b + 1);
      }
  if (det(V) < T(0)) {  // make V a rotation; flipping a column of V flips that column of B
    for (int r = 0; r < 3; ++r) { V(r, 2) = -V(r, 2); B(r, 2) = -B(r, 2); }
  }
  Svd3<T> out;
  out.V = V;
  const T s0 = kmath::sqrt(n[0]);
  const T tiny = T(64) * kmath::Eps<T>::value * (s0 > T(0) ? s0 : T(1));
  Vec3<T> u0 = s0 > tiny ? (T(1) / s0) * col(B, 0) : vec3(T(1), T(0), T(0));
  const T s1n = kmath::sqrt(n[1]);
  Vec3<T> u1 = s1n > tiny ? (T(1) / s1n) * col(B, 1) : detail::any_orthogonal(u0);
  // Re-orthogonalise u1 against u0 (columns are orthogonal to convergence tolerance).
  u1 = u1 - dot(u0, u1) * u0;
  u1 = (T(1) / norm(u1)) * u1;
  const Vec3<T> u2 = cross(u0, u1);
  detail::set_col(out.U, 0, u0);
  detail::set_col(out.U, 1, u1);
  detail::set_col(out.U, 2, u2);
  out.s = vec3(s0 > tiny ? s0 : T(0), s1n > tiny ? s1n : T(0), dot(u2, col(B, 2)));
  return out;
}

// Rotation of the polar decomposition F = R S (R = U V^T, a proper rotation).
template <class T>
KOKKOS_INLINE_FUNCTION Mat3<T> polar_rotation(const Svd3<T>& d) { return mul_abt(d.U, d.V); }

}  // namespace splatsim
