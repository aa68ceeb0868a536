#include "solvers/xpbd/xpbd_solver.hpp"

#include <algorithm>
#include <cmath>
#include <set>
#include <sstream>

#include "kernels/diagnostics/bounding_box.hpp"
#include "kernels/mpm/state.hpp"  // mpm::kWall* of the colliders
#include "kernels/xpbd/collision.hpp"
#include "kernels/xpbd/diagnostics.hpp"
#include "kernels/xpbd/integrate.hpp"
#include "kernels/xpbd/lattice_inside.hpp"
#include "kernels/xpbd/project.hpp"
#include "kernels/xpbd/self_collision.hpp"
#include "kernels/xpbd/triangle_gaussians.hpp"
#include "scene/scene_table.hpp"
#include "solvers/registry.hpp"

namespace splatsim {

namespace {
int response_of(WallKind k) {
  switch (k) {
    case WallKind::Sticky: return xpbd::kSticky;
    case WallKind::Slip: return xpbd::kSlip;
    case WallKind::Friction: return xpbd::kFriction;
  }
  return xpbd::kSlip;
}

template <class C>
xpbd::ConstraintSet<C, Real, Device> upload(const XpbdHostConstraints& h) {
  xpbd::ConstraintSet<C, Real, Device> s;
  const int n = h.size();
  s.idx = decltype(s.idx)(std::string("splatsim::xpbd::") + C::name + "_idx", n);
  s.params = decltype(s.params)(std::string("splatsim::xpbd::") + C::name + "_params", n);
  s.compliance = decltype(s.compliance)(std::string("splatsim::xpbd::") + C::name + "_compliance", n);
  s.lambda = decltype(s.lambda)(std::string("splatsim::xpbd::") + C::name + "_lambda", n);
  auto hi = Kokkos::create_mirror_view(s.idx);
  auto hp = Kokkos::create_mirror_view(s.params);
  auto hc = Kokkos::create_mirror_view(s.compliance);
  for (int c = 0; c < n; ++c) {
    for (int k = 0; k < C::arity; ++k) hi(c, k) = h.idx[size_t(c * C::arity + k)];
    for (int k = 0; k < C::num_params; ++k) hp(c, k) = Real(h.params[size_t(c * C::num_params + k)]);
    for (int r = 0; r < C::rows; ++r) hc(c, r) = Real(h.compliance[size_t(c * C::rows + r)]);
  }
  Kokkos::deep_copy(s.idx, hi);
  Kokkos::deep_copy(s.params, hp);
  Kokkos::deep_copy(s.compliance, hc);
  return s;
}

std::string fmt_time(double t) {
  std::ostringstream os;
  os << t;
  return os.str();
}
}  // namespace

XpbdSolver::XpbdSolver(const Scene& scene, const Assets& assets, XpbdModel model) {
  settings_ = xpbd_settings(scene);
  gravity_ = vec3<Real>(Real(scene.sim.gravity[0]), Real(scene.sim.gravity[1]), Real(scene.sim.gravity[2]));
  for (int a = 0; a < 3; ++a) {
    lo_[a] = Real(scene.domain.min[a]);
    hi_[a] = Real(scene.domain.max[a]);
  }
  wall_response_ = response_of(scene.domain.boundary);
  wall_friction_ = Real(scene.domain.friction);
  colliders_ = make_mpm_colliders(scene, assets);
  setup(std::move(model));
}

XpbdSolver::XpbdSolver(const XpbdSettings& settings, const Vec3d& gravity, const Domain& domain, XpbdModel model,
                       std::vector<MpmCollider> colliders)
    : settings_(settings), colliders_(std::move(colliders)) {
  gravity_ = vec3<Real>(Real(gravity[0]), Real(gravity[1]), Real(gravity[2]));
  for (int a = 0; a < 3; ++a) {
    lo_[a] = Real(domain.min[a]);
    hi_[a] = Real(domain.max[a]);
  }
  wall_response_ = response_of(domain.boundary);
  wall_friction_ = Real(domain.friction);
  setup(std::move(model));
}

void XpbdSolver::setup(XpbdModel model) {
  bool coloured = true;
  for (const XpbdHostConstraints& s : model.constraints) coloured = coloured && !s.colour_start.empty();
  if (!coloured) colour_constraints(model);
  model_ = std::move(model);
  const int n = model_.particle_count();
  particles_.x = decltype(particles_.x)("splatsim::xpbd::x", n);
  particles_.x_prev = decltype(particles_.x_prev)("splatsim::xpbd::x_prev", n);
  particles_.v = decltype(particles_.v)("splatsim::xpbd::v", n);
  particles_.w = decltype(particles_.w)("splatsim::xpbd::w", n);
  particles_.radius = decltype(particles_.radius)("splatsim::xpbd::radius", n);
  auto hx = Kokkos::create_mirror_view(particles_.x);
  auto hv = Kokkos::create_mirror_view(particles_.v);
  auto hw = Kokkos::create_mirror_view(particles_.w);
  auto hr = Kokkos::create_mirror_view(particles_.radius);
  double vmax2 = 0;
  min_radius_ = n > 0 ? Real(1e30) : Real(0);
  for (int i = 0; i < n; ++i) {
    double v2 = 0;
    for (int a = 0; a < 3; ++a) {
      hx(i, a) = Real(model_.x[size_t(i)][a]);
      hv(i, a) = Real(model_.v[size_t(i)][a]);
      v2 += model_.v[size_t(i)][a] * model_.v[size_t(i)][a];
    }
    vmax2 = std::max(vmax2, v2);
    hw(i) = Real(model_.inv_mass[size_t(i)]);
    hr(i) = Real(model_.radius[size_t(i)]);
    min_radius_ = std::min(min_radius_, hr(i));
  }
  max_v2_ = Real(vmax2);
  Kokkos::deep_copy(particles_.x, hx);
  Kokkos::deep_copy(particles_.x_prev, hx);
  Kokkos::deep_copy(particles_.v, hv);
  Kokkos::deep_copy(particles_.w, hw);
  Kokkos::deep_copy(particles_.radius, hr);
  face_.x = particles_.x;
  face_.x_prev = particles_.x_prev;
  face_.v = particles_.v;
  face_.inv_mass = particles_.w;
  face_.radius = particles_.radius;
  face_.mass = decltype(face_.mass)("splatsim::xpbd::mass", n);
  {
    auto hm = Kokkos::create_mirror_view(face_.mass);
    Real rmax = 0;
    for (int i = 0; i < n; ++i) {
      hm(i) = hw(i) > Real(0) ? Real(1) / hw(i) : Real(0);
      rmax = std::max(rmax, hr(i));
    }
    Kokkos::deep_copy(face_.mass, hm);
    face_.max_radius = rmax;
  }
  for (const XpbdObject& o : model_.objects) face_.objects.push_back({o.name, o.begin, o.end});
  for_each_constraint_type(XpbdConstraints{}, [&](auto c) {
    using C = decltype(c);
    constexpr int k = constraint_index<C>(XpbdConstraints{});
    std::get<k>(sets_) = upload<C>(model_.constraints[size_t(k)]);
  });
  if (settings_.jacobi) {
    jacobi_dx_ = decltype(jacobi_dx_)("splatsim::xpbd::jacobi_dx", n);
    jacobi_inv_count_ = decltype(jacobi_inv_count_)("splatsim::xpbd::jacobi_inv_count", n);
    std::vector<int> count(size_t(n), 0);
    for (const XpbdHostConstraints& s : model_.constraints)
      for (int p : s.idx) ++count[size_t(p)];
    auto hc = Kokkos::create_mirror_view(jacobi_inv_count_);
    for (int i = 0; i < n; ++i) hc(i) = count[size_t(i)] > 0 ? Real(1) / Real(count[size_t(i)]) : Real(0);
    Kokkos::deep_copy(jacobi_inv_count_, hc);
  }
  bool any_self = false;
  for (const XpbdObject& o : model_.objects) any_self = any_self || o.self_collision;
  if (any_self) {
    self_flag_ = decltype(self_flag_)("splatsim::xpbd::self_flag", n);
    rest_ = decltype(rest_)("splatsim::xpbd::rest", n);
    snapshot_ = decltype(snapshot_)("splatsim::xpbd::snapshot", n);
    auto hf = Kokkos::create_mirror_view(self_flag_);
    for (int i = 0; i < n; ++i) hf(i) = 0;
    for (const XpbdObject& o : model_.objects)
      for (int i = o.begin; i < o.end; ++i) {
        hf(i) = o.self_collision ? 1 : 0;
        if (o.self_collision) max_self_distance_ = std::max(max_self_distance_, hr(i));
      }
    Kokkos::deep_copy(self_flag_, hf);
    Kokkos::deep_copy(rest_, hx);
  }
  bool any_fluid = false;
  double spacing = 0, xsph = 0;
  for (const XpbdObject& o : model_.objects)
    if (o.kind == "fluid") {
      if (any_fluid && std::fabs(o.spacing - spacing) > 1e-9 * spacing)
        throw std::invalid_argument("xpbd: every fluid object must have the same particle spacing (" + o.name + ")");
      any_fluid = true;
      spacing = o.spacing;
      xsph = std::max(xsph, o.xsph);
    }
  if (any_fluid) {
    fluid_flag_ = decltype(fluid_flag_)("splatsim::xpbd::fluid_flag", n);
    pbf_lambda_ = decltype(pbf_lambda_)("splatsim::xpbd::pbf_lambda", n);
    pbf_rho_ = decltype(pbf_rho_)("splatsim::xpbd::pbf_rho", n);
    vsnapshot_ = decltype(vsnapshot_)("splatsim::xpbd::vsnapshot", n);
    pbf_nbr_ = decltype(pbf_nbr_)("splatsim::xpbd::pbf_nbr", n, kPbfInitialNeighbours);
    pbf_nbr_count_ = decltype(pbf_nbr_count_)("splatsim::xpbd::pbf_nbr_count", n);
    if (snapshot_.extent(0) == 0) snapshot_ = decltype(snapshot_)("splatsim::xpbd::snapshot", n);
    auto hf = Kokkos::create_mirror_view(fluid_flag_);
    for (int i = 0; i < n; ++i) hf(i) = 0;
    for (const XpbdObject& o : model_.objects)
      if (o.kind == "fluid")
        for (int i = o.begin; i < o.end; ++i) hf(i) = 1;
    Kokkos::deep_copy(fluid_flag_, hf);
    pbf_.h = Real(2 * spacing);
    pbf_.xsph = Real(xsph);
    // Rest number density: the kernel sum of the initial lattice at an interior particle.
    double rho0 = 0, grad2 = 0;
    for (int i = -2; i <= 2; ++i)
      for (int j = -2; j <= 2; ++j)
        for (int k = -2; k <= 2; ++k) {
          const Real d[3] = {Real(i * spacing), Real(j * spacing), Real(k * spacing)};
          const Real r = Real(spacing * std::sqrt(double(i * i + j * j + k * k)));
          rho0 += double(xpbd::poly6<Real>(r * r, pbf_.h));
          Real g[3];
          xpbd::spiky_grad(d, r, pbf_.h, g);
          grad2 += double(g[0] * g[0] + g[1] * g[1] + g[2] * g[2]);
        }
    pbf_.rho0 = Real(rho0);
    pbf_.d0 = Real(grad2 / (rho0 * rho0));
    // Relaxation of the Jacobi density solve (Macklin & Mueller's CFM epsilon), eps = 1.25 d0: an
    // interior particle moves omega = 1 / 2.25 = 0.44 of its Jacobi step. Unrelaxed, the steepest
    // mode of the lattice (wavelength ~6 spacings along a diagonal) is over-corrected f = 2.8 times
    // its error; one iteration per substep then amplifies it wherever omega f > 4/3 (position and
    // velocity from positions: the error's factor per substep q = 1 - omega f needs q >= -1/3),
    // so a wide 1 m column at 20 x 1 rang up to 160 m/s in 3 steps. omega f = 1.25 here.
    pbf_.eps = Real(1.25 * grad2 / (rho0 * rho0));
  }
  triangles_ = decltype(triangles_)("splatsim::xpbd::triangles", model_.triangles.size());
  auto ht = Kokkos::create_mirror_view(triangles_);
  for (size_t t = 0; t < model_.triangles.size(); ++t)
    for (int k = 0; k < 3; ++k) ht(t, k) = model_.triangles[t][size_t(k)];
  Kokkos::deep_copy(triangles_, ht);
}

std::size_t XpbdSolver::device_bytes() const {
  std::size_t b = static_cast<std::size_t>(particles_.size()) * (11 * sizeof(Real));
  for (const XpbdHostConstraints& s : model_.constraints)
    b += static_cast<std::size_t>(s.size()) * (s.arity * sizeof(int) + (s.num_params + 2 * s.rows) * sizeof(Real));
  b += jacobi_dx_.span() * sizeof(Real) + jacobi_inv_count_.span() * sizeof(Real) + triangles_.span() * sizeof(int);
  b += self_flag_.span() * sizeof(int) + (rest_.span() + snapshot_.span()) * sizeof(Real) +
       (cells_.cell.span() + cells_.count.span() + cells_.start.span() + cells_.order.span()) * sizeof(int);
  b += (fluid_flag_.span() + pbf_nbr_.span() + pbf_nbr_count_.span()) * sizeof(int) +
       (pbf_lambda_.span() + pbf_rho_.span() + vsnapshot_.span()) * sizeof(Real) +
       (pbf_cells_.cell.span() + pbf_cells_.count.span() + pbf_cells_.start.span() + pbf_cells_.order.span()) * sizeof(int);
  return b;
}

double XpbdSolver::stable_dt(double cfl) const {
  // A particle should not cross more than its thickness per XPBD substep (no tunnelling).
  const double vmax = std::sqrt(double(max_v2_));
  if (!(vmax > 0) || !std::isfinite(vmax) || !(min_radius_ > 0)) return 1e30;
  return cfl * settings_.substeps * double(min_radius_) / vmax;
}

void XpbdSolver::sweep(const ExecSpace& exec, Real inv_h2, bool first) {
  // lambda starts each substep at 0: the first sweep reads none (no reset pass needed); plain PBD never does.
  const bool accumulate = !settings_.pbd && !first;
  for_each_constraint_type(XpbdConstraints{}, [&](auto c) {
    using C = decltype(c);
    constexpr int k = constraint_index<C>(XpbdConstraints{});
    const auto& set = std::get<k>(sets_);
    if (set.size() == 0) return;
    if (settings_.jacobi) {
      xpbd::project_jacobi<C>(exec, set, particles_, jacobi_dx_, inv_h2, accumulate);
      xpbd::apply_jacobi(exec, particles_, jacobi_dx_, jacobi_inv_count_);
      return;
    }
    const std::vector<int>& start = model_.constraints[size_t(k)].colour_start;
    for (size_t col = 0; col + 1 < start.size(); ++col)
      xpbd::project_colour<C>(exec, set, particles_, start[col], start[col + 1], inv_h2, accumulate);
  });
}

// Bins the particles on a grid over their bounding box with cells no smaller than the largest
// collision distance (coarser when the box would need more than 8 cells per particle), then
// pushes overlapping self-colliding particles apart.
spatial::CellGrid<Real> XpbdSolver::bbox_grid(const ExecSpace& exec, Real min_cell) const {
  Real lo[3], hi[3];
  xpbd::bounding_box(exec, particles_.x, lo, hi);
  const int n = particles_.size();
  Real h = min_cell;
  int cells[3];
  for (int tries = 0; tries < 64; ++tries) {
    double total = 1;
    for (int a = 0; a < 3; ++a) {
      cells[a] = static_cast<int>(std::min<double>((hi[a] - lo[a]) / h, 1e6)) + 1;
      total *= cells[a];
    }
    if (total <= 8.0 * n + 64) break;
    h *= Real(1.25);
  }
  return spatial::make_cell_grid<Real>(lo, h, cells);
}

void XpbdSolver::self_collision(const ExecSpace& exec) {
  const int n = particles_.size();
  const spatial::CellGrid<Real> g = bbox_grid(exec, max_self_distance_);
  Kokkos::deep_copy(exec, snapshot_, particles_.x);
  spatial::build_cell_list(exec, snapshot_, 0, n, g, cells_);
  xpbd::self_collide(exec, particles_, rest_, self_flag_, snapshot_, cells_, g);
}

// The fluid's neighbour grid and lists, once per substep after the prediction (as Macklin &
// Mueller find neighbours once per step): a pair that moves into range during the substep is
// found only from the next one, at the kernel's edge where W and its gradient vanish. Cells of
// h / 2 (at least: bbox_grid coarsens a sparse box), walked 5 x 5 rows of 5: ~125 candidates
// at h = 2 s where 27 cells of h hold ~216.
void XpbdSolver::pbf_neighbours(const ExecSpace& exec) {
  constexpr int reach = 2;  // cells of h / 2, 5^3 around a particle
  pbf_grid_ = bbox_grid(exec, pbf_.h / reach);
  spatial::build_cell_list(exec, particles_.x, 0, particles_.size(), pbf_grid_, pbf_cells_);
  // The substep's neighbour list, read by its lambda, move and XSPH passes (grown when a list overflows).
  for (;;) {
    const int most =
        xpbd::pbf_neighbours(exec, particles_.x, fluid_flag_, pbf_cells_, pbf_grid_, reach, pbf_.h, pbf_nbr_, pbf_nbr_count_);
    if (most <= static_cast<int>(pbf_nbr_.extent(1))) break;
    pbf_nbr_ = decltype(pbf_nbr_)(Kokkos::view_alloc(Kokkos::WithoutInitializing, "splatsim::xpbd::pbf_nbr"),
                                  static_cast<size_t>(particles_.size()), static_cast<size_t>(most + 16));
  }
}

void XpbdSolver::pbf_step(const ExecSpace& exec) {
  Kokkos::deep_copy(exec, snapshot_, particles_.x);
  xpbd::pbf_lambda(exec, snapshot_, fluid_flag_, pbf_nbr_, pbf_nbr_count_, pbf_, pbf_lambda_, pbf_rho_);
  xpbd::pbf_move(exec, particles_.x, snapshot_, particles_.w, fluid_flag_, pbf_nbr_, pbf_nbr_count_, pbf_, pbf_lambda_);
}

void XpbdSolver::pbf_viscosity(const ExecSpace& exec) {
  Kokkos::deep_copy(exec, vsnapshot_, particles_.v);
  xpbd::pbf_xsph(exec, particles_.x, particles_.v, vsnapshot_, fluid_flag_, pbf_nbr_, pbf_nbr_count_, pbf_);
}

std::vector<double> XpbdSolver::fluid_density() const {
  std::vector<double> out(size_t(particles_.size()), 0.0);
  if (fluid_flag_.extent(0) == 0) return out;
  auto rho = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), pbf_rho_);
  for (const XpbdObject& o : model_.objects)
    if (o.kind == "fluid")
      for (int i = o.begin; i < o.end; ++i)
        out[size_t(i)] = double(rho(i)) / double(pbf_.rho0) * o.rest_density;  // number density -> kg/m^3
  return out;
}

