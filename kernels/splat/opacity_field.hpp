#pragma once
// The splat opacity field and the inside cells of an object (SPEC §2, "Opacity field").
//
//   d(x) = sum_g sigmoid(opacity_g) * exp(-1/2 (x - mu_g)^T Sigma_g^-1 (x - mu_g))
//
// evaluated at the CELL CENTRES of a dense grid (FieldGrid: cell (i,j,k) has centre
// lo + (i + 1/2, j + 1/2, k + 1/2) dx).  Then
//
//   classify_inside()  inside = d > threshold,
//   fill_cavities()    every non-inside cell that cannot be reached from the grid border through
//                      face-adjacent (6-connected) non-inside cells becomes inside too.
//
// Work bound.  Each Gaussian scatters only to the cell centres inside its axis-aligned
// `cutoff`-sigma box (cutoff = 3: half extent 3 sqrt(Sigma_aa) along axis a).  Where that half
// extent exceeds R dx, R = floor(max_radius_cells), the axis is clamped to the R cells either side
// of the cell that holds the centre (counted once per Gaussian in OpacityFieldStats::clamped).
// So one Gaussian touches at most (2R + 1)^3 cells whatever its scale: a huge or broken Gaussian
// cannot blow up the work, and it cannot touch memory because the grid is allocated by the
// caller.  A clamped Gaussian is evaluated exactly inside the window and truncated outside it.
//
// Sigma floor.  Trained 3DGS surfaces are made of flat Gaussians (thickness ~1e-4 m) that the
// cell-centre samples almost never hit, so the field of a real surface is porous at any useful dx.
// `sigma_floor` (m, 0 = off = the SPEC formula exactly) raises every principal standard deviation
// to at least that value (amplitude unchanged) before evaluation; Gaussians already broader than
// the floor along every axis are unaffected.  src/splat/fill uses 0.5 dx by default.
//
// Validity.  A Gaussian with a non-finite centre, log-scale, quaternion or opacity logit, or
// whose exp(log scale) overflows / underflows to 0, is skipped and counted (stats.non_finite).
// A zero quaternion is read as the identity (quaternions are normalised here; stored ones need
// not be).
//
// Race-free and deterministic scatter.  Contributions are accumulated as unsigned 64-bit FIXED
// POINT (kFieldFixedOne = 2^40 per unit of opacity; resolution 9e-13, capacity 2^24 units per
// cell) with atomic integer adds: integer addition is associative, so the field -- and hence the
// inside cells and the particles -- are bit-identical for any thread count, chunk size or backend
// that evaluates exp() identically.  field_value() converts back.
//
// Everything here is header-only Kokkos code, templated on the execution space.
#include <cstdint>

#include "kernels/splat/covariance.hpp"

