// Rigid bodies as moving boundaries of the SPH fluid (ParticleFace::moving_boundaries, set by the
// rigid <-> SPH coupler): their shapes' Psi and grad Psi from equivalent-plane distance maps
// (kernels/sph/volume_map.hpp), the density rate relative to the body, and the reaction of the
// boundary pressure into the bodies' fixed-point accumulator (kernels/sph/moving_boundary.hpp).
#include <algorithm>
#include <cmath>

#include "kernels/diagnostics/bounding_box.hpp"
#include "kernels/sph/moving_boundary.hpp"
#include "kernels/sph/volume_map.hpp"
#include "solvers/sph/sph_solver.hpp"

namespace splatsim {

namespace {
constexpr int kSamplesPerH = 4;     // support offsets: a lattice of h/4 (about 260 inside |y| < h)
constexpr int kPlaneSamples = 1025;  // F_plane over [-h, h]

// Offsets filling the support (x, y, z, weight rows; weights W(|y|) summing to 1).
std::vector<double> support_samples(const sph::SmoothingKernel<Real>& K, int per_h) {
  std::vector<double> out;
  const double h = K.h, s = h / per_h;
  double sum = 0;
  for (int i = -per_h; i < per_h; ++i)
    for (int j = -per_h; j < per_h; ++j)
      for (int k = -per_h; k < per_h; ++k) {
        const double y[3] = {s * (i + 0.5), s * (j + 0.5), s * (k + 0.5)};
        const double q = std::sqrt(y[0] * y[0] + y[1] * y[1] + y[2] * y[2]);
        if (!(q < h)) continue;
        const double w = K.W(Real(q));
        out.insert(out.end(), {y[0], y[1], y[2], w});
        sum += w;
      }
  for (size_t k = 3; k < out.size(); k += 4) out[k] /= sum;
  return out;
}

// The shape's solid in its own frame, a box (m).
void local_extent(const geometry::SdfSampler<Real, Device>& s, const Real wlo[3], const Real whi[3], Real lo[3],
                  Real hi[3]) {
  const geometry::SdfShape<Real>& g = s.shape;
  Real e[3] = {g.a[0], g.a[1], g.a[2]};
  switch (g.kind) {
    case geometry::SdfKind::Grid:
      for (int a = 0; a < 3; ++a) lo[a] = s.origin[a], hi[a] = s.hi[a];
      return;
    case geometry::SdfKind::Box: break;
    case geometry::SdfKind::Sphere: e[0] = e[1] = e[2] = g.a[0]; break;
    case geometry::SdfKind::Capsule: e[0] = e[1] = g.a[0], e[2] = g.a[1] + g.a[0]; break;
    case geometry::SdfKind::Cylinder: e[0] = e[1] = g.a[0], e[2] = g.a[1]; break;
    default: {  // a plane: the world box about the shape's origin, in its frame (conservative)
      Real ext = 0;
      for (int a = 0; a < 3; ++a) ext = std::max({ext, std::abs(wlo[a] - g.t[a]), std::abs(whi[a] - g.t[a])});
      e[0] = e[1] = e[2] = ext;
    }
  }
  for (int a = 0; a < 3; ++a) lo[a] = -e[a], hi[a] = e[a];
}
}  // namespace

void SphSolver::build_volume_map(const ExecSpace& exec, size_t k) {
  const BodyShape& s = face_.moving_boundaries->shapes[k];
  const Real h = kernel_.h, dx = Real(2 * settings_.particle_radius);  // the map is smooth on the scale h = 4r
  if (map_samples_.extent(0) == 0) {
    const std::vector<double> hs = support_samples(kernel_, kSamplesPerH);
    map_spacing_ = h / Real(kSamplesPerH);
    map_samples_ = decltype(map_samples_)("splatsim::sph::map_samples", hs.size() / 4);
    auto hm = Kokkos::create_mirror_view(map_samples_);
    for (size_t q = 0; q < hs.size() / 4; ++q)
      for (int c = 0; c < 4; ++c) hm(q, c) = Real(hs[q * 4 + size_t(c)]);
    Kokkos::deep_copy(map_samples_, hm);
    map_fplane_ = decltype(map_fplane_)("splatsim::sph::map_plane", kPlaneSamples);
    auto hf = Kokkos::create_mirror_view(map_fplane_);
    for (int q = 0; q < kPlaneSamples; ++q) {  // the same sum for a half-space at distance d
      const double d = -double(h) + 2 * double(h) * q / (kPlaneSamples - 1);
      double f = 0;
      for (size_t m = 0; m < hs.size(); m += 4) f += hs[m + 3] * double(sph::solid_ramp(Real(d + hs[m + 2]), map_spacing_));
      hf(q) = Real(f);
    }
    Kokkos::deep_copy(map_fplane_, hf);
  }
  Real lo[3], hi[3];
  local_extent(s.sdf, s.lo, s.hi, lo, hi);
  geometry::SdfGrid<Device> g;
  g.dx = double(dx);
  for (int a = 0; a < 3; ++a) {
    g.origin[a] = double(lo[a] - h - 2 * dx);
    g.n[a] = int(std::ceil(double(hi[a] - lo[a] + 2 * h + 4 * dx) / double(dx))) + 1;
  }
  g.dist = decltype(g.dist)("splatsim::sph::volume_map", size_t(g.n[0]), size_t(g.n[1]), size_t(g.n[2]));
  const Real origin[3] = {Real(g.origin[0]), Real(g.origin[1]), Real(g.origin[2])};
  sph::build_volume_map(exec, g.dist, origin, dx, s.sdf.shape.R, s.sdf.shape.t, s.sdf,
                        Kokkos::View<const Real* [4], Device>(map_samples_), map_spacing_,
                        Kokkos::View<const Real*, Device>(map_fplane_), h);
  maps_[k] = geometry::make_sdf_sampler<Real, Device>(g, s.sdf.shape);
}

// Body shapes as moving boundaries. The rigid solver's predict, earlier in registry order, has
// placed them at the substep's start with their links' twists.
void SphSolver::add_moving_boundaries(const ExecSpace& exec) {
  const BodyFace& bodies = *face_.moving_boundaries;
  if (p_.vpsi.extent(0) != size_t(p_.size())) p_.vpsi = decltype(p_.vpsi)("splatsim::sph::vpsi", size_t(p_.size()));
  Kokkos::deep_copy(exec, p_.vpsi, Real(0));
  moving_near_.assign(bodies.shapes.size(), 0);
  maps_.resize(bodies.shapes.size());
  const Kokkos::View<const BodyLinkState*, Device> links = bodies.links;
  for (size_t k = 0; k < bodies.shapes.size(); ++k) {
    const BodyShape& s = bodies.shapes[k];
    if (!boxes_overlap(s.lo, s.hi, kernel_.h, face_.lo, face_.hi, Real(0))) {
      ++counters_.moving_skipped;
      continue;
    }
    if (maps_[k].dist.extent(0) == 0) build_volume_map(exec, k);
    for (int a = 0; a < 3; ++a) {  // the map moves with the shape
      maps_[k].shape.t[a] = s.sdf.shape.t[a];
      for (int b = 0; b < 3; ++b) maps_[k].shape.R[a][b] = s.sdf.shape.R[a][b];
    }
    moving_near_[k] = 1;
    ++counters_.moving_launches;
    sph::moving_boundary(exec, p_, p_.vpsi, table_, maps_[k], s.lo, s.hi, links, s.link);
  }
}

// The reaction of each moving boundary's pressure this substep, into the bodies' accumulator.
void SphSolver::moving_boundary_reactions(const StepContext& ctx) {
  BodyFace& bodies = *face_.moving_boundaries;
  if (moving_near_.size() != bodies.shapes.size()) return;
  auto hl = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), bodies.links);
  const auto totals = [&](long long t[3]) {
    auto h = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), bodies.impulse);
    t[0] = t[1] = t[2] = 0;
    for (size_t l = 0; l < h.extent(0); ++l)
      for (int a = 0; a < 3; ++a) t[a] += h(l, a);
  };
  long long before[3] = {0, 0, 0};
  bool first = true;
  const Kokkos::View<const BodyLinkState*, Device> links = bodies.links;
  for (size_t k = 0; k < bodies.shapes.size(); ++k) {
    const BodyShape& s = bodies.shapes[k];
    if (!moving_near_[k] || s.link < 0 || !hl(s.link).dynamic) continue;  // a fixed body takes no reaction
    if (first) totals(before), first = false;
    sph::moving_boundary_reaction(ctx.exec, p_, table_, maps_[k], s.lo, s.hi, Real(ctx.dt), dfsph_, links, s.link,
                                  bodies.linear_quantum, bodies.angular_quantum, bodies.impulse);
  }
  if (first) return;
  long long after[3];
  totals(after);
  for (int a = 0; a < 3; ++a) counters_.moving_impulse[a] += double(after[a] - before[a]) * bodies.linear_quantum;
}

}  // namespace splatsim

namespace splatsim {

// Moving shapes' hard boundary on the paths' ends (finish, before the wall clamp).
void SphSolver::push_out_of_moving_boundaries(const ExecSpace& exec, double dt) {
  const BodyFace& bodies = *face_.moving_boundaries;
  if (moving_near_.size() != bodies.shapes.size()) return;
  const Kokkos::View<const BodyLinkState*, Device> links = bodies.links;
  // A shape moves less than h per substep (the coupler's stable_dt keeps it under cfl 2r).
  const Real reach = kernel_.h;
  for (size_t k = 0; k < bodies.shapes.size(); ++k) {
    if (!moving_near_[k]) continue;
    const BodyShape& s = bodies.shapes[k];
    sph::push_out_of_moving(exec, p_, s.sdf, s.lo, s.hi, reach, Real(dt), margin_, links, s.link);
  }
}

}  // namespace splatsim
