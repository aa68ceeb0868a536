#include "rigid/assemble.hpp"

#include <algorithm>

#include "rigid/dynamics.hpp"
#include "rigid/integrator.hpp"

namespace splatsim::rigid {

namespace {
// Composes base with a pose (pos, quat) given in the base frame.
void place(const Placement& base, V3& pos, double* quat) {
  const M3 R = quat_to_mat(base.quat);
  pos = base.pos + R * pos;
  double q[4];
  quat_mul(base.quat, quat, q);
  for (int k = 0; k < 4; ++k) quat[k] = q[k];
}
}  // namespace

ArticulationModel empty_world() {
  ArticulationModel w;
  w.body_names = {"world"};
  w.body_link = {-1};
  w.finalize_addresses();
  return w;
}

ArticulationRange append_articulation(ArticulationModel& world, const ArticulationModel& m, const Placement& base,
                                      const std::string& prefix) {
  ArticulationRange r;
  r.name = prefix;
  const int link0 = world.nlinks(), body0 = world.nbodies() - 1, q0 = world.nq, v0 = world.nv;
  const int shape0 = static_cast<int>(world.shapes.size()), mesh0 = static_cast<int>(world.meshes.size());
  const auto body_of = [&](int b) { return b == 0 ? 0 : b + body0; };
  std::vector<double> qpos0 = world.qpos0;
  for (int i = 0; i < m.nlinks(); ++i) {
    Link L = m.links[i];
    L.parent = L.parent < 0 ? -1 : L.parent + link0;
    L.body = body_of(L.body);
    if (L.parent < 0 && L.type != JointType::Free) place(base, L.pos, L.quat);
    world.links.push_back(L);
    world.link_names.push_back(prefix + "/" + m.link_names[i]);
  }
  for (int b = 1; b < m.nbodies(); ++b) {
    world.body_names.push_back(prefix + "/" + m.body_names[b]);
    world.body_link.push_back(m.body_link[b] < 0 ? -1 : m.body_link[b] + link0);
  }
  for (Site s : m.sites) {
    if (s.body == 0) place(base, s.pos, s.quat);
    s.body = body_of(s.body);
    s.name = prefix + "/" + s.name;
    world.sites.push_back(s);
  }
  int group = 0;  // a fresh collision group for this articulation
  for (const CollisionShape& s : world.shapes) group = std::max(group, s.group + 1);
  for (CollisionShape s : m.shapes) {
    s.group = group;
    if (s.link < 0) place(base, s.pos, s.quat);
    else s.link += link0;
    if (s.mesh >= 0) s.mesh += mesh0;
    world.shapes.push_back(s);
  }
  world.meshes.insert(world.meshes.end(), m.meshes.begin(), m.meshes.end());
  for (Actuator a : m.actuators) {
    a.link += link0;
    world.actuators.push_back(a);
  }
  for (const auto& e : m.contact_excludes) world.contact_excludes.push_back({body_of(e[0]), body_of(e[1])});
  world.finalize_addresses();  // new size: qpos0 is rebuilt, then restored below
  world.qpos0.assign(qpos0.begin(), qpos0.end());
  world.qpos0.insert(world.qpos0.end(), m.qpos0.begin(), m.qpos0.end());
  for (int i = link0; i < world.nlinks(); ++i) {
    const Link& L = world.links[i];
    if (L.parent >= 0 || L.type != JointType::Free) continue;
    double* q = world.qpos0.data() + L.qadr;
    V3 p{{q[0], q[1], q[2]}};
    place(base, p, q + 3);
    for (int k = 0; k < 3; ++k) q[k] = p[k];
  }
  r.link_begin = link0;
  r.link_end = world.nlinks();
  r.body_begin = body0 + 1;
  r.body_end = world.nbodies();
  r.q_begin = q0;
  r.q_end = world.nq;
  r.v_begin = v0;
  r.v_end = world.nv;
  r.shape_begin = shape0;
  r.shape_end = static_cast<int>(world.shapes.size());
  return r;
}

}  // namespace splatsim::rigid