namespace splatsim::splat {

// Fixed-point scale of the accumulated field: one unit of opacity.
constexpr double kFieldFixedOne = 1099511627776.0;  // 2^40

using FieldAccum = unsigned long long;  // the accumulator type (atomic_add on every backend)

// Dense cell-centred grid over [lo, lo + n dx]; flat index (i n1 + j) n2 + k (k fastest).
template <class T>
struct FieldGrid {
  T lo[3] = {T(0), T(0), T(0)};
  T dx = T(1);
  int n[3] = {0, 0, 0};
  KOKKOS_INLINE_FUNCTION long long flat(int i, int j, int k) const {
    return (static_cast<long long>(i) * n[1] + j) * n[2] + k;
  }
  KOKKOS_INLINE_FUNCTION T center(int axis, int i) const { return lo[axis] + (T(i) + T(0.5)) * dx; }
  long long cells() const { return static_cast<long long>(n[0]) * n[1] * n[2]; }
};

// The splats as device Views in the 3DGS file conventions (floats, as GaussianCloud stores them):
// xyz (m), log_scale (log sigma), rot (w, x, y, z, any norm), logit (opacity before sigmoid).
// `index`, if non-empty, lists the Gaussians to use (e.g. a selection); else all of xyz.
// On host-accessible memory these can be unmanaged Views of GaussianCloud's vectors (no copy).
template <class Device>
struct SplatViews {
  Kokkos::View<const float* [3], Kokkos::LayoutRight, Device> xyz;
  Kokkos::View<const float* [3], Kokkos::LayoutRight, Device> log_scale;
  Kokkos::View<const float* [4], Kokkos::LayoutRight, Device> rot;
  Kokkos::View<const float*, Device> logit;
  Kokkos::View<const std::uint32_t*, Device> index;
  KOKKOS_INLINE_FUNCTION long long size() const {
    return index.extent(0) > 0 ? static_cast<long long>(index.extent(0)) : static_cast<long long>(xyz.extent(0));
  }
  KOKKOS_INLINE_FUNCTION long long gaussian(long long g) const {
    return index.extent(0) > 0 ? static_cast<long long>(index(g)) : g;
  }
};

// One Gaussian, decoded.
template <class T>
struct SplatGaussian {
  Vec3<T> mu;
  Vec3<T> sigma;  // linear standard deviations, floored
  Mat3<T> R;      // columns = principal axes
  T alpha;        // sigmoid(logit)
};

// Decodes Gaussian `g` (an index into the arrays, not into `index`).  Returns false for a
// non-finite or degenerate one (see "Validity" above).  Host- and device-callable.
template <class T, class XYZ, class LS, class ROT, class LG>
KOKKOS_INLINE_FUNCTION bool decode_splat(const XYZ& xyz, const LS& log_scale, const ROT& rot, const LG& logit,
                                         long long g, T sigma_floor, SplatGaussian<T>& out) {
  for (int a = 0; a < 3; ++a) {
    out.mu[a] = T(xyz(g, a));
    if (!kmath::isfinite(out.mu[a])) return false;
    const T ls = T(log_scale(g, a));
    if (!kmath::isfinite(ls)) return false;
    T s = kmath::exp(ls);
    if (!kmath::isfinite(s) || !(s > T(0))) return false;
    out.sigma[a] = s < sigma_floor ? sigma_floor : s;
  }
  Quat<T> q{T(rot(g, 0)), T(rot(g, 1)), T(rot(g, 2)), T(rot(g, 3))};
  if (!kmath::isfinite(q.w) || !kmath::isfinite(q.x) || !kmath::isfinite(q.y) || !kmath::isfinite(q.z)) return false;
  const T l = T(logit(g));
  if (!kmath::isfinite(l)) return false;
  out.alpha = T(1) / (T(1) + kmath::exp(-l));
  out.R = quat_to_matrix(q);  // normalises; zero -> identity
  return true;
}

template <class T, class Device>
KOKKOS_INLINE_FUNCTION bool decode_splat(const SplatViews<Device>& s, long long g, T sigma_floor, SplatGaussian<T>& out) {
  return decode_splat<T>(s.xyz, s.log_scale, s.rot, s.logit, g, sigma_floor, out);
}

// Gaussian kernel exp(-1/2 d^T Sigma^-1 d) with Sigma^-1 = R S^-2 R^T (never inverts a matrix).
template <class T>
KOKKOS_INLINE_FUNCTION T splat_kernel(const SplatGaussian<T>& G, T dx, T dy, T dz) {
  T q = T(0);
  for (int k = 0; k < 3; ++k) {
    const T y = (G.R(0, k) * dx + G.R(1, k) * dy + G.R(2, k) * dz) / G.sigma[k];
    q += y * y;
  }
  return kmath::exp(T(-0.5) * q);
}

// Axis-aligned half extents of the cutoff-sigma box: cutoff * sqrt(Sigma_aa).
template <class T>
KOKKOS_INLINE_FUNCTION Vec3<T> splat_half_extent(const SplatGaussian<T>& G, T cutoff) {
  Vec3<T> h;
  for (int a = 0; a < 3; ++a) {
    T v = T(0);
    for (int k = 0; k < 3; ++k) v += G.R(a, k) * G.R(a, k) * G.sigma[k] * G.sigma[k];
    h[a] = cutoff * kmath::sqrt(v);
  }
  return h;
}

struct OpacityFieldParams {
  double sigma_floor = 0;       // m; see "Sigma floor" (0 = SPEC formula)
  double max_radius_cells = 4;  // clamp of the cutoff box half extent, in cells per axis
  double cutoff = 3;            // box half extent in standard deviations
};

struct OpacityFieldStats {
  long long gaussians = 0;     // evaluated (valid or not)
  long long non_finite = 0;    // skipped: non-finite / degenerate
  long long clamped = 0;       // box clamped to max_radius_cells on at least one axis
  long long outside = 0;       // valid, but the box misses the grid entirely
  long long cell_updates = 0;  // sum over Gaussians of cells written (the work)
};

namespace detail {
// Cell index range [lo, hi] of the centres inside [c - h, c + h] on one axis, intersected with the
// window [w0, w1] (in cell indices) and the grid.  Works in T until the values are known to be
// in int range.  Returns false if empty.
template <class T>
KOKKOS_INLINE_FUNCTION bool cell_range(T c, T h, T glo, T inv_dx, int n, T w0, T w1, int& lo, int& hi) {
  // centre(i) = glo + (i + 0.5) dx in [c - h, c + h]  <=>  i in [(c-h-glo)/dx - .5, (c+h-glo)/dx - .5]
  T a = (c - h - glo) * inv_dx - T(0.5);
  T b = (c + h - glo) * inv_dx - T(0.5);
  a = kmath::max(a, kmath::max(w0, T(0)));
  b = kmath::min(b, kmath::min(w1, T(n - 1)));
  if (!(a <= b)) return false;
  a = -kmath::floor(-a);  // ceil
  b = kmath::floor(b);
  if (!(a <= b)) return false;
  lo = static_cast<int>(a);
  hi = static_cast<int>(b);
  return true;
}
}  // namespace detail

// Adds every Gaussian of `splats` into `field` (fixed point, see kFieldFixedOne).  `field` must
// have grid.cells() entries; it is NOT zeroed here (so several clouds can be accumulated).
template <class T, class Exec, class Device, class FieldView>
OpacityFieldStats accumulate_opacity_field(const Exec& exec, const SplatViews<Device>& splats, const FieldGrid<T>& grid,
                                           const OpacityFieldParams& params, const FieldView& field,
                                           int chunk_size = 0) {
  OpacityFieldStats stats;
  stats.gaussians = splats.size();
  if (stats.gaussians == 0 || grid.cells() == 0) return stats;
  Kokkos::View<long long[3], typename Exec::memory_space> counters("splatsim::opacity_field::counters");  // zeroed
  const T floor_sigma = T(params.sigma_floor);
  const T radius = T(static_cast<int>(params.max_radius_cells));  // R = floor(max_radius_cells)
  const T max_h = radius * grid.dx;
  const T cutoff = T(params.cutoff);
  const T inv_dx = T(1) / grid.dx;
  const T fixed_one = T(kFieldFixedOne);
  const FieldGrid<T> g = grid;
  const SplatViews<Device> s = splats;
  Kokkos::RangePolicy<Exec, Kokkos::IndexType<long long>> policy(exec, 0, stats.gaussians);
  if (chunk_size > 0) policy = policy.set_chunk_size(chunk_size);
  long long updates = 0;
  Kokkos::parallel_reduce(
      "splatsim::splat::opacity_field", policy,
      KOKKOS_LAMBDA(const long long gi, long long& work) {
        SplatGaussian<T> G;
        if (!decode_splat<T>(s, s.gaussian(gi), floor_sigma, G)) {
          Kokkos::atomic_add(&counters(0), 1LL);
          return;
        }
        const Vec3<T> h = splat_half_extent(G, cutoff);
        bool clamped = false;
        int lo[3], hi[3];
        bool hit = true;
        for (int a = 0; a < 3; ++a) {
          T w0 = T(-1e30), w1 = T(1e30), ha = h[a];
          if (!(ha <= max_h)) {  // window: R cells either side of the cell holding the centre
            clamped = true;
            const T cc = kmath::floor((G.mu[a] - g.lo[a]) * inv_dx);
            w0 = cc - radius;
            w1 = cc + radius;
            ha = ha < max_h + g.dx ? ha : max_h + g.dx;  // also replaces an overflowed (NaN / inf) extent
          }
          hit = hit && detail::cell_range(G.mu[a], ha, g.lo[a], inv_dx, g.n[a], w0, w1, lo[a], hi[a]);
        }
        if (clamped) Kokkos::atomic_add(&counters(1), 1LL);
        if (!hit) {
          Kokkos::atomic_add(&counters(2), 1LL);
          return;
        }
        for (int i = lo[0]; i <= hi[0]; ++i) {
          const T dx = g.center(0, i) - G.mu[0];
          for (int j = lo[1]; j <= hi[1]; ++j) {
            const T dy = g.center(1, j) - G.mu[1];
            for (int k = lo[2]; k <= hi[2]; ++k) {
              const T dz = g.center(2, k) - G.mu[2];
              const T w = G.alpha * splat_kernel(G, dx, dy, dz) * fixed_one + T(0.5);
              const FieldAccum q = static_cast<FieldAccum>(w);
              if (q != 0) Kokkos::atomic_add(&field(g.flat(i, j, k)), q);
            }
          }
        }
        work += static_cast<long long>(hi[0] - lo[0] + 1) * (hi[1] - lo[1] + 1) * (hi[2] - lo[2] + 1);
      },
      updates);
  auto c = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), counters);
  stats.non_finite = c(0);
  stats.clamped = c(1);
  stats.outside = c(2);
  stats.cell_updates = updates;
  return stats;
}

