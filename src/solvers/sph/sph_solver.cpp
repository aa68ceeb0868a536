#include "solvers/sph/sph_solver.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <map>
#include <sstream>

#include "kernels/diagnostics/bounding_box.hpp"
#include "kernels/sph/density.hpp"
#include "kernels/sph/dfsph.hpp"
#include "kernels/sph/diagnostics.hpp"
#include "kernels/sph/forces.hpp"
#include "kernels/sph/integrate.hpp"
#include "kernels/sph/neighbours.hpp"
#include "solvers/registry.hpp"

namespace splatsim {

namespace {
constexpr int kTableSamples = 257;
constexpr int kMinNeighboursDivergence = 20;  // SPlisHSPlasH's particle-deficiency rule (3-D)
// A particle without fluid neighbours is not warm-started: its DFSPH factor is the walls' alone
// (dfsph.hpp, warm_start_where_compressed).
constexpr int kMinNeighboursWarmStart = 1;
constexpr double kDensityBlowUp = 1.5;  // rho / rho0 beyond this is a failed simulation
// Jacobi relaxation of both solves: unrelaxed sweeps (omega = 1) diverge in a thin slab between
// walls (a dam break 4 particles thick reached 88 m/s in its first solve); 0.5 converges there.
constexpr double kOmega = 0.5;

int wall_response(WallKind k) {
  switch (k) {
    case WallKind::Sticky: return sph::kSticky;
    case WallKind::Slip: return sph::kSlip;
    case WallKind::Friction: return sph::kFriction;
  }
  return sph::kSlip;
}

// Particles out of place after a cell sort (0: already in cell order).
int count_moved(const ExecSpace& exec, const Kokkos::View<int*, Device>& order, int n) {
  int moved = 0;
  Kokkos::parallel_reduce(
      "splatsim::sph::sort_moved", Kokkos::RangePolicy<ExecSpace>(exec, 0, n),
      KOKKOS_LAMBDA(const int k, int& m) { m += order(k) != k; }, moved);
  return moved;
}

template <class V>
V make_view(const char* label, int n) {
  return V(std::string(label), static_cast<size_t>(n));
}
// Initial pressure values pi = p / rho0^2 of fluid at rest under gravity: for each particle, the
// depth below the top of its object's column (particles binned into columns of width 2 r across
// the gravity direction), p = rho0 |g| depth. Exact for a resting tank, a guess the solver
// corrects elsewhere (a dam break starts with the column's hydrostatic pressure, as behind a gate).
std::vector<double> hydrostatic_pi(const Scene& scene, const std::vector<SphObjectInit>& inits) {
  const Vec3d& g = scene.sim.gravity;
  const double gn = std::sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2]);
  size_t n = 0;
  for (const SphObjectInit& init : inits) n += init.particles.size();
  std::vector<double> out(n, 0.0);
  if (gn == 0) return out;
  const double up[3] = {-g[0] / gn, -g[1] / gn, -g[2] / gn};
  // Two unit vectors across gravity.
  double e1[3] = {1, 0, 0};
  if (std::abs(up[0]) > 0.9) e1[0] = 0, e1[1] = 1;
  const double d1 = e1[0] * up[0] + e1[1] * up[1] + e1[2] * up[2];
  for (int a = 0; a < 3; ++a) e1[a] -= d1 * up[a];
  const double l1 = std::sqrt(e1[0] * e1[0] + e1[1] * e1[1] + e1[2] * e1[2]);
  for (double& c : e1) c /= l1;
  const double e2[3] = {up[1] * e1[2] - up[2] * e1[1], up[2] * e1[0] - up[0] * e1[2], up[0] * e1[1] - up[1] * e1[0]};
  const double r = sph_settings(scene).particle_radius, w = 2 * r;
  size_t q = 0;
  for (const SphObjectInit& init : inits) {
    const double rho0 = sph_spec(scene.objects[size_t(init.scene_index)]).material.density;
    std::map<std::pair<long, long>, double> top;
    auto key = [&](const Vec3d& x) {
      return std::make_pair(static_cast<long>(std::floor((x[0] * e1[0] + x[1] * e1[1] + x[2] * e1[2]) / w + 0.5)),
                            static_cast<long>(std::floor((x[0] * e2[0] + x[1] * e2[1] + x[2] * e2[2]) / w + 0.5)));
    };
    auto height = [&](const Vec3d& x) { return x[0] * up[0] + x[1] * up[1] + x[2] * up[2]; };
    for (const Vec3d& x : init.particles) {
      auto it = top.find(key(x));
      if (it == top.end()) top.emplace(key(x), height(x));
      else it->second = std::max(it->second, height(x));
    }
    for (const Vec3d& x : init.particles) {
      const double depth = top[key(x)] + r - height(x);  // the surface half a spacing above the top particle
      out[q++] = gn * depth / rho0;                        // p / rho0^2 with p = rho0 |g| depth
    }
  }
  return out;
}
}  // namespace

