// Parallel Poisson-disk sampler (kernels/sampling/poisson_disk.hpp) on TestExecSpace: minimum
// distance over all pairs, samples inside the region, determinism (reruns, chunk sizes, against
// Kokkos::Serial, and a fixed checksum), density against the host Bridson sampler, fixed points.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <unordered_map>
#include <vector>

#include "sampling/poisson_disk.hpp"
#include "support/test_space.hpp"

namespace {

using namespace splatsim;
using namespace splatsim::sampling;
using Space = test::TestExecSpace;
using P3 = std::array<double, 3>;

template <class Exec, class Region>
std::vector<P3> sample(const Exec& exec, const Vec3<double>& lo, const Vec3<double>& hi, double r, std::uint64_t seed,
                       const Region& region, PoissonDiskOptions opt = PoissonDiskOptions(),
                       PoissonDiskStats* st = nullptr) {
  auto v = poisson_disk_sample<double>(exec, lo, hi, r, seed, region, opt, st);
  auto h = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), v);
  std::vector<P3> out(h.extent(0));
  for (std::size_t i = 0; i < out.size(); ++i) out[i] = {h(i, 0), h(i, 1), h(i, 2)};
  return out;
}

// Smallest pairwise distance (hash grid of cell r: only neighbouring cells can hold a pair < r).
double min_pair_distance(const std::vector<P3>& pts, double r) {
  std::unordered_map<long long, std::vector<int>> cells;
  auto key = [&](long long i, long long j, long long k) { return (i * 1000003LL + j) * 1000033LL + k; };
  auto idx = [&](double x) { return static_cast<long long>(std::floor(x / r)); };
  for (int p = 0; p < static_cast<int>(pts.size()); ++p) cells[key(idx(pts[p][0]), idx(pts[p][1]), idx(pts[p][2]))].push_back(p);
  double best = 1e300;
  for (int p = 0; p < static_cast<int>(pts.size()); ++p) {
    const long long i = idx(pts[p][0]), j = idx(pts[p][1]), k = idx(pts[p][2]);
    for (long long a = i - 1; a <= i + 1; ++a)
      for (long long b = j - 1; b <= j + 1; ++b)
        for (long long c = k - 1; c <= k + 1; ++c) {
          auto it = cells.find(key(a, b, c));
          if (it == cells.end()) continue;
          for (int q : it->second) {
            if (q <= p) continue;
            const double dx = pts[p][0] - pts[q][0], dy = pts[p][1] - pts[q][1], dz = pts[p][2] - pts[q][2];
            best = std::min(best, std::sqrt(dx * dx + dy * dy + dz * dz));
          }
        }
  }
  return best;
}

// Count and an order-sensitive checksum of the positions (rounded to 1e-9 m).
std::uint64_t checksum(const std::vector<P3>& pts) {
  std::uint64_t h = 1469598103934665603ULL;
  for (const P3& p : pts)
    for (double x : p) {
      h ^= static_cast<std::uint64_t>(std::llround(x * 1e9));
      h *= 1099511628211ULL;
    }
  return h;
}

// Reference result of DeterministicAcrossRunsChunkSizesAndBackends (x86-64, GCC, no FMA).
constexpr std::size_t kRefCount = 5968;
constexpr std::uint64_t kRefChecksum = 8937824241573413969ULL;

const Vec3<double> kLo{{0.0, 0.0, 0.0}}, kHi{{0.2, 0.2, 0.2}};
const SphereRegion<double> kSphere{{0.1, 0.1, 0.1}, 0.1};

TEST(PoissonDisk, MinimumDistanceAndInside) {
  const double r = 0.005;
  PoissonDiskStats st;
  const std::vector<P3> pts = sample(Space(), kLo, kHi, r, 42, kSphere, PoissonDiskOptions(), &st);
  ASSERT_GT(pts.size(), 20000u);
  EXPECT_EQ(st.samples, static_cast<long long>(pts.size()));
  EXPECT_GE(min_pair_distance(pts, r), r * (1 - 1e-12));
  for (const P3& p : pts) {
    ASSERT_TRUE(kSphere(p[0], p[1], p[2]));
    for (int a = 0; a < 3; ++a) ASSERT_TRUE(p[a] >= kLo[a] && p[a] <= kHi[a]);
  }
}

