#pragma once
// Collisions of XPBD particles with the domain walls and static SDF colliders: a particle of
// radius r (its object's thickness) is kept at distance >= r from every surface. Per particle
// (no races): with penetration d = r - dist > 0 it is pushed out along the surface normal n by d,
// then friction acts on its tangential displacement over the substep, dt = (x - x_prev) - n n.(x - x_prev)
// (Macklin et al. 2014, position-based Coulomb friction):
//   sticky: dt removed;  slip: kept;  friction mu: removed up to mu d (|dt| <= mu d: all of it).
#include "kernels/xpbd/state.hpp"

namespace splatsim::xpbd {

enum WallResponse : int { kSticky = 0, kSlip = 1, kFriction = 2 };

template <class T, class XV, class PV>
KOKKOS_INLINE_FUNCTION void push_out(const XV& x, const PV& xp, int i, const T n[3], T depth, int response, T mu) {
  for (int a = 0; a < 3; ++a) x(i, a) += depth * n[a];
  if (response == kSlip) return;
  T d[3], dn = T(0);
  for (int a = 0; a < 3; ++a) {
    d[a] = x(i, a) - xp(i, a);
    dn += d[a] * n[a];
  }
  T t[3], tl2 = T(0);
  for (int a = 0; a < 3; ++a) {
    t[a] = d[a] - dn * n[a];
    tl2 += t[a] * t[a];
  }
  T f = T(1);  // fraction of the tangential displacement removed
  if (response == kFriction) {
    const T tl = kmath::sqrt(tl2);
    f = tl > mu * depth ? mu * depth / tl : T(1);
  }
  for (int a = 0; a < 3; ++a) x(i, a) -= f * t[a];
}

// The six walls of the box [lo, hi].
template <class Exec, class T, class Device>
void collide_walls(const Exec& exec, const Particles<T, Device>& part, const Vec3<T>& lo, const Vec3<T>& hi, int response,
                   T mu) {
  const auto x = part.x;
  const auto xp = part.x_prev;
  const auto w = part.w;
  const auto r = part.radius;
  const Vec3<T> l = lo, u = hi;
  Kokkos::parallel_for(
      "splatsim::xpbd::collide_walls", Kokkos::RangePolicy<Exec>(exec, 0, part.size()), KOKKOS_LAMBDA(const int i) {
        if (!(w(i) > T(0))) return;
        for (int a = 0; a < 3; ++a) {
          T n[3] = {T(0), T(0), T(0)};
          const T below = l[a] + r(i) - x(i, a);
          if (below > T(0)) {
            n[a] = T(1);
            push_out(x, xp, i, n, below, response, mu);
          }
          const T above = x(i, a) - (u[a] - r(i));
          if (above > T(0)) {
            n[a] = T(-1);
            push_out(x, xp, i, n, above, response, mu);
          }
        }
      });
}

// One static collider given by its SDF sampler (negative inside, world frame).
template <class Exec, class T, class Device, class Sampler>
void collide_sdf(const Exec& exec, const Particles<T, Device>& part, const Sampler& sdf, int response, T mu) {
  using S = typename Sampler::value_type;
  const auto x = part.x;
  const auto xp = part.x_prev;
  const auto w = part.w;
  const auto r = part.radius;
  Kokkos::parallel_for(
      "splatsim::xpbd::collide_sdf", Kokkos::RangePolicy<Exec>(exec, 0, part.size()), KOKKOS_LAMBDA(const int i) {
        if (!(w(i) > T(0))) return;
        const S q[3] = {S(x(i, 0)), S(x(i, 1)), S(x(i, 2))};
        if (!(sdf.distance(q) < S(r(i)))) return;  // cheap rejection first
        S ns[3];
        const T dist = T(sdf.distance_normal(q, ns));
        const T depth = r(i) - dist;
        if (!(depth > T(0))) return;
        const T n[3] = {T(ns[0]), T(ns[1]), T(ns[2])};
        push_out(x, xp, i, n, depth, response, mu);
      });
}

}  // namespace splatsim::xpbd
