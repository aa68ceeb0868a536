#pragma once
// Parallel Poisson-disk sampling of a region given by a device inside-test, deterministic for a
// given seed whatever the backend, thread count or chunk size.
//
//   auto x = sampling::poisson_disk_sample<double>(exec, lo, hi, r, seed, SphereRegion<double>{...});
//   // x: View<T*[3]> on Exec's memory space; every pair at distance >= r; every point p has
//   // lo <= p <= hi and inside(p).
//
// Algorithm (parallel dart throwing on a coloured background grid, after Wei 2008):
//  * Background grid of cubic cells of edge h = r / sqrt(3) over [lo, hi]: a cell's diagonal is
//    r, so a cell holds at most one sample.  Two points closer than r lie in cells at most 2 apart
//    on every axis (3 cells apart means >= 2h = 1.155 r), so a candidate is checked against the
//    samples of the 5x5x5 cells around its cell.
//  * The cells are coloured by (i mod 3, j mod 3, k mod 3): 27 phases.  Two distinct cells of one
//    colour are >= 3 apart on some axis, so in a phase no cell reads a cell that another thread
//    writes: the phases are race-free and the outcome of every cell is a pure function of the
//    state left by the earlier phases.  That is what makes the result independent of scheduling.
//  * A pass runs the 27 phases in a fixed order; in a phase every still-empty cell throws up to
//    `attempts` darts, uniform in the cell, from a counter-based RNG keyed by
//    (seed, cell, pass * attempts + attempt) -- no RNG state, so nothing depends on which thread
//    ran what.  Positions are quantised to h / 2^21 within their cell.
//    The first dart that is inside the region and >= r from every neighbour sample is accepted.
//  * A cell is retired ("dead") once it is covered: wholly inside the r-ball of one neighbour
//    sample (exact), or -- after all its darts of a sweep failed -- with its 8 corners and its
//    centre each inside some neighbour's r-ball (a heuristic that can give up small pockets; it
//    only matters for passes > 1, where it saves the later sweeps' darts).  Cells that the
//    optional `may_contain` box test rejects are never visited.  Sweeps stop after `passes`, or
//    when no cell is left to try.
//  * A cell stores one byte: the index of the accepted dart (its position is re-generated from
//    the RNG when needed), empty, dead, culled or fixed -- 1 byte per background cell: 41.6 per
//    cube of edge 2r, about 7.7 bytes per sample.
//  * Samples are compacted in cell order (parallel_scan), so the output order is deterministic.
//
// Density (samples per dx^3 at r = 0.5 dx, in the bulk of a box; measured while tuning, see
// tests/kernels/test_poisson_disk.cpp for the asserted comparison with Bridson):
//   attempts (1 sweep)   1: 4.07   4: 4.83   8: 5.12   16: 5.37   32: 5.58   64: 5.73
//   host Bridson (k = 30, src/sampling/poisson_disk.hpp): 4.71;  maximal (RSA jamming) ~5.8.
// Extra sweeps add little (8 x 16 darts: 5.41 vs 1 x 16: 5.37) because a cell that fails all its
// darts has almost no free room left, and the neighbours placed later only shrink it.  So the
// default is one sweep of 16 darts: 14% denser than Bridson, near-maximal, and only ~30 kernel
// launches in all (which matters on oversubscribed CPUs, where every OpenMP barrier is costly).
//
// Fixed points (optional): points that already exist (e.g. the real particles when adding
// ghosts at a smaller spacing) take part in the distance test but are not returned.  They must
// lie in distinct background cells -- any set with spacing >= r does -- else std::invalid_argument
// is thrown; points outside [lo, hi]'s grid are ignored (stats.fixed_outside), so pass a box
// that holds them.  Memory: 24 bytes per fixed point and 0.19 bytes per background cell.
//
// Region functors are plain copyable structs with
//   KOKKOS_INLINE_FUNCTION bool operator()(T x, T y, T z) const;                    // inside
//   KOKKOS_INLINE_FUNCTION bool operator()(T lx, T ly, T lz, T hx, T hy, T hz) const; // may_contain
// BoxRegion, SphereRegion and CylinderRegion below cover the scene primitives; AnyBox accepts
// every point and cell.  Kernels use no std:: functions.
#include <cstdint>

#include "kernels/math/small_matrix.hpp"

