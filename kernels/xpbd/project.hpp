#pragma once
// The XPBD update of one constraint (SPEC 5.3; Macklin, Mueller & Chentanez 2016):
//   dlambda = (-C(x) - alpha~ lambda) / (sum_i w_i |grad_i C|^2 + alpha~),  alpha~ = alpha / h^2,
//   x_i += w_i grad_i C dlambda,  lambda += dlambda,
// for any constraint type C that supplies evaluate(p, params, grad) -> C (distance.hpp,
// dihedral_bending.hpp, attachment.hpp, ...). `accumulate` = false is plain PBD: lambda is taken
// as zero at every projection, so alpha acts as a stiffness per iteration,
// k = sum w |grad C|^2 / (sum w |grad C|^2 + alpha~), and the result depends on the iteration count.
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

template <class C, class T, class XV, class IV, class PV>
KOKKOS_INLINE_FUNCTION void gather(const XV& x, const IV& idx, const PV& params, int c, Vec3<T>* p, T* prm) {
  for (int k = 0; k < C::arity; ++k) p[k] = load3<T>(x, idx(c, k));
  for (int k = 0; k < C::num_params; ++k) prm[k] = params(c, k);
}

// dlambda of constraint c and its gradients (g); returns false when nothing moves.
template <class C, class T, class WV, class IV>
KOKKOS_INLINE_FUNCTION bool xpbd_step(const Vec3<T>* p, const T* prm, const WV& w, const IV& idx, int c, T alpha_tilde,
                                      T lambda, Vec3<T>* g, T& dlambda) {
  const T value = C::evaluate(p, prm, g);
  T den = alpha_tilde;
  for (int k = 0; k < C::arity; ++k) den += w(idx(c, k)) * dot(g[k], g[k]);
  if (!(den > T(0))) return false;
  dlambda = (-value - alpha_tilde * lambda) / den;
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
        Vec3<T> p[C::arity], g[C::arity];
        T prm[C::num_params];
        gather<C, T>(x, idx, params, c, p, prm);
        const T alpha_tilde = compliance(c) * inv_h2;
        const T lam = accumulate ? lambda(c) : T(0);
        T dl = T(0);
        if (!xpbd_step<C, T>(p, prm, w, idx, c, alpha_tilde, lam, g, dl)) return;
        lambda(c) = lam + dl;
        for (int k = 0; k < C::arity; ++k) {
          const int i = idx(c, k);
          if (!(w(i) > T(0))) continue;  // kinematic: never written (colours may share such particles)
          const T s = w(i) * dl;
          for (int a = 0; a < 3; ++a) x(i, a) += s * g[k][a];
        }
      });
}

template <class C, class Exec, class T, class Device>
void project_jacobi(const Exec& exec, const ConstraintSet<C, T, Device>& set, const Particles<T, Device>& part,
                    const Kokkos::View<T* [3], Device>& dx, T inv_h2, bool accumulate) {
  if (set.size() == 0) return;
  const auto x = part.x;
  const auto w = part.w;
  const auto idx = set.idx;
  const auto params = set.params;
  const auto compliance = set.compliance;
  const auto lambda = set.lambda;
  Kokkos::parallel_for(
      "splatsim::xpbd::project_jacobi", Kokkos::RangePolicy<Exec>(exec, 0, set.size()), KOKKOS_LAMBDA(const int c) {
        Vec3<T> p[C::arity], g[C::arity];
        T prm[C::num_params];
        gather<C, T>(x, idx, params, c, p, prm);
        const T alpha_tilde = compliance(c) * inv_h2;
        const T lam = accumulate ? lambda(c) : T(0);
        T dl = T(0);
        if (!xpbd_step<C, T>(p, prm, w, idx, c, alpha_tilde, lam, g, dl)) return;
        lambda(c) = lam + dl;
        for (int k = 0; k < C::arity; ++k) {
          const int i = idx(c, k);
          const T s = w(i) * dl;
          for (int a = 0; a < 3; ++a) Kokkos::atomic_add(&dx(i, a), s * g[k][a]);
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
