#pragma once
// Front-to-back alpha compositing of one pixel over its tile's depth-sorted Gaussians
// (Kerbl et al. 2023, Sec. 6): C = sum_i c_i a_i prod_{j<i} (1 - a_j) with
//   a_i = min(0.99, o_i exp(-0.5 d^T Sigma'^-1 d)),
// Gaussians with a_i < 1/255 skipped, and the loop stopped before a Gaussian would bring the
// transmittance below 1e-4 (early termination), as the reference rasterizer does.
#include <cstdint>

#include "backends/kokkos_compat.hpp"
#include "kernels/render/tile_keys.hpp"

namespace splatsim::render {

struct PixelResult {
  float rgb[3];
  float transmittance;  // prod (1 - a_i) over what was blended: 1 = nothing covers the pixel
};

// keys[begin, end): the tile's sorted keys; uv (n x 2), conic (n x 3), rgb (n x 3), opacity (n).
template <class Keys, class V2, class V3, class V1>
KOKKOS_INLINE_FUNCTION PixelResult blend_pixel(float px, float py, const Keys& keys, std::uint32_t begin, std::uint32_t end,
                                               const TileKeyLayout& layout, const V2& uv, const V3& conic, const V3& rgb,
                                               const V1& opacity) {
  PixelResult r{{0.f, 0.f, 0.f}, 1.f};
  float T = 1.f;
  for (std::uint32_t k = begin; k < end; ++k) {
    const std::uint32_t g = layout.index(keys(k));
    const float dx = uv(g, 0) - px, dy = uv(g, 1) - py;
    const float power = -0.5f * (conic(g, 0) * dx * dx + conic(g, 2) * dy * dy) - conic(g, 1) * dx * dy;
    if (power > 0.f) continue;
    const float alpha = kmath::min(0.99f, opacity(g) * kmath::exp(power));
    if (alpha < 1.f / 255.f) continue;
    const float next_T = T * (1.f - alpha);
    if (next_T < 1e-4f) break;
    for (int c = 0; c < 3; ++c) r.rgb[c] += rgb(g, c) * alpha * T;
    T = next_T;
  }
  r.transmittance = T;
  return r;
}

}  // namespace splatsim::render
