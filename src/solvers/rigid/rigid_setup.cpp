#include "solvers/rigid/rigid_setup.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <sstream>
#include <unordered_set>

#include <Eigen/Eigenvalues>

#include "geometry/occupancy_sdf.hpp"
#include "rigid/dynamics.hpp"
#include "rigid/mass_properties.hpp"
#include "rigid/mjcf_loader.hpp"
#include "rigid/urdf_loader.hpp"
#include "solvers/mpm/mpm_keys.hpp"
#include "splat/fill.hpp"
#include "splat/selection.hpp"

namespace splatsim {

using rigid::ArticulationModel;
using rigid::JointType;
using rigid::M3;
using rigid::V3;

namespace {

void quat_from_euler_deg(const Vec3d& deg, double* q) {
  const std::array<double, 9> a = euler_xyz_deg_to_matrix(deg);
  M3 R;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) R(i, j) = a[3 * i + j];
  rigid::mat_to_quat(R, q);
}

ArticulationModel load_robot(const ObjectSpec& o, const std::string& key, std::vector<std::string>& warnings) {
  const std::string ext = std::filesystem::path(rigid_spec(o).robot).extension().string();
  try {
    if (ext == ".urdf" || ext == ".URDF") {
      rigid::UrdfLoadOptions opt;
      opt.floating_base = rigid_spec(o).floating_base;
      opt.visual_shapes = true;  // drawn as the robot looks (surface_gaussians.hpp), never collided
      rigid::UrdfLoadResult r = rigid::load_urdf(rigid_spec(o).robot, opt);
      if (!rigid_spec(o).initial_key.empty())
        throw SceneError(rigid_spec(o).initial_loc, key + ".initial",
                         "a keyframe name needs an MJCF robot (a URDF file has no <keyframe>); give joint values "
                         "as a table, [object.initial]");
      if (!r.unsupported.empty()) {
        std::string list;
        for (const std::string& u : r.unsupported) list += (list.empty() ? "" : ", ") + u;
        warnings.push_back(rigid_spec(o).robot + ": skipped URDF elements and attributes: " + list);
      }
      if (!r.inferred_inertia.empty()) {
        std::string list;
        for (const std::string& u : r.inferred_inertia) list += (list.empty() ? "" : ", ") + u;
        warnings.push_back(rigid_spec(o).robot + ": no <inertial>, mass from collision geometry at 1000 kg/m^3: " + list);
      }
      return std::move(r.model);
    }
    if (ext == ".xml" || ext == ".mjcf" || ext == ".XML") {
      if (rigid_spec(o).floating_base)
        throw InputError("floating_base is for URDF robots (an MJCF file gives its root a <freejoint>)");
      rigid::MjcfLoadResult r = rigid::load_mjcf(rigid_spec(o).robot);
      if (!r.unsupported.empty()) {
        std::string list;
        for (const std::string& u : r.unsupported) list += (list.empty() ? "" : ", ") + u;
        warnings.push_back(rigid_spec(o).robot + ": skipped MJCF elements and attributes: " + list);
      }
      if (const std::string& name = rigid_spec(o).initial_key; !name.empty()) {  // initial = "home"
        const auto k = std::find_if(r.keyframes.begin(), r.keyframes.end(),
                                    [&](const rigid::MjcfKeyframe& f) { return f.name == name; });
        if (k == r.keyframes.end()) {
          std::string names;
          for (const rigid::MjcfKeyframe& f : r.keyframes) names += (names.empty() ? "" : ", ") + ("\"" + f.name + "\"");
          throw SceneError(rigid_spec(o).initial_loc, key + ".initial",
                           "no <keyframe><key name=\"" + name + "\"> in " + rigid_spec(o).robot + " (it has " +
                               (names.empty() ? std::string("none") : names) + ")");
        }
        if (!k->problem.empty()) throw SceneError(rigid_spec(o).initial_loc, key + ".initial", k->problem);
        r.model.qpos0 = k->qpos;  // before placement: free joints are moved with the base like the file pose
      }
      return std::move(r.model);
    }
  } catch (const SceneError&) {
    throw;
  } catch (const InputError& e) {
    throw SceneError(rigid_spec(o).robot_loc, key + ".robot", e.what());
  }
  throw SceneError(rigid_spec(o).robot_loc, key + ".robot",
                   "unknown robot file type \"" + ext + "\" (expected .urdf or an MJCF .xml)");
}

// A one-body articulation: link 0 (free, or welded to the world) with one collision shape.
// The free joint carries the pose, so the link itself sits at the world origin.
ArticulationModel single_body(const rigid::Link& L, const rigid::CollisionShape& s, std::vector<rigid::ShapeMesh> meshes) {
  ArticulationModel m = rigid::empty_world();
  m.links.push_back(L);
  m.link_names.push_back(L.type == JointType::Free ? "freejoint" : "weld");
  m.body_names.push_back("body");
  m.body_link.push_back(0);
  m.shapes.push_back(s);
  m.meshes = std::move(meshes);
  m.finalize_addresses();
  if (L.type == JointType::Free) {
    for (int k = 0; k < 3; ++k) m.qpos0[k] = 0;
    m.qpos0[3] = 1;
  }
  return m;
}

// A free (or, with `fixed`, welded) single-body articulation from a shape and a density.
ArticulationModel shape_body(const ObjectSpec& o, const LoadedMesh* mesh, const std::string& key, rigid::Placement& at) {
  std::vector<rigid::ShapeMesh> meshes;
  rigid::Link L;
  L.parent = -1;
  L.body = 1;
  L.type = rigid_spec(o).fixed ? JointType::Fixed : JointType::Free;
  rigid::CollisionShape s;
  s.link = 0;
  s.friction = rigid_spec(o).friction;
  const double rho = rigid_spec(o).density;
  const Shape& sh = o.shape;
  at.pos = V3{{sh.center[0], sh.center[1], sh.center[2]}};
  quat_from_euler_deg(rigid_spec(o).rotation_deg, at.quat);
  switch (sh.kind) {
    case ShapeKind::Box: {
      const V3 h{{0.5 * sh.size[0], 0.5 * sh.size[1], 0.5 * sh.size[2]}};
      L.mass = rho * sh.volume();
      L.inertia = rigid::solid_box_inertia(L.mass, h);
      s.type = rigid::ShapeType::Box;
      s.size = h;
      break;
    }
    case ShapeKind::Sphere:
      L.mass = rho * sh.volume();
      L.inertia = rigid::solid_sphere_inertia(L.mass, sh.radius);
      s.type = rigid::ShapeType::Sphere;
      s.size = V3{{sh.radius, 0, 0}};
      break;
    case ShapeKind::Cylinder: {
      L.mass = rho * sh.volume();
      // The cylinder's own z is the scene's axis: rotate z onto x or y where asked.
      const double to_x[4] = {std::sqrt(0.5), 0, std::sqrt(0.5), 0}, to_y[4] = {std::sqrt(0.5), -std::sqrt(0.5), 0, 0};
      const double* q = sh.axis == 0 ? to_x : sh.axis == 1 ? to_y : nullptr;
      if (q)
        for (int k = 0; k < 4; ++k) s.quat[k] = q[k];
      const M3 Rs = rigid::quat_to_mat(s.quat);
      L.inertia = Rs * rigid::solid_cylinder_inertia(L.mass, sh.radius, 0.5 * sh.height) * transpose(Rs);
      s.type = rigid::ShapeType::Cylinder;
      s.size = V3{{sh.radius, 0.5 * sh.height, 0}};
      break;
    }
    case ShapeKind::Mesh: {
      // The placed mesh is in world coordinates (rotation applied): the body frame is the
      // world's axes at the centre of mass.
      const rigid::MassProperties mp = rigid::mesh_mass_properties(mesh->mesh, rho, key + ".file " + sh.file);
      L.mass = mp.mass;
      L.inertia = mp.inertia;
      at.pos = mp.com;
      at.quat[0] = 1;
      at.quat[1] = at.quat[2] = at.quat[3] = 0;
      rigid::ShapeMesh sm;
      sm.file = sh.file;
      sm.scale = V3{{sh.scale, sh.scale, sh.scale}};
      for (const auto& v : mesh->mesh.vertices) sm.vertices.push_back(V3{{v[0], v[1], v[2]}} - mp.com);
      for (const auto& f : mesh->mesh.faces)
        for (int k = 0; k < 3; ++k) sm.triangles.push_back(static_cast<int>(f[k]));
      meshes.push_back(std::move(sm));
      s.type = rigid::ShapeType::Mesh;
      s.mesh = 0;
      break;
    }
    default:
      throw SceneError(o.loc, key + ".shape", "this shape cannot be a rigid body");
  }
  return single_body(L, s, std::move(meshes));
}

// The collision shape of a splat body: the fill's inside cells as a signed distance field
// (geometry/occupancy_sdf.hpp) plus points on its surface (particles in inside cells next to
// an outside cell, one per 2 dx voxel) for the ground and other shapes' fields. The shape frame
// is the world frame at the start (the grid is axis-aligned there).
rigid::ShapeMesh splat_surface(const FillResult& f, const std::string& name) {
  const std::array<int, 3> n = f.grid_dims;
  const double dx = f.cell_size;
  std::vector<std::uint8_t> inside(std::size_t(n[0]) * n[1] * n[2], 0);
  auto cell = [&](const Vec3d& p, int* c) {
    for (int a = 0; a < 3; ++a) c[a] = std::min(n[a] - 1, std::max(0, int(std::floor((p[a] - f.grid_origin[a]) / dx))));
  };
  auto at = [&](int i, int j, int k) { return (std::size_t(i) * n[1] + j) * n[2] + k; };
  for (std::size_t p = 0; p < f.real_count; ++p) {
    int c[3];
    cell(f.positions[p], c);
    inside[at(c[0], c[1], c[2])] = 1;
  }
  rigid::ShapeMesh sm;
  sm.file = "splat body " + name;
  sm.sdf = occupancy_sdf(inside, n, dx);
  for (int a = 0; a < 3; ++a) {
    sm.sdf_n[a] = n[a];
    sm.sdf_origin[a] = f.grid_origin[a] + 0.5 * dx;  // nodes at the cell centres
  }
  sm.sdf_dx = dx;
  std::unordered_set<long long> taken;
  for (std::size_t p = 0; p < f.real_count; ++p) {
    int c[3];
    cell(f.positions[p], c);
    bool surface = false;
    for (int a = 0; a < 3 && !surface; ++a)
      for (int s : {-1, 1}) {
        int q[3] = {c[0], c[1], c[2]};
        q[a] += s;
        if (q[a] < 0 || q[a] >= n[a] || !inside[at(q[0], q[1], q[2])]) surface = true;
      }
    if (!surface) continue;
    const long long key = ((long long)(c[0] / 2) * 4096 + c[1] / 2) * 4096 + c[2] / 2;
    if (!taken.insert(key).second) continue;
    sm.vertices.push_back(V3{{f.positions[p][0], f.positions[p][1], f.positions[p][2]}});
  }
  return sm;
}

// A free body from the splat: the Gaussians' enclosed volume is filled (SPEC 2, dx =
// mpm.cell_size); the particles give the mass, centre of mass and inertia; the body axes are the
// principal axes; its collision shape is splat_surface's field.
ArticulationModel splat_body(const Scene& scene, const Assets& assets, int id, rigid::Placement& at, RigidObjectInit& init) {
  const ObjectSpec& o = scene.objects[static_cast<std::size_t>(id)];
  FillOptions opt;
  opt.cell_size = mpm_settings(scene).cell_size;
  opt.threshold = o.fill.threshold;
  opt.spacing_cells = o.sample_spacing;
  opt.seed = o.seed;
  init.gaussians = assets.object_gaussians[static_cast<std::size_t>(id)];
  const FillResult f = fill_gaussians(*assets.splat, init.gaussians, opt);
  if (f.real_count < 4)
    throw SceneError(o.select_loc, "object[" + std::to_string(id) + "].fill.threshold",
                     "the selected Gaussians enclose " + std::to_string(f.real_count) +
                         " particle(s) at mpm.cell_size: too few for a rigid body; lower the threshold or the cell size");
  const double mp = rigid_spec(o).density * f.volume / static_cast<double>(f.real_count);
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (std::size_t p = 0; p < f.real_count; ++p) c += Eigen::Vector3d(f.positions[p][0], f.positions[p][1], f.positions[p][2]);
  c /= static_cast<double>(f.real_count);
  // Each particle a cube of its volume: its own inertia m a^2 / 6 on the diagonal.
  const double a = std::cbrt(f.volume / static_cast<double>(f.real_count));
  Eigen::Matrix3d I = Eigen::Matrix3d::Identity() * (static_cast<double>(f.real_count) * mp * a * a / 6);
  for (std::size_t p = 0; p < f.real_count; ++p) {
    const Eigen::Vector3d r = Eigen::Vector3d(f.positions[p][0], f.positions[p][1], f.positions[p][2]) - c;
    I += mp * (r.squaredNorm() * Eigen::Matrix3d::Identity() - r * r.transpose());
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(I);
  Eigen::Matrix3d E = eig.eigenvectors();
  if (E.determinant() < 0) E.col(2) = -E.col(2);
  rigid::Link L;
  L.parent = -1;
  L.body = 1;
  L.type = rigid_spec(o).fixed ? JointType::Fixed : JointType::Free;
  L.mass = mp * static_cast<double>(f.real_count);
  for (int k = 0; k < 3; ++k) L.inertia(k, k) = eig.eigenvalues()[k];
  for (int i = 0; i < 3; ++i) {
    init.c0[i] = c[i];
    for (int j = 0; j < 3; ++j) init.R0(i, j) = E(i, j);
  }
  at.pos = init.c0;
  rigid::mat_to_quat(init.R0, at.quat);
  // Shape frame = world at the start: x_link = R0^T (x_shape - c0).
  rigid::CollisionShape s;
  s.type = rigid::ShapeType::Mesh;
  s.link = 0;
  s.mesh = 0;
  s.friction = rigid_spec(o).friction;
  const M3 Rt = transpose(init.R0);
  rigid::mat_to_quat(Rt, s.quat);
  s.pos = -1.0 * (Rt * init.c0);
  return single_body(L, s, {splat_surface(f, o.name)});
}

// The hinge/slide link of `range` named `joint` (scene names, without the object prefix).
int find_joint(const ArticulationModel& m, const rigid::ArticulationRange& r, const JointValue& j,
               const std::string& key) {
  std::string names;
  for (int i = r.link_begin; i < r.link_end; ++i) {
    const rigid::Link& L = m.links[i];
    if (L.type != JointType::Hinge && L.type != JointType::Slide) continue;
    const std::string n = m.link_names[i].substr(r.name.size() + 1);
    if (n == j.joint) return i;
    names += (names.empty() ? "" : ", ") + n;
  }
  throw SceneError(j.loc, key, "no hinge or slide joint named \"" + j.joint + "\" in this robot (it has: " +
                                   (names.empty() ? std::string("none") : names) + ")");
}

}  // namespace

ArticulationModel load_robot_model(const ObjectSpec& o, const std::string& key, std::vector<std::string>& warnings) {
  return load_robot(o, key, warnings);
}

RigidSetup prepare_rigid_objects(const Scene& scene, const Assets& assets, const std::vector<int>& ids) {
  RigidSetup s;
  s.model = rigid::empty_world();
  s.model.gravity = V3{{scene.sim.gravity[0], scene.sim.gravity[1], scene.sim.gravity[2]}};
  for (int id : ids) {
    const ObjectSpec& o = scene.objects[static_cast<std::size_t>(id)];
    const std::string key = "object[" + std::to_string(id) + "]";
    RigidObjectInit init;
    init.scene_index = id;
    rigid::Placement at;
    ArticulationModel part;
    if (!rigid_spec(o).robot.empty()) {
      part = load_robot(o, key, s.warnings);
      at.pos = V3{{rigid_spec(o).position[0], rigid_spec(o).position[1], rigid_spec(o).position[2]}};
      quat_from_euler_deg(rigid_spec(o).rotation_deg, at.quat);
      if (rigid_spec(o).friction >= 0)
        for (rigid::CollisionShape& c : part.shapes) c.friction = rigid_spec(o).friction;
      // A collision mesh that could not be read stops the run here, at the object's key (the
      // contact stepper would reject it later, without one), so `plan` reports it too.
      for (const rigid::CollisionShape& c : part.shapes)
        if (c.type == rigid::ShapeType::Mesh && rigid::shape_collides(c) &&
            (part.meshes[static_cast<std::size_t>(c.mesh)].vertices.empty() ||
             part.meshes[static_cast<std::size_t>(c.mesh)].triangles.empty()))
          throw SceneError(rigid_spec(o).robot_loc, key + ".robot",
                           rigid_spec(o).robot + ": collision mesh " + part.meshes[static_cast<std::size_t>(c.mesh)].file +
                               " has no triangles (missing or unreadable)");
    } else if (o.from_splat) {
      part = splat_body(scene, assets, id, at, init);
    } else {
      try {
        part = shape_body(o, assets.object_meshes[static_cast<std::size_t>(id)].get(), key, at);
      } catch (const SceneError&) {
        throw;
      } catch (const InputError& e) {
        throw SceneError(o.loc, key + ".file", e.what());
      }
    }
    init.range = rigid::append_articulation(s.model, part, at, o.name);
    s.objects.push_back(std::move(init));
  }
  s.model.timestep = rigid_settings(scene).dt > 0 ? rigid_settings(scene).dt : scene.sim.max_dt;
  s.qpos = s.model.qpos0;
  s.qvel.assign(static_cast<std::size_t>(s.model.nv), 0.0);
  s.pd.assign(static_cast<std::size_t>(s.model.nv), rigid::PdController{});

  for (RigidObjectInit& init : s.objects) {
    const ObjectSpec& o = scene.objects[static_cast<std::size_t>(init.scene_index)];
    const std::string key = "object[" + std::to_string(init.scene_index) + "]";
    const rigid::ArticulationRange& r = init.range;
    for (const JointValue& j : rigid_spec(o).initial) {
      const rigid::Link& L = s.model.links[find_joint(s.model, r, j, key + ".initial." + j.joint)];
      s.qpos[L.qadr] = j.value;
    }
    // A start outside a joint's limits is allowed (the limit rows push it back in over the first
    // steps) but rarely meant: often a file's reference pose q = 0 violates its ranges.
    for (int i = r.link_begin; i < r.link_end; ++i) {
      const rigid::Link& L = s.model.links[i];
      if (!L.limited || (L.type != JointType::Hinge && L.type != JointType::Slide)) continue;
      const double q = s.qpos[L.qadr];
      if (q >= L.range[0] && q <= L.range[1]) continue;
      std::ostringstream w;
      w << key << " (\"" << o.name << "\"): joint \"" << s.model.link_names[i].substr(r.name.size() + 1)
        << "\" starts at " << q << (L.type == JointType::Hinge ? " rad" : " m") << ", outside its limits [" << L.range[0]
        << ", " << L.range[1] << "] (give it a value inside them under [object.initial])";
      s.warnings.push_back(w.str());
    }
    // Initial velocity of free roots (shape bodies, floating bases): linear in the world,
    // angular in the body frame.
    for (int i = r.link_begin; i < r.link_end; ++i) {
      const rigid::Link& L = s.model.links[i];
      if (L.type != JointType::Free) continue;
      const M3 R = rigid::quat_to_mat(s.qpos.data() + L.qadr + 3);
      const V3 w = rigid::mtv(R, V3{{rigid_spec(o).angular_velocity[0], rigid_spec(o).angular_velocity[1], rigid_spec(o).angular_velocity[2]}});
      for (int k = 0; k < 3; ++k) {
        s.qvel[L.dadr + k] = o.velocity[k];
        s.qvel[L.dadr + 3 + k] = w[k];
      }
    }
    if (!rigid_spec(o).controlled) continue;
    init.gravity_compensation = rigid_spec(o).gravity_compensation;
    // Every hinge/slide joint of the robot is driven. Gains: the scene's common value, else the
    // file's position/velocity actuators (kp g^2, kv g^2), else 0; per-joint values override.
    for (int i = r.link_begin; i < r.link_end; ++i) {
      const rigid::Link& L = s.model.links[i];
      if (L.type != JointType::Hinge && L.type != JointType::Slide) continue;
      init.controlled_dofs.push_back(L.dadr);
      rigid::PdController& pd = s.pd[L.dadr];
      pd.kp = rigid_spec(o).kp;
      pd.kd = rigid_spec(o).kd;
      pd.q_target = s.qpos[L.qadr];
    }
    for (std::size_t a = 0; a < s.model.actuators.size(); ++a) {
      const rigid::Actuator& act = s.model.actuators[a];
      if (act.link < r.link_begin || act.link >= r.link_end) continue;
      rigid::PdController& pd = s.pd[s.model.links[act.link].dadr];
      if (act.type == rigid::ActuatorType::Position && !rigid_spec(o).kp_set) pd.kp += act.kp * act.gear * act.gear;
      if (act.type == rigid::ActuatorType::Velocity && !rigid_spec(o).kd_set) pd.kd += act.kv * act.gear * act.gear;
      if (act.type == rigid::ActuatorType::Motor) init.motors.push_back(static_cast<int>(a));
    }
    for (const JointValue& j : rigid_spec(o).joint_kp)
      s.pd[s.model.links[find_joint(s.model, r, j, key + ".controller.kp." + j.joint)].dadr].kp = j.value;
    for (const JointValue& j : rigid_spec(o).joint_kd)
      s.pd[s.model.links[find_joint(s.model, r, j, key + ".controller.kd." + j.joint)].dadr].kd = j.value;
    if (rigid_spec(o).keyframes.empty()) continue;
    std::vector<double> times, current, controls(init.motors.size(), 0.0);
    std::vector<std::vector<double>> targets, control_table;
    for (int d : init.controlled_dofs) current.push_back(s.pd[d].q_target);
    bool any_ctrl = false;
    for (std::size_t k = 0; k < rigid_spec(o).keyframes.size(); ++k) {
      const Keyframe& f = rigid_spec(o).keyframes[k];
      const std::string kk = key + ".controller.keyframe[" + std::to_string(k) + "]";
      for (const JointValue& j : f.q) {  // joints a keyframe does not name keep their last target
        const int d = s.model.links[find_joint(s.model, r, j, kk + ".q." + j.joint)].dadr;
        current[static_cast<std::size_t>(std::find(init.controlled_dofs.begin(), init.controlled_dofs.end(), d) -
                                          init.controlled_dofs.begin())] = j.value;
      }
      for (const JointValue& c : f.ctrl) {  // likewise motors keep their last control
        std::size_t m = 0;
        std::string names;
        while (m < init.motors.size() && s.model.actuators[static_cast<std::size_t>(init.motors[m])].name != c.joint) {
          names += (names.empty() ? "" : ", ") + s.model.actuators[static_cast<std::size_t>(init.motors[m])].name;
          ++m;
        }
        if (m == init.motors.size())
          throw SceneError(c.loc, kk + ".ctrl." + c.joint, "no motor actuator named \"" + c.joint + "\" in this robot (it has: " +
                                                               (names.empty() ? std::string("none") : names) + ")");
        controls[m] = c.value;
        any_ctrl = true;
      }
      times.push_back(f.time);
      targets.push_back(current);
      control_table.push_back(controls);
    }
    if (any_ctrl) init.motor_schedule = rigid::PdSchedule(times, std::move(control_table));
    init.schedule = rigid::PdSchedule(std::move(times), std::move(targets));
  }
  // Virtual assets drawn as surfel Gaussians on their shapes, at the initial pose.
  const std::vector<rigid::LinkState> st = rigid::forward_kinematics(s.model, s.qpos);
  for (const RigidObjectInit& init : s.objects) {
    const ObjectSpec& o = scene.objects[static_cast<std::size_t>(init.scene_index)];
    if (o.from_splat || rigid_spec(o).gaussian_spacing <= 0) continue;
    try {
      append_surface_gaussians(s.model, st, init.range.shape_begin, init.range.shape_end, rigid_spec(o).gaussian_spacing,
                               o.color, o.opacity, static_cast<std::uint64_t>(init.scene_index) + 1, s.surfels);
    } catch (const SurfelCountError& e) {
      throw SceneError(o.loc, "object[" + std::to_string(init.scene_index) + "].gaussian_spacing",
                       "object '" + o.name + "': " + e.what());
    }
  }
  return s;
}

std::vector<std::string> validate_rigid_objects(const Scene& scene, const Assets& assets, const std::vector<int>& ids) {
  return prepare_rigid_objects(scene, assets, ids).warnings;
}

}  // namespace splatsim
