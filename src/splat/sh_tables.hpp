#pragma once
// Host side of SH rotation (kernels/splat/sh_rotation.hpp): the tables kernels take by value,
// and a checked kernel launcher that rotates a whole (N, 3K) f_rest View.
#include <stdexcept>
#include <string>

#include "kernels/splat/sh_rotation.hpp"

namespace splatsim {
namespace detail {
// In-place Gauss-Jordan inverse with partial pivoting (host, n <= 7). Returns false if singular.
inline bool invert_small(int n, double* a, double* inv) {
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) inv[i * n + j] = i == j ? 1.0 : 0.0;
  for (int c = 0; c < n; ++c) {
    int p = c;
    for (int r = c + 1; r < n; ++r)
      if (kmath::fabs(a[r * n + c]) > kmath::fabs(a[p * n + c])) p = r;
    if (!(kmath::fabs(a[p * n + c]) > 1e-12)) return false;
    if (p != c)
      for (int j = 0; j < n; ++j) {
        double t = a[c * n + j]; a[c * n + j] = a[p * n + j]; a[p * n + j] = t;
        t = inv[c * n + j]; inv[c * n + j] = inv[p * n + j]; inv[p * n + j] = t;
      }
    const double s = 1.0 / a[c * n + c];
    for (int j = 0; j < n; ++j) { a[c * n + j] *= s; inv[c * n + j] *= s; }
    for (int r = 0; r < n; ++r) {
      if (r == c) continue;
      const double f = a[r * n + c];
      if (f == 0.0) continue;
      for (int j = 0; j < n; ++j) { a[r * n + j] -= f * a[c * n + j]; inv[r * n + j] -= f * inv[c * n + j]; }
    }
  }
  return true;
}
}  // namespace detail

// Host: the tables for rotate_sh (inverses of A_l computed in double).  Cheap (microseconds);
// sh_rotation_tables() returns a process-wide cached copy.
inline ShRotationTables make_sh_rotation_tables() {
  ShRotationTables t{};
  for (int l = 1; l <= 3; ++l) {
    const int n = 2 * l + 1;
    const double* src = l == 1 ? &detail::kShDirs1[0][0] : (l == 2 ? &detail::kShDirs2[0][0] : &detail::kShDirs3[0][0]);
    double* d = t.dirs(l);
    double A[49];
    for (int k = 0; k < n; ++k) {
      const double x = src[3 * k], y = src[3 * k + 1], z = src[3 * k + 2];
      const double r = kmath::sqrt(x * x + y * y + z * z);
      d[3 * k] = x / r; d[3 * k + 1] = y / r; d[3 * k + 2] = z / r;
      sh_band_basis(l, vec3(d[3 * k], d[3 * k + 1], d[3 * k + 2]), A + k * n);
    }
    if (!detail::invert_small(n, A, t.inv(l)))
      throw std::logic_error("make_sh_rotation_tables: singular sample matrix for band " + std::to_string(l));
  }
  return t;
}

inline const ShRotationTables& sh_rotation_tables() {
  static const ShRotationTables t = make_sh_rotation_tables();
  return t;
}

namespace splat {

// Kernel: rotate every Gaussian's f_rest (N, 3K), file order (channel-major: column c*K + j is
// coefficient j+1 of channel c), in place by R (N, 3, 3).  degree 0: nothing to do.  Computes in
// f_rest's value type.  Throws std::invalid_argument (host) on bad degree or extents.
template <class Exec, class RView, class RestView>
void rotate_sh_coefficients(const Exec& exec, const RView& R, int degree, const RestView& f_rest,
                            const ShRotationTables& tab) {
  static_assert(int(RView::rank) == 3, "rotate_sh_coefficients: R must be a rank-3 view (N, 3, 3)");
  static_assert(int(RestView::rank) == 2, "rotate_sh_coefficients: f_rest must be a rank-2 view (N, 3K)");
  using T = typename RestView::non_const_value_type;
  if (degree < 0 || degree > 3)
    throw std::invalid_argument("rotate_sh_coefficients: SH degree must be 0..3, got " + std::to_string(degree));
  const int K = sh::num_rest(degree);
  if (f_rest.extent(1) != size_t(3 * K))
    throw std::invalid_argument("rotate_sh_coefficients: f_rest has " + std::to_string(f_rest.extent(1)) +
                                " columns, degree " + std::to_string(degree) + " needs " + std::to_string(3 * K));
  if (R.extent(0) != f_rest.extent(0) || R.extent(1) != 3 || R.extent(2) != 3)
    throw std::invalid_argument("rotate_sh_coefficients: R must be (N, 3, 3) with N = f_rest.extent(0)");
  if (degree == 0 || f_rest.extent(0) == 0) return;
  Kokkos::parallel_for(
      "splatsim::splat::rotate_sh_coefficients", Kokkos::RangePolicy<Exec>(exec, 0, f_rest.extent(0)),
      KOKKOS_LAMBDA(const int p) {
        Mat3<T> Rp;
        for (int a = 0; a < 3; ++a)
          for (int b = 0; b < 3; ++b) Rp(a, b) = T(R(p, a, b));
        T buf[45];
        for (int j = 0; j < 3 * K; ++j) buf[j] = f_rest(p, j);
        rotate_sh_channels(Rp, degree, tab, buf, 3, K);
        for (int j = 0; j < 3 * K; ++j) f_rest(p, j) = buf[j];
      });
}

}  // namespace splat
}  // namespace splatsim
