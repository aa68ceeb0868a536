#include "solvers/mpm/mpm_setup.hpp"

#include <algorithm>
#include <cmath>

#include "common/errors.hpp"
#include "sampling/poisson_disk.hpp"

namespace splatsim {

namespace {
void sort_into_cells(std::vector<Vec3d>& pts, const Scene& scene) {
  const double dx = scene.mpm.cell_size;
  long n[3];
  for (int a = 0; a < 3; ++a) n[a] = static_cast<long>(std::ceil((scene.domain.max[a] - scene.domain.min[a]) / dx)) + 1;
  auto key = [&](const Vec3d& q) {
    long k = 0;
    for (int a = 0; a < 3; ++a) k = k * n[a] + static_cast<long>(std::floor((q[a] - scene.domain.min[a]) / dx));
    return k;
  };
  std::sort(pts.begin(), pts.end(), [&](const Vec3d& a, const Vec3d& b) { return key(a) < key(b); });
}

MpmObjectInit sample_shape(const Scene& scene, int id) {
  const ObjectSpec& o = scene.objects[static_cast<size_t>(id)];
  const Shape shape = o.shape;
  MpmObjectInit init;
  init.scene_index = id;
  init.particles = poisson_disk_sample(shape.bounds(), o.sample_spacing * scene.mpm.cell_size, o.seed,
                                       [&shape](const Vec3d& p) { return shape.contains(p); });
  if (init.particles.empty())
    throw InputError("object '" + o.name + "' is too small for mpm.cell_size = " +
                     std::to_string(scene.mpm.cell_size) + " m: no particle fits inside it");
  init.particle_volume = shape.volume() / static_cast<double>(init.particles.size());
  return init;
}
}  // namespace

std::vector<MpmObjectInit> prepare_mpm_objects(const Scene& scene, const Assets& assets, const std::vector<int>& ids) {
  (void)assets;
  std::vector<MpmObjectInit> out;
  for (int id : ids) {
    out.push_back(sample_shape(scene, id));
    sort_into_cells(out.back().particles, scene);
  }
  return out;
}

}  // namespace splatsim
