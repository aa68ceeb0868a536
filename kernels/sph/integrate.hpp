#pragma once
// End of a substep: XSPH velocity smoothing (Monaghan 1989: v_i += eps sum_j (m_j / rho_ij)
// (v_j - v_i) W_ij with rho_ij the pair's mean density, so momentum is conserved), the position update, and the hard boundary: a particle's straight path over
// the substep is sphere-traced against each SDF collider, so it stops at `margin` from the
// surface however thin the solid (no tunnelling), and the domain walls clamp it inside. Where it
// is stopped the velocity into the wall is removed (slip; sticky: all of it; friction: Coulomb
// on the tangential part).
#include "kernels/geometry/sdf_sampler.hpp"
#include "kernels/sph/smoothing_kernel.hpp"
#include "kernels/sph/state.hpp"

namespace splatsim::sph {

enum WallResponse : int { kSticky = 0, kSlip = 1, kFriction = 2 };

template <class T>
KOKKOS_INLINE_FUNCTION void stop_normal(T v[3], const T n[3], int kind, T friction) {
  const T vn = v[0] * n[0] + v[1] * n[1] + v[2] * n[2];
  if (!(vn < T(0))) return;
  if (kind == kSticky) {
    v[0] = v[1] = v[2] = T(0);
    return;
  }
  T vt[3];
  for (int a = 0; a < 3; ++a) vt[a] = v[a] - vn * n[a];
  T s = T(1);
  if (kind == kFriction) {
    const T lt = kmath::sqrt(vt[0] * vt[0] + vt[1] * vt[1] + vt[2] * vt[2]);
    const T cut = -friction * vn;
    s = lt > cut ? (lt - cut) / lt : T(0);
  }
  for (int a = 0; a < 3; ++a) v[a] = s * vt[a];
}

// v_i += eps_i sum_j (2 m_j / (rho_i + rho_j)) (v_j - v_i) W_ij (through p.a).
template <class Exec, class T, class Device>
void xsph(const Exec& exec, const Particles<T, Device>& p, const ObjectParams<T, Device>& op, const SmoothingKernel<T>& K) {
  const auto x = p.x;
  const auto v = p.v;
  const auto acc = p.a;
  const auto mass = p.mass;
  const auto rho = p.rho;
  const auto obj = p.object;
  const auto nbr = p.nbr;
  const auto count = p.nbr_count;
  const auto eps = op.xsph;
  Kokkos::parallel_for(
      "splatsim::sph::xsph", Kokkos::RangePolicy<Exec>(exec, 0, p.size()), KOKKOS_LAMBDA(const int i) {
        T dv[3] = {T(0), T(0), T(0)};
        const T e = eps(obj(i));
        const int c = e > T(0) ? count(i) : 0;
        for (int k = 0; k < c; ++k) {
          const int j = nbr(i, k);
          const T d[3] = {x(i, 0) - x(j, 0), x(i, 1) - x(j, 1), x(i, 2) - x(j, 2)};
          const T w = T(2) * mass(j) / (rho(i) + rho(j)) * K.W(kmath::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]));
          for (int a = 0; a < 3; ++a) dv[a] += w * (v(j, a) - v(i, a));
        }
        for (int a = 0; a < 3; ++a) acc(i, a) = e * dv[a];
      });
  Kokkos::parallel_for(
      "splatsim::sph::xsph_apply", Kokkos::RangePolicy<Exec>(exec, 0, p.size()), KOKKOS_LAMBDA(const int i) {
        for (int a = 0; a < 3; ++a) v(i, a) += acc(i, a);
      });
}

// p.a = x + dt v: the unobstructed end of each particle's path.
template <class Exec, class T, class Device>
void trial_positions(const Exec& exec, const Particles<T, Device>& p, T dt) {
  const auto x = p.x;
  const auto v = p.v;
  const auto y = p.a;
  Kokkos::parallel_for(
      "splatsim::sph::trial_positions", Kokkos::RangePolicy<Exec>(exec, 0, p.size()), KOKKOS_LAMBDA(const int i) {
        for (int a = 0; a < 3; ++a) y(i, a) = x(i, a) + dt * v(i, a);
      });
}

