#pragma once
// Articulated rigid-body driver (SPEC 5.1): every robot and rigid shape body of a scene in one
// reduced-coordinate model (a forest rooted at the world), stepped by the contact stepper
// (rigid/contacts.hpp): forward dynamics with the PD controllers, then PGS on contacts and
// joint limits. Host code: one scene's handful of articulations is latency-bound; the batched
// Kokkos path for many independent copies is rigid/batch.hpp.
//
// Coupling: predict refreshes the body face (solvers/faces.hpp: every link's pose and twist and
// every collision shape's SDF, on the device); couplers add impulses to the face's fixed-point
// accumulator (or host code adds wrenches with apply_force); finish applies them over the
// substep in the step and clears them.
#include <memory>
#include <string>
#include <vector>

#include "rigid/contacts.hpp"
#include "solvers/rigid/rigid_setup.hpp"
#include "solvers/faces.hpp"
#include "solvers/solver.hpp"
#include "splat/driven_gaussians.hpp"

namespace splatsim {

struct MemoryEstimate;

// The device memory RigidSolver would allocate for these objects (SolverInfo::memory): the Gaussians
// riding the bodies (surfels at gaussian_spacing over a shape's or a robot's drawn area, or a splat
// body's Gaussians), as device_bytes() counts them; robot files are read for it.
MemoryEstimate rigid_memory_estimate(const Scene& scene, const Assets& assets, const std::vector<int>& objects);

class RigidSolver final : public Solver {
 public:
  RigidSolver(const Scene& scene, const Assets& assets, RigidSetup setup);

  std::string name() const override { return "rigid"; }
  std::size_t particle_count() const override { return 0; }
  // The model and state are host memory; the Gaussians that bodies carry are on the device.
  std::size_t device_bytes() const override;
  double stable_dt(double cfl) const override;
  void predict(const StepContext& ctx) override;  // PD targets for the end of the step, body face
  void finish(const StepContext& ctx) override;   // the step, with the couplers' wrenches
  void check(const StepContext& ctx) const override;
  BodyFace* body_face() override { return &face_; }
  void checkpoint(Checkpoint& c) override;  // rigid_checkpoint.cpp
  std::vector<std::string> asset_files() const override { return robot_files_; }
  void append_state(StateFrame& frame) const override;
  void append_gaussians(GaussianCloud& cloud) const override;  // bodies made of splat Gaussians
  EnergyBudget energy() const override;
  std::vector<std::string> warnings() const override { return warnings_; }

  // ---- coupling interface
  const rigid::ArticulationModel& model() const { return model_; }
  // Combined-model link index of `link` (its name in the robot file; "freejoint" for a shape
  // body) of scene object `object`, or -1.
  int link_index(const std::string& object, const std::string& link) const;
  // World pose of a link's frame and the world velocity of a point fixed to it.
  void link_pose(int link, rigid::V3& position, rigid::M3& rotation) const;
  rigid::V3 point_velocity(int link, const rigid::V3& point) const;
  // Adds a world-frame force f (N) acting at the world point p, and a pure torque (N m), to
  // link `link` for the next step.
  void apply_force(int link, const rigid::V3& f, const rigid::V3& p, const rigid::V3& torque = rigid::V3{{0, 0, 0}});

  const std::vector<double>& qpos() const { return qpos_; }
  const std::vector<double>& qvel() const { return qvel_; }
  const std::vector<RigidObjectInit>& objects() const { return objects_; }
  const rigid::ContactStepper& stepper() const { return *stepper_; }

 private:
  rigid::ArticulationModel model_;
  std::vector<RigidObjectInit> objects_;
  std::vector<std::string> object_names_;
  std::vector<std::string> robot_files_;  // the URDF/MJCF files of its robots
  std::vector<std::string> warnings_;
  std::unique_ptr<rigid::ContactStepper> stepper_;
  std::vector<double> qpos_, qvel_;
  std::vector<double> fext_;  // 6 per link, link frame at its origin, [torque; force]
  std::vector<rigid::LinkState> st_;  // link poses at qpos_
  // Gaussians riding links (a splat body's own, the surfels of virtual assets): per Gaussian its
  // link (-1: fixed in the world) and its offset in the link frame; R0_ the links' start rotations.
  struct Riders {
    DrivenGaussians gaussians;
    std::vector<int> link;
    std::vector<rigid::V3> offset;
    DrivenGaussians::Positions x;
    DrivenGaussians::Deformations F;
  };
  std::vector<Riders> riders_;
  std::vector<rigid::M3> R0_;
  void add_riders(std::shared_ptr<const GaussianCloud> cloud, std::vector<std::uint32_t> sources, std::vector<int> links);
  double dt_cap_ = 0;
  double max_speed_ = 1e3, max_angular_speed_ = 1e4;  // the guard's bounds, m/s and rad/s
  bool failed_ = false;
  // The guard's memory: joint positions at the last check (the start, before the first step),
  // so that check() can bound each substep's change.
  mutable std::vector<double> q_checked_;
  // NumericalError if the state is not finite or beyond the speed bounds (and, with `jumps`, if a
  // coordinate moved further since the last check than the bounds allow in dt).
  void guard(const char* when, double t, double dt, bool jumps) const;
  void update_poses();
  // The body face (rigid_body_face.cpp): built once, refreshed every predict, drained every finish.
  BodyFace face_;
  std::vector<int> face_shape_;  // per face shape: its index in the stepper model's shapes
  void build_body_face();
  void refresh_body_face(const std::vector<double>& qvel);  // twists from these joint velocities
  std::vector<double> trial_q_, trial_v_;  // the trial step's state (only with a coupler reading the face)
  void apply_face_impulses(double dt);
};

std::vector<std::string> rigid_effects(const Scene& scene, const std::vector<int>& objects);

}  // namespace splatsim
