#include "solvers/mpm/mpm_solver.hpp"

#include <algorithm>
#include <cmath>
#include <set>
#include <sstream>

#include "kernels/diagnostics/bounding_box.hpp"
#include "kernels/mpm/diagnostics.hpp"
#include "kernels/mpm/g2p.hpp"
#include "kernels/mpm/grid_update.hpp"
#include "kernels/mpm/p2g.hpp"
#include "kernels/mpm/sdf_collider.hpp"
#include "kernels/splat/particle_gaussians.hpp"
#include "solvers/mpm/materials.hpp"
#include "solvers/mpm/mpm_keys.hpp"
#include "solvers/registry.hpp"

namespace splatsim {

namespace {
// Calls f(M{}, params) with the material type of range o and its parameters: one template
// instantiation per material, so the particle loops never branch on the material.
template <class Fn>
auto with_material(const MpmSolver::ObjectRange& o, Fn&& f) {
  return mpm::with_material_at(MpmMaterials{}, o.material, [&](auto m) {
    using M = decltype(m);
    return f(m, M::template params<Real>(o.material_values.data()));
  });
}

// An F-less material's particles start with the J of a fraction f of the hydrostatic pressure,
// f rho |g| d (its hydrostatic_start), d the depth along gravity below the object's highest
// particle (the Poisson-disk fill reaches the shape's surface), so a liquid resting in a tank
// does not ring from J = 1. J of particle q is row q - j_begin.
template <class HostX, class HostJ>
void start_hydrostatic(const Vec3d& gravity, const MpmMaterialSpec& mat, int begin, int end, int j_begin,
                       const HostX& x, const HostJ& J) {
  const double g = std::sqrt(gravity[0] * gravity[0] + gravity[1] * gravity[1] + gravity[2] * gravity[2]);
  mpm::with_material_at(MpmMaterials{}, mat.index, [&](auto m) {
    using M = decltype(m);
    if constexpr (!mpm::kStoresF<M>) {
      const double f = M::hydrostatic_start(mat.values.data());
      if (!(f > 0) || !(g > 0) || end <= begin) return 0;
      auto height = [&](int q) { return -(gravity[0] * x(q, 0) + gravity[1] * x(q, 1) + gravity[2] * x(q, 2)) / g; };
      double top = -1e300;
      for (int q = begin; q < end; ++q) top = std::max(top, height(q));
      for (int q = begin; q < end; ++q)
        J(q - j_begin) = Real(M::start_J(mat.values.data(), f * mat.density * g * (top - height(q))));
    }
    return 0;
  });
}

int wall_type(WallKind k) {
  switch (k) {
    case WallKind::Sticky: return mpm::kWallSticky;
    case WallKind::Slip: return mpm::kWallSlip;
    case WallKind::Friction: return mpm::kWallFriction;
  }
  return mpm::kWallSlip;
}

const char* wall_name(WallKind k) {
  switch (k) {
    case WallKind::Sticky: return "sticky";
    case WallKind::Slip: return "slip";
    case WallKind::Friction: return "friction";
  }
  return "slip";
}
}  // namespace

std::vector<std::string> mpm_effects(const Scene& scene, const std::vector<int>& objects) {
  std::set<std::string> models;
  for (int i : objects) models.insert(mpm_spec(scene.objects[static_cast<size_t>(i)]).material.model);
  std::vector<std::string> effects;
  for (const std::string& m : models) effects.push_back("material:" + m);  // the constitutive model, one kernel set each
  const Vec3d& g = scene.sim.gravity;
  if (g[0] != 0 || g[1] != 0 || g[2] != 0) effects.push_back("gravity");
  effects.push_back(std::string("walls:") + wall_name(scene.domain.boundary));
  if (!scene.colliders.empty()) effects.push_back("sdf_colliders:" + std::to_string(scene.colliders.size()));
  if (scene.splat.collider.enabled) effects.push_back("background_collider");
  return effects;
}

MpmSolver::MpmSolver(const Scene& scene, const Assets& assets, std::vector<MpmObjectInit> inits) {
  const double dx = mpm_settings(scene).cell_size;
  gravity_ = vec3<Real>(Real(scene.sim.gravity[0]), Real(scene.sim.gravity[1]), Real(scene.sim.gravity[2]));
  for (int a = 0; a < 3; ++a) {
    const double span = scene.domain.max[a] - scene.domain.min[a];
    const int cells = static_cast<int>(std::ceil(span / dx - 1e-9));
    geom_.n[a] = cells + 2 * kGridPad + 1;
    geom_.origin[a] = Real(scene.domain.min[a] - kGridPad * dx);
    geom_.lo[a] = Real(scene.domain.min[a]);
    geom_.hi[a] = Real(scene.domain.max[a]);
  }
  geom_.dx = Real(dx);
  geom_.inv_dx = Real(1.0 / dx);
  geom_.wall = wall_type(scene.domain.boundary);
  geom_.friction = Real(scene.domain.friction);

  // Group objects by material, so each material's particles are contiguous, and the materials
  // that keep an F before the F-less ones (fluids), so F covers a prefix of the particles and J
  // the rest: each particle stores only what its material needs.
  const auto material_of = [&](const MpmObjectInit& init) {
    return mpm_spec(scene.objects[size_t(init.scene_index)]).material.index;
  };
  const auto keeps_F = [](int material) {
    return mpm::with_material_at(MpmMaterials{}, material, [](auto m) { return mpm::kStoresF<decltype(m)>; });
  };
  std::stable_sort(inits.begin(), inits.end(), [&](const MpmObjectInit& a, const MpmObjectInit& b) {
    const int ma = material_of(a), mb = material_of(b);
    if (keeps_F(ma) != keeps_F(mb)) return keeps_F(ma);
    return ma < mb;
  });
  size_t total = 0, total_tracers = 0, with_F = 0;
  bool any_ghost = false;
  for (const MpmObjectInit& init : inits) {
    total += init.particles.size();
    if (keeps_F(material_of(init))) with_F += init.particles.size();
    total_tracers += init.gaussians.size();
    any_ghost = any_ghost || !init.ghost.empty();
  }
  if (any_ghost) ghost_.reserve(total);
  bool any_colour_source = false;
  for (const MpmObjectInit& init : inits) any_colour_source = any_colour_source || !init.colour_source.empty();

  const int n = static_cast<int>(total);
  particles_.x = decltype(particles_.x)("splatsim::mpm::x", n);
  particles_.v = decltype(particles_.v)("splatsim::mpm::v", n);
  particles_.F = decltype(particles_.F)("splatsim::mpm::F", with_F);
  particles_.J = decltype(particles_.J)("splatsim::mpm::J", total - with_F);
  particles_.j_begin = static_cast<int>(with_F);
  particles_.C = decltype(particles_.C)("splatsim::mpm::C", n);
  particles_.mass = decltype(particles_.mass)("splatsim::mpm::mass", n);
  particles_.vol0 = decltype(particles_.vol0)("splatsim::mpm::vol0", n);
  // Plastic state: as many slots as the most demanding material present (none: no allocation).
  int slots = 0;
  for (const MpmObjectInit& init : inits)
    mpm::with_material_at(MpmMaterials{}, mpm_spec(scene.objects[size_t(init.scene_index)]).material.index,
                          [&](auto m) { slots = std::max(slots, decltype(m)::state_slots); });
  particles_.plastic = decltype(particles_.plastic)("splatsim::mpm::plastic", slots > 0 ? n : 0, slots);
  particles_.object = decltype(particles_.object)("splatsim::mpm::object", n);
  auto hx = Kokkos::create_mirror_view(particles_.x);
  auto hv = Kokkos::create_mirror_view(particles_.v);
  auto hF = Kokkos::create_mirror_view(particles_.F);
  auto hJ = Kokkos::create_mirror_view(particles_.J);
  auto hm = Kokkos::create_mirror_view(particles_.mass);
  auto hV = Kokkos::create_mirror_view(particles_.vol0);
  auto hplastic = Kokkos::create_mirror_view(particles_.plastic);
  auto hobj = Kokkos::create_mirror_view(particles_.object);
  int p = 0;
  std::vector<std::uint32_t> tracer_source;  // splat index of each tracer
  for (size_t k = 0; k < inits.size(); ++k) {
    const ObjectSpec& o = scene.objects[static_cast<size_t>(inits[k].scene_index)];
    ObjectRange range;
    range.name = o.name;
    range.begin = p;
    const MpmMaterialSpec& mat = mpm_spec(o).material;
    range.material = mat.index;
    range.material_values = mat.values;
    range.stores_F = keeps_F(mat.index);
    range.wave_speed = mat.wave_speed();
    range.diffusivity = mat.viscosity() / mat.density;
    range.color = o.color;
    range.opacity = o.opacity;
    range.export_particles = inits[k].export_particles;
    // SPEC 2.2: V0 = V_total / N, m = rho V0, F = I (or J = 1), v from the scene.
    const double v0 = inits[k].particle_volume;
    for (const Vec3d& q : inits[k].particles) {
      for (int a = 0; a < 3; ++a) {
        hx(p, a) = Real(q[a]);
        hv(p, a) = Real(o.velocity[a]);
        if (range.stores_F)
          for (int b = 0; b < 3; ++b) hF(p, a, b) = Real(a == b ? 1 : 0);
      }
      if (!range.stores_F) hJ(p - particles_.j_begin) = Real(1);
      hm(p) = Real(mat.density * v0);
      hV(p) = Real(v0);
      with_material(range, [&](auto m, const auto& params) {
        Real state[mpm::kStateArray<decltype(m)>] = {};
        decltype(m)::init_state(params, state);
        for (int k = 0; k < decltype(m)::state_slots; ++k) hplastic(p, k) = state[k];
        return 0;
      });
      hobj(p) = static_cast<int>(k);
      ++p;
    }
    range.end = p;
    if (!range.stores_F)
      start_hydrostatic(scene.sim.gravity, mat, range.begin, range.end, particles_.j_begin, hx, hJ);
    if (any_ghost)
      for (size_t q = 0; q < inits[k].particles.size(); ++q) ghost_.push_back(inits[k].ghost.empty() ? 0 : inits[k].ghost[q]);
    if (any_colour_source)
      for (size_t q = 0; q < inits[k].particles.size(); ++q)
        colour_source_.push_back(inits[k].colour_source.empty() ? UINT32_MAX : inits[k].colour_source[q]);
    range.tracer_begin = static_cast<int>(tracer_source.size());
    tracer_source.insert(tracer_source.end(), inits[k].gaussians.begin(), inits[k].gaussians.end());
    range.tracer_end = static_cast<int>(tracer_source.size());
    objects_.push_back(range);
  }
  if (total_tracers > 0 || any_colour_source) splat_ = assets.splat;
  if (total_tracers > 0) {
    // The original Gaussians, with their rest shape and colour, ride the velocity field.
    driven_ = DrivenGaussians(splat_, std::move(tracer_source));
    tracers_.x = decltype(tracers_.x)("splatsim::mpm::tracer_x", driven_.size());
    tracers_.F = decltype(tracers_.F)("splatsim::mpm::tracer_F", driven_.size());
    driven_.initial_state(tracers_.x, tracers_.F);
  }
  Kokkos::deep_copy(particles_.x, hx);
  Kokkos::deep_copy(particles_.v, hv);
  Kokkos::deep_copy(particles_.F, hF);
  Kokkos::deep_copy(particles_.J, hJ);
  Kokkos::deep_copy(particles_.mass, hm);
  Kokkos::deep_copy(particles_.vol0, hV);
  Kokkos::deep_copy(particles_.plastic, hplastic);
  Kokkos::deep_copy(particles_.object, hobj);  // C is zero-initialised by its constructor

  colliders_ = make_mpm_colliders(scene, assets);
  grid_ = Grid("splatsim::mpm::grid", static_cast<size_t>(geom_.nodes()));
  scatter_ = GridScatter(grid_);
  face_.nodes = grid_;
  face_.geom = geom_;
  double max_v2 = 0;  // initial velocities set the first CFL step
  for (const MpmObjectInit& init : inits) {
    const Vec3d& v = scene.objects[static_cast<size_t>(init.scene_index)].velocity;
    max_v2 = std::max(max_v2, v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
  }
  max_v2_ = Real(max_v2);
  degenerate_.assign(objects_.size(), Degenerate{});
  first_bad_.assign(objects_.size(), -1);
}

std::size_t MpmSolver::device_bytes() const {
  const size_t n = static_cast<size_t>(particles_.size());
  const size_t per_particle = (3 + 3 + 9 + 2 + particles_.plastic.extent(1)) * sizeof(Real) + sizeof(int);
  const size_t kinematic = (particles_.F.span() + particles_.J.span()) * sizeof(Real);  // F or J, per material
  const size_t copies = static_cast<size_t>(ExecSpace().concurrency()) > 1 &&
                                scatter_is_duplicated<GridScatter>::value
                            ? static_cast<size_t>(ExecSpace().concurrency())
                            : 0;
  const size_t tracer_bytes = static_cast<size_t>(tracers_.size()) * 12 * sizeof(Real) + driven_.device_bytes();
  return n * per_particle + kinematic + grid_.span() * sizeof(Real) * (1 + copies) + tracer_bytes + resort_device_bytes();
}

double MpmSolver::stable_dt(double cfl) const {
  const double dx = geom_.dx;
  double dt = 1e30;
  for (const ObjectRange& o : objects_) {
    dt = std::min(dt, cfl * dx / o.wave_speed);
    if (o.diffusivity > 0) dt = std::min(dt, cfl * dx * dx / (6 * o.diffusivity));  // explicit viscosity
  }
  // Motion: no particle may move more than cfl cells in the next step at its predicted speed
  // |v| + |a| dt, with a the last substep's velocity change over its length. The change is what
  // sees a fast state coming: an impact stops particles and loads the stress, and the released
  // stress accelerates them in the next step, so the bound stays low until the accelerations
  // subside instead of jumping back to the rest wave-speed step while the material is loaded.
  // Solving (V + A dt) dt = L for dt, with L = cfl dx.
  const double V = std::sqrt(static_cast<double>(max_v2_));
  const double A = last_dt_ > 0 ? std::sqrt(static_cast<double>(max_dv2_)) / last_dt_ : 0.0;
  // A flagged or overflowing state: no step is stable (check() names the particle).
  if (!(max_v2_ < mpm::non_finite_flag<Real>()) || !std::isfinite(V) || !std::isfinite(A)) return 0;
  const double L = cfl * dx;
  if (V > 0 || A > 0) dt = std::min(dt, 2 * L / (V + std::sqrt(V * V + 4 * A * L)));
  return dt;
}

void MpmSolver::lap(double& bucket, std::chrono::steady_clock::time_point& t) const {
  if (!timing_) return;
  Kokkos::fence();
  const auto now = std::chrono::steady_clock::now();
  bucket += std::chrono::duration<double>(now - t).count();
  t = now;
}

void MpmSolver::predict(const StepContext& ctx) {
  maybe_resort(ctx);  // every sort_every substeps (mpm_resort.cpp)
  const Real dt = Real(ctx.dt);
  const ExecSpace& exec = ctx.exec;
  if (face_.readers > 0) {
    Real speed = 0;
    particle_bounds(exec, particles_.size(), particles_.x, particles_.v, face_.lo, face_.hi, speed);
  }
  auto t = std::chrono::steady_clock::now();
  // contribute() adds into the grid, so it starts from zero (with atomic scatter, reset() zeroes
  // the grid itself and the copy is one cheap pass).
  Kokkos::deep_copy(exec, grid_, Real(0));
  scatter_.reset();
  lap(times_.clear, t);
  for (const ObjectRange& o : objects_)
    with_material(o, [&](auto m, const auto& params) {
      mpm::p2g<decltype(m)>(exec, o.begin, o.end, particles_, scatter_, geom_, dt, params);
      return 0;
    });
  ksv::contribute(grid_, scatter_);
  lap(times_.p2g, t);
  mpm::grid_update(exec, grid_, geom_, dt, gravity_);
  // Colliders act on nodes within half a cell of their surface, so particles cannot tunnel in.
  for (const MpmCollider& c : colliders_)
    mpm::apply_sdf_collider(exec, grid_, geom_, c.sdf, c.wall, c.friction, Real(0.5) * geom_.dx);
  lap(times_.grid, t);
}

void MpmSolver::finish(const StepContext& ctx) {
  const Real dt = Real(ctx.dt);
  const ExecSpace& exec = ctx.exec;
  auto t = std::chrono::steady_clock::now();
  Real max_v2 = 0, max_dv2 = 0;
  for (std::size_t k = 0; k < objects_.size(); ++k) {
    const ObjectRange& o = objects_[k];
    const mpm::G2pStats<Real> s = with_material(o, [&](auto m, const auto& params) {
      return mpm::g2p<decltype(m)>(exec, o.begin, o.end, particles_, grid_, geom_, dt, params);
    });
    max_v2 = std::max(max_v2, s.max_v2);
    max_dv2 = std::max(max_dv2, s.max_dv2);
    first_bad_[k] = s.first_bad == s.kNoParticle ? -1 : s.first_bad;
    if (o.end > o.begin) note_degenerate(ctx, k, s.inverted, s.collapsed, double(s.min_J));
  }
  max_v2_ = max_v2;
  max_dv2_ = max_dv2;
  last_dt_ = ctx.dt;
  if (tracers_.size() > 0) mpm::g2p_tracers(exec, tracers_, grid_, geom_, dt);
  lap(times_.g2p, t);
}

// Inverted and collapsed particles are finite states every material still evaluates (the SVD puts
// det F's sign on the smallest singular value, and the elastic energy pushes them back), and a few
// crushed at a sharp contact recover: a warning, not a failure. Many mean the result is not to be
// trusted there (too soft a material for its load: fixed corotated has no volume barrier), so they
// are never silent, and a numerical failure after them says so.
void MpmSolver::note_degenerate(const StepContext& ctx, std::size_t k, int inverted, int collapsed, double min_J) {
  Degenerate& d = degenerate_[k];
  d.inverted_max = std::max(d.inverted_max, double(inverted));
  d.collapsed_max = std::max(d.collapsed_max, double(collapsed));
  d.min_J = std::min(d.min_J, min_J);
  const ObjectRange& o = objects_[k];
  auto warn = [&](bool inv, int count, double& first_t) {
    if (count == 0 || first_t >= 0) return;
    first_t = ctx.t_end();
    const int p = with_material(o, [&](auto m, const auto&) {
      return mpm::first_degenerate<decltype(m)>(ctx.exec, o.begin, o.end, particles_, inv);
    });
    std::ostringstream os;
    os << "mpm object '" << o.name << "': " << count << " particle" << (count == 1 ? "" : "s")
       << (inv ? " inverted (volume ratio J = det F <= 0)" : " collapsed (volume ratio 0 < J < 1e-3)")
       << " at t = " << first_t << " s, the first particle " << (p >= 0 ? original_index(p) - o.begin : -1)
       << " (least J " << min_J << "); the material is too soft for its load or the step too large there: "
          "summary.json counts them (mpm counters inverted_particles_max, collapsed_particles_max, min_J)";
    warnings_.push_back(os.str());
  };
  warn(true, inverted, d.first_inverted_t);
  warn(false, collapsed, d.first_collapsed_t);
}

std::vector<std::pair<std::string, double>> MpmSolver::counters() const {
  std::vector<std::pair<std::string, double>> c;
  for (std::size_t k = 0; k < objects_.size(); ++k) {
    const Degenerate& d = degenerate_[k];
    const std::string& n = objects_[k].name;
    c.push_back({"inverted_particles_max." + n, d.inverted_max});
    c.push_back({"collapsed_particles_max." + n, d.collapsed_max});
    c.push_back({"min_J." + n, d.min_J});
    if (d.first_inverted_t >= 0) c.push_back({"first_inverted_s." + n, d.first_inverted_t});
    if (d.first_collapsed_t >= 0) c.push_back({"first_collapsed_s." + n, d.first_collapsed_t});
  }
  return c;
}

void MpmSolver::check(const StepContext& ctx) const {
  if (max_v2_ < mpm::non_finite_flag<Real>()) return;
  const double t = ctx.t_end(), dt = ctx.dt;
  for (std::size_t k = 0; k < objects_.size(); ++k) {
    const int bad = first_bad_[k];  // G2P's least flagged particle of this object
    if (bad < 0) continue;
    const ObjectRange& o = objects_[k];
    std::ostringstream os;
    os << "numerical failure: object '" << o.name << "' (mpm), particle " << (original_index(bad) - o.begin)
       << ", has a non-finite position, velocity or deformation (F or J), or a speed or speed change of 1e15 m/s "
          "or more, at t = "
       << t << " s (last substep dt = " << dt << " s). Try a smaller simulation.max_dt or cfl.";
    const Degenerate& d = degenerate_[k];
    if (d.first_collapsed_t >= 0 || d.first_inverted_t >= 0)
      os << " Before it, particles of '" << o.name << "' had collapsed or inverted (from t = "
         << (d.first_collapsed_t >= 0 && (d.first_inverted_t < 0 || d.first_collapsed_t < d.first_inverted_t)
                 ? d.first_collapsed_t
                 : d.first_inverted_t)
         << " s): the material is too soft for its load (an impact beyond its stiffness crushes it).";
    throw NumericalError(os.str());
  }
  throw NumericalError("numerical failure in mpm at t = " + std::to_string(t) + " s: a particle's state is not finite");
}

void MpmSolver::append_state(StateFrame& frame) const {
  auto hx = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), particles_.x);
  auto hv = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), particles_.v);
  auto hF = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), particles_.F);
  auto hJ = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), particles_.J);
  const int jb = particles_.j_begin;
  const std::vector<int> at = export_order();  // construction order, whatever the re-sorts did
  for (const ObjectRange& o : objects_) {
    ObjectState s;
    s.name = o.name;
    s.solver = "mpm";
    s.count = static_cast<size_t>(o.end - o.begin);
    s.x.reserve(s.count * 3);
    s.v.reserve(s.count * 3);
    s.F.reserve(s.count * 9);
    for (int q = o.begin; q < o.end; ++q) {
      const int p = at[static_cast<size_t>(q)];
      // An F-less material (fluid) writes the isotropic F = J^(1/3) I of its volume ratio.
      const double iso = o.stores_F ? 0 : std::cbrt(static_cast<double>(hJ(p - jb)));
      for (int a = 0; a < 3; ++a) {
        s.x.push_back(hx(p, a));
        s.v.push_back(hv(p, a));
        for (int b = 0; b < 3; ++b) s.F.push_back(o.stores_F ? double(hF(p, a, b)) : (a == b ? iso : 0.0));
      }
    }
    frame.objects.push_back(std::move(s));
  }
}

