#pragma once
// The XPBD update of one constraint (SPEC 5.3; Macklin, Mueller & Chentanez 2016):
//   dlambda = (-C(x) - alpha~ lambda) / (sum_i w_i |grad_i C|^2 + alpha~),  alpha~ = alpha / h^2,
//   x_i += w_i grad_i C dlambda,  lambda += dlambda,
// for any constraint type C that supplies evaluate(p, params, grad) -> C (distance.hpp,
// dihedral_bending.hpp, attachment.hpp, tet_volume.hpp), or two rows solved together
// (evaluate_rows: neo_hookean.hpp). `accumulate` = false takes lambda as zero: the first sweep
// of a substep (so lambda needs no reset pass) and every sweep of plain PBD, where alpha acts as a
// stiffness per iteration, k = sum w |grad C|^2 / (sum w |grad C|^2 + alpha~), and the result
// depends on the iteration count.
//
// Two parallel sweeps over a constraint set:
//  - project_colour: Gauss-Seidel over one colour [begin, end) (constraints of a colour share no
//    particle, so positions are updated in place without races; the result does not depend on
//    the thread count);
//  - project_jacobi: every constraint from the same positions, corrections summed with atomics
//    into dx and averaged by the number of constraints per particle in apply_jacobi (Macklin et
//    al. 2014, omega = 1); floating-point atomics make the sum's order, and its last bits, vary.
#include "kernels/xpbd/state.hpp"

