// URDF -> ArticulationModel; see urdf_loader.hpp for the mapping.
#include "rigid/urdf_loader.hpp"

#include <tinyxml2.h>
#include <urdf_parser/urdf_parser.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "assets/mesh.hpp"
#include "common/errors.hpp"
#include "rigid/dynamics.hpp"
#include "rigid/mass_properties.hpp"

namespace splatsim::rigid {

namespace fs = std::filesystem;

namespace {

struct Xf {  // rigid transform: x_parent = R x + p
  M3 R = identity3<double>();
  V3 p{{0, 0, 0}};
};

Xf compose(const Xf& a, const Xf& b) { return Xf{a.R * b.R, a.R * b.p + a.p}; }

Xf from_pose(const urdf::Pose& P) {
  const double q[4] = {P.rotation.w, P.rotation.x, P.rotation.y, P.rotation.z};
  return Xf{quat_to_mat(q), V3{{P.position.x, P.position.y, P.position.z}}};
}

void set_pose(const Xf& x, V3& pos, double* quat) {
  pos = x.p;
  mat_to_quat(x.R, quat);
}

// Adds a body (mass m2, COM c2, inertia I2 about c2, all in the target frame) to (m, c, I).
void merge_inertia(double& m, V3& c, M3& I, double m2, const V3& c2, const M3& I2) {
  const double mt = m + m2;
  if (mt <= 0) {  // both massless: keep the rotational inertias (degenerate but harmless)
    I = I + I2;
    return;
  }
  const V3 ct = (1.0 / mt) * (m * c + m2 * c2);
  auto shift = [](double mass, const V3& d) {
    M3 S = (mass * dot(d, d)) * identity3<double>();
    return S - mass * outer(d, d);
  };
  I = I + shift(m, c - ct) + I2 + shift(m2, c2 - ct);
  m = mt;
  c = ct;
}

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot open URDF file");
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

class Builder {
 public:
  Builder(std::string path, const UrdfLoadOptions& opt) : path_(std::move(path)), opt_(opt) {
    dir_ = fs::absolute(fs::path(path_)).parent_path().lexically_normal().string();
  }

  UrdfLoadResult build() {
    const std::string xml = preprocess(read_file(path_));
    urdf::ModelInterfaceSharedPtr u;
    try {
      u = urdf::parseURDF(xml);
    } catch (const std::exception& e) {
      throw InputError(path_ + ": invalid URDF: " + e.what());
    }
    if (!u) throw InputError(path_ + ": invalid URDF (urdfdom rejected it; see its message above)");
    // A link that urdfdom made its own child holds a shared_ptr to itself: break every such cycle
    // when the model goes (LeakSanitizer found the leak on the self-joint below).
    struct ReleaseTree {
      const urdf::ModelInterfaceSharedPtr& model;
      ~ReleaseTree() {
        for (auto& [name, link] : model->links_)
          if (link) link->child_links.clear();
      }
    } release_tree{u};
    urdf::LinkConstSharedPtr root = u->getRoot();
    if (!root) throw InputError(path_ + ": URDF has no root link");
    // The kinematic tree is walked recursively: a joint from a link to itself would recurse
    // until the stack overflows (urdfdom accepts it when another link is the root).
    for (const auto& [name, j] : u->joints_)
      if (j && j->parent_link_name == j->child_link_name)
        throw InputError(path_ + ": joint '" + name + "' has link '" + j->child_link_name +
                         "' as both parent and child: a URDF must be a tree");
    ArticulationModel& m = res_.model;
    m.name = u->getName();
    m.body_names.push_back("world");
    m.body_link.push_back(-1);
    if (opt_.floating_base && root->name != "world") {
      // Root link on a free joint at the identity pose.
      const int body = new_body(root->name);
      Link L;
      L.parent = -1;
      L.body = body;
      L.type = JointType::Free;
      m.links.push_back(L);
      m.link_names.push_back(root->name + "_freejoint");
      m.body_link[body] = 0;
      free_pose_[0] = Xf{};
      attach(root, body, Xf{});
    } else {
      attach(root, 0, Xf{});
    }
    m.finalize_addresses();
    for (const Link& L : m.links)
      if (L.type == JointType::Free) {
        const Xf& x = free_pose_.at(&L - m.links.data());
        double q[4];
        mat_to_quat(x.R, q);
        for (int k = 0; k < 3; ++k) m.qpos0[L.qadr + k] = x.p[k];
        for (int k = 0; k < 4; ++k) m.qpos0[L.qadr + 3 + k] = q[k];
      }
    res_.unsupported.assign(unsupported_.begin(), unsupported_.end());
    return std::move(res_);
  }

