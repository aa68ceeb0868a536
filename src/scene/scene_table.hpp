#pragma once
// A read-only view of one table of a scene file, for the parsers of every key owner (the scene
// parser, solvers, MPM materials, couplers). It hides toml++ (only src/scene/*.cpp include it),
// and every accessor throws a SceneError naming the file, line and dotted key.
#include <cstdint>
#include <initializer_list>
#include <optional>
#include <string>
#include <vector>

#include "common/geometry.hpp"
#include "scene/scene.hpp"

namespace splatsim {

class SceneTable {
 public:
  // `node` is a toml::table; `path` its dotted key ("object[0].material"); `file` the scene file.
  SceneTable(const void* node, std::string path, std::string file);

  std::string key(const std::string& k) const;  // "object[0].material.density"
  const std::string& path() const { return path_; }
  const std::string& file() const { return file_; }
  SourceLoc loc() const;               // where the table starts
  SourceLoc loc(const char* k) const;  // where key k is, else where the table starts
  bool has(const char* k) const;
  bool is_table(const char* k) const;
  std::string type_of(const char* k) const;  // "string", "integer", "table", ... ("nothing" when absent)
  std::vector<std::string> keys() const;  // in file order

  [[noreturn]] void fail(const char* k, const std::string& what) const;
  void check(bool ok, const char* k, const std::string& what) const {
    if (!ok) fail(k, what);
  }
  // Every key of the table must be one of `allowed` ("unknown key (allowed: a, b, c)").
  void allow_only(const std::vector<std::string>& allowed) const;
  void allow_only(std::initializer_list<const char*> allowed) const;
  void required(const char* k) const;  // "missing required key", at the table

  std::optional<double> number(const char* k) const;  // finite; integers accepted
  double number(const char* k, double def) const { return number(k).value_or(def); }
  double required_number(const char* k) const;
  std::optional<std::int64_t> integer(const char* k) const;
  std::optional<std::string> string(const char* k) const;
  std::string required_string(const char* k) const;
  std::optional<bool> boolean(const char* k) const;
  std::optional<Vec3d> vec3(const char* k) const;  // exactly 3 finite numbers
  Vec3d required_vec3(const char* k) const;
  std::optional<SceneTable> table(const char* k) const;  // a sub-table; nullopt when absent
  // An array of tables ([[a.b]]); empty when absent. `what` names the form in the message.
  std::vector<SceneTable> tables(const char* k, const std::string& what) const;
  // One of `choices` (its index), or nullopt when absent.
  std::optional<int> choice(const char* k, std::initializer_list<const char*> choices) const;

  // `{ name = number, ... }` entries of sub-table k (finite numbers), in file order.
  struct NumberEntry {
    std::string name;
    double value = 0;
    SourceLoc loc;
    std::string key;  // dotted key of the entry
  };
  std::vector<NumberEntry> number_entries(const char* k, const std::string& unit_hint) const;

  // A path relative to the scene file's directory (absolute paths are kept).
  std::string resolve(const std::string& file) const;

  const void* raw() const { return t_; }  // the toml::table, for src/scene/*.cpp only

 private:
  const void* t_;  // const toml::table*
  std::string path_;
  std::string file_;
};

// Whether any [[object]] of the scene file names `solver` (objects without a `solver` key count
// for `default_solver`). The owned tables are parsed before the objects: a solver's table checks
// that only matter when it runs (its grid against the domain) ask this first.
bool objects_use_solver(const SceneTable& root, const std::string& solver, const std::string& default_solver);

// Shortest decimal form that reads back as the same double: 0.5, 1500, -9.81, 2.5e-07.
std::string fmt_number(double v);
std::string join_names(const std::vector<std::string>& names);

// Range checks: each returns the value, or throws naming the key and the range.
double positive(const SceneTable& t, const char* k, double v);                        // "must be > 0"
double in_closed(const SceneTable& t, const char* k, double v, double lo, double hi);  // "must be in [lo, hi]"

// Common [[object]] keys, for solvers whose objects take them in their own way (see
// ObjectKeys::standard_keys in scene/keys.hpp).
// The common [[object]] keys, in message order (a solver's allowed list starts with them).
const std::vector<std::string>& common_object_keys();
bool valid_object_name(const std::string& s);
void parse_object_shape(const SceneTable& t, Shape& s, bool rotation_allowed = false);  // shape, center, size, ...
Selection parse_object_selection(const SceneTable& t);                                   // select
void parse_object_fill(const SceneTable& t, FillSpec& f, double sample_spacing);          // [object.fill]
void parse_object_sampling(const SceneTable& t, ObjectSpec& o);                          // sample_spacing, seed
void parse_object_color(const SceneTable& t, ObjectSpec& o);                             // color, opacity

}  // namespace splatsim
