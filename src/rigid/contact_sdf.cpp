#include "rigid/contact_sdf.hpp"

#include <algorithm>
#include <cstdint>

#include "assets/sdf_cache.hpp"
#include "common/errors.hpp"
#include "geometry/sdf_factory.hpp"

namespace splatsim::rigid {

namespace {

TriMesh to_trimesh(const ShapeMesh& m) {
  TriMesh t;
  t.vertices.reserve(m.vertices.size());
  for (const V3& v : m.vertices) t.vertices.push_back({v[0], v[1], v[2]});
  for (std::size_t i = 0; i + 2 < m.triangles.size(); i += 3)
    t.faces.push_back({static_cast<std::uint32_t>(m.triangles[i]), static_cast<std::uint32_t>(m.triangles[i + 1]),
                       static_cast<std::uint32_t>(m.triangles[i + 2])});
  return t;
}

}  // namespace

SdfBakeOptions default_shape_bake_options() {
  SdfBakeOptions o;
  o.resolution = 64;
  o.gradient = false;  // the sampler differentiates the field itself
  return o;
}

void copy_grid_to_mesh(const geometry::SdfGrid<Device>& grid, ShapeMesh& mesh) {
  const auto h = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), grid.dist);
  const std::size_t n = static_cast<std::size_t>(grid.n[0]) * grid.n[1] * grid.n[2];
  mesh.sdf.assign(h.data(), h.data() + n);  // LayoutRight: k fastest
  for (int a = 0; a < 3; ++a) {
    mesh.sdf_n[a] = grid.n[a];
    mesh.sdf_origin[a] = grid.origin[a];
  }
  mesh.sdf_dx = grid.dx;
}

void bake_shape_meshes(ArticulationModel& m, const std::vector<CollisionShape>& shapes, const SdfBakeOptions& options) {
  std::vector<char> needed(m.meshes.size(), 0);
  for (const CollisionShape& c : shapes)
    if (c.type == ShapeType::Mesh && shape_collides(c) && c.mesh >= 0 && c.mesh < static_cast<int>(m.meshes.size()))
      needed[static_cast<std::size_t>(c.mesh)] = !m.meshes[static_cast<std::size_t>(c.mesh)].sdf.empty() ? 0 : 1;
  const int total = static_cast<int>(std::count(needed.begin(), needed.end(), 1));
  int k = 0;
  for (std::size_t i = 0; i < m.meshes.size(); ++i) {
    if (!needed[i]) continue;
    ShapeMesh& mesh = m.meshes[i];
    ++k;
    if (mesh.triangles.empty() || mesh.vertices.empty())
      throw InputError(mesh.file + ": collision mesh has no triangles (cannot bake its SDF)");
    SdfBakeOptions o = options;
    const TriMesh t = to_trimesh(mesh);
    if (o.band < 0 && o.dx <= 0) {
      const Aabb b = mesh_bounds(t);
      double ext = 0;
      for (int a = 0; a < 3; ++a) ext = std::max(ext, b.hi[a] - b.lo[a]);
      o.band = 8 * ext / o.resolution;
    }
    const SdfBake bake = bake_sdf_cached(t, o, nullptr, mesh.file + " (" + std::to_string(k) + "/" + std::to_string(total) + ")");
    copy_grid_to_mesh(bake.grid, mesh);
  }
}

void bake_shape_meshes(ArticulationModel& m, const SdfBakeOptions& options) {
  const std::vector<CollisionShape> shapes = m.shapes;
  bake_shape_meshes(m, shapes, options);
}

HostSdf mesh_sampler(const ShapeMesh& mesh) {
  if (mesh.sdf.empty()) throw InputError(mesh.file + ": collision mesh SDF is not baked (bake_shape_meshes)");
  using Unmanaged = Kokkos::View<float***, Kokkos::LayoutRight, HostDevice, Kokkos::MemoryTraits<Kokkos::Unmanaged>>;
  geometry::SdfGrid<HostDevice> g;
  g.dist = Unmanaged(const_cast<float*>(mesh.sdf.data()), mesh.sdf_n[0], mesh.sdf_n[1], mesh.sdf_n[2]);
  g.dx = mesh.sdf_dx;
  for (int a = 0; a < 3; ++a) {
    g.n[a] = mesh.sdf_n[a];
    g.origin[a] = mesh.sdf_origin[a];
  }
  return geometry::make_sdf_sampler<double, HostDevice>(g);
}

StaticSdf static_mesh_collider(const TriMesh& mesh, const geometry::SdfShape<double>& placement,
                               const SdfBakeOptions& options) {
  SdfBakeOptions o = options;
  if (o.band < 0 && o.dx <= 0) {
    const Aabb b = mesh_bounds(mesh);
    double ext = 0;
    for (int a = 0; a < 3; ++a) ext = std::max(ext, b.hi[a] - b.lo[a]);
    o.band = 8 * ext / o.resolution;
  }
  const SdfBake bake = bake_sdf_cached(mesh, o, nullptr, "a collider mesh");
  geometry::SdfGrid<HostDevice> g;
  g.dist = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), bake.grid.dist);
  g.dx = bake.grid.dx;
  for (int a = 0; a < 3; ++a) {
    g.n[a] = bake.grid.n[a];
    g.origin[a] = bake.grid.origin[a];
  }
  StaticSdf s;
  s.sdf = geometry::make_sdf_sampler<double, HostDevice>(g, placement);
  s.name = "static mesh";
  return s;
}

}  // namespace splatsim::rigid
