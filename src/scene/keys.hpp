#pragma once
// Who owns which scene keys. The scene parser knows only the common keys ([simulation],
// [domain], [output], [splat], [[collider]], and an object's name, solver, shape or selection,
// fill, velocity, colour, opacity, sampling); everything else is registered here by its owner:
//   - a solver: its table ([mpm], [rigid], ...) and its object keys (solver = "<name>"),
//   - an MPM material: its [object.material] keys (model = "<name>"),
//   - a coupler: its table ([coupling.<mechanism>]).
// Each owner parses its keys into its own struct, stored type-erased in the Scene (Params);
// typed accessors live in the owner's folder (e.g. mpm_settings(scene) in src/solvers/mpm/).
// So a new solver, material or coupler registers keys without editing src/scene/.
#include <functional>
#include <memory>
#include <string>
#include <typeinfo>
#include <vector>

#include "scene/not_built.hpp"
#include "scene/scene.hpp"

namespace splatsim {

class SceneTable;
class KeyRegistry;

// A table [a] or [a.b] owned by a solver or coupler.
struct TableKeys {
  std::string table;   // dotted path: "mpm", "coupling.sdf_impulse"
  std::string owner;   // for messages and docs: "solver mpm", "coupler sdf_impulse"
  std::vector<std::string> keys;  // every key it takes (allowed list, docs check)
  std::string doc_section;        // text of the docs/scene-format.md heading that documents the keys
  // `own` is null when the file has no such table (defaults). `root` gives access to the other
  // tables for cross-checks (e.g. [mpm] against [domain]); `scene` holds what is parsed so far
  // (simulation, domain, output, splat).
  std::function<Params(const SceneTable* own, const SceneTable& root, const Scene& scene)> parse;
};

// The keys of an [[object]] with solver = "<solver>".
struct ObjectKeys {
  std::string solver;
  std::vector<std::string> keys;  // every key its objects take, the common ones included, in message order
  std::string doc_section;        // heading in docs/scene-format.md of its own keys
  std::vector<std::string> own_keys;  // the keys documented there (not the common ones)
  // true: before `parse`, the parser reads the common keys the standard way (shape or select,
  // fill, velocity, color, opacity, sample_spacing, seed). false: `parse` reads them itself,
  // with the helpers of scene/scene_table.hpp.
  bool standard_keys = true;
  // true: a shape object must start inside [domain] (MPM grids); false: anywhere (rigid bodies).
  bool inside_domain = true;
  // Returns the solver's per-object block (ObjectSpec::params); may also set common fields.
  std::function<Params(const SceneTable& object, ObjectSpec& o, const KeyRegistry& keys)> parse;
};

// The keys of an [object.material] with model = "<model>" for objects of `solver`.
struct MaterialKeys {
  std::string solver;  // "mpm"
  std::string model;   // "fixed_corotated"
  std::vector<std::string> keys;  // its own keys (besides `model` and `density`)
  std::string doc_section;
  std::function<Params(const SceneTable& material)> parse;
};

class KeyRegistry {
 public:
  // Every owner compiled into this build (filled by register_builtin_scene_keys).
  static const KeyRegistry& builtin();

  void add_table(TableKeys t);
  void add_object(ObjectKeys o);
  void add_material(MaterialKeys m);

  const ObjectKeys* object(const std::string& solver) const;
  const MaterialKeys* material(const std::string& solver, const std::string& model) const;
  std::vector<std::string> materials(const std::string& solver) const;  // model names, registration order
  std::vector<std::string> solvers() const;
  // Solvers this build left out: an object naming one gets the CMake option that builds it.
  void add_not_built(NotBuiltSolver s) { not_built_.push_back(std::move(s)); }
  const NotBuiltSolver* not_built(const std::string& solver) const { return find_not_built(not_built_, solver); }
  const std::vector<NotBuiltSolver>& not_built_solvers() const { return not_built_; }
  const std::vector<TableKeys>& tables() const { return tables_; }
  const std::vector<ObjectKeys>& objects() const { return objects_; }
  const std::vector<MaterialKeys>& all_materials() const { return materials_; }

 private:
  std::vector<TableKeys> tables_;
  std::vector<ObjectKeys> objects_;
  std::vector<MaterialKeys> materials_;
  std::vector<NotBuiltSolver> not_built_;
};

// Defined in src/solvers/registry.cpp: every compiled solver's, material's and coupler's keys.
void register_builtin_scene_keys(KeyRegistry& keys);

Scene parse_scene(const std::string& toml_text, const std::string& path_for_messages, const KeyRegistry& keys);

}  // namespace splatsim
