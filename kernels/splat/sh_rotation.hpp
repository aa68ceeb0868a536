#pragma once
// Rotating a Gaussian's view-dependent colour (SH coefficients of degrees 1..3) with the material.
//
// The colour of one channel is c(d) = sum_i k_i Y_i(d) (basis of spherical_harmonics.hpp).  A
// Gaussian turned by R must look, seen from R d, as the original did from d:
//     c'(R d) = c(d)   for all unit d,   i.e.   c'(e) = c(R^T e).
// Each band l is closed under rotation, so per band k'_l = D_l(R) k_l with an orthogonal
// (2l+1)x(2l+1) matrix D_l.  DC (f_dc) is untouched.
//
// Method (exact, convention-free): fix 2l+1 unit directions d_k per band and the matrix
// A_l[k][m] = Y_{l,m}(d_k) (invertible for the directions below).  Evaluating c'(e) = c(R^T e) at
// e = d_k gives  A_l k'_l = B_l(R) k_l,  B_l[k][m] = Y_{l,m}(R^T d_k),  so
//     D_l(R) = A_l^{-1} B_l(R).
// A_l^{-1} is computed once on the host in double (src/splat/sh_tables.hpp: make_sh_rotation_tables) and baked into a
// plain struct that kernels take by value.  The directions were chosen by an offline search for
// a well-conditioned A_l: cond_2(A_1) = 1 (the coordinate axes, so D_1 is exactly the signed
// permutation of R), cond_2(A_2) = 1.548, cond_2(A_3) = 1.693; float round-off is thus amplified
// by less than 2.
//
// The identity c'(e) = c(R^T e) holds for every orthogonal R, proper or not (for R = -I,
// D_l = (-1)^l I).  For a non-orthogonal R the result is not a rotation of the colour; pass the
// rotation factor of F (polar decomposition), not F.
//
// Coefficient conventions: D_l acts on coefficient vectors (k' = D k, row index = new
// coefficient); D_l(R1 R2) = D_l(R1) D_l(R2); D_l(R^T) = D_l(R)^T.
#include "kernels/splat/spherical_harmonics.hpp"

namespace splatsim {

// Per band l: the sample directions d_k (row k = (x, y, z)) and A_l^{-1} (row-major,
// inv[m * (2l+1) + k]).  Plain arrays: copyable by value into device kernels (1 KiB).
struct ShRotationTables {
  double dir1[3 * 3], dir2[5 * 3], dir3[7 * 3];
  double inv1[3 * 3], inv2[5 * 5], inv3[7 * 7];