std::vector<std::string> sph_effects(const Scene& scene, const std::vector<int>& objects) {
  const SphSettings& s = sph_settings(scene);
  std::vector<std::string> e = {"sph:" + s.method, "sph_kernel:" + s.kernel};
  bool visc = false, xsph = false;
  for (int i : objects) {
    const SphMaterialSpec& m = sph_spec(scene.objects[size_t(i)]).material;
    visc = visc || m.viscosity > 0;
    xsph = xsph || m.xsph > 0;
  }
  if (visc) e.push_back("sph_viscosity:morris");
  if (xsph) e.push_back("sph_viscosity:xsph");
  const Vec3d& g = scene.sim.gravity;
  if (g[0] != 0 || g[1] != 0 || g[2] != 0) e.push_back("gravity");
  if (!scene.colliders.empty()) e.push_back("sdf_colliders:" + std::to_string(scene.colliders.size()));
  if (scene.splat.collider.enabled) e.push_back("background_collider");
  return e;
}

SphSolver::SphSolver(const Scene& scene, const Assets& assets, std::vector<SphObjectInit> inits)
    : settings_(sph_settings(scene)) {
  dfsph_ = settings_.method == "dfsph";
  const double r = settings_.particle_radius, h = settings_.support();
  const int kind = settings_.kernel == "wendland_c2" ? sph::kWendlandC2 : sph::kCubicSpline;
  kernel_ = sph::SmoothingKernel<Real>::make(kind, Real(h));
  for (int a = 0; a < 3; ++a) {
    gravity_[a] = Real(scene.sim.gravity[a]);
    lo_[a] = Real(scene.domain.min[a]);
    hi_[a] = Real(scene.domain.max[a]);
  }
  wall_kind_ = wall_response(scene.domain.boundary);
  wall_friction_ = Real(scene.domain.friction);
  margin_ = Real(0.5 * r);

  // Boundary table (Psi, A) on the device.
  const std::vector<double> tab = sph_boundary_table(kind, h, r, kTableSamples);
  table_.f = Kokkos::View<Real* [2], Device>("splatsim::sph::boundary_table", kTableSamples);
  auto ht = Kokkos::create_mirror_view(table_.f);
  for (int k = 0; k < kTableSamples; ++k) ht(k, 0) = Real(tab[size_t(k) * 2]), ht(k, 1) = Real(tab[size_t(k) * 2 + 1]);
  Kokkos::deep_copy(table_.f, ht);
  table_.h = Real(h);
  table_.n = kTableSamples;
  table_.inv_step = Real((kTableSamples - 1) / (2 * h));
  const std::array<double, 2> overlap = sph_wall_overlap(kind, h, r);
  wall_k2_ = Real(overlap[0]);
  wall_k3_ = Real(overlap[1]);

  // Particles: a lattice particle's mass gives it the rest density (sph_lattice_kernel_sum).
  const double lattice_sum = sph_lattice_kernel_sum(kind, h, r);
  int n = 0;
  for (const SphObjectInit& init : inits) n += static_cast<int>(init.particles.size());
  p_.x = make_view<decltype(p_.x)>("splatsim::sph::x", n);
  p_.v = make_view<decltype(p_.v)>("splatsim::sph::v", n);
  p_.a = make_view<decltype(p_.a)>("splatsim::sph::a", n);
  p_.mass = make_view<decltype(p_.mass)>("splatsim::sph::mass", n);
  p_.rho0 = make_view<decltype(p_.rho0)>("splatsim::sph::rho0", n);
  p_.object = make_view<decltype(p_.object)>("splatsim::sph::object", n);
  p_.original = make_view<decltype(p_.original)>("splatsim::sph::original", n);
  p_.rho = make_view<decltype(p_.rho)>("splatsim::sph::rho", n);
  p_.alpha = make_view<decltype(p_.alpha)>("splatsim::sph::alpha", n);
  p_.pi = make_view<decltype(p_.pi)>("splatsim::sph::pi", n);
  p_.pi_v = make_view<decltype(p_.pi_v)>("splatsim::sph::pi_v", n);
  p_.err = make_view<decltype(p_.err)>("splatsim::sph::err", n);
  p_.psi = make_view<decltype(p_.psi)>("splatsim::sph::psi", n);
  p_.gpsi = make_view<decltype(p_.gpsi)>("splatsim::sph::gpsi", n);
  p_.nbr_count = make_view<decltype(p_.nbr_count)>("splatsim::sph::nbr_count", n);
  p_.nbr = decltype(p_.nbr)("splatsim::sph::nbr", static_cast<size_t>(n), kInitialNeighbours);
  p_.gw = decltype(p_.gw)("splatsim::sph::gw", static_cast<size_t>(n), kInitialNeighbours);
  const int nobj = static_cast<int>(inits.size());
  params_.mu = make_view<Kokkos::View<Real*, Device>>("splatsim::sph::mu", nobj);
  params_.xsph = make_view<Kokkos::View<Real*, Device>>("splatsim::sph::xsph", nobj);
  stiffness_ = make_view<Kokkos::View<Real*, Device>>("splatsim::sph::stiffness", nobj);
  auto hx = Kokkos::create_mirror_view(p_.x);
  auto hv = Kokkos::create_mirror_view(p_.v);
  auto hm = Kokkos::create_mirror_view(p_.mass);
  auto hr0 = Kokkos::create_mirror_view(p_.rho0);
  auto ho = Kokkos::create_mirror_view(p_.object);
  auto hor = Kokkos::create_mirror_view(p_.original);
  auto hmu = Kokkos::create_mirror_view(params_.mu);
  auto hxs = Kokkos::create_mirror_view(params_.xsph);
  auto hk = Kokkos::create_mirror_view(stiffness_);
  int q = 0;
  double max_v2 = 0;
  for (int k = 0; k < nobj; ++k) {
    const ObjectSpec& o = scene.objects[size_t(inits[size_t(k)].scene_index)];
    ObjectRange range;
    range.name = o.name;
    range.begin = q;
    range.material = sph_spec(o).material;
    range.color = o.color;
    range.opacity = o.opacity;
    const SphMaterialSpec& m = range.material;
    hmu(k) = Real(m.viscosity);
    hxs(k) = Real(m.xsph);
    hk(k) = Real(m.stiffness);
    viscous_ = viscous_ || m.viscosity > 0;
    any_xsph_ = any_xsph_ || m.xsph > 0;
    max_wave_speed_ = std::max(max_wave_speed_, std::sqrt(m.stiffness));
    max_nu_ = std::max(max_nu_, m.viscosity / m.density);
    max_v2 = std::max(max_v2, o.velocity[0] * o.velocity[0] + o.velocity[1] * o.velocity[1] + o.velocity[2] * o.velocity[2]);
    for (const Vec3d& y : inits[size_t(k)].particles) {
      for (int a = 0; a < 3; ++a) hx(q, a) = Real(y[a]), hv(q, a) = Real(o.velocity[a]);
      hm(q) = Real(m.density / lattice_sum);
      hr0(q) = Real(m.density);
      ho(q) = k;
      hor(q) = q;
      ++q;
    }
    range.end = q;
    objects_.push_back(range);
  }
  if (dfsph_) {  // the first constant-density solve warm-starts from the resting columns' pressure
    const std::vector<double> pi0 = hydrostatic_pi(scene, inits);
    auto hpi = Kokkos::create_mirror_view(p_.pi);
    for (int i = 0; i < n; ++i) hpi(i) = Real(pi0[size_t(i)]);
    Kokkos::deep_copy(p_.pi, hpi);
  }
  Kokkos::deep_copy(p_.x, hx);
  Kokkos::deep_copy(p_.v, hv);
  Kokkos::deep_copy(p_.mass, hm);
  Kokkos::deep_copy(p_.rho0, hr0);
  Kokkos::deep_copy(p_.object, ho);
  Kokkos::deep_copy(p_.original, hor);
  Kokkos::deep_copy(params_.mu, hmu);
  Kokkos::deep_copy(params_.xsph, hxs);
  Kokkos::deep_copy(stiffness_, hk);
  Kokkos::deep_copy(p_.rho, hr0);
  max_v2_ = Real(max_v2);

  // Neighbour grid: cells of size >= h / kNeighbourReach over the domain.
  int cells[3];
  Real origin[3];
  const double hc = h / kNeighbourReach;
  for (int a = 0; a < 3; ++a) {
    cells[a] = std::max(1, static_cast<int>(std::floor((scene.domain.max[a] - scene.domain.min[a]) / hc)));
    origin[a] = lo_[a];
  }
  Real cell = Real(hc);
  for (int a = 0; a < 3; ++a) cell = std::max(cell, Real((scene.domain.max[a] - scene.domain.min[a]) / cells[a]));
  grid_ = spatial::make_cell_grid(origin, cell, cells);
  scratch3_ = make_view<decltype(scratch3_)>("splatsim::sph::scratch3", n);
  scratch1_ = make_view<decltype(scratch1_)>("splatsim::sph::scratch1", n);
  scratchi_ = make_view<decltype(scratchi_)>("splatsim::sph::scratchi", n);

  colliders_ = make_mpm_colliders(scene, assets);
  face_.x = p_.x;
  face_.v = p_.v;
  face_.mass = p_.mass;
  face_.inv_mass = Kokkos::View<Real*, Device>("splatsim::sph::inv_mass", static_cast<size_t>(n));
  face_.max_radius = Real(r);
  face_.radius = Kokkos::View<Real*, Device>("splatsim::sph::radius", static_cast<size_t>(n));
  Kokkos::deep_copy(face_.radius, Real(r));
}