void XpbdSolver::predict(const StepContext& ctx) {
  if (face_.readers > 0)
    particle_bounds(ctx.exec, particles_.size(), particles_.x, particles_.v, face_.lo, face_.hi, face_.max_speed);
}

void XpbdSolver::project(const StepContext& ctx) {
  const ExecSpace& exec = ctx.exec;
  const Real h = Real(ctx.dt / settings_.substeps);
  last_h_ = double(h);
  const Real inv_h2 = Real(1) / (h * h);
  Real max_v2 = 0;
  for (int s = 0; s < settings_.substeps; ++s) {
    xpbd::predict(exec, particles_, h, gravity_);
    if (fluid_flag_.extent(0) > 0) pbf_neighbours(exec);
    for (int it = 0; it < settings_.iterations; ++it) {
      sweep(exec, inv_h2, it == 0);
      if (self_flag_.extent(0) > 0) self_collision(exec);
      if (fluid_flag_.extent(0) > 0) pbf_step(exec);
      for (const auto& hook : face_.inner) hook(ctx, double(h), s, it);  // couplers (position_projection)
      xpbd::collide_walls(exec, particles_, lo_, hi_, wall_response_, wall_friction_);
      for (const MpmCollider& col : colliders_) {
        const int response = col.wall == mpm::kWallSticky ? xpbd::kSticky
                             : col.wall == mpm::kWallSlip ? xpbd::kSlip
                                                          : xpbd::kFriction;
        xpbd::collide_sdf(exec, particles_, col.sdf, response, col.friction);
      }
    }
    max_v2 = std::max(max_v2, xpbd::update_velocity(exec, particles_, h, Real(settings_.damping)));
    if (fluid_flag_.extent(0) > 0) pbf_viscosity(exec);
  }
  max_v2_ = max_v2;
}

