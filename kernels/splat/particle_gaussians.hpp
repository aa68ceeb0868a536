#pragma once
// One exported Gaussian per MPM particle: isotropic rest covariance sigma0^2 I, sigma0 the
// radius of the sphere of the particle's rest volume, deformed as Sigma' = F Sigma_rest F^T
// (Deform) or kept at rest (materials whose F is absent or not a shape: fluids, sand).
#include "kernels/splat/covariance.hpp"

namespace splatsim::splat {

// Particles [begin, end); F is read only when Deform (it may be empty otherwise).
template <bool Deform, class Exec, class FView, class VolView, class ScaleView, class RotView>
void particle_gaussians(const Exec& exec, int begin, int end, const FView& F, const VolView& vol0,
                        const ScaleView& log_scale, const RotView& rot) {
  using T = typename VolView::non_const_value_type;
  Kokkos::parallel_for(
      "splatsim::splat::particle_gaussians", Kokkos::RangePolicy<Exec>(exec, begin, end),
      KOKKOS_LAMBDA(const int p) {
        const auto& Fv = F;  // every view captured outside the if constexpr (nvcc)
        const auto& ls = log_scale;
        const auto& r = rot;
        (void)Fv;
        const T sigma0 = kmath::cbrt(T(3) * vol0(p) / (T(4) * T(3.14159265358979323846)));
        if constexpr (Deform) {
          Mat3<T> Fp;
          for (int a = 0; a < 3; ++a)
            for (int b = 0; b < 3; ++b) Fp(a, b) = Fv(p, a, b);
          const GaussianShape<T> g = deform_gaussian(Fp, vec3(sigma0, sigma0, sigma0), Quat<T>{T(1), T(0), T(0), T(0)});
          for (int a = 0; a < 3; ++a) ls(p, a) = static_cast<float>(kmath::log(g.sigma[a]));
          r(p, 0) = static_cast<float>(g.rot.w);
          r(p, 1) = static_cast<float>(g.rot.x);
          r(p, 2) = static_cast<float>(g.rot.y);
          r(p, 3) = static_cast<float>(g.rot.z);
        } else {
          for (int a = 0; a < 3; ++a) ls(p, a) = static_cast<float>(kmath::log(sigma0));
          r(p, 0) = 1.0f;
          r(p, 1) = r(p, 2) = r(p, 3) = 0.0f;
        }
      });
}

}  // namespace splatsim::splat
