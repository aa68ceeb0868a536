#include "assets/assets.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "io/ply_gaussians.hpp"
#include "splat/selection.hpp"

namespace splatsim {

std::size_t Assets::static_count() const {
  std::size_t n = 0;
  for (std::size_t g = 0; g < moving.size(); ++g) n += (moving[g] || skipped[g]) ? 0 : 1;
  return n;
}

namespace {
// Trained files hold NaNs, zero quaternions and runaway scales now and then: skip, repair or clamp
// them (counted) so that one bad Gaussian cannot poison the opacity field or the export.
SplatHealth sanitize(GaussianCloud& c, std::vector<std::uint8_t>& skipped, double max_sigma) {
  SplatHealth h;
  skipped.assign(c.count, 0);
  const float lo = static_cast<float>(std::log(1e-9)), hi = static_cast<float>(std::log(max_sigma));
  for (std::size_t g = 0; g < c.count; ++g) {
    bool finite = std::isfinite(c.opacity[g]);
    for (int a = 0; a < 3; ++a)
      finite = finite && std::isfinite(c.xyz[g * 3 + a]) && std::isfinite(c.scale[g * 3 + a]) && std::isfinite(c.f_dc[g * 3 + a]);
    for (int a = 0; a < 4; ++a) finite = finite && std::isfinite(c.rot[g * 4 + a]);
    if (!finite) {
      skipped[g] = 1;
      ++h.non_finite;
      continue;
    }
    float* q = &c.rot[g * 4];
    if (q[0] == 0 && q[1] == 0 && q[2] == 0 && q[3] == 0) {
      q[0] = 1;
      ++h.zero_rotation;
    }
    bool clamped = false;
    for (int a = 0; a < 3; ++a) {
      float& s = c.scale[g * 3 + a];
      if (s > hi || s < lo) {
        s = std::min(std::max(s, lo), hi);
        clamped = true;
      }
    }
    h.absurd_scale += clamped;
  }
  return h;
}
}  // namespace

std::shared_ptr<const LoadedMesh> load_placed_mesh(const Shape& shape, const SourceLoc& loc, const std::string& key) {
  const std::array<double, 9> R = euler_xyz_deg_to_matrix(shape.rotation_deg);
  MeshTransform tr;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) tr.matrix[size_t(i * 4 + j)] = R[size_t(i * 3 + j)] * shape.scale;
  auto m = std::make_shared<LoadedMesh>();
  try {
    *m = load_mesh(shape.file, tr);
  } catch (const InputError& e) {
    throw SceneError(loc, key + ".file", e.what());
  }
  const Aabb b = mesh_bounds(m->mesh);
  for (auto& v : m->mesh.vertices)
    for (int a = 0; a < 3; ++a) v[a] += shape.center[a] - 0.5 * (b.lo[a] + b.hi[a]);
  return m;
}

namespace {
void load_meshes(const Scene& scene, Assets& a) {
  a.object_meshes.resize(scene.objects.size());
  for (std::size_t i = 0; i < scene.objects.size(); ++i) {
    const ObjectSpec& o = scene.objects[i];
    if (o.from_splat || o.shape.kind != ShapeKind::Mesh) continue;
    const std::string key = "object[" + std::to_string(i) + "]";
    a.object_meshes[i] = load_placed_mesh(o.shape, o.loc, key);
    if (const std::string w = mesh_warning(a.object_meshes[i]->report, o.shape.file); !w.empty()) a.warnings.push_back(w);
    const Aabb b = mesh_bounds(a.object_meshes[i]->mesh);
    if (o.solver != "rigid" && !Aabb{scene.domain.min, scene.domain.max}.contains(b))  // rigid bodies need no grid
      throw SceneError(o.loc, key + ".center", "the placed mesh is not inside the domain");
  }
  a.collider_meshes.resize(scene.colliders.size());
  for (std::size_t i = 0; i < scene.colliders.size(); ++i)
    if (scene.colliders[i].shape.kind == ShapeKind::Mesh) {
      a.collider_meshes[i] = load_placed_mesh(scene.colliders[i].shape, scene.colliders[i].loc, "collider[" + std::to_string(i) + "]");
      if (const std::string w = mesh_warning(a.collider_meshes[i]->report, scene.colliders[i].shape.file); !w.empty())
        a.warnings.push_back(w);
    }
}
}  // namespace