void XpbdSolver::check(const StepContext& ctx) const {
  const ExecSpace& exec = ctx.exec;
  const double t = ctx.t_end();
  if (!(max_v2_ < xpbd::non_finite_flag<Real>())) {
    for (const XpbdObject& o : model_.objects) {
      const int bad = xpbd::first_nonfinite(exec, particles_, o.begin, o.end);
      if (bad < 0) continue;
      std::ostringstream os;
      os << "numerical failure: object '" << o.name << "' (xpbd), particle " << (bad - o.begin)
         << ", has a non-finite position or velocity at t = " << fmt_time(t) << " s (last substep dt = " << ctx.dt
         << " s, " << settings_.substeps << " XPBD substeps). Try a smaller simulation.max_dt, more xpbd.substeps or a larger compliance.";
      throw NumericalError(os.str());
    }
  }
  // Exploding constraint error: a length constraint strained beyond max_strain.
  for_each_constraint_type(XpbdConstraints{}, [&](auto c) {
    using C = decltype(c);
    if constexpr (C::strain_guard) {
      constexpr int k = constraint_index<C>(XpbdConstraints{});
      Real strain = 0;
      int which = -1;
      xpbd::max_strain<C>(exec, std::get<k>(sets_), particles_, strain, which);
      if (which < 0 || strain <= Real(settings_.max_strain)) return;
      const XpbdHostConstraints& h = model_.constraints[size_t(k)];
      const XpbdObject& o = model_.objects[size_t(h.object[size_t(which)])];
      std::ostringstream os;
      os << "numerical failure: object '" << o.name << "' (xpbd), " << C::name << " constraint between particles "
         << (h.idx[size_t(which * C::arity)] - o.begin) << " and " << (h.idx[size_t(which * C::arity + 1)] - o.begin)
         << " is strained by " << strain << " (|C| / rest length, limit xpbd.max_strain = " << settings_.max_strain
         << ") at t = " << fmt_time(t) << " s (last substep dt = " << ctx.dt << " s). Try more xpbd.substeps or a smaller simulation.max_dt.";
      throw NumericalError(os.str());
    }
  });
}