// Field value of one fixed-point accumulator.
KOKKOS_INLINE_FUNCTION double field_value(FieldAccum a) { return static_cast<double>(a) / kFieldFixedOne; }

// Fixed-point threshold: d > threshold  <=>  accum > field_threshold(threshold).
inline FieldAccum field_threshold(double threshold) {
  if (!(threshold > 0)) return 0;
  const double t = threshold * kFieldFixedOne;
  if (t >= 1.8e19) return ~FieldAccum(0);
  return static_cast<FieldAccum>(t);
}

// Cell states during classification.
enum CellState : std::uint8_t { kCellEmpty = 0, kCellInside = 1, kCellOutside = 2 };

// state(c) = kCellInside where d > threshold, else kCellEmpty.  Returns the number inside.
template <class Exec, class FieldView, class StateView>
long long classify_inside(const Exec& exec, const FieldView& field, double threshold, const StateView& state) {
  const FieldAccum th = field_threshold(threshold);
  long long count = 0;
  Kokkos::parallel_reduce(
      "splatsim::splat::classify_inside",
      Kokkos::RangePolicy<Exec, Kokkos::IndexType<long long>>(exec, 0, static_cast<long long>(field.extent(0))),
      KOKKOS_LAMBDA(const long long c, long long& n) {
        const bool in = field(c) > th;
        state(c) = in ? kCellInside : kCellEmpty;
        n += in ? 1 : 0;
      },
      count);
  return count;
}