std::size_t SphSolver::device_bytes() const {
  const size_t n = static_cast<size_t>(p_.size());
  const size_t reals = 3 * 3 + 9 + 3 + 3 + 1;  // x v a gpsi; mass rho0 rho alpha pi pi_v err psi; scratch
  const size_t ints = 3 + 2 + p_.nbr.extent(1);
  return n * ((reals + p_.gw.extent(1)) * sizeof(Real) + ints * sizeof(int)) + cells_.count.span() * 2 * sizeof(int) +
         table_.f.span() * sizeof(Real);
}

double SphSolver::stable_dt(double cfl) const {
  const double r = settings_.particle_radius, h = settings_.support();
  const double vmax = std::sqrt(static_cast<double>(max_v2_));
  double dt = 1e30;
  // CFL on the particle diameter (SPlisHSPlasH); WCSPH also on the sound speed (Monaghan 1992).
  const double speed = (dfsph_ ? 0.0 : max_wave_speed_) + (std::isfinite(vmax) ? vmax : 0.0);
  if (speed > 0) dt = cfl * 2 * r / speed;
  if (max_nu_ > 0) dt = std::min(dt, 0.125 * 0.25 * h * h / max_nu_);  // explicit viscosity, h/2 the smoothing length
  return dt;
}

void SphSolver::sort_and_search(const ExecSpace& exec) {
  spatial::build_cell_list(exec, p_.x, grid_, cells_);
  const auto order = cells_.order;
  if (count_moved(exec, order, p_.size()) > 0) {
    // Every per-particle array that lives across substeps (the rest is recomputed).
    spatial::apply_permutation(exec, order, p_.x, scratch3_);
    spatial::apply_permutation(exec, order, p_.v, scratch3_);
    spatial::apply_permutation(exec, order, p_.mass, scratch1_);
    spatial::apply_permutation(exec, order, p_.rho0, scratch1_);
    spatial::apply_permutation(exec, order, p_.pi, scratch1_);
    spatial::apply_permutation(exec, order, p_.pi_v, scratch1_);
    spatial::apply_permutation(exec, order, p_.object, scratchi_);
    spatial::apply_permutation(exec, order, p_.original, scratchi_);
    // Cell c now holds start(c) .. start(c + 1) - 1 (the neighbour search's assumption).
  }
  for (;;) {
    const int most = sph::build_neighbours(exec, p_, grid_, cells_, kernel_.h, kNeighbourReach);
    if (most <= static_cast<int>(p_.nbr.extent(1))) break;
    p_.nbr = decltype(p_.nbr)(Kokkos::view_alloc(Kokkos::WithoutInitializing, "splatsim::sph::nbr"),
                              static_cast<size_t>(p_.size()), static_cast<size_t>(most + 16));
    p_.gw = decltype(p_.gw)(Kokkos::view_alloc(Kokkos::WithoutInitializing, "splatsim::sph::gw"),
                            static_cast<size_t>(p_.size()), static_cast<size_t>(most + 16));
  }
  sph::wall_boundary(exec, p_, table_, lo_, hi_, wall_k2_, wall_k3_);
  for (const MpmCollider& c : colliders_) sph::sdf_boundary(exec, p_, table_, c.sdf);
}

