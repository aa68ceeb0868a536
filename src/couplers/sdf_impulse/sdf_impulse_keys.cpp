// The [coupling.sdf_impulse] table (docs/scene-format.md).
#include "couplers/sdf_impulse/sdf_impulse_coupler.hpp"
#include "scene/scene_table.hpp"

namespace splatsim {

namespace {
Params parse_sdf_impulse(const SceneTable* own, const SceneTable&, const Scene&) {
  SdfImpulseSettings s;
  if (own) {
    const SceneTable& t = *own;
    if (t.has("softness")) s.softness = positive(t, "softness", *t.number("softness"));
    s.restitution = in_closed(t, "restitution", t.number("restitution", s.restitution), 0, 1);
    if (t.has("friction")) {
      s.friction = *t.number("friction");
      t.check(s.friction >= 0, "friction", "must be >= 0, got " + fmt_number(s.friction));
    }
    s.sticky = t.boolean("sticky").value_or(s.sticky);
  }
  return Params::of(s);
}
}  // namespace

SdfImpulseSettings sdf_impulse_settings(const Scene& scene) {
  const Params* p = scene.table("coupling.sdf_impulse");
  const SdfImpulseSettings* s = p ? p->get<SdfImpulseSettings>() : nullptr;
  return s ? *s : SdfImpulseSettings{};
}

void register_sdf_impulse_keys(KeyRegistry& keys) {
  keys.add_table({"coupling.sdf_impulse", "coupler sdf_impulse", {"softness", "restitution", "friction", "sticky"},
                  "`[coupling.sdf_impulse]`", parse_sdf_impulse});
}

}  // namespace splatsim
