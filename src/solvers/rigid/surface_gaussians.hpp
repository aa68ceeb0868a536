#pragma once
// Virtual rigid assets (robots, shape and mesh bodies) as Gaussians, so the 3DGS frames show
// them next to the captured scene: flat surfels (σ = 0.6 s along the surface, 0.1 s across it,
// s the spacing) at random, area-uniform points of each drawn shape, one per s² of surface, in
// the object's colour. Deterministic (seeded per shape). Drawn: per link, its visual-only shapes
// (rigid::shape_collides false: MJCF visual geoms, URDF <visual>) where it has any, else its
// collision shapes.
#include <memory>
#include <stdexcept>
#include <vector>

#include "io/gaussian_cloud.hpp"
#include "rigid/dynamics.hpp"
#include "scene/scene.hpp"

namespace splatsim {

struct SurfaceGaussians {
  std::shared_ptr<GaussianCloud> cloud;  // rest Gaussians, world frame at the start (sh degree 0)
  std::vector<int> link;                 // per Gaussian: the link it rides (-1: fixed in the world)
};

// The most surfels one shape gets (1.2 GB of exported Gaussians); more is bad input.
constexpr double kMaxSurfelsPerShape = 5e7;

// Thrown when a shape would get more surfels than the exporter takes (the caller names the object).
struct SurfelCountError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Appends to `out` the surfels of shapes [shape_begin, shape_end) of `m` at the link poses `st`.
void append_surface_gaussians(const rigid::ArticulationModel& m, const std::vector<rigid::LinkState>& st, int shape_begin,
                              int shape_end, double spacing, const Vec3d& color, double opacity, std::uint64_t seed,
                              SurfaceGaussians& out);

// How many surfels append_surface_gaussians makes for those shapes (the memory estimate's count;
// in double, uncapped).
double surfel_count(const rigid::ArticulationModel& m, int shape_begin, int shape_end, double spacing);

}  // namespace splatsim
