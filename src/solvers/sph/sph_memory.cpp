// The SPH solver's memory estimate (SolverInfo::memory): what SphSolver's constructor allocates,
// counted as device_bytes() counts it, from the scene alone, before the lattice is filled.
#include <algorithm>
#include <cmath>

#include "assets/mesh.hpp"
#include "common/bytes.hpp"
#include "solvers/registry.hpp"
#include "solvers/sph/sph_keys.hpp"
#include "solvers/sph/sph_solver.hpp"

namespace splatsim {

MemoryEstimate sph_memory_estimate(const Scene& scene, const Assets& assets, const std::vector<int>& objects) {
  const SphSettings& s = sph_settings(scene);
  const double r = s.particle_radius, R = sizeof(Real);
  double particles = 0;
  for (int id : objects) {  // a cubic lattice of spacing 2 r in the shape or mesh
    const ObjectSpec& o = scene.objects[static_cast<std::size_t>(id)];
    double v = 0;
    if (o.shape.kind == ShapeKind::Mesh) {
      const auto& mesh = assets.object_meshes[static_cast<std::size_t>(id)];
      v = mesh ? std::abs(mesh_volume(mesh->mesh)) : 0;
    } else if (!o.from_splat) {
      v = o.shape.volume();
    }
    particles += std::ceil(v / (8 * r * r * r));
  }
  double cells = 1;  // the neighbour grid over the domain, cells of h / kNeighbourReach
  for (int a = 0; a < 3; ++a)
    cells *= std::max(1.0, std::floor((scene.domain.max[a] - scene.domain.min[a]) / (s.support() / SphSolver::kNeighbourReach)));
  // Per particle: x v a gpsi, the scalars, the scratch arrays, inverse mass and radius (face), the
  // pair weights; ints: object, original, neighbour count, scratch, the neighbour list.
  const int nbr = SphSolver::kInitialNeighbours;
  const double per_particle = (25 + 4 + 2 + nbr) * R + (6 + nbr) * sizeof(int);
  const double part = particles * per_particle, grid = cells * 2 * sizeof(int);
  MemoryEstimate e;
  e.bytes = static_cast<std::size_t>(std::min(part + grid, 1.8e19));
  e.detail = "~" + format_count(particles) + " particles " + format_bytes(part) + ", neighbour grid " +
             format_count(cells) + " cells " + format_bytes(grid);
  return e;
}

}  // namespace splatsim