namespace splatsim::sampling {

struct PoissonDiskOptions {
  int passes = 1;          // sweeps over the 27 phases (upper bound; see "Density")
  int attempts = 16;       // darts per empty cell per sweep; passes * attempts <= 252
  int chunk_size = 0;      // RangePolicy chunk size, 0 = Kokkos' default; never changes the result
  long long max_cells = 1LL << 32;  // background cells allowed (1 byte each); more throws
};

struct PoissonDiskStats {
  long long grid[3] = {0, 0, 0};   // background cells per axis
  long long cells = 0;             // all background cells
  long long culled = 0;            // rejected by may_contain (never visited)
  long long samples = 0;           // returned (fixed points excluded)
  int passes_run = 0;
  long long fixed_points = 0;      // fixed points given
  long long fixed_outside = 0;     // of which outside the background grid (ignored)
  double cell_size = 0;            // h = r / sqrt(3)
  double seconds_setup = 0;        // allocation, culling, fixed points (fenced)
  double seconds_phases = 0;       // the dart phases
  double seconds_compact = 0;      // counting and compaction
};

// ---- counter-based RNG ---------------------------------------------------------------------

KOKKOS_INLINE_FUNCTION std::uint64_t mix64(std::uint64_t z) {  // SplitMix64 finaliser
  z += 0x9E3779B97F4A7C15ULL;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

// Per-(seed, cell) key, then three 21-bit uniforms in [0, 1) per dart from one more mix: two
// SplitMix64 rounds per position (positions are re-generated often, so this is the hot path).
KOKKOS_INLINE_FUNCTION std::uint64_t seed_key(std::uint64_t seed) { return mix64(seed ^ 0x5DEECE66DULL); }
KOKKOS_INLINE_FUNCTION std::uint64_t cell_key(std::uint64_t seed_k, long long cell) {
  return mix64(seed_k ^ (static_cast<std::uint64_t>(cell) * 0xD1B54A32D192ED03ULL));
}
template <class T>
KOKKOS_INLINE_FUNCTION void dart_uniforms(std::uint64_t cell_k, int dart, T u[3]) {
  const std::uint64_t x = mix64(cell_k + static_cast<std::uint64_t>(dart + 1) * 0x9E3779B97F4A7C15ULL);
  constexpr std::uint64_t mask = (1ULL << 21) - 1;
  const T scale = T(1) / T(1 << 21);
  u[0] = T(static_cast<long long>((x >> 43) & mask)) * scale;
  u[1] = T(static_cast<long long>((x >> 22) & mask)) * scale;
  u[2] = T(static_cast<long long>((x >> 1) & mask)) * scale;
}

// ---- region functors -------------------------------------------------------------------------

template <class T>
struct AnyBox {  // every point and every cell: the whole box
  KOKKOS_INLINE_FUNCTION bool operator()(T, T, T) const { return true; }
  KOKKOS_INLINE_FUNCTION bool operator()(T, T, T, T, T, T) const { return true; }
};

template <class T>
struct BoxRegion {  // axis-aligned box [lo, hi]
  T lo[3], hi[3];
  KOKKOS_INLINE_FUNCTION bool operator()(T x, T y, T z) const {
    return x >= lo[0] && x <= hi[0] && y >= lo[1] && y <= hi[1] && z >= lo[2] && z <= hi[2];
  }
  KOKKOS_INLINE_FUNCTION bool operator()(T lx, T ly, T lz, T hx, T hy, T hz) const {
    return hx >= lo[0] && lx <= hi[0] && hy >= lo[1] && ly <= hi[1] && hz >= lo[2] && lz <= hi[2];
  }
};

template <class T>
struct SphereRegion {
  T c[3], radius;
  KOKKOS_INLINE_FUNCTION bool operator()(T x, T y, T z) const {
    const T dx = x - c[0], dy = y - c[1], dz = z - c[2];
    return dx * dx + dy * dy + dz * dz <= radius * radius;
  }
  KOKKOS_INLINE_FUNCTION bool operator()(T lx, T ly, T lz, T hx, T hy, T hz) const {
    const T l[3] = {lx, ly, lz}, h[3] = {hx, hy, hz};
    T d2 = T(0);
    for (int a = 0; a < 3; ++a) {
      const T e = c[a] < l[a] ? l[a] - c[a] : (c[a] > h[a] ? c[a] - h[a] : T(0));
      d2 += e * e;
    }
    return d2 <= radius * radius;
  }
};

template <class T>
struct CylinderRegion {  // axis 0/1/2, centred at c, length `height` along the axis
  T c[3], radius, height;
  int axis;
  KOKKOS_INLINE_FUNCTION bool operator()(T x, T y, T z) const {
    const T p[3] = {x - c[0], y - c[1], z - c[2]};
    const int a1 = (axis + 1) % 3, a2 = (axis + 2) % 3;
    return kmath::fabs(p[axis]) <= T(0.5) * height && p[a1] * p[a1] + p[a2] * p[a2] <= radius * radius;
  }
  KOKKOS_INLINE_FUNCTION bool operator()(T lx, T ly, T lz, T hx, T hy, T hz) const {
    const T l[3] = {lx - c[0], ly - c[1], lz - c[2]}, h[3] = {hx - c[0], hy - c[1], hz - c[2]};
    if (h[axis] < T(-0.5) * height || l[axis] > T(0.5) * height) return false;
    T d2 = T(0);
    for (int a = 0; a < 3; ++a) {
      if (a == axis) continue;
      const T e = l[a] > T(0) ? l[a] : (h[a] < T(0) ? -h[a] : T(0));
      d2 += e * e;
    }
    return d2 <= radius * radius;
  }
};

// ---- implementation --------------------------------------------------------------------------

namespace detail {

constexpr std::uint8_t kPdEmpty = 0;    // 1..252: dart index + 1 of the accepted sample
constexpr std::uint8_t kPdMaxDart = 252;
constexpr std::uint8_t kPdFixed = 253;
constexpr std::uint8_t kPdCulled = 254;
constexpr std::uint8_t kPdDead = 255;

template <class T>
struct PdGrid {
  T lo[3], hi[3];
  T h, r2;
  long long n[3];
  std::uint64_t skey;  // seed_key(seed)
  KOKKOS_INLINE_FUNCTION long long flat(long long i, long long j, long long k) const { return (i * n[1] + j) * n[2] + k; }
  // Dart d of cell (i, j, k) whose cell_key is ck.
  KOKKOS_INLINE_FUNCTION void dart(long long i, long long j, long long k, std::uint64_t ck, int d, T p[3]) const {
    T u[3];
    dart_uniforms<T>(ck, d, u);
    p[0] = lo[0] + (T(i) + u[0]) * h;
    p[1] = lo[1] + (T(j) + u[1]) * h;
    p[2] = lo[2] + (T(k) + u[2]) * h;
  }
};

KOKKOS_INLINE_FUNCTION int popcount64(unsigned long long x) {  // portable SWAR popcount
  x = x - ((x >> 1) & 0x5555555555555555ULL);
  x = (x & 0x3333333333333333ULL) + ((x >> 2) & 0x3333333333333333ULL);
  x = (x + (x >> 4)) & 0x0F0F0F0F0F0F0F0FULL;
  return static_cast<int>((x * 0x0101010101010101ULL) >> 56);
}

// Fixed points in cell order with a rank structure instead of a per-cell index: one bit per cell
// (64-cell blocks) plus the index of each block's first point, 0.19 bytes per cell.
template <class T, class Mem>
struct PdFixed {
  Kokkos::View<T* [3], Kokkos::LayoutRight, Mem> x;  // in cell order
  Kokkos::View<unsigned long long*, Mem> mask;       // bit (cell & 63) of block (cell >> 6)
  Kokkos::View<long long*, Mem> base;                // points in the blocks before this one
  KOKKOS_INLINE_FUNCTION long long index(long long cell) const {
    const long long b = cell >> 6;
    const int bit = static_cast<int>(cell & 63);
    const unsigned long long below = bit == 0 ? 0ULL : (mask(b) & (~0ULL >> (64 - bit)));
    return base(b) + popcount64(below);
  }
};

// Background cell of fixed point s, or -1 outside the grid.
template <class T, class Mem>
struct FixedCell {
  PdGrid<T> g;
  Kokkos::View<const T* [3], Kokkos::LayoutRight, Mem> x;
  KOKKOS_INLINE_FUNCTION long long operator()(const long long s) const {
    long long c[3];
    for (int a = 0; a < 3; ++a) {
      const T xa = x(s, a);
      T f = kmath::floor((xa - g.lo[a]) / g.h);
      if (f >= T(g.n[a]) && xa <= g.hi[a]) f = T(g.n[a] - 1);  // a point exactly on hi
      if (!(f >= T(0) && f < T(g.n[a]))) return -1;
      c[a] = static_cast<long long>(f);
    }
    return g.flat(c[0], c[1], c[2]);
  }
};

// Position of the sample stored in (i, j, k); false if the cell holds none.
template <class T, class Mem>
KOKKOS_INLINE_FUNCTION bool stored_sample(const PdGrid<T>& g, const PdFixed<T, Mem>& f, std::uint8_t code, long long i,
                                          long long j, long long k, long long cell, T p[3]) {
  if (code >= 1 && code <= kPdMaxDart) {
    g.dart(i, j, k, cell_key(g.skey, cell), code - 1, p);
    return true;
  }
  if (code == kPdFixed) {
    const long long s = f.index(cell);
    for (int a = 0; a < 3; ++a) p[a] = f.x(s, a);
    return true;
  }
  return false;
}

template <class T, class Mem, class Inside>
struct PdPhase {
  PdGrid<T> g;
  PdFixed<T, Mem> fixed;
  Kokkos::View<std::uint8_t*, Mem> state;
  Kokkos::View<const int[125][3], Mem> offsets;  // the 5x5x5 stencil, nearest first
  Kokkos::View<const long long[125], Mem> flat_offsets;  // the same as flat index offsets
  Inside inside;
  int pass, attempts;
  long long c0[3];  // colour offsets
  long long m[3];   // cells of this colour per axis

  // Adds 1 to `placed` if a sample was placed.
  KOKKOS_INLINE_FUNCTION void operator()(const long long idx, long long& placed) const {
    const long long i = c0[0] + 3 * (idx / (m[1] * m[2]));
    const long long j = c0[1] + 3 * ((idx / m[2]) % m[1]);
    const long long k = c0[2] + 3 * (idx % m[2]);
    const long long cell = g.flat(i, j, k);
    if (state(cell) != kPdEmpty) return;
    const T cl[3] = {g.lo[0] + T(i) * g.h, g.lo[1] + T(j) * g.h, g.lo[2] + T(k) * g.h};
    const T ch[3] = {cl[0] + g.h, cl[1] + g.h, cl[2] + g.h};
    // Gather the neighbour samples (at most one per cell of the 5x5x5 block), nearest cells
    // first so that a conflicting dart is usually rejected by the first distance test.
    T nb[125][3];
    int cnt = 0;
    const bool interior = i >= 2 && j >= 2 && k >= 2 && i + 2 < g.n[0] && j + 2 < g.n[1] && k + 2 < g.n[2];
    for (int o = 0; o < 125; ++o) {
      long long nc;
      if (interior) {
        nc = cell + flat_offsets(o);
      } else {
        const long long a = i + offsets(o, 0), b = j + offsets(o, 1), c = k + offsets(o, 2);
        if (a < 0 || b < 0 || c < 0 || a >= g.n[0] || b >= g.n[1] || c >= g.n[2]) continue;
        nc = g.flat(a, b, c);
      }
      const std::uint8_t code = state(nc);
      if (code == kPdEmpty || code == kPdDead || code == kPdCulled) continue;
      const long long a = i + offsets(o, 0), b = j + offsets(o, 1), c = k + offsets(o, 2);
      T q[3];
      if (!stored_sample(g, fixed, code, a, b, c, nc, q)) continue;
      // Exact retirement: the whole cell lies in this sample's r-ball.
      T far2 = T(0);
      for (int e = 0; e < 3; ++e) {
        const T d0 = cl[e] - q[e], d1 = ch[e] - q[e];
        far2 += kmath::max(d0 * d0, d1 * d1);
      }
      if (far2 <= g.r2) {
        state(cell) = kPdDead;
        return;
      }
      nb[cnt][0] = q[0];
      nb[cnt][1] = q[1];
      nb[cnt][2] = q[2];
      ++cnt;
    }
    const std::uint64_t ck = cell_key(g.skey, cell);
    for (int t = 0; t < attempts; ++t) {
      const int d = pass * attempts + t;
      T p[3];
      g.dart(i, j, k, ck, d, p);
      if (p[0] > g.hi[0] || p[1] > g.hi[1] || p[2] > g.hi[2]) continue;
      bool ok = true;
      for (int s = 0; s < cnt && ok; ++s) {
        const T dx = p[0] - nb[s][0], dy = p[1] - nb[s][1], dz = p[2] - nb[s][2];
        ok = dx * dx + dy * dy + dz * dz >= g.r2;
      }
      ok = ok && inside(p[0], p[1], p[2]);
      if (ok) {
        state(cell) = static_cast<std::uint8_t>(d + 1);
        placed += 1;
        return;
      }
    }
    // Heuristic retirement: corners and centre each covered by some neighbour.
    if (cnt == 0) return;
    for (int probe = 0; probe < 9; ++probe) {
      T x[3];
      for (int e = 0; e < 3; ++e)
        x[e] = probe == 8 ? cl[e] + T(0.5) * g.h : (((probe >> e) & 1) ? ch[e] : cl[e]);
      bool covered = false;
      for (int s = 0; s < cnt && !covered; ++s) {
        const T dx = x[0] - nb[s][0], dy = x[1] - nb[s][1], dz = x[2] - nb[s][2];
        covered = dx * dx + dy * dy + dz * dz < g.r2;
      }
      if (!covered) return;
    }
    state(cell) = kPdDead;
  }
};

}  // namespace detail

}  // namespace splatsim::sampling