void SphSolver::predict(const StepContext& ctx) {
  const ExecSpace& exec = ctx.exec;
  const Real dt = Real(ctx.dt);
  if (p_.size() == 0) return;
  sort_and_search(exec);
  if (face_.readers > 0) {  // after the sort, which permutes the masses too
    particle_bounds(exec, p_.size(), p_.x, p_.v, face_.lo, face_.hi, face_.max_speed);
    auto m = p_.mass;
    auto w = face_.inv_mass;
    Kokkos::parallel_for("splatsim::sph::inv_mass", Kokkos::RangePolicy<ExecSpace>(exec, 0, p_.size()),
                         KOKKOS_LAMBDA(const int i) { w(i) = Real(1) / m(i); });
  }
  if (face_.moving_boundaries) add_moving_boundaries(exec);  // the box above is fresh: the coupler reads the face
  max_density_ratio_ = sph::density_and_factor(exec, p_, kernel_, dfsph_);
  if (dfsph_) {
    divergence_solve(ctx);
    sph::accelerations(exec, p_, params_, kernel_, gravity_, viscous_, false);
  } else {
    sph::tait_pressure(exec, p_, stiffness_);
    sph::accelerations(exec, p_, params_, kernel_, gravity_, viscous_, true);
  }
  sph::kick(exec, p_, dt);
}