void MpmSolver::append_gaussians(GaussianCloud& cloud) const {
  append_particle_gaussians(cloud);
  if (tracers_.size() > 0) driven_.append(cloud, tracers_.x, tracers_.F);
}

// Particles of objects that export them (shapes; splat objects with interior_gaussians), ghosts
// never: isotropic rest Gaussians of the particle's volume, deformed by F where the material's
// Gaussians deform (kGaussiansDeform; fluids and sand keep the rest sphere), the object's colour.
void MpmSolver::append_particle_gaussians(GaussianCloud& cloud) const {
  const int n = particles_.size();
  Kokkos::View<float* [3], Device> log_scale("splatsim::mpm::export_scale", n);
  Kokkos::View<float* [4], Device> rot("splatsim::mpm::export_rot", n);
  for (const ObjectRange& o : objects_) {
    if (!o.export_particles) continue;
    with_material(o, [&](auto m, const auto&) {
      using M = decltype(m);
      splat::particle_gaussians<mpm::kStoresF<M> && mpm::kGaussiansDeform<M>>(ExecSpace(), o.begin, o.end, particles_.F,
                                                                            particles_.vol0, log_scale, rot);
      return 0;
    });
  }
  auto hx = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), particles_.x);
  auto hs = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), log_scale);
  auto hr = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), rot);
  const std::vector<int> at = export_order();  // construction order, whatever the re-sorts did
  for (const ObjectRange& o : objects_) {
    if (!o.export_particles) continue;
    const float logit = static_cast<float>(std::log(o.opacity / (1 - o.opacity)));
    size_t g = cloud.count;
    size_t exported = 0;
    for (int p = o.begin; p < o.end; ++p) exported += ghost_.empty() || !ghost_[static_cast<size_t>(p)];
    cloud.resize(g + exported);
    for (int q = o.begin; q < o.end; ++q) {
      const int p = at[static_cast<size_t>(q)];
      if (!ghost_.empty() && ghost_[static_cast<size_t>(p)]) continue;
      for (int a = 0; a < 3; ++a) {
        cloud.xyz[g * 3 + a] = static_cast<float>(hx(p, a));
        cloud.f_dc[g * 3 + a] = static_cast<float>((o.color[a] - 0.5) / kShC0);
        cloud.scale[g * 3 + a] = hs(p, a);
      }
      for (int c = 0; c < 4; ++c) cloud.rot[g * 4 + c] = hr(p, c);
      cloud.opacity[g] = logit;
      const std::uint32_t src = colour_source_.empty() ? UINT32_MAX : colour_source_[static_cast<size_t>(p)];
      if (src != UINT32_MAX) {  // the nearest original Gaussian's colour and opacity (view-independent part)
        for (int a = 0; a < 3; ++a) cloud.f_dc[g * 3 + a] = splat_->f_dc[size_t(src) * 3 + a];
        cloud.opacity[g] = splat_->opacity[src];
      }
      ++g;
    }
  }
}

