#pragma once
// Attachment of a particle to a fixed point p (a compliant pin): C = |x - p| (m), params =
// {p_x, p_y, p_z}. Compliance in m/N. A pin with zero compliance is not a constraint: the
// particle is made kinematic (inverse mass 0) at p when the object is set up.
#include "kernels/xpbd/state.hpp"

namespace splatsim::xpbd {

struct Attachment {
  static constexpr const char* name = "attachment";
  static constexpr int arity = 1;
  static constexpr int num_params = 3;
  static constexpr int rows = 1;  // one scalar constraint (one lambda)
  static constexpr bool strain_guard = false;

  template <class T>
  KOKKOS_INLINE_FUNCTION static T evaluate(const Vec3<T>* p, const T* params, Vec3<T>* g) {
    const Vec3<T> d = p[0] - vec3<T>(params[0], params[1], params[2]);
    const T len = norm(d);
    if (!(len > T(0))) {
      g[0] = vec3<T>(0, 0, 0);
      return T(0);
    }
    g[0] = (T(1) / len) * d;
    return len;
  }
};

}  // namespace splatsim::xpbd
