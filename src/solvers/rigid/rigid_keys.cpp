#include "solvers/rigid/rigid_keys.hpp"

#include <stdexcept>

#include "scene/scene_table.hpp"

namespace splatsim {

namespace {

// `{ joint = value, ... }`: finite numbers keyed by joint name.
std::vector<JointValue> parse_joint_values(const SceneTable& t, const char* k) {
  std::vector<JointValue> out;
  for (const SceneTable::NumberEntry& e : t.number_entries(k, " (rad or m)")) out.push_back({e.name, e.value, e.loc});
  return out;
}

// kp / kd: one number for every joint, or a table per joint.
void parse_gain(const SceneTable& t, const char* k, double& all, std::vector<JointValue>& per) {
  if (!t.has(k)) return;
  if (t.is_table(k)) {
    per = parse_joint_values(t, k);
    for (const JointValue& j : per)
      if (j.value < 0) throw SceneError(j.loc, t.key(k) + "." + j.joint, "must be >= 0, got " + fmt_number(j.value));
  } else {
    all = *t.number(k);
    t.check(all >= 0, k, "must be >= 0, got " + fmt_number(all));
  }
}

void parse_controller(const SceneTable& t, RigidObjectSpec& r) {
  t.allow_only({"kp", "kd", "keyframe", "gravity_compensation"});
  r.controlled = true;
  r.gravity_compensation = t.boolean("gravity_compensation").value_or(false);
  r.controller_loc = t.loc();
  parse_gain(t, "kp", r.kp, r.joint_kp);
  parse_gain(t, "kd", r.kd, r.joint_kd);
  r.kp_set = t.has("kp") && !t.is_table("kp");
  r.kd_set = t.has("kd") && !t.is_table("kd");
  for (const SceneTable& k : t.tables("keyframe", "[[object.controller.keyframe]]")) {
    k.allow_only({"time", "q", "ctrl"});
    Keyframe f;
    f.loc = k.loc();
    f.time = k.required_number("time");
    k.check(f.time >= 0, "time", "must be >= 0 s, got " + fmt_number(f.time));
    if (!r.keyframes.empty())
      k.check(f.time > r.keyframes.back().time, "time",
              "keyframes must be in increasing time, got " + fmt_number(f.time) + " after " + fmt_number(r.keyframes.back().time));
    if (!k.has("q") && !k.has("ctrl")) k.fail("q", "missing required key (a keyframe sets joint targets `q`, motor controls `ctrl`, or both)");
    f.q = parse_joint_values(k, "q");
    f.ctrl = parse_joint_values(k, "ctrl");
    r.keyframes.push_back(std::move(f));
  }
}

// The keys of a `solver = "rigid"` object: a robot file, or a shape with a density.
Params parse_rigid_object(const SceneTable& t, ObjectSpec& o, const KeyRegistry&) {
  RigidObjectSpec spec;
  RigidObjectSpec& r = spec;
  r.rotation_deg = t.vec3("rotation").value_or(r.rotation_deg);
  if (t.has("robot")) {
    for (const char* k : {"shape", "center", "size", "radius", "height", "axis", "file", "scale", "material", "fixed"})
      if (t.has(k)) t.fail(k, "not allowed with `robot` (the robot file gives its links, masses and shapes)");
    r.robot_loc = t.loc("robot");
    const std::string file = t.required_string("robot");
    t.check(!file.empty(), "robot", "must name a .urdf or MJCF .xml file");
    r.robot = t.resolve(file);
    r.position = t.vec3("position").value_or(r.position);
    r.floating_base = t.boolean("floating_base").value_or(false);
    r.initial_loc = t.loc("initial");
    if (t.type_of("initial") == "string") {  // an MJCF keyframe's name
      r.initial_key = *t.string("initial");
      t.check(!r.initial_key.empty(), "initial", "must name a <keyframe><key> of the robot file, or be a table of joint values");
    } else {
      r.initial = parse_joint_values(t, "initial");
    }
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
    o.select = parse_object_selection(t);
    parse_object_sampling(t, o);
    if (auto f = t.table("fill")) parse_object_fill(*f, o.fill, o.sample_spacing);
    t.check(!o.fill.interior_gaussians && o.fill.ghost_spacing == 0, "fill",
            "a rigid body takes only fill.threshold (no interior Gaussians or ghosts)");
    for (const char* k : {"color", "opacity", "gaussian_spacing"})
      if (t.has(k)) t.fail(k, "not allowed with `select` (the body is drawn by its own Gaussians)");
  } else {
    for (const char* k : {"fill", "sample_spacing", "seed"})
      if (t.has(k)) t.fail(k, "only allowed with `select` (a rigid body from the splat)");
  }
  if (r.robot.empty()) {
    r.fixed = t.boolean("fixed").value_or(false);
    t.required("material");
    const SceneTable m = *t.table("material");
    m.allow_only({"density"});
    r.density = positive(m, "density", m.required_number("density"));
  }
  if (r.robot.empty() && !o.from_splat) {
    if (!t.has("shape")) t.fail("shape", "missing required key (a rigid object needs `robot`, `shape` or `select`)");
    const int kind = *t.choice("shape", {"box", "sphere", "cylinder", "mesh"});
    if (kind == 3) {  // mesh: its own keys, rotation handled as the body orientation
      o.shape.kind = ShapeKind::Mesh;
      for (const char* k : {"size", "radius", "height", "axis"})
        if (t.has(k)) t.fail(k, "not allowed for shape \"mesh\" (mesh takes: file, scale)");
      o.shape.center = t.required_vec3("center");
      o.shape.file = t.resolve(t.required_string("file"));
      o.shape.scale = positive(t, "scale", t.number("scale", 1.0));
    } else {
      parse_object_shape(t, o.shape, /*rotation_allowed=*/true);
    }
    o.shape.rotation_deg = r.rotation_deg;
  }
  o.velocity = t.vec3("velocity").value_or(o.velocity);
  r.angular_velocity = t.vec3("angular_velocity").value_or(r.angular_velocity);
  parse_object_color(t, o);
  r.gaussian_spacing = t.number("gaussian_spacing", r.gaussian_spacing);
  t.check(r.gaussian_spacing == 0 || r.gaussian_spacing >= 1e-4, "gaussian_spacing",
          "must be 0 (no Gaussians) or >= 1e-4 m, got " + fmt_number(r.gaussian_spacing));
  if (t.has("friction")) {
    r.friction = *t.number("friction");
    t.check(r.friction >= 0, "friction", "must be >= 0, got " + fmt_number(r.friction));
  }
  return Params::of(std::move(spec));
}

void parse_rigid_settings(const SceneTable& t, RigidSettings& r) {
  r.loc = t.loc();
  const char* integrators[] = {"implicit_fast", "semi_implicit_euler"};
  if (auto i = t.choice("integrator", {"implicit_fast", "semi_implicit_euler"}))
    r.integrator = integrators[*i];
  if (t.has("dt")) r.dt = positive(t, "dt", *t.number("dt"));
  const std::int64_t it = t.integer("iterations").value_or(r.iterations);
  t.check(it >= 1 && it <= 10000, "iterations", "must be an integer in [1, 10000], got " + std::to_string(it));
  r.iterations = static_cast<int>(it);
  r.tolerance = t.number("tolerance", r.tolerance);
  t.check(r.tolerance >= 0, "tolerance", "must be >= 0 N s, got " + fmt_number(r.tolerance));
  r.friction = t.number("friction", r.friction);
  t.check(r.friction >= 0, "friction", "must be >= 0, got " + fmt_number(r.friction));
  r.restitution = in_closed(t, "restitution", t.number("restitution", r.restitution), 0, 1);
  const char* corrections[] = {"split_impulse", "baumgarte", "none"};
  if (auto c = t.choice("correction", {"split_impulse", "baumgarte", "none"})) r.correction = corrections[*c];
  r.erp = in_closed(t, "erp", t.number("erp", r.erp), 0, 1);
  r.slop = t.number("slop", r.slop);
  t.check(r.slop >= 0, "slop", "must be >= 0 m, got " + fmt_number(r.slop));
  r.margin = t.number("margin", r.margin);
  t.check(r.margin >= 0, "margin", "must be >= 0 m, got " + fmt_number(r.margin));
  r.ground = t.boolean("ground").value_or(r.ground);
  r.self_collision = t.boolean("self_collision").value_or(r.self_collision);
  if (t.has("max_speed")) r.max_speed = positive(t, "max_speed", *t.number("max_speed"));
  if (t.has("max_angular_speed")) r.max_angular_speed = positive(t, "max_angular_speed", *t.number("max_angular_speed"));
}

const std::vector<std::string> kObjectKeys = {
    "name", "solver", "robot", "position", "rotation", "floating_base", "initial", "controller", "shape", "center",
    "size", "radius", "height", "axis", "file", "scale", "material", "fixed", "velocity", "angular_velocity",
    "friction", "select", "fill", "sample_spacing", "seed", "color", "opacity", "gaussian_spacing"};

}  // namespace

const RigidSettings& rigid_settings(const Scene& scene) {
  static const RigidSettings defaults;
  const Params* p = scene.table("rigid");
  const RigidSettings* s = p ? p->get<RigidSettings>() : nullptr;
  return s ? *s : defaults;
}

void set_rigid_settings(Scene& scene, const RigidSettings& settings) { scene.set_table("rigid", Params::of(settings)); }

const RigidObjectSpec& rigid_spec(const ObjectSpec& o) {
  const RigidObjectSpec* s = o.params.get<RigidObjectSpec>();
  if (!s) throw std::logic_error("object '" + o.name + "' is not a rigid object (solver = \"" + o.solver + "\")");
  return *s;
}

void set_rigid_spec(ObjectSpec& o, RigidObjectSpec spec) { o.params = Params::of(std::move(spec)); }

void register_rigid_keys(KeyRegistry& keys) {
  keys.add_table({"rigid", "solver rigid",
                  {"integrator", "dt", "iterations", "tolerance", "friction", "restitution", "correction", "erp",
                   "slop", "margin", "ground", "self_collision", "max_speed", "max_angular_speed"},
                  "`[rigid]`",
                  [](const SceneTable* own, const SceneTable&, const Scene&) {
                    RigidSettings r;
                    if (own) parse_rigid_settings(*own, r);
                    return Params::of(r);
                  }});
  ObjectKeys o;
  o.solver = "rigid";
  o.keys = kObjectKeys;
  o.doc_section = "Rigid objects";
  o.own_keys = {"robot", "position", "floating_base", "initial", "controller", "material", "fixed",
                "angular_velocity", "friction", "gaussian_spacing"};
  o.standard_keys = false;  // robots take no shape; bodies take `rotation` with every shape
  o.inside_domain = false;  // rigid bodies move outside the MPM grid's domain too
  o.parse = parse_rigid_object;
  keys.add_object(std::move(o));
}

}  // namespace splatsim
