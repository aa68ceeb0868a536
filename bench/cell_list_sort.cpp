// Cell-list sort throughput (kernels/spatial/cell_list.hpp): particles binned and ordered by
// cell per second, at ~8 particles per cell as MPM has them. Three inputs: uniform random
// positions in random order, the same already in cell order (what a periodic re-sort sees) and
// clustered positions (Gaussian blobs, crowded cells). Also the gather of MPM-sized particle
// state into the new order, a device copy for the machine's memory bandwidth, and a hash of
// each permutation (equal for any thread count). Median of runs.
// Usage: bench_cell_list_sort [--n 1000000] [--runs 7] [--csv FILE (append)]
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "bench_csv.hpp"
#include "backends/exec_space.hpp"
#include "kernels/spatial/cell_list.hpp"

using namespace splatsim;

namespace {
using Points = Kokkos::View<double* [3], Device>;

KOKKOS_INLINE_FUNCTION unsigned hash32(unsigned x) {
  x ^= x >> 16;
  x *= 0x7feb352dU;
  x ^= x >> 15;
  x *= 0x846ca68bU;
  x ^= x >> 16;
  return x;
}
KOKKOS_INLINE_FUNCTION double unit(unsigned i, unsigned salt) { return (hash32(i * 2654435761U + salt) + 0.5) / 4294967296.0; }

// Uniform in the unit cube, or 32 Gaussian blobs (sigma 2 cm) by Box-Muller; clamped by the cell list.
Points make_points(int n, bool clustered) {
  Points x("points", n);
  Kokkos::parallel_for(
      "points", Kokkos::RangePolicy<ExecSpace>(0, n), KOKKOS_LAMBDA(const int i) {
        const unsigned u = static_cast<unsigned>(i);
        if (!clustered) {
          for (int a = 0; a < 3; ++a) x(i, a) = unit(u, 17u * (a + 1));
          return;
        }
        const unsigned blob = hash32(u + 99u) % 32u;
        for (int a = 0; a < 3; ++a) {
          const double c = 0.15 + 0.7 * unit(blob, 1000u + a);
          const double r = kmath::sqrt(-2 * kmath::log(unit(u, 31u * (a + 1))));
          x(i, a) = c + 0.02 * r * kmath::cos(6.283185307179586 * unit(u, 57u * (a + 1)));
        }
      });
  return x;
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

unsigned long long order_hash(const Kokkos::View<int*, Device>& order) {
  auto h = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), order);
  unsigned long long s = 1469598103934665603ULL;  // FNV-1a over the permutation
  for (size_t i = 0; i < h.extent(0); ++i) s = (s ^ static_cast<unsigned>(h(i))) * 1099511628211ULL;
  return s;
}
}  // namespace

int main(int argc, char** argv) {
  Kokkos::ScopeGuard guard(argc, argv);
  int n = 1000000, runs = 7;
  std::string csv_path;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--n") && i + 1 < argc) n = std::stoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--runs") && i + 1 < argc) runs = std::stoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--csv") && i + 1 < argc) csv_path = argv[++i];
  }
  const ExecSpace exec;
  // ~8 particles per cell in the unit cube.
  const int m = std::max(1, static_cast<int>(std::lround(std::cbrt(n / 8.0))));
  const double origin[3] = {0, 0, 0};
  const int cells[3] = {m, m, m};
  const auto grid = spatial::make_cell_grid(origin, 1.0 / m, cells);
  std::printf("backend %s, concurrency %d, %d particles, %d^3 cells (%.1f per cell)\n", exec_space_name(),
              exec.concurrency(), n, m, double(n) / grid.cells());

  // Memory bandwidth reference: a device copy of 256 MB (read + write counted).
  {
    const size_t words = size_t(32) << 20;
    Kokkos::View<double*, Device> a("a", words), b("b", words);
    Kokkos::deep_copy(a, 1.0);
    std::vector<double> t;
    for (int r = 0; r < runs; ++r) {
      Kokkos::fence();
      const auto t0 = std::chrono::steady_clock::now();
      Kokkos::parallel_for(
          "copy", Kokkos::RangePolicy<ExecSpace>(0, words), KOKKOS_LAMBDA(const size_t i) { b(i) = a(i); });
      Kokkos::fence();
      t.push_back(seconds_since(t0));
    }
    std::printf("memory bandwidth (copy kernel, read + write): %.1f GB/s\n", 2.0 * words * 8 / median(t) / 1e9);
  }

  std::printf("%-10s %12s %10s %12s %20s\n", "input", "ms/sort", "Mpart/s", "gather ms", "order hash");
  bench::CsvRows csv(csv_path, "input,threads,particles,runs,ms_per_sort,mparticles_per_s,gather_ms");
  for (const char* kind : {"uniform", "sorted", "clustered"}) {
    Points x = make_points(n, !std::strcmp(kind, "clustered"));
    spatial::CellList<Device> list;
    if (!std::strcmp(kind, "sorted")) {  // the uniform points put into cell order first
      spatial::build_cell_list(exec, x, grid, list);
      spatial::apply_permutation(exec, list.order, x);
    }
    spatial::build_cell_list(exec, x, grid, list);  // warm-up (allocates the list)
    std::vector<double> t;
    for (int r = 0; r < runs; ++r) {
      Kokkos::fence();
      const auto t0 = std::chrono::steady_clock::now();
      spatial::build_cell_list(exec, x, grid, list);
      Kokkos::fence();
      t.push_back(seconds_since(t0));
    }
    // Gather of MPM's per-particle state (x, v, F, C, mass, V0, object: 200 B) through
    // preallocated scratch, as the MPM re-sort does it. The state is permuted by the same
    // order every run: the timing does not depend on the values.
    Points v("v", n), xs("xs", n), vs("vs", n);
    Kokkos::View<double* [3][3], Device> F("F", n), C("C", n), Fs("Fs", n), Cs("Cs", n);
    Kokkos::View<double*, Device> mass("mass", n), vol("vol", n), ms("ms", n), vols("vols", n);
    Kokkos::View<int*, Device> obj("obj", n), objs("objs", n);
    Points xc("xc", n);
    Kokkos::deep_copy(xc, x);
    std::vector<double> g;
    for (int r = 0; r < runs; ++r) {
      Kokkos::fence();
      const auto t0 = std::chrono::steady_clock::now();
      spatial::apply_permutation(exec, list.order, xc, xs);
      spatial::apply_permutation(exec, list.order, v, vs);
      spatial::apply_permutation(exec, list.order, F, Fs);
      spatial::apply_permutation(exec, list.order, C, Cs);
      spatial::apply_permutation(exec, list.order, mass, ms);
      spatial::apply_permutation(exec, list.order, vol, vols);
      spatial::apply_permutation(exec, list.order, obj, objs);
      Kokkos::fence();
      g.push_back(seconds_since(t0));
    }
    const double s = median(t);
    std::printf("%-10s %12.2f %10.1f %12.2f %20llx\n", kind, s * 1e3, n / s / 1e6, median(g) * 1e3, order_hash(list.order));
    csv.row(kind, bench::threads(), n, runs, s * 1e3, n / s / 1e6, median(g) * 1e3);
  }
  return 0;
}
