// SdfSampler throughput: samples per second for a 128^3 baked grid (filled from an analytic
// capsule on the device) and, for reference, the analytic capsule itself; distance only and
// distance + normal; queries in particle order (points sorted by cell, ~8 per cell of a grid
// filling 80% of the SDF box) and in random order. Median of runs, Real = double queries.
// Usage: bench_sdf_sampling [--n 10000000] [--res 128] [--runs 5] [--csv FILE (append)]
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "bench_csv.hpp"
#include "backends/exec_space.hpp"
#include "geometry/sdf_factory.hpp"

using namespace splatsim;
using namespace splatsim::geometry;

namespace {
using Sampler = SdfSampler<double, Device>;
using Points = Kokkos::View<double* [3], Device>;

KOKKOS_INLINE_FUNCTION unsigned hash32(unsigned x) {
  x ^= x >> 16; x *= 0x7feb352dU; x ^= x >> 15; x *= 0x846ca68bU; x ^= x >> 16;
  return x;
}

// n points in [-0.4, 0.4]^3, ~ppc per cell of an m^3 lattice, emitted cell by cell
// (lexicographic), each jittered inside its cell. random: the same points in a hashed order.
Points make_points(long n, bool random) {
  Points x("points", n);
  const double ppc = 8;
  const long m = std::max(1L, static_cast<long>(std::cbrt(n / ppc)));
  const double h = 0.8 / m;
  const long cells = m * m * m;
  Kokkos::parallel_for(
      "points", Kokkos::RangePolicy<ExecSpace>(0, n), KOKKOS_LAMBDA(const long i) {
        // Random order: a bijection of [0, n) is not needed, just a scattered cell per point.
        const long c = random ? static_cast<long>(hash32(static_cast<unsigned>(i) * 2654435761U) % cells)
                              : static_cast<long>((static_cast<double>(i) / n) * cells);
        const long ci = c / (m * m), cj = (c / m) % m, ck = c % m;
        const unsigned s = hash32(static_cast<unsigned>(i) ^ 0x9e3779b9U);
        const double u0 = (hash32(s) & 0xffffff) / 16777216.0;
        const double u1 = (hash32(s + 1) & 0xffffff) / 16777216.0;
        const double u2 = (hash32(s + 2) & 0xffffff) / 16777216.0;
        x(i, 0) = -0.4 + (ci + u0) * h;
        x(i, 1) = -0.4 + (cj + u1) * h;
        x(i, 2) = -0.4 + (ck + u2) * h;
      });
  Kokkos::fence();
  return x;
}

SdfGrid<Device> bake(const Sampler& analytic, int res) {
  SdfGrid<Device> g;
  g.dist = decltype(g.dist)("dist", res, res, res);
  for (int a = 0; a < 3; ++a) {
    g.n[a] = res;
    g.origin[a] = -0.5;
  }
  g.dx = 1.0 / (res - 1);
  g.band = 0.1;
  auto dist = g.dist;
  const double dx = g.dx;
  Kokkos::parallel_for(
      "bake", Kokkos::MDRangePolicy<ExecSpace, Kokkos::Rank<3>>({0, 0, 0}, {res, res, res}),
      KOKKOS_LAMBDA(const int i, const int j, const int k) {
        const double p[3] = {-0.5 + i * dx, -0.5 + j * dx, -0.5 + k * dx};
        dist(i, j, k) = static_cast<float>(analytic.distance(p));
      });
  Kokkos::fence();
  return g;
}

double run_once(const Sampler& s, const Points& x, bool normal) {
  const long n = x.extent(0);
  double sum = 0;
  if (normal) {
    Kokkos::parallel_reduce(
        "sdf_distance_normal", Kokkos::RangePolicy<ExecSpace>(0, n),
        KOKKOS_LAMBDA(const long i, double& acc) {
          const double p[3] = {x(i, 0), x(i, 1), x(i, 2)};
          double nn[3];
          const double d = s.distance_normal(p, nn);
          acc += d + nn[0] + nn[1] + nn[2];
        },
        sum);
  } else {
    Kokkos::parallel_reduce(
        "sdf_distance", Kokkos::RangePolicy<ExecSpace>(0, n),
        KOKKOS_LAMBDA(const long i, double& acc) {
          const double p[3] = {x(i, 0), x(i, 1), x(i, 2)};
          acc += s.distance(p);
        },
        sum);
  }
  Kokkos::fence();
  return sum;
}
}  // namespace

int main(int argc, char** argv) {
  Kokkos::ScopeGuard guard(argc, argv);
  long n = 10000000;
  int res = 128, runs = 5;
  std::string csv_path;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--n") && i + 1 < argc) n = std::stol(argv[++i]);
    else if (!std::strcmp(argv[i], "--res") && i + 1 < argc) res = std::stoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--runs") && i + 1 < argc) runs = std::stoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--csv") && i + 1 < argc) csv_path = argv[++i];
  }
  // Capsule of radius 0.2, half length 0.2, tilted about x by 0.5 rad, so the field varies on all axes.
  const double c = std::cos(0.5), sn = std::sin(0.5);
  const double R[3][3] = {{1, 0, 0}, {0, c, -sn}, {0, sn, c}};
  const double t[3] = {0, 0, 0};
  const Sampler analytic = make_sdf_sampler<double, Device>(sdf_place(sdf_capsule(0.2, 0.2), R, t));
  const auto t0 = std::chrono::steady_clock::now();
  const SdfGrid<Device> grid = bake(analytic, res);
  const double bake_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const Sampler gs = make_sdf_sampler<double, Device>(grid);
  std::printf("backend %s, concurrency %d, %ld queries, grid %d^3 (float, %.1f MiB, filled in %.3f s), %d runs\n",
              exec_space_name(), ExecSpace().concurrency(), n, res, res * double(res) * res * 4 / (1 << 20), bake_s,
              runs);
  std::printf("%-9s %-16s %-15s %14s %22s\n", "sampler", "query", "order", "median Msam/s", "range Msam/s");
  bench::CsvRows csv(csv_path, "sampler,query,order,threads,queries,grid_res,runs,median_msamples_per_s,min_msamples_per_s,max_msamples_per_s");
  for (bool random : {false, true}) {
    const Points x = make_points(n, random);
    struct Row {
      const char* name;
      const Sampler* s;
      bool normal;
    };
    const Row rows[] = {{"grid", &gs, false}, {"grid", &gs, true}, {"capsule", &analytic, false},
                        {"capsule", &analytic, true}};
    for (const Row& r : rows) {
      run_once(*r.s, x, r.normal);  // warm-up
      std::vector<double> rates;
      double checksum = 0;
      for (int k = 0; k < runs; ++k) {
        const auto a = std::chrono::steady_clock::now();
        checksum += run_once(*r.s, x, r.normal);
        const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - a).count();
        rates.push_back(n / s / 1e6);
      }
      std::sort(rates.begin(), rates.end());
      std::printf("%-9s %-16s %-15s %14.1f %10.1f..%-10.1f  (checksum %.6e)\n", r.name,
                  r.normal ? "distance+normal" : "distance", random ? "random" : "particle order",
                  rates[rates.size() / 2], rates.front(), rates.back(), checksum / runs / n);
      csv.row(r.name, r.normal ? "distance+normal" : "distance", random ? "random" : "particle order", bench::threads(), n,
              res, runs, rates[rates.size() / 2], rates.front(), rates.back());
    }
  }
  return 0;
}