 private:
  // Declares the undeclared "world" link that Drake-style files use as a joint parent, and
  // lists top-level elements this loader ignores.
  std::string preprocess(const std::string& text) {
    tinyxml2::XMLDocument doc;
    if (doc.Parse(text.data(), text.size()) != tinyxml2::XML_SUCCESS)
      throw InputError(path_ + ": malformed XML: " + (doc.ErrorStr() ? doc.ErrorStr() : "parse error"));
    tinyxml2::XMLElement* robot = doc.FirstChildElement("robot");
    if (!robot) throw InputError(path_ + ": no <robot> element");
    bool world_declared = false, world_used = false;
    // Physics this model ignores, counted per element: a link's <contact> (PyBullet's
    // lateral_friction, rolling_friction, stiffness, ...) and a joint's dynamics friction.
    int link_contacts = 0, joint_friction = 0;
    std::set<std::string> contact_keys;
    for (auto* e = robot->FirstChildElement(); e; e = e->NextSiblingElement()) {
      const std::string t = e->Name();
      if (t == "link") {
        const char* n = e->Attribute("name");
        if (n && std::string(n) == "world") world_declared = true;
        if (const auto* c = e->FirstChildElement("contact")) {
          ++link_contacts;
          for (const auto* k = c->FirstChildElement(); k; k = k->NextSiblingElement()) contact_keys.insert(k->Name());
        }
      } else if (t == "joint") {
        if (const auto* d = e->FirstChildElement("dynamics"); d && d->DoubleAttribute("friction", 0) != 0) ++joint_friction;
        const auto* p = e->FirstChildElement("parent");
        const char* n = p ? p->Attribute("link") : nullptr;
        if (n && std::string(n) == "world") world_used = true;
        if (e->FirstChildElement("mimic")) unsupported_.insert("mimic");
        if (e->FirstChildElement("safety_controller")) unsupported_.insert("safety_controller");
        if (e->FirstChildElement("calibration")) unsupported_.insert("calibration");
      } else if (t != "material") {
        unsupported_.insert(t);
      }
    }
    if (link_contacts > 0) {
      std::string keys;
      for (const std::string& k : contact_keys) keys += (keys.empty() ? ": " : " ") + k;
      unsupported_.insert("<link contact> (" + std::to_string(link_contacts) + " link" + (link_contacts == 1 ? "" : "s") + keys + ")");
    }
    if (joint_friction > 0)
      unsupported_.insert("<joint dynamics friction> (" + std::to_string(joint_friction) + " joint" +
                          (joint_friction == 1 ? "" : "s") + ")");
    if (!world_used || world_declared) return text;
    auto* w = doc.NewElement("link");
    w->SetAttribute("name", "world");
    robot->InsertFirstChild(w);
    tinyxml2::XMLPrinter pr;
    doc.Print(&pr);
    return pr.CStr();
  }

  int new_body(const std::string& name) {
    ArticulationModel& m = res_.model;
    m.body_names.push_back(name);
    m.body_link.push_back(-1);
    return m.nbodies() - 1;
  }

