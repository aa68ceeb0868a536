#include "rigid/mjcf_loader.hpp"

#include <tinyxml2.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <map>
#include <memory>
#include <set>
#include <sstream>

#include "assets/mesh.hpp"
#include "common/errors.hpp"
#include "rigid/dynamics.hpp"
#include "rigid/mass_properties.hpp"

namespace splatsim::rigid {

namespace {

using tinyxml2::XMLDocument;
using tinyxml2::XMLElement;
using tinyxml2::XMLNode;

constexpr double kPi = 3.14159265358979323846;

std::string dir_of(const std::string& p) {
  const auto s = p.find_last_of('/');
  return s == std::string::npos ? std::string(".") : p.substr(0, s);
}

void quat_mul(const double* a, const double* b, double* o) {
  const double r[4] = {a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
                       a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
                       a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
                       a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0]};
  for (int k = 0; k < 4; ++k) o[k] = r[k];
}

void quat_normalize(double* q) {
  const double n = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  if (n < 1e-15) {
    q[0] = 1; q[1] = q[2] = q[3] = 0;
    return;
  }
  for (int k = 0; k < 4; ++k) q[k] /= n;
}

void axis_angle_quat(V3 a, double ang, double* q) {
  const double n = norm(a);
  if (n > 0) a = (1.0 / n) * a;
  q[0] = std::cos(ang / 2);
  for (int k = 0; k < 3; ++k) q[1 + k] = a[k] * std::sin(ang / 2);
}

// Minimal rotation taking +z to vec (MuJoCo's mjuu_z2quat).
void z2quat(V3 v, double* q) {
  const double n = norm(v);
  q[0] = 1; q[1] = q[2] = q[3] = 0;
  if (n < 1e-15) return;
  v = (1.0 / n) * v;
  V3 ax{{-v[1], v[0], 0}};
  const double s = norm(ax);
  if (s < 1e-10) {
    if (v[2] < 0) { q[0] = 0; q[1] = 1; }
    return;
  }
  axis_angle_quat((1.0 / s) * ax, std::acos(std::max(-1.0, std::min(1.0, v[2]))), q);
}

struct Geom {
  std::string type;
  double size[3] = {0, 0, 0};
  V3 pos{{0, 0, 0}};
  double quat[4] = {1, 0, 0, 0};
  double mass = -1, density = 1000;
  double friction = 1;  // MuJoCo's default sliding friction
  unsigned contype = 1, conaffinity = 1;
  int mesh = -1;        // index into the model's meshes
  int line = 0;
};

struct MeshAsset {
  std::string file;
  V3 scale{{1, 1, 1}};
  int index = -1;  // into the model's meshes once loaded
};

class Loader {
 public:
  explicit Loader(std::string path) : path_(std::move(path)) {}

  MjcfLoadResult run() {
    if (doc_.LoadFile(path_.c_str()) != tinyxml2::XML_SUCCESS)
      throw InputError(path_ + ": cannot read MJCF: " + (doc_.ErrorStr() ? doc_.ErrorStr() : "unknown error"));
    XMLElement* root = doc_.RootElement();
    if (!root || std::strcmp(root->Name(), "mujoco") != 0)
      throw InputError(path_ + ": root element is not <mujoco>");
    {
      std::error_code ec;
      std::vector<std::string> chain = {std::filesystem::weakly_canonical(path_, ec).string()};
      expand_includes(root, dir_of(path_), chain);
    }
    res_.model.name = root->Attribute("model") ? root->Attribute("model") : "";
    // Pass 1: compiler and defaults (they apply wherever they appear in the file).
    for (XMLElement* e = root->FirstChildElement(); e; e = e->NextSiblingElement()) {
      const std::string t = e->Name();
      if (t == "compiler") parse_compiler(e);
    }
    for (XMLElement* e = root->FirstChildElement("asset"); e; e = e->NextSiblingElement("asset")) parse_asset(e);
    defaults_["main"];
    for (XMLElement* e = root->FirstChildElement("default"); e; e = e->NextSiblingElement("default"))
      parse_default(e, "", true);
    ArticulationModel& m = res_.model;
    m.body_names.push_back("world");
    m.body_link.push_back(-1);
    bool have_world = false;
    std::vector<XMLElement*> contacts, actuators, keyframes;
    for (XMLElement* e = root->FirstChildElement(); e; e = e->NextSiblingElement()) {
      const std::string t = e->Name();
      if (t == "compiler" || t == "default" || t == "asset") continue;
      if (t == "contact") {
        contacts.push_back(e);
      } else if (t == "actuator") {
        actuators.push_back(e);
      } else if (t == "option") {
        parse_option(e);
      } else if (t == "worldbody") {
        have_world = true;
        parse_children(e, 0, -1, "main", true);
      } else if (t == "keyframe") {
        keyframes.push_back(e);
      } else {
        note(t);
      }
    }
    if (!have_world) throw InputError(path_ + ": no <worldbody>");
    for (XMLElement* e : contacts) parse_contact(e);
    for (XMLElement* e : actuators) parse_actuators(e);
    m.finalize_addresses();
    // Free joints start at their file pose.
    for (std::size_t i = 0; i < m.links.size(); ++i) {
      const Link& L = m.links[i];
      if (L.type != JointType::Free) continue;
      const auto& fp = free_pose_[static_cast<int>(i)];
      for (int k = 0; k < 7; ++k) m.qpos0[L.qadr + k] = fp[k];
    }
    for (XMLElement* e : keyframes) parse_keyframes(e);
    for (const auto& [what, count] : ignored_)
      res_.unsupported.push_back(what + " (" + std::to_string(count) + " " + what.substr(1, what.find(' ') - 1) +
                                 (count == 1 ? "" : "s") + ")");
    std::sort(res_.unsupported.begin(), res_.unsupported.end());
    return res_;
  }

