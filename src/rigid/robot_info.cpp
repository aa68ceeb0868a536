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
  std::vector<std::string> unsupported, inferred;
};

std::string lower_ext(const std::string& path) {
  std::string e = std::filesystem::path(path).extension().string();
  for (char& c : e) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return e;
}

Loaded load(const std::string& path) {
  Loaded l;
  if (lower_ext(path) == ".urdf") {
    UrdfLoadResult r = load_urdf(path);
    l.model = std::move(r.model);
    l.unsupported = std::move(r.unsupported);
    l.inferred = std::move(r.inferred_inertia);
  } else {
    MjcfLoadResult r = load_mjcf(path);
    l.model = std::move(r.model);
    l.unsupported = std::move(r.unsupported);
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
  j["bodies"] = m.nbodies() - 1;
  double mass = 0;
  j["joints"] = nlohmann::json::array();
  for (int i = 0; i < m.nlinks(); ++i) {
    const Link& L = m.links[i];
    mass += L.mass;
    nlohmann::json jl = {{"name", m.link_names[i]}, {"type", joint_name(L.type)},
                         {"parent", L.parent < 0 ? std::string("world") : m.link_names[L.parent]}, {"mass", L.mass}};
    if (L.limited) jl["range"] = {L.range[0], L.range[1]};
    if (L.damping > 0) jl["damping"] = L.damping;
    if (L.armature > 0) jl["armature"] = L.armature;
    j["joints"].push_back(jl);
  }
  j["mass"] = mass;
  nlohmann::json shapes = nlohmann::json::object();
  for (const CollisionShape& s : m.shapes) shapes[shape_name(s.type)] = shapes.value(shape_name(s.type), 0) + 1;
  j["shapes"] = shapes;
  j["ground_plane"] = m.ground.present;
  j["actuators"] = nlohmann::json::array();
  for (const Actuator& a : m.actuators)
    j["actuators"].push_back({{"name", a.name}, {"type", actuator_name(a.type)}, {"joint", m.link_names[a.link]}, {"gear", a.gear}});
  j["timestep"] = m.timestep;
  j["gravity"] = {m.gravity[0], m.gravity[1], m.gravity[2]};
  j["skipped"] = l.unsupported;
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
  os << "shapes:    ";
  for (auto it = j["shapes"].begin(); it != j["shapes"].end(); ++it) os << " " << it.value() << " " << it.key();
  if (j["ground_plane"].get<bool>()) os << " + ground plane";
  os << "\nactuators:  " << j["actuators"].size();
  for (const auto& a : j["actuators"])
    os << "\n  " << a["name"].get<std::string>() << "  " << a["type"].get<std::string>() << " on " << a["joint"].get<std::string>()
       << "  gear " << a["gear"].get<double>();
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
