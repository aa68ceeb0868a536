#pragma once
// The device memory a plan needs, from every planned solver's estimate (SolverInfo::memory), and
// the check that refuses a plan beyond the device's free memory before anything is allocated
// (exit 4, a resource failure: the scene is valid, this machine cannot hold it).
#include <cstddef>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "assets/assets.hpp"
#include "backends/device_memory.hpp"
#include "common/bytes.hpp"
#include "plan/plan.hpp"
#include "scene/scene.hpp"
#include "solvers/registry.hpp"

namespace splatsim {

struct PlanMemory {
  struct Entry {
    std::string solver;
    bool estimated = false;  // false: the solver has no estimate (counted as 0)
    MemoryEstimate estimate;
  };
  std::vector<Entry> solvers;  // in the plan's order
  std::size_t total = 0;       // bytes
};

PlanMemory estimate_plan_memory(const Scene& scene, const Assets& assets, const Plan& plan,
                                const SolverRegistry& registry = SolverRegistry::builtin());

// Throws ResourceError when the estimate exceeds the free memory (when that is known), naming
// both numbers and what each solver needs.
void check_plan_memory(const Scene& scene, const PlanMemory& need, const DeviceMemory& free);

// One line: "memory: ~97.4 GB estimated (mpm 97.4 GB: ...); 24.4 GB free (MemAvailable ...)".
std::string plan_memory_text(const PlanMemory& need, const DeviceMemory& free);
nlohmann::json plan_memory_json(const PlanMemory& need, const DeviceMemory& free);

}  // namespace splatsim
