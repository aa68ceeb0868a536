#pragma once
// Cloth as surfel Gaussians riding their triangles: one flat Gaussian per triangle at its
// centroid, with the triangle's own in-plane second moment (a uniform triangle's covariance,
// (1/12) sum_i d_i d_i^T with d_i the corners relative to the centroid) scaled by `spread`^2 so
// neighbouring surfels overlap into a closed surface, and sigma_normal = `flat` times the smaller
// in-plane sigma. Orientation: the eigenvectors of the in-plane covariance and the triangle's
// normal (a right-handed frame), as a unit quaternion (w, x, y, z); scales as log sigma.
#include "kernels/math/rotation.hpp"
#include "kernels/xpbd/atan2.hpp"
#include "kernels/xpbd/state.hpp"

namespace splatsim::xpbd {

template <class Exec, class T, class Device>
void triangle_gaussians(const Exec& exec, const Kokkos::View<T* [3], Device>& x, const Kokkos::View<int* [3], Device>& tri,
                        T spread, T flat, const Kokkos::View<float* [3], Device>& centre,
                        const Kokkos::View<float* [3], Device>& log_scale, const Kokkos::View<float* [4], Device>& rot) {
  Kokkos::parallel_for(
      "splatsim::xpbd::triangle_gaussians", Kokkos::RangePolicy<Exec>(exec, 0, static_cast<int>(tri.extent(0))),
      KOKKOS_LAMBDA(const int t) {
        Vec3<T> p[3];
        for (int k = 0; k < 3; ++k) p[k] = load3<T>(x, tri(t, k));
        const Vec3<T> c = (T(1) / T(3)) * (p[0] + p[1] + p[2]);
        const Vec3<T> e1 = p[1] - p[0], e2 = p[2] - p[0];
        Vec3<T> n = cross(e1, e2);
        const T nl = norm(n);
        const T l1 = norm(e1);
        Vec3<T> u = l1 > T(0) ? (T(1) / l1) * e1 : vec3<T>(1, 0, 0);
        n = nl > T(0) ? (T(1) / nl) * n : vec3<T>(0, 0, 1);
        Vec3<T> v = cross(n, u);
        // In-plane covariance in the (u, v) frame.
        T sxx = 0, sxy = 0, syy = 0;
        for (int k = 0; k < 3; ++k) {
          const Vec3<T> d = p[k] - c;
          const T a = dot(d, u), b = dot(d, v);
          sxx += a * a;
          sxy += a * b;
          syy += b * b;
        }
        sxx /= T(12), sxy /= T(12), syy /= T(12);
        // Eigen-decomposition of [[sxx, sxy], [sxy, syy]]: angle phi of the major axis.
        const T half_diff = T(0.5) * (sxx - syy);
        const T root = kmath::sqrt(half_diff * half_diff + sxy * sxy);
        const T mean = T(0.5) * (sxx + syy);
        const T lmax = mean + root, lmin = kmath::max(mean - root, T(0));
        const T phi = T(0.5) * detail::atan2(T(2) * sxy, sxx - syy);
        const T cp = kmath::cos(phi), sp = kmath::sin(phi);
        const Vec3<T> a1 = cp * u + sp * v;
        const Vec3<T> a2 = cross(n, a1);
        Mat3<T> R;
        for (int r = 0; r < 3; ++r) {
          R(r, 0) = a1[r];
          R(r, 1) = a2[r];
          R(r, 2) = n[r];
        }
        const Quat<T> q = matrix_to_quat(R);
        const T s1 = spread * kmath::sqrt(lmax), s2 = spread * kmath::sqrt(lmin);
        const T floor = T(1e-7);
        const T s3 = kmath::max(flat * kmath::min(s1, s2), floor);
        for (int a = 0; a < 3; ++a) centre(t, a) = float(c[a]);
        log_scale(t, 0) = float(kmath::log(kmath::max(s1, floor)));
        log_scale(t, 1) = float(kmath::log(kmath::max(s2, floor)));
        log_scale(t, 2) = float(kmath::log(s3));
        rot(t, 0) = float(q.w);
        rot(t, 1) = float(q.x);
        rot(t, 2) = float(q.y);
        rot(t, 3) = float(q.z);
      });
}

}  // namespace splatsim::xpbd
