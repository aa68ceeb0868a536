#pragma once
// Gaussian shape <-> covariance, and the deformation of a Gaussian by a deformation gradient.
//
// A 3DGS Gaussian has linear standard deviations sigma (exp of the stored log scale) along the
// columns of R = quat_to_matrix(q):  Sigma = R S S^T R^T, S = diag(sigma).
// Under a locally affine map x -> F x it becomes Sigma' = F Sigma F^T.  deform_gaussian never
// forms Sigma' (which squares the condition number); it takes the SVD of the "square root"
// M = F R S = U diag(s) V^T, so Sigma' = M M^T = U diag(s^2) U^T: sigma' = |s|, rot' from U.
//
// Axis bookkeeping: the SVD sorts the singular values, so U's columns come in an arbitrary
// order relative to the rest axes.  The signed permutation Q nearest to V^T maps them back
// (rot' = U Q, sigma'_k = |s_perm(k)|): Sigma' is unchanged by this (Q is a signed
// permutation), and rest axis k stays axis k.  So F = I returns the rest shape, a pure rotation
// F = R returns (sigma0, R q0), and the shape varies continuously with F where no two
// singular values cross.
#include "kernels/math/rotation.hpp"
#include "kernels/math/small_matrix.hpp"
#include "kernels/math/svd3.hpp"

namespace splatsim {

template <class T>
struct GaussianShape {
  Vec3<T> sigma;  // linear standard deviations (> 0)
  Quat<T> rot;    // unit quaternion (w, x, y, z), w >= 0
};

// Deformed standard deviations are kept at least kSigmaFloorRel times the largest one, so that
// log(sigma) stays finite when F is (near) singular.
template <class T> struct SigmaFloor;
template <> struct SigmaFloor<double> {
  static constexpr double rel = 1e-12;
  static constexpr double abs = 1e-200;  // when every singular value is exactly 0
};
template <> struct SigmaFloor<float> {
  static constexpr float rel = 1e-12f;
  static constexpr float abs = 1e-30f;
};

// Sigma = R S S^T R^T (exactly symmetric), sigma = linear standard deviations.
template <class T>
KOKKOS_INLINE_FUNCTION Mat3<T> covariance_from_scale_rot(const Vec3<T>& sigma, const Quat<T>& q) {
  const Mat3<T> R = quat_to_matrix(q);
  Mat3<T> M;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) M(i, j) = R(i, j) * sigma[j];
  return mul_abt(M, M);
}

template <class T>
KOKKOS_INLINE_FUNCTION Mat3<T> covariance(const GaussianShape<T>& g) {
  return covariance_from_scale_rot(g.sigma, g.rot);
}

