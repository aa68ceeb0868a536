// The [coupling.grid_exchange] table (docs/scene-format.md); registered once, by the mpm <-> sph
// or else the mpm <-> xpbd entry (both are the same mechanism).
#include "couplers/grid_exchange/grid_exchange_coupler.hpp"
#include "scene/scene_table.hpp"

namespace splatsim {

namespace {
Params parse_grid_exchange(const SceneTable* own, const SceneTable&, const Scene&) {
  GridExchangeSettings s;
  if (own) {
    const SceneTable& t = *own;
    s.strength = in_closed(t, "strength", t.number("strength", s.strength), 0, 1);
    s.separation = in_closed(t, "separation", t.number("separation", s.separation), 0, 1);
    s.slip = t.boolean("slip").value_or(s.slip);
    if (t.has("transfer")) {
      const std::string m = t.string("transfer").value_or("");
      t.check(m == "pic" || m == "flip", "transfer", "must be \"pic\" or \"flip\", got \"" + m + "\"");
      s.pic = m == "pic";
    }
  }
  return Params::of(s);
}
}  // namespace

GridExchangeSettings grid_exchange_settings(const Scene& scene) {
  const Params* p = scene.table("coupling.grid_exchange");
  const GridExchangeSettings* s = p ? p->get<GridExchangeSettings>() : nullptr;
  return s ? *s : GridExchangeSettings{};
}

void register_grid_exchange_keys(KeyRegistry& keys) {
  keys.add_table({"coupling.grid_exchange", "coupler grid_exchange", {"strength", "separation", "slip", "transfer"}, "`[coupling.grid_exchange]`",
                  parse_grid_exchange});
}

}  // namespace splatsim
