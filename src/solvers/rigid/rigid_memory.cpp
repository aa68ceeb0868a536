// The rigid solver's memory estimate (SolverInfo::memory): the Gaussians riding its bodies (splat
// Gaussians, shape and robot surfels), the only device arrays it sizes by the scene
// (device_bytes()); the articulations live on the host.
#include <algorithm>
#include <cmath>

#include "assets/mesh.hpp"
#include "common/bytes.hpp"
#include "solvers/registry.hpp"
#include "solvers/rigid/rigid_keys.hpp"
#include "solvers/rigid/rigid_setup.hpp"
#include "solvers/rigid/rigid_solver.hpp"
#include "solvers/rigid/surface_gaussians.hpp"

namespace splatsim {

namespace {
double shape_area(const ObjectSpec& o, const Assets& assets, int id) {
  constexpr double kPi = 3.14159265358979323846;
  const Shape& s = o.shape;
  switch (s.kind) {
    case ShapeKind::Box: return 2 * (s.size[0] * s.size[1] + s.size[1] * s.size[2] + s.size[2] * s.size[0]);
    case ShapeKind::Sphere: return 4 * kPi * s.radius * s.radius;
    case ShapeKind::Cylinder: return 2 * kPi * s.radius * (s.radius + s.height);
    case ShapeKind::Mesh: {
      const auto& mesh = assets.object_meshes[static_cast<std::size_t>(id)];
      return mesh ? mesh_area(mesh->mesh) : 0;
    }
    default: return 0;
  }
}
}  // namespace

MemoryEstimate rigid_memory_estimate(const Scene& scene, const Assets& assets, const std::vector<int>& objects) {
  double splat_riders = 0, surfels = 0;
  for (int id : objects) {
    const ObjectSpec& o = scene.objects[static_cast<std::size_t>(id)];
    const RigidObjectSpec& r = rigid_spec(o);
    if (o.from_splat) {
      splat_riders += double(assets.object_gaussians[static_cast<std::size_t>(id)].size());
    } else if (!r.robot.empty()) {
      if (r.gaussian_spacing > 0) {  // the robot file is read twice (here and by the solver): small next to a run
        std::vector<std::string> ignored;  // the solver prints them
        const rigid::ArticulationModel m = load_robot_model(o, "object[" + std::to_string(id) + "]", ignored);
        surfels += surfel_count(m, 0, int(m.shapes.size()), r.gaussian_spacing);
      }
    } else if (r.gaussian_spacing > 0)  // beyond the cap per shape, creating the solver names the key (bad input)
      surfels += std::min(kMaxSurfelsPerShape, std::ceil(shape_area(o, assets, id) / (r.gaussian_spacing * r.gaussian_spacing)));
  }
  // Per rider: position and deformation (12 reals), rest scale and rotation (7 floats); a splat's
  // Gaussians keep their SH too (surfels have none).
  const double riders = splat_riders + surfels;
  const int sh_rest = assets.splat ? assets.splat->rest_per_gaussian() : 0;
  const double bytes = riders * (12 * double(sizeof(Real)) + 7 * sizeof(float)) + splat_riders * sh_rest * sizeof(float);
  MemoryEstimate e;
  e.bytes = static_cast<std::size_t>(std::min(bytes, 1.8e19));
  e.detail = "~" + format_count(riders) + " Gaussians riding the bodies " + format_bytes(bytes);
  return e;
}

}  // namespace splatsim
