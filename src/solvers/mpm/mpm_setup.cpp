#include "solvers/mpm/mpm_setup.hpp"

#include <algorithm>
#include <cmath>
#include <map>

#include "common/errors.hpp"
#include "backends/exec_space.hpp"
#include "sampling/poisson_disk.hpp"
#include "solvers/mpm/mpm_colliders.hpp"
#include "solvers/mpm/mpm_keys.hpp"
#include "splat/fill.hpp"

namespace splatsim {

namespace {
void sort_into_cells(std::vector<Vec3d>& pts, const Scene& scene) {
  const double dx = mpm_settings(scene).cell_size;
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
  const double r = o.sample_spacing * mpm_settings(scene).cell_size;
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
    default:
      break;
  }
  if (init.particles.empty())
    throw InputError("object '" + o.name + "' is too small for mpm.cell_size = " +
                     std::to_string(mpm_settings(scene).cell_size) + " m: no particle fits inside it");
  init.particle_volume = s.volume() / static_cast<double>(init.particles.size());
  return init;
}

// For each point, the index (into `cloud`) of the nearest of the `candidates`' centres,
// found on a hash grid of cell h by growing shells until no closer centre can exist.
std::vector<std::uint32_t> nearest_gaussians(const GaussianCloud& cloud, const std::vector<std::uint32_t>& candidates,
                                             const std::vector<Vec3d>& points, double h) {
  std::map<std::array<long, 3>, std::vector<std::uint32_t>> cells;
  auto key = [&](double x, double y, double z) {
    return std::array<long, 3>{long(std::floor(x / h)), long(std::floor(y / h)), long(std::floor(z / h))};
  };
  for (std::uint32_t g : candidates) cells[key(cloud.xyz[g * 3], cloud.xyz[g * 3 + 1], cloud.xyz[g * 3 + 2])].push_back(g);
  std::vector<std::uint32_t> out(points.size(), candidates.front());
  for (size_t p = 0; p < points.size(); ++p) {
    const std::array<long, 3> c = key(points[p][0], points[p][1], points[p][2]);
    double best = 1e300;
    for (long ring = 0; ring < 64; ++ring) {
      for (long i = -ring; i <= ring; ++i)
        for (long j = -ring; j <= ring; ++j)
          for (long k = -ring; k <= ring; ++k) {
            if (std::max({std::labs(i), std::labs(j), std::labs(k)}) != ring) continue;  // the shell only
            auto it = cells.find({c[0] + i, c[1] + j, c[2] + k});
            if (it == cells.end()) continue;
            for (std::uint32_t g : it->second) {
              double d2 = 0;
              for (int a = 0; a < 3; ++a) d2 += std::pow(double(cloud.xyz[g * 3 + a]) - points[p][a], 2);
              if (d2 < best) best = d2, out[p] = g;
            }
          }
      if (best <= std::pow(double(ring) * h, 2)) break;  // nothing in a further shell can be closer
    }
  }
  return out;
}

// Inside a signed distance field (a mesh object's baked SDF), for the Poisson-disk sampler.
struct SdfInside {
  geometry::SdfSampler<Real, Device> sdf;
  KOKKOS_INLINE_FUNCTION bool operator()(double x, double y, double z) const {
    const Real p[3] = {Real(x), Real(y), Real(z)};
    return sdf.distance(p) < Real(0);
  }
};

// A mesh made of material: particles where its SDF is negative; V_total from the MPM cells
// whose centres are inside (as for splats), so the volume follows the sampled region.
MpmObjectInit sample_mesh(const Scene& scene, const Assets& assets, int id) {
  const ObjectSpec& o = scene.objects[static_cast<size_t>(id)];
  const LoadedMesh& mesh = *assets.object_meshes[static_cast<size_t>(id)];
  const double dx = mpm_settings(scene).cell_size;
  const SdfInside inside{make_shape_sdf(o.shape, &mesh, 0, 0.5 * dx)};
  const Aabb box = mesh_bounds(mesh.mesh);
  MpmObjectInit init;
  init.scene_index = id;
  init.particles = sample_region(box, o.sample_spacing * dx, o.seed, inside);
  if (init.particles.empty())
    throw InputError("object '" + o.name + "': no particle fits inside the mesh " + o.shape.file);
  long n[3];
  for (int a = 0; a < 3; ++a) n[a] = std::max(1L, static_cast<long>(std::ceil((box.hi[a] - box.lo[a]) / dx)));
  long cells = 0;
  const double lo0 = box.lo[0], lo1 = box.lo[1], lo2 = box.lo[2];
  const long n1 = n[1], n2 = n[2];
  Kokkos::parallel_reduce(
      "splatsim::mpm::mesh_inside_cells", Kokkos::RangePolicy<ExecSpace>(0, n[0] * n[1] * n[2]),
      KOKKOS_LAMBDA(const long c, long& sum) {
        const long i = c / (n1 * n2), j = (c / n2) % n1, k = c % n2;
        sum += inside(lo0 + (double(i) + 0.5) * dx, lo1 + (double(j) + 0.5) * dx, lo2 + (double(k) + 0.5) * dx) ? 1 : 0;
      },
      cells);
  init.particle_volume = double(cells) * dx * dx * dx / static_cast<double>(init.particles.size());
  return init;
}

// SPEC 2: the volume the object's Gaussians enclose, filled with Poisson-disk particles (and
// ghosts); its Gaussians become tracers driven by the simulation.
MpmObjectInit fill_splat_object(const Scene& scene, const Assets& assets, int id) {
  const ObjectSpec& o = scene.objects[static_cast<size_t>(id)];
  const double dx = mpm_settings(scene).cell_size;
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
  if (init.export_particles)  // interior Gaussians take the colour of the nearest original one
    init.colour_source = nearest_gaussians(*assets.splat, init.gaussians, init.particles, dx);
  return init;
}
}  // namespace

std::vector<MpmObjectInit> prepare_mpm_objects(const Scene& scene, const Assets& assets, const std::vector<int>& ids) {
  std::vector<MpmObjectInit> out;
  for (int id : ids) {
    if (scene.objects[static_cast<size_t>(id)].from_splat) {
      out.push_back(fill_splat_object(scene, assets, id));
    } else if (scene.objects[static_cast<size_t>(id)].shape.kind == ShapeKind::Mesh) {
      out.push_back(sample_mesh(scene, assets, id));
      sort_into_cells(out.back().particles, scene);
    } else {
      out.push_back(sample_shape(scene, id));
      sort_into_cells(out.back().particles, scene);
    }
  }
  return out;
}

}  // namespace splatsim