std::vector<Vec3d> XpbdSolver::positions() const {
  auto hx = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), particles_.x);
  std::vector<Vec3d> out(size_t(particles_.size()));
  for (size_t i = 0; i < out.size(); ++i) out[i] = {double(hx(i, 0)), double(hx(i, 1)), double(hx(i, 2))};
  return out;
}

std::vector<Vec3d> XpbdSolver::velocities() const {
  auto hv = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), particles_.v);
  std::vector<Vec3d> out(size_t(particles_.size()));
  for (size_t i = 0; i < out.size(); ++i) out[i] = {double(hv(i, 0)), double(hv(i, 1)), double(hv(i, 2))};
  return out;
}

int XpbdSolver::colours(const std::string& type) const {
  return static_cast<int>(model_.set(type).colour_start.size()) - 1;
}

std::vector<Vec3d> XpbdSolver::constraint_forces() const {
  const std::vector<Vec3d> x = positions();
  std::vector<Vec3d> f(x.size(), Vec3d{0, 0, 0});
  if (!(last_h_ > 0)) return f;
  const double inv_h2 = 1 / (last_h_ * last_h_);
  for_each_constraint_type(XpbdConstraints{}, [&](auto c) {
    using C = decltype(c);
    constexpr int k = constraint_index<C>(XpbdConstraints{});
    const XpbdHostConstraints& s = model_.constraints[size_t(k)];
    if (s.size() == 0) return;
    auto lambda = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), std::get<k>(sets_).lambda);
    for (int q = 0; q < s.size(); ++q) {
      Vec3<double> p[C::arity];
      for (int j = 0; j < C::arity; ++j) {
        const Vec3d& y = x[size_t(s.idx[size_t(q * C::arity + j)])];
        p[j] = vec3<double>(y[0], y[1], y[2]);
      }
      const double* prm = &s.params[size_t(q * C::num_params)];
      Vec3<double> g[2][C::arity];
      if constexpr (C::rows == 1) {
        C::template evaluate<double>(p, prm, g[0]);
      } else {
        double value[2];
        C::template evaluate_rows<double>(p, prm, value, g);
      }
      for (int r = 0; r < C::rows; ++r)
        for (int j = 0; j < C::arity; ++j)
          for (int a = 0; a < 3; ++a)
            f[size_t(s.idx[size_t(q * C::arity + j)])][a] += g[r][j][a] * double(lambda(q, r)) * inv_h2;
    }
  });
  return f;
}

