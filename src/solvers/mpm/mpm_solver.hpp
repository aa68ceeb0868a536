#pragma once
// MLS-MPM driver (SPEC 5.2): owns the particle and grid Views and calls the kernels of one
// substep in order. All MPM objects of a scene share one background grid.
#include <chrono>
#include <memory>
#include <vector>

#include "backends/exec_space.hpp"
#include "kernels/mpm/state.hpp"
#include "kernels/mpm/tracers.hpp"
#include "kernels/spatial/cell_list.hpp"
#include "scene/scene.hpp"
#include "solvers/mpm/mpm_colliders.hpp"
#include "solvers/mpm/mpm_setup.hpp"
#include "solvers/faces.hpp"
#include "solvers/solver.hpp"
#include "splat/driven_gaussians.hpp"

namespace splatsim {

struct MemoryEstimate;

// The device memory MpmSolver would allocate for these objects (SolverInfo::memory): the grid
// with its per-thread scatter copies, the particles (a Poisson-disk count from each object's
// volume), tracers and the re-sort arrays, as device_bytes() counts them. No sampling.
MemoryEstimate mpm_memory_estimate(const Scene& scene, const Assets& assets, const std::vector<int>& objects);

class MpmSolver final : public Solver {
 public:
  using Particles = mpm::Particles<Real, Device>;
  using Grid = mpm::GridNodes<Real, Device>;
  using GridScatter = ksv::ScatterView<Real* [4], Kokkos::LayoutRight, Device, ksv::ScatterSum>;
  static constexpr int kGridPad = 2;  // cells of grid beyond each wall, so every stencil stays on the grid
  static constexpr int kDefaultSortEvery = 50;  // substeps between re-sorts (bench_mpm_throughput, docs/performance.md)

  struct ObjectRange {
    std::string name;
    int begin = 0, end = 0;  // particle index range
    int material = 0;        // index in MpmMaterials (src/solvers/mpm/materials.hpp)
    std::vector<double> material_values;  // its scene keys, in the material's order
    bool stores_F = true;    // its particles keep F (else J, at Particles::J row p - j_begin)
    double wave_speed = 0;   // m/s
    double diffusivity = 0;  // viscosity / density, m^2/s (0: not viscous)
    Vec3d color{0.8, 0.8, 0.8};
    double opacity = 0.95;
    bool export_particles = true;    // particles become Gaussians in the output
    int tracer_begin = 0, tracer_end = 0;  // the splat Gaussians this object drives
  };

  // Allocates the particles of the prepared objects (see prepare_mpm_objects) and the grid.
  MpmSolver(const Scene& scene, const Assets& assets, std::vector<MpmObjectInit> objects);

  std::string name() const override { return "mpm"; }
  std::size_t particle_count() const override { return static_cast<std::size_t>(particles_.size()); }
  std::size_t device_bytes() const override;
  double stable_dt(double cfl) const override;
  void predict(const StepContext& ctx) override;  // P2G, grid velocity, gravity, walls, static colliders
  void finish(const StepContext& ctx) override;   // G2P, deformation update, clamp
  void check(const StepContext& ctx) const override;
  GridFace* grid_face() override { return &face_; }
  void checkpoint(Checkpoint& c) override;  // mpm_checkpoint.cpp
  void append_state(StateFrame& frame) const override;
  void append_gaussians(GaussianCloud& cloud) const override;
  EnergyBudget energy() const override;
  // Inverted (J <= 0) and collapsed (0 < J < 1e-3) particles per object: a warning the first time
  // each happens (object, particle, time), and counters for summary.json.
  std::vector<std::string> warnings() const override { return warnings_; }
  std::vector<std::pair<std::string, double>> counters() const override;

  const Particles& particles() const { return particles_; }
  Particles& particles() { return particles_; }
  const Grid& grid() const { return grid_; }
  const mpm::GridGeom<Real>& geometry() const { return geom_; }
  const std::vector<ObjectRange>& objects() const { return objects_; }
  const mpm::Tracers<Real, Device>& tracers() const { return tracers_; }
  mpm::Tracers<Real, Device>& tracers() { return tracers_; }
  const std::vector<std::uint32_t>& tracer_sources() const { return driven_.sources(); }

