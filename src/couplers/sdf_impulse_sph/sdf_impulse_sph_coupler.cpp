#include "couplers/sdf_impulse_sph/sdf_impulse_sph_coupler.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "couplers/body_impulses.hpp"
#include "couplers/registry.hpp"
#include "kernels/coupling/sdf_impulse_particles.hpp"
#include "kernels/diagnostics/bounding_box.hpp"
#include "solvers/rigid/rigid_keys.hpp"

namespace splatsim {

namespace {
// Particles with w = exp(-d / eps) below 1e-3 are left alone: d > eps ln(1000).
constexpr double kBandInSoftness = 6.907755278982137;

}  // namespace

SdfImpulseSphCoupler::SdfImpulseSphCoupler(const SdfImpulseSettings& s, double default_friction,
                                           ParticleFace& particles, BodyFace& bodies)
    : particles_(particles), bodies_(bodies), default_friction_(default_friction) {
  // Default softness: an eighth of the particle radius. At a resting particle's distance r from a
  // body w is 3e-4, so the impulses act on particles pressed closer and the pressure carries resting
  // loads: each substep the trial twist has a resting body falling by g dt onto its band, and what
  // the impulses take of its weight holds it too high (a floating box's draft: -17.6 % at r/2,
  // -13.0 % at r/4, -11.4 % at r/8).
  const double eps = s.softness > 0 ? s.softness : 0.125 * double(particles.max_radius);
  params_.softness = Real(eps);
  params_.band = Real(kBandInSoftness * eps);
  params_.restitution = Real(s.restitution);
  params_.friction = Real(s.friction);
  params_.sticky = s.sticky ? 1 : 0;
  params_.linear_quantum = bodies.linear_quantum;
  params_.angular_quantum = bodies.angular_quantum;
  ++bodies.readers;     // the rigid solver takes its trial step, so twists are where bodies head
  ++particles.readers;  // the particle solver refreshes its broad-phase box
  particles.moving_boundaries = &bodies;
}

void SdfImpulseSphCoupler::couple(const StepContext& ctx) {
  ++substeps_;
  const ParticleFace& P = particles_;
  const Real reach = P.max_speed * Real(ctx.dt) + P.max_radius;
  std::vector<const BodyShape*> near;
  for (const BodyShape& s : bodies_.shapes) {
    if (boxes_overlap(s.lo, s.hi, params_.band, P.lo, P.hi, reach)) near.push_back(&s);
    else ++launches_skipped_;
  }
  if (near.empty()) return;
  const std::vector<long long> before = linear_totals(bodies_);
  long long touched = 0;
  const Kokkos::View<const BodyLinkState*, Device> links = bodies_.links;
  // Shapes in the body face's fixed order: a particle in the bands of two shapes meets them in turn.
  for (const BodyShape* sp : near) {
    const BodyShape& s = *sp;
    Real lo[3], hi[3];
    for (int a = 0; a < 3; ++a) lo[a] = s.lo[a] - params_.band, hi[a] = s.hi[a] + params_.band;
    const double mu = params_.friction >= 0 ? double(params_.friction) : s.friction >= 0 ? s.friction : default_friction_;
    ++launches_;
    touched += coupling::sdf_impulse_particles(ctx.exec, P.x, P.v, P.mass, P.inv_mass, lo, hi, s.sdf, links, s.link,
                                               Real(mu), params_, bodies_.impulse);
  }
  touched_ += touched;
  if (touched == 0) return;
  ++substeps_in_contact_;
  const std::vector<long long> after = linear_totals(bodies_);
  impulse_magnitude_ += add_impulse(bodies_, before, after, total_impulse_);
}

double SdfImpulseSphCoupler::stable_dt(double cfl) const {
  // A body's surface crosses at most cfl particle spacings (2r) per substep: |v| + |w| R per shape.
  const double vmax = max_shape_speed(bodies_);
  if (!(vmax > 0) || !std::isfinite(vmax)) return std::numeric_limits<double>::infinity();
  return cfl * 2 * double(particles_.max_radius) / vmax;
}

nlohmann::json SdfImpulseSphCoupler::counters() const {
  return {{"substeps", substeps_},
          {"substeps_in_contact", substeps_in_contact_},
          {"particle_updates", touched_},
          {"impulse_to_bodies_Ns", {total_impulse_[0], total_impulse_[1], total_impulse_[2]}},
          {"impulse_magnitude_sum_Ns", impulse_magnitude_},
          {"softness_m", double(params_.softness)},
          {"launches", launches_},
          {"launches_skipped", launches_skipped_}};
}

void register_sdf_impulse_sph_coupler(CouplerRegistry& registry) {
  CouplerInfo info;
  info.mechanism = "sdf_impulse_sph";
  info.first = "sph";
  info.second = "rigid";
  info.slot = CouplingSlot::AfterProject;
  info.order = 10;
  info.description =
      "rigid <-> SPH: bodies as moving boundaries of the fluid's pressure (reaction to the bodies), SDF impulses at "
      "the particles (SPEC 6.1)";
  info.create = [](const Scene& scene, Solver& sph, Solver& rigid) -> std::unique_ptr<Coupler> {
    ParticleFace* particles = sph.particle_face();
    BodyFace* bodies = rigid.body_face();
    if (!particles || !bodies)
      throw InputError("sdf_impulse_sph coupler: the sph solver has no particle face or rigid no body face");
    return std::make_unique<SdfImpulseSphCoupler>(sdf_impulse_settings(scene), rigid_settings(scene).friction,
                                                  *particles, *bodies);
  };
  info.scene_keys = register_sdf_impulse_sph_keys;
  registry.add(std::move(info));
}

}  // namespace splatsim
