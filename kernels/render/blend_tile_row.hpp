#pragma once
// Front-to-back alpha compositing of a run of pixels of one tile row over the tile's depth-sorted Gaussians
// (Kerbl et al. 2023, Sec. 6): C = sum_i c_i a_i prod_{j<i} (1 - a_j) with
//   a_i = min(0.99, o_i exp(-0.5 d^T Sigma'^-1 d)),
// Gaussians with a_i < 1/255 skipped, and the loop stopped before a Gaussian would bring the
// transmittance below 1e-4 (early termination), as the reference rasterizer does.
#include <cstdint>

#include "backends/kokkos_compat.hpp"

namespace splatsim::render {

struct PixelResult {
  float rgb[3];
  float transmittance;  // prod (1 - a_i) over what was blended: 1 = nothing covers the pixel
};

// Per sorted (tile, Gaussian) pair k, what blending reads, gathered in sort order so a tile's
// Gaussians are contiguous (one pass over them per run of pixels, in cache).
enum PackedSplat { kU, kV, kConicA, kConicB, kConicC, kOpacity, kRed, kGreen, kBlue, kPackedFloats };

// kRun pixels of one row, (px0 + j, py) for j < kRun, over packed(k, PackedSplat) for the tile's
// pairs k in [begin, end), front to back: each Gaussian's data is read once per run, and the run
// skips a Gaussian (no exp) when every pixel's power is below ln(1/255); it stops when all of its
// pixels have terminated.
constexpr int kRun = 8;

template <class Packed>
KOKKOS_INLINE_FUNCTION void blend_run(float px0, float py, const Packed& packed, std::uint32_t begin, std::uint32_t end,
                                      PixelResult out[kRun]) {
  float T[kRun], C[kRun][3];
  bool done[kRun];
  for (int j = 0; j < kRun; ++j) {
    T[j] = 1.f;
    C[j][0] = C[j][1] = C[j][2] = 0.f;
    done[j] = false;
  }
  int active = kRun;
  for (std::uint32_t k = begin; k < end && active > 0; ++k) {
    const float u = packed(k, kU), dy = packed(k, kV) - py;
    const float ca = packed(k, kConicA), cb = packed(k, kConicB), cc = packed(k, kConicC);
    float power[kRun];
    float pmax = -1e30f;
    for (int j = 0; j < kRun; ++j) {
      const float dx = u - (px0 + j);
      power[j] = -0.5f * (ca * dx * dx + cc * dy * dy) - cb * dx * dy;
      const float pj = power[j] > 0.f ? -1e30f : power[j];
      pmax = pmax < pj ? pj : pmax;
    }
    if (pmax < -5.5413f) continue;  // no pixel of the run reaches alpha 1/255
    const float o = packed(k, kOpacity), rgb[3] = {packed(k, kRed), packed(k, kGreen), packed(k, kBlue)};
    for (int j = 0; j < kRun; ++j) {
      if (done[j] || power[j] > 0.f || power[j] < -5.5413f) continue;
      const float alpha = kmath::min(0.99f, o * kmath::exp(power[j]));
      if (alpha < 1.f / 255.f) continue;
      const float next_T = T[j] * (1.f - alpha);
      if (next_T < 1e-4f) {
        done[j] = true;
        --active;
        continue;
      }
      for (int c = 0; c < 3; ++c) C[j][c] += rgb[c] * alpha * T[j];
      T[j] = next_T;
    }
  }
  for (int j = 0; j < kRun; ++j) {
    for (int c = 0; c < 3; ++c) out[j].rgb[c] = C[j][c];
    out[j].transmittance = T[j];
  }
}

}  // namespace splatsim::render
