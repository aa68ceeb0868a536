// Device cell list: counts, starts, each particle's cell, the order sorted by cell and stable
// within a cell (equal to a host reference counting sort, so identical for any thread count),
// clamping of outside and non-finite positions, empty input, sub-ranges, the gather helper and
// a 27-cell neighbour walk against brute force.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "kernels/spatial/cell_list.hpp"
#include "support/test_space.hpp"

using namespace splatsim;
using splatsim::test::TestExecSpace;
using Pos = Kokkos::View<double* [3], TestExecSpace>;
using List = spatial::CellList<splatsim::test::TestDevice>;

namespace {
spatial::CellGrid<double> test_grid() {
  const double origin[3] = {-0.5, 0.25, 1.0};
  const int n[3] = {16, 12, 10};
  return spatial::make_cell_grid(origin, 0.125, n);
}

Pos upload(const std::vector<double>& xyz) {
  Pos x("x", xyz.size() / 3);
  auto h = Kokkos::create_mirror_view(x);
  for (size_t i = 0; i < xyz.size() / 3; ++i)
    for (int a = 0; a < 3; ++a) h(i, a) = xyz[i * 3 + a];
  Kokkos::deep_copy(x, h);
  return x;
}

// Host reference: the cell by plain arithmetic, and a stable counting sort.
int ref_axis(double x, double o, double h, int n) {
  if (!std::isfinite(x)) return x > 0 ? n - 1 : 0;
  const double s = std::floor((x - o) / h);
  return s < 0 ? 0 : (s >= n ? n - 1 : static_cast<int>(s));
}
int ref_cell(const spatial::CellGrid<double>& g, const double* p) {
  int c[3];
  for (int a = 0; a < 3; ++a) c[a] = ref_axis(p[a], g.origin[a], g.h, g.n[a]);
  return (c[0] * g.n[1] + c[1]) * g.n[2] + c[2];
}
struct Ref {
  std::vector<int> cell, count, start, order;
};
Ref reference(const spatial::CellGrid<double>& g, const std::vector<double>& xyz, int begin, int end) {
  Ref r;
  r.count.assign(static_cast<size_t>(g.cells()), 0);
  for (int i = begin; i < end; ++i) {
    r.cell.push_back(ref_cell(g, &xyz[size_t(i) * 3]));
    ++r.count[size_t(r.cell.back())];
  }
  r.start.assign(r.count.size() + 1, 0);
  for (size_t c = 0; c < r.count.size(); ++c) r.start[c + 1] = r.start[c] + r.count[c];
  std::vector<int> cursor(r.start.begin(), r.start.end() - 1);
  r.order.assign(size_t(end - begin), -1);
  for (int i = begin; i < end; ++i) r.order[size_t(cursor[size_t(r.cell[size_t(i - begin)])]++)] = i;
  return r;
}

template <class V>
std::vector<int> to_host(const V& v) {
  auto h = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), v);
  return std::vector<int>(h.data(), h.data() + h.extent(0));
}

void expect_matches_reference(const spatial::CellGrid<double>& g, const std::vector<double>& xyz, int begin, int end) {
  const Pos x = upload(xyz);
  List list;
  spatial::build_cell_list(TestExecSpace(), x, begin, end, g, list);
  const Ref r = reference(g, xyz, begin, end);
  const std::vector<int> cell = to_host(list.cell), count = to_host(list.count), start = to_host(list.start),
                         order = to_host(list.order);
  ASSERT_EQ(list.size(), end - begin);
  ASSERT_EQ(start.size(), size_t(g.cells()) + 1);
  EXPECT_EQ(start.back(), end - begin);  // counts sum to N
  EXPECT_EQ(cell, r.cell);
  EXPECT_EQ(count, r.count);
  EXPECT_EQ(start, r.start);
  // Sorted by cell, and within a cell by original index (stable): checked directly as well as
  // against the reference, so a failure says which property broke.
  for (size_t k = 1; k < order.size(); ++k) {
    const int c0 = cell[size_t(order[k - 1] - begin)], c1 = cell[size_t(order[k] - begin)];
    ASSERT_LE(c0, c1) << "not sorted by cell at " << k;
    if (c0 == c1) {
      ASSERT_LT(order[k - 1], order[k]) << "not stable within cell " << c0;
    }
  }
  EXPECT_EQ(order, r.order);
}

