#pragma once
// Static SDF colliders of the MPM grid: analytic shapes or baked meshes, placed in the world.
#include <vector>

#include "assets/assets.hpp"
#include "backends/exec_space.hpp"
#include "geometry/sdf_factory.hpp"
#include "scene/scene.hpp"

namespace splatsim {

struct MpmCollider {
  std::string name;
  geometry::SdfSampler<Real, Device> sdf;
  int wall = 1;       // mpm::WallType
  Real friction = 0;
};

std::vector<MpmCollider> make_mpm_colliders(const Scene& scene, const Assets& assets);

// The analytic SDF of a placed box, sphere, cylinder or capsule (scene units; not plane or mesh).
template <class T>
geometry::SdfShape<T> placed_analytic_sdf(const Shape& shape);

// SDF sampler of a placed shape (analytic, or a mesh baked at `resolution` cells along its longest side).
geometry::SdfSampler<Real, Device> make_shape_sdf(const Shape& shape, const LoadedMesh* mesh, int resolution, double dx);

}  // namespace splatsim