 private:
  using AttrMap = std::map<std::string, std::string>;
  std::string path_;
  XMLDocument doc_;
  bool degree_ = true;
  std::string eulerseq_ = "xyz";
  std::string inertiafromgeom_ = "auto";
  std::string meshdir_;
  std::map<std::string, MeshAsset> mesh_assets_;
  std::map<std::string, std::map<std::string, AttrMap>> defaults_;  // class -> tag -> attrs
  std::set<std::string> noted_;
  std::map<int, std::vector<double>> free_pose_;
  std::vector<TriMesh> mesh_meshes_;  // the loaded meshes (mass properties), parallel to model.meshes
  std::map<std::string, int> ignored_;  // "<joint frictionloss>" -> elements that carry it
  MjcfLoadResult res_;

  [[noreturn]] void fail(const XMLElement* e, const std::string& msg) const {
    std::ostringstream o;
    o << path_ << ": <" << (e ? e->Name() : "?") << ">";
    if (e) o << " (line " << e->GetLineNum() << ")";
    o << ": " << msg;
    throw InputError(o.str());
  }

  void note(const std::string& tag) {
    if (noted_.insert(tag).second) res_.unsupported.push_back(tag);
  }

  // Counts element e (of default class cls) when it carries attribute `name`, which this model
  // ignores though it changes MuJoCo's physics; `unless`: the value (all its numbers) that
  // changes nothing, e.g. frictionloss 0 (nullptr: any value counts).
  void ignored(const XMLElement* e, const std::string& cls, const char* name, const char* unless = nullptr) {
    const char* v = attr(e, cls, name);
    if (!v) return;
    if (unless) {
      const double keep = std::strtod(unless, nullptr);
      bool all = true;
      for (double x : nums(e, name, v)) all = all && x == keep;
      if (all) return;
    }
    ++ignored_["<" + std::string(e->Name()) + " " + name + ">"];
  }

  // <keyframe><key name time qpos qvel act mocap_pos mocap_quat ctrl>: the name and qpos (nq
  // numbers, absent: the model's reference qpos0; another count is the key's `problem`); the rest
  // is noted as skipped.
  void parse_keyframes(XMLElement* k) {
    const ArticulationModel& m = res_.model;
    for (XMLElement* e = k->FirstChildElement(); e; e = e->NextSiblingElement()) {
      if (std::strcmp(e->Name(), "key") != 0) {
        note(std::string("keyframe/") + e->Name());
        continue;
      }
      MjcfKeyframe key;
      key.name = e->Attribute("name") ? e->Attribute("name") : "";
      key.line = e->GetLineNum();
      key.qpos = m.qpos0;
      if (const char* q = e->Attribute("qpos")) {
        key.qpos = nums(e, "qpos", q);
        if (static_cast<int>(key.qpos.size()) != m.nq)  // an error only for a scene that starts there
          key.problem = path_ + ": <key> (line " + std::to_string(key.line) + "): qpos has " +
                        std::to_string(key.qpos.size()) + " numbers, the model's nq is " + std::to_string(m.nq);
      }
      for (const char* a : {"qvel", "act", "mocap_pos", "mocap_quat", "ctrl"})
        if (e->Attribute(a)) note(std::string("keyframe/key ") + a);
      res_.keyframes.push_back(std::move(key));
    }
  }