  // URDF link `ul` is rigidly part of model body `body`, at transform `x` (link -> body frame).
  void attach(const urdf::LinkConstSharedPtr& ul, int body, const Xf& x) {
    ArticulationModel& m = res_.model;
    if (ul->name != "world" || body != 0) {
      if (body == 0 || m.body_names[body] != ul->name) {  // merged link: keep its frame as a site
        Site s;
        s.name = ul->name;
        s.body = body;
        set_pose(x, s.pos, s.quat);
        m.sites.push_back(s);
      }
    }
    if (body != 0 && ul->inertial) {
      const auto& in = *ul->inertial;
      const Xf xi = compose(x, from_pose(in.origin));
      M3 I;
      I(0, 0) = in.ixx; I(0, 1) = in.ixy; I(0, 2) = in.ixz;
      I(1, 0) = in.ixy; I(1, 1) = in.iyy; I(1, 2) = in.iyz;
      I(2, 0) = in.ixz; I(2, 1) = in.iyz; I(2, 2) = in.izz;
      if (!(in.mass >= 0) || !std::isfinite(in.mass)) throw InputError(path_ + ": link '" + ul->name + "': negative mass");
      Link& L = m.links[m.body_link[body]];
      merge_inertia(L.mass, L.com, L.inertia, in.mass, xi.p, mul_abt(xi.R * I, xi.R));
    }
    add_geoms(ul, body, x);
    if (body != 0 && !ul->inertial) infer_inertia(ul->name, body);
    for (const auto& ch : ul->child_links) {
      const urdf::JointConstSharedPtr j = ch->parent_joint;
      if (!j) throw InputError(path_ + ": link '" + ch->name + "' has no parent joint");
      const Xf xj = compose(x, from_pose(j->parent_to_joint_origin_transform));
      if (j->type == urdf::Joint::FIXED) {
        attach(ch, body, xj);
        continue;
      }
      Link L;
      L.parent = m.body_link[body];
      const int cb = new_body(ch->name);
      L.body = cb;
      const auto fail = [&](const std::string& why) { throw InputError(path_ + ": joint '" + j->name + "': " + why); };
      switch (j->type) {
        case urdf::Joint::REVOLUTE: L.type = JointType::Hinge; break;
        case urdf::Joint::CONTINUOUS: L.type = JointType::Hinge; break;
        case urdf::Joint::PRISMATIC: L.type = JointType::Slide; break;
        case urdf::Joint::FLOATING: L.type = JointType::Free; break;
        case urdf::Joint::PLANAR: fail("planar joints are not supported"); break;
        default: fail("unknown joint type"); break;
      }
      if (L.type == JointType::Free) {
        if (body != 0) fail("a floating joint is only supported on a link attached to the world");
        free_pose_[m.nlinks()] = xj;
      } else {
        set_pose(xj, L.pos, L.quat);
        const V3 a{{j->axis.x, j->axis.y, j->axis.z}};
        if (!(norm(a) > 1e-12)) fail("zero joint axis");
        L.axis = (1.0 / norm(a)) * a;
        if (j->type != urdf::Joint::CONTINUOUS && j->limits) {
          L.limited = true;
          L.range[0] = j->limits->lower;
          L.range[1] = j->limits->upper;
          if (L.range[0] > L.range[1]) fail("limit lower > upper");
        }
        if (j->dynamics) L.damping = j->dynamics->damping;
      }
      L.inertia = zero3<double>();
      m.links.push_back(L);
      m.link_names.push_back(j->name);
      m.body_link[cb] = m.nlinks() - 1;
      attach(ch, cb, Xf{});
    }
  }