// Stops the path x -> p.a of every particle at `margin` from the collider's surface.
template <class Exec, class T, class Device, class Sdf>
void collide_sdf(const Exec& exec, const Particles<T, Device>& p, const Sdf& sdf, T margin, int kind, T friction) {
  const auto x = p.x;
  const auto v = p.v;
  const auto y = p.a;
  Kokkos::parallel_for(
      "splatsim::sph::collide_sdf", Kokkos::RangePolicy<Exec>(exec, 0, p.size()), KOKKOS_LAMBDA(const int i) {
        const T x0[3] = {x(i, 0), x(i, 1), x(i, 2)};
        const T s[3] = {y(i, 0) - x0[0], y(i, 1) - x0[1], y(i, 2) - x0[2]};
        const T len = kmath::sqrt(s[0] * s[0] + s[1] * s[1] + s[2] * s[2]);
        const T d0 = sdf.distance(x0);
        if (d0 - len > margin) return;  // the SDF is 1-Lipschitz: the whole path stays clear
        // Sphere tracing toward the level set d = margin along the path.
        T t = T(0), d = d0;
        bool hit = !(d0 > margin);
        for (int it = 0; it < 48 && !hit; ++it) {
          t += (d - margin) / len;
          if (t >= T(1)) break;
          const T q[3] = {x0[0] + t * s[0], x0[1] + t * s[1], x0[2] + t * s[2]};
          d = sdf.distance(q);
          hit = d - margin < T(1e-3) * margin;
        }
        if (!hit) {  // the end point itself may still lie within the margin (tracing stopped short)
          const T e[3] = {y(i, 0), y(i, 1), y(i, 2)};
          if (sdf.distance(e) >= margin) return;
          t = T(1);
        }
        if (t > T(1)) t = T(1);
        T q[3] = {x0[0] + t * s[0], x0[1] + t * s[1], x0[2] + t * s[2]};
        T nrm[3];
        T dq = sdf.distance_normal(q, nrm);
        T vi[3] = {v(i, 0), v(i, 1), v(i, 2)};
        stop_normal(vi, nrm, kind, friction);
        // The rest of the path, along the surface.
        const T rest = (T(1) - t) * len;
        if (rest > T(0) && len > T(0)) {
          const T sn = (s[0] * nrm[0] + s[1] * nrm[1] + s[2] * nrm[2]) / len;
          for (int a = 0; a < 3; ++a) q[a] += rest * (s[a] / len - (sn < T(0) ? sn : T(0)) * nrm[a]);
          dq = sdf.distance_normal(q, nrm);
        }
        if (dq < margin)
          for (int a = 0; a < 3; ++a) q[a] += (margin - dq) * nrm[a];
        for (int a = 0; a < 3; ++a) {
          y(i, a) = q[a];
          v(i, a) = vi[a];
        }
      });
}

// x = p.a clamped to [lo + margin, hi - margin] (the velocity into a wall removed where it is
// clamped); returns max |v|^2 (+inf if any particle is not finite).
template <class Exec, class T, class Device>
T move_inside_walls(const Exec& exec, const Particles<T, Device>& p, const T lo[3], const T hi[3], T margin, int kind,
                    T friction) {
  const auto x = p.x;
  const auto v = p.v;
  const auto y = p.a;
  const T l0 = lo[0] + margin, l1 = lo[1] + margin, l2 = lo[2] + margin;
  const T h0 = hi[0] - margin, h1 = hi[1] - margin, h2 = hi[2] - margin;
  T most = T(0);
  Kokkos::parallel_reduce(
      "splatsim::sph::move_inside_walls", Kokkos::RangePolicy<Exec>(exec, 0, p.size()),
      KOKKOS_LAMBDA(const int i, T& m) {
        const T lo_[3] = {l0, l1, l2}, hi_[3] = {h0, h1, h2};
        T vi[3] = {v(i, 0), v(i, 1), v(i, 2)};
        bool finite = true;
        for (int a = 0; a < 3; ++a) {
          T q = y(i, a);
          finite = finite && kmath::isfinite(q) && kmath::isfinite(vi[a]);
          T n[3] = {T(0), T(0), T(0)};
          if (q < lo_[a]) {
            q = lo_[a];
            n[a] = T(1);
            stop_normal(vi, n, kind, friction);
          } else if (q > hi_[a]) {
            q = hi_[a];
            n[a] = T(-1);
            stop_normal(vi, n, kind, friction);
          }
          if (finite) x(i, a) = q;  // a non-finite particle keeps its value for the guard to report
        }
        for (int a = 0; a < 3; ++a) v(i, a) = vi[a];
        const T v2 = vi[0] * vi[0] + vi[1] * vi[1] + vi[2] * vi[2];
        const T val = finite ? v2 : T(1e300);
        if (val > m) m = val;
      },
      Kokkos::Max<T>(most));
  return most;
}

}  // namespace splatsim::sph
