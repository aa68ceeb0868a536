#include "plan/memory.hpp"

#include "common/errors.hpp"

namespace splatsim {

PlanMemory estimate_plan_memory(const Scene& scene, const Assets& assets, const Plan& plan, const SolverRegistry& registry) {
  PlanMemory m;
  for (const SolverPlan& sp : plan.solvers) {
    PlanMemory::Entry e;
    e.solver = sp.solver;
    const SolverInfo* info = registry.find(sp.solver);
    if (info && info->memory) {
      e.estimated = true;
      e.estimate = info->memory(scene, assets, sp.objects);
    }
    m.total += e.estimate.bytes;
    m.solvers.push_back(std::move(e));
  }
  return m;
}

namespace {
std::string breakdown(const PlanMemory& need) {
  std::string s;
  for (const PlanMemory::Entry& e : need.solvers) {
    s += s.empty() ? "" : "; ";
    s += e.solver + " ";
    if (!e.estimated) {
      s += "not estimated";
      continue;
    }
    s += format_bytes(double(e.estimate.bytes));
    if (!e.estimate.detail.empty()) s += ": " + e.estimate.detail;
  }
  return s;
}
}  // namespace

void check_plan_memory(const Scene& scene, const PlanMemory& need, const DeviceMemory& free) {
  if (!free.known || need.total <= free.free) return;
  throw ResourceError(scene.path + ": the plan needs about " + format_bytes(double(need.total)) +
                      " of device memory (" + breakdown(need) + "), but the " + exec_space_name() + " device has " +
                      format_bytes(double(free.free)) + " free (" + free.source +
                      "): coarsen the grid or particles (e.g. a larger mpm.cell_size or sph.particle_radius), "
                      "shrink the domain, or use fewer threads (OpenMP keeps a copy of the MPM grid per thread)");
}

std::string plan_memory_text(const PlanMemory& need, const DeviceMemory& free) {
  std::string s = "memory: ~" + format_bytes(double(need.total)) + " estimated";
  if (!need.solvers.empty()) s += " (" + breakdown(need) + ")";
  if (free.known) s += "; " + format_bytes(double(free.free)) + " free (" + free.source + ")";
  else s += "; free memory unknown";
  return s + "\n";
}

nlohmann::json plan_memory_json(const PlanMemory& need, const DeviceMemory& free) {
  nlohmann::json j;
  j["estimated_bytes"] = need.total;
  j["solvers"] = nlohmann::json::array();
  for (const PlanMemory::Entry& e : need.solvers) {
    nlohmann::json js = {{"solver", e.solver}, {"estimated", e.estimated}, {"bytes", e.estimate.bytes}};
    if (!e.estimate.detail.empty()) js["detail"] = e.estimate.detail;
    j["solvers"].push_back(js);
  }
  if (free.known) {
    j["free_bytes"] = free.free;
    j["source"] = free.source;
  }
  j["fits"] = !free.known || need.total <= free.free;
  return j;
}

}  // namespace splatsim