namespace detail {
// Signed permutation Q (det +1) nearest to V^T: rest axis k -> singular direction perm[k]
// with sign sgn[k], so that column k of U Q is sgn[k] * U(:, perm[k]).  Greedy on |V(k, j)|.
template <class T>
KOKKOS_INLINE_FUNCTION void nearest_signed_permutation(const Mat3<T>& V, int perm[3], T sgn[3]) {
  bool row_used[3] = {false, false, false};
  bool col_used[3] = {false, false, false};
  T weight[3] = {T(0), T(0), T(0)};
  for (int step = 0; step < 3; ++step) {
    int bk = -1, bj = -1;
    T best = T(-1);
    for (int k = 0; k < 3; ++k) {
      if (row_used[k]) continue;
      for (int j = 0; j < 3; ++j) {
        if (col_used[j]) continue;
        const T a = kmath::fabs(V(k, j));
        if (bk < 0 || a > best) { best = a; bk = k; bj = j; }  // bk < 0: also when V has NaN
      }
    }
    row_used[bk] = true;
    col_used[bj] = true;
    perm[bk] = bj;
    sgn[bk] = V(bk, bj) < T(0) ? T(-1) : T(1);
    weight[bk] = best;
  }
  // det Q = sign(permutation) * prod(sgn); make it +1 by flipping the weakest assignment
  // (flipping an axis direction does not change the covariance).
  const bool odd = (perm[0] == 0 && perm[1] == 2) || (perm[0] == 2 && perm[1] == 1) ||
                   (perm[0] == 1 && perm[1] == 0);  // the three transpositions
  const T d = (odd ? T(-1) : T(1)) * sgn[0] * sgn[1] * sgn[2];
  if (d < T(0)) {
    int w = 0;
    for (int k = 1; k < 3; ++k)
      if (weight[k] < weight[w]) w = k;
    sgn[w] = -sgn[w];
  }
}

// Shape from an SVD whose left factor is the eigenbasis; s_abs[j] >= 0 are the deformed
// standard deviations along U(:, j).
template <class T>
KOKKOS_INLINE_FUNCTION GaussianShape<T> shape_from_svd(const Mat3<T>& U, const Vec3<T>& s_abs,
                                                       const Mat3<T>& V, T scale_hint) {
  int perm[3];
  T sgn[3];
  nearest_signed_permutation(V, perm, sgn);
  Mat3<T> Rn;
  for (int k = 0; k < 3; ++k)
    for (int r = 0; r < 3; ++r) Rn(r, k) = sgn[k] * U(r, perm[k]);
  const T smax = kmath::max(s_abs[0], kmath::max(s_abs[1], s_abs[2]));
  T floor = SigmaFloor<T>::rel * (smax > T(0) ? smax : scale_hint);
  if (!(floor > SigmaFloor<T>::abs)) floor = SigmaFloor<T>::abs;
  GaussianShape<T> g;
  for (int k = 0; k < 3; ++k) g.sigma[k] = kmath::max(s_abs[perm[k]], floor);
  g.rot = matrix_to_quat(Rn);
  return g;
}
}  // namespace detail

// Sigma' = F Sigma_rest F^T as (sigma', rot'), computed from the SVD of F R0 S0 (never forming
// Sigma').  rest_sigma: linear standard deviations; rest_rot need not be normalised.
template <class T>
KOKKOS_INLINE_FUNCTION GaussianShape<T> deform_gaussian(const Mat3<T>& F, const Vec3<T>& rest_sigma,
                                                        const Quat<T>& rest_rot) {
  const Mat3<T> R0 = quat_to_matrix(rest_rot);
  Mat3<T> M = F * R0;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) M(i, j) *= rest_sigma[j];
  const Svd3<T> d = svd3(M);
  const Vec3<T> s_abs = vec3(kmath::fabs(d.s[0]), kmath::fabs(d.s[1]), kmath::fabs(d.s[2]));
  const T hint = kmath::max(kmath::fabs(rest_sigma[0]), kmath::max(kmath::fabs(rest_sigma[1]), kmath::fabs(rest_sigma[2])));
  return detail::shape_from_svd(d.U, s_abs, d.V, hint);
}

// Shape of a symmetric positive semi-definite covariance (sigma = sqrt of its eigenvalues).
// Tiny negative eigenvalues from round-off are treated as 0 (then floored like deform_gaussian).
template <class T>
KOKKOS_INLINE_FUNCTION GaussianShape<T> gaussian_from_covariance(const Mat3<T>& Sigma) {
  const Svd3<T> d = svd3(Sigma);
  // svd3 puts the sign of det on s[2]: a negative s[2] is a (round-off) negative eigenvalue.
  const Vec3<T> s_abs = vec3(kmath::sqrt(kmath::max(d.s[0], T(0))), kmath::sqrt(kmath::max(d.s[1], T(0))),
                             kmath::sqrt(kmath::max(d.s[2], T(0))));
  // No rest frame to align to: keep the SVD's (descending) order, Q = I.
  const T smax = s_abs[0];
  T floor = SigmaFloor<T>::rel * smax;
  if (!(floor > SigmaFloor<T>::abs)) floor = SigmaFloor<T>::abs;
  GaussianShape<T> g;
  for (int k = 0; k < 3; ++k) g.sigma[k] = kmath::max(s_abs[k], floor);
  g.rot = matrix_to_quat(d.U);
  return g;
}

}  // namespace splatsim
