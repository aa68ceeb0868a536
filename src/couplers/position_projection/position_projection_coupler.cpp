#include "couplers/position_projection/position_projection_coupler.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "couplers/body_impulses.hpp"
#include "couplers/registry.hpp"
#include "kernels/diagnostics/bounding_box.hpp"
#include "solvers/rigid/rigid_keys.hpp"

namespace splatsim {

PositionProjectionCoupler::PositionProjectionCoupler(const PositionProjectionSettings& s, double default_friction,
                                                     ParticleFace& particles, BodyFace& bodies)
    : part_(particles), bodies_(bodies), settings_(s), default_friction_(default_friction) {
  ++particles.readers;
  ++bodies.readers;
  const int n = static_cast<int>(part_.x.extent(0));
  auto hr = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), part_.radius);
  auto hw = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), part_.inv_mass);
  min_radius_ = std::numeric_limits<double>::infinity();
  for (int i = 0; i < n; ++i)
    if (hw(i) > 0) min_radius_ = std::min(min_radius_, double(hr(i)));
  resolve_attachments();
  // Contacts and attachments act inside every XPBD substep (before XPBD's walls and colliders: a
  // particle pressed between a body and the table stays on the table, the table carrying the
  // body through it). Measured once per World substep,
  // after XPBD's substeps, instead: the moves the cloth's constraints had not seen came back from
  // its next substeps as velocities of move / h, a hanging or draped cloth rang ever faster and
  // the time step collapsed (to 1e-5 s in scenes/cloth_ball_donut.toml).
  part_.inner.push_back([this](const StepContext& ctx, double h, int s, int it) { inner(ctx, h, s, it); });
}

void PositionProjectionCoupler::resolve_attachments() {
  if (settings_.attach.empty()) return;
  const int n = static_cast<int>(part_.x.extent(0));
  auto hx = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), part_.x);
  auto hw = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), part_.inv_mass);
  auto hl = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), bodies_.links);
  std::vector<int> owner(std::size_t(n), -1), link_of;  // per particle: the attachment that took it
  std::vector<int> particles;
  std::vector<Vec3d> local;
  for (std::size_t k = 0; k < settings_.attach.size(); ++k) {
    const ParticleAttachment& a = settings_.attach[k];
    const ParticleRange* obj = nullptr;
    for (const ParticleRange& r : part_.objects)
      if (r.name == a.object) obj = &r;
    if (!obj) throw SceneError(a.loc, "object", "no xpbd object named '" + a.object + "'");
    int link = -1;
    const std::string prefix = a.body + "/";
    for (std::size_t l = 0; l < bodies_.link_names.size() && link < 0; ++l) {
      const std::string& name = bodies_.link_names[l];
      if (name.compare(0, prefix.size(), prefix) != 0) continue;
      if (a.link.empty() || name.substr(prefix.size()) == a.link) link = static_cast<int>(l);
    }
    if (link < 0) {
      std::string names;
      for (const std::string& name : bodies_.link_names)
        if (name.compare(0, prefix.size(), prefix) == 0) names += (names.empty() ? "" : ", ") + name.substr(prefix.size());
      if (names.empty()) throw SceneError(a.loc, "body", "no rigid object named '" + a.body + "'");
      throw SceneError(a.loc, "link", "rigid object '" + a.body + "' has no link '" + a.link + "' (links: " + names + ")");
    }
    std::vector<int> chosen;
    if (a.box) {
      for (int i = obj->begin; i < obj->end; ++i) {
        bool in = hw(i) > 0;
        for (int c = 0; c < 3; ++c) in = in && hx(i, c) >= a.min[c] && hx(i, c) <= a.max[c];
        if (in) chosen.push_back(i);
      }
      if (chosen.empty())
        throw SceneError(a.loc, "min", "no free particle of '" + a.object + "' lies in the box [min, max]");
    } else {
      double best = std::numeric_limits<double>::infinity();
      int which = -1;
      for (int i = obj->begin; i < obj->end; ++i) {
        if (!(hw(i) > 0)) continue;
        double d2 = 0;
        for (int c = 0; c < 3; ++c) d2 += (hx(i, c) - a.point[c]) * (hx(i, c) - a.point[c]);
        if (d2 < best) best = d2, which = i;
      }
      if (which < 0) throw SceneError(a.loc, "point", "object '" + a.object + "' has no free particle");
      chosen.push_back(which);
    }
    const BodyLinkState& b = hl(link);
    for (int i : chosen) {
      if (owner[std::size_t(i)] >= 0) continue;  // the first attachment to take a particle keeps it
      owner[std::size_t(i)] = static_cast<int>(k);
      Vec3d d{double(hx(i, 0) - b.p[0]), double(hx(i, 1) - b.p[1]), double(hx(i, 2) - b.p[2])};
      Vec3d q{0, 0, 0};  // R^T d
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) q[r] += double(b.R[c][r]) * d[c];
      particles.push_back(i);
      link_of.push_back(link);
      local.push_back(q);
    }
  }
  attached_ = particles.size();
  skip_ = decltype(skip_)("splatsim::coupling::attached", n);
  att_particle_ = decltype(att_particle_)("splatsim::coupling::att_particle", attached_);
  att_link_ = decltype(att_link_)("splatsim::coupling::att_link", attached_);
  att_local_ = decltype(att_local_)("splatsim::coupling::att_local", attached_);
  auto hs = Kokkos::create_mirror_view(skip_);
  auto hp = Kokkos::create_mirror_view(att_particle_);
  auto hk = Kokkos::create_mirror_view(att_link_);
  auto hq = Kokkos::create_mirror_view(att_local_);
  for (int i = 0; i < n; ++i) hs(i) = owner[std::size_t(i)] >= 0 ? 1 : 0;
  for (std::size_t j = 0; j < attached_; ++j) {
    hp(j) = particles[j];
    hk(j) = link_of[j];
    for (int c = 0; c < 3; ++c) hq(j, c) = Real(local[j][c]);
  }
  Kokkos::deep_copy(skip_, hs);
  Kokkos::deep_copy(att_particle_, hp);
  Kokkos::deep_copy(att_link_, hk);
  Kokkos::deep_copy(att_local_, hq);
}

