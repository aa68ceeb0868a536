#pragma once
// Export of the Gaussians a simulation drives (SPEC 3): each keeps its centre at its tracer and
// its covariance becomes Sigma' = F Sigma_rest F^T; its view-dependent colour (SH degrees 1..3)
// turns with the rotation R of the polar decomposition of F.
#include "kernels/math/polar3.hpp"
#include "kernels/splat/covariance.hpp"
#include "kernels/splat/sh_rotation.hpp"

namespace splatsim::splat {

// F (N,3,3): tracer deformation; rest_log_scale (N,3), rest_rot (N,4, any norm), rest_sh (N,3K)
// in f_rest file order. Writes log_scale (N,3), rot (N,4), sh (N,3K).
template <class Exec, class FView, class ScaleIn, class RotIn, class ShIn, class ScaleOut, class RotOut, class ShOut>
void drive_gaussians(const Exec& exec, const FView& F, const ScaleIn& rest_log_scale, const RotIn& rest_rot,
                     const ShIn& rest_sh, int sh_degree, const ShRotationTables& tables, const ScaleOut& log_scale,
                     const RotOut& rot, const ShOut& sh) {
  using T = typename FView::non_const_value_type;
  const int K = (sh_degree + 1) * (sh_degree + 1) - 1;
  Kokkos::parallel_for(
      "splatsim::splat::drive_gaussians", Kokkos::RangePolicy<Exec>(exec, 0, F.extent(0)), KOKKOS_LAMBDA(const int p) {
        Mat3<T> Fp;
        for (int a = 0; a < 3; ++a)
          for (int b = 0; b < 3; ++b) Fp(a, b) = F(p, a, b);
        const Vec3<T> sigma0 = vec3(T(kmath::exp(T(rest_log_scale(p, 0)))), T(kmath::exp(T(rest_log_scale(p, 1)))),
                                    T(kmath::exp(T(rest_log_scale(p, 2)))));
        const Quat<T> q0{T(rest_rot(p, 0)), T(rest_rot(p, 1)), T(rest_rot(p, 2)), T(rest_rot(p, 3))};
        const GaussianShape<T> g = deform_gaussian(Fp, sigma0, normalized(q0));
        for (int a = 0; a < 3; ++a) log_scale(p, a) = static_cast<float>(kmath::log(g.sigma[a]));
        rot(p, 0) = static_cast<float>(g.rot.w);
        rot(p, 1) = static_cast<float>(g.rot.x);
        rot(p, 2) = static_cast<float>(g.rot.y);
        rot(p, 3) = static_cast<float>(g.rot.z);
        if (K == 0) return;
        T buf[45];
        for (int j = 0; j < 3 * K; ++j) buf[j] = T(rest_sh(p, j));
        rotate_sh_channels(rotation_of(Fp), sh_degree, tables, buf, 3, K);
        for (int j = 0; j < 3 * K; ++j) sh(p, j) = static_cast<float>(buf[j]);
      });
}

}  // namespace splatsim::splat
