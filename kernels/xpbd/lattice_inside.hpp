#pragma once
// Which cells of a lattice have their centre inside a solid given by its SDF (negative inside):
// how a closed mesh is cut out of a tet lattice. Cell (i, j, k) of n[0] x n[1] x n[2] cells with
// corner lo and spacing h[a] is flagged at (i n[1] + j) n[2] + k.
#include "backends/kokkos_compat.hpp"

namespace splatsim::xpbd {

template <class Exec, class T, class Sampler, class Device>
void lattice_cells_inside(const Exec& exec, const Sampler& sdf, const T lo[3], const T h[3], const int n[3],
                          const Kokkos::View<unsigned char*, Device>& inside) {
  using S = typename Sampler::value_type;
  const T l0 = lo[0], l1 = lo[1], l2 = lo[2], h0 = h[0], h1 = h[1], h2 = h[2];
  const int n1 = n[1], n2 = n[2];
  Kokkos::parallel_for(
      "splatsim::xpbd::lattice_cells_inside", Kokkos::RangePolicy<Exec>(exec, 0, n[0] * n[1] * n[2]),
      KOKKOS_LAMBDA(const int c) {
        const int i = c / (n1 * n2), j = (c / n2) % n1, k = c % n2;
        const S p[3] = {S(l0 + (T(i) + T(0.5)) * h0), S(l1 + (T(j) + T(0.5)) * h1), S(l2 + (T(k) + T(0.5)) * h2)};
        inside(c) = sdf.distance(p) < S(0) ? 1 : 0;
      });
}

}  // namespace splatsim::xpbd
