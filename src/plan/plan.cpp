#include "plan/plan.hpp"

#include <algorithm>
#include <sstream>

#include "backends/exec_space.hpp"

namespace splatsim {

const SolverPlan* Plan::find(const std::string& solver) const {
  for (const SolverPlan& s : solvers)
    if (s.solver == solver) return &s;
  return nullptr;
}

namespace {
std::string object_list(const Scene& scene, const std::vector<int>& objects) {
  std::string out;
  for (size_t k = 0; k < objects.size(); ++k) {
    if (k) out += ", ";
    out += "'" + scene.objects[size_t(objects[k])].name + "'";
  }
  return out;
}
}  // namespace

Plan make_plan(const Scene& scene, const SolverRegistry& registry, const CouplerRegistry& couplers) {
  Plan plan;
  const std::vector<std::string> known = registry.names();
  for (size_t i = 0; i < scene.objects.size(); ++i) {
    const ObjectSpec& o = scene.objects[i];
    if (!registry.find(o.solver)) {
      if (const NotBuiltSolver* nb = registry.not_built(o.solver))
        throw SceneError(o.solver_loc, "object[" + std::to_string(i) + "].solver", solver_not_built_message(*nb, known));
      std::string list;
      for (const std::string& n : known) list += (list.empty() ? "" : ", ") + n;
      throw SceneError(o.solver_loc, "object[" + std::to_string(i) + "].solver",
                       "unknown solver '" + o.solver + "' (this build has: " + list + ")");
    }
  }
  // Registry order for solvers, name order for objects: never the file's order.
  for (const std::string& name : known) {
    SolverPlan sp{name, {}, {}};
    for (size_t i = 0; i < scene.objects.size(); ++i)
      if (scene.objects[i].solver == name) sp.objects.push_back(static_cast<int>(i));
    if (sp.objects.empty()) continue;
    std::sort(sp.objects.begin(), sp.objects.end(),
              [&](int a, int b) { return scene.objects[size_t(a)].name < scene.objects[size_t(b)].name; });
    sp.effects = registry.find(name)->effects(scene, sp.objects);
    plan.solvers.push_back(std::move(sp));
  }
  for (size_t i = 0; i < plan.solvers.size(); ++i)
    for (size_t j = i + 1; j < plan.solvers.size(); ++j) {
      const SolverPlan& a = plan.solvers[i];
      const SolverPlan& b = plan.solvers[j];
      if (const CouplerInfo* c = couplers.find(a.solver, b.solver)) {
        plan.couplers.push_back({c->first, c->second, c->mechanism, c->slot, c->order, c});
        continue;
      }
      UncoupledPair u{a.solver, b.solver, a.objects, b.objects, ""};
      u.warning = "objects " + object_list(scene, a.objects) + " (" + a.solver + ") and " +
                  object_list(scene, b.objects) + " (" + b.solver + ") share the scene, but this build has no " +
                  a.solver + " <-> " + b.solver + " coupler: they will not interact";
      plan.warnings.push_back(u.warning);
      plan.uncoupled.push_back(std::move(u));
    }
  std::stable_sort(plan.couplers.begin(), plan.couplers.end(), [](const CouplerPlan& x, const CouplerPlan& y) {
    return std::make_pair(int(x.slot), x.order) < std::make_pair(int(y.slot), y.order);
  });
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
  for (const CouplerPlan& c : plan.couplers)
    os << "  " << c.first << " <-> " << c.second << ": " << c.mechanism << " (" << slot_name(c.slot) << ")\n";
  for (const std::string& w : plan.warnings) os << "warning: " << w << "\n";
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
    j["couplers"].push_back(
        {{"first", c.first}, {"second", c.second}, {"mechanism", c.mechanism}, {"slot", slot_name(c.slot)}});
  j["uncoupled"] = nlohmann::json::array();
  for (const UncoupledPair& u : plan.uncoupled) {
    nlohmann::json ju = {{"first", u.first}, {"second", u.second}, {"warning", u.warning}};
    ju["first_objects"] = nlohmann::json::array();
    ju["second_objects"] = nlohmann::json::array();
    for (int i : u.first_objects) ju["first_objects"].push_back(scene.objects[size_t(i)].name);
    for (int i : u.second_objects) ju["second_objects"].push_back(scene.objects[size_t(i)].name);
    j["uncoupled"].push_back(ju);
  }
  j["warnings"] = plan.warnings;
  return j;
}

}  // namespace splatsim
