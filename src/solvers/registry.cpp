#include "solvers/registry.hpp"

#include "couplers/registry.hpp"
#include "render/camera_keys.hpp"

#include <stdexcept>

namespace splatsim {

const SolverRegistry& SolverRegistry::builtin() {
  static const SolverRegistry registry = [] {
    SolverRegistry r;
    // SPLATSIM_WITH_<NAME> (0 or 1) come from the CMake options of the top CMakeLists.txt.
#if SPLATSIM_WITH_MPM
    register_mpm_solver(r);
#endif
#if SPLATSIM_WITH_RIGID
    register_rigid_solver(r);
#endif
#if SPLATSIM_WITH_SPH
    register_sph_solver(r);
#endif
#if SPLATSIM_WITH_XPBD
    register_xpbd_solver(r);
#endif
    for (const NotBuiltSolver& s : solvers_not_built()) r.add_not_built(s);
    return r;
  }();
  return registry;
}

// The scene keys of every solver and coupler compiled into this build (KeyRegistry::builtin()
// calls it): each registers its own through the scene_keys hook of its registry entry.
void register_builtin_scene_keys(KeyRegistry& keys) {
  for (const std::string& name : SolverRegistry::builtin().names()) {
    const SolverInfo* s = SolverRegistry::builtin().find(name);
    if (s->scene_keys) s->scene_keys(keys);
  }
  for (const CouplerInfo& c : CouplerRegistry::builtin().all())
    if (c.scene_keys) c.scene_keys(keys);
  for (const NotBuiltSolver& s : SolverRegistry::builtin().not_built()) keys.add_not_built(s);
  register_camera_keys(keys);  // [camera]: the preview renderer's (src/render/)
}

void SolverRegistry::add(SolverInfo info) {
  if (find(info.name)) throw std::logic_error("solver registered twice: " + info.name);
  solvers_.push_back(std::move(info));
}

const SolverInfo* SolverRegistry::find(const std::string& name) const {
  for (const SolverInfo& s : solvers_)
    if (s.name == name) return &s;
  return nullptr;
}

std::vector<std::string> SolverRegistry::names() const {
  std::vector<std::string> out;
  for (const SolverInfo& s : solvers_) out.push_back(s.name);
  return out;
}

}  // namespace splatsim
