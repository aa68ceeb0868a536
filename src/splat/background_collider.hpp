#pragma once
// The captured scene as a collider ([splat.collider]): the Gaussians no object takes, inside the
// region of interest, give an opacity occupancy (the fill's field and threshold, stages 1-4 of
// splat/fill.hpp, without the cavity rule: a background is open) and its signed distance field
// (geometry/occupancy_sdf.hpp) at the cell centres, moved out by the thickness. Every solver
// takes it as a static collider (MPM, SPH and XPBD through make_mpm_colliders, rigid bodies as a
// static SDF), like a [[collider]]. The cells the objects cut out of the capture occupy at the
// start are not solid: a piece cut from a table starts on it, not inside it.
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "io/gaussian_cloud.hpp"
#include "kernels/geometry/sdf.hpp"
#include "scene/scene.hpp"

namespace splatsim {

struct BackgroundSdf {
  std::vector<float> dist;          // m, nodes (i * n1 + j) * n2 + k, negative inside
  std::array<int, 3> n{{0, 0, 0}};  // nodes per axis
  std::array<double, 3> origin{{0, 0, 0}};  // m, node (0, 0, 0)
  double dx = 0;                    // m
  std::size_t gaussians = 0;        // background Gaussians in the region
  std::size_t solid_cells = 0;      // occupied cells
  std::array<double, 3> solid_lo{{0, 0, 0}}, solid_hi{{0, 0, 0}};  // m, box of the occupied cells
};

// `taken[g]` / `skipped[g]`: Gaussian g belongs to an object / is unusable. Throws SceneError
// (at splat.collider) when the region holds no background Gaussian or no cell is solid.
// `object_gaussians[i]`: what object i took; the cells its fill occupies are not solid.
BackgroundSdf background_sdf(const Scene& scene, const GaussianCloud& cloud, const std::vector<std::uint8_t>& taken,
                             const std::vector<std::uint8_t>& skipped,
                             const std::vector<std::vector<std::uint32_t>>& object_gaussians);

// The field as an SdfGrid in memory space Device (kernels/geometry/sdf.hpp), for a sampler.
template <class Device>
geometry::SdfGrid<Device> to_sdf_grid(const BackgroundSdf& b) {
  geometry::SdfGrid<Device> g;
  g.dist = decltype(g.dist)("splatsim::background_sdf", std::size_t(b.n[0]), std::size_t(b.n[1]), std::size_t(b.n[2]));
  auto h = Kokkos::create_mirror_view(g.dist);
  for (int i = 0; i < b.n[0]; ++i)
    for (int j = 0; j < b.n[1]; ++j)
      for (int k = 0; k < b.n[2]; ++k) h(i, j, k) = b.dist[(std::size_t(i) * b.n[1] + j) * b.n[2] + k];
  Kokkos::deep_copy(g.dist, h);
  for (int a = 0; a < 3; ++a) {
    g.origin[a] = b.origin[a];
    g.n[a] = b.n[a];
  }
  g.dx = b.dx;
  return g;
}

}  // namespace splatsim
