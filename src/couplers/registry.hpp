#pragma once
// Couplers are registered by mechanism and solver pair; the Plan looks up each pair of planned
// solvers here, and the World runs the couplers in (slot, order) order — fixed by the
// registry, never by the order of objects in a scene file.
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "assets/assets.hpp"
#include "couplers/coupler.hpp"
#include "scene/keys.hpp"
#include "scene/scene.hpp"
#include "solvers/solver.hpp"

namespace splatsim {

struct CouplerInfo {
  std::string mechanism;      // e.g. "sdf_impulse" (SPEC section 6)
  std::string first, second;  // solver names; `create` receives them in this order
  CouplingSlot slot = CouplingSlot::AfterPredict;
  int order = 0;              // within the slot, lower first
  std::string description;
  // Throws InputError when a solver lacks the face the coupler needs.
  std::function<std::unique_ptr<Coupler>(const Scene&, Solver& first, Solver& second)> create;
  // Registers the coupler's scene keys, e.g. its [coupling.<mechanism>] table (scene/keys.hpp).
  std::function<void(KeyRegistry&)> scene_keys;
};

class CouplerRegistry {
 public:
  static const CouplerRegistry& builtin();  // every coupler compiled into this build
  void add(CouplerInfo info);
  // The coupler joining solvers a and b (either order), or null.
  const CouplerInfo* find(const std::string& a, const std::string& b) const;
  const std::vector<CouplerInfo>& all() const { return couplers_; }

 private:
  std::vector<CouplerInfo> couplers_;
};

// Defined next to each coupler; called once by CouplerRegistry::builtin().
void register_sdf_impulse_coupler(CouplerRegistry& registry);
void register_sdf_impulse_sph_coupler(CouplerRegistry& registry);  // sph <-> rigid
void register_position_projection_coupler(CouplerRegistry& registry);  // xpbd <-> rigid
void register_grid_exchange_coupler(CouplerRegistry& registry);  // mpm <-> sph and mpm <-> xpbd

}  // namespace splatsim
