#pragma once
// Signed distance fields for rigid contacts (SPEC §5.1): mesh collision shapes and static
// (world-fixed) colliders are answered by point queries on an SDF sampler
// (kernels/geometry/sdf_sampler.hpp) in host memory, whatever the build's device is.
//  - bake_shape_meshes: bakes each ShapeMesh's field (assets/sdf_bake.hpp, Embree) once and
//    keeps a host copy in the mesh (ShapeMesh::sdf); needs Kokkos initialised.
//  - mesh_sampler: a sampler over that host copy (no copy, the mesh must outlive it).
//  - StaticSdf: a world-fixed collider, analytic (src/geometry/sdf_factory.hpp: sdf_box,
//    sdf_sphere, ... with sdf_place) or a baked mesh (static_mesh_collider).
#include <string>

#include "assets/sdf_bake.hpp"
#include "kernels/geometry/sdf_sampler.hpp"
#include "rigid/model.hpp"

namespace splatsim::rigid {

using HostDevice = Kokkos::Device<Kokkos::DefaultHostExecutionSpace, Kokkos::HostSpace>;
using HostSdf = geometry::SdfSampler<double, HostDevice>;

// A static collider: its field in world coordinates (negative inside), as the sampler places it.
struct StaticSdf {
  HostSdf sdf;
  double friction = -1;  // < 0: ContactParams::friction
  unsigned contype = 1, conaffinity = 1;
  std::string name;      // for messages
};

// Default bake for collision meshes: 64 cells along the longest axis, a band of 8 cells so that
// sphere and capsule centres near the surface stay inside the grid.
SdfBakeOptions default_shape_bake_options();

// Bakes the SDF of every mesh that a colliding shape (shape_collides) of `shapes` uses and that
// has none yet; meshes only visual-only shapes use get none. InputError (naming the file) if such
// a mesh has no triangles. Bakes that miss the disk cache are reported (assets/sdf_cache.hpp).
void bake_shape_meshes(ArticulationModel& m, const std::vector<CollisionShape>& shapes,
                       const SdfBakeOptions& options = default_shape_bake_options());
// The same for the model's own shapes (m.shapes).
void bake_shape_meshes(ArticulationModel& m, const SdfBakeOptions& options = default_shape_bake_options());

// Sampler over a baked ShapeMesh (shape frame; set shape.R / shape.t to place it).
HostSdf mesh_sampler(const ShapeMesh& mesh);

// Host copy of a baked grid (mirrors it off the device when the build has one).
void copy_grid_to_mesh(const geometry::SdfGrid<Device>& grid, ShapeMesh& mesh);

// A static collider from a triangle mesh: baked in the mesh frame, placed in the world by
// `placement`'s R and t (x_world = R x_mesh + t). The field is a managed host View (copies share it).
StaticSdf static_mesh_collider(const TriMesh& mesh, const geometry::SdfShape<double>& placement = {},
                               const SdfBakeOptions& options = default_shape_bake_options());

}  // namespace splatsim::rigid