  // Replaces every <include file=...> under parent by the included file's children, each
  // included file expanded first (its own includes resolve against the main file's directory,
  // as in MuJoCo). chain: the files being expanded, outermost first, so a file that includes
  // itself, directly or through others, is an error naming the chain instead of a recursion
  // until memory runs out.
  void expand_includes(XMLElement* parent, const std::string& dir, std::vector<std::string>& chain) {
    for (XMLElement* e = parent->FirstChildElement(); e;) {
      if (std::strcmp(e->Name(), "include") != 0) {
        expand_includes(e, dir, chain);
        e = e->NextSiblingElement();
        continue;
      }
      const char* f = e->Attribute("file");
      if (!f) fail(e, "missing attribute 'file'");
      const std::string fp = (f[0] == '/') ? std::string(f) : dir + "/" + f;
      std::error_code ec;
      const std::string key = std::filesystem::weakly_canonical(fp, ec).string();
      if (std::find(chain.begin(), chain.end(), key) != chain.end()) {
        std::string cycle;
        for (const std::string& c : chain) cycle += c + " -> ";
        fail(e, "include cycle: " + cycle + key);
      }
      if (chain.size() > 16) fail(e, "include nesting too deep (more than 16 levels)");
      auto inc = std::make_unique<XMLDocument>();
      if (inc->LoadFile(fp.c_str()) != tinyxml2::XML_SUCCESS)
        fail(e, "cannot read included file '" + fp + "': " + (inc->ErrorStr() ? inc->ErrorStr() : ""));
      XMLElement* ir = inc->RootElement();
      if (!ir || std::strcmp(ir->Name(), "mujoco") != 0) fail(e, "included file '" + fp + "' has no <mujoco> root");
      chain.push_back(key);
      expand_includes(ir, dir, chain);
      chain.pop_back();
      XMLNode* after = e;
      for (XMLElement* c = ir->FirstChildElement(); c; c = c->NextSiblingElement()) {
        XMLNode* cl = c->DeepClone(&doc_);
        parent->InsertAfterChild(after, cl);
        after = cl;
      }
      XMLElement* next = e->NextSiblingElement();
      parent->DeleteChild(e);
      e = next;  // the inserted elements are expanded already
    }
  }

  void parse_compiler(XMLElement* e) {
    if (const char* a = e->Attribute("angle")) {
      if (!std::strcmp(a, "degree")) degree_ = true;
      else if (!std::strcmp(a, "radian")) degree_ = false;
      else fail(e, std::string("angle must be 'degree' or 'radian', got '") + a + "'");
    }
    if (const char* s = e->Attribute("eulerseq")) {
      eulerseq_ = s;
      if (eulerseq_.size() != 3 || eulerseq_.find_first_not_of("xyzXYZ") != std::string::npos)
        fail(e, "bad eulerseq '" + eulerseq_ + "'");
    }
    if (const char* s = e->Attribute("inertiafromgeom")) inertiafromgeom_ = s;
    if (const char* s = e->Attribute("meshdir")) meshdir_ = s;
    else if (const char* a = e->Attribute("assetdir")) meshdir_ = a;
  }

  // <asset><mesh name file scale>: loaded when a geom first uses it. Other assets are skipped.
  void parse_asset(XMLElement* a) {
    for (XMLElement* e = a->FirstChildElement(); e; e = e->NextSiblingElement()) {
      if (std::strcmp(e->Name(), "mesh") != 0) {
        note(std::string("asset/") + e->Name());
        continue;
      }
      const char* f = e->Attribute("file");
      if (!f) fail(e, "mesh without attribute 'file' (vertex lists are not supported)");
      std::string file = f;
      if (file.empty() || file[0] != '/') {
        std::string dir = meshdir_.empty() ? dir_of(path_) : (meshdir_[0] == '/' ? meshdir_ : dir_of(path_) + "/" + meshdir_);
        file = dir + "/" + file;
      }
      MeshAsset ma;
      ma.file = file;
      double v[3];
      if (get(e, "main", "scale", 3, v)) ma.scale = V3{{v[0], v[1], v[2]}};
      std::string name;
      if (const char* n = e->Attribute("name")) {
        name = n;
      } else {  // MuJoCo: the file name without directory and extension
        name = f;
        const auto sl = name.find_last_of('/');
        if (sl != std::string::npos) name = name.substr(sl + 1);
        const auto dot = name.find_last_of('.');
        if (dot != std::string::npos) name = name.substr(0, dot);
      }
      mesh_assets_[name] = ma;
    }
  }

  int mesh_index(XMLElement* g, const std::string& name) {
    auto it = mesh_assets_.find(name);
    if (it == mesh_assets_.end()) fail(g, "unknown mesh '" + name + "'");
    MeshAsset& ma = it->second;
    if (ma.index >= 0) return ma.index;
    const MeshTransform xf = MeshTransform::from_trs({0, 0, 0}, {1, 0, 0, 0}, {ma.scale[0], ma.scale[1], ma.scale[2]});
    LoadedMesh lm;
    try {
      lm = load_mesh(ma.file, xf);
    } catch (const InputError& err) {
      fail(g, std::string("mesh '") + name + "': " + err.what());
    }
    if (const std::string w = mesh_warning(lm.report, ma.file); !w.empty()) note(w);
    ShapeMesh sm;
    sm.file = ma.file;
    sm.scale = ma.scale;
    for (const auto& v : lm.mesh.vertices) sm.vertices.push_back(V3{{v[0], v[1], v[2]}});
    for (const auto& f : lm.mesh.faces)
      for (int k = 0; k < 3; ++k) sm.triangles.push_back(static_cast<int>(f[k]));
    res_.model.meshes.push_back(std::move(sm));
    mesh_meshes_.push_back(std::move(lm.mesh));
    ma.index = static_cast<int>(res_.model.meshes.size()) - 1;
    return ma.index;
  }

