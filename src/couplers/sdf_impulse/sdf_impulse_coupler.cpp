#include "couplers/sdf_impulse/sdf_impulse_coupler.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "couplers/body_impulses.hpp"
#include "couplers/registry.hpp"
#include "kernels/diagnostics/bounding_box.hpp"
#include "solvers/rigid/rigid_keys.hpp"

namespace splatsim {

namespace {
// Nodes with w = exp(-d / eps) below 1e-3 are left alone: d > eps ln(1000).
constexpr double kBandInSoftness = 6.907755278982137;

}  // namespace

SdfImpulseCoupler::SdfImpulseCoupler(const SdfImpulseSettings& s, double default_friction, GridFace& grid,
                                     BodyFace& bodies)
    : grid_(grid), bodies_(bodies), default_friction_(default_friction) {
  const double eps = s.softness > 0 ? s.softness : 0.25 * double(grid.geom.dx);
  params_.softness = Real(eps);
  params_.band = Real(kBandInSoftness * eps);
  params_.restitution = Real(s.restitution);
  params_.friction = Real(s.friction);
  params_.sticky = s.sticky ? 1 : 0;
  params_.linear_quantum = bodies.linear_quantum;
  params_.angular_quantum = bodies.angular_quantum;
  ++bodies.readers;
  ++grid.readers;
}

void SdfImpulseCoupler::couple(const StepContext& ctx) {
  ++substeps_;
  const mpm::GridGeom<Real>& g = grid_.geom;
  // Broad phase: nodes with mass lie within the particles' box grown by 2 dx; a shape reaches
  // band + one cell (its surface crosses at most cfl cells per substep, stable_dt) beyond its box.
  std::vector<const BodyShape*> near;
  for (const BodyShape& s : bodies_.shapes) {
    if (boxes_overlap(s.lo, s.hi, params_.band + g.dx, grid_.lo, grid_.hi, Real(2) * g.dx)) near.push_back(&s);
    else ++launches_skipped_;
  }
  if (near.empty()) return;
  before_ = linear_totals(bodies_);
  long long touched = 0;
  const Kokkos::View<const BodyLinkState*, Device> links = bodies_.links;
  // Shapes in the body face's fixed order: a node in the bands of two shapes meets them in turn.
  for (const BodyShape* sp : near) {
    const BodyShape& s = *sp;
    coupling::NodeBox box;
    bool empty = false;
    for (int a = 0; a < 3; ++a) {
      const double lo = (double(s.lo[a]) - double(params_.band) - double(g.origin[a])) / double(g.dx);
      const double hi = (double(s.hi[a]) + double(params_.band) - double(g.origin[a])) / double(g.dx);
      box.lo[a] = int(std::max(0.0, std::ceil(lo)));
      box.hi[a] = int(std::min(double(g.n[a] - 1), std::floor(hi)));
      empty = empty || !(box.lo[a] <= box.hi[a]);
    }
    if (empty) {
      ++launches_skipped_;
      continue;
    }
    const double mu = params_.friction >= 0 ? double(params_.friction) : s.friction >= 0 ? s.friction : default_friction_;
    ++launches_;
    touched += coupling::sdf_impulse_nodes(ctx.exec, grid_.nodes, g, box, s.sdf, links, s.link, Real(mu), params_,
                                           bodies_.impulse);
  }
  nodes_touched_ += touched;
  if (touched == 0) return;
  ++substeps_in_contact_;
  const std::vector<long long> after = linear_totals(bodies_);
  impulse_magnitude_ += add_impulse(bodies_, before_, after, total_impulse_);
}

double SdfImpulseCoupler::stable_dt(double cfl) const {
  // A body's surface crosses at most cfl cells per substep: |v| + |w| R over every shape's box.
  const double vmax = max_shape_speed(bodies_);
  if (!(vmax > 0) || !std::isfinite(vmax)) return std::numeric_limits<double>::infinity();
  return cfl * double(grid_.geom.dx) / vmax;
}

void SdfImpulseCoupler::checkpoint(Checkpoint& c) {
  c.value("substeps", substeps_);
  c.value("nodes_touched", nodes_touched_);
  c.value("substeps_in_contact", substeps_in_contact_);
  c.value("launches", launches_);
  c.value("launches_skipped", launches_skipped_);
  c.value("total_impulse", total_impulse_);
  c.value("impulse_magnitude", impulse_magnitude_);
}

nlohmann::json SdfImpulseCoupler::counters() const {
  return {{"substeps", substeps_},
          {"substeps_in_contact", substeps_in_contact_},
          {"node_updates", nodes_touched_},
          {"impulse_to_bodies_Ns", {total_impulse_[0], total_impulse_[1], total_impulse_[2]}},
          {"impulse_magnitude_sum_Ns", impulse_magnitude_},
          {"softness_m", double(params_.softness)},
          {"launches", launches_},
          {"launches_skipped", launches_skipped_}};
}

void register_sdf_impulse_coupler(CouplerRegistry& registry) {
  CouplerInfo info;
  info.mechanism = "sdf_impulse";
  info.first = "mpm";
  info.second = "rigid";
  info.slot = CouplingSlot::AfterPredict;
  info.order = 10;
  info.description = "rigid <-> MPM: SDF impulses at grid nodes, reactions to the bodies (SPEC 6.1)";
  info.create = [](const Scene& scene, Solver& mpm, Solver& rigid) -> std::unique_ptr<Coupler> {
    GridFace* grid = mpm.grid_face();
    BodyFace* bodies = rigid.body_face();
    if (!grid || !bodies) throw InputError("sdf_impulse coupler: the mpm solver has no grid face or rigid no body face");
    return std::make_unique<SdfImpulseCoupler>(sdf_impulse_settings(scene), rigid_settings(scene).friction, *grid, *bodies);
  };
  info.scene_keys = register_sdf_impulse_keys;
  registry.add(std::move(info));
}

}  // namespace splatsim
