#include "solvers/mpm/mpm_colliders.hpp"

#include "assets/sdf_cache.hpp"
#include "kernels/mpm/state.hpp"
#include "splat/selection.hpp"

namespace splatsim {

template <class T>
geometry::SdfShape<T> placed_analytic_sdf(const Shape& s) {
  using namespace geometry;
  SdfShape<T> shape;
  switch (s.kind) {
    case ShapeKind::Box: shape = sdf_box<T>(T(0.5 * s.size[0]), T(0.5 * s.size[1]), T(0.5 * s.size[2])); break;
    case ShapeKind::Sphere: shape = sdf_sphere<T>(T(s.radius)); break;
    case ShapeKind::Cylinder: shape = sdf_cylinder<T>(T(s.radius), T(0.5 * s.height)); break;
    default: shape = sdf_capsule<T>(T(s.radius), T(0.5 * s.height)); break;
  }
  const std::array<double, 9> R = euler_xyz_deg_to_matrix(s.rotation_deg);
  T Rm[3][3], t[3];
  for (int i = 0; i < 3; ++i) {
    t[i] = T(s.center[i]);
    for (int j = 0; j < 3; ++j) Rm[i][j] = T(R[size_t(i * 3 + j)]);
  }
  return sdf_place(shape, Rm, t);
}
template geometry::SdfShape<float> placed_analytic_sdf<float>(const Shape&);
template geometry::SdfShape<double> placed_analytic_sdf<double>(const Shape&);

geometry::SdfSampler<Real, Device> make_shape_sdf(const Shape& s, const LoadedMesh* mesh, int resolution, double dx) {
  using namespace geometry;
  if (s.kind == ShapeKind::Mesh) {
    SdfBakeOptions opt;
    opt.resolution = resolution;
    if (dx > 0) opt.dx = dx;
    opt.gradient = false;
    const SdfBake bake = bake_sdf_cached(mesh->mesh, opt, nullptr, s.file);  // placed mesh: body frame = world
    return make_sdf_sampler<Real, Device>(bake.grid);
  }
  if (s.kind == ShapeKind::Plane)
    return make_sdf_sampler<Real, Device>(sdf_plane<Real>(Real(s.normal[0]), Real(s.normal[1]), Real(s.normal[2]),
                                                          Real(s.center[0]), Real(s.center[1]), Real(s.center[2])));
  return make_sdf_sampler<Real, Device>(placed_analytic_sdf<Real>(s));
}

std::vector<MpmCollider> make_mpm_colliders(const Scene& scene, const Assets& assets) {
  std::vector<MpmCollider> out;
  for (std::size_t i = 0; i < scene.colliders.size(); ++i) {
    const ColliderSpec& c = scene.colliders[i];
    MpmCollider m;
    m.name = c.name;
    m.sdf = make_shape_sdf(c.shape, assets.collider_meshes[i].get(), c.resolution, 0);
    m.wall = c.boundary == WallKind::Sticky ? mpm::kWallSticky : (c.boundary == WallKind::Slip ? mpm::kWallSlip : mpm::kWallFriction);
    m.friction = Real(c.friction);
    out.push_back(m);
  }
  if (assets.background) {  // [splat.collider]: the captured background
    const BackgroundColliderSpec& c = scene.splat.collider;
    MpmCollider m;
    m.name = "splat background";
    m.sdf = geometry::make_sdf_sampler<Real, Device>(to_sdf_grid<Device>(*assets.background));
    m.wall = c.boundary == WallKind::Sticky ? mpm::kWallSticky : (c.boundary == WallKind::Slip ? mpm::kWallSlip : mpm::kWallFriction);
    m.friction = Real(c.friction);
    out.push_back(m);
  }
  return out;
}

}  // namespace splatsim