  // <contact><exclude body1 body2>; <pair> is not supported.
  void parse_contact(XMLElement* c) {
    ArticulationModel& m = res_.model;
    for (XMLElement* e = c->FirstChildElement(); e; e = e->NextSiblingElement()) {
      if (std::strcmp(e->Name(), "exclude") != 0) {
        note(std::string("contact/") + e->Name());
        continue;
      }
      const char* b1 = e->Attribute("body1");
      const char* b2 = e->Attribute("body2");
      if (!b1 || !b2) fail(e, "exclude needs body1 and body2");
      const int i1 = m.body_index(b1), i2 = m.body_index(b2);
      if (i1 < 0) fail(e, std::string("unknown body1 '") + b1 + "'");
      if (i2 < 0) fail(e, std::string("unknown body2 '") + b2 + "'");
      m.contact_excludes.push_back({i1, i2});
    }
  }

  // <actuator>: motor, position and velocity on hinge/slide joints; other kinds are listed.
  void parse_actuators(XMLElement* a) {
    ArticulationModel& m = res_.model;
    for (XMLElement* e = a->FirstChildElement(); e; e = e->NextSiblingElement()) {
      const std::string tag = e->Name();
      Actuator act;
      if (tag == "motor") act.type = ActuatorType::Motor;
      else if (tag == "position") act.type = ActuatorType::Position;
      else if (tag == "velocity") act.type = ActuatorType::Velocity;
      else {
        note("actuator/" + tag);
        continue;
      }
      const std::string cls = elem_class(e, "main");
      const char* joint = attr(e, cls, "joint");
      if (!joint) {
        note("actuator/" + tag + " without joint (tendon, site or body transmission)");
        continue;
      }
      act.link = m.link_index(joint);
      if (act.link < 0) fail(e, std::string("unknown joint '") + joint + "'");
      const JointType jt = m.links[act.link].type;
      if (jt != JointType::Hinge && jt != JointType::Slide) fail(e, std::string("joint '") + joint + "' is not a hinge or slide");
      act.name = e->Attribute("name") ? e->Attribute("name") : joint;
      double x[6];
      if (get(e, cls, "gear", 6, x, 1)) act.gear = x[0];  // the joint component of the 6-vector
      if (get(e, cls, "kp", 1, x)) act.kp = x[0];
      if (act.type == ActuatorType::Position && !attr(e, cls, "kp")) act.kp = 1;  // MuJoCo's default
      if (get(e, cls, "kv", 1, x)) act.kv = x[0];
      if (act.type == ActuatorType::Velocity && !attr(e, cls, "kv")) act.kv = 1;
      const char* cl = attr(e, cls, "ctrllimited");
      // "auto" or absent: limited when a range is given (MuJoCo's autolimits).
      act.ctrllimited = cl ? (!std::strcmp(cl, "true") || (!std::strcmp(cl, "auto") && attr(e, cls, "ctrlrange")))
                           : attr(e, cls, "ctrlrange") != nullptr;
      if (act.ctrllimited && !get(e, cls, "ctrlrange", 2, act.ctrlrange)) fail(e, "ctrllimited needs ctrlrange");
      const char* fl = attr(e, cls, "forcelimited");
      act.forcelimited = fl ? (!std::strcmp(fl, "true") || (!std::strcmp(fl, "auto") && attr(e, cls, "forcerange")))
                            : attr(e, cls, "forcerange") != nullptr;
      if (act.forcelimited && !get(e, cls, "forcerange", 2, act.forcerange)) fail(e, "forcelimited needs forcerange");
      m.actuators.push_back(act);
    }
  }

  // A collision shape for geom G on `link` (-1: a worldbody geom, posed in the world); a
  // worldbody plane at z = 0 facing +z becomes the model's ground.
  void add_shape(const XMLElement* g, const Geom& G, int link) {
    ArticulationModel& m = res_.model;
    CollisionShape s;
    s.link = link;
    s.pos = G.pos;
    for (int k = 0; k < 4; ++k) s.quat[k] = G.quat[k];
    s.size = V3{{G.size[0], G.size[1], G.size[2]}};
    s.friction = G.friction;
    s.contype = G.contype;
    s.conaffinity = G.conaffinity;
    if (G.type == "plane") {
      const M3 R = quat_to_mat(G.quat);
      if (link >= 0 || std::abs(G.pos[2]) > 1e-12 || R(2, 2) < 1 - 1e-12 || m.ground.present) {
        note("geom type=plane (only one worldbody plane at z = 0 facing +z, the ground)");
        return;
      }
      m.ground.present = true;
      m.ground.friction = G.friction;
      m.ground.contype = G.contype;
      m.ground.conaffinity = G.conaffinity;
      return;
    }
    if (G.type == "sphere") s.type = ShapeType::Sphere;
    else if (G.type == "box") s.type = ShapeType::Box;
    else if (G.type == "capsule") s.type = ShapeType::Capsule;
    else if (G.type == "cylinder") s.type = ShapeType::Cylinder;
    else if (G.type == "mesh") { s.type = ShapeType::Mesh; s.mesh = G.mesh; }
    else {
      note("geom type=" + G.type + " (no collision shape)");
      return;
    }
    for (int k = 0; k < (s.type == ShapeType::Box ? 3 : s.type == ShapeType::Sphere ? 1 : s.type == ShapeType::Mesh ? 0 : 2); ++k)
      if (!(s.size[k] > 0)) fail(g, "geom size must be > 0");
    m.shapes.push_back(s);
  }

