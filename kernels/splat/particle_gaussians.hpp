#pragma once
// One exported Gaussian per MPM particle: isotropic rest covariance sigma0^2 I with sigma0 the
// radius of the sphere of the particle's rest volume, deformed as Sigma' = F Sigma_rest F^T.
// Since Sigma' = sigma0^2 (F)(F)^T, its axes are U and its std devs sigma0 |s| (F = U s V^T).
#include "kernels/math/rotation.hpp"
#include "kernels/math/svd3.hpp"

namespace splatsim::splat {

template <class Exec, class FView, class VolView, class ScaleView, class RotView>
void particle_gaussians(const Exec& exec, const FView& F, const VolView& vol0, const ScaleView& log_scale,
                        const RotView& rot) {
  using T = typename FView::non_const_value_type;
  Kokkos::parallel_for(
      "splatsim::splat::particle_gaussians", Kokkos::RangePolicy<Exec>(exec, 0, F.extent(0)),
      KOKKOS_LAMBDA(const int p) {
        Mat3<T> Fp;
        for (int a = 0; a < 3; ++a)
          for (int b = 0; b < 3; ++b) Fp(a, b) = F(p, a, b);
        const Svd3<T> d = svd3(Fp);
        const T sigma0 = kmath::cbrt(T(3) * vol0(p) / (T(4) * T(3.14159265358979323846)));
        for (int a = 0; a < 3; ++a) {
          const T s = kmath::fmax(kmath::fabs(d.s[a]), T(1e-6));  // degenerate F: keep log finite
          log_scale(p, a) = static_cast<float>(kmath::log(sigma0 * s));
        }
        const Quat<T> q = matrix_to_quat(d.U);
        rot(p, 0) = static_cast<float>(q.w);
        rot(p, 1) = static_cast<float>(q.x);
        rot(p, 2) = static_cast<float>(q.y);
        rot(p, 3) = static_cast<float>(q.z);
      });
}

}  // namespace splatsim::splat