void XpbdSolver::append_state(StateFrame& frame) const {
  auto hx = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), particles_.x);
  auto hv = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), particles_.v);
  for (const XpbdObject& o : model_.objects) {
    ObjectState s;
    s.name = o.name;
    s.solver = "xpbd";
    s.count = static_cast<size_t>(o.end - o.begin);
    for (int p = o.begin; p < o.end; ++p)
      for (int a = 0; a < 3; ++a) {
        s.x.push_back(hx(p, a));
        s.v.push_back(hv(p, a));
        for (int b = 0; b < 3; ++b) s.F.push_back(a == b ? 1.0 : 0.0);  // particles carry no deformation gradient
      }
    for (int t = o.tri_begin; t < o.tri_end; ++t)
      for (int k = 0; k < 3; ++k) s.triangles.push_back(model_.triangles[size_t(t)][size_t(k)] - o.begin);
    for (int t = o.tet_begin; t < o.tet_end; ++t)
      for (int k = 0; k < 4; ++k) s.tets.push_back(model_.tets[size_t(t)][size_t(k)] - o.begin);
    frame.objects.push_back(std::move(s));
  }
}

void XpbdSolver::append_gaussians(GaussianCloud& cloud) const {
  // Fluid particles: isotropic Gaussians, sigma = spacing / 2, the object's colour.
  bool any_fluid = false;
  for (const XpbdObject& o : model_.objects) any_fluid = any_fluid || o.kind == "fluid";
  if (any_fluid) {
    const std::vector<Vec3d> x = positions();
    for (const XpbdObject& o : model_.objects) {
      if (o.kind != "fluid") continue;
      const float logit = static_cast<float>(std::log(o.opacity / (1 - o.opacity)));
      const float log_sigma = static_cast<float>(std::log(0.5 * o.spacing));
      size_t g = cloud.count;
      cloud.resize(g + size_t(o.end - o.begin));
      for (int i = o.begin; i < o.end; ++i, ++g) {
        for (int a = 0; a < 3; ++a) {
          cloud.xyz[g * 3 + a] = static_cast<float>(x[size_t(i)][a]);
          cloud.f_dc[g * 3 + a] = static_cast<float>((o.color[a] - 0.5) / kShC0);
          cloud.scale[g * 3 + a] = log_sigma;
        }
        cloud.rot[g * 4] = 1;
        cloud.rot[g * 4 + 1] = cloud.rot[g * 4 + 2] = cloud.rot[g * 4 + 3] = 0;
        cloud.opacity[g] = logit;
      }
    }
  }
  const int nt = static_cast<int>(triangles_.extent(0));
  if (nt == 0) return;
  Kokkos::View<float* [3], Device> centre("splatsim::xpbd::export_centre", nt);
  Kokkos::View<float* [3], Device> log_scale("splatsim::xpbd::export_scale", nt);
  Kokkos::View<float* [4], Device> rot("splatsim::xpbd::export_rot", nt);
  // spread 1.5: neighbouring surfels overlap; flat 0.05: sigma along the normal.
  xpbd::triangle_gaussians(ExecSpace(), particles_.x, triangles_, Real(1.5), Real(0.05), centre, log_scale, rot);
  auto hc = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), centre);
  auto hs = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), log_scale);
  auto hr = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), rot);
  for (const XpbdObject& o : model_.objects) {
    const float logit = static_cast<float>(std::log(o.opacity / (1 - o.opacity)));
    size_t g = cloud.count;
    cloud.resize(g + size_t(o.tri_end - o.tri_begin));
    for (int t = o.tri_begin; t < o.tri_end; ++t, ++g) {
      for (int a = 0; a < 3; ++a) {
        cloud.xyz[g * 3 + a] = hc(t, a);
        cloud.f_dc[g * 3 + a] = static_cast<float>((o.color[a] - 0.5) / kShC0);
        cloud.scale[g * 3 + a] = hs(t, a);
      }
      for (int c = 0; c < 4; ++c) cloud.rot[g * 4 + c] = hr(t, c);
      cloud.opacity[g] = logit;
    }
  }
}

