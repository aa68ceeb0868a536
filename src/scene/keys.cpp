#include "scene/keys.hpp"

#include <stdexcept>

namespace splatsim {

const KeyRegistry& KeyRegistry::builtin() {
  static const KeyRegistry registry = [] {
    KeyRegistry r;
    register_builtin_scene_keys(r);
    return r;
  }();
  return registry;
}

void KeyRegistry::add_table(TableKeys t) {
  for (const TableKeys& e : tables_)
    if (e.table == t.table) throw std::logic_error("scene table registered twice: [" + t.table + "]");
  if (!t.parse) throw std::logic_error("scene table [" + t.table + "] registered without a parser");
  tables_.push_back(std::move(t));
}

void KeyRegistry::add_object(ObjectKeys o) {
  if (object(o.solver)) throw std::logic_error("object keys registered twice for solver " + o.solver);
  if (!o.parse) throw std::logic_error("object keys of solver " + o.solver + " registered without a parser");
  objects_.push_back(std::move(o));
}

void KeyRegistry::add_material(MaterialKeys m) {
  if (material(m.solver, m.model)) throw std::logic_error("material registered twice: " + m.solver + "/" + m.model);
  if (!m.parse) throw std::logic_error("material " + m.model + " registered without a parser");
  materials_.push_back(std::move(m));
}

const ObjectKeys* KeyRegistry::object(const std::string& solver) const {
  for (const ObjectKeys& o : objects_)
    if (o.solver == solver) return &o;
  return nullptr;
}

const MaterialKeys* KeyRegistry::material(const std::string& solver, const std::string& model) const {
  for (const MaterialKeys& m : materials_)
    if (m.solver == solver && m.model == model) return &m;
  return nullptr;
}

std::vector<std::string> KeyRegistry::materials(const std::string& solver) const {
  std::vector<std::string> out;
  for (const MaterialKeys& m : materials_)
    if (m.solver == solver) out.push_back(m.model);
  return out;
}

std::vector<std::string> KeyRegistry::solvers() const {
  std::vector<std::string> out;
  for (const ObjectKeys& o : objects_) out.push_back(o.solver);
  return out;
}

}  // namespace splatsim