  void add_geoms(const urdf::LinkConstSharedPtr& ul, int body, const Xf& x) {
    auto add = [&](const urdf::GeometrySharedPtr& g, const urdf::Pose& origin, bool coll) {
      if (!g) return;
      UrdfGeom G;
      G.link = ul->name;
      G.body = body;
      G.collision = coll;
      set_pose(compose(x, from_pose(origin)), G.pos, G.quat);
      switch (g->type) {
        case urdf::Geometry::BOX: {
          const auto& b = static_cast<const urdf::Box&>(*g);
          G.kind = UrdfGeom::Kind::Box;
          G.size[0] = b.dim.x; G.size[1] = b.dim.y; G.size[2] = b.dim.z;
          break;
        }
        case urdf::Geometry::SPHERE:
          G.kind = UrdfGeom::Kind::Sphere;
          G.size[0] = static_cast<const urdf::Sphere&>(*g).radius;
          break;
        case urdf::Geometry::CYLINDER: {
          const auto& c = static_cast<const urdf::Cylinder&>(*g);
          G.kind = UrdfGeom::Kind::Cylinder;
          G.size[0] = c.radius; G.size[1] = c.length;
          break;
        }
        case urdf::Geometry::MESH: {
          const auto& me = static_cast<const urdf::Mesh&>(*g);
          G.kind = UrdfGeom::Kind::Mesh;
          G.filename = resolve_urdf_filename(me.filename, dir_);
          G.scale = V3{{me.scale.x, me.scale.y, me.scale.z}};
          break;
        }
        default: return;
      }
      res_.geoms.push_back(G);
      if (coll || opt_.visual_shapes) add_shape(G);
    };
    for (const auto& v : ul->visual_array)
      if (v) add(v->geometry, v->origin, false);
    for (const auto& c : ul->collision_array)
      if (c) add(c->geometry, c->origin, true);
  }

  // A geom as a model shape on its body's link (-1: welded to the world); a visual one never
  // collides (contype = conaffinity = 0).
  void add_shape(const UrdfGeom& G) {
    ArticulationModel& m = res_.model;
    CollisionShape s;
    if (!G.collision) s.contype = s.conaffinity = 0;
    s.link = G.body == 0 ? -1 : m.body_link[G.body];
    s.pos = G.pos;
    for (int k = 0; k < 4; ++k) s.quat[k] = G.quat[k];
    switch (G.kind) {
      case UrdfGeom::Kind::Box:
        s.type = ShapeType::Box;
        s.size = V3{{0.5 * G.size[0], 0.5 * G.size[1], 0.5 * G.size[2]}};
        break;
      case UrdfGeom::Kind::Sphere:
        s.type = ShapeType::Sphere;
        s.size = V3{{G.size[0], 0, 0}};
        break;
      case UrdfGeom::Kind::Cylinder:
        s.type = ShapeType::Cylinder;
        s.size = V3{{G.size[0], 0.5 * G.size[1], 0}};
        break;
      case UrdfGeom::Kind::Mesh:
        s.type = ShapeType::Mesh;
        s.mesh = mesh_index(G);
        break;
    }
    m.shapes.push_back(s);
  }

  // A link without <inertial>: mass properties of its collision geometry at 1000 kg/m^3
  // (MuJoCo's default geom density), merged into its body.
  void infer_inertia(const std::string& link, int body) {
    ArticulationModel& m = res_.model;
    constexpr double kDensity = 1000;
    bool any = false;
    for (const UrdfGeom& G : res_.geoms) {
      if (G.link != link || !G.collision) continue;
      double mass = 0;
      V3 c{{0, 0, 0}};
      M3 I{};
      switch (G.kind) {
        case UrdfGeom::Kind::Box: {
          const V3 h{{0.5 * G.size[0], 0.5 * G.size[1], 0.5 * G.size[2]}};
          mass = kDensity * 8 * h[0] * h[1] * h[2];
          I = solid_box_inertia(mass, h);
          break;
        }
        case UrdfGeom::Kind::Sphere:
          mass = kDensity * 4.0 / 3.0 * M_PI * std::pow(G.size[0], 3);
          I = solid_sphere_inertia(mass, G.size[0]);
          break;
        case UrdfGeom::Kind::Cylinder:
          mass = kDensity * M_PI * G.size[0] * G.size[0] * G.size[1];
          I = solid_cylinder_inertia(mass, G.size[0], 0.5 * G.size[1]);
          break;
        case UrdfGeom::Kind::Mesh: {
          const ShapeMesh& sm = m.meshes[static_cast<std::size_t>(mesh_index(G))];
          if (sm.vertices.empty()) continue;
          TriMesh t;
          for (const V3& v : sm.vertices) t.vertices.push_back({v[0], v[1], v[2]});
          for (std::size_t k = 0; k + 2 < sm.triangles.size(); k += 3)
            t.faces.push_back({std::uint32_t(sm.triangles[k]), std::uint32_t(sm.triangles[k + 1]), std::uint32_t(sm.triangles[k + 2])});
          const MassProperties mp = mesh_mass_properties(t, kDensity, G.filename);
          mass = mp.mass;
          c = mp.com;
          I = mp.inertia;
          break;
        }
      }
      const M3 R = quat_to_mat(G.quat);
      Link& L = m.links[m.body_link[body]];
      merge_inertia(L.mass, L.com, L.inertia, mass, G.pos + R * c, mul_abt(R * I, R));
      any = true;
    }
    if (any) res_.inferred_inertia.push_back(link);
  }

