#include "solvers/rigid/rigid_solver.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "rigid/dynamics.hpp"
#include "rigid/integrator.hpp"
#include "rigid/contact_sdf.hpp"
#include "solvers/mpm/mpm_colliders.hpp"
#include "solvers/registry.hpp"
#include "solvers/rigid/rigid_keys.hpp"

namespace splatsim {

using rigid::M3;
using rigid::V3;

namespace {
rigid::ContactParams contact_params(const RigidSettings& r) {
  rigid::ContactParams p;
  p.iterations = r.iterations;
  p.tolerance = r.tolerance;
  p.friction = r.friction;
  p.restitution = r.restitution;
  p.margin = r.margin;
  p.erp = r.erp;
  p.slop = r.slop;
  p.ground = r.ground;
  p.self_collision = r.self_collision;
  p.filter_base = true;  // a robot's base does not collide with its first links
  p.correction = r.correction == "baumgarte" ? rigid::PositionCorrection::Baumgarte
                 : r.correction == "none"    ? rigid::PositionCorrection::None
                                             : rigid::PositionCorrection::SplitImpulse;
  return p;
}

// The scene's [[collider]]s are static obstacles for rigid bodies too (their SDF, as for MPM).
std::vector<rigid::StaticSdf> collider_statics(const Scene& scene, const Assets& assets) {
  std::vector<rigid::StaticSdf> out;
  for (std::size_t i = 0; i < scene.colliders.size(); ++i) {
    const ColliderSpec& c = scene.colliders[i];
    rigid::StaticSdf st;
    if (c.shape.kind == ShapeKind::Mesh) {
      SdfBakeOptions opt = rigid::default_shape_bake_options();
      opt.resolution = c.resolution;
      st = rigid::static_mesh_collider(assets.collider_meshes[i]->mesh, {}, opt);  // placed mesh: world frame
    } else if (c.shape.kind == ShapeKind::Plane) {
      const Shape& s = c.shape;
      st.sdf = geometry::make_sdf_sampler<double, rigid::HostDevice>(
          geometry::sdf_plane<double>(s.normal[0], s.normal[1], s.normal[2], s.center[0], s.center[1], s.center[2]));
    } else {
      st.sdf = geometry::make_sdf_sampler<double, rigid::HostDevice>(placed_analytic_sdf<double>(c.shape));
    }
    // slip: frictionless; friction: its coefficient; sticky: the rigid default.
    st.friction = c.boundary == WallKind::Friction ? c.friction : c.boundary == WallKind::Slip ? 0.0 : -1.0;
    st.name = c.name;
    out.push_back(std::move(st));
  }
  if (assets.background) {  // [splat.collider]: the captured background
    const BackgroundColliderSpec& c = scene.splat.collider;
    rigid::StaticSdf st;
    st.sdf = geometry::make_sdf_sampler<double, rigid::HostDevice>(to_sdf_grid<rigid::HostDevice>(*assets.background));
    st.friction = c.boundary == WallKind::Friction ? c.friction : c.boundary == WallKind::Slip ? 0.0 : -1.0;
    st.name = "splat background";
    out.push_back(std::move(st));
  }
  return out;
}

rigid::Integrator integrator_of(const std::string& s) {
  if (s == "semi_implicit_euler") return rigid::Integrator::SemiImplicitEuler;
  return rigid::Integrator::ImplicitFast;
}
}  // namespace

RigidSolver::RigidSolver(const Scene& scene, const Assets& assets, RigidSetup setup)
    : model_(std::move(setup.model)),
      objects_(std::move(setup.objects)),
      warnings_(std::move(setup.warnings)),
      qpos_(std::move(setup.qpos)),
      qvel_(std::move(setup.qvel)),
      dt_cap_(rigid_settings(scene).dt),
      max_speed_(rigid_settings(scene).max_speed),
      max_angular_speed_(rigid_settings(scene).max_angular_speed),
      q_checked_(qpos_) {  // check() bounds each substep's change from the start
  for (const RigidObjectInit& o : objects_) {
    object_names_.push_back(o.range.name);
    const std::string& robot = rigid_spec(scene.objects[static_cast<std::size_t>(o.scene_index)]).robot;
    if (!robot.empty()) robot_files_.push_back(robot);
  }
  stepper_ = std::make_unique<rigid::ContactStepper>(model_, contact_params(rigid_settings(scene)));
  stepper_->integrator = integrator_of(rigid_settings(scene).integrator);
  stepper_->pd = std::move(setup.pd);
  stepper_->statics = collider_statics(scene, assets);
  fext_.assign(6 * static_cast<std::size_t>(model_.nlinks()), 0.0);
  update_poses();
  build_body_face();
  // Gaussians that ride links: the splat's (splat bodies) and the virtual assets' surfels.
  std::vector<std::uint32_t> sources;
  std::vector<int> links;
  for (const RigidObjectInit& o : objects_)
    for (std::uint32_t g : o.gaussians) {
      sources.push_back(g);
      links.push_back(o.range.link_begin);
    }
  if (!sources.empty()) add_riders(assets.splat, std::move(sources), std::move(links));
  if (setup.surfels.cloud && setup.surfels.cloud->count > 0) {
    std::vector<std::uint32_t> all(setup.surfels.cloud->count);
    for (std::uint32_t g = 0; g < all.size(); ++g) all[g] = g;
    add_riders(setup.surfels.cloud, std::move(all), std::move(setup.surfels.link));
  }
}

void RigidSolver::add_riders(std::shared_ptr<const GaussianCloud> cloud, std::vector<std::uint32_t> sources,
                             std::vector<int> links) {
  // Offsets in the link frame at the start: x0 = p0 + R0 offset.
  Riders r;
  for (std::size_t t = 0; t < sources.size(); ++t) {
    const float* x = cloud->xyz.data() + 3 * static_cast<std::size_t>(sources[t]);
    const V3 x0{{double(x[0]), double(x[1]), double(x[2])}};
    const int l = links[t];
    r.offset.push_back(l < 0 ? x0 : rigid::mtv(st_[static_cast<std::size_t>(l)].Rw, x0 - st_[static_cast<std::size_t>(l)].pw));
  }
  r.link = std::move(links);
  r.gaussians = DrivenGaussians(std::move(cloud), std::move(sources));
  r.x = DrivenGaussians::Positions("splatsim::rigid::gaussian_x", r.gaussians.size());
  r.F = DrivenGaussians::Deformations("splatsim::rigid::gaussian_F", r.gaussians.size());
  r.gaussians.initial_state(r.x, r.F);
  riders_.push_back(std::move(r));
  if (R0_.empty())
    for (const rigid::LinkState& ls : st_) R0_.push_back(ls.Rw);
}

std::size_t RigidSolver::device_bytes() const {
  std::size_t b = 0;
  for (const Riders& r : riders_) b += r.gaussians.device_bytes() + static_cast<std::size_t>(r.gaussians.size()) * 12 * sizeof(Real);
  return b;
}

void RigidSolver::append_gaussians(GaussianCloud& cloud) const {
  // x = p(t) + R(t) offset, F = R(t) R(0)^T: a rigid motion of every Gaussian.
  if (riders_.empty()) return;  // no object emits Gaussians (R0_ is only set with riders)
  std::vector<M3> Rrel(st_.size());
  for (std::size_t l = 0; l < st_.size(); ++l) Rrel[l] = st_[l].Rw * transpose(R0_[l]);
  for (const Riders& r : riders_) {
    // Mirror with the current values: world-fixed riders are skipped below, and the whole
    // mirror goes back to the device (a bare mirror would zero them on a GPU).
    auto hx = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), r.x);
    auto hF = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), r.F);
    for (int t = 0; t < r.gaussians.size(); ++t) {
      const int l = r.link[static_cast<std::size_t>(t)];
      if (l < 0) continue;  // fixed in the world: initial_state already holds it
      const rigid::LinkState& ls = st_[static_cast<std::size_t>(l)];
      const V3 x = ls.pw + ls.Rw * r.offset[static_cast<std::size_t>(t)];
      for (int a = 0; a < 3; ++a) {
        hx(t, a) = Real(x[a]);
        for (int b = 0; b < 3; ++b) hF(t, a, b) = Real(Rrel[static_cast<std::size_t>(l)](a, b));
      }
    }
    Kokkos::deep_copy(r.x, hx);
    Kokkos::deep_copy(r.F, hF);
    r.gaussians.append(cloud, r.x, r.F);
  }
}

