#include "render/camera_keys.hpp"

#include <cmath>

#include "scene/scene_table.hpp"

namespace splatsim {

namespace {
int pixels(const SceneTable& t, const char* k, int def) {
  const std::int64_t v = t.integer(k).value_or(def);
  t.check(v >= 16 && v <= 8192, k, "must be an integer in [16, 8192], got " + std::to_string(v));
  return static_cast<int>(v);
}

Params parse_camera(const SceneTable* own, const SceneTable&, const Scene&) {
  CameraSpec c;
  if (own) {
    const SceneTable& t = *own;
    t.check(t.has("position") == t.has("look_at"), t.has("position") ? "look_at" : "position",
            "position and look_at go together (neither: the camera frames the scene)");
    if (t.has("position")) {
      c.position = t.required_vec3("position");
      c.look_at = t.required_vec3("look_at");
      c.has_position = true;
      const double d = std::hypot(c.position[0] - c.look_at[0], c.position[1] - c.look_at[1], c.position[2] - c.look_at[2]);
      t.check(d > 0, "look_at", "must differ from position");
    }
    if (t.has("up")) {
      c.up = t.required_vec3("up");
      t.check(std::hypot(c.up[0], c.up[1], c.up[2]) > 0, "up", "must not be the zero vector");
    }
    c.fov_deg = t.number("fov_deg", c.fov_deg);
    t.check(c.fov_deg > 0 && c.fov_deg < 180, "fov_deg", "must be in (0, 180), got " + fmt_number(c.fov_deg));
    c.width = pixels(t, "width", c.width);
    c.height = pixels(t, "height", c.height);
    if (c.has_position) {
      const Vec3d f{c.look_at[0] - c.position[0], c.look_at[1] - c.position[1], c.look_at[2] - c.position[2]};
      const Vec3d x{f[1] * c.up[2] - f[2] * c.up[1], f[2] * c.up[0] - f[0] * c.up[2], f[0] * c.up[1] - f[1] * c.up[0]};
      t.check(std::hypot(x[0], x[1], x[2]) > 1e-9 * std::hypot(f[0], f[1], f[2]) * std::hypot(c.up[0], c.up[1], c.up[2]),
              "up", "is parallel to the view direction look_at - position");
    }
  }
  return Params::of(c);
}
}  // namespace

void register_camera_keys(KeyRegistry& keys) {
  keys.add_table({"camera", "renderer", {"position", "look_at", "up", "fov_deg", "width", "height"}, "`[camera]`",
                  parse_camera});
}

CameraSpec camera_spec(const Scene& scene) {
  const Params* p = scene.table("camera");
  const CameraSpec* c = p ? p->get<CameraSpec>() : nullptr;
  return c ? *c : CameraSpec{};
}

}  // namespace splatsim
