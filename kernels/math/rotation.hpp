#pragma once
// Unit quaternions (w, x, y, z) <-> rotation matrices, as 3DGS stores rot_0..rot_3.
#include "kernels/math/small_matrix.hpp"

namespace splatsim {

template <class T>
struct Quat {
  T w, x, y, z;
};

template <class T>
KOKKOS_INLINE_FUNCTION Quat<T> normalized(const Quat<T>& q) {
  const T n = kmath::sqrt(q.w * q.w + q.x * q.x + q.y * q.y + q.z * q.z);
  if (!(n > T(0))) return Quat<T>{T(1), T(0), T(0), T(0)};
  return Quat<T>{q.w / n, q.x / n, q.y / n, q.z / n};
}

template <class T>
KOKKOS_INLINE_FUNCTION Mat3<T> quat_to_matrix(const Quat<T>& qin) {
  const Quat<T> q = normalized(qin);
  const T w = q.w, x = q.x, y = q.y, z = q.z;
  Mat3<T> R;
  R(0, 0) = 1 - 2 * (y * y + z * z); R(0, 1) = 2 * (x * y - w * z);     R(0, 2) = 2 * (x * z + w * y);
  R(1, 0) = 2 * (x * y + w * z);     R(1, 1) = 1 - 2 * (x * x + z * z); R(1, 2) = 2 * (y * z - w * x);
  R(2, 0) = 2 * (x * z - w * y);     R(2, 1) = 2 * (y * z + w * x);     R(2, 2) = 1 - 2 * (x * x + y * y);
  return R;
}

// Shepperd's method: branch on the largest diagonal term for accuracy; returns w >= 0.
template <class T>
KOKKOS_INLINE_FUNCTION Quat<T> matrix_to_quat(const Mat3<T>& R) {
  const T tr = trace(R);
  Quat<T> q;
  if (tr > R(0, 0) && tr > R(1, 1) && tr > R(2, 2)) {
    const T s = kmath::sqrt(T(1) + tr) * T(2);
    q = {T(0.25) * s, (R(2, 1) - R(1, 2)) / s, (R(0, 2) - R(2, 0)) / s, (R(1, 0) - R(0, 1)) / s};
  } else if (R(0, 0) >= R(1, 1) && R(0, 0) >= R(2, 2)) {
    const T s = kmath::sqrt(T(1) + R(0, 0) - R(1, 1) - R(2, 2)) * T(2);
    q = {(R(2, 1) - R(1, 2)) / s, T(0.25) * s, (R(0, 1) + R(1, 0)) / s, (R(0, 2) + R(2, 0)) / s};
  } else if (R(1, 1) >= R(2, 2)) {
    const T s = kmath::sqrt(T(1) + R(1, 1) - R(0, 0) - R(2, 2)) * T(2);
    q = {(R(0, 2) - R(2, 0)) / s, (R(0, 1) + R(1, 0)) / s, T(0.25) * s, (R(1, 2) + R(2, 1)) / s};
  } else {
    const T s = kmath::sqrt(T(1) + R(2, 2) - R(0, 0) - R(1, 1)) * T(2);
    q = {(R(1, 0) - R(0, 1)) / s, (R(0, 2) + R(2, 0)) / s, (R(1, 2) + R(2, 1)) / s, T(0.25) * s};
  }
  if (q.w < T(0)) q = {-q.w, -q.x, -q.y, -q.z};
  return normalized(q);
}

}  // namespace splatsim