struct CavityStats {
  long long inside_before = 0;  // cells with d > threshold
  long long cavity_cells = 0;   // enclosed empty cells turned inside
  int rounds = 0;               // sweep rounds to the fixed point
};

// Cavity filling.  On entry state is kCellInside / kCellEmpty; on exit it is 1 (inside: above the
// threshold or enclosed) or 0 (reachable from the border).  Algorithm: border cells that are not
// inside are outside; then rounds of line sweeps (forward and backward along x, then y, then z;
// one thread per grid line, so race-free) propagate "outside" through empty cells until a round
// changes nothing.  The result is the unique fixed point -- the set of empty cells 6-connected to
// the border -- so it does not depend on scheduling; a round costs 3 passes over the grid and
// straight reachable runs of any length resolve in one pass.
template <class T, class Exec, class StateView>
CavityStats fill_cavities(const Exec& exec, const FieldGrid<T>& grid, const StateView& state, long long inside_before,
                          int max_rounds = 1000000) {
  CavityStats st;
  st.inside_before = inside_before;
  const int n0 = grid.n[0], n1 = grid.n[1], n2 = grid.n[2];
  const long long total = static_cast<long long>(n0) * n1 * n2;
  if (total == 0) return st;
  using Policy = Kokkos::RangePolicy<Exec, Kokkos::IndexType<long long>>;
  Kokkos::parallel_for(
      "splatsim::splat::cavity_border", Policy(exec, 0, total), KOKKOS_LAMBDA(const long long c) {
        const int k = static_cast<int>(c % n2);
        const int j = static_cast<int>((c / n2) % n1);
        const int i = static_cast<int>(c / (static_cast<long long>(n1) * n2));
        if (state(c) == kCellEmpty && (i == 0 || j == 0 || k == 0 || i == n0 - 1 || j == n1 - 1 || k == n2 - 1))
          state(c) = kCellOutside;
      });
  const int n[3] = {n0, n1, n2};
  const long long stride[3] = {static_cast<long long>(n1) * n2, n2, 1};
  for (;;) {
    long long changed_round = 0;
    for (int axis = 0; axis < 3; ++axis) {
      const int a1 = (axis + 1) % 3, a2 = (axis + 2) % 3;
      const int len = n[axis], m1 = n[a1], m2 = n[a2];
      const long long s = stride[axis], s1 = stride[a1], s2 = stride[a2];
      long long changed = 0;
      Kokkos::parallel_reduce(
          "splatsim::splat::cavity_sweep", Policy(exec, 0, static_cast<long long>(m1) * m2),
          KOKKOS_LAMBDA(const long long line, long long& ch) {
            const long long base = (line / m2) * s1 + (line % m2) * s2;
            bool carry = false;
            for (int t = 0; t < len; ++t) {
              const long long c = base + t * s;
              const std::uint8_t v = state(c);
              if (v == kCellInside) carry = false;
              else if (v == kCellOutside) carry = true;
              else if (carry) { state(c) = kCellOutside; ++ch; }
            }
            carry = false;
            for (int t = len - 1; t >= 0; --t) {
              const long long c = base + t * s;
              const std::uint8_t v = state(c);
              if (v == kCellInside) carry = false;
              else if (v == kCellOutside) carry = true;
              else if (carry) { state(c) = kCellOutside; ++ch; }
            }
          },
          changed);
      changed_round += changed;
    }
    ++st.rounds;
    if (changed_round == 0 || st.rounds >= max_rounds) break;
  }
  long long inside_after = 0;
  Kokkos::parallel_reduce(
      "splatsim::splat::cavity_finish", Policy(exec, 0, total),
      KOKKOS_LAMBDA(const long long c, long long& cnt) {
        const bool in = state(c) != kCellOutside;
        state(c) = in ? std::uint8_t(1) : std::uint8_t(0);
        cnt += in ? 1 : 0;
      },
      inside_after);
  st.cavity_cells = inside_after - inside_before;
  return st;
}