  int mesh_index(const UrdfGeom& G) {
    ArticulationModel& m = res_.model;
    for (std::size_t i = 0; i < m.meshes.size(); ++i)
      if (m.meshes[i].file == G.filename && norm(m.meshes[i].scale - G.scale) == 0) return static_cast<int>(i);
    ShapeMesh sm;
    sm.file = G.filename;
    sm.scale = G.scale;
    if (opt_.collision_meshes) {
      try {
        const LoadedMesh lm =
            load_mesh(G.filename, MeshTransform::from_trs({0, 0, 0}, {1, 0, 0, 0}, {G.scale[0], G.scale[1], G.scale[2]}));
        if (const std::string w = mesh_warning(lm.report, G.filename); !w.empty()) unsupported_.insert(w);
        for (const auto& v : lm.mesh.vertices) sm.vertices.push_back(V3{{v[0], v[1], v[2]}});
        for (const auto& f : lm.mesh.faces)
          for (int k = 0; k < 3; ++k) sm.triangles.push_back(static_cast<int>(f[k]));
      } catch (const InputError& e) {
        // The model stays usable for dynamics; a ContactStepper on it names the mesh.
        unsupported_.insert(std::string(G.collision ? "collision" : "visual") + " mesh not loaded: " + e.what());
      }
    }
    m.meshes.push_back(std::move(sm));
    return static_cast<int>(m.meshes.size()) - 1;
  }

  std::string path_, dir_;
  UrdfLoadOptions opt_;
  UrdfLoadResult res_;
  std::set<std::string> unsupported_;
  std::map<long, Xf> free_pose_;
};

}  // namespace

std::string resolve_urdf_filename(const std::string& filename, const std::string& urdf_dir) {
  const fs::path dir = fs::absolute(fs::path(urdf_dir)).lexically_normal();
  const std::string pk = "package://", fu = "file://";
  if (filename.rfind(fu, 0) == 0) return fs::path(filename.substr(fu.size())).lexically_normal().string();
  if (filename.rfind(pk, 0) == 0) {
    const std::string rest = filename.substr(pk.size());
    const auto slash = rest.find('/');
    const std::string pkg = rest.substr(0, slash), tail = slash == std::string::npos ? "" : rest.substr(slash + 1);
    for (fs::path d = dir;; d = d.parent_path()) {
      if (d.filename() == pkg && fs::exists(d / tail)) return (d / tail).lexically_normal().string();
      if (fs::exists(d / pkg / tail)) return (d / pkg / tail).lexically_normal().string();
      if (d == d.parent_path() || d.empty()) break;
    }
    return (dir / tail).lexically_normal().string();
  }
  const fs::path p(filename);
  if (p.is_absolute()) return p.lexically_normal().string();
  return (dir / p).lexically_normal().string();
}

UrdfLoadResult load_urdf(const std::string& path, const UrdfLoadOptions& opt) { return Builder(path, opt).build(); }

}  // namespace splatsim::rigid
