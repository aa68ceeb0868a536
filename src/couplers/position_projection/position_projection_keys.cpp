// The [coupling.position_projection] table and its [[coupling.position_projection.attach]]
// entries (docs/scene-format.md).
#include "couplers/position_projection/position_projection_coupler.hpp"
#include "scene/scene_table.hpp"

namespace splatsim {

namespace {
ParticleAttachment parse_attach(const SceneTable& t) {
  t.allow_only({"object", "body", "link", "min", "max", "point"});
  ParticleAttachment a;
  a.loc = t.loc();
  a.object = t.required_string("object");
  a.body = t.required_string("body");
  a.link = t.string("link").value_or("");
  const bool has_min = t.has("min"), has_max = t.has("max"), has_point = t.has("point");
  t.check(has_min == has_max, has_min ? "max" : "min", "min and max come together (the box of particles to attach)");
  t.check(has_min || has_point, "point", "give point (the nearest particle) or min and max (a box of particles)");
  t.check(!(has_min && has_point), "point", "give either point or min and max, not both");
  if (has_min) {
    a.box = true;
    a.min = t.required_vec3("min");
    a.max = t.required_vec3("max");
    for (int c = 0; c < 3; ++c) t.check(a.min[c] <= a.max[c], "max", "must be >= min on every axis");
  } else {
    a.point = t.required_vec3("point");
  }
  return a;
}

Params parse_position_projection(const SceneTable* own, const SceneTable&, const Scene&) {
  PositionProjectionSettings s;
  if (own) {
    const SceneTable& t = *own;
    s.stiffness = in_closed(t, "stiffness", t.number("stiffness", s.stiffness), 0, 1);
    if (t.has("friction")) {
      s.friction = *t.number("friction");
      t.check(s.friction >= 0, "friction", "must be >= 0, got " + fmt_number(s.friction));
    }
    for (const SceneTable& a : t.tables("attach", "[[coupling.position_projection.attach]]"))
      s.attach.push_back(parse_attach(a));
  }
  return Params::of(s);
}
}  // namespace

PositionProjectionSettings position_projection_settings(const Scene& scene) {
  const Params* p = scene.table("coupling.position_projection");
  const PositionProjectionSettings* s = p ? p->get<PositionProjectionSettings>() : nullptr;
  return s ? *s : PositionProjectionSettings{};
}

void register_position_projection_keys(KeyRegistry& keys) {
  keys.add_table({"coupling.position_projection", "coupler position_projection",
                  {"stiffness", "friction", "attach"},
                  "`[coupling.position_projection]`", parse_position_projection});
}

}  // namespace splatsim
