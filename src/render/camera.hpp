#pragma once
// The preview camera: a look-at pinhole camera ([camera] in the scene, --camera, or framed on the
// Gaussians' bounds), and its conversion to the kernels' PinholeCamera.
#include <string>
#include <vector>

#include "common/geometry.hpp"
#include "kernels/render/camera.hpp"

namespace splatsim {

struct GaussianCloud;

struct CameraSpec {
  Vec3d position{0, 0, 0};  // m
  Vec3d look_at{0, 0, 0};   // m
  Vec3d up{0, 0, 1};        // direction, any length
  double fov_deg = 50;      // vertical field of view, degrees
  int width = 1280, height = 720;  // pixels
  bool has_position = false;       // false: framed automatically on the Gaussians
};

// Rows of the world -> camera rotation: right = f x up, down = f x right, forward f (camera x
// right, y down, z forward); fy = fx = (height / 2) / tan(fov / 2), principal point the centre.
// Throws InputError when position == look_at or up is parallel to the view direction.
render::PinholeCamera make_pinhole(const CameraSpec& spec);

// Camera looking at the robust bounds (0.5 %-99.5 % per axis, so trained splats' stray floaters
// do not shrink the object) of the clouds' Gaussian centres from the direction (1, -1.5, 0.8)
// (z up), far enough that the bounds' sphere fills the smaller field of view. Keeps fov, size, up.
CameraSpec frame_on_bounds(const CameraSpec& base, const std::vector<const GaussianCloud*>& clouds);

}  // namespace splatsim