void SphSolver::divergence_solve(const StepContext& ctx) {
  const ExecSpace& exec = ctx.exec;
  const Real dt = Real(ctx.dt);
  // Warm start: half of last substep's divergence pressure, where the fluid is compressing.
  sph::density_error(exec, p_, kernel_, dt, 0, kMinNeighboursDivergence);
  sph::warm_start_where_compressed(exec, p_, p_.pi_v, Real(0.5), kMinNeighboursWarmStart);
  sph::apply_pressure(exec, p_, kernel_, dt, Real(1), p_.pi_v);
  double err = sph::density_error(exec, p_, kernel_, dt, 0, kMinNeighboursDivergence) * ctx.dt;
  int it = 0;
  while ((err > settings_.divergence_tolerance || it < 1) && it < settings_.max_iterations) {
    sph::pressure_sweep(exec, p_, kernel_, dt, Real(kOmega) / dt, p_.pi_v);
    err = sph::density_error(exec, p_, kernel_, dt, 0, kMinNeighboursDivergence) * ctx.dt;
    ++it;
  }
  if (err > settings_.divergence_tolerance) ++counters_.unconverged;
  counters_.last_divergence_iterations = it;
  counters_.divergence_iterations += it;
  counters_.last_divergence_error = err;
}

void SphSolver::density_solve(const StepContext& ctx) {
  const ExecSpace& exec = ctx.exec;
  const Real dt = Real(ctx.dt);
  // Warm start: last substep's pressure, kept where the predicted density is above rest.
  sph::density_error(exec, p_, kernel_, dt, 1, 0);
  sph::warm_start_where_compressed(exec, p_, p_.pi, Real(1), kMinNeighboursWarmStart);
  sph::apply_pressure(exec, p_, kernel_, dt, Real(1), p_.pi);
  double err = sph::density_error(exec, p_, kernel_, dt, 1, 0);
  int it = 0;
  // The first solve corrects the guessed hydrostatic start (see hydrostatic_pi): it aims at a 100
  // times tighter tolerance, within the same max_iterations (more Jacobi sweeps from that start
  // diverged in a thin slab: a dam break 4 particles thick at r = a / 60).
  const bool first = counters_.substeps == 0;
  const double tol = first ? 0.01 * settings_.density_tolerance : settings_.density_tolerance;
  const int most = settings_.max_iterations;
  while ((err > tol || it < 2) && it < most) {
    sph::pressure_sweep(exec, p_, kernel_, dt, Real(kOmega) / (dt * dt), p_.pi);
    err = sph::density_error(exec, p_, kernel_, dt, 1, 0);
    ++it;
  }
  if (err > settings_.density_tolerance) ++counters_.unconverged;
  counters_.last_density_iterations = it;
  counters_.density_iterations += it;
  counters_.max_density_iterations = std::max(counters_.max_density_iterations, it);
  counters_.last_density_error = err;
}

