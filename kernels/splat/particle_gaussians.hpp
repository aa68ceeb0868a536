#pragma once
// One exported Gaussian per MPM particle: isotropic rest covariance sigma0^2 I, sigma0 the
// radius of the sphere of the particle's rest volume, deformed as Sigma' = F Sigma_rest F^T.
#include "kernels/splat/covariance.hpp"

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
        const T sigma0 = kmath::cbrt(T(3) * vol0(p) / (T(4) * T(3.14159265358979323846)));
        const GaussianShape<T> g = deform_gaussian(Fp, vec3(sigma0, sigma0, sigma0), Quat<T>{T(1), T(0), T(0), T(0)});
        for (int a = 0; a < 3; ++a) log_scale(p, a) = static_cast<float>(kmath::log(g.sigma[a]));
        rot(p, 0) = static_cast<float>(g.rot.w);
        rot(p, 1) = static_cast<float>(g.rot.x);
        rot(p, 2) = static_cast<float>(g.rot.y);
        rot(p, 3) = static_cast<float>(g.rot.z);
      });
}

}  // namespace splatsim::splat
