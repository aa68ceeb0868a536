#include "splat/fill.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "backends/exec_space.hpp"
#include "common/errors.hpp"
#include "sampling/poisson_disk.hpp"
#include "kernels/splat/opacity_field.hpp"

namespace splatsim {

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) {
  Kokkos::fence();
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

void validate(const GaussianCloud& cloud, const std::vector<std::uint32_t>& selected, const FillOptions& o) {
  auto bad = [](const std::string& what) { throw std::invalid_argument("fill_gaussians: " + what); };
  if (!(o.cell_size > 0) || !std::isfinite(o.cell_size)) bad("cell_size must be positive and finite");
  if (!(o.threshold >= 0) || !std::isfinite(o.threshold)) bad("threshold must be >= 0 and finite");
  if (!(o.max_radius_cells >= 0) || !(o.max_radius_cells <= 64)) bad("max_radius_cells must be in [0, 64]");
  if (!(o.sigma_floor_cells >= 0) || !(o.sigma_floor_cells <= 16)) bad("sigma_floor_cells must be in [0, 16]");
  if (!(o.spacing_cells > 0) || !std::isfinite(o.spacing_cells)) bad("spacing_cells must be positive and finite");
  if (!(o.ghost_spacing >= 0) || !std::isfinite(o.ghost_spacing)) bad("ghost_spacing must be >= 0 and finite");
  if (o.ghost_spacing > 0 && !(o.ghost_spacing < o.spacing_cells * o.cell_size))
    bad("ghost_spacing must be smaller than the particle spacing (spacing_cells * cell_size)");
  if (o.sampler_passes < 1 || o.sampler_attempts < 1 || o.sampler_passes * o.sampler_attempts > 252)
    bad("sampler_passes, sampler_attempts must be >= 1 with a product <= 252");
  const std::size_t n = cloud.count;
  if (cloud.xyz.size() < 3 * n || cloud.scale.size() < 3 * n || cloud.rot.size() < 4 * n || cloud.opacity.size() < n)
    bad("the cloud's arrays are shorter than its count");
  for (std::uint32_t i : selected)
    if (i >= n) bad("selected index " + std::to_string(i) + " >= count " + std::to_string(n));
}

template <class Mem, class D>
using Unmanaged = Kokkos::View<D, Kokkos::LayoutRight, Mem, Kokkos::MemoryTraits<Kokkos::Unmanaged>>;

// The selected Gaussians as device Views: zero-copy views of the cloud plus the index list where
// Exec can read host memory, else a packed copy of the selected rows.  A template so that only
// the branch for this build's spaces is instantiated.
template <class Exec, class Mem>
splat::SplatViews<Mem> upload_splats(const GaussianCloud& cloud, const std::vector<std::uint32_t>& selected) {
  splat::SplatViews<Mem> splats;
  if constexpr (Kokkos::SpaceAccessibility<Exec, Kokkos::HostSpace>::accessible) {
    const std::size_t n = cloud.count;
    splats.xyz = Unmanaged<Kokkos::HostSpace, const float* [3]>(cloud.xyz.data(), n);
    splats.log_scale = Unmanaged<Kokkos::HostSpace, const float* [3]>(cloud.scale.data(), n);
    splats.rot = Unmanaged<Kokkos::HostSpace, const float* [4]>(cloud.rot.data(), n);
    splats.logit = Unmanaged<Kokkos::HostSpace, const float*>(cloud.opacity.data(), n);
    splats.index = Unmanaged<Kokkos::HostSpace, const std::uint32_t*>(selected.data(), selected.size());
  } else {
    const std::size_t m = selected.size();
    Kokkos::View<float* [3], Kokkos::LayoutRight, Mem> xyz("splatsim::fill::xyz", m), ls("splatsim::fill::log_scale", m);
    Kokkos::View<float* [4], Kokkos::LayoutRight, Mem> rot("splatsim::fill::rot", m);
    Kokkos::View<float*, Mem> logit("splatsim::fill::logit", m);
    auto hx = Kokkos::create_mirror_view(xyz);
    auto hs = Kokkos::create_mirror_view(ls);
    auto hr = Kokkos::create_mirror_view(rot);
    auto hl = Kokkos::create_mirror_view(logit);
    for (std::size_t s = 0; s < m; ++s) {
      const std::size_t g = selected[s];
      for (int a = 0; a < 3; ++a) {
        hx(s, a) = cloud.xyz[3 * g + a];
        hs(s, a) = cloud.scale[3 * g + a];
      }
      for (int a = 0; a < 4; ++a) hr(s, a) = cloud.rot[4 * g + a];
      hl(s) = cloud.opacity[g];
    }
    Kokkos::deep_copy(xyz, hx);
    Kokkos::deep_copy(ls, hs);
    Kokkos::deep_copy(rot, hr);
    Kokkos::deep_copy(logit, hl);
    splats.xyz = xyz;
    splats.log_scale = ls;
    splats.rot = rot;
    splats.logit = logit;
  }
  return splats;
}

}  // namespace

