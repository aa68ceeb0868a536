#pragma once
// One 3D Gaussian -> its screen-space footprint (Kerbl et al. 2023, "3D Gaussian Splatting for
// Real-Time Radiance Field Rendering", Sec. 4 and the reference rasterizer's preprocess step):
//   Sigma   = R S S^T R^T                      (R from the unit quaternion, S = diag(scale))
//   Sigma'  = J W Sigma W^T J^T + 0.3 I        (EWA splatting, Zwicker et al. 2002: W the view
//                                               rotation, J the Jacobian of the perspective map
//                                               at the mean; 0.3 px^2 is the low-pass filter)
// J's x/z and y/z are clamped to 1.3x the half field of view as the reference code does, so
// Gaussians far off-screen do not blow up. The conic is Sigma'^-1. Extent: blending skips
// alpha = o exp(-q/2) < 1/255 (q = d^T Sigma'^-1 d), so only q <= 2 ln(255 o) can show; the tile
// rectangle is every tile the bounding box of that ellipse touches (half widths sqrt(2 ln(255 o)
// Sigma'_xx), sqrt(2 ln(255 o) Sigma'_yy)): tighter than the reference's square 3-sigma box of
// the larger eigenvalue for elongated or faint Gaussians, and it never cuts a visible part off.
// A Gaussian with o <= 1/255 is culled.
#include "kernels/math/rotation.hpp"
#include "kernels/render/camera.hpp"
#include "kernels/splat/spherical_harmonics.hpp"

namespace splatsim::render {

struct ScreenSplat {
  float u, v;              // centre, image coordinates (pixels)
  float ca, cb, cc;        // conic: power = -0.5 (ca dx^2 + cc dy^2) - cb dx dy
  float depth;             // camera z, m
  int tx0, ty0, tx1, ty1;  // tiles [tx0, tx1) x [ty0, ty1); empty when culled
  bool visible;
};

// mean (m), scale (sigmas, m), q (w, x, y, z; normalised here).
KOKKOS_INLINE_FUNCTION ScreenSplat project_gaussian(const PinholeCamera& cam, const float mean[3], const float scale[3],
                                                    const Quat<float>& q, float opacity) {
  ScreenSplat s{};
  s.visible = false;
  const Vec3<float> t = cam.to_camera(mean[0], mean[1], mean[2]);
  if (!(t[2] > cam.near_z)) return s;
  const float tz = t[2];
  const float limx = 1.3f * (0.5f * cam.width / cam.fx), limy = 1.3f * (0.5f * cam.height / cam.fy);
  const float txc = kmath::clamp(t[0] / tz, -limx, limx) * tz, tyc = kmath::clamp(t[1] / tz, -limy, limy) * tz;
  // J (2x3) times W (3x3): rows of T = J W.
  const float j00 = cam.fx / tz, j02 = -cam.fx * txc / (tz * tz);
  const float j11 = cam.fy / tz, j12 = -cam.fy * tyc / (tz * tz);
  float T[2][3];
  for (int c = 0; c < 3; ++c) {
    T[0][c] = j00 * cam.R[0][c] + j02 * cam.R[2][c];
    T[1][c] = j11 * cam.R[1][c] + j12 * cam.R[2][c];
  }
  // A = T R S (2x3), Sigma' = A A^T: the 3D covariance is never formed.
  const Mat3<float> Rq = quat_to_matrix(q);
  float A[2][3];
  for (int r = 0; r < 2; ++r)
    for (int c = 0; c < 3; ++c) A[r][c] = (T[r][0] * Rq(0, c) + T[r][1] * Rq(1, c) + T[r][2] * Rq(2, c)) * scale[c];
  const float a = A[0][0] * A[0][0] + A[0][1] * A[0][1] + A[0][2] * A[0][2] + 0.3f;
  const float b = A[0][0] * A[1][0] + A[0][1] * A[1][1] + A[0][2] * A[1][2];
  const float c = A[1][0] * A[1][0] + A[1][1] * A[1][1] + A[1][2] * A[1][2] + 0.3f;
  const float det = a * c - b * b;
  if (!(det > 0.f)) return s;
  s.ca = c / det;
  s.cb = -b / det;
  s.cc = a / det;
  if (!(opacity * 255.f > 1.f)) return s;
  const float k = 2.f * kmath::log(255.f * opacity);
  const float rx = kmath::sqrt(k * a), ry = kmath::sqrt(k * c);  // pixels
  s.u = cam.fx * t[0] / tz + cam.cx;
  s.v = cam.fy * t[1] / tz + cam.cy;
  s.depth = tz;
  if (!(rx < 1e6f && ry < 1e6f) || !(s.u > -1e7f && s.u < 1e7f) || !(s.v > -1e7f && s.v < 1e7f)) return s;
  const int ntx = (cam.width + kTileSize - 1) / kTileSize, nty = (cam.height + kTileSize - 1) / kTileSize;
  s.tx0 = kmath::clamp(static_cast<int>(kmath::floor((s.u - rx) / kTileSize)), 0, ntx);
  s.tx1 = kmath::clamp(static_cast<int>(kmath::floor((s.u + rx) / kTileSize)) + 1, 0, ntx);
  s.ty0 = kmath::clamp(static_cast<int>(kmath::floor((s.v - ry) / kTileSize)), 0, nty);
  s.ty1 = kmath::clamp(static_cast<int>(kmath::floor((s.v + ry) / kTileSize)) + 1, 0, nty);
  s.visible = s.tx1 > s.tx0 && s.ty1 > s.ty0;
  return s;
}

// 3DGS colour of one channel seen along unit `dir` (camera -> Gaussian): 0.5 + sum_i k_i Y_i(dir),
// clamped at 0 as the reference rasterizer does. coeffs: (degree+1)^2 values, DC first.
KOKKOS_INLINE_FUNCTION float splat_colour(int degree, const float* coeffs, const Vec3<float>& dir) {
  return kmath::max(0.f, 0.5f + sh_eval(degree, coeffs, dir));
}

}  // namespace splatsim::render
