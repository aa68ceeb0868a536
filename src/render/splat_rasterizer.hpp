#pragma once
// The 3D Gaussian Splatting rasterizer (Kerbl et al. 2023) as Kokkos kernels on the build's
// execution space: per Gaussian projection, SH colour and culling (kernels/render/
// project_gaussian.hpp); (tile, depth, index) keys for every tile a Gaussian touches, sorted on
// the device (Kokkos::sort; unique keys, so the order is a pure function of the input);
// per 16x16 tile front-to-back blending with early termination (kernels/render/blend_tile_row.hpp).
#include <cstdint>
#include <vector>

#include <Kokkos_Core.hpp>

#include "backends/exec_space.hpp"
#include "kernels/render/camera.hpp"

namespace splatsim {

struct GaussianCloud;

struct RenderedImage {
  int width = 0, height = 0;
  std::vector<float> rgb;            // row-major, 3 per pixel, linear [0, inf) (not clamped)
  std::vector<float> transmittance;  // per pixel: 1 = background only
};

struct RenderStats {
  std::size_t gaussians = 0, visible = 0;  // uploaded; projected onto at least one tile
  std::size_t pairs = 0;                   // (tile, Gaussian) pairs sorted
  double project_s = 0, sort_s = 0, blend_s = 0;  // wall time of the phases (fenced)
};

class SplatRasterizer {
 public:
  // The Gaussians of `clouds` (one frame: e.g. the static background and the moving ones), in
  // the INRIA conventions (logit opacity, log scale, w x y z quaternion, SH degree 0-3 each).
  void upload(const std::vector<const GaussianCloud*>& clouds);
  // background: colour of uncovered pixels, added as T * background.
  RenderedImage render(const render::PinholeCamera& cam, const float background[3] = nullptr);
  const RenderStats& stats() const { return stats_; }

 private:
  std::size_t n_ = 0;
  int degree_ = 0;
  Kokkos::View<float* [3], Device> xyz_, scale_;      // m, sigma (m)
  Kokkos::View<float* [4], Device> rot_;              // w x y z
  Kokkos::View<float*, Device> opacity_;              // sigmoid of the logit
  Kokkos::View<float* [3][16], Device> sh_;           // per channel, DC first
  RenderStats stats_;
};

}  // namespace splatsim
