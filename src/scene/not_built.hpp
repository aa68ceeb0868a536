#pragma once
// Solvers a build left out (CMake SPLATSIM_WITH_<NAME>=OFF, top CMakeLists.txt). The solver and
// scene-key registries keep such a list so that a scene naming one fails with the option that
// builds it, not with "unknown solver". Host-only (src/scene/): no Kokkos here.
#include <string>
#include <utility>
#include <vector>

namespace splatsim {

struct NotBuiltSolver {
  std::string name;          // "mpm"
  std::string cmake_option;  // "SPLATSIM_WITH_MPM"
};

// The solvers this build was configured without (empty in a default build).
const std::vector<NotBuiltSolver>& solvers_not_built();

// "solver 'mpm' is not in this build (configured with -DSPLATSIM_WITH_MPM=OFF); rebuild with
// -DSPLATSIM_WITH_MPM=ON to use it"; `available` lists the solvers the build has.
std::string solver_not_built_message(const NotBuiltSolver& s, const std::vector<std::string>& available);

// The entry of `list` named `name`, or null.
const NotBuiltSolver* find_not_built(const std::vector<NotBuiltSolver>& list, const std::string& name);

}  // namespace splatsim