void RigidSolver::update_poses() { st_ = rigid::forward_kinematics(model_, qpos_); }

double RigidSolver::stable_dt(double) const {
  return dt_cap_ > 0 ? dt_cap_ : std::numeric_limits<double>::infinity();
}

void RigidSolver::predict(const StepContext& ctx) {
  const double time = ctx.t, dt = ctx.dt;
  // The state entering the substep (the scene's initial velocities at the first) is never stepped
  // when it is absurd: later ones were checked at the end of the last substep.
  if (ctx.step == 0) guard("entering the substep at", time, dt, false);
  // Applied joint forces: gravity compensation g(q) (the bias at rest) and motor actuators
  // tau = gear clamp(u) at the start of the step.
  std::fill(stepper_->tau.begin(), stepper_->tau.end(), 0.0);
  bool compensate = false;
  for (const RigidObjectInit& o : objects_) compensate = compensate || o.gravity_compensation;
  if (compensate) {
    const std::vector<double> g = rigid::bias_forces(model_, qpos_, std::vector<double>(qvel_.size(), 0.0));
    for (const RigidObjectInit& o : objects_)
      if (o.gravity_compensation)
        for (int d : o.controlled_dofs) stepper_->tau[static_cast<std::size_t>(d)] += g[static_cast<std::size_t>(d)];
  }
  for (const RigidObjectInit& o : objects_) {
    if (o.motor_schedule.empty()) continue;
    std::vector<double> u(o.motors.size()), du(o.motors.size());
    o.motor_schedule.at(time, u.data(), du.data());
    for (std::size_t m = 0; m < u.size(); ++m) {
      const rigid::Actuator& a = model_.actuators[static_cast<std::size_t>(o.motors[m])];
      double f = a.ctrllimited ? std::min(std::max(u[m], a.ctrlrange[0]), a.ctrlrange[1]) : u[m];
      if (a.forcelimited) f = std::min(std::max(f, a.forcerange[0]), a.forcerange[1]);
      stepper_->tau[static_cast<std::size_t>(model_.links[a.link].dadr)] += a.gear * f;
    }
  }
  // Targets at the end of the step: the implicit PD pulls towards where the script is at t + dt.
  for (const RigidObjectInit& o : objects_) {
    if (o.schedule.empty()) continue;
    std::vector<double> q(o.controlled_dofs.size()), qd(o.controlled_dofs.size());
    o.schedule.at(time + dt, q.data(), qd.data());
    for (std::size_t i = 0; i < q.size(); ++i) {
      rigid::PdController& pd = stepper_->pd[static_cast<std::size_t>(o.controlled_dofs[i])];
      pd.q_target = q[i];
      pd.qd_target = qd[i];
    }
  }
  // Couplers see where the bodies are heading: a trial step without their impulses (poses stay
  // at the substep's start). finish takes the real step from the same state, with them.
  if (face_.readers > 0 && model_.nv > 0) {
    trial_q_ = qpos_;
    trial_v_ = qvel_;
    stepper_->dt = dt;
    stepper_->fext = fext_;
    if (!stepper_->step(trial_q_, trial_v_)) failed_ = true;
    refresh_body_face(trial_v_);
  } else {
    refresh_body_face(qvel_);
  }
}