std::vector<double> uniform_points(int n, const spatial::CellGrid<double>& g, unsigned seed) {
  std::mt19937 rng(seed);
  std::vector<double> xyz(size_t(n) * 3);
  for (int i = 0; i < n; ++i)
    for (int a = 0; a < 3; ++a) {
      std::uniform_real_distribution<double> u(g.origin[a], g.origin[a] + g.h * g.n[a]);
      xyz[size_t(i) * 3 + a] = u(rng);
    }
  return xyz;
}
}  // namespace

TEST(CellList, UniformPointsMatchHostCountingSort) {
  const auto g = test_grid();
  const auto xyz = uniform_points(50000, g, 3);  // ~26 per cell
  expect_matches_reference(g, xyz, 0, 50000);
}

TEST(CellList, CrowdedCellsUseTheLargeSegmentSortAndStayStable) {
  // ~20,000 particles in one cell and ~3,300 in another (heap-sort path), the rest spread out.
  const auto g = test_grid();
  std::vector<double> xyz = uniform_points(30000, g, 11);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(0.01, 0.11);
  for (int i = 0; i < 23000; ++i) {
    const double o = i % 7 == 3 ? 0.5 : 0.0;  // interleaved, so both crowded cells get out-of-order slots
    for (int a = 0; a < 3; ++a) xyz[size_t(i) * 3 + a] = g.origin[a] + o + u(rng);
  }
  expect_matches_reference(g, xyz, 0, 30000);
  // The crowded cells really are crowded: (0,0,0) holds the 19,714 points with i % 7 != 3 and
  // (4,4,4) the 3,286 with i % 7 == 3 (plus whatever of the uniform rest falls in).
  const Pos x = upload(xyz);
  List list;
  spatial::build_cell_list(TestExecSpace(), x, g, list);
  const std::vector<int> count = to_host(list.count);
  EXPECT_GE(count[0], 19714);
  EXPECT_LT(count[0], 19714 + 20);
  EXPECT_GE(count[size_t(g.flat(4, 4, 4))], 3286);
}

TEST(CellList, SubRangeOrdersOnlyItsParticles) {
  const auto g = test_grid();
  const auto xyz = uniform_points(9000, g, 21);
  expect_matches_reference(g, xyz, 1234, 7001);
}

TEST(CellList, OutsideAndNonFinitePositionsClampToBorderCells) {
  const auto g = test_grid();
  const double inf = std::numeric_limits<double>::infinity(), nan = std::numeric_limits<double>::quiet_NaN();
  // x far below, y far above, z inside / NaN / +-inf / 1e300 / just below the top face.
  const double top = g.origin[2] + g.h * g.n[2];
  const std::vector<double> xyz = {-1e300, 1e300, 1.3,          nan, nan,  nan,  inf,  -inf, 2.0,
                                   -5.0,   0.3,   std::nextafter(top, 0.0), 1e300, -1e300, 1e300,
                                   0.0,    0.5,   top,         -0.5, 0.25, 1.0};
  const Pos x = upload(xyz);
  List list;
  spatial::build_cell_list(TestExecSpace(), x, g, list);
  const std::vector<int> cell = to_host(list.cell);
  const auto flat = [&](int i, int j, int k) { return (i * g.n[1] + j) * g.n[2] + k; };
  EXPECT_EQ(cell[0], flat(0, 11, 2));   // (1.3 - 1) / 0.125 = 2.4
  EXPECT_EQ(cell[1], flat(0, 0, 0));    // NaN -> 0 on every axis
  EXPECT_EQ(cell[2], flat(15, 0, 8));
  EXPECT_EQ(cell[3], flat(0, 0, 9));    // just below the top face stays in the last cell
  EXPECT_EQ(cell[4], flat(15, 0, 9));
  EXPECT_EQ(cell[5], flat(4, 2, 9));    // on the top face: clamped into the last cell
  EXPECT_EQ(cell[6], flat(0, 0, 0));    // the origin itself
  for (int c : cell) {
    EXPECT_GE(c, 0);
    EXPECT_LT(c, g.cells());
  }
  EXPECT_EQ(to_host(list.start).back(), 7);
}

