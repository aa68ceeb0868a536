#pragma once
// Dihedral bending of two triangles sharing an edge (SPEC 5.3): C = theta - theta0 (rad), with
// theta the SIGNED angle between the triangles' normals about the shared edge,
// atan2((nA x nB) . e/|e|, nA . nB) (smooth through the flat state, unlike acos(nA . nB)), and
// its gradients in the closed form of Bridson, Marino & Fedkiw 2003 (sum to zero; checked
// against finite differences in tests/host/test_xpbd_constraints.cpp).
// Particles: 0 = wing of triangle A, 1 = wing of triangle B, 2 -> 3 = the shared edge e, with
// A = (2, 3, 0) and B = (3, 2, 1) wound the same way. params = {theta0}. Compliance in rad^2/J
// = 1/(N m). Degenerate triangles or edges give C = 0 (no correction).
#include "kernels/xpbd/atan2.hpp"
#include "kernels/xpbd/state.hpp"

namespace splatsim::xpbd {

struct DihedralBending {
  static constexpr const char* name = "bending";
  static constexpr int arity = 4;
  static constexpr int num_params = 1;
  static constexpr bool strain_guard = false;

  // The signed dihedral angle (rad) and, if g is not null, its gradients.
  template <class T>
  KOKKOS_INLINE_FUNCTION static T angle(const Vec3<T>* p, Vec3<T>* g, bool& ok) {
    const Vec3<T> e = p[3] - p[2];
    const Vec3<T> nA = cross(e, p[0] - p[2]);
    const Vec3<T> nB = cross(T(-1) * e, p[1] - p[3]);
    const T le2 = dot(e, e), a2 = dot(nA, nA), b2 = dot(nB, nB);
    const T tiny = T(1e-24);
    ok = le2 > tiny && a2 > tiny * le2 && b2 > tiny * le2;
    if (!ok) return T(0);
    const T le = kmath::sqrt(le2);
    const T s = dot(cross(nA, nB), e) / le;
    const T c = dot(nA, nB);
    const T theta = detail::atan2(s, c);
    if (g) {
      const Vec3<T> uA = (T(1) / a2) * nA, uB = (T(1) / b2) * nB;
      g[0] = (-le) * uA;
      g[1] = (-le) * uB;
      g[2] = T(-1) * ((dot(p[0] - p[3], e) / le) * uA + (dot(p[1] - p[3], e) / le) * uB);
      g[3] = (dot(p[0] - p[2], e) / le) * uA + (dot(p[1] - p[2], e) / le) * uB;
    }
    return theta;
  }

  template <class T>
  KOKKOS_INLINE_FUNCTION static T evaluate(const Vec3<T>* p, const T* params, Vec3<T>* g) {
    bool ok = false;
    const T theta = angle(p, g, ok);
    if (!ok) {
      for (int k = 0; k < arity; ++k) g[k] = vec3<T>(0, 0, 0);
      return T(0);
    }
    const T pi = T(3.14159265358979323846);
    T c = theta - params[0];
    if (c > pi) c -= T(2) * pi;  // the shorter way round
    if (c < -pi) c += T(2) * pi;
    return c;
  }
};

}  // namespace splatsim::xpbd