void SphSolver::project(const StepContext& ctx) {
  if (dfsph_ && p_.size() > 0) density_solve(ctx);
  if (face_.moving_boundaries && p_.size() > 0) moving_boundary_reactions(ctx);
}

void SphSolver::finish(const StepContext& ctx) {
  const ExecSpace& exec = ctx.exec;
  const Real dt = Real(ctx.dt);
  ++counters_.substeps;
  if (p_.size() == 0) return;
  if (any_xsph_) sph::xsph(exec, p_, params_, kernel_);
  sph::trial_positions(exec, p_, dt);
  for (const MpmCollider& c : colliders_) {
    const int kind = c.wall == mpm::kWallSticky ? sph::kSticky : (c.wall == mpm::kWallSlip ? sph::kSlip : sph::kFriction);
    sph::collide_sdf(exec, p_, c.sdf, margin_, kind, c.friction);
  }
  if (face_.moving_boundaries) push_out_of_moving_boundaries(exec, ctx.dt);
  max_v2_ = sph::move_inside_walls(exec, p_, lo_, hi_, margin_, wall_kind_, wall_friction_);
}

void SphSolver::check(const StepContext& ctx) const {
  const bool bad_v = !(max_v2_ < Real(1e299));
  const bool blown = !(max_density_ratio_ < Real(kDensityBlowUp));
  if (!bad_v && !blown) return;
  const double t = ctx.t_end(), dt = ctx.dt;
  const auto describe = [&](int index) {  // current index -> "object 'name' (sph), particle k"
    auto horig = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p_.original);
    const int q = horig(index);
    for (const ObjectRange& o : objects_)
      if (q >= o.begin && q < o.end)
        return "object '" + o.name + "' (sph), particle " + std::to_string(q - o.begin);
    return std::string("sph particle ") + std::to_string(q);
  };
  std::ostringstream os;
  os << "numerical failure: ";
  const Real slack = Real(1e-6) * (hi_[0] - lo_[0] + hi_[1] - lo_[1] + hi_[2] - lo_[2]);
  const int bad = sph::first_bad_particle(ExecSpace(), p_, lo_, hi_, slack);
  if (bad >= 0) {
    os << describe(bad) << ", has a non-finite position, velocity or density, or left the domain";
  } else {
    // The densest particle.
    auto hr = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p_.rho);
    auto hr0 = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p_.rho0);
    int worst = 0;
    for (int i = 1; i < p_.size(); ++i)
      if (hr(i) / hr0(i) > hr(worst) / hr0(worst)) worst = i;
    os << describe(worst) << ", has density " << double(hr(worst)) << " kg/m^3, " << double(hr(worst) / hr0(worst))
       << " times its rest density (the density error blew up)";
  }
  os << " at t = " << t << " s (last substep dt = " << dt << " s). Try a smaller simulation.max_dt or cfl"
     << (dfsph_ ? "." : ", or a larger stiffness.");
  throw NumericalError(os.str());
}

