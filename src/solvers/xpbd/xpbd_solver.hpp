#pragma once
// XPBD driver (SPEC 5.3): cloth particles, constraints of every type in XpbdConstraints (coloured
// once at setup), static colliders. One World substep of length dt runs `substeps` XPBD substeps
// of h = dt / substeps in `project`, each: predict, lambda = 0, `iterations` sweeps over every
// constraint set (Gauss-Seidel colour by colour, or Jacobi), collisions, velocity update.
#include <memory>
#include <tuple>
#include <vector>

#include "backends/exec_space.hpp"
#include "kernels/spatial/cell_list.hpp"
#include "kernels/xpbd/pbf.hpp"
#include "kernels/xpbd/state.hpp"
#include "scene/scene.hpp"
#include "solvers/mpm/mpm_colliders.hpp"
#include "solvers/faces.hpp"
#include "solvers/solver.hpp"
#include "solvers/xpbd/constraints.hpp"
#include "solvers/xpbd/xpbd_keys.hpp"
#include "solvers/xpbd/xpbd_model.hpp"

namespace splatsim {

template <class List>
struct XpbdSetsOf;
template <class... Cs>
struct XpbdSetsOf<XpbdConstraintList<Cs...>> {
  using type = std::tuple<xpbd::ConstraintSet<Cs, Real, Device>...>;
};

struct MemoryEstimate;

// The device memory XpbdSolver would allocate for these objects (SolverInfo::memory): particles
// from each object's resolution (a cloth mesh: its vertices) with the constraints each kind has
// per particle, as device_bytes() counts them. The model is not built.
MemoryEstimate xpbd_memory_estimate(const Scene& scene, const Assets& assets, const std::vector<int>& objects);

class XpbdSolver final : public Solver {
 public:
  using Particles = xpbd::Particles<Real, Device>;
  using Sets = XpbdSetsOf<XpbdConstraints>::type;
  // Slots per fluid particle in the PBF neighbour list (26 within h on the initial lattice, ~34
  // once it disorders); grown when a list overflows.
  static constexpr int kPbfInitialNeighbours = 48;

  // `model` is coloured here (colour_constraints) unless it already is.
  XpbdSolver(const Scene& scene, const Assets& assets, XpbdModel model);
  // For systems built in code (tests, bench): settings, gravity, the domain box and its walls given directly.
  XpbdSolver(const XpbdSettings& settings, const Vec3d& gravity, const Domain& domain, XpbdModel model,
             std::vector<MpmCollider> colliders = {});

  std::string name() const override { return "xpbd"; }
  std::size_t particle_count() const override { return static_cast<std::size_t>(particles_.size()); }
  std::size_t device_bytes() const override;
  double stable_dt(double cfl) const override;
  void predict(const StepContext& ctx) override;  // the particle face's broad-phase box
  void project(const StepContext& ctx) override;  // all XPBD substeps of the World substep
  void check(const StepContext& ctx) const override;
  void append_state(StateFrame& frame) const override;
  void append_gaussians(GaussianCloud& cloud) const override;
  EnergyBudget energy() const override;
  ParticleFace* particle_face() override { return &face_; }
  void checkpoint(Checkpoint& c) override;  // xpbd_checkpoint.cpp

  const Particles& particles() const { return particles_; }
  const XpbdModel& model() const { return model_; }  // as set up (host; positions of the start)
  const XpbdSettings& settings() const { return settings_; }
  std::vector<Vec3d> positions() const;  // host copy of the current positions
  std::vector<Vec3d> velocities() const;
  int colours(const std::string& type) const;  // colours of a constraint set
  // Per particle, the force the constraints exert on it over the last substep, sum grad C lambda / h^2
  // (N; host, from the multipliers of the last substep and the current positions). On a kinematic
  // (pinned) particle it is the load the object puts on its support.
  std::vector<Vec3d> constraint_forces() const;
  // Fluid particles: their mass density (kg/m^3) at the last PBF projection (0 for others).
  std::vector<double> fluid_density() const;

 private:
  void setup(XpbdModel model);
  void sweep(const ExecSpace& exec, Real inv_h2, bool first);  // one iteration over every constraint set
  XpbdSettings settings_;
  Vec3<Real> gravity_;
  Vec3<Real> lo_, hi_;
  int wall_response_ = 1;
  Real wall_friction_ = 0;
  XpbdModel model_;  // host description (connectivity, objects, colour ranges)
  Particles particles_;
  Sets sets_;
  std::vector<MpmCollider> colliders_;
  Kokkos::View<Real* [3], Device> jacobi_dx_;      // Jacobi only
  Kokkos::View<Real*, Device> jacobi_inv_count_;  // Jacobi only: 1 / constraints per particle
  Kokkos::View<int* [3], Device> triangles_;
  // Self-collision (allocated only when an object asks for it): per particle its flag, rest
  // position, a snapshot of the positions, and the cell list over their bounding box.
  Kokkos::View<int*, Device> self_flag_;
  Kokkos::View<Real* [3], Device> rest_, snapshot_;
  spatial::CellList<Device> cells_;
  Real max_self_distance_ = 0;  // m, the largest (r_i + r_j) / 2
  void self_collision(const ExecSpace& exec);
  spatial::CellGrid<Real> bbox_grid(const ExecSpace& exec, Real min_cell) const;  // over the particles' bounding box
  // Position-based fluids (allocated only with a fluid object): flags, lambda, number density,
  // a velocity snapshot, the kernel parameters.
  Kokkos::View<int*, Device> fluid_flag_;
  Kokkos::View<Real*, Device> pbf_lambda_, pbf_rho_;
  Kokkos::View<Real* [3], Device> vsnapshot_;
  xpbd::PbfParams<Real> pbf_;
  spatial::CellList<Device> pbf_cells_;  // binning of the particles, per substep
  spatial::CellGrid<Real> pbf_grid_{};
  Kokkos::View<int**, Device> pbf_nbr_;      // per fluid particle its neighbours within h, per substep
  Kokkos::View<int*, Device> pbf_nbr_count_;
  void pbf_neighbours(const ExecSpace& exec);
  void pbf_step(const ExecSpace& exec);
  void pbf_viscosity(const ExecSpace& exec);
  ParticleFace face_;  // x, v, w and radius are the particles' own Views; mass = 1 / w (0 when pinned)
  Real max_v2_ = 0;
  Real min_radius_ = 0;
  double last_h_ = 0;  // s, the last XPBD substep
};

std::vector<std::string> xpbd_effects(const Scene& scene, const std::vector<int>& objects);
// The model of the scene's xpbd objects (throws SceneError for bad placements).
XpbdModel build_xpbd_model(const Scene& scene, const Assets& assets, const std::vector<int>& objects);

}  // namespace splatsim
