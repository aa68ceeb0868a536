// The rigid <-> SPH coupler reads [coupling.sdf_impulse] (docs/scene-format.md), the table of the
// rigid <-> MPM coupler: one softness, restitution and friction for both. A table is registered
// once (KeyRegistry::add_table), so this registers it only when that coupler is not in the build
// (its keys file is built for this one then: src/CMakeLists.txt, SPLATSIM_COUPLER_SHARED_sdf_impulse).
#include "couplers/sdf_impulse_sph/sdf_impulse_sph_coupler.hpp"

namespace splatsim {

void register_sdf_impulse_sph_keys(KeyRegistry& keys) {
  for (const TableKeys& t : keys.tables())
    if (t.table == "coupling.sdf_impulse") return;
  register_sdf_impulse_keys(keys);
}

}  // namespace splatsim
