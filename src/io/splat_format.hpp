#pragma once
// The compact .splat layout that web splat viewers load directly (antimatter15/splat; read by
// @mkkellogg/gaussian-splats-3d as SceneFormat.Splat): 32 bytes per Gaussian, little endian —
// position float32[3] (m), scale float32[3] (standard deviations, m, not logs), colour uint8
// RGBA (0.5 + C0 f_dc and the sigmoid of the opacity, times 255), rotation uint8[4] (w, x, y, z
// of the unit quaternion, q * 128 + 128). Degree-0 colour only: view-dependent SH is dropped.
#include <string>

#include "io/gaussian_cloud.hpp"

namespace splatsim {

constexpr std::size_t kSplatBytesPerGaussian = 32;

std::string to_splat_bytes(const GaussianCloud& cloud);

}  // namespace splatsim
