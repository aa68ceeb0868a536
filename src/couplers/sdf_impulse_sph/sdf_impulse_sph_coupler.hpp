#pragma once
// Rigid <-> SPH two-way coupling (SPEC section 6, item 1 at the particles; device code in
// kernels/coupling/sdf_impulse_particles.hpp and, for the pressure, kernels/sph/moving_boundary.hpp).
// At construction the coupler hands the body face to the SPH solver as its moving boundaries
// (ParticleFace::moving_boundaries): SPH's predict, after the rigid predict (registry order),
// adds every body shape to its particles' density and pressure like a static collider, moving
// with its link, and its project puts the reaction of that pressure into the bodies' accumulator
// (buoyancy, the push of the water). In CouplingSlot::AfterProject, after both pressure solves
// and before SPH's finish turns velocities into positions, this coupler applies the SDF impulse
// (restitution, Coulomb friction, or sticky) to every particle in a shape's band, the opposite
// momentum to the body. Settings are [coupling.sdf_impulse]'s, shared with the rigid <-> MPM coupler.
#include <nlohmann/json.hpp>

#include "couplers/coupler.hpp"
#include "couplers/sdf_impulse/sdf_impulse_coupler.hpp"  // SdfImpulseSettings, [coupling.sdf_impulse]
#include "kernels/coupling/sdf_impulse.hpp"
#include "scene/keys.hpp"
#include "solvers/faces.hpp"

namespace splatsim {

class SdfImpulseSphCoupler final : public Coupler {
 public:
  SdfImpulseSphCoupler(const SdfImpulseSettings& settings, double default_friction, ParticleFace& particles,
                       BodyFace& bodies);
  void couple(const StepContext& ctx) override;
  double stable_dt(double cfl) const override;
  nlohmann::json counters() const override;

  // Linear impulse the SDF impulses gave the bodies since the start, N s (the pressure's part is
  // in the SPH solver's counters, moving_boundary_pressure_impulse_*).
  const double* total_impulse() const { return total_impulse_; }
  long long particles_touched() const { return touched_; }
  long long launches() const { return launches_; }
  long long launches_skipped() const { return launches_skipped_; }

 private:
  ParticleFace& particles_;
  BodyFace& bodies_;
  coupling::SdfImpulseParams<Real> params_;
  double default_friction_;
  long long substeps_ = 0, touched_ = 0, substeps_in_contact_ = 0;
  long long launches_ = 0, launches_skipped_ = 0;  // shape kernels run / skipped by the broad phase
  double total_impulse_[3] = {0, 0, 0};
  double impulse_magnitude_ = 0;
};

void register_sdf_impulse_sph_keys(KeyRegistry& keys);

}  // namespace splatsim
