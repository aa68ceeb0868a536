#pragma once
// Real spherical-harmonic basis of 3DGS view-dependent colour, degrees 0..3.
//
// Exactly the basis, ordering and signs of the reference 3DGS code (INRIA gaussian-splatting,
// utils/sh_utils.py eval_sh), so that coefficients read from a 3DGS file mean the same thing:
//   index 0        : C0
//   indices 1..3   : -C1 y, C1 z, -C1 x
//   indices 4..8   : C2[0] xy, C2[1] yz, C2[2] (2zz - xx - yy), C2[3] xz, C2[4] (xx - yy)
//   indices 9..15  : C3[0] y (3xx - yy), C3[1] xyz, C3[2] y (4zz - xx - yy),
//                    C3[3] z (2zz - 3xx - 3yy), C3[4] x (4zz - xx - yy), C3[5] z (xx - yy),
//                    C3[6] x (xx - 3yy)
// These are orthonormal on the unit sphere (the usual real SH up to the signs of some terms),
// so every band l (indices l^2 .. l^2 + 2l) is rotated by an orthogonal matrix.
//
// The direction is used as given (eval_sh does the same): pass a unit vector.
//
// Coefficient layout: sh_eval takes the (degree+1)^2 coefficients of one colour channel in SH
// index order (coeffs[0] = DC).  In a 3DGS file the DC term is f_dc_c and coefficient j >= 1 of
// channel c is f_rest_{c*K + j-1}, K = (degree+1)^2 - 1 (see src/io/gaussian_cloud.hpp);
// sh_eval_split reads that layout directly.  Neither adds the 0.5 offset of 3DGS colours.
#include "kernels/math/small_matrix.hpp"

namespace splatsim {

namespace sh {
constexpr double C0 = 0.28209479177387814;
constexpr double C1 = 0.4886025119029199;
constexpr double C2_0 = 1.0925484305920792;
constexpr double C2_1 = -1.0925484305920792;
constexpr double C2_2 = 0.31539156525252005;
constexpr double C2_3 = -1.0925484305920792;
constexpr double C2_4 = 0.5462742152960396;
constexpr double C3_0 = -0.5900435899266435;
constexpr double C3_1 = 2.890611442640554;
constexpr double C3_2 = -0.4570457994644658;
constexpr double C3_3 = 0.3731763325901154;
constexpr double C3_4 = -0.4570457994644658;
constexpr double C3_5 = 1.445305721320277;
constexpr double C3_6 = -0.5900435899266435;

// Number of coefficients per colour channel including DC: (degree+1)^2.
KOKKOS_INLINE_FUNCTION constexpr int num_coeffs(int degree) { return (degree + 1) * (degree + 1); }
// Number of f_rest coefficients per colour channel: (degree+1)^2 - 1.
KOKKOS_INLINE_FUNCTION constexpr int num_rest(int degree) { return (degree + 1) * (degree + 1) - 1; }
}  // namespace sh

// The 2l+1 basis functions of band l (1 <= l <= 3) at dir: out[m] = Y_{l, m}(dir), m in SH
// index order within the band (global index l^2 + m).  Other l: nothing written.
template <class T>
KOKKOS_INLINE_FUNCTION void sh_band_basis(int l, const Vec3<T>& dir, T* out) {
  const T x = dir[0], y = dir[1], z = dir[2];
  if (l == 1) {
    out[0] = T(-sh::C1) * y;
    out[1] = T(sh::C1) * z;
    out[2] = T(-sh::C1) * x;
    return;
  }
  const T xx = x * x, yy = y * y, zz = z * z;
  if (l == 2) {
    out[0] = T(sh::C2_0) * (x * y);
    out[1] = T(sh::C2_1) * (y * z);
    out[2] = T(sh::C2_2) * (T(2) * zz - xx - yy);
    out[3] = T(sh::C2_3) * (x * z);
    out[4] = T(sh::C2_4) * (xx - yy);
    return;
  }
  if (l == 3) {
    out[0] = T(sh::C3_0) * y * (T(3) * xx - yy);
    out[1] = T(sh::C3_1) * (x * y) * z;
    out[2] = T(sh::C3_2) * y * (T(4) * zz - xx - yy);
    out[3] = T(sh::C3_3) * z * (T(2) * zz - T(3) * xx - T(3) * yy);
    out[4] = T(sh::C3_4) * x * (T(4) * zz - xx - yy);
    out[5] = T(sh::C3_5) * z * (xx - yy);
    out[6] = T(sh::C3_6) * x * (xx - T(3) * yy);
  }
}

// All (degree+1)^2 basis values at dir (degree clamped to 0..3): out[i] = Y_i(dir).
template <class T>
KOKKOS_INLINE_FUNCTION void sh_basis(int degree, const Vec3<T>& dir, T out[16]) {
  out[0] = T(sh::C0);
  if (degree >= 1) sh_band_basis(1, dir, out + 1);
  if (degree >= 2) sh_band_basis(2, dir, out + 4);
  if (degree >= 3) sh_band_basis(3, dir, out + 9);
}

// sum_i coeffs[i] Y_i(dir), i < (degree+1)^2 (one colour channel, DC included).
template <class T>
KOKKOS_INLINE_FUNCTION T sh_eval(int degree, const T* coeffs, const Vec3<T>& dir) {
  T b[16];
  sh_basis(degree, dir, b);
  const int n = degree < 0 ? 0 : sh::num_coeffs(degree > 3 ? 3 : degree);
  T s = T(0);
  for (int i = 0; i < n; ++i) s += coeffs[i] * b[i];
  return s;
}

// Same as sh_eval with the file layout: dc = f_dc_c, rest[j] = coefficient j+1 of the channel
// (rest points at f_rest_{c*K}; K = (degree+1)^2 - 1 values).
template <class T>
KOKKOS_INLINE_FUNCTION T sh_eval_split(int degree, T dc, const T* rest, const Vec3<T>& dir) {
  T b[16];
  sh_basis(degree, dir, b);
  const int k = degree < 0 ? 0 : sh::num_rest(degree > 3 ? 3 : degree);
  T s = dc * b[0];
  for (int j = 0; j < k; ++j) s += rest[j] * b[j + 1];
  return s;
}

}  // namespace splatsim
