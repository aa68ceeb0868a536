#include "render/camera.hpp"

#include <algorithm>
#include <cmath>

#include "common/errors.hpp"
#include "io/gaussian_cloud.hpp"

namespace splatsim {

namespace {
Vec3d sub(const Vec3d& a, const Vec3d& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
Vec3d cross(const Vec3d& a, const Vec3d& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
double norm(const Vec3d& a) { return std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]); }
Vec3d unit(const Vec3d& a) {
  const double n = norm(a);
  return {a[0] / n, a[1] / n, a[2] / n};
}
}  // namespace

render::PinholeCamera make_pinhole(const CameraSpec& s) {
  const Vec3d view = sub(s.look_at, s.position);
  if (!(norm(view) > 0)) throw InputError("camera: position and look_at are the same point");
  const Vec3d f = unit(view);
  const Vec3d r = cross(f, s.up);
  if (!(norm(r) > 1e-9 * norm(s.up))) throw InputError("camera: up is parallel to the view direction");
  const Vec3d right = unit(r);
  const Vec3d down = cross(f, right);
  render::PinholeCamera c{};
  for (int j = 0; j < 3; ++j) {
    c.R[0][j] = static_cast<float>(right[j]);
    c.R[1][j] = static_cast<float>(down[j]);
    c.R[2][j] = static_cast<float>(f[j]);
    c.pos[j] = static_cast<float>(s.position[j]);
  }
  const double focal = 0.5 * s.height / std::tan(0.5 * s.fov_deg * M_PI / 180.0);
  c.fx = c.fy = static_cast<float>(focal);
  c.cx = 0.5f * s.width;
  c.cy = 0.5f * s.height;
  c.width = s.width;
  c.height = s.height;
  c.near_z = 0.01f;
  return c;
}

CameraSpec frame_on_bounds(const CameraSpec& base, const std::vector<const GaussianCloud*>& clouds) {
  Vec3d lo{-1, -1, -1}, hi{1, 1, 1};
  std::vector<float> axis;
  for (int a = 0; a < 3; ++a) {
    axis.clear();
    for (const GaussianCloud* c : clouds)
      for (std::size_t g = 0; g < c->count; ++g)
        if (std::isfinite(c->xyz[3 * g + a])) axis.push_back(c->xyz[3 * g + a]);
    if (axis.empty()) break;
    const std::size_t n = axis.size();
    const std::size_t i0 = static_cast<std::size_t>(0.005 * (n - 1)), i1 = static_cast<std::size_t>(0.995 * (n - 1));
    std::nth_element(axis.begin(), axis.begin() + i0, axis.end());
    lo[a] = axis[i0];
    std::nth_element(axis.begin(), axis.begin() + i1, axis.end());
    hi[a] = axis[i1];
  }
  CameraSpec s = base;
  const Vec3d centre{0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1]), 0.5 * (lo[2] + hi[2])};
  const double radius = std::max(0.5 * norm(sub(hi, lo)), 1e-3);
  const double half_v = 0.5 * s.fov_deg * M_PI / 180.0;
  const double half_h = std::atan(std::tan(half_v) * s.width / s.height);
  const double dist = radius / std::sin(std::min(half_v, half_h));
  // The viewing direction (1, -1.5, 0.8) is expressed in a frame with `up` as its z axis.
  const Vec3d z = unit(s.up);
  const Vec3d helper = std::fabs(z[0]) < 0.9 ? Vec3d{1, 0, 0} : Vec3d{0, 1, 0};
  const Vec3d x = unit(cross(helper, z)), y = cross(z, x);
  const Vec3d d = unit({1.0 * x[0] - 1.5 * y[0] + 0.8 * z[0], 1.0 * x[1] - 1.5 * y[1] + 0.8 * z[1],
                        1.0 * x[2] - 1.5 * y[2] + 0.8 * z[2]});
  s.look_at = centre;
  s.position = {centre[0] + dist * d[0], centre[1] + dist * d[1], centre[2] + dist * d[2]};
  s.has_position = true;
  return s;
}

}  // namespace splatsim
