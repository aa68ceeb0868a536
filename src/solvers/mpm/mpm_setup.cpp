#include "solvers/mpm/mpm_setup.hpp"

#include <algorithm>
#include <cmath>

#include "common/errors.hpp"
#include "backends/exec_space.hpp"
#include "kernels/sampling/poisson_disk.hpp"
#include "splat/fill.hpp"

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

// Poisson-disk points inside a primitive shape, on the device (deterministic for the seed).
template <class Region>
std::vector<Vec3d> sample_region(const Aabb& box, double r, std::uint64_t seed, const Region& region) {
  const auto pts = sampling::poisson_disk_sample<double>(ExecSpace(), vec3(box.lo[0], box.lo[1], box.lo[2]),
                                                         vec3(box.hi[0], box.hi[1], box.hi[2]), r, seed, region);
  const auto h = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), pts);
  std::vector<Vec3d> out(h.extent(0));
  for (size_t i = 0; i < out.size(); ++i) out[i] = {h(i, 0), h(i, 1), h(i, 2)};
  return out;
}

MpmObjectInit sample_shape(const Scene& scene, int id) {
  const ObjectSpec& o = scene.objects[static_cast<size_t>(id)];
  const Shape& s = o.shape;
  const Aabb box = s.bounds();
  const double r = o.sample_spacing * scene.mpm.cell_size;
  MpmObjectInit init;
  init.scene_index = id;
  switch (s.kind) {
    case ShapeKind::Box:
      init.particles = sample_region(box, r, o.seed,
                                     sampling::BoxRegion<double>{{box.lo[0], box.lo[1], box.lo[2]}, {box.hi[0], box.hi[1], box.hi[2]}});
      break;
    case ShapeKind::Sphere:
      init.particles = sample_region(box, r, o.seed, sampling::SphereRegion<double>{{s.center[0], s.center[1], s.center[2]}, s.radius});
      break;
    case ShapeKind::Cylinder:
      init.particles = sample_region(
          box, r, o.seed, sampling::CylinderRegion<double>{{s.center[0], s.center[1], s.center[2]}, s.radius, s.height, s.axis});
      break;
  }
  if (init.particles.empty())
    throw InputError("object '" + o.name + "' is too small for mpm.cell_size = " +
                     std::to_string(scene.mpm.cell_size) + " m: no particle fits inside it");
  init.particle_volume = s.volume() / static_cast<double>(init.particles.size());
  return init;
}

// SPEC 2: the volume the object's Gaussians enclose, filled with Poisson-disk particles (and
// ghosts); its Gaussians become tracers driven by the simulation.
MpmObjectInit fill_splat_object(const Scene& scene, const Assets& assets, int id) {
  const ObjectSpec& o = scene.objects[static_cast<size_t>(id)];
  const double dx = scene.mpm.cell_size;
  FillOptions opt;
  opt.cell_size = dx;
  opt.threshold = o.fill.threshold;
  opt.spacing_cells = o.sample_spacing;
  opt.seed = o.seed;
  opt.ghost_spacing = o.fill.ghost_spacing * dx;
  const FillResult r = fill_gaussians(*assets.splat, assets.object_gaussians[static_cast<size_t>(id)], opt);
  if (r.positions.empty())
    throw SceneError(o.select_loc, "object[" + std::to_string(id) + "].fill.threshold",
                     "the opacity field of the selected Gaussians never exceeds the threshold " +
                         std::to_string(o.fill.threshold) + ": no particle fits; lower the threshold or mpm.cell_size");
  MpmObjectInit init;
  init.scene_index = id;
  init.particles = r.positions;  // already in cell order: real particles, then ghosts
  for (Vec3d& p : init.particles)  // the fill grid may reach past the domain by a cell: keep them on the grid
    for (int a = 0; a < 3; ++a) p[a] = std::min(std::max(p[a], scene.domain.min[a]), scene.domain.max[a]);
  if (r.ghost_count > 0) init.ghost = r.is_ghost;
  init.particle_volume = r.particle_volume;
  init.export_particles = o.fill.interior_gaussians;
  init.gaussians = assets.object_gaussians[static_cast<size_t>(id)];
  return init;
}
}  // namespace

std::vector<MpmObjectInit> prepare_mpm_objects(const Scene& scene, const Assets& assets, const std::vector<int>& ids) {
  std::vector<MpmObjectInit> out;
  for (int id : ids) {
    if (scene.objects[static_cast<size_t>(id)].from_splat) {
      out.push_back(fill_splat_object(scene, assets, id));
    } else {
      out.push_back(sample_shape(scene, id));
      sort_into_cells(out.back().particles, scene);
    }
  }
  return out;
}

}  // namespace splatsim