  // Periodic re-sort into cell order (mpm_resort.cpp): at the start of predict on every
  // sort_every-th substep (0: never), within each object's range so ranges stay contiguous.
  // Invisible in the outputs: state and Gaussians are exported in construction order.
  void set_sort_every(int substeps) { sort_every_ = substeps; }
  int sort_every() const { return sort_every_; }
  void resort_particles(const ExecSpace& exec);  // into cell order now
  // Reorders every per-particle array: the particle at index order(k) moves to k. Each
  // order(k) must lie in the object range of k (as resort_particles produces).
  void permute_particles(const ExecSpace& exec, const Kokkos::View<int*, Device>& order);
  // Host: export_order()[q] is the current index of the particle created q-th (the order of
  // the state and Gaussian exports); the identity until a permutation happened.
  std::vector<int> export_order() const;
  int original_index(int p) const;  // construction index of the particle now at p

  // Per-stage wall time (fenced; for bench programs only, it serialises the stages).
  struct StageTimes {
    double clear = 0, p2g = 0, grid = 0, g2p = 0;
  };
  void enable_stage_timing(bool on) { timing_ = on; }
  const StageTimes& stage_times() const { return times_; }

 private:
  Vec3<Real> gravity_;
  mpm::GridGeom<Real> geom_;
  Particles particles_;
  Grid grid_;
  GridScatter scatter_;
  GridFace face_;  // the grid as couplers see it
  std::vector<ObjectRange> objects_;
  std::vector<MpmCollider> colliders_;  // static SDF boundaries (none: no collider kernel runs)
  std::vector<std::uint8_t> ghost_;  // host, per particle: never exported (empty: no ghosts)
  std::vector<std::uint32_t> colour_source_;  // host, per particle: splat Gaussian giving its colour (empty: none)
  // Driven splat Gaussians (allocated only when an object selects from a splat).
  mpm::Tracers<Real, Device> tracers_;
  std::shared_ptr<const GaussianCloud> splat_;
  DrivenGaussians driven_;  // their rest shapes and the export
  void append_particle_gaussians(GaussianCloud& cloud) const;
  int sort_every_ = kDefaultSortEvery;
  Kokkos::View<int*, Device> original_;  // per particle: its construction index (empty: identity)
  Kokkos::View<int*, Device> sort_order_;  // scratch of resort_particles
  spatial::CellList<Device> cells_;       // scratch of resort_particles
  void maybe_resort(const StepContext& ctx);
  void gather_kinematic(const ExecSpace& exec, const Kokkos::View<int*, Device>& order);  // F and J rows
  std::size_t resort_device_bytes() const;  // cell list, order, original index, gather scratch
  // The next time step's motion bound (stable_dt): the last G2P's largest |v|^2 and largest
  // velocity change |dv|^2 over that substep of length last_dt_.
  Real max_v2_ = 0;
  Real max_dv2_ = 0;
  double last_dt_ = 0;
  // Per object: the most particles inverted / collapsed at the end of one substep, the least J
  // seen, and when each first happened (< 0: never).
  struct Degenerate {
    double inverted_max = 0, collapsed_max = 0, min_J = 1, first_inverted_t = -1, first_collapsed_t = -1;
  };
  std::vector<Degenerate> degenerate_;
  std::vector<int> first_bad_;  // per object: the last G2P's least flagged particle (-1: none)
  std::vector<std::string> warnings_;
  void note_degenerate(const StepContext& ctx, std::size_t object, int inverted, int collapsed, double min_J);
  bool timing_ = false;
  StageTimes times_;
  void lap(double& bucket, std::chrono::steady_clock::time_point& t) const;  // from the last G2P; >= non_finite_flag when a particle went bad
};

std::vector<std::string> mpm_effects(const Scene& scene, const std::vector<int>& objects);

}  // namespace splatsim
