// SceneTable: the toml++-backed view of one scene-file table, and the common object-key parsers.
#include "scene/scene_table.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include <toml++/toml.h>

namespace splatsim {

namespace {

const char* type_name(const toml::node& n) {
  switch (n.type()) {
    case toml::node_type::string: return "string";
    case toml::node_type::integer: return "integer";
    case toml::node_type::floating_point: return "float";
    case toml::node_type::boolean: return "boolean";
    case toml::node_type::array: return "array";
    case toml::node_type::table: return "table";
    case toml::node_type::date: return "date";
    case toml::node_type::time: return "time";
    case toml::node_type::date_time: return "date-time";
    default: return "nothing";
  }
}

const toml::table& tbl(const void* t) { return *static_cast<const toml::table*>(t); }

}  // namespace

// Shortest decimal form that reads back as the same double: 0.5, 1500, -9.81, 2.5e-07.
std::string fmt_number(double v) {
  char buf[32];
  if (std::isfinite(v) && v == std::trunc(v) && std::abs(v) < 1e15) {
    std::snprintf(buf, sizeof buf, "%.0f", v);
    return buf;
  }
  for (int prec = 1; prec <= 17; ++prec) {
    std::snprintf(buf, sizeof buf, "%.*g", prec, v);
    if (std::strtod(buf, nullptr) == v || std::isnan(v)) break;
  }
  return buf;
}

std::string join_names(const std::vector<std::string>& names) {
  std::string s;
  for (const std::string& n : names) s += (s.empty() ? "" : ", ") + n;
  return s;
}

SceneTable::SceneTable(const void* node, std::string path, std::string file)
    : t_(node), path_(std::move(path)), file_(std::move(file)) {}

std::string SceneTable::key(const std::string& k) const { return path_.empty() ? k : path_ + "." + k; }

namespace {
SourceLoc at(const std::string& file, const toml::source_region& r) {
  return {file, static_cast<int>(r.begin.line), static_cast<int>(r.begin.column)};
}
}  // namespace

SourceLoc SceneTable::loc() const { return at(file_, tbl(t_).source()); }
SourceLoc SceneTable::loc(const char* k) const {
  const toml::node* n = tbl(t_).get(k);
  return n ? at(file_, n->source()) : loc();
}
bool SceneTable::has(const char* k) const { return tbl(t_).contains(k); }
bool SceneTable::is_table(const char* k) const {
  const toml::node* n = tbl(t_).get(k);
  return n && n->is_table();
}
std::string SceneTable::type_of(const char* k) const {
  const toml::node* n = tbl(t_).get(k);
  return n ? type_name(*n) : "nothing";
}
std::vector<std::string> SceneTable::keys() const {
  std::vector<std::string> out;
  for (auto&& [k, v] : tbl(t_)) out.emplace_back(k.str());
  return out;
}

void SceneTable::fail(const char* k, const std::string& what) const { throw SceneError(loc(k), key(k), what); }

void SceneTable::allow_only(const std::vector<std::string>& allowed) const {
  for (auto&& [k, v] : tbl(t_)) {
    if (std::find(allowed.begin(), allowed.end(), k.str()) == allowed.end())
      throw SceneError(at(file_, k.source()), key(std::string(k.str())),
                       "unknown key (allowed: " + join_names(allowed) + ")");
  }
}
void SceneTable::allow_only(std::initializer_list<const char*> allowed) const {
  allow_only(std::vector<std::string>(allowed.begin(), allowed.end()));
}

void SceneTable::required(const char* k) const {
  if (!tbl(t_).get(k)) throw SceneError(loc(), key(k), "missing required key");
}

std::optional<double> SceneTable::number(const char* k) const {
  const toml::node* n = tbl(t_).get(k);
  if (!n) return std::nullopt;
  if (!n->is_number()) fail(k, std::string("expected a number, got ") + type_name(*n));
  const double v = n->value<double>().value();
  check(std::isfinite(v), k, "must be finite, got " + fmt_number(v));
  return v;
}
double SceneTable::required_number(const char* k) const {
  required(k);
  return *number(k);
}

std::optional<std::int64_t> SceneTable::integer(const char* k) const {
  const toml::node* n = tbl(t_).get(k);
  if (!n) return std::nullopt;
  if (!n->is_integer()) fail(k, std::string("expected an integer, got ") + type_name(*n));
  return n->as_integer()->get();
}

std::optional<std::string> SceneTable::string(const char* k) const {
  const toml::node* n = tbl(t_).get(k);
  if (!n) return std::nullopt;
  if (!n->is_string()) fail(k, std::string("expected a string, got ") + type_name(*n));
  return n->as_string()->get();
}
std::string SceneTable::required_string(const char* k) const {
  required(k);
  return *string(k);
}

std::optional<bool> SceneTable::boolean(const char* k) const {
  const toml::node* n = tbl(t_).get(k);
  if (!n) return std::nullopt;
  if (!n->is_boolean()) fail(k, std::string("expected a boolean, got ") + type_name(*n));
  return n->as_boolean()->get();
}

std::optional<Vec3d> SceneTable::vec3(const char* k) const {
  const toml::node* n = tbl(t_).get(k);
  if (!n) return std::nullopt;
  const toml::array* a = n->as_array();
  if (!a) fail(k, std::string("expected an array of 3 numbers, got ") + type_name(*n));
  check(a->size() == 3, k, "expected an array of 3 numbers, got " + std::to_string(a->size()) + " element(s)");
  Vec3d out{};
  for (int i = 0; i < 3; ++i) {
    const toml::node& e = *a->get(i);
    const std::string idx = "element " + std::to_string(i);
    if (!e.is_number())
      throw SceneError(at(file_, e.source()), key(k), "expected an array of 3 numbers, " + idx + " is a " + type_name(e));
    out[i] = e.value<double>().value();
    if (!std::isfinite(out[i])) throw SceneError(at(file_, e.source()), key(k), idx + " must be finite, got " + fmt_number(out[i]));
  }
  return out;
}
Vec3d SceneTable::required_vec3(const char* k) const {
  required(k);
  return *vec3(k);
}

std::optional<SceneTable> SceneTable::table(const char* k) const {
  const toml::node* n = tbl(t_).get(k);
  if (!n) return std::nullopt;
  if (!n->is_table()) fail(k, std::string("expected a table, got ") + type_name(*n));
  return SceneTable(n->as_table(), key(k), file_);
}

std::vector<SceneTable> SceneTable::tables(const char* k, const std::string& what) const {
  std::vector<SceneTable> out;
  const toml::node* n = tbl(t_).get(k);
  if (!n) return out;
  if (!n->is_array_of_tables()) fail(k, "expected an array of tables (" + what + "), got " + type_name(*n));
  const toml::array& arr = *n->as_array();
  for (std::size_t i = 0; i < arr.size(); ++i)
    out.emplace_back(arr.get(i)->as_table(), key(k) + "[" + std::to_string(i) + "]", file_);
  return out;
}

std::optional<int> SceneTable::choice(const char* k, std::initializer_list<const char*> choices) const {
  const auto s = string(k);
  if (!s) return std::nullopt;
  int i = 0;
  for (const char* c : choices) {
    if (*s == c) return i;
    ++i;
  }
  fail(k, "must be one of " + join_names(std::vector<std::string>(choices.begin(), choices.end())) + ", got \"" + *s + "\"");
}

std::vector<SceneTable::NumberEntry> SceneTable::number_entries(const char* k, const std::string& unit_hint) const {
  std::vector<NumberEntry> out;
  const auto sub = table(k);
  if (!sub) return out;
  for (auto&& [name, node] : tbl(sub->t_)) {
    const SourceLoc where = at(file_, name.source());
    const std::string dotted = sub->key(std::string(name.str()));
    if (!node.is_number())
      throw SceneError(where, dotted, "expected a number" + unit_hint + ", got " + type_name(node));
    const double v = node.value<double>().value();
    if (!std::isfinite(v)) throw SceneError(where, dotted, "must be finite, got " + fmt_number(v));
    out.push_back({std::string(name.str()), v, where, dotted});
  }
  return out;
}

// Relative to the scene file's directory, so a scene runs from any working directory.
std::string SceneTable::resolve(const std::string& file) const {
  const std::filesystem::path fp(file);
  return fp.is_absolute() ? file : (std::filesystem::path(file_).parent_path() / fp).lexically_normal().string();
}

double positive(const SceneTable& t, const char* k, double v) {
  t.check(v > 0, k, "must be > 0, got " + fmt_number(v));
  return v;
}
double in_closed(const SceneTable& t, const char* k, double v, double lo, double hi) {
  t.check(v >= lo && v <= hi, k, "must be in [" + fmt_number(lo) + ", " + fmt_number(hi) + "], got " + fmt_number(v));
  return v;
}

bool valid_object_name(const std::string& s) {
  return !s.empty() && std::all_of(s.begin(), s.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '.' || c == '-';
  });
}