void RigidSolver::finish(const StepContext& ctx) {
  const double dt = ctx.dt;
  apply_face_impulses(dt);
  if (model_.nv > 0) {
    stepper_->dt = dt;
    stepper_->fext = fext_;
    if (!stepper_->step(qpos_, qvel_)) failed_ = true;
  }
  std::fill(fext_.begin(), fext_.end(), 0.0);
  update_poses();
}

namespace {
// A substep may move a coordinate by at most (bound x dt) plus this much, which leaves room for
// position corrections (split impulse, Baumgarte) that push overlapping shapes apart.
constexpr double kMaxJump = 1.0;  // rad or m
}  // namespace

// The speed bounds (rigid.max_speed, rigid.max_angular_speed) are physical: no real scene gets
// near them (the fastest motors and spindles turn below 1e4 rad/s; rigid bodies at the time steps
// of a scene stay far below 1 km/s), yet a solver blowing up on overlapping links or violated
// limits crosses them in one step while every number is still finite, and a body given an absurd
// speed would otherwise be stepped (a contact-free step moves it speed x dt, e.g. through the ground).
void RigidSolver::guard(const char* when, double t, double dt, bool jumps) const {
  auto fail = [&](const std::string& what, int link) {
    std::string object = "?";
    for (const RigidObjectInit& o : objects_)
      if (link >= o.range.link_begin && link < o.range.link_end) object = o.range.name;
    std::ostringstream os;
    if (link >= 0) os << "rigid object \"" << object << "\", joint \"" << model_.link_names[link] << "\": ";
    else os << "rigid objects: ";
    os << what << " " << when << " t = " << t << " s (dt = " << dt << " s)";
    throw NumericalError(os.str());
  };
  if (failed_) fail("the mass matrix (with the implicit PD and damping terms) is not positive definite", -1);
  for (int i = 0; i < model_.nlinks(); ++i) {
    const rigid::Link& L = model_.links[i];
    for (int k = 0; k < L.nq; ++k)
      if (!std::isfinite(qpos_[L.qadr + k])) fail("position is not finite", i);
    for (int k = 0; k < L.nv; ++k)
      if (!std::isfinite(qvel_[L.dadr + k])) fail("velocity is not finite", i);
  }
  // Finite but absurd: speeds beyond the physical bounds, or a coordinate that jumped further
  // in one substep than those speeds allow (quaternions are normalised, so only hinge, slide and
  // free-body positions are compared). A free body's speed is the norm of its linear velocity.
  auto bound = [&](double value, double limit, const char* what, const char* unit, const char* key, int link) {
    if (std::abs(value) <= limit) return;
    std::ostringstream os;
    os << what << " " << value << " " << unit << " exceeds the physical bound " << limit << " " << unit << " (" << key
       << "; the state has diverged: overlapping links or joints outside their limits at the start, an absurd initial "
          "velocity, or too large a time step)";
    fail(os.str(), link);
  };
  const double vmax = max_speed_, wmax = max_angular_speed_;
  for (int i = 0; i < model_.nlinks(); ++i) {
    const rigid::Link& L = model_.links[i];
    const double* v = qvel_.data() + L.dadr;
    if (L.type == rigid::JointType::Free) {
      bound(std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]), vmax, "speed", "m/s", "rigid.max_speed", i);
      bound(std::sqrt(v[3] * v[3] + v[4] * v[4] + v[5] * v[5]), wmax, "angular speed", "rad/s", "rigid.max_angular_speed", i);
    } else {
      const bool linear = L.type == rigid::JointType::Slide;
      for (int k = 0; k < L.nv; ++k)
        bound(v[k], linear ? vmax : wmax, linear ? "speed" : "angular speed", linear ? "m/s" : "rad/s",
              linear ? "rigid.max_speed" : "rigid.max_angular_speed", i);
    }
    if (!jumps || q_checked_.size() != qpos_.size()) continue;
    const bool slide = L.type == rigid::JointType::Slide;
    const int compared = L.type == rigid::JointType::Free ? 3 : (L.type == rigid::JointType::Hinge || slide) ? 1 : 0;
    for (int k = 0; k < compared; ++k) {
      const bool linear = L.type != rigid::JointType::Hinge;
      bound(qpos_[L.qadr + k] - q_checked_[L.qadr + k], (linear ? vmax : wmax) * dt + kMaxJump,
            "change in one substep of", linear ? "m" : "rad", linear ? "rigid.max_speed" : "rigid.max_angular_speed", i);
    }
  }
}

