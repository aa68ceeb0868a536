// The MPM solver's memory estimate (SolverInfo::memory): what MpmSolver's constructor allocates,
// counted as device_bytes() counts it, from the scene alone, before any particle is sampled.
#include <algorithm>
#include <cmath>

#include "assets/mesh.hpp"
#include "backends/kokkos_compat.hpp"
#include "common/bytes.hpp"
#include "solvers/mpm/materials.hpp"
#include "solvers/mpm/mpm_keys.hpp"
#include "solvers/mpm/mpm_solver.hpp"
#include "solvers/registry.hpp"

namespace splatsim {

namespace {
// Poisson-disk particles per r^3 of volume at minimum distance r (the sampler's maximal packing,
// measured: tests/host/test_memory_estimate.cpp bounds the estimate against device_bytes()).
constexpr double kPoissonPerR3 = 0.8;

// The volume an object's particles fill: its shape's, its mesh's, or the box of its Gaussians.
double object_volume(const Scene& scene, const Assets& assets, int id) {
  const ObjectSpec& o = scene.objects[static_cast<std::size_t>(id)];
  if (o.from_splat) {
    const auto& idx = assets.object_gaussians[static_cast<std::size_t>(id)];
    if (idx.empty() || !assets.splat) return 0;
    double lo[3] = {1e300, 1e300, 1e300}, hi[3] = {-1e300, -1e300, -1e300};
    for (std::uint32_t g : idx)
      for (int a = 0; a < 3; ++a) {
        lo[a] = std::min(lo[a], double(assets.splat->xyz[3 * std::size_t(g) + a]));
        hi[a] = std::max(hi[a], double(assets.splat->xyz[3 * std::size_t(g) + a]));
      }
    double v = 1;
    for (int a = 0; a < 3; ++a)  // the fill reaches a cell beyond the Gaussians, within the domain
      v *= std::min(hi[a] - lo[a] + 2 * mpm_settings(scene).cell_size, scene.domain.max[a] - scene.domain.min[a]);
    return v;
  }
  if (o.shape.kind == ShapeKind::Mesh) {
    const auto& mesh = assets.object_meshes[static_cast<std::size_t>(id)];
    return mesh ? std::abs(mesh_volume(mesh->mesh)) : 0;
  }
  return o.shape.volume();
}
}  // namespace

MemoryEstimate mpm_memory_estimate(const Scene& scene, const Assets& assets, const std::vector<int>& objects) {
  const double dx = mpm_settings(scene).cell_size;
  const double R = sizeof(Real);
  double nodes = 1, cells = 1;
  for (int a = 0; a < 3; ++a) {
    const double n = std::ceil((scene.domain.max[a] - scene.domain.min[a]) / dx - 1e-9) + 2 * MpmSolver::kGridPad + 1;
    nodes *= n;
    cells *= n - 1;
  }
  const int threads = ExecSpace().concurrency();
  const int copies = threads > 1 && scatter_is_duplicated<MpmSolver::GridScatter>::value ? threads : 0;
  const double grid = nodes * 4 * R * (1 + copies);

  double particles = 0, with_F = 0, tracers = 0, largest = 0;
  int slots = 0;
  for (int id : objects) {
    const ObjectSpec& o = scene.objects[static_cast<std::size_t>(id)];
    const double r = o.sample_spacing * dx;
    const double n = std::ceil(kPoissonPerR3 * object_volume(scene, assets, id) / (r * r * r));
    particles += n;
    largest = std::max(largest, n);
    mpm::with_material_at(MpmMaterials{}, mpm_spec(o).material.index, [&](auto m) {
      using M = decltype(m);
      if (mpm::kStoresF<M>) with_F += n;
      slots = std::max(slots, int(M::state_slots));
      return 0;
    });
    if (o.from_splat) tracers += double(assets.object_gaussians[static_cast<std::size_t>(id)].size());
  }
  // x, v, C, mass, V0, plastic slots, object id; F (9) or J (1); the re-sort's index arrays and
  // gather scratch (mpm_resort.cpp) and its cell counts and starts.
  const double per_particle = (3 + 3 + 9 + 2 + slots) * R + sizeof(int);
  const double kinematic = with_F * 9 * R + (particles - with_F) * R;
  const double cell_index = (2 * cells + 1) * sizeof(int);  // the re-sort's counts and starts per cell
  const double resort = (2 * particles + 2 * largest) * sizeof(int) + particles * 9 * R;
  const int sh_rest = assets.splat ? assets.splat->rest_per_gaussian() : 45;
  const double tracer = tracers * (12 * R + (7 + sh_rest) * sizeof(float));
  const double part = particles * per_particle + kinematic + resort;
  MemoryEstimate e;
  e.bytes = static_cast<std::size_t>(std::min(grid + cell_index + part + tracer, 1.8e19));
  std::string dims;
  for (int a = 0; a < 3; ++a)
    dims += (a ? "x" : "") + format_count(std::ceil((scene.domain.max[a] - scene.domain.min[a]) / dx - 1e-9) +
                                          2 * MpmSolver::kGridPad + 1);
  e.detail = "grid " + dims + " nodes" + (copies ? " x " + std::to_string(1 + copies) + " (itself and " + std::to_string(copies) + " per-thread scatter copies)" : "") +
             " " + format_bytes(grid) + ", cell index " + format_bytes(cell_index) + ", ~" + format_count(particles) +
             " particles " + format_bytes(part);
  if (tracers > 0) e.detail += ", " + format_count(tracers) + " tracer Gaussians " + format_bytes(tracer);
  return e;
}

}  // namespace splatsim
