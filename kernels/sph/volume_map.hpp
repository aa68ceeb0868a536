#pragma once
// Equivalent-plane distance maps of moving boundaries. The wall table Psi(d), A(d) assumes a
// planar boundary; next to a convex edge or corner of a body the solid fills far less of a
// particle's support than the half-space at the same distance, so the planar table there
// over-counts the solid, pushes the fluid off edges and makes a body act larger than it is (a
// floating box rode 22 % high at h = 4r). The map stores, on a grid in the shape's own frame, the
// distance d_eq at which a plane would cover the same kernel-weighted share of the support as
// the shape does (Bender et al. 2019 integrate the solid's volume inside the support the same
// way): the fraction F(x) = sum_k w_k H(sdf(x + y_k)) over offsets y_k filling the support
// (w_k = W(|y_k|), summing to 1; H a ramp of the sample spacing), and d_eq = F_plane^-1(F(x))
// with F_plane the same sum for a half-space. On a flat face d_eq = d (the boundary is as before);
// the moving boundary then takes Psi(d_eq) and grad Psi = -A(d_eq) grad d_eq.
#include "kernels/sph/smoothing_kernel.hpp"

namespace splatsim::sph {

// The ramp standing in for the solid's indicator at signed distance s (negative inside): 1 deep
// inside, 0 outside, linear over one sample spacing.
template <class T>
KOKKOS_INLINE_FUNCTION T solid_ramp(T s, T spacing) {
  const T u = T(0.5) - s / spacing;
  return u < T(0) ? T(0) : (u > T(1) ? T(1) : u);
}

// Fills map(i, j, k) = d_eq at the shape-frame node origin + (i, j, k) dx: the world point
// R node + t, the shape's world SDF `sdf` at its current placement, the offsets (x, y, z, w rows)
// and the plane table `fplane` over [-h, h].
template <class Exec, class T, class Device, class Sdf>
void build_volume_map(const Exec& exec, const Kokkos::View<float***, Kokkos::LayoutRight, Device>& map,
                      const T origin[3], T dx, const T R[3][3], const T t[3], const Sdf& sdf,
                      const Kokkos::View<const T* [4], Device>& samples, T spacing,
                      const Kokkos::View<const T*, Device>& fplane, T h) {
  const int ni = int(map.extent(0)), nj = int(map.extent(1)), nk = int(map.extent(2));
  const int ns = int(samples.extent(0)), nf = int(fplane.extent(0));
  const T o0 = origin[0], o1 = origin[1], o2 = origin[2];
  T Rm[9], tv[3];
  for (int a = 0; a < 3; ++a) {
    tv[a] = t[a];
    for (int b = 0; b < 3; ++b) Rm[3 * a + b] = R[a][b];
  }
  const T R00 = Rm[0], R01 = Rm[1], R02 = Rm[2], R10 = Rm[3], R11 = Rm[4], R12 = Rm[5], R20 = Rm[6], R21 = Rm[7],
          R22 = Rm[8], t0 = tv[0], t1 = tv[1], t2 = tv[2];
  Kokkos::parallel_for(
      "splatsim::sph::build_volume_map", Kokkos::RangePolicy<Exec>(exec, 0, ni * nj * nk), KOKKOS_LAMBDA(const int flat) {
        const int i = flat / (nj * nk), j = (flat / nk) % nj, k = flat % nk;
        const T p[3] = {o0 + T(i) * dx, o1 + T(j) * dx, o2 + T(k) * dx};
        const T x[3] = {R00 * p[0] + R01 * p[1] + R02 * p[2] + t0, R10 * p[0] + R11 * p[1] + R12 * p[2] + t1,
                        R20 * p[0] + R21 * p[1] + R22 * p[2] + t2};
        T F = T(0);
        const T d0 = sdf.distance(x);
        if (d0 < -h - spacing) {
          F = T(1);  // deep inside: the support is all solid
        } else if (d0 < h + spacing) {  // farther out: nothing of the solid within the support
          for (int s = 0; s < ns; ++s) {
            const T y[3] = {x[0] + samples(s, 0), x[1] + samples(s, 1), x[2] + samples(s, 2)};
            F += samples(s, 3) * solid_ramp(sdf.distance(y), spacing);
          }
        }
        // d_eq: the plane table is decreasing; find the bracketing samples by bisection.
        T d;
        if (!(F > fplane(nf - 1))) {
          d = h;
        } else if (!(F < fplane(0))) {
          d = -h;
        } else {
          int lo = 0, hi = nf - 1;  // fplane(lo) >= F > fplane(hi)
          while (hi - lo > 1) {
            const int mid = (lo + hi) / 2;
            if (fplane(mid) >= F) lo = mid;
            else hi = mid;
          }
          const T f0 = fplane(lo), f1 = fplane(hi);
          const T u = f0 > f1 ? (f0 - F) / (f0 - f1) : T(0);
          d = -h + T(2) * h * (T(lo) + u) / T(nf - 1);
        }
        map(i, j, k) = static_cast<float>(d);
      });
}

}  // namespace splatsim::sph
