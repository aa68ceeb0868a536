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

  // The XPBD update (project.hpp's, to round-off: |grad C| = 1 taken exactly) with one division:
  // dlambda = (-C - at lambda) / (w0 + w1 + at), dx_0 = -dx_1 / w1 * w0 = w0 dlambda d / |d|.
  static constexpr bool fused_step = true;
  template <class T>
  KOKKOS_FORCEINLINE_FUNCTION static bool step(const Vec3<T>* p, const T* params, const T* w, T at, T lam, T& dl,
                                               Vec3<T>* dx) {
    const Vec3<T> d = p[0] - p[1];
    const T len = kmath::sqrt(dot(d, d));
    const T den = w[0] + w[1] + at;
    if (!(len > T(0))) {  // coincident particles: C = 0, no direction to push along
      if (!(at > T(0))) return false;
      dl = -lam;
      dx[0] = dx[1] = vec3<T>(0, 0, 0);
      return true;
    }
    if (!(den > T(0))) return false;
    const T q = (params[0] - len - at * lam) / (den * len);
    dl = q * len;
    dx[0] = (w[0] * q) * d;
    dx[1] = (-w[1] * q) * d;
    return true;
  }
};

}  // namespace splatsim::xpbd
