#include "plan/plan.hpp"

#include <algorithm>
#include <sstream>

#include "backends/exec_space.hpp"

namespace splatsim {

namespace {
// SPEC section 6: the coupling mechanism for each unordered pair of solver kinds.
std::string coupling_mechanism(const std::string& a, const std::string& b) {
  auto is = [&](const char* x, const char* y) { return (a == x && b == y) || (a == y && b == x); };
  if (is("rigid", "mpm") || is("rigid", "sph")) return "sdf_impulse";
  if (is("rigid", "xpbd")) return "position_projection";
  if (is("mpm", "sph") || is("mpm", "xpbd")) return "grid_momentum_exchange";
  return "";
}
}  // namespace

const SolverPlan* Plan::find(const std::string& solver) const {
  for (const SolverPlan& s : solvers)
    if (s.solver == solver) return &s;
  return nullptr;
}

Plan make_plan(const Scene& scene, const SolverRegistry& registry) {
  Plan plan;
  for (size_t i = 0; i < scene.objects.size(); ++i) {
    const ObjectSpec& o = scene.objects[i];
    if (!registry.find(o.solver)) {
      std::string known;
      for (const std::string& n : registry.names()) known += (known.empty() ? "" : ", ") + n;
      throw SceneError(o.solver_loc, "object[" + std::to_string(i) + "].solver",
                       "unknown solver '" + o.solver + "' (this build has: " + known + ")");
    }
    auto it = std::find_if(plan.solvers.begin(), plan.solvers.end(),
                           [&](const SolverPlan& s) { return s.solver == o.solver; });
    if (it == plan.solvers.end()) {
      plan.solvers.push_back(SolverPlan{o.solver, {}, {}});
      it = plan.solvers.end() - 1;
    }
    it->objects.push_back(static_cast<int>(i));
  }
  for (SolverPlan& s : plan.solvers) s.effects = registry.find(s.solver)->effects(scene, s.objects);
  for (size_t i = 0; i < plan.solvers.size(); ++i)
    for (size_t j = i + 1; j < plan.solvers.size(); ++j) {
      const std::string m = coupling_mechanism(plan.solvers[i].solver, plan.solvers[j].solver);
      if (!m.empty()) plan.couplers.push_back({plan.solvers[i].solver, plan.solvers[j].solver, m});
    }
  return plan;
}

std::string plan_text(const Scene& scene, const Plan& plan, const Assets* assets) {
  std::ostringstream os;
  os << "scene: " << scene.path << "\n";
  if (assets && assets->splat)
    os << "splat: " << scene.splat.file << ": " << assets->splat->count << " Gaussians (SH degree "
       << assets->splat->sh_degree << "), " << assets->static_count() << " static\n";
  os << "backend: Kokkos " << exec_space_name() << "\n";
  os << "solvers (" << plan.solvers.size() << "):\n";
  for (const SolverPlan& s : plan.solvers) {
    os << "  " << s.solver << ": " << s.objects.size() << " object(s):";
    for (int i : s.objects) os << " " << scene.objects[static_cast<size_t>(i)].name;
    if (assets)
      for (int i : s.objects)
        if (scene.objects[size_t(i)].from_splat)
          os << "\n    " << scene.objects[size_t(i)].name << ": " << assets->object_gaussians[size_t(i)].size()
             << " Gaussians selected";
    os << "\n    effects:";
    for (const std::string& e : s.effects) os << " " << e;
    os << "\n";
  }
  os << "couplers (" << plan.couplers.size() << "):";
  if (plan.couplers.empty()) os << " none";
  os << "\n";
  for (const CouplerPlan& c : plan.couplers) os << "  " << c.first << " <-> " << c.second << ": " << c.mechanism << "\n";
  return os.str();
}

nlohmann::json plan_json(const Scene& scene, const Plan& plan, const Assets* assets) {
  nlohmann::json j;
  j["scene"] = scene.path;
  if (assets && assets->splat)
    j["splat"] = {{"file", scene.splat.file}, {"gaussians", assets->splat->count}, {"static", assets->static_count()}};
  j["backend"] = exec_space_name();
  j["solvers"] = nlohmann::json::array();
  for (const SolverPlan& s : plan.solvers) {
    nlohmann::json js;
    js["solver"] = s.solver;
    js["effects"] = s.effects;
    js["objects"] = nlohmann::json::array();
    for (int i : s.objects) {
      nlohmann::json jo = {{"name", scene.objects[static_cast<size_t>(i)].name}};
      if (assets && scene.objects[size_t(i)].from_splat) jo["gaussians"] = assets->object_gaussians[size_t(i)].size();
      js["objects"].push_back(jo);
    }
    j["solvers"].push_back(js);
  }
  j["couplers"] = nlohmann::json::array();
  for (const CouplerPlan& c : plan.couplers)
    j["couplers"].push_back({{"first", c.first}, {"second", c.second}, {"mechanism", c.mechanism}});
  return j;
}

}  // namespace splatsim
