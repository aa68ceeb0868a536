#pragma once
// Stable Neo-Hookean tetrahedra as two XPBD constraints (Macklin & Mueller 2021), with
// F = [x1 - x0, x2 - x0, x3 - x0] Dm^-1 (Dm the rest edge matrix):
//   deviatoric  C_D = |F|_F = sqrt(tr(F^T F)),   alpha_D = 1 / (mu V0),
//   hydrostatic C_H = det F - gamma,               alpha_H = 1 / (lambda V0),  gamma = 1 + mu / lambda,
// so that the rest state (F = I) is at equilibrium: their energies mu/2 |F|^2 + lambda/2 (J - gamma)^2
// differ from the stable Neo-Hookean energy by a constant. dC/dx_i (i = 1..3) is column i of
// (dC/dF) Dm^-T; x0 takes minus their sum. dC_D/dF = F / |F|_F; dC_H/dF = cof F = [f2 x f3, f3 x f1, f1 x f2].
// params: Dm^-1 row-major (9) and gamma. Compliances: alpha_D, alpha_H (two rows, two lambdas).
#include "kernels/xpbd/state.hpp"

namespace splatsim::xpbd {

namespace detail {
// F (columns f[0..2]) from the positions and Dm^-1 (row-major in params).
template <class T>
KOKKOS_INLINE_FUNCTION void deformation(const Vec3<T>* p, const T* dm_inv, Vec3<T>* f) {
  const Vec3<T> e[3] = {p[1] - p[0], p[2] - p[0], p[3] - p[0]};
  for (int j = 0; j < 3; ++j)  // f_j = sum_k e_k Dm^-1(k, j)
    f[j] = dm_inv[0 * 3 + j] * e[0] + dm_inv[1 * 3 + j] * e[1] + dm_inv[2 * 3 + j] * e[2];
}
// Gradients of C with respect to x0..x3 from dC/dF (columns d[0..2]).
template <class T>
KOKKOS_INLINE_FUNCTION void positions_gradient(const Vec3<T>* d, const T* dm_inv, Vec3<T>* g) {
  for (int i = 0; i < 3; ++i)  // column i of (dC/dF) Dm^-T: sum_j d_j Dm^-1(i, j)
    g[i + 1] = dm_inv[i * 3 + 0] * d[0] + dm_inv[i * 3 + 1] * d[1] + dm_inv[i * 3 + 2] * d[2];
  g[0] = T(-1) * (g[1] + g[2] + g[3]);
}
}  // namespace detail

// The two rows are projected together (a 2 x 2 solve for both lambdas, as Macklin & Mueller do):
// projected one after the other they do not cancel at F = I and the rest state drifts.
struct NeoHookean {
  static constexpr const char* name = "neo_hookean";
  static constexpr int arity = 4;
  static constexpr int num_params = 10;  // Dm^-1 row-major, gamma
  static constexpr int rows = 2;         // deviatoric, hydrostatic
  static constexpr bool strain_guard = false;

  // value[0] = C_D, value[1] = C_H and their gradients g[row][particle].
  template <class T>
  KOKKOS_INLINE_FUNCTION static void evaluate_rows(const Vec3<T>* p, const T* params, T* value, Vec3<T> (*g)[4]) {
    Vec3<T> f[3];
    detail::deformation(p, params, f);
    const T n = kmath::sqrt(dot(f[0], f[0]) + dot(f[1], f[1]) + dot(f[2], f[2]));
    const T inv_n = n > T(0) ? T(1) / n : T(0);
    const Vec3<T> dd[3] = {inv_n * f[0], inv_n * f[1], inv_n * f[2]};
    detail::positions_gradient(dd, params, g[0]);
    value[0] = n;
    const Vec3<T> dh[3] = {cross(f[1], f[2]), cross(f[2], f[0]), cross(f[0], f[1])};
    detail::positions_gradient(dh, params, g[1]);
    value[1] = dot(f[0], dh[0]) - params[9];
  }
};

}  // namespace splatsim::xpbd