EnergyBudget XpbdSolver::energy() const {
  const std::vector<Vec3d> x = positions(), v = velocities();
  EnergyBudget e;
  for (size_t i = 0; i < x.size(); ++i) {
    const double w = model_.inv_mass[i];
    if (!(w > 0)) continue;
    const double m = 1 / w;
    e.kinetic += 0.5 * m * (v[i][0] * v[i][0] + v[i][1] * v[i][1] + v[i][2] * v[i][2]);
    e.potential -= m * (gravity_[0] * x[i][0] + gravity_[1] * x[i][1] + gravity_[2] * x[i][2]);
  }
  // Stored energy C^2 / (2 alpha) of every compliant constraint.
  for_each_constraint_type(XpbdConstraints{}, [&](auto c) {
    using C = decltype(c);
    const XpbdHostConstraints& s = model_.constraints[size_t(constraint_index<C>(XpbdConstraints{}))];
    for (int k = 0; k < s.size(); ++k) {
      Vec3<double> p[C::arity];
      for (int j = 0; j < C::arity; ++j) {
        const Vec3d& q = x[size_t(s.idx[size_t(k * C::arity + j)])];
        p[j] = vec3<double>(q[0], q[1], q[2]);
      }
      double value[2] = {0, 0};
      const double* prm = &s.params[size_t(k * C::num_params)];
      if constexpr (C::rows == 1) {
        Vec3<double> g[C::arity];
        value[0] = C::template evaluate<double>(p, prm, g);
      } else {
        Vec3<double> g[2][C::arity];
        C::template evaluate_rows<double>(p, prm, value, g);
      }
      for (int r = 0; r < C::rows; ++r) {
        const double alpha = s.compliance[size_t(k * C::rows + r)];
        if (alpha > 0) e.elastic += value[r] * value[r] / (2 * alpha);  // stable Neo-Hookean: up to a constant
      }
    }
  });
  return e;
}

