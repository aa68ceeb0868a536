#pragma once
// Rigid <-> XPBD two-way coupling by position projection (SPEC section 6, item 2; device code in
// kernels/coupling/position_projection.hpp), and attachments of XPBD particles to rigid links.
// Works inside every XPBD substep (a hook in ParticleFace::inner, after XPBD's constraint sweeps,
// before its walls and colliders and its velocity update): every body shape pushes the free particles within their
// radius out of it (with optional Coulomb friction), attached particles are set onto their link;
// each move's momentum goes to its link through the body face's fixed-point accumulator, applied
// in the rigid finish. Its slot, AfterProject, only closes the World substep's totals.
// Broad phase: a (shape, particle set) pair whose boxes, grown by the substep's reach, do not
// overlap launches nothing (counted as skipped). stable_dt lets a particle close the gap to a
// body's box and then move at most cfl x its radius relative to the body per XPBD substep (no
// tunnelling through a body between two projections).
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "couplers/coupler.hpp"
#include "kernels/coupling/position_projection.hpp"
#include "scene/keys.hpp"
#include "scene/scene.hpp"
#include "solvers/faces.hpp"

namespace splatsim {

// [[coupling.position_projection.attach]]: particles of an xpbd object bound to a rigid link.
struct ParticleAttachment {
  std::string object;        // xpbd object
  std::string body;          // rigid object
  std::string link;          // link of a robot (its name in the robot file); empty: the body's root link
  bool box = false;          // true: every free particle of the object in [min, max]
  Vec3d min{0, 0, 0}, max{0, 0, 0};  // m
  Vec3d point{0, 0, 0};      // m (box = false): the object's free particle nearest to it
  SourceLoc loc;
};

struct PositionProjectionSettings {
  double stiffness = 1;   // k in [0, 1] (unitless): fraction of the overlap r - d removed per World substep
  double friction = -1;   // Coulomb mu (unitless); < 0: each shape's own (rigid.friction); 0: none (SPEC 6.2)
  std::vector<ParticleAttachment> attach;
};

class PositionProjectionCoupler final : public Coupler {
 public:
  PositionProjectionCoupler(const PositionProjectionSettings& settings, double default_friction,
                            ParticleFace& particles, BodyFace& bodies);
  void couple(const StepContext& ctx) override;
  double stable_dt(double cfl) const override;
  nlohmann::json counters() const override;
  // Its counters and what the next substep's stable_dt reads (the last broad phase's gaps and
  // closing speeds, the XPBD substeps seen); attachments are rebuilt from the scene's start.
  void checkpoint(Checkpoint& c) override;

  const double* total_impulse() const { return total_impulse_; }  // N s given to the bodies (linear)
  long long particles_moved() const { return moved_; }
  long long launches() const { return launches_; }
  long long skipped() const { return skipped_; }
  int attached() const { return static_cast<int>(attached_); }

 private:
  ParticleFace& part_;
  BodyFace& bodies_;
  PositionProjectionSettings settings_;
  double default_friction_;
  Kokkos::View<int*, Device> skip_;  // 1 for attached particles (empty without attachments)
  Kokkos::View<int*, Device> att_particle_, att_link_;
  Kokkos::View<Real* [3], Device> att_local_;
  std::size_t attached_ = 0;
  double min_radius_ = 0;  // m, of the free particles
  std::vector<long long> before_;  // the accumulator's linear totals before this substep's impulses
  bool pending_ = false;           // this World substep has work (a shape in reach, or attachments)
  std::vector<std::size_t> hit_;   // shapes in reach this World substep
  std::vector<double> hit_speed_;  // their largest point speed, m/s
  long long moved_step_ = 0;
  int inner_substeps_ = 0;         // XPBD substeps per World substep (seen)
  void broad_phase(const StepContext& ctx);
  void inner(const StepContext& ctx, double h, int s, int it);  // XPBD substep s (length h), iteration it
  std::vector<double> closing_;  // per shape, last substep: box gap (m) and closing speed (m/s), for stable_dt
  long long substeps_ = 0, substeps_in_contact_ = 0, moved_ = 0, launches_ = 0, skipped_ = 0;
  double total_impulse_[3] = {0, 0, 0};
  double impulse_magnitude_ = 0;
  void resolve_attachments();
};

// [coupling.position_projection] (defaults when the scene has none); position_projection_keys.cpp.
PositionProjectionSettings position_projection_settings(const Scene& scene);
void register_position_projection_keys(KeyRegistry& keys);

}  // namespace splatsim