EnergyBudget MpmSolver::energy() const {
  const ExecSpace exec;
  double m[8];
  mpm::particle_moments(exec, particles_, m);
  EnergyBudget e;
  e.kinetic = m[4];
  e.potential = -(gravity_[0] * m[5] + gravity_[1] * m[6] + gravity_[2] * m[7]);
  for (const ObjectRange& o : objects_)
    e.elastic += with_material(o, [&](auto m, const auto& params) {
      return mpm::elastic_energy<decltype(m)>(exec, o.begin, o.end, particles_, params);
    });
  return e;
}

void register_mpm_solver(SolverRegistry& registry) {
  SolverInfo info;
  info.name = "mpm";
  info.description = "MLS-MPM with APIC transfers (solids and fluids)";
  info.effects = mpm_effects;
  info.create = [](const Scene& scene, const Assets& assets, const std::vector<int>& objects) -> std::unique_ptr<Solver> {
    return std::make_unique<MpmSolver>(scene, assets, prepare_mpm_objects(scene, assets, objects));
  };
  info.validate = [](const Scene& scene, const Assets& assets, const std::vector<int>& objects) {
    prepare_mpm_objects(scene, assets, objects);  // the fill's checks; no particles or grid allocated
    return std::vector<std::string>{};
  };
  info.memory = mpm_memory_estimate;  // mpm_memory.cpp
  info.scene_keys = register_mpm_keys;
  registry.add(std::move(info));
}

}  // namespace splatsim