std::vector<std::string> xpbd_effects(const Scene& scene, const std::vector<int>& objects) {
  std::set<std::string> kinds;
  for (int i : objects) kinds.insert(xpbd_spec(scene.objects[size_t(i)]).kind);
  std::vector<std::string> effects;
  for (const std::string& k : kinds) effects.push_back("xpbd:" + k);
  const XpbdSettings& s = xpbd_settings(scene);
  effects.push_back(std::string("xpbd_parallel:") + (s.jacobi ? "jacobi" : "colouring"));
  const Vec3d& g = scene.sim.gravity;
  if (g[0] != 0 || g[1] != 0 || g[2] != 0) effects.push_back("gravity");
  if (!scene.colliders.empty()) effects.push_back("sdf_colliders:" + std::to_string(scene.colliders.size()));
  if (scene.splat.collider.enabled) effects.push_back("background_collider");
  return effects;
}

XpbdModel build_xpbd_model(const Scene& scene, const Assets& assets, const std::vector<int>& objects) {
  XpbdModel model;
  for (int id : objects) {
    const ObjectSpec& o = scene.objects[size_t(id)];
    const XpbdObjectSpec& spec = xpbd_spec(o);
    const std::string key = "object[" + std::to_string(id) + "]";
    const Aabb dom{scene.domain.min, scene.domain.max};
    if (spec.kind == "fluid") {
      if (!dom.contains(o.shape.bounds())) throw SceneError(o.loc, key + ".center", "the fluid block is not inside the domain");
      FluidParams p;
      p.density = spec.density;
      p.xsph = spec.xsph;
      p.velocity = o.velocity;
      add_fluid_block(model, o.name, o.shape.center, o.shape.size, spec.resolution, p, o.color, o.opacity);
      continue;
    }
    if (spec.kind == "soft_body") {
      const bool from_mesh = o.shape.kind == ShapeKind::Mesh;
      const Aabb box = from_mesh ? mesh_bounds(assets.object_meshes.at(size_t(id))->mesh) : o.shape.bounds();
      if (!dom.contains(box)) throw SceneError(o.loc, key + ".center", "the soft body is not inside the domain");
      SoftBodyParams p;
      p.density = spec.density;
      p.youngs_modulus = spec.youngs_modulus;
      p.poisson_ratio = spec.poisson_ratio;
      p.thickness = spec.thickness;
      p.velocity = o.velocity;
      if (!from_mesh) {
        add_soft_body(model, o.name, o.shape.center, o.shape.size, spec.resolution, p, o.color, o.opacity);
        continue;
      }
      // A closed mesh: the lattice over its bounding box, cells whose centre is inside its SDF.
      Vec3d centre, size;
      Real lo[3], h[3];
      int cells[3];
      double spacing = 1e30;
      for (int a = 0; a < 3; ++a) {
        centre[a] = 0.5 * (box.lo[a] + box.hi[a]);
        size[a] = box.hi[a] - box.lo[a];
        lo[a] = Real(box.lo[a]);
        cells[a] = spec.resolution[a] - 1;
        h[a] = Real(size[a] / cells[a]);
        spacing = std::min(spacing, double(h[a]));
      }
      const auto sdf = make_shape_sdf(o.shape, assets.object_meshes.at(size_t(id)).get(), 0, 0.5 * spacing);
      Kokkos::View<unsigned char*, Device> inside("splatsim::xpbd::lattice_inside", size_t(cells[0]) * cells[1] * cells[2]);
      xpbd::lattice_cells_inside(ExecSpace(), sdf, lo, h, cells, inside);
      auto hin = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), inside);
      std::vector<std::uint8_t> keep(hin.data(), hin.data() + hin.extent(0));
      std::size_t kept = 0;
      for (std::uint8_t k : keep) kept += k;
      if (kept == 0)
        throw SceneError(o.loc, key + ".resolution", "no lattice cell of the soft body lies inside the mesh " + o.shape.file + " (a finer resolution?)");
      add_soft_body(model, o.name, centre, size, spec.resolution, keep, p, o.color, o.opacity);
      continue;
    }
    TriMesh mesh;
    if (spec.grid) {
      mesh = make_grid_mesh(o.shape.center, spec.size, spec.resolution, spec.rotation_deg);
    } else {
      mesh = assets.object_meshes.at(size_t(id))->mesh;
    }
    if (!dom.contains(mesh_bounds(mesh)))
      throw SceneError(o.loc, key + ".center", "the cloth is not inside the domain");
    ClothParams p;
    p.density = spec.density;
    p.stretch_compliance = spec.stretch_compliance;
    p.bending_compliance = spec.bending_compliance;
    p.isometric_bending = spec.isometric_bending;
    p.thickness = spec.thickness;
    p.velocity = o.velocity;
    p.self_collision = spec.self_collision;
    for (const XpbdPin& pin : spec.pins) p.pins.push_back({pin.point, pin.compliance});
    add_cloth(model, o.name, mesh, p, o.color, o.opacity);
  }
  return model;
}

void register_xpbd_solver(SolverRegistry& registry) {
  SolverInfo info;
  info.name = "xpbd";
  info.description = "XPBD cloth (distance, dihedral or isometric bending, pins) and Neo-Hookean tet soft bodies, small steps (SPEC 5.3)";
  info.effects = xpbd_effects;
  info.create = [](const Scene& scene, const Assets& assets, const std::vector<int>& objects) -> std::unique_ptr<Solver> {
    return std::make_unique<XpbdSolver>(scene, assets, build_xpbd_model(scene, assets, objects));
  };
  info.validate = [](const Scene& scene, const Assets& assets, const std::vector<int>& objects) {
    build_xpbd_model(scene, assets, objects);
    return std::vector<std::string>{};
  };
  info.memory = xpbd_memory_estimate;  // xpbd_memory.cpp
  info.scene_keys = register_xpbd_keys;
  registry.add(std::move(info));
}

}  // namespace splatsim