void PositionProjectionCoupler::broad_phase(const StepContext& ctx) {
  hit_.clear();
  hit_speed_.clear();
  closing_.assign(2 * bodies_.shapes.size(), 0.0);
  if (part_.x.extent(0) == 0) return;
  auto hl = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), bodies_.links);
  // The particles' reach over the World substep: their box at its start grown by max_speed dt
  // and their radius, plus a radius of slack for the speed gained within it.
  const Real reach = Real(double(part_.max_speed) * ctx.dt) + Real(2) * part_.max_radius;
  for (std::size_t k = 0; k < bodies_.shapes.size(); ++k) {
    const BodyShape& s = bodies_.shapes[k];
    const double speed = s.link >= 0 ? shape_speed(s, hl(s.link)) : 0.0;
    double gap = 0;  // largest separation of the two grown boxes along an axis
    for (int a = 0; a < 3; ++a) {
      const double grow = double(reach) + speed * ctx.dt;
      gap = std::max({gap, double(s.lo[a]) - double(part_.hi[a]) - grow, double(part_.lo[a]) - double(s.hi[a]) - grow});
    }
    closing_[2 * k] = gap;
    closing_[2 * k + 1] = double(part_.max_speed) + speed;
    if (!boxes_overlap(part_.lo, part_.hi, reach, s.lo, s.hi, Real(speed * ctx.dt))) {
      ++skipped_;
      continue;
    }
    hit_.push_back(k);
    hit_speed_.push_back(speed);
  }
}

void PositionProjectionCoupler::inner(const StepContext& ctx, double h, int s, int it) {
  if (s == 0 && it == 0) {
    broad_phase(ctx);
    pending_ = !hit_.empty() || attached_ > 0;
    if (pending_) before_ = linear_totals(bodies_);
  }
  inner_substeps_ = std::max(inner_substeps_, s + 1);
  if (!pending_) return;
  coupling::ProjectionParams<Real> p;
  p.stiffness = Real(settings_.stiffness);
  p.h = Real(h);
  p.elapsed = Real(double(s + 1) * h);
  p.linear_quantum = bodies_.linear_quantum;
  p.angular_quantum = bodies_.angular_quantum;
  const Kokkos::View<const BodyLinkState*, Device> links = bodies_.links;
  const int n = static_cast<int>(part_.x.extent(0));
  for (std::size_t j = 0; j < hit_.size(); ++j) {
    const BodyShape& shape = bodies_.shapes[hit_[j]];
    const Real body_reach = Real(hit_speed_[j] * ctx.dt);
    ++launches_;
    Real lo[3], hi[3];
    for (int a = 0; a < 3; ++a) {
      lo[a] = shape.lo[a] - body_reach - part_.max_radius;
      hi[a] = shape.hi[a] + body_reach + part_.max_radius;
    }
    const double mu =
        settings_.friction >= 0 ? settings_.friction : shape.friction >= 0 ? shape.friction : default_friction_;
    moved_step_ += coupling::project_particles(ctx.exec, n, part_.x, part_.x_prev, part_.mass, part_.inv_mass,
                                               part_.radius, skip_, shape.sdf, lo, hi, links, shape.link, Real(mu), p,
                                               bodies_.impulse);
  }
  if (attached_ > 0)
    coupling::attach_particles(ctx.exec, att_particle_, att_link_, att_local_, part_.x, part_.mass, links, Real(h), s,
                               bodies_.linear_quantum, bodies_.angular_quantum, bodies_.impulse);
}

