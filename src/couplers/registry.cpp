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
    register_sdf_impulse_coupler(r);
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