  void parse_default(XMLElement* d, const std::string& parent, bool top) {
    const char* c = d->Attribute("class");
    std::string cls = c ? c : (top ? "main" : "");
    if (cls.empty()) fail(d, "nested <default> needs a class");
    if (!top || cls != "main") defaults_[cls] = defaults_[parent.empty() ? "main" : parent];
    for (XMLElement* e = d->FirstChildElement(); e; e = e->NextSiblingElement()) {
      if (!std::strcmp(e->Name(), "default")) {
        parse_default(e, cls, false);
        continue;
      }
      AttrMap& am = defaults_[cls][e->Name()];
      for (const tinyxml2::XMLAttribute* a = e->FirstAttribute(); a; a = a->Next()) am[a->Name()] = a->Value();
    }
  }

  const char* attr(const XMLElement* e, const std::string& cls, const char* name) const {
    if (const char* v = e->Attribute(name)) return v;
    auto ci = defaults_.find(cls);
    if (ci == defaults_.end()) return nullptr;
    auto ti = ci->second.find(e->Name());
    if (ti == ci->second.end()) return nullptr;
    auto ai = ti->second.find(name);
    return ai == ti->second.end() ? nullptr : ai->second.c_str();
  }

  std::string elem_class(const XMLElement* e, const std::string& childclass) const {
    if (const char* c = e->Attribute("class")) {
      if (!defaults_.count(c)) fail(e, std::string("unknown default class '") + c + "'");
      return c;
    }
    return childclass;
  }

  std::vector<double> nums(const XMLElement* e, const char* name, const char* s) const {
    std::vector<double> v;
    const char* p = s;
    while (*p) {
      while (*p == ' ' || *p == '\t' || *p == '\n' || *p == '\r') ++p;
      if (!*p) break;
      char* end = nullptr;
      const double x = std::strtod(p, &end);
      if (end == p) fail(e, std::string("attribute '") + name + "': not a number list: '" + s + "'");
      if (!std::isfinite(x)) fail(e, std::string("attribute '") + name + "': non-finite value");
      v.push_back(x);
      p = end;
    }
    return v;
  }

  // Reads exactly n numbers (or at most n, at least `min_n`, when min_n >= 0).
  bool get(const XMLElement* e, const std::string& cls, const char* name, int n, double* out, int min_n = -1) const {
    const char* s = attr(e, cls, name);
    if (!s) return false;
    auto v = nums(e, name, s);
    const int lo = min_n >= 0 ? min_n : n;
    if (static_cast<int>(v.size()) < lo || static_cast<int>(v.size()) > n)
      fail(e, std::string("attribute '") + name + "' needs " + std::to_string(n) + " numbers, got " +
                  std::to_string(v.size()));
    for (std::size_t k = 0; k < v.size(); ++k) out[k] = v[k];
    return true;
  }

  double angle(double a) const { return degree_ ? a * kPi / 180.0 : a; }

  // Orientation attributes of a body/geom/site/inertial; returns false if none present.
  bool orientation(const XMLElement* e, const std::string& cls, double* q) const {
    double v[6];
    int count = 0;
    q[0] = 1; q[1] = q[2] = q[3] = 0;
    if (get(e, cls, "quat", 4, v)) {
      for (int k = 0; k < 4; ++k) q[k] = v[k];
      quat_normalize(q);
      ++count;
    }
    if (get(e, cls, "axisangle", 4, v)) {
      axis_angle_quat(V3{{v[0], v[1], v[2]}}, angle(v[3]), q);
      ++count;
    }
    if (get(e, cls, "euler", 3, v)) {
      double r[4] = {1, 0, 0, 0};
      for (int i = 0; i < 3; ++i) {
        const char c = eulerseq_[i];
        V3 ax{{0, 0, 0}};
        ax[std::tolower(c) - 'x'] = 1;
        double qi[4];
        axis_angle_quat(ax, angle(v[i]), qi);
        if (std::islower(c)) quat_mul(r, qi, r);  // intrinsic: about the moving axes
        else quat_mul(qi, r, r);                   // extrinsic: about the fixed axes
      }
      for (int k = 0; k < 4; ++k) q[k] = r[k];
      ++count;
    }
    if (get(e, cls, "xyaxes", 6, v)) {
      V3 x{{v[0], v[1], v[2]}}, y{{v[3], v[4], v[5]}};
      if (norm(x) < 1e-12) fail(e, "xyaxes: zero x axis");
      x = (1.0 / norm(x)) * x;
      y = y - dot(x, y) * x;
      if (norm(y) < 1e-12) fail(e, "xyaxes: y parallel to x");
      y = (1.0 / norm(y)) * y;
      const V3 z = cross(x, y);
      M3 R;
      for (int k = 0; k < 3; ++k) { R(k, 0) = x[k]; R(k, 1) = y[k]; R(k, 2) = z[k]; }
      mat_to_quat(R, q);
      ++count;
    }
    if (get(e, cls, "zaxis", 3, v)) {
      z2quat(V3{{v[0], v[1], v[2]}}, q);
      ++count;
    }
    if (count > 1) fail(e, "more than one orientation given");
    return count == 1;
  }