Assets load_assets(const Scene& scene) {
  Assets a;
  a.object_gaussians.resize(scene.objects.size());
  load_meshes(scene, a);
  if (scene.splat.file.empty()) return a;
  auto as_read = std::make_shared<GaussianCloud>();
  try {
    *as_read = read_gaussian_ply(scene.splat.file, &a.warnings);
  } catch (const InputError& e) {
    throw SceneError(scene.splat.loc, "splat.file", e.what());
  }
  a.splat_transform = splat_transform_of(scene.splat);
  auto cloud_rw = std::make_shared<GaussianCloud>(*as_read);
  to_simulation_frame(*cloud_rw, a.splat_transform);
  double diag = 0;
  for (int ax = 0; ax < 3; ++ax) diag += std::pow(scene.domain.max[ax] - scene.domain.min[ax], 2);
  a.health = sanitize(*cloud_rw, a.skipped, std::sqrt(diag));
  // Keep the values as read for the background's output only when the cloud was changed.
  if (a.splat_transform.identity() && a.health.zero_rotation == 0 && a.health.absurd_scale == 0) {
    a.splat_as_read = cloud_rw;
    as_read.reset();
  } else {
    a.splat_as_read = std::move(as_read);
  }
  auto warn = [&](std::size_t n, const std::string& what) {
    if (n) a.warnings.push_back(scene.splat.file + ": " + std::to_string(n) + " Gaussian(s) " + what);
  };
  warn(a.health.non_finite, "with NaN/Inf values skipped");
  warn(a.health.zero_rotation, "with a zero quaternion given the identity rotation");
  warn(a.health.absurd_scale, "with absurd scales clamped to [1e-9 m, the domain diagonal]");
  a.splat = cloud_rw;
  const GaussianCloud& cloud = *a.splat;
  a.moving.assign(cloud.count, 0);
  for (std::size_t i = 0; i < scene.objects.size(); ++i) {
    const ObjectSpec& o = scene.objects[i];
    if (!o.from_splat) continue;
    const std::string key = "object[" + std::to_string(i) + "].select";
    // A Gaussian inside several selections belongs to the first object that selects it.
    std::vector<std::uint32_t> mine;
    for (std::uint32_t g : select_gaussians(cloud, o.select))
      if (!a.moving[g] && !a.skipped[g]) {
        a.moving[g] = 1;
        mine.push_back(g);
      }
    if (mine.empty())
      throw SceneError(o.select_loc, key, "selects no Gaussians of " + scene.splat.file +
                                              " (that earlier objects did not take already)");
    for (std::uint32_t g : mine)
      for (int ax = 0; ax < 3 && o.solver != "rigid"; ++ax) {  // rigid bodies need no grid
        const double x = cloud.xyz[std::size_t(g) * 3 + ax];
        if (x < scene.domain.min[ax] || x > scene.domain.max[ax]) {
          std::ostringstream os;
          os << "selected Gaussian " << g << " lies outside the domain (" << "xyz"[ax] << " = " << x
             << ", domain " << scene.domain.min[ax] << " .. " << scene.domain.max[ax] << ")";
          throw SceneError(o.select_loc, key, os.str());
        }
      }
    a.object_gaussians[i] = std::move(mine);
  }
  if (scene.splat.collider.enabled)
    a.background = std::make_shared<const BackgroundSdf>(background_sdf(scene, cloud, a.moving, a.skipped, a.object_gaussians));
  return a;
}

}  // namespace splatsim
