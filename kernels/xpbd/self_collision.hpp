#pragma once
// Cloth self-collision, particle against particle through the shared cell list
// (kernels/spatial/cell_list.hpp): two self-colliding particles i, j closer than
// d = (r_i + r_j) / 2 (their objects' thickness) are pushed apart along x_i - x_j, each by its
// share w_i / (w_i + w_j) of the overlap; pairs already closer than d at rest (mesh neighbours,
// held by their constraints) are skipped. Every particle reads the others from a snapshot and
// writes only itself (Jacobi), so there is no race and the result does not depend on the
// thread count. A particle can pass between two of the other sheet's particles when the mesh
// spacing exceeds the thickness: choose thickness >= spacing for watertight self-contact.
#include "kernels/spatial/cell_list.hpp"
#include "kernels/xpbd/state.hpp"

namespace splatsim::xpbd {

// Bounding box of x (3 MinMax reductions).
template <class Exec, class T, class Device>
void bounding_box(const Exec& exec, const Kokkos::View<T* [3], Device>& x, T lo[3], T hi[3]) {
  for (int a = 0; a < 3; ++a) {
    typename Kokkos::MinMax<T>::value_type r;
    Kokkos::parallel_reduce(
        "splatsim::xpbd::bounding_box", Kokkos::RangePolicy<Exec>(exec, 0, static_cast<int>(x.extent(0))),
        KOKKOS_LAMBDA(const int i, typename Kokkos::MinMax<T>::value_type& m) {
          const T v = x(i, a);
          if (v < m.min_val) m.min_val = v;
          if (v > m.max_val) m.max_val = v;
        },
        Kokkos::MinMax<T>(r));
    lo[a] = r.min_val;
    hi[a] = r.max_val;
  }
}

template <class Exec, class T, class Device>
void self_collide(const Exec& exec, const Particles<T, Device>& part, const Kokkos::View<T* [3], Device>& rest,
                  const Kokkos::View<int*, Device>& self, const Kokkos::View<T* [3], Device>& snap,
                  const spatial::CellList<Device>& list, const spatial::CellGrid<T>& g) {
  const auto x = part.x;
  const auto w = part.w;
  const auto r = part.radius;
  const auto start = list.start;
  const auto order = list.order;
  Kokkos::parallel_for(
      "splatsim::xpbd::self_collide", Kokkos::RangePolicy<Exec>(exec, 0, part.size()), KOKKOS_LAMBDA(const int i) {
        if (!self(i) || !(w(i) > T(0))) return;
        const T xi[3] = {snap(i, 0), snap(i, 1), snap(i, 2)};
        int c[3];
        for (int a = 0; a < 3; ++a) c[a] = g.axis_cell(a, xi[a]);
        T corr[3] = {T(0), T(0), T(0)};
        for (int di = -1; di <= 1; ++di)
          for (int dj = -1; dj <= 1; ++dj)
            for (int dk = -1; dk <= 1; ++dk) {
              const int ci = c[0] + di, cj = c[1] + dj, ck = c[2] + dk;
              if (ci < 0 || cj < 0 || ck < 0 || ci >= g.n[0] || cj >= g.n[1] || ck >= g.n[2]) continue;
              const int cell = g.flat(ci, cj, ck);
              for (int s = start(cell); s < start(cell + 1); ++s) {
                const int j = order(s);
                if (j == i || !self(j)) continue;
                const T dmin = T(0.5) * (r(i) + r(j));
                T d[3], d2 = T(0), rest2 = T(0);
                for (int a = 0; a < 3; ++a) {
                  d[a] = xi[a] - snap(j, a);
                  d2 += d[a] * d[a];
                  const T e = rest(i, a) - rest(j, a);
                  rest2 += e * e;
                }
                if (!(d2 < dmin * dmin) || !(d2 > T(0)) || rest2 < dmin * dmin) continue;
                const T len = kmath::sqrt(d2);
                const T share = w(i) / (w(i) + w(j));
                for (int a = 0; a < 3; ++a) corr[a] += share * (dmin - len) * d[a] / len;
              }
            }
        for (int a = 0; a < 3; ++a) x(i, a) = xi[a] + corr[a];
      });
}

}  // namespace splatsim::xpbd