  KOKKOS_INLINE_FUNCTION const double* dirs(int l) const { return l == 1 ? dir1 : (l == 2 ? dir2 : dir3); }
  KOKKOS_INLINE_FUNCTION const double* inv(int l) const { return l == 1 ? inv1 : (l == 2 ? inv2 : inv3); }
  KOKKOS_INLINE_FUNCTION double* dirs(int l) { return l == 1 ? dir1 : (l == 2 ? dir2 : dir3); }
  KOKKOS_INLINE_FUNCTION double* inv(int l) { return l == 1 ? inv1 : (l == 2 ? inv2 : inv3); }
};

namespace detail {
// Sample directions (unit to double precision; re-normalised on use).  Band 1: the axes.
// Bands 2, 3: minimisers of cond_2(A_l) from a random-restart search.
constexpr double kShDirs1[3][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
constexpr double kShDirs2[5][3] = {
    {-0.79870543333736022, 0.402431871579356, 0.44734574938688798},
    {-0.64412860889897894, -0.69484757572616429, 0.31982054609630484},
    {0.16954388701256012, -0.9323632162134482, 0.31930190013338017},
    {0.072542407179970708, -0.8483985084343566, -0.52436396715153311},
    {-0.36703418555726558, -0.16190511762094367, 0.91600908266264647},
};
constexpr double kShDirs3[7][3] = {
    {-0.55336079657282267, -0.57475596569131082, 0.60286599565619881},
    {-0.021439085814788338, 0.077957472096641445, -0.9967261399921884},
    {0.43615737681006317, 0.58641690040874006, 0.68255546409736578},
    {0.83095619061940795, 0.52660989989211193, 0.17942637099072697},
    {-0.61770263038228812, 0.021446879881499781, -0.78611926052104275},
    {-0.40220725196258383, -0.91175837272393923, 0.083222570475207716},
    {-0.070873707602128105, 0.66385706650827747, -0.74449359488027333},
};

// R^T d for a direction stored as doubles.
template <class T>
KOKKOS_INLINE_FUNCTION Vec3<T> rotate_back(const Mat3<T>& R, const double* d) {
  const T x = T(d[0]), y = T(d[1]), z = T(d[2]);
  return vec3(R(0, 0) * x + R(1, 0) * y + R(2, 0) * z,
              R(0, 1) * x + R(1, 1) * y + R(2, 1) * z,
              R(0, 2) * x + R(1, 2) * y + R(2, 2) * z);
}

// Rotate band l of up to 3 channels: band coefficient m of channel c is at c_ptr[c * stride + m].
template <class T>
KOKKOS_INLINE_FUNCTION void rotate_band(const Mat3<T>& R, int l, const ShRotationTables& tab, T* c_ptr,
                                        int nch, int stride) {
  const int n = 2 * l + 1;
  const double* dirs = tab.dirs(l);
  const double* inv = tab.inv(l);
  T b[3][7];  // b[c][k] = c(R^T d_k) for channel c (band l part)
  for (int k = 0; k < n; ++k) {
    T y[7];
    sh_band_basis(l, rotate_back(R, dirs + 3 * k), y);
    for (int c = 0; c < nch; ++c) {
      const T* kc = c_ptr + c * stride;
      T s = T(0);
      for (int m = 0; m < n; ++m) s += y[m] * kc[m];
      b[c][k] = s;
    }
  }
  for (int c = 0; c < nch; ++c) {
    T* kc = c_ptr + c * stride;
    for (int m = 0; m < n; ++m) {
      T s = T(0);
      for (int k = 0; k < n; ++k) s += T(inv[m * n + k]) * b[c][k];
      kc[m] = s;
    }
  }
}
}  // namespace detail

// D_l(R) (row-major, D[i * (2l+1) + j]) for 1 <= l <= 3: new band coefficient i = sum_j D_ij old_j.
template <class T>
KOKKOS_INLINE_FUNCTION void sh_band_rotation_matrix(const Mat3<T>& R, int l, const ShRotationTables& tab, T* D) {
  const int n = 2 * l + 1;
  const double* dirs = tab.dirs(l);
  const double* inv = tab.inv(l);
  T B[7][7];
  for (int k = 0; k < n; ++k) sh_band_basis(l, detail::rotate_back(R, dirs + 3 * k), B[k]);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      T s = T(0);
      for (int k = 0; k < n; ++k) s += T(inv[i * n + k]) * B[k][j];
      D[i * n + j] = s;
    }
}

// Rotate the SH coefficients of `nch` colour channels in place, degrees 1..min(degree, 3):
// coefficient j (0-based, f_rest order within the channel: j = i - 1 for SH index i) of channel c
// is at rest[c * stride + j].  With stride = K = (degree+1)^2 - 1 and nch = 3 this is one
// Gaussian's f_rest row in file order.
template <class T>
KOKKOS_INLINE_FUNCTION void rotate_sh_channels(const Mat3<T>& R, int degree, const ShRotationTables& tab, T* rest,
                                               int nch, int stride) {
  const int lmax = degree > 3 ? 3 : degree;
  for (int c0 = 0; c0 < nch; c0 += 3) {
    const int nc = nch - c0 < 3 ? nch - c0 : 3;
    for (int l = 1; l <= lmax; ++l) detail::rotate_band(R, l, tab, rest + c0 * stride + (l * l - 1), nc, stride);
  }
}

// One colour channel: coeffs_channel holds its K = (degree+1)^2 - 1 f_rest values (SH indices
// 1..K).  After the call sum_i k'_i Y_i(R d) = sum_i k_i Y_i(d).
template <class T>
KOKKOS_INLINE_FUNCTION void rotate_sh(const Mat3<T>& R, int degree, const ShRotationTables& tab, T* coeffs_channel) {
  rotate_sh_channels(R, degree, tab, coeffs_channel, 1, 0);
}

}  // namespace splatsim
