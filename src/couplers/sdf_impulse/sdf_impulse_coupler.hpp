#pragma once
// Rigid <-> MPM two-way coupling by SDF impulses at grid nodes (SPEC section 6, item 1; device
// code in kernels/coupling/sdf_impulse.hpp). Runs in CouplingSlot::AfterPredict: the MPM grid
// holds (mass, velocity) after its forces and walls; every body shape's SDF acts on the nodes
// of its band, and the reactions go into the rigid solver's body face, applied in its finish.
#include <nlohmann/json.hpp>

#include "couplers/coupler.hpp"
#include "kernels/coupling/sdf_impulse.hpp"
#include "scene/keys.hpp"
#include "scene/scene.hpp"
#include "solvers/faces.hpp"

namespace splatsim {

struct SdfImpulseSettings {
  double softness = -1;     // eps, m; < 0: 0.25 x the MPM cell size
  double restitution = 0;   // normal restitution e in [0, 1]
  double friction = -1;     // Coulomb mu; < 0: each shape's own (else rigid.friction)
  bool sticky = false;      // no slip and no separation inside the band
};

class SdfImpulseCoupler final : public Coupler {
 public:
  SdfImpulseCoupler(const SdfImpulseSettings& settings, double default_friction, GridFace& grid, BodyFace& bodies);
  void couple(const StepContext& ctx) override;
  double stable_dt(double cfl) const override;
  nlohmann::json counters() const override;
  void checkpoint(Checkpoint& c) override;  // its counters (it keeps no other state between substeps)

  // Linear impulse given to the bodies since the start (sum of -dP over nodes), N s.
  const double* total_impulse() const { return total_impulse_; }
  long long nodes_touched() const { return nodes_touched_; }
  long long launches() const { return launches_; }
  long long launches_skipped() const { return launches_skipped_; }

 private:
  GridFace& grid_;
  BodyFace& bodies_;
  coupling::SdfImpulseParams<Real> params_;
  double default_friction_;
  long long substeps_ = 0, nodes_touched_ = 0, substeps_in_contact_ = 0;
  long long launches_ = 0, launches_skipped_ = 0;  // shape kernels run / skipped by the broad phase
  double total_impulse_[3] = {0, 0, 0};  // N s, given to the bodies
  double impulse_magnitude_ = 0;        // sum over substeps of |impulse|, N s
  std::vector<long long> before_;        // accumulator snapshot
};

// Settings from the scene (defaults until the scene has a [coupling.sdf_impulse] table).
// [coupling.sdf_impulse] (defaults when the scene has none); sdf_impulse_keys.cpp.
SdfImpulseSettings sdf_impulse_settings(const Scene& scene);
void register_sdf_impulse_keys(KeyRegistry& keys);

}  // namespace splatsim
