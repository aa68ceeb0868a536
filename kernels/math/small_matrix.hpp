#pragma once
// Fixed-size 3-vectors and 3x3 matrices for device code (Eigen stays on the host).
#include "backends/kokkos_compat.hpp"

namespace splatsim {

template <class T>
struct Vec3 {
  T v[3];
  KOKKOS_INLINE_FUNCTION T& operator[](int i) { return v[i]; }
  KOKKOS_INLINE_FUNCTION const T& operator[](int i) const { return v[i]; }
};

template <class T>
struct Mat3 {
  T m[3][3];  // row-major: m[row][col]
  KOKKOS_INLINE_FUNCTION T& operator()(int i, int j) { return m[i][j]; }
  KOKKOS_INLINE_FUNCTION const T& operator()(int i, int j) const { return m[i][j]; }
};

template <class T>
KOKKOS_INLINE_FUNCTION Vec3<T> vec3(T a, T b, T c) { return Vec3<T>{{a, b, c}}; }

template <class T>
KOKKOS_INLINE_FUNCTION Mat3<T> zero3() {
  Mat3<T> r;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r(i, j) = T(0);
  return r;
}
template <class T>
KOKKOS_INLINE_FUNCTION Mat3<T> identity3() {
  Mat3<T> r = zero3<T>();
  r(0, 0) = r(1, 1) = r(2, 2) = T(1);
  return r;
}
template <class T>
KOKKOS_INLINE_FUNCTION Mat3<T> diag3(T a, T b, T c) {
  Mat3<T> r = zero3<T>();
  r(0, 0) = a; r(1, 1) = b; r(2, 2) = c;
  return r;
}

template <class T> KOKKOS_INLINE_FUNCTION Vec3<T> operator+(const Vec3<T>& a, const Vec3<T>& b) { return {{a[0] + b[0], a[1] + b[1], a[2] + b[2]}}; }
template <class T> KOKKOS_INLINE_FUNCTION Vec3<T> operator-(const Vec3<T>& a, const Vec3<T>& b) { return {{a[0] - b[0], a[1] - b[1], a[2] - b[2]}}; }
template <class T> KOKKOS_INLINE_FUNCTION Vec3<T> operator*(T s, const Vec3<T>& a) { return {{s * a[0], s * a[1], s * a[2]}}; }
template <class T> KOKKOS_INLINE_FUNCTION T dot(const Vec3<T>& a, const Vec3<T>& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
template <class T> KOKKOS_INLINE_FUNCTION T norm(const Vec3<T>& a) { return kmath::sqrt(dot(a, a)); }
template <class T> KOKKOS_INLINE_FUNCTION Vec3<T> cross(const Vec3<T>& a, const Vec3<T>& b) {
  return {{a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]}};
}

template <class T> KOKKOS_INLINE_FUNCTION Mat3<T> operator+(const Mat3<T>& a, const Mat3<T>& b) {
  Mat3<T> r;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r(i, j) = a(i, j) + b(i, j);
  return r;
}
template <class T> KOKKOS_INLINE_FUNCTION Mat3<T> operator-(const Mat3<T>& a, const Mat3<T>& b) {
  Mat3<T> r;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r(i, j) = a(i, j) - b(i, j);
  return r;
}
template <class T> KOKKOS_INLINE_FUNCTION Mat3<T> operator*(T s, const Mat3<T>& a) {
  Mat3<T> r;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r(i, j) = s * a(i, j);
  return r;
}
template <class T> KOKKOS_INLINE_FUNCTION Mat3<T> operator*(const Mat3<T>& a, const Mat3<T>& b) {
  Mat3<T> r;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r(i, j) = a(i, 0) * b(0, j) + a(i, 1) * b(1, j) + a(i, 2) * b(2, j);
  return r;
}
template <class T> KOKKOS_INLINE_FUNCTION Vec3<T> operator*(const Mat3<T>& a, const Vec3<T>& x) {
  return {{a(0, 0) * x[0] + a(0, 1) * x[1] + a(0, 2) * x[2],
           a(1, 0) * x[0] + a(1, 1) * x[1] + a(1, 2) * x[2],
           a(2, 0) * x[0] + a(2, 1) * x[1] + a(2, 2) * x[2]}};
}
template <class T> KOKKOS_INLINE_FUNCTION Mat3<T> transpose(const Mat3<T>& a) {
  Mat3<T> r;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r(i, j) = a(j, i);
  return r;
}
// a * b^T
template <class T> KOKKOS_INLINE_FUNCTION Mat3<T> mul_abt(const Mat3<T>& a, const Mat3<T>& b) {
  Mat3<T> r;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r(i, j) = a(i, 0) * b(j, 0) + a(i, 1) * b(j, 1) + a(i, 2) * b(j, 2);
  return r;
}
template <class T> KOKKOS_INLINE_FUNCTION Mat3<T> outer(const Vec3<T>& a, const Vec3<T>& b) {
  Mat3<T> r;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r(i, j) = a[i] * b[j];
  return r;
}
template <class T> KOKKOS_INLINE_FUNCTION T det(const Mat3<T>& a) {
  return a(0, 0) * (a(1, 1) * a(2, 2) - a(1, 2) * a(2, 1)) - a(0, 1) * (a(1, 0) * a(2, 2) - a(1, 2) * a(2, 0)) +
         a(0, 2) * (a(1, 0) * a(2, 1) - a(1, 1) * a(2, 0));
}
// Cofactor matrix: det(A) A^{-T}, defined (and smooth) even where A is singular.
template <class T> KOKKOS_INLINE_FUNCTION Mat3<T> cofactor(const Mat3<T>& a) {
  Mat3<T> c;
  c(0, 0) = a(1, 1) * a(2, 2) - a(1, 2) * a(2, 1);
  c(0, 1) = a(1, 2) * a(2, 0) - a(1, 0) * a(2, 2);
  c(0, 2) = a(1, 0) * a(2, 1) - a(1, 1) * a(2, 0);
  c(1, 0) = a(0, 2) * a(2, 1) - a(0, 1) * a(2, 2);
  c(1, 1) = a(0, 0) * a(2, 2) - a(0, 2) * a(2, 0);
  c(1, 2) = a(0, 1) * a(2, 0) - a(0, 0) * a(2, 1);
  c(2, 0) = a(0, 1) * a(1, 2) - a(0, 2) * a(1, 1);
  c(2, 1) = a(0, 2) * a(1, 0) - a(0, 0) * a(1, 2);
  c(2, 2) = a(0, 0) * a(1, 1) - a(0, 1) * a(1, 0);
  return c;
}
template <class T> KOKKOS_INLINE_FUNCTION T trace(const Mat3<T>& a) { return a(0, 0) + a(1, 1) + a(2, 2); }
template <class T> KOKKOS_INLINE_FUNCTION T ddot(const Mat3<T>& a, const Mat3<T>& b) {
  T s = 0;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) s += a(i, j) * b(i, j);
  return s;
}
template <class T> KOKKOS_INLINE_FUNCTION T frobenius(const Mat3<T>& a) { return kmath::sqrt(ddot(a, a)); }

}  // namespace splatsim
