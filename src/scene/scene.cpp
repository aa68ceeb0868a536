// Scene file parsing and validation (format: docs/scene-format.md).
#include "scene/scene.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <limits>
#include <map>
#include <optional>
#include <sstream>

#include <toml++/toml.h>

namespace splatsim {

namespace {

// The constitutive models a [object.material] may name. Add new models here only.
constexpr const char* kMaterialModels[] = {"fixed_corotated"};

std::string format_error(const SourceLoc& loc, const std::string& key, const std::string& what) {
  std::string s = loc.file + ":" + std::to_string(loc.line) + ":" + std::to_string(loc.column) + ": ";
  if (!key.empty()) s += key + ": ";
  return s + what;
}

// Shortest decimal form that reads back as the same double: 0.5, 1500, -9.81, 2.5e-07.
std::string fmt(double v) {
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

template <class Names>
std::string join(const Names& names) {
  std::string s;
  for (const char* n : names) s += (s.empty() ? "" : ", ") + std::string(n);
  return s;
}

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

// One TOML table plus its key path ("object[0].material") for messages.
class Table {
 public:
  Table(const toml::table& t, std::string path, const std::string& file)
      : t_(t), path_(std::move(path)), file_(file) {}

  std::string key(const std::string& k) const { return path_.empty() ? k : path_ + "." + k; }
  SourceLoc loc() const { return at(t_.source()); }
  SourceLoc loc(const char* k) const {
    const toml::node* n = t_.get(k);
    return n ? at(n->source()) : loc();
  }
  SourceLoc at(const toml::source_region& r) const {
    return {file_, static_cast<int>(r.begin.line), static_cast<int>(r.begin.column)};
  }
  bool has(const char* k) const { return t_.contains(k); }
  const toml::table& raw() const { return t_; }
  const std::string& file() const { return file_; }

  [[noreturn]] void fail(const char* k, const std::string& what) const {
    throw SceneError(loc(k), key(k), what);
  }
  void check(bool ok, const char* k, const std::string& what) const {
    if (!ok) fail(k, what);
  }

  // Every key in the table must be one of `allowed`.
  void allow_only(std::initializer_list<const char*> allowed) const {
    for (auto&& [k, v] : t_) {
      const bool known = std::any_of(allowed.begin(), allowed.end(),
                                     [&](const char* a) { return k.str() == a; });
      if (!known)
        throw SceneError(at(k.source()), key(std::string(k.str())),
                         "unknown key (allowed: " + join(allowed) + ")");
    }
  }

  const toml::node& required(const char* k) const {
    const toml::node* n = t_.get(k);
    if (!n) throw SceneError(loc(), key(k), "missing required key");
    return *n;
  }

  std::optional<double> number(const char* k) const {
    const toml::node* n = t_.get(k);
    if (!n) return std::nullopt;
    if (!n->is_number()) fail(k, std::string("expected a number, got ") + type_name(*n));
    const double v = n->value<double>().value();
    check(std::isfinite(v), k, "must be finite, got " + fmt(v));
    return v;
  }
  double number(const char* k, double def) const { return number(k).value_or(def); }
  double required_number(const char* k) const {
    required(k);
    return *number(k);
  }

  std::optional<std::int64_t> integer(const char* k) const {
    const toml::node* n = t_.get(k);
    if (!n) return std::nullopt;
    if (!n->is_integer()) fail(k, std::string("expected an integer, got ") + type_name(*n));
    return n->as_integer()->get();
  }

  std::optional<std::string> string(const char* k) const {
    const toml::node* n = t_.get(k);
    if (!n) return std::nullopt;
    if (!n->is_string()) fail(k, std::string("expected a string, got ") + type_name(*n));
    return n->as_string()->get();
  }
  std::string required_string(const char* k) const {
    required(k);
    return *string(k);
  }

  std::optional<bool> boolean(const char* k) const {
    const toml::node* n = t_.get(k);
    if (!n) return std::nullopt;
    if (!n->is_boolean()) fail(k, std::string("expected a boolean, got ") + type_name(*n));
    return n->as_boolean()->get();
  }

  // An array of exactly 3 finite numbers.
  std::optional<Vec3d> vec3(const char* k) const {
    const toml::node* n = t_.get(k);
    if (!n) return std::nullopt;
    const toml::array* a = n->as_array();
    if (!a) fail(k, std::string("expected an array of 3 numbers, got ") + type_name(*n));
    check(a->size() == 3, k,
          "expected an array of 3 numbers, got " + std::to_string(a->size()) + " element(s)");
    Vec3d out{};
    for (int i = 0; i < 3; ++i) {
      const toml::node& e = *a->get(i);
      const std::string idx = "element " + std::to_string(i);
      if (!e.is_number())
        throw SceneError(at(e.source()), key(k),
                         "expected an array of 3 numbers, " + idx + " is a " + type_name(e));
      out[i] = e.value<double>().value();
      if (!std::isfinite(out[i]))
        throw SceneError(at(e.source()), key(k), idx + " must be finite, got " + fmt(out[i]));
    }
    return out;
  }
  Vec3d required_vec3(const char* k) const {
    required(k);
    return *vec3(k);
  }

  // A sub-table; `std::nullopt` when absent.
  std::optional<Table> table(const char* k) const {
    const toml::node* n = t_.get(k);
    if (!n) return std::nullopt;
    if (!n->is_table()) fail(k, std::string("expected a table, got ") + type_name(*n));
    return Table(*n->as_table(), key(k), file_);
  }

  // One of `choices` (index returned).
  std::optional<int> choice(const char* k, std::initializer_list<const char*> choices) const {
    const auto s = string(k);
    if (!s) return std::nullopt;
    int i = 0;
    for (const char* c : choices) {
      if (*s == c) return i;
      ++i;
    }
    fail(k, "must be one of " + join(choices) + ", got \"" + *s + "\"");
  }

 private:
  const toml::table& t_;
  std::string path_;
  const std::string& file_;
};

// Range checks: each returns the value, or throws naming the key and the range.
double positive(const Table& t, const char* k, double v) {
  t.check(v > 0, k, "must be > 0, got " + fmt(v));
  return v;
}
double in_closed(const Table& t, const char* k, double v, double lo, double hi) {
  t.check(v >= lo && v <= hi, k, "must be in [" + fmt(lo) + ", " + fmt(hi) + "], got " + fmt(v));
  return v;
}

void parse_simulation(const Table& t, Simulation& s) {
  t.allow_only({"duration", "fps", "max_dt", "cfl", "gravity"});
  s.duration = positive(t, "duration", t.number("duration", s.duration));
  s.fps = positive(t, "fps", t.number("fps", s.fps));
  s.max_dt = positive(t, "max_dt", t.number("max_dt", s.max_dt));
  s.cfl = t.number("cfl", s.cfl);
  t.check(s.cfl > 0 && s.cfl <= 1, "cfl", "must be in (0, 1], got " + fmt(s.cfl));
  s.gravity = t.vec3("gravity").value_or(s.gravity);
}

void parse_domain(const Table& t, Domain& d) {
  t.allow_only({"min", "max", "boundary", "friction"});
  d.min = t.vec3("min").value_or(d.min);
  d.max = t.vec3("max").value_or(d.max);
  for (int a = 0; a < 3; ++a)
    t.check(d.max[a] > d.min[a], "max",
            std::string("must exceed domain.min on every axis, got ") + "xyz"[a] + " max " +
                fmt(d.max[a]) + " <= min " + fmt(d.min[a]));
  if (auto b = t.choice("boundary", {"sticky", "slip", "friction"})) d.boundary = WallKind(*b);
  if (t.has("friction")) {
    t.check(d.boundary == WallKind::Friction, "friction",
            "only allowed when domain.boundary = \"friction\"");
    d.friction = *t.number("friction");
    t.check(d.friction >= 0, "friction", "must be >= 0, got " + fmt(d.friction));
  }
}

void parse_output(const Table& t, OutputSpec& o) {
  t.allow_only({"dir", "ply", "hdf5", "every"});
  o.dir = t.string("dir").value_or(o.dir);
  o.ply = t.boolean("ply").value_or(o.ply);
  o.hdf5 = t.boolean("hdf5").value_or(o.hdf5);
  const std::int64_t every = t.integer("every").value_or(o.every);
  t.check(every >= 1 && every <= std::numeric_limits<int>::max(), "every",
          "must be an integer >= 1, got " + std::to_string(every));
  o.every = static_cast<int>(every);
}

void parse_material(const Table& t, Material& m) {
  t.allow_only({"model", "density", "youngs_modulus", "poisson_ratio"});
  if (auto model = t.string("model")) {
    const bool known = std::any_of(std::begin(kMaterialModels), std::end(kMaterialModels),
                                   [&](const char* k) { return *model == k; });
    t.check(known, "model", "must be one of " + join(kMaterialModels) + ", got \"" + *model + "\"");
    m.model = *model;
  }
  m.density = positive(t, "density", t.required_number("density"));
  m.youngs_modulus = positive(t, "youngs_modulus", t.required_number("youngs_modulus"));
  m.poisson_ratio = t.required_number("poisson_ratio");
  t.check(m.poisson_ratio > -1 && m.poisson_ratio < 0.5, "poisson_ratio",
          "must be in (-1, 0.5), got " + fmt(m.poisson_ratio));
}

bool valid_name(const std::string& s) {
  return !s.empty() && std::all_of(s.begin(), s.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '.' || c == '-';
  });
}

// A path relative to the scene file's directory, so a scene runs from any working directory.
std::string resolve_path(const std::string& scene_path, const std::string& file) {
  const std::filesystem::path fp(file);
  return fp.is_absolute() ? file : (std::filesystem::path(scene_path).parent_path() / fp).lexically_normal().string();
}

void parse_mesh_keys(const Table& t, Shape& s) {
  s.file = resolve_path(t.file(), t.required_string("file"));
  s.scale = positive(t, "scale", t.number("scale", 1.0));
  s.rotation_deg = t.vec3("rotation").value_or(s.rotation_deg);
}

void parse_shape(const Table& t, Shape& s, bool rotation_allowed = false) {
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
        t.check(e > 0, "size", "every edge must be > 0, got " + fmt(e));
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

ColliderSpec parse_collider(const Table& t) {
  t.allow_only({"name", "shape", "center", "size", "radius", "height", "normal", "file", "scale", "rotation",
                "boundary", "friction", "resolution"});
  ColliderSpec c;
  c.loc = t.loc();
  c.name = t.required_string("name");
  t.required("shape");
  const int kind = *t.choice("shape", {"mesh", "plane", "box", "sphere", "cylinder", "capsule"});
  const ShapeKind kinds[] = {ShapeKind::Mesh, ShapeKind::Plane, ShapeKind::Box, ShapeKind::Sphere, ShapeKind::Cylinder, ShapeKind::Capsule};
  Shape& s = c.shape;
  s.kind = kinds[kind];
  const std::vector<std::vector<const char*>> takes = {{"file", "scale"}, {"normal"}, {"size"}, {"radius"},
                                                       {"radius", "height"}, {"radius", "height"}};
  for (const char* k : {"size", "radius", "height", "normal", "file", "scale"}) {
    const auto& mine = takes[size_t(kind)];
    if (t.has(k) && std::none_of(mine.begin(), mine.end(), [&](const char* m) { return std::string_view(k) == m; }))
      t.fail(k, std::string("not allowed for collider shape \"") + *t.string("shape") + "\" (it takes: " + join(mine) + ")");
  }
  s.center = t.required_vec3("center");
  s.rotation_deg = t.vec3("rotation").value_or(s.rotation_deg);
  switch (s.kind) {
    case ShapeKind::Mesh:
      s.file = resolve_path(t.file(), t.required_string("file"));
      s.scale = positive(t, "scale", t.number("scale", 1.0));
      break;
    case ShapeKind::Plane: {
      s.normal = t.vec3("normal").value_or(s.normal);
      const double n = std::sqrt(s.normal[0] * s.normal[0] + s.normal[1] * s.normal[1] + s.normal[2] * s.normal[2]);
      t.check(n > 0, "normal", "must not be the zero vector");
      for (double& v : s.normal) v /= n;
      break;
    }
    case ShapeKind::Box:
      s.size = t.required_vec3("size");
      for (double e : s.size) t.check(e > 0, "size", "every edge must be > 0, got " + fmt(e));
      break;
    case ShapeKind::Sphere:
      s.radius = positive(t, "radius", t.required_number("radius"));
      break;
    default:  // cylinder, capsule: along the body z axis
      s.radius = positive(t, "radius", t.required_number("radius"));
      s.height = positive(t, "height", t.required_number("height"));
      break;
  }
  if (auto b = t.choice("boundary", {"sticky", "slip", "friction"})) c.boundary = WallKind(*b);
  if (t.has("friction")) {
    t.check(c.boundary == WallKind::Friction, "friction", "only allowed when boundary = \"friction\"");
    c.friction = *t.number("friction");
    t.check(c.friction >= 0, "friction", "must be >= 0, got " + fmt(c.friction));
  }
  const std::int64_t res = t.integer("resolution").value_or(64);
  t.check(res >= 8 && res <= 512, "resolution", "must be an integer in [8, 512], got " + std::to_string(res));
  c.resolution = static_cast<int>(res);
  return c;
}

// One [object.select] region: a primitive of the selection vocabulary.
Selection parse_selection_part(const Table& t) {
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
    for (double v : e) t.check(v > 0, "size", "every edge must be > 0, got " + fmt(v));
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

// `select` is one table or an array of tables (their union).
Selection parse_selection(const Table& t) {
  const toml::node& n = t.required("select");
  if (n.is_table()) return parse_selection_part(*t.table("select"));
  if (!n.is_array_of_tables() || n.as_array()->empty())
    t.fail("select", std::string("expected a table or an array of tables ([[object.select]]), got ") + type_name(n));
  std::vector<Selection> parts;
  const toml::array& arr = *n.as_array();
  for (std::size_t i = 0; i < arr.size(); ++i)
    parts.push_back(parse_selection_part(Table(*arr.get(i)->as_table(), t.key("select") + "[" + std::to_string(i) + "]", t.file())));
  return parts.size() == 1 ? parts[0] : Selection::union_of(std::move(parts));
}

void parse_fill(const Table& t, FillSpec& f, double sample_spacing) {
  t.allow_only({"threshold", "interior_gaussians", "ghost_spacing"});
  f.threshold = positive(t, "threshold", t.number("threshold", f.threshold));
  f.interior_gaussians = t.boolean("interior_gaussians").value_or(f.interior_gaussians);
  f.ghost_spacing = t.number("ghost_spacing", f.ghost_spacing);
  t.check(f.ghost_spacing == 0 || (f.ghost_spacing >= 0.1 && f.ghost_spacing < sample_spacing), "ghost_spacing",
          "must be 0 (no ghosts) or in [0.1, sample_spacing = " + fmt(sample_spacing) + "), got " + fmt(f.ghost_spacing));
}

// `{ joint = value, ... }`: finite numbers keyed by joint name.
std::vector<JointValue> parse_joint_values(const Table& t, const char* k) {
  const auto sub = t.table(k);
  std::vector<JointValue> out;
  if (!sub) return out;
  for (auto&& [name, node] : sub->raw()) {
    const SourceLoc at = sub->at(name.source());
    const std::string key = sub->key(std::string(name.str()));
    if (!node.is_number()) throw SceneError(at, key, std::string("expected a number (rad or m), got ") + type_name(node));
    const double v = node.value<double>().value();
    if (!std::isfinite(v)) throw SceneError(at, key, "must be finite, got " + fmt(v));
    out.push_back({std::string(name.str()), v, at});
  }
  return out;
}

// kp / kd: one number for every joint, or a table per joint.
void parse_gain(const Table& t, const char* k, double& all, std::vector<JointValue>& per) {
  if (!t.has(k)) return;
  if (t.raw().get(k)->is_table()) {
    per = parse_joint_values(t, k);
    for (const JointValue& j : per)
      if (j.value < 0) throw SceneError(j.loc, t.key(k) + "." + j.joint, "must be >= 0, got " + fmt(j.value));
  } else {
    all = *t.number(k);
    t.check(all >= 0, k, "must be >= 0, got " + fmt(all));
  }
}

void parse_controller(const Table& t, RigidObjectSpec& r) {
  t.allow_only({"kp", "kd", "keyframe", "gravity_compensation"});
  r.controlled = true;
  r.gravity_compensation = t.boolean("gravity_compensation").value_or(false);
  r.controller_loc = t.loc();
  parse_gain(t, "kp", r.kp, r.joint_kp);
  parse_gain(t, "kd", r.kd, r.joint_kd);
  r.kp_set = t.has("kp") && !t.raw().get("kp")->is_table();
  r.kd_set = t.has("kd") && !t.raw().get("kd")->is_table();
  const toml::node* kf = t.raw().get("keyframe");
  if (!kf) return;
  if (!kf->is_array_of_tables())
    t.fail("keyframe", std::string("expected an array of tables ([[object.controller.keyframe]]), got ") + type_name(*kf));
  const toml::array& arr = *kf->as_array();
  for (std::size_t i = 0; i < arr.size(); ++i) {
    const Table k(*arr.get(i)->as_table(), t.key("keyframe") + "[" + std::to_string(i) + "]", t.file());
    k.allow_only({"time", "q", "ctrl"});
    Keyframe f;
    f.loc = k.loc();
    f.time = k.required_number("time");
    k.check(f.time >= 0, "time", "must be >= 0 s, got " + fmt(f.time));
    if (!r.keyframes.empty())
      k.check(f.time > r.keyframes.back().time, "time",
              "keyframes must be in increasing time, got " + fmt(f.time) + " after " + fmt(r.keyframes.back().time));
    if (!k.has("q") && !k.has("ctrl")) k.fail("q", "missing required key (a keyframe sets joint targets `q`, motor controls `ctrl`, or both)");
    f.q = parse_joint_values(k, "q");
    f.ctrl = parse_joint_values(k, "ctrl");
    r.keyframes.push_back(std::move(f));
  }
}

// The keys of a `solver = "rigid"` object: a robot file, or a shape with a density.
void parse_rigid_object(const Table& t, ObjectSpec& o) {
  t.allow_only({"name", "solver", "robot", "position", "rotation", "floating_base", "initial", "controller",
                "shape", "center", "size", "radius", "height", "axis", "file", "scale", "material", "fixed",
                "velocity", "angular_velocity", "friction", "select", "fill", "sample_spacing", "seed", "color",
                "opacity", "gaussian_spacing"});
  RigidObjectSpec& r = o.rigid;
  r.rotation_deg = t.vec3("rotation").value_or(r.rotation_deg);
  if (t.has("robot")) {
    for (const char* k : {"shape", "center", "size", "radius", "height", "axis", "file", "scale", "material", "fixed"})
      if (t.has(k)) t.fail(k, "not allowed with `robot` (the robot file gives its links, masses and shapes)");
    r.robot_loc = t.loc("robot");
    const std::string file = t.required_string("robot");
    t.check(!file.empty(), "robot", "must name a .urdf or MJCF .xml file");
    r.robot = resolve_path(t.file(), file);
    r.position = t.vec3("position").value_or(r.position);
    r.floating_base = t.boolean("floating_base").value_or(false);
    r.initial = parse_joint_values(t, "initial");
    if (auto c = t.table("controller")) parse_controller(*c, r);
  } else {
    for (const char* k : {"position", "floating_base", "initial", "controller"})
      if (t.has(k)) t.fail(k, "only allowed with `robot` (a body is placed by `center` and `rotation`, or by its Gaussians)");
  }
  if (t.has("select")) {  // a rigid body made of the splat's Gaussians inside the selection
    for (const char* k : {"robot", "shape", "center", "size", "radius", "height", "axis", "file", "scale", "rotation"})
      if (t.has(k)) t.fail(k, "not allowed with `select` (the selected Gaussians give the body's shape and pose)");
    o.from_splat = true;
    o.select_loc = t.loc("select");
    o.select = parse_selection(t);
    o.sample_spacing = in_closed(t, "sample_spacing", t.number("sample_spacing", o.sample_spacing), 0.25, 2);
    const std::int64_t seed = t.integer("seed").value_or(std::int64_t(o.seed));
    t.check(seed >= 0, "seed", "must be an integer >= 0, got " + std::to_string(seed));
    o.seed = static_cast<std::uint64_t>(seed);
    if (auto f = t.table("fill")) parse_fill(*f, o.fill, o.sample_spacing);
    t.check(!o.fill.interior_gaussians && o.fill.ghost_spacing == 0, "fill",
            "a rigid body takes only fill.threshold (no interior Gaussians or ghosts)");
    for (const char* k : {"color", "opacity", "gaussian_spacing"})
      if (t.has(k)) t.fail(k, "not allowed with `select` (the body is drawn by its own Gaussians)");
  } else {
    for (const char* k : {"fill", "sample_spacing", "seed"})
      if (t.has(k)) t.fail(k, "only allowed with `select` (a rigid body from the splat)");
  }
  if (o.rigid.robot.empty()) {
    r.fixed = t.boolean("fixed").value_or(false);
    t.required("material");
    const Table m = *t.table("material");
    m.allow_only({"density"});
    o.material.density = positive(m, "density", m.required_number("density"));
  }
  if (o.rigid.robot.empty() && !o.from_splat) {
    if (!t.has("shape")) t.fail("shape", "missing required key (a rigid object needs `robot`, `shape` or `select`)");
    const int kind = *t.choice("shape", {"box", "sphere", "cylinder", "mesh"});
    if (kind == 3) {  // mesh: its own keys, rotation handled as the body orientation
      o.shape.kind = ShapeKind::Mesh;
      for (const char* k : {"size", "radius", "height", "axis"})
        if (t.has(k)) t.fail(k, "not allowed for shape \"mesh\" (mesh takes: file, scale)");
      o.shape.center = t.required_vec3("center");
      o.shape.file = resolve_path(t.file(), t.required_string("file"));
      o.shape.scale = positive(t, "scale", t.number("scale", 1.0));
    } else {
      parse_shape(t, o.shape, /*rotation_allowed=*/true);
    }
    o.shape.rotation_deg = r.rotation_deg;
  }
  o.velocity = t.vec3("velocity").value_or(o.velocity);
  r.angular_velocity = t.vec3("angular_velocity").value_or(r.angular_velocity);
  o.color = t.vec3("color").value_or(o.color);
  for (double c : o.color) t.check(c >= 0 && c <= 1, "color", "every component must be in [0, 1], got " + fmt(c));
  o.opacity = t.number("opacity", o.opacity);
  t.check(o.opacity > 0 && o.opacity < 1, "opacity", "must be in (0, 1), got " + fmt(o.opacity));
  r.gaussian_spacing = t.number("gaussian_spacing", r.gaussian_spacing);
  t.check(r.gaussian_spacing == 0 || r.gaussian_spacing >= 1e-4, "gaussian_spacing",
          "must be 0 (no Gaussians) or >= 1e-4 m, got " + fmt(r.gaussian_spacing));
  if (t.has("friction")) {
    r.friction = *t.number("friction");
    t.check(r.friction >= 0, "friction", "must be >= 0, got " + fmt(r.friction));
  }
}

void parse_rigid_settings(const Table& t, RigidSettings& r) {
  t.allow_only({"integrator", "dt", "iterations", "tolerance", "friction", "restitution", "correction", "erp", "slop",
                "margin", "ground", "self_collision"});
  r.loc = t.loc();
  const char* integrators[] = {"implicit_fast", "semi_implicit_euler"};
  if (auto i = t.choice("integrator", {"implicit_fast", "semi_implicit_euler"}))
    r.integrator = integrators[*i];
  if (t.has("dt")) r.dt = positive(t, "dt", *t.number("dt"));
  const std::int64_t it = t.integer("iterations").value_or(r.iterations);
  t.check(it >= 1 && it <= 10000, "iterations", "must be an integer in [1, 10000], got " + std::to_string(it));
  r.iterations = static_cast<int>(it);
  r.tolerance = t.number("tolerance", r.tolerance);
  t.check(r.tolerance >= 0, "tolerance", "must be >= 0 N s, got " + fmt(r.tolerance));
  r.friction = t.number("friction", r.friction);
  t.check(r.friction >= 0, "friction", "must be >= 0, got " + fmt(r.friction));
  r.restitution = in_closed(t, "restitution", t.number("restitution", r.restitution), 0, 1);
  const char* corrections[] = {"split_impulse", "baumgarte", "none"};
  if (auto c = t.choice("correction", {"split_impulse", "baumgarte", "none"})) r.correction = corrections[*c];
  r.erp = in_closed(t, "erp", t.number("erp", r.erp), 0, 1);
  r.slop = t.number("slop", r.slop);
  t.check(r.slop >= 0, "slop", "must be >= 0 m, got " + fmt(r.slop));
  r.margin = t.number("margin", r.margin);
  t.check(r.margin >= 0, "margin", "must be >= 0 m, got " + fmt(r.margin));
  r.ground = t.boolean("ground").value_or(r.ground);
  r.self_collision = t.boolean("self_collision").value_or(r.self_collision);
}

ObjectSpec parse_object(const Table& t) {
  if (t.string("solver").value_or("") == "rigid") {
    ObjectSpec o;
    o.loc = t.loc();
    o.name = t.required_string("name");
    t.check(valid_name(o.name), "name", "must match [A-Za-z0-9_.-]+, got \"" + o.name + "\"");
    o.solver = "rigid";
    o.solver_loc = t.loc("solver");
    parse_rigid_object(t, o);
    return o;
  }
  t.allow_only({"name", "solver", "shape", "center", "size", "radius", "height", "axis", "file", "scale", "rotation", "select", "fill",
                "velocity", "color", "opacity", "sample_spacing", "seed", "material"});
  ObjectSpec o;
  o.loc = t.loc();
  o.name = t.required_string("name");
  t.check(valid_name(o.name), "name",
          "must match [A-Za-z0-9_.-]+, got \"" + o.name + "\"");
  o.solver = t.string("solver").value_or(o.solver);
  o.solver_loc = t.loc("solver");
  if (t.has("select")) {
    for (const char* k : {"shape", "center", "size", "radius", "height", "axis", "file", "scale", "rotation"})
      if (t.has(k)) t.fail(k, "not allowed with `select` (an object is either a shape or a selection of the splat)");
    o.from_splat = true;
    o.select_loc = t.loc("select");
    o.select = parse_selection(t);
  } else {
    t.check(!t.has("fill"), "fill", "only allowed for objects with `select` (filled from the splat)");
    parse_shape(t, o.shape);
  }
  o.velocity = t.vec3("velocity").value_or(o.velocity);
  o.color = t.vec3("color").value_or(o.color);
  for (double c : o.color)
    t.check(c >= 0 && c <= 1, "color", "every component must be in [0, 1], got " + fmt(c));
  o.opacity = t.number("opacity", o.opacity);
  t.check(o.opacity > 0 && o.opacity < 1, "opacity", "must be in (0, 1), got " + fmt(o.opacity));
  o.sample_spacing = in_closed(t, "sample_spacing", t.number("sample_spacing", o.sample_spacing),
                               0.25, 2);
  const std::int64_t seed = t.integer("seed").value_or(std::int64_t(o.seed));
  t.check(seed >= 0, "seed", "must be an integer >= 0, got " + std::to_string(seed));
  o.seed = static_cast<std::uint64_t>(seed);
  if (auto f = t.table("fill")) parse_fill(*f, o.fill, o.sample_spacing);
  t.required("material");
  parse_material(*t.table("material"), o.material);
  return o;
}

// The grid must have 4..1024 cells along each axis.
void check_cell_count(const Scene& s, const SourceLoc& where) {
  for (int a = 0; a < 3; ++a) {
    const double n = (s.domain.max[a] - s.domain.min[a]) / s.mpm.cell_size;
    if (n < 4 * (1 - 1e-9) || n > 1024 * (1 + 1e-9))
      throw SceneError(where, "mpm.cell_size",
                       std::string("the domain spans ") + fmt(n) + " cells along " + "xyz"[a] +
                           " (must be 4 to 1024 cells per axis)");
  }
}

// Which side of the domain the object's bounds stick out of, or "" if inside.
std::string sticks_out(const Aabb& dom, const Aabb& b) {
  for (int a = 0; a < 3; ++a) {
    const std::string ax(1, "xyz"[a]);
    if (b.lo[a] < dom.lo[a])
      return "-" + ax + " side (shape " + ax + " min " + fmt(b.lo[a]) + " < domain.min " +
             fmt(dom.lo[a]) + ")";
    if (b.hi[a] > dom.hi[a])
      return "+" + ax + " side (shape " + ax + " max " + fmt(b.hi[a]) + " > domain.max " +
             fmt(dom.hi[a]) + ")";
  }
  return "";
}

}  // namespace

SceneError::SceneError(const SourceLoc& loc, const std::string& key, const std::string& what)
    : InputError(format_error(loc, key, what)), loc_(loc), key_(key) {}

bool Aabb::contains(const Aabb& o) const {
  for (int a = 0; a < 3; ++a)
    if (o.lo[a] < lo[a] || o.hi[a] > hi[a]) return false;
  return true;
}

bool Shape::contains(const Vec3d& p) const {
  const Vec3d d{p[0] - center[0], p[1] - center[1], p[2] - center[2]};
  switch (kind) {
    case ShapeKind::Box:
      for (int a = 0; a < 3; ++a)
        if (std::abs(d[a]) > 0.5 * size[a]) return false;
      return true;
    case ShapeKind::Sphere:
      return d[0] * d[0] + d[1] * d[1] + d[2] * d[2] <= radius * radius;
    case ShapeKind::Cylinder: {
      const int u = (axis + 1) % 3, v = (axis + 2) % 3;
      return std::abs(d[axis]) <= 0.5 * height && d[u] * d[u] + d[v] * d[v] <= radius * radius;
    }
    default:  // meshes and colliders are answered by their signed distance fields
      break;
  }
  return false;
}

Aabb Shape::bounds() const {
  Vec3d half{radius, radius, radius};
  if (kind == ShapeKind::Box) half = {0.5 * size[0], 0.5 * size[1], 0.5 * size[2]};
  if (kind == ShapeKind::Cylinder) half[axis] = 0.5 * height;
  Aabb b;
  for (int a = 0; a < 3; ++a) {
    b.lo[a] = center[a] - half[a];
    b.hi[a] = center[a] + half[a];
  }
  return b;
}

double Shape::volume() const {
  constexpr double kPi = 3.14159265358979323846;
  switch (kind) {
    case ShapeKind::Box: return size[0] * size[1] * size[2];
    case ShapeKind::Sphere: return 4.0 / 3.0 * kPi * radius * radius * radius;
    case ShapeKind::Cylinder: return kPi * radius * radius * height;
    default: break;  // a mesh's volume comes from the mesh (divergence theorem)
  }
  return 0;
}

double Material::wave_speed() const { return std::sqrt((lambda() + 2 * mu()) / density); }

Scene parse_scene(const std::string& toml_text, const std::string& path) {
  toml::table doc;
  try {
    doc = toml::parse(std::string_view(toml_text), std::string_view(path));
  } catch (const toml::parse_error& e) {
    const auto& b = e.source().begin;
    throw SceneError({path, int(b.line), int(b.column)}, "",
                     "invalid TOML: " + std::string(e.description()));
  }

  Scene s;
  s.path = path;
  const Table root(doc, "", path);
  root.allow_only({"simulation", "domain", "mpm", "rigid", "output", "splat", "object", "collider"});
  if (auto t = root.table("simulation")) parse_simulation(*t, s.sim);
  if (auto t = root.table("domain")) parse_domain(*t, s.domain);
  const auto mpm = root.table("mpm");
  if (mpm) {
    mpm->allow_only({"cell_size"});
    s.mpm.cell_size = positive(*mpm, "cell_size", mpm->number("cell_size", s.mpm.cell_size));
  }
  // Blame an explicit cell_size, else the domain extent that made the grid too big/small.
  SourceLoc grid_loc{path, 1, 1};
  if (mpm) grid_loc = mpm->loc("cell_size");
  else if (auto d = root.table("domain")) grid_loc = d->loc("max");
  check_cell_count(s, grid_loc);
  if (auto t = root.table("output")) parse_output(*t, s.output);
  if (auto t = root.table("rigid")) parse_rigid_settings(*t, s.rigid);
  if (auto t = root.table("splat")) {
    t->allow_only({"file", "static"});
    s.splat.loc = t->loc("file");
    const std::string file = t->required_string("file");
    t->check(!file.empty(), "file", "must name a .ply file");
    s.splat.file = resolve_path(path, file);
    s.splat.static_every_frame = t->choice("static", {"once", "every_frame"}).value_or(0) == 1;
  }

  const toml::node* objs = doc.get("object");
  if (objs && !objs->is_array_of_tables() &&
      !(objs->is_array() && objs->as_array()->empty()))
    root.fail("object", std::string("expected an array of tables ([[object]]), got ") +
                            type_name(*objs));
  if (!objs || objs->as_array()->empty())
    throw SceneError(root.loc(), "object", "scene has no [[object]]");

  const Aabb domain{s.domain.min, s.domain.max};
  std::map<std::string, int> first_line;
  const toml::array& arr = *objs->as_array();
  for (std::size_t i = 0; i < arr.size(); ++i) {
    const Table t(*arr.get(i)->as_table(), "object[" + std::to_string(i) + "]", path);
    ObjectSpec o = parse_object(t);
    const auto [it, fresh] = first_line.emplace(o.name, o.loc.line);
    t.check(fresh, "name", "duplicate object name \"" + o.name + "\" (first used by the object at line " +
                               std::to_string(it->second) + ")");
    if (o.from_splat) {
      t.check(!s.splat.file.empty(), "select", "needs a [splat] table naming the splat file to select from");
    } else if (o.solver == "rigid") {
      // rigid bodies move outside the MPM grid's domain too
    } else if (o.shape.kind == ShapeKind::Mesh) {
      // a mesh's extent is known once it is loaded: load_assets checks it against the domain
    } else {
      const std::string side = sticks_out(domain, o.shape.bounds());
      t.check(side.empty(), "center", "object is not inside the domain: it sticks out on the " + side);
    }
    s.objects.push_back(std::move(o));
  }
  if (const toml::node* cols = doc.get("collider")) {
    if (!cols->is_array_of_tables())
      root.fail("collider", std::string("expected an array of tables ([[collider]]), got ") + type_name(*cols));
    const toml::array& ca = *cols->as_array();
    for (std::size_t i = 0; i < ca.size(); ++i) {
      const Table t(*ca.get(i)->as_table(), "collider[" + std::to_string(i) + "]", path);
      s.colliders.push_back(parse_collider(t));
    }
  }
  return s;
}

Scene load_scene(const std::string& path) {
  std::error_code ec;
  std::ifstream in;
  if (std::filesystem::is_regular_file(path, ec)) in.open(path, std::ios::binary);
  if (!in.is_open()) throw SceneError({path, 0, 0}, "", "cannot open scene file");
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw SceneError({path, 0, 0}, "", "cannot open scene file");
  return parse_scene(text.str(), path);
}

}  // namespace splatsim
