#pragma once
// SPH driver (SPEC 5.4): WCSPH or DFSPH on the device. Owns the particle Views, re-sorts the
// particles into cell order every substep (kernels/spatial/cell_list.hpp), builds neighbour
// lists, and calls the kernels of kernels/sph/ in the World's stages:
//   predict  sort, neighbours, boundary (walls + colliders + moving bodies), density (+ DFSPH factor);
//            DFSPH: divergence-free solve; non-pressure forces (WCSPH: with pressure) and kick
//   project  DFSPH: constant-density solve (warm-started); moving boundaries' pressure reaction
//   finish   XSPH, positions, collider sweep and wall clamp, the next CFL bound
// Nothing is copied to the host inside a substep (the solves read back one error sum per sweep).
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "backends/exec_space.hpp"
#include "kernels/sph/boundary.hpp"
#include "kernels/sph/smoothing_kernel.hpp"
#include "kernels/sph/state.hpp"
#include "kernels/spatial/cell_list.hpp"
#include "scene/scene.hpp"
#include "solvers/faces.hpp"
#include "solvers/mpm/mpm_colliders.hpp"
#include "solvers/solver.hpp"
#include "solvers/sph/sph_keys.hpp"
#include "solvers/sph/sph_setup.hpp"

namespace splatsim {

struct MemoryEstimate;

// The device memory SphSolver would allocate for these objects (SolverInfo::memory): the lattice
// particles from each object's volume with their neighbour lists, and the neighbour grid over the
// domain, as device_bytes() counts them. No sampling.
MemoryEstimate sph_memory_estimate(const Scene& scene, const Assets& assets, const std::vector<int>& objects);

class SphSolver final : public Solver {
 public:
  using Particles = sph::Particles<Real, Device>;
  // The neighbour walk's cells are h / kNeighbourReach wide and it visits (2 kNeighbourReach + 1)^3
  // of them: 2 (125 cells of h/2) takes 42 % fewer candidates than 1 (27 cells of h).
  static constexpr int kNeighbourReach = 2;
  static constexpr int kInitialNeighbours = 48;  // slots per particle; grown when a list overflows

  struct ObjectRange {
    std::string name;
    int begin = 0, end = 0;  // construction index range (the export order)
    SphMaterialSpec material;
    Vec3d color{0.8, 0.8, 0.8};
    double opacity = 0.95;
  };
  // Iterations of the DFSPH solves: of the last substep, and summed over the run.
  struct Counters {
    long long substeps = 0;
    long long divergence_iterations = 0, density_iterations = 0;
    int last_divergence_iterations = 0, last_density_iterations = 0;
    int max_density_iterations = 0;
    double last_density_error = 0;     // mean relative density error at the end of the last solve
    double last_divergence_error = 0;  // mean relative density change per substep, last solve
    long long unconverged = 0;         // solves that stopped at max_iterations
    // Moving boundaries (ParticleFace::moving_boundaries): shape kernels run and skipped by the
    // broad phase, and the linear impulse their pressure gave the bodies, N s.
    long long moving_launches = 0, moving_skipped = 0;
    double moving_impulse[3] = {0, 0, 0};
  };

  SphSolver(const Scene& scene, const Assets& assets, std::vector<SphObjectInit> objects);

  std::string name() const override { return "sph"; }
  std::size_t particle_count() const override { return static_cast<std::size_t>(p_.size()); }
  std::size_t device_bytes() const override;
  double stable_dt(double cfl) const override;
  void predict(const StepContext& ctx) override;
  void project(const StepContext& ctx) override;
  void finish(const StepContext& ctx) override;
  void check(const StepContext& ctx) const override;
  ParticleFace* particle_face() override { return &face_; }
  void checkpoint(Checkpoint& c) override;  // sph_checkpoint.cpp
  void append_state(StateFrame& frame) const override;
  void append_gaussians(GaussianCloud& cloud) const override;
  EnergyBudget energy() const override;
  std::vector<std::pair<std::string, double>> counters() const override;

  const Particles& particles() const { return p_; }
  Particles& particles() { return p_; }
  const std::vector<ObjectRange>& objects() const { return objects_; }
  const SphSettings& settings() const { return settings_; }
  const Counters& solve_counters() const { return counters_; }
  const sph::SmoothingKernel<Real>& kernel() const { return kernel_; }
  double particle_radius() const { return settings_.particle_radius; }
  // Host, in construction order (the export order): per particle its density (kg/m^3) and
  // pressure (Pa) of the last substep, and its current index.
  std::vector<double> densities() const;
  std::vector<double> pressures() const;
  std::vector<int> export_order() const;

 private:
  SphSettings settings_;
  bool dfsph_ = true;
  Real gravity_[3] = {0, 0, 0};
  Real lo_[3] = {0, 0, 0}, hi_[3] = {0, 0, 0};  // domain, m
  int wall_kind_ = 1;
  Real wall_friction_ = 0;
  Real margin_ = 0;  // hard boundary distance, m
  sph::SmoothingKernel<Real> kernel_;
  sph::BoundaryTable<Real, Device> table_;
  Real wall_k2_ = 1, wall_k3_ = 1;  // overlap of the walls' volume fractions (sph_wall_overlap)
  Particles p_;
  sph::ObjectParams<Real, Device> params_;
  Kokkos::View<Real*, Device> stiffness_;  // per object, m^2/s^2
  bool viscous_ = false, any_xsph_ = false;
  double max_wave_speed_ = 0, max_nu_ = 0;
  std::vector<ObjectRange> objects_;
  std::vector<MpmCollider> colliders_;
  spatial::CellGrid<Real> grid_;
  spatial::CellList<Device> cells_;
  Kokkos::View<Real* [3], Device> scratch3_;
  Kokkos::View<Real*, Device> scratch1_;
  Kokkos::View<int*, Device> scratchi_;
  ParticleFace face_;
  Real max_v2_ = 0;
  Real max_density_ratio_ = 1;
  Counters counters_;
  void sort_and_search(const ExecSpace& exec);
  // Moving boundaries (sph_moving_boundary.cpp): per body shape its equivalent-plane distance
  // map (kernels/sph/volume_map.hpp, built the first time the shape comes near), and whether it
  // is within reach of the particles this substep.
  std::vector<geometry::SdfSampler<Real, Device>> maps_;
  Kokkos::View<Real* [4], Device> map_samples_;  // support offsets and weights
  Kokkos::View<Real*, Device> map_fplane_;       // F_plane over [-h, h]
  Real map_spacing_ = 0;
  std::vector<char> moving_near_;
  void add_moving_boundaries(const ExecSpace& exec);
  void moving_boundary_reactions(const StepContext& ctx);
  void build_volume_map(const ExecSpace& exec, size_t shape);
  void push_out_of_moving_boundaries(const ExecSpace& exec, double dt);
  void divergence_solve(const StepContext& ctx);
  void density_solve(const StepContext& ctx);
  std::vector<double> host_pi_rho2() const;
};

std::vector<std::string> sph_effects(const Scene& scene, const std::vector<int>& objects);

}  // namespace splatsim
