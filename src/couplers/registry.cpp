#include "couplers/registry.hpp"

#include <stdexcept>

namespace splatsim {

const char* slot_name(CouplingSlot slot) {
  switch (slot) {
    case CouplingSlot::AfterPredict: return "after_predict";
    case CouplingSlot::AfterProject: return "after_project";
  }
  return "?";
}

const CouplerRegistry& CouplerRegistry::builtin() {
  static const CouplerRegistry registry = [] {
    CouplerRegistry r;
    // SPLATSIM_WITH_<MECHANISM> is 1 only when the coupler's option and its solvers' are on.
#if SPLATSIM_WITH_SDF_IMPULSE
    register_sdf_impulse_coupler(r);
#endif
#if SPLATSIM_WITH_SDF_IMPULSE_SPH  // after sdf_impulse: it registers [coupling.sdf_impulse] only if that did not
    register_sdf_impulse_sph_coupler(r);
#endif
#if SPLATSIM_WITH_POSITION_PROJECTION
    register_position_projection_coupler(r);
#endif
#if SPLATSIM_WITH_GRID_EXCHANGE
    register_grid_exchange_coupler(r);
#endif
    return r;
  }();
  return registry;
}

void CouplerRegistry::add(CouplerInfo info) {
  if (find(info.first, info.second))
    throw std::logic_error("two couplers registered for " + info.first + " <-> " + info.second);
  couplers_.push_back(std::move(info));
}

const CouplerInfo* CouplerRegistry::find(const std::string& a, const std::string& b) const {
  for (const CouplerInfo& c : couplers_)
    if ((c.first == a && c.second == b) || (c.first == b && c.second == a)) return &c;
  return nullptr;
}

}  // namespace splatsim