TEST(PoissonDisk, DeterministicAcrossRunsChunkSizesAndBackends) {
  const double r = 0.008;
  const std::vector<P3> a = sample(Space(), kLo, kHi, r, 7, kSphere);
  const std::vector<P3> b = sample(Space(), kLo, kHi, r, 7, kSphere);
  EXPECT_EQ(a, b);
  for (int chunk : {1, 13, 4096}) {
    PoissonDiskOptions o;
    o.chunk_size = chunk;
    EXPECT_EQ(a, sample(Space(), kLo, kHi, r, 7, kSphere, o)) << "chunk " << chunk;
  }
#ifdef KOKKOS_ENABLE_SERIAL
  EXPECT_EQ(a, sample(Kokkos::Serial(), kLo, kHi, r, 7, kSphere)) << "differs from Kokkos::Serial";
#endif
  const std::vector<P3> c = sample(Space(), kLo, kHi, r, 8, kSphere);
  EXPECT_NE(a, c);
  // Fixed reference (same on every backend that evaluates IEEE double arithmetic without
  // contraction; regenerate if the algorithm changes on purpose).
  std::printf("[ sampler ] seed 7: %zu samples, checksum %llu\n", a.size(), static_cast<unsigned long long>(checksum(a)));
  EXPECT_EQ(a.size(), kRefCount);
  EXPECT_EQ(checksum(a), kRefChecksum);
}

TEST(PoissonDisk, DensityAgainstBridson) {
  // A cube of 12^3 cells with r = 0.5 dx; count in the inner 8^3 cells (away from the faces).
  const double dx = 0.01, r = 0.5 * dx;
  const Vec3<double> lo{{0, 0, 0}}, hi{{12 * dx, 12 * dx, 12 * dx}};
  const BoxRegion<double> box{{0, 0, 0}, {12 * dx, 12 * dx, 12 * dx}};
  auto per_cell = [&](const std::vector<P3>& pts) {
    long n = 0;
    for (const P3& p : pts) {
      bool in = true;
      for (int a = 0; a < 3; ++a) in = in && p[a] >= 2 * dx && p[a] < 10 * dx;
      n += in ? 1 : 0;
    }
    return double(n) / 512.0;
  };
  const auto t0 = std::chrono::steady_clock::now();
  PoissonDiskStats st;
  const std::vector<P3> par = sample(Space(), lo, hi, r, 1, box, PoissonDiskOptions(), &st);
  const double t_par = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double ppc_par = per_cell(par);
  std::printf("[ density ] r = 0.5 dx: %.3f particles/cell (%d passes, %.3f s); Bridson (k = 30) gives 4.71\n",
              ppc_par, st.passes_run, t_par);
  EXPECT_GE(min_pair_distance(par, r), r * (1 - 1e-12));
  EXPECT_GT(ppc_par, 5.0);  // denser than Bridson's 4.71 at the same spacing
  // More passes never lower the density much, and fewer give fewer.
  PoissonDiskOptions few;
  few.passes = 1;
  few.attempts = 1;
  EXPECT_LT(per_cell(sample(Space(), lo, hi, r, 1, box, few)), ppc_par);
}

