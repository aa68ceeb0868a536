#pragma once
// The explicit parts of an XPBD substep of length h (SPEC 5.3):
//   predict: x_prev = x; v += h g (free particles only); x += h v;
//   update_velocity: v = (x - x_prev) / h, then linear damping v /= (1 + damping h); returns
//   max |v|^2 over the particles, or non_finite_flag() when a velocity is not finite.
#include "kernels/xpbd/state.hpp"

namespace splatsim::xpbd {

template <class T>
KOKKOS_INLINE_FUNCTION constexpr T non_finite_flag() { return T(1e30); }

template <class Exec, class T, class Device>
void predict(const Exec& exec, const Particles<T, Device>& part, T h, const Vec3<T>& gravity) {
  const auto x = part.x;
  const auto xp = part.x_prev;
  const auto v = part.v;
  const auto w = part.w;
  const Vec3<T> g = gravity;
  Kokkos::parallel_for(
      "splatsim::xpbd::predict", Kokkos::RangePolicy<Exec>(exec, 0, part.size()), KOKKOS_LAMBDA(const int i) {
        const bool free = w(i) > T(0);
        for (int a = 0; a < 3; ++a) {
          xp(i, a) = x(i, a);
          if (free) v(i, a) += h * g[a];
          x(i, a) += h * v(i, a);
        }
      });
}

template <class Exec, class T, class Device>
T update_velocity(const Exec& exec, const Particles<T, Device>& part, T h, T damping) {
  const auto x = part.x;
  const auto xp = part.x_prev;
  const auto v = part.v;
  const T inv_h = T(1) / h;
  const T keep = T(1) / (T(1) + damping * h);
  T max_v2 = T(0);
  Kokkos::parallel_reduce(
      "splatsim::xpbd::update_velocity", Kokkos::RangePolicy<Exec>(exec, 0, part.size()),
      KOKKOS_LAMBDA(const int i, T& m) {
        T s = T(0);
        for (int a = 0; a < 3; ++a) {
          const T vi = (x(i, a) - xp(i, a)) * inv_h * keep;
          v(i, a) = vi;
          s += vi * vi;
        }
        if (!(s <= non_finite_flag<T>())) s = non_finite_flag<T>();  // NaN and inf: the flag
        if (s > m) m = s;
      },
      Kokkos::Max<T>(max_v2));
  return max_v2;
}

}  // namespace splatsim::xpbd
