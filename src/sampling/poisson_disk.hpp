#pragma once
// Host driver of the parallel Poisson-disk sampler: sets up the background grid, launches the
// 27 colour phases of kernels/sampling/poisson_disk.hpp, compacts the samples. Deterministic for a
// seed on every backend. Bad arguments throw (std::invalid_argument, std::length_error).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>
#include <string>

#include "kernels/sampling/poisson_disk.hpp"

namespace splatsim::sampling {

// Samples [lo, hi] intersected with `inside` at minimum distance r.  See the file comment.
// Throws std::invalid_argument for r <= 0, a non-finite or inverted box, or bad options, and
// std::length_error if the background grid would exceed options.max_cells.
template <class T, class Exec, class Inside, class MayContain = AnyBox<T>>
Kokkos::View<T* [3], Kokkos::LayoutRight, typename Exec::memory_space> poisson_disk_sample(
    const Exec& exec, const Vec3<T>& lo, const Vec3<T>& hi, T r, std::uint64_t seed, const Inside& inside,
    const PoissonDiskOptions& opt = PoissonDiskOptions(), PoissonDiskStats* stats_out = nullptr,
    const MayContain& may_contain = MayContain(),
    const Kokkos::View<const T* [3], Kokkos::LayoutRight, typename Exec::memory_space>& fixed_points = {}) {
  using Mem = typename Exec::memory_space;
  using Policy = Kokkos::RangePolicy<Exec, Kokkos::IndexType<long long>>;
  using OutView = Kokkos::View<T* [3], Kokkos::LayoutRight, Mem>;
  if (!(r > T(0)) || !(r < T(1e300))) throw std::invalid_argument("poisson_disk_sample: r must be positive and finite");
  if (opt.passes < 1 || opt.attempts < 1 || opt.passes * opt.attempts > detail::kPdMaxDart)
    throw std::invalid_argument("poisson_disk_sample: need passes >= 1, attempts >= 1, passes * attempts <= 252");
  PoissonDiskStats st;
  detail::PdGrid<T> g;
  g.h = r / kmath::sqrt(T(3));
  g.r2 = r * r;
  g.skey = seed_key(seed);
  st.cell_size = static_cast<double>(g.h);
  double cells = 1;
  for (int a = 0; a < 3; ++a) {
    if (!kmath::isfinite(lo[a]) || !kmath::isfinite(hi[a]) || !(hi[a] >= lo[a]))
      throw std::invalid_argument("poisson_disk_sample: the box must be finite with lo <= hi");
    g.lo[a] = lo[a];
    g.hi[a] = hi[a];
    const double na = static_cast<double>((hi[a] - lo[a]) / g.h);
    const double nc = std::max(1.0, std::ceil(na));
    cells *= nc;
    if (cells > static_cast<double>(opt.max_cells))
      throw std::length_error("poisson_disk_sample: background grid exceeds max_cells (" + std::to_string(opt.max_cells) +
                              "); use a larger r or a smaller box");
    g.n[a] = static_cast<long long>(nc);
    st.grid[a] = g.n[a];
  }
  const long long total = g.n[0] * g.n[1] * g.n[2];
  st.cells = total;
  auto clock_mark = std::chrono::steady_clock::now();
  auto lap = [&]() {
    exec.fence();
    const auto t = std::chrono::steady_clock::now();
    const double s = std::chrono::duration<double>(t - clock_mark).count();
    clock_mark = t;
    return s;
  };
  Kokkos::View<std::uint8_t*, Mem> state(Kokkos::view_alloc(Kokkos::WithoutInitializing, "splatsim::poisson::state"), total);
  auto policy = [&](long long n) {
    Policy p(exec, 0, n);
    if (opt.chunk_size > 0) p.set_chunk_size(opt.chunk_size);
    return p;
  };
  {  // culling
    const detail::PdGrid<T> gg = g;
    const MayContain mc = may_contain;
    long long culled = 0;
    Kokkos::parallel_reduce(
        "splatsim::poisson::cull", policy(total),
        KOKKOS_LAMBDA(const long long c, long long& nculled) {
          const long long k = c % gg.n[2];
          const long long j = (c / gg.n[2]) % gg.n[1];
          const long long i = c / (gg.n[1] * gg.n[2]);
          T l[3] = {gg.lo[0] + T(i) * gg.h, gg.lo[1] + T(j) * gg.h, gg.lo[2] + T(k) * gg.h};
          T h[3];
          for (int a = 0; a < 3; ++a) h[a] = kmath::min(l[a] + gg.h, gg.hi[a]);
          const bool keep = mc(l[0], l[1], l[2], h[0], h[1], h[2]);
          state(c) = keep ? detail::kPdEmpty : detail::kPdCulled;
          nculled += keep ? 0 : 1;
        },
        culled);
    st.culled = culled;
  }
  detail::PdFixed<T, Mem> fixed;
  st.fixed_points = static_cast<long long>(fixed_points.extent(0));
  if (st.fixed_points > 0) {
    const long long blocks = (total + 63) / 64;
    fixed.mask = Kokkos::View<unsigned long long*, Mem>("splatsim::poisson::fixed_mask", blocks);
    fixed.base = Kokkos::View<long long*, Mem>(Kokkos::view_alloc(Kokkos::WithoutInitializing, "splatsim::poisson::fixed_base"), blocks);
    const detail::PdGrid<T> gg = g;
    const auto fx = fixed;
    const auto pts = fixed_points;
    const detail::FixedCell<T, Mem> cell_of{gg, pts};
    long long outside = 0, shared = 0;
    Kokkos::parallel_reduce(
        "splatsim::poisson::fixed_outside", policy(st.fixed_points),
        KOKKOS_LAMBDA(const long long s, long long& out) { out += cell_of(s) < 0 ? 1 : 0; }, outside);
    Kokkos::parallel_reduce(
        "splatsim::poisson::fixed_bits", policy(st.fixed_points),
        KOKKOS_LAMBDA(const long long s, long long& dup) {
          const long long c = cell_of(s);
          if (c < 0) return;
          const unsigned long long bit = 1ULL << (c & 63);
          const unsigned long long old = Kokkos::atomic_fetch_or(&fx.mask(c >> 6), bit);
          dup += (old & bit) ? 1 : 0;
        },
        shared);
    if (shared > 0)
      throw std::invalid_argument("poisson_disk_sample: " + std::to_string(shared) +
                                  " fixed points share a background cell with another (closer than r / sqrt(3))");
    st.fixed_outside = outside;
    Kokkos::parallel_scan(
        "splatsim::poisson::fixed_base", policy(blocks), KOKKOS_LAMBDA(const long long b, long long& acc, const bool final) {
          if (final) fx.base(b) = acc;
          acc += detail::popcount64(fx.mask(b));
        });
    fixed.x = Kokkos::View<T* [3], Kokkos::LayoutRight, Mem>(
        Kokkos::view_alloc(Kokkos::WithoutInitializing, "splatsim::poisson::fixed_sorted"), st.fixed_points - outside);
    const auto fs = fixed;
    Kokkos::parallel_for(
        "splatsim::poisson::fixed_place", policy(st.fixed_points), KOKKOS_LAMBDA(const long long s) {
          const long long c = cell_of(s);
          if (c < 0) return;
          const long long slot = fs.index(c);
          for (int a = 0; a < 3; ++a) fs.x(slot, a) = pts(s, a);
        });
    Kokkos::parallel_for(
        "splatsim::poisson::fixed_mark", policy(total), KOKKOS_LAMBDA(const long long c) {
          if ((fs.mask(c >> 6) >> (c & 63)) & 1ULL) state(c) = detail::kPdFixed;
        });
  }
  // The stencil, sorted by distance (stable, so the order is fixed).
  Kokkos::View<int[125][3], Mem> offsets_rw("splatsim::poisson::offsets");
  Kokkos::View<long long[125], Mem> flat_rw("splatsim::poisson::flat_offsets");
  {
    auto h = Kokkos::create_mirror_view(offsets_rw);
    auto hf = Kokkos::create_mirror_view(flat_rw);
    int o = 0;
    for (int d2 = 0; d2 <= 12; ++d2)
      for (int a = -2; a <= 2; ++a)
        for (int b = -2; b <= 2; ++b)
          for (int c = -2; c <= 2; ++c)
            if (a * a + b * b + c * c == d2) {
              h(o, 0) = a;
              h(o, 1) = b;
              h(o, 2) = c;
              hf(o) = (a * g.n[1] + b) * g.n[2] + c;
              ++o;
            }
    Kokkos::deep_copy(offsets_rw, h);
    Kokkos::deep_copy(flat_rw, hf);
  }
  const Kokkos::View<const int[125][3], Mem> offsets = offsets_rw;
  const Kokkos::View<const long long[125], Mem> flat_offsets = flat_rw;
  st.seconds_setup = lap();
  // Passes of 27 race-free phases.
  for (int pass = 0; pass < opt.passes; ++pass) {
    for (int colour = 0; colour < 27; ++colour) {
      detail::PdPhase<T, Mem, Inside> ph{g, fixed, state, offsets, flat_offsets, inside, pass, opt.attempts, {colour / 9, (colour / 3) % 3, colour % 3}, {0, 0, 0}};
      bool empty = false;
      for (int a = 0; a < 3; ++a) {
        ph.m[a] = g.n[a] > ph.c0[a] ? (g.n[a] - ph.c0[a] + 2) / 3 : 0;
        empty = empty || ph.m[a] == 0;
      }
      if (empty) continue;
      long long placed = 0;
      // Dynamic schedule: cells differ a lot in cost (culled / dead / darts), and on a shared CPU a
      // descheduled thread should not hold up the phase.  The result does not depend on it.
      Kokkos::RangePolicy<Exec, Kokkos::IndexType<long long>, Kokkos::Schedule<Kokkos::Dynamic>> pp(
          exec, 0, ph.m[0] * ph.m[1] * ph.m[2]);
      if (opt.chunk_size > 0) pp.set_chunk_size(opt.chunk_size);
      Kokkos::parallel_reduce("splatsim::poisson::phase", pp, ph, placed);
    }
    ++st.passes_run;
    if (pass + 1 == opt.passes) break;
    long long open = 0;
    Kokkos::parallel_reduce(
        "splatsim::poisson::open_cells", policy(total),
        KOKKOS_LAMBDA(const long long c, long long& o) { o += state(c) == detail::kPdEmpty ? 1 : 0; }, open);
    if (open == 0) break;
  }
  st.seconds_phases = lap();
  // Compaction in cell order.
  long long count = 0;
  Kokkos::parallel_reduce(
      "splatsim::poisson::count", policy(total),
      KOKKOS_LAMBDA(const long long c, long long& n) {
        const std::uint8_t s = state(c);
        n += (s >= 1 && s <= detail::kPdMaxDart) ? 1 : 0;
      },
      count);
  OutView out(Kokkos::view_alloc(Kokkos::WithoutInitializing, "splatsim::poisson::samples"), count);
  const detail::PdGrid<T> gg = g;
  Kokkos::parallel_scan(
      "splatsim::poisson::compact", policy(total), KOKKOS_LAMBDA(const long long c, long long& offset, const bool final) {
        const std::uint8_t s = state(c);
        if (s >= 1 && s <= detail::kPdMaxDart) {
          if (final) {
            const long long k = c % gg.n[2];
            const long long j = (c / gg.n[2]) % gg.n[1];
            const long long i = c / (gg.n[1] * gg.n[2]);
            T p[3];
            gg.dart(i, j, k, cell_key(gg.skey, c), s - 1, p);
            for (int a = 0; a < 3; ++a) out(offset, a) = p[a];
          }
          offset += 1;
        }
      });
  st.seconds_compact = lap();
  st.samples = count;
  if (stats_out) *stats_out = st;
  return out;
}

}  // namespace splatsim::sampling
