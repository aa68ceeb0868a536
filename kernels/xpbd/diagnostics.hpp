#pragma once
// Guards of the XPBD solver: the first particle with a non-finite position or velocity, and the
// largest strain |C| / l0 over constraints whose C is a length change (Distance::strain_guard).
#include "kernels/xpbd/state.hpp"

namespace splatsim::xpbd {

// Lowest index in [begin, end) with a non-finite x or v, or -1.
template <class Exec, class T, class Device>
int first_nonfinite(const Exec& exec, const Particles<T, Device>& part, int begin, int end) {
  const auto x = part.x;
  const auto v = part.v;
  int first = end;
  Kokkos::parallel_reduce(
      "splatsim::xpbd::first_nonfinite", Kokkos::RangePolicy<Exec>(exec, begin, end),
      KOKKOS_LAMBDA(const int i, int& m) {
        bool ok = true;
        for (int a = 0; a < 3; ++a) ok = ok && kmath::isfinite(x(i, a)) && kmath::isfinite(v(i, a));
        if (!ok && i < m) m = i;
      },
      Kokkos::Min<int>(first));
  return first < end ? first : -1;
}

// The constraint with the largest |C| / l0 (params(c, 0) = l0) and that strain.
template <class C, class Exec, class T, class Device>
void max_strain(const Exec& exec, const ConstraintSet<C, T, Device>& set, const Particles<T, Device>& part, T& strain,
                int& which) {
  using Reducer = Kokkos::MaxLoc<T, int>;
  typename Reducer::value_type result;
  result.val = T(-1);
  result.loc = -1;
  if (set.size() == 0) {
    strain = T(0);
    which = -1;
    return;
  }
  const auto x = part.x;
  const auto idx = set.idx;
  const auto params = set.params;
  Kokkos::parallel_reduce(
      "splatsim::xpbd::max_strain", Kokkos::RangePolicy<Exec>(exec, 0, set.size()),
      KOKKOS_LAMBDA(const int c, typename Reducer::value_type& m) {
        Vec3<T> p[C::arity], g[C::arity];
        T prm[C::num_params];
        for (int k = 0; k < C::arity; ++k) p[k] = load3<T>(x, idx(c, k));
        for (int k = 0; k < C::num_params; ++k) prm[k] = params(c, k);
        T s = kmath::fabs(C::evaluate(p, prm, g)) / params(c, 0);
        if (!(s <= T(1e30))) s = T(1e30);  // non-finite: as large as it gets
        if (s > m.val || (s == m.val && c < m.loc)) {
          m.val = s;
          m.loc = c;
        }
      },
      Reducer(result));
  strain = result.val;
  which = result.loc;
}

}  // namespace splatsim::xpbd
