#pragma once
// Distance constraint (cloth stretch, links): C = |x_0 - x_1| - l0 (m). params = {l0}.
// Compliance alpha in m/N (the constraint's stiffness is 1/alpha N/m).
#include "kernels/xpbd/state.hpp"

namespace splatsim::xpbd {

struct Distance {
  static constexpr const char* name = "distance";
  static constexpr int arity = 2;
  static constexpr int num_params = 1;
  static constexpr int rows = 1;  // one scalar constraint (one lambda)
  static constexpr bool strain_guard = true;  // |C| / l0 is a strain the solver's guard watches

  // Returns C and writes its gradient with respect to each particle into g.
  template <class T>
  KOKKOS_INLINE_FUNCTION static T evaluate(const Vec3<T>* p, const T* params, Vec3<T>* g) {
    const Vec3<T> d = p[0] - p[1];
    const T len = norm(d);
    if (!(len > T(0))) {  // coincident particles: no direction to push along
      g[0] = g[1] = vec3<T>(0, 0, 0);
      return T(0);
    }
    g[0] = (T(1) / len) * d;
    g[1] = T(-1) * g[0];
    return len - params[0];
  }
};

}  // namespace splatsim::xpbd