  void parse_option(XMLElement* e) {
    double v[3];
    if (get(e, "main", "timestep", 1, v)) {
      if (!(v[0] > 0)) fail(e, "timestep must be > 0");
      res_.model.timestep = v[0];
    }
    if (get(e, "main", "gravity", 3, v)) res_.model.gravity = V3{{v[0], v[1], v[2]}};
  }

  Geom parse_geom(XMLElement* g, const std::string& cls) {
    Geom G;
    const char* t = attr(g, cls, "type");
    G.type = t ? t : "sphere";
    double v[6];
    get(g, cls, "size", 3, G.size, 1);
    if (get(g, cls, "pos", 3, v)) G.pos = V3{{v[0], v[1], v[2]}};
    orientation(g, cls, G.quat);
    if (get(g, cls, "fromto", 6, v)) {
      if (G.type != "capsule" && G.type != "cylinder" && G.type != "box" && G.type != "ellipsoid")
        fail(g, "fromto is only valid for capsule, cylinder, box and ellipsoid");
      const V3 a{{v[0], v[1], v[2]}}, b{{v[3], v[4], v[5]}};
      G.pos = 0.5 * (a + b);
      const V3 d = b - a;
      z2quat(d, G.quat);
      if (G.type == "capsule" || G.type == "cylinder") G.size[1] = 0.5 * norm(d);
      else { G.size[1] = G.size[0]; G.size[2] = 0.5 * norm(d); }  // box/ellipsoid: square section
    }
    if (get(g, cls, "mass", 1, v)) {
      if (v[0] < 0) fail(g, "mass must be >= 0");
      G.mass = v[0];
    }
    if (get(g, cls, "density", 1, v)) {
      if (v[0] < 0) fail(g, "density must be >= 0");
      G.density = v[0];
    }
    if (get(g, cls, "friction", 3, v, 1)) {
      if (v[0] < 0) fail(g, "friction must be >= 0");
      G.friction = v[0];
    }
    auto mask = [&](const char* name, unsigned& out) {
      if (!get(g, cls, name, 1, v)) return;
      if (v[0] < 0 || v[0] != std::floor(v[0]) || v[0] > 4294967295.0)
        fail(g, std::string("attribute '") + name + "' must be a non-negative integer");
      out = static_cast<unsigned>(v[0]);
    };
    mask("contype", G.contype);
    mask("conaffinity", G.conaffinity);
    ignored(g, cls, "condim", "3");
    ignored(g, cls, "margin", "0");
    ignored(g, cls, "gap", "0");
    for (const char* a : {"solref", "solimp"}) ignored(g, cls, a);
    if (G.type == "mesh") {
      const char* mn = attr(g, cls, "mesh");
      if (!mn) fail(g, "mesh geom without attribute 'mesh'");
      G.mesh = mesh_index(g, mn);
    }
    G.line = g->GetLineNum();
    return G;
  }

  // Volume and unit-density principal inertia (geom frame) of a geom, MuJoCo 2.2's formulas.
  // Mesh geoms: their centre of volume `com` and unit-density inertia `Ifull` (about com, geom
  // axes) from the mesh; primitives: com = 0 and principal moments I.
  bool geom_volume_inertia(const XMLElement* e, const Geom& G, double& vol, double I[3], V3& com, M3& Ifull) {
    const double* s = G.size;
    com = V3{{0, 0, 0}};
    Ifull = zero3<double>();
    if (G.type == "sphere") {
      vol = 4 * kPi * s[0] * s[0] * s[0] / 3;
      I[0] = I[1] = I[2] = 2 * vol * s[0] * s[0] / 5;
    } else if (G.type == "capsule") {
      const double r = s[0], h = 2 * s[1];
      const double ms = 4 * kPi * r * r * r / 3, mc = kPi * r * r * h;
      vol = ms + mc;
      I[0] = I[1] = mc * (3 * r * r + h * h) / 12 + ms * (2 * r * r / 5 + h * h / 4 + 3 * h * r / 8);
      I[2] = mc * r * r / 2 + ms * 2 * r * r / 5;
    } else if (G.type == "cylinder") {
      const double r = s[0], h = 2 * s[1];
      vol = kPi * r * r * h;
      I[0] = I[1] = vol * (3 * r * r + h * h) / 12;
      I[2] = vol * r * r / 2;
    } else if (G.type == "box") {
      vol = 8 * s[0] * s[1] * s[2];
      I[0] = vol * (s[1] * s[1] + s[2] * s[2]) * 4 / 12;
      I[1] = vol * (s[0] * s[0] + s[2] * s[2]) * 4 / 12;
      I[2] = vol * (s[0] * s[0] + s[1] * s[1]) * 4 / 12;
    } else if (G.type == "ellipsoid") {
      vol = 4 * kPi * s[0] * s[1] * s[2] / 3;
      I[0] = vol * (s[1] * s[1] + s[2] * s[2]) / 5;
      I[1] = vol * (s[0] * s[0] + s[2] * s[2]) / 5;
      I[2] = vol * (s[0] * s[0] + s[1] * s[1]) / 5;
    } else if (G.type == "plane") {
      return false;
    } else if (G.type == "mesh" && G.mesh >= 0) {
      const MassProperties mp = mesh_mass_properties(mesh_meshes_[G.mesh], 1.0, res_.model.meshes[G.mesh].file);
      vol = mp.volume;
      com = mp.com;
      for (int k = 0; k < 3; ++k) I[k] = 0;
      Ifull = mp.inertia;
      return true;
    } else {
      note("geom type=" + G.type + " (no inertia)");
      (void)e;
      return false;
    }
    return true;
  }