void RigidSolver::check(const StepContext& ctx) const {
  guard("at", ctx.t_end(), ctx.dt, true);
  q_checked_ = qpos_;
}

int RigidSolver::link_index(const std::string& object, const std::string& link) const {
  return model_.link_index(object + "/" + link);
}

void RigidSolver::link_pose(int link, V3& position, M3& rotation) const {
  position = st_[static_cast<std::size_t>(link)].pw;
  rotation = st_[static_cast<std::size_t>(link)].Rw;
}

V3 RigidSolver::point_velocity(int link, const V3& p) const {
  std::vector<double> J(3 * static_cast<std::size_t>(model_.nv));
  rigid::point_jacobian(model_, st_, link, p, J.data());
  V3 v{{0, 0, 0}};
  for (int r = 0; r < 3; ++r)
    for (int d = 0; d < model_.nv; ++d) v[r] += J[static_cast<std::size_t>(r * model_.nv + d)] * qvel_[d];
  return v;
}

void RigidSolver::apply_force(int link, const V3& f, const V3& p, const V3& torque) {
  // To the link frame at its origin: [R^T (torque + (p - o) x f); R^T f].
  const rigid::LinkState& s = st_[static_cast<std::size_t>(link)];
  const V3 n = rigid::mtv(s.Rw, torque + cross(p - s.pw, f)), fl = rigid::mtv(s.Rw, f);
  double* w = fext_.data() + 6 * static_cast<std::size_t>(link);
  for (int k = 0; k < 3; ++k) {
    w[k] += n[k];
    w[3 + k] += fl[k];
  }
}

