#pragma once
// Fixed-radius neighbour lists from the shared cell list (kernels/spatial/cell_list.hpp) with
// cells of size >= h / reach, for particles already sorted in cell order (cell c holds the
// indices start(c) .. start(c + 1) - 1): each particle walks the (2 reach + 1)^3 cells around its
// own (reach 2, cells of h/2: 15.6 h^3 of candidates against 27 h^3 for the 27 cells of size h).
// Lists are in increasing index order (cell by cell, in a fixed order), so sums over them do not
// depend on the thread count.
#include "kernels/sph/state.hpp"

namespace splatsim::sph {

// Fills p.nbr and p.nbr_count; returns the largest neighbour count found (the lists keep at
// most nbr.extent(1) entries: a larger return value means the caller must grow nbr and rerun).
template <class Exec, class T, class Device>
int build_neighbours(const Exec& exec, const Particles<T, Device>& p, const spatial::CellGrid<T>& g,
                     const spatial::CellList<Device>& cells, T h, int reach) {
  const auto x = p.x;
  const auto nbr = p.nbr;
  const auto count = p.nbr_count;
  const auto start = cells.start;
  const int cap = static_cast<int>(nbr.extent(1));
  const T h2 = h * h;
  int most = 0;
  Kokkos::parallel_reduce(
      "splatsim::sph::neighbours", Kokkos::RangePolicy<Exec>(exec, 0, p.size()),
      KOKKOS_LAMBDA(const int i, int& m) {
        const T xi = x(i, 0), yi = x(i, 1), zi = x(i, 2);
        const int ci = g.axis_cell(0, xi), cj = g.axis_cell(1, yi), ck = g.axis_cell(2, zi);
        int k = 0;
        for (int a = ci - reach; a <= ci + reach; ++a) {
          if (a < 0 || a >= g.n[0]) continue;
          for (int b = cj - reach; b <= cj + reach; ++b) {
            if (b < 0 || b >= g.n[1]) continue;
            // cells (a, b, ck-reach .. ck+reach) are consecutive in the flat index: one range
            const int c0 = g.flat(a, b, ck - reach > 0 ? ck - reach : 0);
            const int c1 = g.flat(a, b, ck + reach < g.n[2] ? ck + reach : g.n[2] - 1);
            for (int j = start(c0); j < start(c1 + 1); ++j) {
              if (j == i) continue;
              const T dx = xi - x(j, 0), dy = yi - x(j, 1), dz = zi - x(j, 2);
              if (dx * dx + dy * dy + dz * dz < h2) {
                if (k < cap) nbr(i, k) = j;
                ++k;
              }
            }
          }
        }
        count(i) = k < cap ? k : cap;
        if (k > m) m = k;
      },
      Kokkos::Max<int>(most));
  return most;
}

}  // namespace splatsim::sph