namespace {
std::string join(const std::vector<const char*>& names) {
  return join_names(std::vector<std::string>(names.begin(), names.end()));
}

void parse_mesh_keys(const SceneTable& t, Shape& s) {
  s.file = t.resolve(t.required_string("file"));
  s.scale = positive(t, "scale", t.number("scale", 1.0));
  s.rotation_deg = t.vec3("rotation").value_or(s.rotation_deg);
}

}  // namespace

void parse_object_shape(const SceneTable& t, Shape& s, bool rotation_allowed) {
  t.required("shape");
  s.kind = ShapeKind(*t.choice("shape", {"box", "sphere", "cylinder", "mesh"}));
  const char* shape_name[] = {"box", "sphere", "cylinder", "mesh"};
  const char* name = shape_name[int(s.kind)];
  // Which of the shape keys this shape takes.
  const std::vector<std::vector<const char*>> takes = {
      {"size"}, {"radius"}, {"radius", "height", "axis"}, {"file", "scale", "rotation"}};
  const auto& mine = takes[int(s.kind)];
  for (const char* k : {"size", "radius", "height", "axis", "file", "scale", "rotation"}) {
    if (rotation_allowed && std::string_view(k) == "rotation") continue;
    const bool belongs = std::any_of(mine.begin(), mine.end(),
                                     [&](const char* m) { return std::string_view(k) == m; });
    if (t.has(k) && !belongs)
      t.fail(k, std::string("not allowed for shape \"") + name + "\" (" + name + " takes: " +
                    join(mine) + ")");
  }
  s.center = t.required_vec3("center");
  switch (s.kind) {
    case ShapeKind::Box:
      s.size = t.required_vec3("size");
      for (double e : s.size)
        t.check(e > 0, "size", "every edge must be > 0, got " + fmt_number(e));
      break;
    case ShapeKind::Cylinder:
      s.height = positive(t, "height", t.required_number("height"));
      s.axis = t.choice("axis", {"x", "y", "z"}).value_or(2);
      [[fallthrough]];
    case ShapeKind::Sphere:
      s.radius = positive(t, "radius", t.required_number("radius"));
      break;
    case ShapeKind::Mesh:
      parse_mesh_keys(t, s);  // centre: where the mesh's bounding-box centre is placed
      break;
    default:
      break;
  }
}

