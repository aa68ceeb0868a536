#include "scene/not_built.hpp"

namespace splatsim {

const std::vector<NotBuiltSolver>& solvers_not_built() {
  // SPLATSIM_WITH_<NAME> is defined (0 or 1) for every target by the top CMakeLists.txt; a new
  // solver folder adds its line here and its option there.
  static const std::vector<NotBuiltSolver> list = [] {
    std::vector<NotBuiltSolver> l;
#if !SPLATSIM_WITH_MPM
    l.push_back({"mpm", "SPLATSIM_WITH_MPM"});
#endif
#if !SPLATSIM_WITH_RIGID
    l.push_back({"rigid", "SPLATSIM_WITH_RIGID"});
#endif
#if !SPLATSIM_WITH_SPH
    l.push_back({"sph", "SPLATSIM_WITH_SPH"});
#endif
#if !SPLATSIM_WITH_XPBD
    l.push_back({"xpbd", "SPLATSIM_WITH_XPBD"});
#endif
    return l;
  }();
  return list;
}

std::string solver_not_built_message(const NotBuiltSolver& s, const std::vector<std::string>& available) {
  std::string list;
  for (const std::string& n : available) list += (list.empty() ? "" : ", ") + n;
  return "solver '" + s.name + "' is not in this build (it was configured with -D" + s.cmake_option +
         "=OFF; this build has: " + (list.empty() ? "none" : list) + "); rebuild with -D" + s.cmake_option +
         "=ON to run this scene";
}

const NotBuiltSolver* find_not_built(const std::vector<NotBuiltSolver>& list, const std::string& name) {
  for (const NotBuiltSolver& s : list)
    if (s.name == name) return &s;
  return nullptr;
}

}  // namespace splatsim
