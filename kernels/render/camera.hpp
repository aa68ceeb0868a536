#pragma once
// A pinhole camera as the rasterizer kernels take it (plain data, copied by value).
// Camera frame: x right, y down, z forward (the 3DGS / OpenCV convention). Pixel (i, j) covers
// [i, i+1) x [j, j+1) in image coordinates; its centre is (i + 0.5, j + 0.5).
#include "kernels/math/small_matrix.hpp"

namespace splatsim::render {

struct PinholeCamera {
  float R[3][3];        // world -> camera rotation (rows: right, down, forward), unitless
  float pos[3];         // camera centre in the world, m
  float fx, fy;         // focal lengths, pixels
  float cx, cy;         // principal point, pixels (image coordinates)
  int width, height;    // pixels
  float near_z;         // Gaussians closer than this along the view axis are culled, m

  // World point -> camera frame.
  KOKKOS_INLINE_FUNCTION Vec3<float> to_camera(float x, float y, float z) const {
    const float d0 = x - pos[0], d1 = y - pos[1], d2 = z - pos[2];
    return vec3(R[0][0] * d0 + R[0][1] * d1 + R[0][2] * d2, R[1][0] * d0 + R[1][1] * d1 + R[1][2] * d2,
                R[2][0] * d0 + R[2][1] * d1 + R[2][2] * d2);
  }
};

constexpr int kTileSize = 16;  // pixels per tile side

}  // namespace splatsim::render