void PositionProjectionCoupler::couple(const StepContext&) {
  // The work happened inside XPBD's substeps (inner); here the World substep's totals.
  ++substeps_;
  if (!pending_) return;
  pending_ = false;
  moved_ += moved_step_;
  if (moved_step_ > 0) ++substeps_in_contact_;
  moved_step_ = 0;
  const std::vector<long long> after = linear_totals(bodies_);
  impulse_magnitude_ += add_impulse(bodies_, before_, after, total_impulse_);
}

double PositionProjectionCoupler::stable_dt(double cfl) const {
  // A particle may close the gap to a body's box and then move at most cfl x its radius relative
  // to the body per XPBD substep, so it cannot pass through a body between two projections (the
  // gaps and closing speeds are those of the last substep's broad phase). XPBD bounds the
  // particles' own motion so; this adds the bodies'.
  double dt = std::numeric_limits<double>::infinity();
  if (!(min_radius_ > 0) || !std::isfinite(min_radius_)) return dt;
  const double allowed = cfl * min_radius_ * double(std::max(inner_substeps_, 1));
  for (std::size_t k = 0; 2 * k + 1 < closing_.size(); ++k) {
    const double v = closing_[2 * k + 1];
    if (v > 0 && std::isfinite(v)) dt = std::min(dt, (closing_[2 * k] + allowed) / v);
  }
  return dt;
}

void PositionProjectionCoupler::checkpoint(Checkpoint& c) {
  c.value("substeps", substeps_);
  c.value("substeps_in_contact", substeps_in_contact_);
  c.value("particle_updates", moved_);
  c.value("launches", launches_);
  c.value("skipped_launches", skipped_);
  c.value("total_impulse", total_impulse_);
  c.value("impulse_magnitude", impulse_magnitude_);
  c.value("inner_substeps", inner_substeps_);
  c.vector("closing", closing_);
}

nlohmann::json PositionProjectionCoupler::counters() const {
  return {{"substeps", substeps_},
          {"substeps_in_contact", substeps_in_contact_},
          {"particle_updates", moved_},
          {"launches", launches_},
          {"skipped_launches", skipped_},
          {"attached_particles", static_cast<long long>(attached_)},
          {"impulse_to_bodies_Ns", {total_impulse_[0], total_impulse_[1], total_impulse_[2]}},
          {"impulse_magnitude_sum_Ns", impulse_magnitude_}};
}

void register_position_projection_coupler(CouplerRegistry& registry) {
  CouplerInfo info;
  info.mechanism = "position_projection";
  info.first = "xpbd";
  info.second = "rigid";
  info.slot = CouplingSlot::AfterProject;
  info.order = 10;
  info.description =
      "rigid <-> XPBD: particles pushed out of body shapes and attached to links, reactions to the bodies (SPEC 6.2)";
  info.create = [](const Scene& scene, Solver& xpbd, Solver& rigid) -> std::unique_ptr<Coupler> {
    ParticleFace* particles = xpbd.particle_face();
    BodyFace* bodies = rigid.body_face();
    if (!particles || !bodies)
      throw InputError("position_projection coupler: the xpbd solver has no particle face or rigid no body face");
    return std::make_unique<PositionProjectionCoupler>(position_projection_settings(scene),
                                                       rigid_settings(scene).friction, *particles, *bodies);
  };
  info.scene_keys = register_position_projection_keys;
  registry.add(std::move(info));
}

}  // namespace splatsim