namespace {
// One [object.select] region: a primitive of the selection vocabulary.
Selection parse_selection_part(const SceneTable& t) {
  t.allow_only({"shape", "center", "size", "rotation", "radius", "height", "axis"});
  t.required("shape");
  const int kind = *t.choice("shape", {"box", "oriented_box", "sphere", "cylinder"});
  const char* names[] = {"box", "oriented_box", "sphere", "cylinder"};
  const std::vector<std::vector<const char*>> takes = {
      {"size"}, {"size", "rotation"}, {"radius"}, {"radius", "height", "axis"}};
  for (const char* k : {"size", "rotation", "radius", "height", "axis"}) {
    const auto& mine = takes[size_t(kind)];
    const bool belongs = std::any_of(mine.begin(), mine.end(), [&](const char* m) { return std::string_view(k) == m; });
    if (t.has(k) && !belongs)
      t.fail(k, std::string("not allowed for shape \"") + names[kind] + "\" (it takes: " + join(mine) + ")");
  }
  const Vec3d c = t.required_vec3("center");
  auto edges = [&]() {
    const Vec3d e = t.required_vec3("size");
    for (double v : e) t.check(v > 0, "size", "every edge must be > 0, got " + fmt_number(v));
    return e;
  };
  switch (kind) {
    case 0: return Selection::box(c, edges());
    case 1: {
      const Vec3d e = edges();
      return Selection::oriented_box(c, e, t.vec3("rotation").value_or(Vec3d{0, 0, 0}));
    }
    case 2: return Selection::sphere(c, positive(t, "radius", t.required_number("radius")));
    default: {
      const double r = positive(t, "radius", t.required_number("radius"));
      const double h = positive(t, "height", t.required_number("height"));
      return Selection::cylinder(c, r, h, t.choice("axis", {"x", "y", "z"}).value_or(2));
    }
  }
}

}  // namespace