namespace splatsim::xpbd {

// C::fused_step: the type supplies step(p, params, w, alpha~, lambda, dlambda, dx), the update below
// computed its own cheaper way (distance.hpp, dihedral_bending.hpp: one division, no gradients formed).
template <class C, class = void>
struct has_fused_step {
  static constexpr bool value = false;
};
template <class C>
struct has_fused_step<C, decltype(void(C::fused_step))> {
  static constexpr bool value = C::fused_step;
};

template <class C, class T, class XV, class IV, class PV>
KOKKOS_INLINE_FUNCTION void gather(const XV& x, const IV& idx, const PV& params, int c, Vec3<T>* p, T* prm) {
  for (int k = 0; k < C::arity; ++k) p[k] = load3<T>(x, idx(c, k));
  for (int k = 0; k < C::num_params; ++k) prm[k] = params(c, k);
}

// The XPBD corrections dx[k] (already times w_k) of constraint c, and its lambdas updated.
// C::rows == 1: evaluate(p, params, grad) -> C; C::rows == 2: evaluate_rows(p, params, C[2],
// grad[2][arity]), both rows solved together (the 2 x 2 system of the linearised constraints).
// Returns false when nothing moves.
template <class C, class T, class XV, class WV, class IV, class PV, class CV, class LV>
KOKKOS_INLINE_FUNCTION bool corrections(const XV& x, const WV& w, const IV& idx, const PV& params, const CV& compliance,
                                        const LV& lambda, int c, T inv_h2, bool accumulate, Vec3<T>* dx) {
  Vec3<T> p[C::arity];
  T prm[C::num_params];
  gather<C, T>(x, idx, params, c, p, prm);
  T wi[C::arity];
  for (int k = 0; k < C::arity; ++k) wi[k] = w(idx(c, k));
  if constexpr (has_fused_step<C>::value) {
    const T lam = accumulate ? lambda(c, 0) : T(0);
    T dl;
    if (!C::step(p, prm, wi, compliance(c, 0) * inv_h2, lam, dl, dx)) return false;
    lambda(c, 0) = lam + dl;
  } else if constexpr (C::rows == 1) {
    Vec3<T> g[C::arity];
    const T value = C::evaluate(p, prm, g);
    const T at = compliance(c, 0) * inv_h2;
    const T lam = accumulate ? lambda(c, 0) : T(0);
    T den = at;
    for (int k = 0; k < C::arity; ++k) den += wi[k] * dot(g[k], g[k]);
    if (!(den > T(0))) return false;
    const T dl = (-value - at * lam) / den;
    lambda(c, 0) = lam + dl;
    for (int k = 0; k < C::arity; ++k) dx[k] = (wi[k] * dl) * g[k];
  } else {
    Vec3<T> g[2][C::arity];
    T value[2];
    C::evaluate_rows(p, prm, value, g);
    const T at0 = compliance(c, 0) * inv_h2, at1 = compliance(c, 1) * inv_h2;
    const T l0 = accumulate ? lambda(c, 0) : T(0), l1 = accumulate ? lambda(c, 1) : T(0);
    T a00 = at0, a11 = at1, a01 = T(0);
    for (int k = 0; k < C::arity; ++k) {
      a00 += wi[k] * dot(g[0][k], g[0][k]);
      a11 += wi[k] * dot(g[1][k], g[1][k]);
      a01 += wi[k] * dot(g[0][k], g[1][k]);
    }
    const T b0 = -value[0] - at0 * l0, b1 = -value[1] - at1 * l1;
    const T det = a00 * a11 - a01 * a01;
    if (!(det > T(1e-300)) || !(a00 > T(0))) return false;
    const T d0 = (b0 * a11 - a01 * b1) / det, d1 = (a00 * b1 - a01 * b0) / det;
    lambda(c, 0) = l0 + d0;
    lambda(c, 1) = l1 + d1;
    for (int k = 0; k < C::arity; ++k) dx[k] = wi[k] * (d0 * g[0][k] + d1 * g[1][k]);
  }
  return true;
}

template <class C, class Exec, class T, class Device>
void project_colour(const Exec& exec, const ConstraintSet<C, T, Device>& set, const Particles<T, Device>& part, int begin,
                    int end, T inv_h2, bool accumulate) {
  if (end <= begin) return;
  const auto x = part.x;
  const auto w = part.w;
  const auto idx = set.idx;
  const auto params = set.params;
  const auto compliance = set.compliance;
  const auto lambda = set.lambda;
  Kokkos::parallel_for(
      "splatsim::xpbd::project_colour", Kokkos::RangePolicy<Exec>(exec, begin, end), KOKKOS_LAMBDA(const int c) {
        Vec3<T> dx[C::arity];
        if (!corrections<C, T>(x, w, idx, params, compliance, lambda, c, inv_h2, accumulate, dx)) return;
        for (int k = 0; k < C::arity; ++k) {
          const int i = idx(c, k);
          if (!(w(i) > T(0))) continue;  // kinematic: never written (colours may share such particles)
          for (int a = 0; a < 3; ++a) x(i, a) += dx[k][a];
        }
      });
}

template <class C, class Exec, class T, class Device>
void project_jacobi(const Exec& exec, const ConstraintSet<C, T, Device>& set, const Particles<T, Device>& part,
                    const Kokkos::View<T* [3], Device>& dxsum, T inv_h2, bool accumulate) {
  if (set.size() == 0) return;
  const auto x = part.x;
  const auto w = part.w;
  const auto idx = set.idx;
  const auto params = set.params;
  const auto compliance = set.compliance;
  const auto lambda = set.lambda;
  Kokkos::parallel_for(
      "splatsim::xpbd::project_jacobi", Kokkos::RangePolicy<Exec>(exec, 0, set.size()), KOKKOS_LAMBDA(const int c) {
        Vec3<T> dx[C::arity];
        if (!corrections<C, T>(x, w, idx, params, compliance, lambda, c, inv_h2, accumulate, dx)) return;
        for (int k = 0; k < C::arity; ++k) {
          const int i = idx(c, k);
          if (!(w(i) > T(0))) continue;
          for (int a = 0; a < 3; ++a) Kokkos::atomic_add(&dxsum(i, a), dx[k][a]);
        }
      });
}

// x += dx / count (count: constraints acting on the particle, fixed at setup), then dx = 0.
template <class Exec, class T, class Device>
void apply_jacobi(const Exec& exec, const Particles<T, Device>& part, const Kokkos::View<T* [3], Device>& dx,
                  const Kokkos::View<T*, Device>& inv_count) {
  const auto x = part.x;
  Kokkos::parallel_for(
      "splatsim::xpbd::apply_jacobi", Kokkos::RangePolicy<Exec>(exec, 0, part.size()), KOKKOS_LAMBDA(const int i) {
        for (int a = 0; a < 3; ++a) {
          x(i, a) += dx(i, a) * inv_count(i);
          dx(i, a) = T(0);
        }
      });
}

}  // namespace splatsim::xpbd
