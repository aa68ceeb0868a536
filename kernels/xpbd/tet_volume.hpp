#pragma once
// Tetrahedron volume constraint (SPEC 5.3): C = (1/6) (x1 - x0) . ((x2 - x0) x (x3 - x0)) - V0 (m^3),
// params = {V0}. Compliance in m^3/Pa (energy C^2 / (2 alpha); alpha = V0 / K keeps the bulk
// modulus K). Gradients: (1/6) of the cross product of the other two edges from x0; x0 takes minus
// their sum.
#include "kernels/xpbd/state.hpp"

namespace splatsim::xpbd {

struct TetVolume {
  static constexpr const char* name = "tet_volume";
  static constexpr int arity = 4;
  static constexpr int num_params = 1;
  static constexpr int rows = 1;  // one scalar constraint (one lambda)
  static constexpr bool strain_guard = false;

  template <class T>
  KOKKOS_INLINE_FUNCTION static T evaluate(const Vec3<T>* p, const T* params, Vec3<T>* g) {
    const Vec3<T> a = p[1] - p[0], b = p[2] - p[0], c = p[3] - p[0];
    const T sixth = T(1) / T(6);
    g[1] = sixth * cross(b, c);
    g[2] = sixth * cross(c, a);
    g[3] = sixth * cross(a, b);
    g[0] = T(-1) * (g[1] + g[2] + g[3]);
    return sixth * dot(a, cross(b, c)) - params[0];
  }
};

}  // namespace splatsim::xpbd