// `select` is one table or an array of tables (their union).
Selection parse_object_selection(const SceneTable& t) {
  t.required("select");
  const toml::node& n = *tbl(t.raw()).get("select");
  if (n.is_table()) return parse_selection_part(*t.table("select"));
  if (!n.is_array_of_tables() || n.as_array()->empty())
    t.fail("select", std::string("expected a table or an array of tables ([[object.select]]), got ") + type_name(n));
  std::vector<Selection> parts;
  const toml::array& arr = *n.as_array();
  for (std::size_t i = 0; i < arr.size(); ++i)
    parts.push_back(parse_selection_part(SceneTable(arr.get(i)->as_table(), t.key("select") + "[" + std::to_string(i) + "]", t.file())));
  return parts.size() == 1 ? parts[0] : Selection::union_of(std::move(parts));
}

void parse_object_fill(const SceneTable& t, FillSpec& f, double sample_spacing) {
  t.allow_only({"threshold", "interior_gaussians", "ghost_spacing"});
  f.threshold = positive(t, "threshold", t.number("threshold", f.threshold));
  f.interior_gaussians = t.boolean("interior_gaussians").value_or(f.interior_gaussians);
  f.ghost_spacing = t.number("ghost_spacing", f.ghost_spacing);
  t.check(f.ghost_spacing == 0 || (f.ghost_spacing >= 0.1 && f.ghost_spacing < sample_spacing), "ghost_spacing",
          "must be 0 (no ghosts) or in [0.1, sample_spacing = " + fmt_number(sample_spacing) + "), got " + fmt_number(f.ghost_spacing));
}

void parse_object_sampling(const SceneTable& t, ObjectSpec& o) {
  o.sample_spacing = in_closed(t, "sample_spacing", t.number("sample_spacing", o.sample_spacing), 0.25, 2);
  const std::int64_t seed = t.integer("seed").value_or(std::int64_t(o.seed));
  t.check(seed >= 0, "seed", "must be an integer >= 0, got " + std::to_string(seed));
  o.seed = static_cast<std::uint64_t>(seed);
}

void parse_object_color(const SceneTable& t, ObjectSpec& o) {
  o.color = t.vec3("color").value_or(o.color);
  for (double c : o.color) t.check(c >= 0 && c <= 1, "color", "every component must be in [0, 1], got " + fmt_number(c));
  o.opacity = t.number("opacity", o.opacity);
  t.check(o.opacity > 0 && o.opacity < 1, "opacity", "must be in (0, 1), got " + fmt_number(o.opacity));
}

bool objects_use_solver(const SceneTable& root, const std::string& solver, const std::string& default_solver) {
  if (root.type_of("object") != "array") return false;  // a malformed [[object]] is reported with the objects
  for (const SceneTable& o : root.tables("object", "[[object]]"))
    if (o.type_of("solver") == "string" ? *o.string("solver") == solver : default_solver == solver) return true;
  return false;
}

}  // namespace splatsim