std::vector<int> SphSolver::export_order() const {
  auto horig = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p_.original);
  std::vector<int> at(static_cast<size_t>(p_.size()));
  for (int i = 0; i < p_.size(); ++i) at[size_t(horig(i))] = i;
  return at;
}

std::vector<double> SphSolver::densities() const {
  auto hr = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p_.rho);
  const std::vector<int> at = export_order();
  std::vector<double> out(at.size());
  for (size_t q = 0; q < at.size(); ++q) out[q] = hr(at[q]);
  return out;
}

// p = pi rho^2: the equation of state's (WCSPH) pressure, or DFSPH's constant-density pressure
// (the warm-started pi of the density solve). The divergence solve's pi_v is left out: it only
// acts where the fluid compresses (its values are never negative), so in a ringing tank its
// average is a positive bias (+9 % of rho g (H - z) in test_sph_hydrostatic), not a pressure.
std::vector<double> SphSolver::pressures() const {
  auto hr = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p_.rho);
  auto hp = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p_.pi);
  const std::vector<int> at = export_order();
  std::vector<double> out(at.size());
  for (size_t q = 0; q < at.size(); ++q) {
    const int i = at[q];
    out[q] = double(hp(i)) * double(hr(i)) * double(hr(i));
  }
  return out;
}

void SphSolver::append_state(StateFrame& frame) const {
  auto hx = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p_.x);
  auto hv = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p_.v);
  const std::vector<int> at = export_order();
  const std::vector<double> rho = densities(), pr = pressures();
  for (const ObjectRange& o : objects_) {
    ObjectState s;
    s.name = o.name;
    s.solver = "sph";
    s.count = static_cast<size_t>(o.end - o.begin);
    s.x.reserve(s.count * 3);
    s.v.reserve(s.count * 3);
    s.F.reserve(s.count * 9);
    ObjectState::Scalar srho{"rho", "kg/m^3", {}}, sp{"p", "Pa", {}};
    for (int q = o.begin; q < o.end; ++q) {
      const int i = at[size_t(q)];
      for (int a = 0; a < 3; ++a) {
        s.x.push_back(hx(i, a));
        s.v.push_back(hv(i, a));
        for (int b = 0; b < 3; ++b) s.F.push_back(a == b ? 1.0 : 0.0);  // a fluid has no deformation gradient
      }
      srho.values.push_back(rho[size_t(q)]);
      sp.values.push_back(pr[size_t(q)]);
    }
    s.scalars.push_back(std::move(srho));
    s.scalars.push_back(std::move(sp));
    frame.objects.push_back(std::move(s));
  }
}