TEST(CellList, EmptyInputGivesZeroCounts) {
  const auto g = test_grid();
  Pos x("x", 0);
  List list;
  spatial::build_cell_list(TestExecSpace(), x, g, list);
  EXPECT_EQ(list.size(), 0);
  EXPECT_EQ(list.order.extent(0), 0u);
  const std::vector<int> count = to_host(list.count), start = to_host(list.start);
  ASSERT_EQ(start.size(), size_t(g.cells()) + 1);
  for (int c : count) EXPECT_EQ(c, 0);
  for (int s : start) EXPECT_EQ(s, 0);
}

TEST(CellList, RebuildAfterMovingReusesViewsAndMatches) {
  const auto g = test_grid();
  List list;
  const Pos x1 = upload(uniform_points(4000, g, 1));
  spatial::build_cell_list(TestExecSpace(), x1, g, list);
  const int* order_data = list.order.data();
  const auto xyz2 = uniform_points(4000, g, 2);
  const Pos x2 = upload(xyz2);
  spatial::build_cell_list(TestExecSpace(), x2, g, list);
  EXPECT_EQ(list.order.data(), order_data);  // no reallocation for the same sizes
  EXPECT_EQ(to_host(list.order), reference(g, xyz2, 0, 4000).order);
}

// nvcc: an extended __host__ __device__ lambda may not sit in a gtest TestBody (private), so
// the device loops of these tests live in free functions.
namespace {
void fill_ranks(const Kokkos::View<double*, TestExecSpace>& a, const Kokkos::View<double* [3], TestExecSpace>& b,
                const Kokkos::View<float* [3][3], TestExecSpace>& c) {
  const int n = int(a.extent(0));
  Kokkos::parallel_for(
      Kokkos::RangePolicy<TestExecSpace>(0, n), KOKKOS_LAMBDA(const int i) {
        a(i) = i;
        for (int r = 0; r < 3; ++r) {
          b(i, r) = 10 * i + r;
          for (int s = 0; s < 3; ++s) c(i, r, s) = float(100 * i + 10 * r + s);
        }
      });
}

template <class G, class I>
void count_neighbours(const Pos& x, const G& g, const I& order, const I& start, double h2,
                      const Kokkos::View<int*, TestExecSpace>& found) {
  const int n = int(x.extent(0));
  Kokkos::parallel_for(
      Kokkos::RangePolicy<TestExecSpace>(0, n), KOKKOS_LAMBDA(const int p) {
        const int ci = g.axis_cell(0, x(p, 0)), cj = g.axis_cell(1, x(p, 1)), ck = g.axis_cell(2, x(p, 2));
        int m = 0;
        for (int i = ci - 1; i <= ci + 1; ++i)
          for (int j = cj - 1; j <= cj + 1; ++j)
            for (int k = ck - 1; k <= ck + 1; ++k) {
              if (i < 0 || j < 0 || k < 0 || i >= g.n[0] || j >= g.n[1] || k >= g.n[2]) continue;
              const int c = g.flat(i, j, k);
              for (int s = start(c); s < start(c + 1); ++s) {
                const int q = order(s);
                double d2 = 0;
                for (int a = 0; a < 3; ++a) d2 += (x(q, a) - x(p, a)) * (x(q, a) - x(p, a));
                m += (q != p && d2 < h2);
              }
            }
        found(p) = m;
      });
}

void sort_on_device(const Kokkos::View<int*, TestExecSpace>& a, int m) {
  Kokkos::parallel_for(
      Kokkos::RangePolicy<TestExecSpace>(0, 1), KOKKOS_LAMBDA(const int) { spatial::detail::sort_ints(a.data(), m); });
}
}  // namespace

