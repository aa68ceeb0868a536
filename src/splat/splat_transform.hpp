#pragma once
// The [splat] transform: a captured scene in its own units and axes (e.g. extents of +-1000,
// y up) placed in the simulation's frame (metres, z up) on load, x_sim = s R x_capture + t, and
// the exported Gaussians written back in the capture's frame so they overlay the original scene.
// Positions, covariances (sigma scaled by s, orientation turned by R) and view-dependent colour
// (SH bands turned by R) change consistently; opacity, f_dc and extra properties are untouched.
#include <array>

#include "io/gaussian_cloud.hpp"
#include "scene/scene.hpp"

namespace splatsim {

struct SplatTransform {
  double scale = 1;                                        // capture units -> m
  std::array<double, 9> R{{1, 0, 0, 0, 1, 0, 0, 0, 1}};  // row-major rotation
  std::array<double, 3> t{{0, 0, 0}};                      // m
  bool identity() const;
};

// The transform of a scene's [splat] table (scale, rotation in degrees, translation).
SplatTransform splat_transform_of(const SplatSpec& splat);

// Applies x -> s R x + t to every Gaussian of `cloud` in place.
void to_simulation_frame(GaussianCloud& cloud, const SplatTransform& tf);
// The inverse: x -> R^T (x - t) / s.
void to_capture_frame(GaussianCloud& cloud, const SplatTransform& tf);

}  // namespace splatsim
