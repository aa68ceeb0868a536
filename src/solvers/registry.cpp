#include "solvers/registry.hpp"

#include <stdexcept>

namespace splatsim {

const SolverRegistry& SolverRegistry::builtin() {
  static const SolverRegistry registry = [] {
    SolverRegistry r;
    register_mpm_solver(r);
    register_rigid_solver(r);
    return r;
  }();
  return registry;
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