TEST(CellList, ApplyPermutationGathersRanksOneToThreeWithOffset) {
  const int n = 100, off = 10, m = 60;
  Kokkos::View<int*, TestExecSpace> perm("perm", m);
  auto hp = Kokkos::create_mirror_view(perm);
  for (int k = 0; k < m; ++k) hp(k) = off + (k * 37) % m;  // a permutation of [10, 70)
  Kokkos::deep_copy(perm, hp);
  Kokkos::View<double*, TestExecSpace> a("a", n);
  Kokkos::View<double* [3], TestExecSpace> b("b", n);
  Kokkos::View<float* [3][3], TestExecSpace> c("c", n);
  fill_ranks(a, b, c);
  spatial::apply_permutation(TestExecSpace(), perm, a, off);
  spatial::apply_permutation(TestExecSpace(), perm, b, off);
  decltype(c) scratch("scratch", n);
  spatial::apply_permutation(TestExecSpace(), perm, c, scratch, off);
  auto ha = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), a);
  auto hb = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), b);
  auto hc = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), c);
  for (int i = 0; i < n; ++i) {
    const int src = (i >= off && i < off + m) ? hp(i - off) : i;  // rows outside the range untouched
    EXPECT_EQ(ha(i), src);
    for (int r = 0; r < 3; ++r) {
      EXPECT_EQ(hb(i, r), 10 * src + r);
      for (int s = 0; s < 3; ++s) EXPECT_EQ(hc(i, r, s), float(100 * src + 10 * r + s));
    }
  }
}

TEST(CellList, TwentySevenCellWalkFindsEveryNeighbourWithinOneCell) {
  // What SPH / PBF will do: neighbours within h of each particle through the 27 cells around it.
  const auto g = test_grid();
  const int n = 3000;
  const auto xyz = uniform_points(n, g, 9);
  const Pos x = upload(xyz);
  List list;
  spatial::build_cell_list(TestExecSpace(), x, g, list);
  Kokkos::View<int*, TestExecSpace> found("found", n);
  const auto order = list.order;
  const auto start = list.start;
  const double h2 = g.h * g.h;
  count_neighbours(x, g, order, start, h2, found);
  const std::vector<int> got = to_host(found);
  long total = 0;
  for (int p = 0; p < n; ++p) {
    int m = 0;
    for (int q = 0; q < n; ++q) {
      double d2 = 0;
      for (int a = 0; a < 3; ++a) d2 += std::pow(xyz[size_t(q) * 3 + a] - xyz[size_t(p) * 3 + a], 2);
      m += (q != p && d2 < h2);
    }
    ASSERT_EQ(got[size_t(p)], m) << "particle " << p;
    total += m;
  }
  EXPECT_GT(total, n);  // the walk had neighbours to find
}

TEST(CellList, SegmentSortOrdersSmallAndLargeSegments) {
  // The fix-up sort alone (insertion below 33 elements, heap sort above), on reversed and
  // scrambled segments: what makes the order independent of atomic placement order.
  const int sizes[] = {0, 1, 2, 31, 32, 33, 100, 1000};
  for (int m : sizes) {
    Kokkos::View<int*, TestExecSpace> a("a", m);
    auto h = Kokkos::create_mirror_view(a);
    for (int i = 0; i < m; ++i) h(i) = (i % 2) ? m - i : (i * 7919) % (m + 13) + 5 * m;
    Kokkos::deep_copy(a, h);
    std::vector<int> expect(h.data(), h.data() + m);
    std::sort(expect.begin(), expect.end());
    sort_on_device(a, m);
    EXPECT_EQ(to_host(a), expect) << "m = " << m;
  }
}