void RigidSolver::append_state(StateFrame& frame) const {
  // Per object: one row per body (world origin, origin velocity, rotation as F), plus the
  // object's joint positions and velocities.
  for (const RigidObjectInit& o : objects_) {
    ObjectState s;
    s.name = o.range.name;
    s.solver = "rigid";
    for (int b = o.range.body_begin; b < o.range.body_end; ++b) {
      const int link = model_.body_link[static_cast<std::size_t>(b)];
      if (link < 0) continue;
      const rigid::LinkState& ls = st_[static_cast<std::size_t>(link)];
      const V3 v = point_velocity(link, ls.pw);
      for (int k = 0; k < 3; ++k) {
        s.x.push_back(ls.pw[k]);
        s.v.push_back(v[k]);
      }
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) s.F.push_back(ls.Rw(i, j));
      s.body_names.push_back(model_.body_names[static_cast<std::size_t>(b)].substr(o.range.name.size() + 1));
      ++s.count;
    }
    s.qpos.assign(qpos_.begin() + o.range.q_begin, qpos_.begin() + o.range.q_end);
    s.qvel.assign(qvel_.begin() + o.range.v_begin, qvel_.begin() + o.range.v_end);
    frame.objects.push_back(std::move(s));
  }
}

EnergyBudget RigidSolver::energy() const {
  EnergyBudget e;
  if (model_.nv == 0) return e;
  e.kinetic = rigid::kinetic_energy(model_, qpos_, qvel_);
  e.potential = rigid::potential_energy(model_, qpos_);  // gravity and joint springs
  return e;
}

std::vector<std::string> rigid_effects(const Scene& scene, const std::vector<int>& objects) {
  std::vector<std::string> e = {"integrator:" + rigid_settings(scene).integrator, "contacts:pgs"};
  bool robot = false, body = false, control = false;
  for (int i : objects) {
    const ObjectSpec& o = scene.objects[static_cast<std::size_t>(i)];
    (rigid_spec(o).robot.empty() ? body : robot) = true;
    control = control || rigid_spec(o).controlled;
  }
  if (robot) e.push_back("articulations");
  if (body) e.push_back("rigid_bodies");
  for (int i : objects)
    if (scene.objects[static_cast<std::size_t>(i)].from_splat) {
      e.push_back("splat_bodies");
      break;
    }
  if (control) e.push_back("pd_control");
  if (rigid_settings(scene).ground) e.push_back("ground_plane");
  if (!scene.colliders.empty()) e.push_back("sdf_colliders:" + std::to_string(scene.colliders.size()));
  if (scene.splat.collider.enabled) e.push_back("background_collider");
  return e;
}

void register_rigid_solver(SolverRegistry& registry) {
  SolverInfo info;
  info.name = "rigid";
  info.description = "articulated rigid bodies in reduced coordinates (CRBA, implicit-fast, LTDL, PGS contacts)";
  info.effects = rigid_effects;
  info.create = [](const Scene& scene, const Assets& assets, const std::vector<int>& objects) -> std::unique_ptr<Solver> {
    return std::make_unique<RigidSolver>(scene, assets, prepare_rigid_objects(scene, assets, objects));
  };
  info.validate = validate_rigid_objects;
  info.memory = rigid_memory_estimate;  // rigid_memory.cpp
  info.scene_keys = register_rigid_keys;
  registry.add(std::move(info));
}

}  // namespace splatsim
