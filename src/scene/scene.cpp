// Scene file parsing and validation (format: docs/scene-format.md). The common keys are read
// here; solver, material and coupler keys by their owners through the KeyRegistry.
#include "scene/scene.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include <toml++/toml.h>

#include "scene/keys.hpp"
#include "scene/scene_table.hpp"

namespace splatsim {

namespace {

using Table = SceneTable;

std::string format_error(const SourceLoc& loc, const std::string& key, const std::string& what) {
  std::string s = loc.file + ":" + std::to_string(loc.line) + ":" + std::to_string(loc.column) + ": ";
  if (!key.empty()) s += key + ": ";
  return s + what;
}

std::string fmt(double v) { return fmt_number(v); }

std::string join(const std::vector<const char*>& names) {
  return join_names(std::vector<std::string>(names.begin(), names.end()));
}

void parse_simulation(const Table& t, Simulation& s) {
  t.allow_only({"duration", "fps", "max_dt", "cfl", "gravity"});
  s.duration = positive(t, "duration", t.number("duration", s.duration));
  s.fps = positive(t, "fps", t.number("fps", s.fps));
  s.max_dt = positive(t, "max_dt", t.number("max_dt", s.max_dt));
  t.check(s.max_dt * s.fps >= 1e-8, "max_dt",
          "must be at least 1e-8 of a frame (1 / fps = " + fmt(1 / s.fps) + " s), got " + fmt(s.max_dt) +
              ": more than 1e8 substeps per frame would never finish");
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
  t.allow_only({"dir", "ply", "hdf5", "every", "checkpoint_every"});
  o.dir = t.string("dir").value_or(o.dir);
  o.ply = t.boolean("ply").value_or(o.ply);
  o.hdf5 = t.boolean("hdf5").value_or(o.hdf5);
  const std::int64_t every = t.integer("every").value_or(o.every);
  t.check(every >= 1 && every <= std::numeric_limits<int>::max(), "every",
          "must be an integer >= 1, got " + std::to_string(every));
  o.every = static_cast<int>(every);
  const std::int64_t ck = t.integer("checkpoint_every").value_or(o.checkpoint_every);
  t.check(ck >= 0 && ck <= std::numeric_limits<int>::max(), "checkpoint_every",
          "must be an integer >= 0 (0: no checkpoints), got " + std::to_string(ck));
  o.checkpoint_every = static_cast<int>(ck);
}

void parse_background_collider(const Table& t, const Scene& s, BackgroundColliderSpec& c) {
  t.allow_only({"min", "max", "cell_size", "threshold", "thickness", "boundary", "friction"});
  c.enabled = true;
  c.loc = t.loc();
  c.min = t.vec3("min").value_or(s.domain.min);
  c.max = t.vec3("max").value_or(s.domain.max);
  for (int a = 0; a < 3; ++a)
    t.check(c.max[a] > c.min[a], "max", std::string("must exceed min on every axis (") + "xyz"[a] + ": " +
                                            fmt(c.min[a]) + " .. " + fmt(c.max[a]) + ")");
  if (t.has("cell_size")) c.cell_size = positive(t, "cell_size", *t.number("cell_size"));
  c.threshold = positive(t, "threshold", t.number("threshold", c.threshold));
  c.thickness = t.number("thickness", c.thickness);
  t.check(c.thickness >= 0, "thickness", "must be >= 0, got " + fmt(c.thickness));
  if (auto b = t.choice("boundary", {"sticky", "slip", "friction"})) c.boundary = WallKind(*b);
  if (t.has("friction")) {
    t.check(c.boundary == WallKind::Friction, "friction", "only allowed when boundary = \"friction\"");
    c.friction = *t.number("friction");
    t.check(c.friction >= 0, "friction", "must be >= 0, got " + fmt(c.friction));
  }
  if (c.boundary != WallKind::Friction) c.friction = 0;
}

void parse_splat(const Table& t, Scene& s) {
  t.allow_only({"file", "static", "scale", "rotation", "translation", "collider"});
  s.splat.loc = t.loc("file");
  const std::string file = t.required_string("file");
  t.check(!file.empty(), "file", "must name a .ply file");
  s.splat.file = t.resolve(file);
  s.splat.static_every_frame = t.choice("static", {"once", "every_frame"}).value_or(0) == 1;
  s.splat.scale = positive(t, "scale", t.number("scale", 1.0));
  s.splat.rotation_deg = t.vec3("rotation").value_or(s.splat.rotation_deg);
  s.splat.translation = t.vec3("translation").value_or(s.splat.translation);
  if (t.has("collider")) {
    t.check(t.is_table("collider"), "collider", "must be a table ([splat.collider]), got " + t.type_of("collider"));
    parse_background_collider(*t.table("collider"), s, s.splat.collider);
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
      s.file = t.resolve(t.required_string("file"));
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

// The standard reading of the common keys: a shape or a selection of the splat, its fill,
// initial velocity, exported colour and opacity, and the sampler's spacing and seed.
void parse_standard_object_keys(const Table& t, ObjectSpec& o) {
  if (t.has("select")) {
    for (const char* k : {"shape", "center", "size", "radius", "height", "axis", "file", "scale", "rotation"})
      if (t.has(k)) t.fail(k, "not allowed with `select` (an object is either a shape or a selection of the splat)");
    o.from_splat = true;
    o.select_loc = t.loc("select");
    o.select = parse_object_selection(t);
  } else {
    t.check(!t.has("fill"), "fill", "only allowed for objects with `select` (filled from the splat)");
    parse_object_shape(t, o.shape);
  }
  o.velocity = t.vec3("velocity").value_or(o.velocity);
  parse_object_color(t, o);
  parse_object_sampling(t, o);
  if (auto f = t.table("fill")) parse_object_fill(*f, o.fill, o.sample_spacing);
}

ObjectSpec parse_object(const Table& t, const KeyRegistry& keys) {
  ObjectSpec o;
  o.loc = t.loc();
  o.solver = t.string("solver").value_or(o.solver);
  o.solver_loc = t.loc("solver");
  const ObjectKeys* owner = keys.object(o.solver);
  if (!owner) {
    if (const NotBuiltSolver* nb = keys.not_built(o.solver)) t.fail("solver", solver_not_built_message(*nb, keys.solvers()));
    std::string option = "SPLATSIM_WITH_";
    for (char c : o.solver) option += static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
    t.fail("solver", "unknown solver '" + o.solver + "' (this build has: " + join_names(keys.solvers()) +
                         "); a solver left out of the build is turned on with the CMake option " + option + "=ON");
  }
  t.allow_only(owner->keys);
  o.name = t.required_string("name");
  t.check(valid_object_name(o.name), "name", "must match [A-Za-z0-9_.-]+, got \"" + o.name + "\"");
  if (owner->standard_keys) parse_standard_object_keys(t, o);
  o.params = owner->parse(t, o, keys);
  return o;
}

// The root's tables: the common ones, then those of solvers, then those of couplers (at the
// end, so adding a coupler leaves the messages about the others as they were).
std::vector<std::string> root_keys(const KeyRegistry& keys) {
  std::vector<std::string> out = {"simulation", "domain"};
  auto add_heads = [&](bool couplers) {
    for (const TableKeys& tk : keys.tables()) {
      const std::string head = tk.table.substr(0, tk.table.find('.'));
      if ((tk.owner.rfind("coupler", 0) == 0) != couplers) continue;
      if (std::find(out.begin(), out.end(), head) == out.end()) out.push_back(head);
    }
  };
  add_heads(false);
  for (const char* k : {"output", "splat", "object", "collider"}) out.emplace_back(k);
  add_heads(true);
  return out;
}

// Finds the owned table at a dotted path ("coupling.sdf_impulse"); nested parents must be
// tables and take only their registered children.
std::optional<Table> owned_table(const Table& root, const std::string& path, const KeyRegistry& keys) {
  Table cur = root;
  std::string prefix;
  size_t start = 0;
  while (true) {
    const size_t dot = path.find('.', start);
    const std::string part = path.substr(start, dot == std::string::npos ? std::string::npos : dot - start);
    auto next = cur.table(part.c_str());
    if (!next) return std::nullopt;
    if (dot == std::string::npos) return next;
    prefix = path.substr(0, dot);
    std::vector<std::string> children;  // what this intermediate table takes
    for (const TableKeys& tk : keys.tables())
      if (tk.table.rfind(prefix + ".", 0) == 0) {
        const std::string rest = tk.table.substr(prefix.size() + 1);
        const std::string child = rest.substr(0, rest.find('.'));
        if (std::find(children.begin(), children.end(), child) == children.end()) children.push_back(child);
      }
    next->allow_only(children);
    cur = *next;
    start = dot + 1;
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

const std::vector<std::string>& common_object_keys() {
  static const std::vector<std::string> keys = {"name", "solver", "shape", "center", "size", "radius", "height",
                                                "axis", "file", "scale", "rotation", "select", "fill", "velocity",
                                                "color", "opacity", "sample_spacing", "seed"};
  return keys;
}

SceneError::SceneError(const SourceLoc& loc, const std::string& key, const std::string& what)
    : InputError(format_error(loc, key, what)), loc_(loc), key_(key) {}

const Params* Scene::table(const std::string& path) const {
  for (const auto& [p, v] : tables)
    if (p == path) return &v;
  return nullptr;
}

void Scene::set_table(const std::string& path, Params p) {
  for (auto& [k, v] : tables)
    if (k == path) {
      v = std::move(p);
      return;
    }
  tables.emplace_back(path, std::move(p));
}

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

Scene parse_scene(const std::string& toml_text, const std::string& path) {
  return parse_scene(toml_text, path, KeyRegistry::builtin());
}

Scene parse_scene(const std::string& toml_text, const std::string& path, const KeyRegistry& keys) {
  toml::table doc;
  try {
    doc = toml::parse(std::string_view(toml_text), std::string_view(path));
  } catch (const toml::parse_error& e) {
    const auto& b = e.source().begin;
    throw SceneError({path, int(b.line), int(b.column)}, "", "invalid TOML: " + std::string(e.description()));
  }

  Scene s;
  s.path = path;
  const Table root(&doc, "", path);
  // A table of a solver this build left out ([rigid] without the rigid solver): say how to get it.
  for (const NotBuiltSolver& nb : keys.not_built_solvers())
    if (root.has(nb.name.c_str()))
      root.fail(nb.name.c_str(), "this table belongs to a solver left out of this build: " +
                                           solver_not_built_message(nb, keys.solvers()));
  root.allow_only(root_keys(keys));
  if (auto t = root.table("simulation")) parse_simulation(*t, s.sim);
  if (auto t = root.table("domain")) parse_domain(*t, s.domain);
  if (auto t = root.table("output")) parse_output(*t, s.output);
  if (auto t = root.table("splat")) parse_splat(*t, s);
  // Owned tables, in registration order; each owner gets its table or, when absent, nothing
  // (its defaults).
  for (const TableKeys& tk : keys.tables()) {
    const std::optional<Table> own = owned_table(root, tk.table, keys);
    if (own) own->allow_only(tk.keys);
    s.set_table(tk.table, tk.parse(own ? &*own : nullptr, root, s));
  }

  const toml::node* objs = doc.get("object");
  if (objs && !objs->is_array_of_tables() && !(objs->is_array() && objs->as_array()->empty()))
    root.fail("object", "expected an array of tables ([[object]]), got " + root.type_of("object"));
  if (!objs || objs->as_array()->empty()) throw SceneError(root.loc(), "object", "scene has no [[object]]");

  const Aabb domain{s.domain.min, s.domain.max};
  std::map<std::string, int> first_line;
  for (const Table& t : root.tables("object", "[[object]]")) {
    ObjectSpec o = parse_object(t, keys);
    const auto [it, fresh] = first_line.emplace(o.name, o.loc.line);
    t.check(fresh, "name", "duplicate object name \"" + o.name + "\" (first used by the object at line " +
                               std::to_string(it->second) + ")");
    if (o.from_splat) {
      t.check(!s.splat.file.empty(), "select", "needs a [splat] table naming the splat file to select from");
    } else if (!keys.object(o.solver)->inside_domain) {
      // e.g. rigid bodies: they move outside the MPM grid's domain too
    } else if (o.shape.kind == ShapeKind::Mesh) {
      // a mesh's extent is known once it is loaded: load_assets checks it against the domain
    } else {
      const std::string side = sticks_out(domain, o.shape.bounds());
      t.check(side.empty(), "center", "object is not inside the domain: it sticks out on the " + side);
    }
    s.objects.push_back(std::move(o));
  }
  for (const Table& t : root.tables("collider", "[[collider]]")) s.colliders.push_back(parse_collider(t));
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