// Region tests for the Poisson-disk sampler (kernels/sampling/poisson_disk.hpp) over a 0/1 cell
// mask on `grid` (the output of fill_cavities): CellMaskInside(x, y, z) is "the cell containing
// the point is inside"; CellMaskOverlap(box) is "some cell overlapping the box is inside" (the
// sampler's culling test: background cells it rejects are never visited).
template <class T, class Device>
struct CellMaskInside {
  Kokkos::View<const std::uint8_t*, Device> mask;
  FieldGrid<T> grid;
  T inv_dx;  // 1 / grid.dx
  KOKKOS_INLINE_FUNCTION bool operator()(T x, T y, T z) const {
    const T p[3] = {x, y, z};
    int c[3];
    for (int a = 0; a < 3; ++a) {
      const T f = kmath::floor((p[a] - grid.lo[a]) * inv_dx);
      if (!(f >= T(0) && f < T(grid.n[a]))) return false;
      c[a] = static_cast<int>(f);
    }
    return mask(grid.flat(c[0], c[1], c[2])) != 0;
  }
};

template <class T, class Device>
struct CellMaskOverlap {
  Kokkos::View<const std::uint8_t*, Device> mask;
  FieldGrid<T> grid;
  T inv_dx;  // 1 / grid.dx
  KOKKOS_INLINE_FUNCTION bool operator()(T lx, T ly, T lz, T hx, T hy, T hz) const {
    const T lo[3] = {lx, ly, lz}, hi[3] = {hx, hy, hz};
    int a0[3], a1[3];
    for (int a = 0; a < 3; ++a) {
      T f0 = kmath::floor((lo[a] - grid.lo[a]) * inv_dx);
      T f1 = kmath::floor((hi[a] - grid.lo[a]) * inv_dx);
      f0 = kmath::max(f0, T(0));
      f1 = kmath::min(f1, T(grid.n[a] - 1));
      if (f0 > f1) return false;
      a0[a] = static_cast<int>(f0);
      a1[a] = static_cast<int>(f1);
    }
    for (int i = a0[0]; i <= a1[0]; ++i)
      for (int j = a0[1]; j <= a1[1]; ++j)
        for (int k = a0[2]; k <= a1[2]; ++k)
          if (mask(grid.flat(i, j, k)) != 0) return true;
    return false;
  }
};

}  // namespace splatsim::splat
