#pragma once
// Device cell list / particle binning on a uniform grid: per particle its cell, per cell its
// count and start offset, and the permutation that lists particles cell by cell (cell 0 first,
// within a cell in increasing original index). A counting sort on the device, no host round
// trip: keys and counts (integer atomics, order-free), an exclusive parallel_scan for the
// starts, placement by atomic fetch-add into each cell's segment, then a fix-up sort of each
// segment by original index. The fix-up makes the result a pure function of the positions
// (identical for any thread count and on GPUs) and the sort stable.
//
// Kokkos' BinSort (Kokkos_Sort.hpp, 3.4 and 4.x) places by atomic order too and, with
// sort_within_bins, orders a bin by key value rather than by index, so equal keys are not
// stable; it also sorts the data in place rather than returning the cell offsets a neighbour
// walk needs. Hence this small counting sort, written against the Kokkos API common to 3.4-4.x.
//
// Neighbour walk (SPH, PBF): for a particle in cell (i, j, k) visit the 27 cells around it;
// the members of cell c are order(start(c)) .. order(start(c) + count(c) - 1).
#include "backends/kokkos_compat.hpp"

namespace splatsim::spatial {

// A uniform grid of cells: cell (i, j, k) covers origin + h [i, i+1) x [j, j+1) x [k, k+1).
// Positions outside (and non-finite ones) fall into the nearest border cell. Copied by value
// into kernels; n[a] >= 1 and n[0] n[1] n[2] must fit an int.
template <class T>
struct CellGrid {
  T origin[3];
  T h;      // cell size
  T inv_h;  // 1 / h
  int n[3];  // cells per axis
  KOKKOS_INLINE_FUNCTION int cells() const { return n[0] * n[1] * n[2]; }
  KOKKOS_INLINE_FUNCTION int flat(int i, int j, int k) const { return (i * n[1] + j) * n[2] + k; }
  // Clamped cell coordinate along axis a (NaN -> 0, +inf -> n-1): compared in floating point
  // before any conversion, so a huge or non-finite coordinate never reaches an int cast.
  KOKKOS_INLINE_FUNCTION int axis_cell(int a, T x) const {
    const T s = (x - origin[a]) * inv_h;
    if (!(s >= T(0))) return 0;
    if (!(s < T(n[a]))) return n[a] - 1;
    const int c = static_cast<int>(s);
    return c < n[a] ? c : n[a] - 1;  // s just below n[a] can round up
  }
  KOKKOS_INLINE_FUNCTION int cell_of(T x, T y, T z) const { return flat(axis_cell(0, x), axis_cell(1, y), axis_cell(2, z)); }
};

template <class T>
CellGrid<T> make_cell_grid(const T origin[3], T h, const int n[3]) {
  CellGrid<T> g;
  for (int a = 0; a < 3; ++a) {
    g.origin[a] = origin[a];
    g.n[a] = n[a];
  }
  g.h = h;
  g.inv_h = T(1) / h;
  return g;
}

// The binning of the particles [begin, end) of a position View. Views are (re)allocated by
// build_cell_list when their sizes change and reused otherwise.
template <class Device>
struct CellList {
  Kokkos::View<int*, Device> cell;   // per particle (index p - begin): its cell
  Kokkos::View<int*, Device> count;  // per cell: particles in it
  Kokkos::View<int*, Device> start;  // per cell + 1: exclusive scan of count; start(cells) = end - begin
  Kokkos::View<int*, Device> order;  // k-th particle in cell order: its index in [begin, end)
  int begin = 0, end = 0;
  int size() const { return end - begin; }
};

namespace detail {
KOKKOS_INLINE_FUNCTION void sift_down(int* h, int root, int len) {
  while (2 * root + 1 < len) {
    int child = 2 * root + 1;
    if (child + 1 < len && h[child] < h[child + 1]) ++child;
    if (!(h[root] < h[child])) return;
    const int t = h[root];
    h[root] = h[child];
    h[child] = t;
    root = child;
  }
}

// Sorts a[0..m) ascending (distinct ints): insertion sort for the usual few particles of a
// cell, heap sort (O(m log m), in place, no recursion) for crowded cells.
KOKKOS_INLINE_FUNCTION void sort_ints(int* a, int m) {
  if (m <= 32) {
    for (int i = 1; i < m; ++i) {
      const int v = a[i];
      int j = i - 1;
      while (j >= 0 && a[j] > v) {
        a[j + 1] = a[j];
        --j;
      }
      a[j + 1] = v;
    }
    return;
  }
  for (int r = m / 2 - 1; r >= 0; --r) sift_down(a, r, m);
  for (int len = m - 1; len > 0; --len) {
    const int t = a[0];
    a[0] = a[len];
    a[len] = t;
    sift_down(a, 0, len);
  }
}

template <class View>
void ensure_size(View& v, const char* label, int n) {  // host side: (re)allocates without initialising
  if (v.data() == nullptr || static_cast<int>(v.extent(0)) != n)
    v = View(Kokkos::ViewAllocateWithoutInitializing(label), static_cast<size_t>(n));
}
}  // namespace detail

// Bins the particles [begin, end) of x (a View<T*[3]> of any layout, accessible from Exec). Afterwards list.order is a permutation of [begin, end)
// sorted by (cell, index); list.cell(p - begin) is particle p's cell.
template <class Exec, class XView, class T, class Device>
void build_cell_list(const Exec& exec, const XView& x, int begin, int end,
                     const CellGrid<T>& g, CellList<Device>& list) {
  const int n = end > begin ? end - begin : 0;
  const int cells = g.cells();
  list.begin = begin;
  list.end = begin + n;
  detail::ensure_size(list.cell, "splatsim::spatial::cell", n);
  detail::ensure_size(list.order, "splatsim::spatial::order", n);
  detail::ensure_size(list.count, "splatsim::spatial::count", cells);
  detail::ensure_size(list.start, "splatsim::spatial::start", cells + 1);
  const auto cell = list.cell;
  const auto count = list.count;
  const auto start = list.start;
  const auto order = list.order;
  using Policy = Kokkos::RangePolicy<Exec>;
  Kokkos::deep_copy(exec, count, 0);
  Kokkos::parallel_for(
      "splatsim::spatial::cell_keys", Policy(exec, 0, n), KOKKOS_LAMBDA(const int i) {
        const int c = g.cell_of(x(begin + i, 0), x(begin + i, 1), x(begin + i, 2));
        cell(i) = c;
        Kokkos::atomic_add(&count(c), 1);
      });
  Kokkos::parallel_scan(
      "splatsim::spatial::cell_start", Policy(exec, 0, cells + 1),
      KOKKOS_LAMBDA(const int c, int& sum, const bool final) {
        if (final) start(c) = sum;
        if (c < cells) sum += count(c);
      });
  // Placement: count is reused as each cell's fill cursor (counted back up to its value).
  Kokkos::deep_copy(exec, count, 0);
  Kokkos::parallel_for(
      "splatsim::spatial::cell_place", Policy(exec, 0, n), KOKKOS_LAMBDA(const int i) {
        const int c = cell(i);
        order(start(c) + Kokkos::atomic_fetch_add(&count(c), 1)) = begin + i;
      });
  // Fix-up: which slot a particle got depends on thread timing; sorting each cell's segment by
  // index makes the order unique. Already sorted segments cost one pass.
  Kokkos::parallel_for(
      "splatsim::spatial::cell_fixup", Policy(exec, 0, cells), KOKKOS_LAMBDA(const int c) {
        const int m = count(c);
        if (m > 1) detail::sort_ints(&order(start(c)), m);
      });
}

template <class Exec, class XView, class T, class Device>
void build_cell_list(const Exec& exec, const XView& x, const CellGrid<T>& g,
                     CellList<Device>& list) {
  build_cell_list(exec, x, 0, static_cast<int>(x.extent(0)), g, list);
}

// Gathers v into the order perm (entry k of the result is v(perm(k)), the rest of each row
// too) through scratch, then copies it back, so every handle to v sees the new order. perm may
// cover a sub-range [offset, offset + perm.extent(0)) of v's rows, with indices in that range.
// Views of rank 1-3; scratch has v's type and extents (it is overwritten).
template <class Exec, class PermView, class View>
void apply_permutation(const Exec& exec, const PermView& perm, const View& v, const View& scratch, int offset = 0) {
  static_assert(View::rank >= 1 && View::rank <= 3, "apply_permutation: views of rank 1 to 3");
  const int n = static_cast<int>(perm.extent(0));
  const int e1 = View::rank >= 2 ? static_cast<int>(v.extent(1)) : 1;
  const int e2 = View::rank >= 3 ? static_cast<int>(v.extent(2)) : 1;
  Kokkos::parallel_for(
      "splatsim::spatial::gather", Kokkos::RangePolicy<Exec>(exec, 0, n), KOKKOS_LAMBDA(const int k) {
        const int src = perm(k);
        const int dst = offset + k;
        // Everything is captured here, outside the if constexpr: nvcc rejects an extended
        // lambda that first captures a variable inside one.
        const View& in = v;
        const View& out = scratch;
        const int m1 = e1, m2 = e2;
        (void)m1;
        (void)m2;
        if constexpr (View::rank == 1) {
          out(dst) = in(src);
        } else if constexpr (View::rank == 2) {
          for (int a = 0; a < m1; ++a) out(dst, a) = in(src, a);
        } else {
          for (int a = 0; a < m1; ++a)
            for (int b = 0; b < m2; ++b) out(dst, a, b) = in(src, a, b);
        }
      });
  Kokkos::parallel_for(
      "splatsim::spatial::scatter_back", Kokkos::RangePolicy<Exec>(exec, offset, offset + n), KOKKOS_LAMBDA(const int p) {
        const View& out = v;  // captured outside the if constexpr (see above)
        const View& in = scratch;
        const int m1 = e1, m2 = e2;
        (void)m1;
        (void)m2;
        if constexpr (View::rank == 1) {
          out(p) = in(p);
        } else if constexpr (View::rank == 2) {
          for (int a = 0; a < m1; ++a) out(p, a) = in(p, a);
        } else {
          for (int a = 0; a < m1; ++a)
            for (int b = 0; b < m2; ++b) out(p, a, b) = in(p, a, b);
        }
      });
}

// The same with a scratch View allocated for the call.
template <class Exec, class PermView, class View>
void apply_permutation(const Exec& exec, const PermView& perm, const View& v, int offset = 0) {
  using Managed = Kokkos::View<typename View::data_type, typename View::array_layout, typename View::device_type>;
  const Managed scratch(Kokkos::view_alloc(Kokkos::WithoutInitializing, "splatsim::spatial::permute_scratch"), v.layout());
  apply_permutation(exec, perm, Managed(v), scratch, offset);
}

}  // namespace splatsim::spatial
