#include "rigid/robot_info.hpp"

#include <filesystem>
#include <sstream>

#include <nlohmann/json.hpp>

#include "rigid/mjcf_loader.hpp"
#include "rigid/urdf_loader.hpp"

namespace splatsim::rigid {

namespace {

struct Loaded {
  ArticulationModel model;
  std::vector<std::string> unsupported, inferred, keyframes;
  bool urdf = false;
};

std::string lower_ext(const std::string& path) {
  std::string e = std::filesystem::path(path).extension().string();
  for (char& c : e) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return e;
}

Loaded load(const std::string& path) {
  Loaded l;
  if (lower_ext(path) == ".urdf") {
    UrdfLoadOptions opt;
    opt.visual_shapes = true;  // as a run loads it: <visual> geometry is drawn, never collided
    UrdfLoadResult r = load_urdf(path, opt);
    l.urdf = true;
    l.model = std::move(r.model);
    l.unsupported = std::move(r.unsupported);
    l.inferred = std::move(r.inferred_inertia);
  } else {
    MjcfLoadResult r = load_mjcf(path);
    l.model = std::move(r.model);
    l.unsupported = std::move(r.unsupported);
    for (const MjcfKeyframe& k : r.keyframes) l.keyframes.push_back(k.name);
  }
  return l;
}

const char* joint_name(JointType t) {
  switch (t) {
    case JointType::Fixed: return "fixed";
    case JointType::Hinge: return "hinge";
    case JointType::Slide: return "slide";
    case JointType::Ball: return "ball";
    case JointType::Free: return "free";
  }
  return "?";
}

const char* shape_name(ShapeType t) {
  switch (t) {
    case ShapeType::Sphere: return "sphere";
    case ShapeType::Box: return "box";
    case ShapeType::Capsule: return "capsule";
    case ShapeType::Cylinder: return "cylinder";
    case ShapeType::Mesh: return "mesh";
  }
  return "?";
}

const char* actuator_name(ActuatorType t) {
  return t == ActuatorType::Motor ? "motor" : t == ActuatorType::Position ? "position" : "velocity";
}

nlohmann::json describe(const std::string& path) {
  const Loaded l = load(path);
  const ArticulationModel& m = l.model;
  nlohmann::json j;
  j["path"] = path;
  j["name"] = m.name;
  j["nq"] = m.nq;
  j["nv"] = m.nv;
  // The root welded to the world counts alike in both formats: a URDF's root link (and what fixed
  // joints attach to it) is merged into the world body, its frame a site there; an MJCF body
  // without joints under <worldbody> (and fixed bodies below it) is a fixed link of its own. Both
  // are listed as welded and count as no body, joint or mass.
  std::vector<bool> welded(static_cast<std::size_t>(m.nlinks()), false);
  nlohmann::json welded_names = nlohmann::json::array();
  int welded_bodies = 0;
  for (int i = 0; i < m.nlinks(); ++i) {
    const Link& L = m.links[i];
    welded[i] = L.type == JointType::Fixed && (L.parent < 0 || welded[L.parent]);
    if (welded[i]) ++welded_bodies, welded_names.push_back(m.link_names[i]);
  }
  if (l.urdf)
    for (const Site& st : m.sites)
      if (st.body == 0) welded_names.push_back(st.name);
  j["bodies"] = m.nbodies() - 1 - welded_bodies;
  j["welded"] = welded_names;
  double mass = 0;
  j["joints"] = nlohmann::json::array();
  for (int i = 0; i < m.nlinks(); ++i) {
    const Link& L = m.links[i];
    if (welded[i]) continue;
    mass += L.mass;
    nlohmann::json jl = {{"name", m.link_names[i]}, {"type", joint_name(L.type)},
                         {"parent", L.parent < 0 ? std::string("world") : m.link_names[L.parent]}, {"mass", L.mass}};
    if (L.limited) jl["range"] = {L.range[0], L.range[1]};
    if (L.damping > 0) jl["damping"] = L.damping;
    if (L.armature > 0) jl["armature"] = L.armature;
    j["joints"].push_back(jl);
  }
  j["mass"] = mass;
  nlohmann::json shapes = nlohmann::json::object(), colliding = nlohmann::json::object(), visual = nlohmann::json::object();
  for (const CollisionShape& s : m.shapes) {
    shapes[shape_name(s.type)] = shapes.value(shape_name(s.type), 0) + 1;
    nlohmann::json& kind = shape_collides(s) ? colliding : visual;  // contype = conaffinity = 0: drawn, never collided
    kind[shape_name(s.type)] = kind.value(shape_name(s.type), 0) + 1;
  }
  j["shapes"] = shapes;
  j["colliding_shapes"] = colliding;
  j["visual_shapes"] = visual;
  j["ground_plane"] = m.ground.present;
  j["actuators"] = nlohmann::json::array();
  for (const Actuator& a : m.actuators)
    j["actuators"].push_back({{"name", a.name}, {"type", actuator_name(a.type)}, {"joint", m.link_names[a.link]}, {"gear", a.gear}});
  j["timestep"] = m.timestep;
  j["gravity"] = {m.gravity[0], m.gravity[1], m.gravity[2]};
  j["skipped"] = l.unsupported;
  j["keyframes"] = l.keyframes;
  j["inertia_from_geometry"] = l.inferred;
  return j;
}

}  // namespace

bool looks_like_robot_path(const std::string& path) {
  const std::string e = lower_ext(path);
  return e == ".urdf" || e == ".xml" || e == ".mjcf";
}

std::string robot_info_json(const std::string& path) { return describe(path).dump(2); }

std::string robot_info_text(const std::string& path) {
  const nlohmann::json j = describe(path);
  std::ostringstream os;
  os << "robot:      " << j["name"].get<std::string>() << " (" << path << ")\n";
  os << "dofs:       nq " << j["nq"] << ", nv " << j["nv"] << ", " << j["bodies"] << " bodies, " << j["mass"].get<double>()
     << " kg\n";
  os << "joints:\n";
  for (const auto& jl : j["joints"]) {
    os << "  " << jl["name"].get<std::string>() << "  " << jl["type"].get<std::string>() << "  parent "
       << jl["parent"].get<std::string>() << "  mass " << jl["mass"].get<double>() << " kg";
    if (jl.contains("range")) os << "  range [" << jl["range"][0].get<double>() << ", " << jl["range"][1].get<double>() << "]";
    os << "\n";
  }
  if (!j["welded"].empty()) {
    os << "welded to the world (not counted above):";
    for (const auto& w : j["welded"]) os << " " << w.get<std::string>();
    os << "\n";
  }
  os << "shapes:     colliding";
  if (j["colliding_shapes"].empty()) os << " none";
  for (auto it = j["colliding_shapes"].begin(); it != j["colliding_shapes"].end(); ++it) os << " " << it.value() << " " << it.key();
  if (j["ground_plane"].get<bool>()) os << " + ground plane";
  if (!j["visual_shapes"].empty()) {
    os << "; visual only (never collide)";
    for (auto it = j["visual_shapes"].begin(); it != j["visual_shapes"].end(); ++it) os << " " << it.value() << " " << it.key();
  }
  os << "\nactuators:  " << j["actuators"].size();
  for (const auto& a : j["actuators"])
    os << "\n  " << a["name"].get<std::string>() << "  " << a["type"].get<std::string>() << " on " << a["joint"].get<std::string>()
       << "  gear " << a["gear"].get<double>();
  if (!j["keyframes"].empty()) {
    os << "\nkeyframes: ";
    for (const auto& k : j["keyframes"]) os << " \"" << k.get<std::string>() << "\"";
  }
  if (!j["skipped"].empty()) {
    os << "\nskipped:   ";
    for (const auto& s : j["skipped"]) os << " " << s.get<std::string>() << ";";
  }
  if (!j["inertia_from_geometry"].empty()) {
    os << "\ninertia from collision geometry (1000 kg/m^3):";
    for (const auto& s : j["inertia_from_geometry"]) os << " " << s.get<std::string>();
  }
  return os.str();
}

}  // namespace splatsim::rigid