FillResult fill_gaussians(const GaussianCloud& cloud, const std::vector<std::uint32_t>& selected, const FillOptions& o) {
  validate(cloud, selected, o);
  using T = Real;
  using Mem = MemSpace;
  const auto t_start = Clock::now();
  FillResult res;
  res.cell_size = o.cell_size;
  res.gaussians = selected.size();
  res.spacing = o.spacing_cells * o.cell_size;
  res.ghost_spacing = o.ghost_spacing;
  const double dx = o.cell_size;
  const T sigma_floor = T(o.sigma_floor_cells * dx);

  // 1. bounds of the valid selected centres (the same validity test as the kernel).
  auto t0 = Clock::now();
  const std::size_t ncloud = cloud.count;
  Unmanaged<Kokkos::HostSpace, const float* [3]> hxyz(cloud.xyz.data(), ncloud);
  Unmanaged<Kokkos::HostSpace, const float* [3]> hscale(cloud.scale.data(), ncloud);
  Unmanaged<Kokkos::HostSpace, const float* [4]> hrot(cloud.rot.data(), ncloud);
  Unmanaged<Kokkos::HostSpace, const float*> hlogit(cloud.opacity.data(), ncloud);
  double blo[3] = {std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity(),
                   std::numeric_limits<double>::infinity()};
  double bhi[3] = {-blo[0], -blo[1], -blo[2]};
  std::size_t valid = 0;
  for (std::uint32_t gi : selected) {
    splat::SplatGaussian<T> G;
    if (!splat::decode_splat<T>(hxyz, hscale, hrot, hlogit, gi, sigma_floor, G)) continue;
    ++valid;
    for (int a = 0; a < 3; ++a) {
      blo[a] = std::min(blo[a], double(G.mu[a]));
      bhi[a] = std::max(bhi[a], double(G.mu[a]));
    }
  }
  res.non_finite = selected.size() - valid;
  res.timings.bounds = seconds_since(t0);
  if (valid == 0) {
    res.timings.total = seconds_since(t_start);
    return res;
  }
  splat::FieldGrid<T> grid;
  grid.dx = T(dx);
  const int pad = static_cast<int>(std::ceil(o.max_radius_cells)) + 2;
  double cells = 1;
  for (int a = 0; a < 3; ++a) {
    const double span = std::ceil((bhi[a] - blo[a]) / dx);
    const double na = std::max(1.0, span) + 2.0 * pad;
    cells *= na;
    if (!(na < 2e9) || cells > double(o.max_grid_cells)) {
      std::ostringstream m;
      m << "fill_gaussians: the selected Gaussians span [" << blo[0] << ", " << bhi[0] << "] x [" << blo[1] << ", "
        << bhi[1] << "] x [" << blo[2] << ", " << bhi[2] << "] m: at cell_size " << dx << " m that is more than "
        << o.max_grid_cells << " grid cells (max_grid_cells). Use a larger cell size or a tighter selection.";
      throw InputError(m.str());
    }
    grid.n[a] = static_cast<int>(na);
    // Centre the padded grid on the centres' box.
    grid.lo[a] = T(0.5 * (blo[a] + bhi[a]) - 0.5 * na * dx);
    res.grid_origin[a] = double(grid.lo[a]);
    res.grid_dims[a] = grid.n[a];
  }
  const long long ncells = grid.cells();

  // 2. upload.
  t0 = Clock::now();
  splat::SplatViews<Mem> splats = upload_splats<ExecSpace, Mem>(cloud, selected);
  res.timings.upload = seconds_since(t0);

  // 3. field.
  t0 = Clock::now();
  const ExecSpace exec;
  Kokkos::View<splat::FieldAccum*, Mem> field("splatsim::fill::field", ncells);
  splat::OpacityFieldParams fp;
  fp.sigma_floor = double(sigma_floor);
  fp.max_radius_cells = o.max_radius_cells;
  const splat::OpacityFieldStats fs = splat::accumulate_opacity_field<T>(exec, splats, grid, fp, field);
  res.clamped = static_cast<std::size_t>(fs.clamped);
  res.field_cell_updates = fs.cell_updates;
  splats = splat::SplatViews<Mem>();  // release device copies
  res.timings.field = seconds_since(t0);

  // 4. inside cells.
  t0 = Clock::now();
  Kokkos::View<std::uint8_t*, Mem> mask(Kokkos::view_alloc(Kokkos::WithoutInitializing, "splatsim::fill::inside"), ncells);
  const long long above = splat::classify_inside(exec, field, o.threshold, mask);
  field = Kokkos::View<splat::FieldAccum*, Mem>();
  long long inside = above;
  if (o.fill_cavities) {
    const splat::CavityStats cs = splat::fill_cavities(exec, grid, mask, above);
    inside = above + cs.cavity_cells;
    res.cavity_cells = static_cast<std::size_t>(cs.cavity_cells);
    res.cavity_rounds = cs.rounds;
  }
  res.threshold_cells = static_cast<std::size_t>(above);
  res.inside_cells = static_cast<std::size_t>(inside);
  res.volume = double(inside) * dx * dx * dx;
  // Box of the inside cells: the sampler's domain.
  int ilo[3], ihi[3];
  for (int a = 0; a < 3; ++a) {
    Kokkos::MinMaxScalar<int> mm;
    const int n1 = grid.n[1], n2 = grid.n[2];
    Kokkos::parallel_reduce(
        "splatsim::fill::inside_box", Kokkos::RangePolicy<ExecSpace, Kokkos::IndexType<long long>>(exec, 0, ncells),
        KOKKOS_LAMBDA(const long long c, Kokkos::MinMaxScalar<int>& v) {
          if (!mask(c)) return;
          const int idx = a == 2 ? int(c % n2) : (a == 1 ? int((c / n2) % n1) : int(c / (static_cast<long long>(n1) * n2)));
          if (idx < v.min_val) v.min_val = idx;
          if (idx > v.max_val) v.max_val = idx;
        },
        Kokkos::MinMax<int>(mm));
    ilo[a] = mm.min_val;
    ihi[a] = mm.max_val;
  }
  if (o.keep_inside) {
    auto h = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), mask);
    res.inside.assign(h.data(), h.data() + ncells);
  }
  res.timings.inside = seconds_since(t0);
  if (inside == 0 || !o.sample) {
    res.timings.total = seconds_since(t_start);
    return res;
  }

  // 5. sampling.
  t0 = Clock::now();
  const Vec3<T> slo{{grid.lo[0] + T(ilo[0]) * grid.dx, grid.lo[1] + T(ilo[1]) * grid.dx, grid.lo[2] + T(ilo[2]) * grid.dx}};
  const Vec3<T> shi{{grid.lo[0] + T(ihi[0] + 1) * grid.dx, grid.lo[1] + T(ihi[1] + 1) * grid.dx,
                     grid.lo[2] + T(ihi[2] + 1) * grid.dx}};
  const splat::CellMaskInside<T, Mem> in_test{mask, grid, T(1) / grid.dx};
  const splat::CellMaskOverlap<T, Mem> overlap{mask, grid, T(1) / grid.dx};
  sampling::PoissonDiskOptions po;
  po.passes = o.sampler_passes;
  po.attempts = o.sampler_attempts;
  sampling::PoissonDiskStats ps;
  const T r = T(o.spacing_cells * dx);
  auto real = sampling::poisson_disk_sample<T>(exec, slo, shi, r, o.seed, in_test, po, &ps, overlap);
  res.sampler_cells = ps.cells;
  res.sampler_culled = ps.culled;
  res.sampler_seconds[0] = ps.seconds_setup;
  res.sampler_seconds[1] = ps.seconds_phases;
  res.sampler_seconds[2] = ps.seconds_compact;
  res.sampler_passes_run = ps.passes_run;
  res.real_count = static_cast<std::size_t>(real.extent(0));
  res.timings.sampling = seconds_since(t0);

  // 6. ghosts.
  t0 = Clock::now();
  Kokkos::View<T* [3], Kokkos::LayoutRight, Mem> ghosts;
  if (o.ghost_spacing > 0) {
    sampling::PoissonDiskStats gs;
    const std::uint64_t gseed = sampling::mix64(o.seed ^ 0x6A09E667F3BCC909ULL);
    ghosts = sampling::poisson_disk_sample<T>(exec, slo, shi, T(o.ghost_spacing), gseed, in_test, po, &gs, overlap,
                                              Kokkos::View<const T* [3], Kokkos::LayoutRight, Mem>(real));
    res.ghost_count = static_cast<std::size_t>(ghosts.extent(0));
  }
  res.timings.ghosts = seconds_since(t0);

  // 7. download.
  t0 = Clock::now();
  mask = Kokkos::View<std::uint8_t*, Mem>();
  const std::size_t total = res.real_count + res.ghost_count;
  res.positions.resize(total);
  res.is_ghost.assign(total, 0);
  {
    auto hr = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), real);
    for (std::size_t p = 0; p < res.real_count; ++p) res.positions[p] = {double(hr(p, 0)), double(hr(p, 1)), double(hr(p, 2))};
  }
  if (res.ghost_count > 0) {
    auto hg = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), ghosts);
    for (std::size_t p = 0; p < res.ghost_count; ++p) {
      res.positions[res.real_count + p] = {double(hg(p, 0)), double(hg(p, 1)), double(hg(p, 2))};
      res.is_ghost[res.real_count + p] = 1;
    }
  }
  res.particle_volume = total > 0 ? res.volume / double(total) : 0.0;
  res.timings.download = seconds_since(t0);
  res.timings.total = seconds_since(t_start);
  return res;
}

}  // namespace splatsim