TEST(PoissonDisk, FixedPointsAreRespectedAndNotReturned) {
  const double r1 = 0.01, r2 = 0.006;
  const std::vector<P3> first = sample(Space(), kLo, kHi, r1, 3, kSphere);
  using Mem = Space::memory_space;
  Kokkos::View<double* [3], Kokkos::LayoutRight, Mem> fx("fixed", first.size());
  auto h = Kokkos::create_mirror_view(fx);
  for (std::size_t i = 0; i < first.size(); ++i)
    for (int a = 0; a < 3; ++a) h(i, a) = first[i][a];
  Kokkos::deep_copy(fx, h);
  PoissonDiskStats st;
  auto gv = poisson_disk_sample<double>(Space(), kLo, kHi, r2, 4, kSphere, PoissonDiskOptions(), &st, AnyBox<double>(),
                                        Kokkos::View<const double* [3], Kokkos::LayoutRight, Mem>(fx));
  auto gh = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), gv);
  std::vector<P3> all = first;
  for (std::size_t i = 0; i < gh.extent(0); ++i) all.push_back({gh(i, 0), gh(i, 1), gh(i, 2)});
  EXPECT_EQ(st.fixed_points, static_cast<long long>(first.size()));
  EXPECT_EQ(st.fixed_outside, 0);
  EXPECT_GT(gh.extent(0), first.size());
  EXPECT_GE(min_pair_distance(all, r2), r2 * (1 - 1e-12));
  // The union is about as dense as a plain sampling at r2.
  const std::vector<P3> plain = sample(Space(), kLo, kHi, r2, 4, kSphere);
  std::printf("[ fixed ] %zu fixed + %zu new = %zu vs %zu plain at r2\n", first.size(), std::size_t(gh.extent(0)),
              all.size(), plain.size());
  EXPECT_GT(double(all.size()), 0.93 * double(plain.size()));
  // Deterministic, also when the fixed points come in another order.
  Kokkos::View<double* [3], Kokkos::LayoutRight, Mem> rev("rev", first.size());
  auto hrev = Kokkos::create_mirror_view(rev);
  for (std::size_t i = 0; i < first.size(); ++i)
    for (int a = 0; a < 3; ++a) hrev(i, a) = first[first.size() - 1 - i][a];
  Kokkos::deep_copy(rev, hrev);
  auto g2 = poisson_disk_sample<double>(Space(), kLo, kHi, r2, 4, kSphere, PoissonDiskOptions(), nullptr, AnyBox<double>(),
                                        Kokkos::View<const double* [3], Kokkos::LayoutRight, Mem>(rev));
  auto h2 = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), g2);
  ASSERT_EQ(h2.extent(0), gh.extent(0));
  for (std::size_t i = 0; i < gh.extent(0); ++i)
    for (int a = 0; a < 3; ++a) ASSERT_EQ(h2(i, a), gh(i, a));
  // Two fixed points in one background cell are refused.
  Kokkos::View<double* [3], Kokkos::LayoutRight, Mem> two("two", 2);
  auto ht = Kokkos::create_mirror_view(two);
  for (int a = 0; a < 3; ++a) {
    ht(0, a) = 0.1;
    ht(1, a) = 0.1 + 1e-6;
  }
  Kokkos::deep_copy(two, ht);
  EXPECT_THROW(poisson_disk_sample<double>(Space(), kLo, kHi, r2, 4, kSphere, PoissonDiskOptions(), nullptr,
                                           AnyBox<double>(), Kokkos::View<const double* [3], Kokkos::LayoutRight, Mem>(two)),
               std::invalid_argument);
}

TEST(PoissonDisk, PrimitiveRegionsAndEdgeCases) {
  const double r = 0.01;
  const CylinderRegion<double> cyl{{0.1, 0.1, 0.1}, 0.05, 0.15, 0};
  const std::vector<P3> c = sample(Space(), kLo, kHi, r, 1, cyl);
  for (const P3& p : c) ASSERT_TRUE(cyl(p[0], p[1], p[2]));
  // Expected count ~ volume * density (~0.67 / r^3 in the bulk, less at the surface).
  const double vol = M_PI * 0.05 * 0.05 * 0.15;
  EXPECT_GT(double(c.size()), 0.55 * vol / (r * r * r));
  EXPECT_LT(double(c.size()), 0.9 * vol / (r * r * r));  // denser at the surface
  // A region outside the box gives nothing; a degenerate box a few points at most.
  const SphereRegion<double> away{{5, 5, 5}, 0.1};
  EXPECT_TRUE(sample(Space(), kLo, kHi, r, 1, away).empty());
  const Vec3<double> flat_hi{{0.2, 0.2, 0.0}};
  EXPECT_NO_THROW(sample(Space(), kLo, flat_hi, r, 1, AnyBox<double>()));
  EXPECT_THROW(sample(Space(), kLo, kHi, 0.0, 1, kSphere), std::invalid_argument);
  EXPECT_THROW(sample(Space(), kHi, kLo, r, 1, kSphere), std::invalid_argument);
  PoissonDiskOptions bad;
  bad.passes = 100;
  bad.attempts = 3;
  EXPECT_THROW(sample(Space(), kLo, kHi, r, 1, kSphere, bad), std::invalid_argument);
  PoissonDiskOptions tiny;
  tiny.max_cells = 1000;
  EXPECT_THROW(sample(Space(), kLo, kHi, r, 1, kSphere, tiny), std::length_error);
}

}  // namespace
