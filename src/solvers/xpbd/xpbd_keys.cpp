#include "solvers/xpbd/xpbd_keys.hpp"

#include <cmath>
#include <stdexcept>

#include "scene/scene_table.hpp"

namespace splatsim {

namespace {

int positive_int(const SceneTable& t, const char* k, int def) {
  const auto v = t.integer(k);
  if (!v) return def;
  t.check(*v >= 1 && *v <= 100000, k, "must be an integer in [1, 100000], got " + std::to_string(*v));
  return static_cast<int>(*v);
}

Params parse_xpbd_table(const SceneTable* own, const SceneTable&, const Scene&) {
  XpbdSettings s;
  if (!own) return Params::of(s);
  const SceneTable& t = *own;
  s.substeps = positive_int(t, "substeps", s.substeps);
  s.iterations = positive_int(t, "iterations", s.iterations);
  if (auto f = t.choice("formulation", {"xpbd", "pbd"})) s.pbd = *f == 1;
  if (auto p = t.choice("parallel", {"colouring", "jacobi"})) s.jacobi = *p == 1;
  s.damping = t.number("damping", s.damping);
  t.check(s.damping >= 0, "damping", "must be >= 0 1/s, got " + fmt_number(s.damping));
  s.max_strain = positive(t, "max_strain", t.number("max_strain", s.max_strain));
  return Params::of(s);
}

void parse_grid(const SceneTable& t, XpbdObjectSpec& x, ObjectSpec& o) {
  for (const char* k : {"file", "scale", "radius", "height", "axis"})
    if (t.has(k)) t.fail(k, "not allowed for shape \"grid\" (grid takes: center, size, resolution, rotation)");
  x.grid = true;
  o.shape.center = t.required_vec3("center");
  x.size = t.required_vec3("size");
  int zeros = 0;
  for (double e : x.size) {
    t.check(e >= 0, "size", "every edge must be >= 0, got " + fmt_number(e));
    zeros += e == 0;
  }
  t.check(zeros == 1, "size", "exactly one edge must be 0 (the grid's normal axis), e.g. [1, 1, 0]");
  const Vec3d r = t.required_vec3("resolution");
  for (int a = 0; a < 3; ++a) {
    const bool flat = x.size[a] == 0;
    t.check(r[a] == std::floor(r[a]) && (flat ? r[a] == 1 : (r[a] >= 2 && r[a] <= 4096)), "resolution",
            flat ? "must be 1 along the axis whose size is 0" : "must be whole numbers of particles in [2, 4096]");
    x.resolution[a] = static_cast<int>(r[a]);
  }
  x.rotation_deg = t.vec3("rotation").value_or(x.rotation_deg);
}

void parse_soft_body(const SceneTable& t, XpbdObjectSpec& x, ObjectSpec& o) {
  for (const char* k : {"stretch_compliance", "bending_compliance", "bending", "pin", "self_collision"})
    if (t.has(k)) t.fail(k, "only allowed for kind = \"cloth\"");
  const std::string shape = t.required_string("shape");
  t.check(shape == "box" || shape == "mesh", "shape",
          "must be \"box\" or \"mesh\" for kind = \"soft_body\" (a lattice of tetrahedra), got \"" + shape + "\"");
  if (shape == "mesh") {
    parse_object_shape(t, o.shape);  // a closed mesh: the lattice cells inside it
  } else {
    for (const char* k : {"file", "scale", "rotation"})
      if (t.has(k)) t.fail(k, "not allowed for a soft-body box (box takes: center, size, resolution)");
    o.shape.kind = ShapeKind::Box;
    o.shape.center = t.required_vec3("center");
    o.shape.size = t.required_vec3("size");
    for (double e : o.shape.size) t.check(e > 0, "size", "every edge must be > 0, got " + fmt_number(e));
  }
  const Vec3d r = t.required_vec3("resolution");
  for (int a = 0; a < 3; ++a) {
    t.check(r[a] == std::floor(r[a]) && r[a] >= 2 && r[a] <= 512, "resolution", "must be whole numbers of particles in [2, 512]");
    x.resolution[a] = static_cast<int>(r[a]);
  }
  x.density = positive(t, "density", t.number("density", 1000));
  x.youngs_modulus = positive(t, "youngs_modulus", t.number("youngs_modulus", x.youngs_modulus));
  x.poisson_ratio = t.number("poisson_ratio", x.poisson_ratio);
  t.check(x.poisson_ratio >= 0 && x.poisson_ratio <= 0.5, "poisson_ratio", "must be in [0, 0.5], got " + fmt_number(x.poisson_ratio));
}

void parse_fluid(const SceneTable& t, XpbdObjectSpec& x, ObjectSpec& o) {
  for (const char* k : {"stretch_compliance", "bending_compliance", "bending", "pin", "self_collision", "youngs_modulus",
                        "poisson_ratio", "file", "scale", "rotation", "thickness"})
    if (t.has(k)) t.fail(k, "not allowed for kind = \"fluid\" (a fluid block takes: center, size, resolution, density, xsph)");
  const std::string shape = t.required_string("shape");
  t.check(shape == "box", "shape", "must be \"box\" for kind = \"fluid\", got \"" + shape + "\"");
  o.shape.kind = ShapeKind::Box;
  o.shape.center = t.required_vec3("center");
  o.shape.size = t.required_vec3("size");
  for (double e : o.shape.size) t.check(e > 0, "size", "every edge must be > 0, got " + fmt_number(e));
  const Vec3d r = t.required_vec3("resolution");
  for (int a = 0; a < 3; ++a) {
    t.check(r[a] == std::floor(r[a]) && r[a] >= 2 && r[a] <= 1024, "resolution", "must be whole numbers of particles in [2, 1024]");
    x.resolution[a] = static_cast<int>(r[a]);
  }
  const double s = o.shape.size[0] / (x.resolution[0] - 1);
  for (int a = 1; a < 3; ++a)
    t.check(std::fabs(o.shape.size[a] / (x.resolution[a] - 1) - s) <= 1e-9 * s, "resolution",
            "must give the same particle spacing along every axis (size / (resolution - 1))");
  x.density = positive(t, "density", t.number("density", 1000));
  x.xsph = t.number("xsph", x.xsph);
  t.check(x.xsph >= 0 && x.xsph <= 1, "xsph", "must be in [0, 1], got " + fmt_number(x.xsph));
}

Params parse_xpbd_object(const SceneTable& t, ObjectSpec& o, const KeyRegistry&) {
  XpbdObjectSpec x;
  if (auto k = t.choice("kind", {"cloth", "soft_body", "fluid"})) x.kind = *k == 0 ? "cloth" : (*k == 1 ? "soft_body" : "fluid");
  if (x.kind != "fluid") t.check(!t.has("xsph"), "xsph", "only allowed for kind = \"fluid\"");
  t.check(!t.has("select"), "select", "not allowed for xpbd objects (they come from shape = \"grid\", \"mesh\" or \"box\")");
  t.required("shape");
  if (x.kind == "fluid") {
    parse_fluid(t, x, o);
    o.velocity = t.vec3("velocity").value_or(o.velocity);
    parse_object_color(t, o);
    return Params::of(x);
  }
  if (x.kind == "soft_body") {
    parse_soft_body(t, x, o);
  } else {
    for (const char* k : {"youngs_modulus", "poisson_ratio"})
      if (t.has(k)) t.fail(k, "only allowed for kind = \"soft_body\"");
    const std::string shape = t.required_string("shape");
    if (shape == "grid") {
      parse_grid(t, x, o);
    } else {
      t.check(shape == "mesh", "shape", "must be one of \"grid\", \"mesh\" for xpbd cloth, got \"" + shape + "\"");
      t.check(!t.has("resolution"), "resolution", "only allowed for shape = \"grid\"");
      parse_object_shape(t, o.shape);
    }
    x.density = positive(t, "density", t.number("density", x.density));
    x.stretch_compliance = t.number("stretch_compliance", x.stretch_compliance);
    t.check(x.stretch_compliance >= 0, "stretch_compliance", "must be >= 0 m/N, got " + fmt_number(x.stretch_compliance));
    x.bending_compliance = t.number("bending_compliance", x.bending_compliance);
    t.check(x.bending_compliance >= 0, "bending_compliance", "must be >= 0 1/(N m), got " + fmt_number(x.bending_compliance));
    if (auto b = t.choice("bending", {"dihedral", "isometric"})) x.isometric_bending = *b == 1;
    x.self_collision = t.boolean("self_collision").value_or(false);
    for (const SceneTable& p : t.tables("pin", "[[object.pin]]")) {
      p.allow_only({"point", "compliance"});
      XpbdPin pin;
      pin.loc = p.loc();
      pin.point = p.required_vec3("point");
      pin.compliance = p.number("compliance", 0);
      p.check(pin.compliance >= 0, "compliance", "must be >= 0 m/N, got " + fmt_number(pin.compliance));
      x.pins.push_back(pin);
    }
  }
  o.velocity = t.vec3("velocity").value_or(o.velocity);
  parse_object_color(t, o);
  x.thickness = positive(t, "thickness", t.number("thickness", x.thickness));
  return Params::of(x);
}

}  // namespace

const XpbdSettings& xpbd_settings(const Scene& scene) {
  static const XpbdSettings defaults;
  const Params* p = scene.table("xpbd");
  const XpbdSettings* s = p ? p->get<XpbdSettings>() : nullptr;
  return s ? *s : defaults;
}

void set_xpbd_settings(Scene& scene, const XpbdSettings& settings) { scene.set_table("xpbd", Params::of(settings)); }

const XpbdObjectSpec& xpbd_spec(const ObjectSpec& o) {
  const XpbdObjectSpec* s = o.params.get<XpbdObjectSpec>();
  if (!s) throw std::logic_error("object '" + o.name + "' is not an xpbd object (solver = \"" + o.solver + "\")");
  return *s;
}

void set_xpbd_spec(ObjectSpec& o, XpbdObjectSpec spec) { o.params = Params::of(std::move(spec)); }

void register_xpbd_keys(KeyRegistry& keys) {
  keys.add_table({"xpbd", "solver xpbd",
                  {"substeps", "iterations", "formulation", "parallel", "damping", "max_strain"},
                  "`[xpbd]`",
                  parse_xpbd_table});
  ObjectKeys o;
  o.solver = "xpbd";
  o.own_keys = {"kind", "resolution", "density", "stretch_compliance", "bending_compliance", "bending", "youngs_modulus",
                "poisson_ratio", "thickness", "self_collision", "xsph", "pin"};
  o.keys = {"name", "solver", "shape", "center", "size", "file", "scale", "rotation", "velocity", "color", "opacity"};
  o.keys.insert(o.keys.end(), o.own_keys.begin(), o.own_keys.end());
  o.doc_section = "XPBD objects";
  o.standard_keys = false;
  o.inside_domain = false;  // a rotated grid's extent is checked when the object is set up
  o.parse = parse_xpbd_object;
  keys.add_object(std::move(o));
}

}  // namespace splatsim
