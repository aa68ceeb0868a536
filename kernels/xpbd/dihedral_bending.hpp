#pragma once
// Dihedral bending of two triangles sharing an edge (SPEC 5.3): C = theta - theta0 (rad), with
// theta the SIGNED angle between the triangles' normals about the shared edge,
// atan2((nA x nB) . e/|e|, nA . nB) (smooth through the flat state, unlike acos(nA . nB)), and
// its gradients in the closed form of Bridson, Marino & Fedkiw 2003 (sum to zero; checked
// against finite differences in tests/host/test_xpbd_constraints.cpp).
// Particles: 0 = wing of triangle A, 1 = wing of triangle B, 2 -> 3 = the shared edge e, with
// A = (2, 3, 0) and B = (3, 2, 1) wound the same way. params = {cos theta0, sin theta0}. Compliance in rad^2/J
// = 1/(N m). Degenerate triangles or edges give C = 0 (no correction).
#include "kernels/xpbd/atan2.hpp"
#include "kernels/xpbd/state.hpp"

namespace splatsim::xpbd {

struct DihedralBending {
  static constexpr const char* name = "bending";
  static constexpr int arity = 4;
  static constexpr int num_params = 2;  // cos theta0, sin theta0
  static constexpr int rows = 1;  // one scalar constraint (one lambda)
  static constexpr bool strain_guard = false;

  // sin and cos of the signed dihedral angle, both times |nA| |nB| (atan2 needs no normalisation),
  // and, if g is not null, the angle's gradients. ok = false for degenerate triangles or edges.
  template <class T>
  KOKKOS_INLINE_FUNCTION static void sin_cos(const Vec3<T>* p, Vec3<T>* g, bool& ok, T& s, T& c) {
    const Vec3<T> e = p[3] - p[2];
    const Vec3<T> nA = cross(e, p[0] - p[2]);
    const Vec3<T> nB = cross(T(-1) * e, p[1] - p[3]);
    const T le2 = dot(e, e), a2 = dot(nA, nA), b2 = dot(nB, nB);
    const T tiny = T(1e-24);
    ok = le2 > tiny && a2 > tiny * le2 && b2 > tiny * le2;
    s = c = T(0);
    if (!ok) return;
    const T inv_le = T(1) / kmath::sqrt(le2);
    s = dot(cross(nA, nB), e) * inv_le;
    c = dot(nA, nB);
    if (g) {
      const T inv_ab = T(1) / (a2 * b2);  // one division for both
      const Vec3<T> uA = (b2 * inv_ab) * nA, uB = (a2 * inv_ab) * nB;
      const T le = le2 * inv_le;
      g[0] = (-le) * uA;
      g[1] = (-le) * uB;
      g[2] = T(-1) * ((dot(p[0] - p[3], e) * inv_le) * uA + (dot(p[1] - p[3], e) * inv_le) * uB);
      g[3] = (dot(p[0] - p[2], e) * inv_le) * uA + (dot(p[1] - p[2], e) * inv_le) * uB;
    }
  }

  // The signed dihedral angle (rad) in (-pi, pi] and, if g is not null, its gradients.
  template <class T>
  KOKKOS_INLINE_FUNCTION static T angle(const Vec3<T>* p, Vec3<T>* g, bool& ok) {
    T s, c;
    sin_cos(p, g, ok, s, c);
    return ok ? detail::atan2(s, c) : T(0);
  }

  // params = {cos theta0, sin theta0}: C = theta - theta0 as one atan2 of the angle difference,
  // in (-pi, pi] (the shorter way round).
  template <class T>
  KOKKOS_INLINE_FUNCTION static T evaluate(const Vec3<T>* p, const T* params, Vec3<T>* g) {
    bool ok = false;
    T s, c;
    sin_cos(p, g, ok, s, c);
    if (!ok) {
      for (int k = 0; k < arity; ++k) g[k] = vec3<T>(0, 0, 0);
      return T(0);
    }
    return detail::atan2(s * params[0] - c * params[1], c * params[0] + s * params[1]);
  }

  // The XPBD update of one bending constraint (project.hpp's, to round-off) without forming the
  // gradients: each is a combination g_k = cA_k nA / |nA|^2 + cB_k nB / |nB|^2 of the normals,
  // so den = sum_k w_k |g_k|^2 + at needs only |nA|^2, |nB|^2, nA . nB and the coefficients, and
  // one division gives both dlambda and dx_k = w_k dlambda g_k; the sine is -|e| nA . (x1 - x3)
  // as (e x a) x (b x e) = -e (e x a) . b. w: the inverse masses, at = alpha / h^2, lam: lambda
  // so far. Returns false where project.hpp's would (den = 0).
  static constexpr bool fused_step = true;
  template <class T>
  KOKKOS_FORCEINLINE_FUNCTION static bool step(const Vec3<T>* p, const T* params, const T* w, T at, T lam, T& dl,
                                               Vec3<T>* dx) {
    const Vec3<T> e = p[3] - p[2], a = p[0] - p[2], b = p[1] - p[3];
    const Vec3<T> nA = cross(e, a), nB = cross(b, e);
    const T le2 = dot(e, e), a2 = dot(nA, nA), b2 = dot(nB, nB);
    const T tiny = T(1e-24);
    if (!(le2 > tiny && a2 > tiny * le2 && b2 > tiny * le2)) {  // degenerate: C = 0, no gradient
      if (!(at > T(0))) return false;
      dl = -lam;
      for (int k = 0; k < arity; ++k) dx[k] = vec3<T>(0, 0, 0);
      return true;
    }
    const T le = kmath::sqrt(le2);
    // sine and cosine times |nA| |nB| |e| (atan2 needs no normalisation, 1/|e| stays off its path)
    const T c = dot(nA, nB), s = -le2 * dot(nA, b), cl = c * le;
    const T value = detail::atan2(s * params[0] - cl * params[1], cl * params[0] + s * params[1]);
    // Coefficients (the gradients of sin_cos): cA = (-le, 0, le - ae, ae), cB = (0, -le, -be, be + le).
    const T inv_le = T(1) / le;
    const T ae = dot(a, e) * inv_le, be = dot(b, e) * inv_le;
    const T qa3 = le - ae, qb2 = be + le, c2 = T(2) * c;
    const T den = at * a2 * b2 + w[0] * (le2 * b2) + w[1] * (le2 * a2) + w[2] * (qa3 * qa3 * b2 + be * be * a2 - qa3 * be * c2) +
                  w[3] * (ae * ae * b2 + qb2 * qb2 * a2 + ae * qb2 * c2);  // times |nA|^2 |nB|^2
    if (!(den > T(0))) return false;
    const T r = (-value - at * lam) / den;
    dl = r * a2 * b2;
    const T rb = r * b2, ra = r * a2;
    dx[0] = (-w[0] * le * rb) * nA;
    dx[1] = (-w[1] * le * ra) * nB;
    dx[2] = (w[2] * qa3 * rb) * nA - (w[2] * be * ra) * nB;
    dx[3] = (w[3] * ae * rb) * nA + (w[3] * qb2 * ra) * nB;
    return true;
  }
};

}  // namespace splatsim::xpbd