  void add_inertia(double m, const V3& c, const M3& Ic, double& M, V3& sum_mc, M3& I_origin) {
    // Accumulates about the body origin: I_o = Ic + m (|c|^2 1 - c c^T).
    M += m;
    sum_mc = sum_mc + m * c;
    M3 sh = dot(c, c) * identity3<double>() - outer(c, c);
    I_origin = I_origin + Ic + m * sh;
  }

  void parse_children(XMLElement* b, int body, int link, const std::string& childclass, bool world) {
    ArticulationModel& m = res_.model;
    std::vector<Geom> geoms;
    bool have_inertial = false;
    double imass = 0;
    V3 ipos{{0, 0, 0}};
    M3 iI{};
    // Joints first (they define this body's links), then child bodies.
    if (!world) {
      std::vector<XMLElement*> joints;
      for (XMLElement* e = b->FirstChildElement(); e; e = e->NextSiblingElement()) {
        const std::string t = e->Name();
        if (t == "joint" || t == "freejoint") joints.push_back(e);
      }
      double bq[4] = {1, 0, 0, 0};
      V3 bp{{0, 0, 0}};
      double v[4];
      if (get(b, childclass, "pos", 3, v)) bp = V3{{v[0], v[1], v[2]}};
      orientation(b, childclass, bq);
      const char* bname = b->Attribute("name");
      const std::string body_name = bname ? bname : ("body" + std::to_string(body));
      if (joints.empty()) {
        Link L;
        L.parent = link;
        L.body = body;
        L.type = JointType::Fixed;
        L.pos = bp;
        for (int k = 0; k < 4; ++k) L.quat[k] = bq[k];
        m.links.push_back(L);
        m.link_names.push_back(body_name);
        link = m.nlinks() - 1;
      }
      for (std::size_t j = 0; j < joints.size(); ++j) {
        XMLElement* je = joints[j];
        const std::string cls = elem_class(je, childclass);
        Link L;
        L.parent = link;
        L.body = body;
        if (j == 0) {
          L.pos = bp;
          for (int k = 0; k < 4; ++k) L.quat[k] = bq[k];
        }
        std::string type = "free";
        if (!std::strcmp(je->Name(), "joint")) {
          const char* t = attr(je, cls, "type");
          type = t ? t : "hinge";
        }
        if (type == "hinge") L.type = JointType::Hinge;
        else if (type == "slide") L.type = JointType::Slide;
        else if (type == "ball") L.type = JointType::Ball;
        else if (type == "free") L.type = JointType::Free;
        else fail(je, "unknown joint type '" + type + "'");
        double x[3];
        if (L.type == JointType::Free) {
          if (link >= 0) fail(je, "a free joint is only allowed in a top-level body");
          if (joints.size() != 1) fail(je, "a free joint must be the body's only joint");
          std::vector<double> fp = {bp[0], bp[1], bp[2], bq[0], bq[1], bq[2], bq[3]};
          free_pose_[m.nlinks()] = fp;
          L.pos = V3{{0, 0, 0}};
          L.quat[0] = 1; L.quat[1] = L.quat[2] = L.quat[3] = 0;
        } else {
          if (get(je, cls, "pos", 3, x)) L.jpos = V3{{x[0], x[1], x[2]}};
          if (get(je, cls, "axis", 3, x)) {
            const V3 a{{x[0], x[1], x[2]}};
            if (norm(a) < 1e-12) fail(je, "zero joint axis");
            L.axis = (1.0 / norm(a)) * a;
          }
        }
        ignored(je, cls, "frictionloss", "0");
        ignored(je, cls, "margin", "0");
        for (const char* a : {"solreflimit", "solimplimit", "solreffriction", "solimpfriction"}) ignored(je, cls, a);
        const bool angular = L.type == JointType::Hinge || L.type == JointType::Ball;
        if (get(je, cls, "ref", 1, x)) L.ref = (L.type == JointType::Hinge) ? angle(x[0]) : x[0];
        if (get(je, cls, "armature", 1, x)) L.armature = x[0];
        if (get(je, cls, "damping", 1, x)) L.damping = x[0];
        if (get(je, cls, "stiffness", 1, x)) L.stiffness = x[0];
        bool have_range = false;
        if (get(je, cls, "range", 2, x)) {
          have_range = true;
          L.range[0] = angular ? angle(x[0]) : x[0];
          L.range[1] = angular ? angle(x[1]) : x[1];
        }
        const char* lim = attr(je, cls, "limited");
        L.limited = lim ? (!std::strcmp(lim, "true") || (!std::strcmp(lim, "auto") && have_range)) : have_range;
        if (L.limited && L.range[0] > L.range[1]) fail(je, "range lower bound exceeds upper bound");
        const char* jn = je->Attribute("name");
        m.links.push_back(L);
        m.link_names.push_back(jn ? jn : body_name + "_joint" + std::to_string(j));
        link = m.nlinks() - 1;
      }
      m.body_link[body] = link;
      // Inertial.
      if (XMLElement* in = b->FirstChildElement("inertial")) {
        have_inertial = true;
        double w[6];
        if (!get(in, childclass, "mass", 1, w)) fail(in, "missing attribute 'mass'");
        if (w[0] < 0) fail(in, "mass must be >= 0");
        imass = w[0];
        if (!get(in, childclass, "pos", 3, w)) fail(in, "missing attribute 'pos'");
        ipos = V3{{w[0], w[1], w[2]}};
        double q[4];
        orientation(in, childclass, q);
        if (get(in, childclass, "diaginertia", 3, w)) {
          const M3 R = quat_to_mat(q);
          iI = R * diag3(w[0], w[1], w[2]) * transpose(R);
        } else if (get(in, childclass, "fullinertia", 6, w)) {
          iI(0, 0) = w[0]; iI(1, 1) = w[1]; iI(2, 2) = w[2];
          iI(0, 1) = iI(1, 0) = w[3];
          iI(0, 2) = iI(2, 0) = w[4];
          iI(1, 2) = iI(2, 1) = w[5];
        } else {
          fail(in, "needs diaginertia or fullinertia");
        }
      }
    }
    for (XMLElement* e = b->FirstChildElement(); e; e = e->NextSiblingElement()) {
      const std::string t = e->Name();
      if (t == "joint" || t == "freejoint" || t == "inertial") continue;
      if (t == "geom") {
        const Geom G = parse_geom(e, elem_class(e, childclass));
        add_shape(e, G, world ? -1 : m.body_link[body]);
        if (!world) geoms.push_back(G);
      } else if (t == "site") {
        const std::string cls = elem_class(e, childclass);
        Site s;
        s.body = body;
        const char* n = e->Attribute("name");
        s.name = n ? n : "";
        double v[3];
        if (get(e, cls, "pos", 3, v)) s.pos = V3{{v[0], v[1], v[2]}};
        orientation(e, cls, s.quat);
        m.sites.push_back(s);
      } else if (t == "body") {
        const char* cc = e->Attribute("childclass");
        std::string ccls = childclass;
        if (cc) {
          if (!defaults_.count(cc)) fail(e, std::string("unknown childclass '") + cc + "'");
          ccls = cc;
        }
        const char* n = e->Attribute("name");
        m.body_names.push_back(n ? n : "body" + std::to_string(m.nbodies()));
        m.body_link.push_back(-1);
        parse_children(e, m.nbodies() - 1, world ? -1 : link, ccls, false);
      } else {
        note(t);
      }
    }
    if (world) return;
    Link& L = m.links[m.body_link[body]];
    if (have_inertial && inertiafromgeom_ != "true") {
      L.mass = imass;
      L.com = ipos;
      L.inertia = iI;
      return;
    }
    if (inertiafromgeom_ == "false") return;
    double M = 0;
    V3 mc{{0, 0, 0}};
    M3 Io{};
    for (const Geom& G : geoms) {
      double vol = 0, I[3];
      V3 gc;
      M3 Ifull;
      if (!geom_volume_inertia(b, G, vol, I, gc, Ifull)) continue;
      double density = G.density;
      if (G.mass >= 0) density = vol > 0 ? G.mass / vol : 0;
      const double gm = density * vol;
      const M3 R = quat_to_mat(G.quat);
      const M3 Ic = R * (diag3(density * I[0], density * I[1], density * I[2]) + density * Ifull) * transpose(R);
      add_inertia(gm, G.pos + R * gc, Ic, M, mc, Io);
    }
    L.mass = M;
    if (M > 0) {
      L.com = (1.0 / M) * mc;
      L.inertia = Io - M * (dot(L.com, L.com) * identity3<double>() - outer(L.com, L.com));
    }
  }
};

}  // namespace

MjcfLoadResult load_mjcf(const std::string& path) {
  Loader l(path);
  return l.run();
}

}  // namespace splatsim::rigid
