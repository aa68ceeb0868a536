#pragma once
// Isometric bending (Bergou, Wardetzky, Harmon, Zorin & Grinspun 2006, "A Quadratic Bending Model
// for Inextensible Surfaces"): for the stencil of two triangles sharing an edge, the energy is
// E = 1/2 x^T (Q (x) I3) x / alpha with the constant 4 x 4 matrix Q = 3 / (A0 + A1) K K^T built
// from the REST shape's cotangents (K: cotangent weights, A: the triangles' rest areas). Q is rank
// one, Q = k k^T with k = sqrt(3 / (A0 + A1)) K, so it is stored as the 4 entries of k (params),
// and the XPBD constraint is C = |v|, v = sum_i k_i x_i (a 3-vector, linear in x): then
// E = C^2 / (2 alpha) is exactly Bergou's quadratic energy with stiffness 1/alpha (J; compliance
// in 1/J = 1/(N m)), grad_i C = k_i v / |v|, and sum_i w_i |grad_i C|^2 = sum_i w_i k_i^2 needs
// no gradients formed: one sqrt and one division per constraint, no atan2.
// (PositionBasedDynamics projects C' = 1/2 x^T Q x = C^2 / 2 instead, whose gradient vanishes at
// the solution.) v = |e| (dA + dB) with dA, dB the unit in-plane perpendiculars from the wings
// to the edge, so folding a flat stencil by theta gives C^2 = 12 |e|^2 / (A0 + A1) sin^2(theta/2)
// (tests/host/test_xpbd_constraints.cpp). The model assumes a FLAT rest shape (sum_i k_i x_i = 0
// at rest and for every rigid motion of it); a curved rest stencil relaxes towards flat.
// Particles as dihedral_bending.hpp orders them: 0 = wing of triangle A, 1 = wing of B,
// 2 -> 3 = the shared edge. C = 0 (no gradient, no correction) where v = 0.
#include "kernels/xpbd/state.hpp"

namespace splatsim::xpbd {

struct IsometricBending {
  static constexpr const char* name = "isometric_bending";
  static constexpr int arity = 4;
  static constexpr int num_params = 4;  // k_0 .. k_3, Q = k k^T (1/m)
  static constexpr int rows = 1;
  static constexpr bool strain_guard = false;

  // cot of the angle between u and v (ok = false if they are parallel).
  template <class T>
  KOKKOS_INLINE_FUNCTION static T cot(const Vec3<T>& u, const Vec3<T>& v, bool& ok) {
    const Vec3<T> n = cross(u, v);
    const T s = kmath::sqrt(dot(n, n));
    ok = ok && s > T(1e-300);
    return ok ? dot(u, v) / s : T(0);
  }

  // The host set-up: k (params) from the rest positions. ok = false for a degenerate triangle.
  template <class T>
  KOKKOS_INLINE_FUNCTION static void coefficients(const Vec3<T>* p, T* k, bool& ok) {
    // Bergou's labels: edge x0 -> x1 = p[2] -> p[3], wings x2 = p[0] (A), x3 = p[1] (B).
    const Vec3<T> e0 = p[3] - p[2], e1 = p[0] - p[2], e2 = p[1] - p[2], e3 = p[0] - p[3], e4 = p[1] - p[3];
    ok = true;
    const T c01 = cot(e0, e1, ok), c02 = cot(e0, e2, ok), c03 = cot(T(-1) * e0, e3, ok), c04 = cot(T(-1) * e0, e4, ok);
    const Vec3<T> nA = cross(e0, e1), nB = cross(e0, e2);
    const T area = T(0.5) * (kmath::sqrt(dot(nA, nA)) + kmath::sqrt(dot(nB, nB)));
    ok = ok && area > T(0);
    if (!ok) {
      for (int i = 0; i < 4; ++i) k[i] = T(0);
      return;
    }
    const T s = kmath::sqrt(T(3) / area);
    k[2] = s * (c03 + c04);   // x0
    k[3] = s * (c01 + c02);   // x1
    k[0] = -s * (c01 + c03);  // x2, wing A
    k[1] = -s * (c02 + c04);  // x3, wing B
  }

  // v = sum_i k_i x_i, relative to p[2] (sum_i k_i = 0: less cancellation far from the origin).
  template <class T>
  KOKKOS_FORCEINLINE_FUNCTION static Vec3<T> vector(const Vec3<T>* p, const T* k) {
    return k[0] * (p[0] - p[2]) + k[1] * (p[1] - p[2]) + k[3] * (p[3] - p[2]);
  }

  template <class T>
  KOKKOS_INLINE_FUNCTION static T evaluate(const Vec3<T>* p, const T* params, Vec3<T>* g) {
    const Vec3<T> v = vector(p, params);
    const T c2 = dot(v, v);
    if (!(c2 > T(1e-300))) {
      for (int i = 0; i < arity; ++i) g[i] = vec3<T>(0, 0, 0);
      return T(0);
    }
    const T c = kmath::sqrt(c2);
    const Vec3<T> u = (T(1) / c) * v;
    for (int i = 0; i < arity; ++i) g[i] = params[i] * u;
    return c;
  }

  // The XPBD update (project.hpp's, to round-off) with one division:
  // dlambda = (-C - at lambda) / (sum w_i k_i^2 + at), dx_i = w_i k_i dlambda v / C.
  static constexpr bool fused_step = true;
  template <class T>
  KOKKOS_FORCEINLINE_FUNCTION static bool step(const Vec3<T>* p, const T* params, const T* w, T at, T lam, T& dl,
                                               Vec3<T>* dx) {
    const Vec3<T> v = vector(p, params);
    const T c2 = dot(v, v);
    if (!(c2 > T(1e-300))) {  // C = 0, no gradient (the flat rest state)
      if (!(at > T(0))) return false;
      dl = -lam;
      for (int i = 0; i < arity; ++i) dx[i] = vec3<T>(0, 0, 0);
      return true;
    }
    const T den = at + w[0] * params[0] * params[0] + w[1] * params[1] * params[1] + w[2] * params[2] * params[2] +
                  w[3] * params[3] * params[3];
    if (!(den > T(0))) return false;
    const T c = kmath::sqrt(c2);
    // r = dlambda / C. Without a multiplier yet (every first sweep of a substep) r = -1/den: the
    // corrections then wait on one division only, not on the sqrt before it.
    const T r = lam == T(0) ? T(-1) / den : (-c - at * lam) / (den * c);
    dl = r * c;
    for (int i = 0; i < arity; ++i) dx[i] = (w[i] * params[i] * r) * v;
    return true;
  }
};

}  // namespace splatsim::xpbd