// Each particle an isotropic Gaussian: sigma the radius of the sphere of its lattice volume
// (2 r)^3, the object's colour and opacity.
void SphSolver::append_gaussians(GaussianCloud& cloud) const {
  auto hx = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p_.x);
  const std::vector<int> at = export_order();
  const double r = settings_.particle_radius;
  const float log_sigma = static_cast<float>(std::log(std::cbrt(3 * 8 * r * r * r / (4 * M_PI))));
  for (const ObjectRange& o : objects_) {
    const float logit = static_cast<float>(std::log(o.opacity / (1 - o.opacity)));
    size_t g = cloud.count;
    cloud.resize(g + size_t(o.end - o.begin));
    for (int q = o.begin; q < o.end; ++q, ++g) {
      const int i = at[size_t(q)];
      for (int a = 0; a < 3; ++a) {
        cloud.xyz[g * 3 + a] = static_cast<float>(hx(i, a));
        cloud.f_dc[g * 3 + a] = static_cast<float>((o.color[a] - 0.5) / kShC0);
        cloud.scale[g * 3 + a] = log_sigma;
      }
      cloud.rot[g * 4] = 1.0f;
      for (int c = 1; c < 4; ++c) cloud.rot[g * 4 + c] = 0.0f;
      cloud.opacity[g] = logit;
    }
  }
}

EnergyBudget SphSolver::energy() const {
  double m[8];
  sph::particle_moments(ExecSpace(), p_, m);
  EnergyBudget e;
  e.kinetic = m[4];
  e.potential = -(gravity_[0] * m[5] + gravity_[1] * m[6] + gravity_[2] * m[7]);
  return e;
}

std::vector<std::pair<std::string, double>> SphSolver::counters() const {
  std::vector<std::pair<std::string, double>> c = {{"substeps", double(counters_.substeps)}};
  if (face_.moving_boundaries) {
    c.push_back({"moving_boundary_launches", double(counters_.moving_launches)});
    c.push_back({"moving_boundary_launches_skipped", double(counters_.moving_skipped)});
    for (int a = 0; a < 3; ++a)
      c.push_back({std::string("moving_boundary_pressure_impulse_") + "xyz"[a] + "_Ns", counters_.moving_impulse[a]});
  }
  if (!dfsph_) return c;
  const double steps = counters_.substeps > 0 ? double(counters_.substeps) : 1.0;
  c.push_back({"divergence_iterations", double(counters_.divergence_iterations)});
  c.push_back({"density_iterations", double(counters_.density_iterations)});
  c.push_back({"mean_divergence_iterations_per_substep", double(counters_.divergence_iterations) / steps});
  c.push_back({"mean_density_iterations_per_substep", double(counters_.density_iterations) / steps});
  c.push_back({"max_density_iterations", double(counters_.max_density_iterations)});
  c.push_back({"last_density_error", counters_.last_density_error});
  c.push_back({"unconverged_solves", double(counters_.unconverged)});
  return c;
}

void register_sph_solver(SolverRegistry& registry) {
  SolverInfo info;
  info.name = "sph";
  info.description = "SPH fluids: DFSPH or WCSPH, boundaries from the domain walls and collider SDFs";
  info.effects = sph_effects;
  info.create = [](const Scene& scene, const Assets& assets, const std::vector<int>& objects) -> std::unique_ptr<Solver> {
    return std::make_unique<SphSolver>(scene, assets, prepare_sph_objects(scene, assets, objects));
  };
  info.validate = [](const Scene& scene, const Assets& assets, const std::vector<int>& objects) {
    prepare_sph_objects(scene, assets, objects);
    return std::vector<std::string>{};
  };
  info.memory = sph_memory_estimate;  // sph_memory.cpp
  info.scene_keys = register_sph_keys;
  registry.add(std::move(info));
}

}  // namespace splatsim
