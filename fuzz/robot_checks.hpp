#pragma once
// What the URDF and MJCF loaders promise about a model they return (used by both fuzz targets).
#include <cmath>

#include "fuzz_support.hpp"
#include "rigid/model.hpp"

namespace splatsim_fuzz {

inline void check_model(const splatsim::rigid::ArticulationModel& m) {
  const int nl = m.nlinks(), nb = m.nbodies();
  expect(int(m.link_names.size()) == nl);
  expect(int(m.body_link.size()) == nb);
  expect(nb >= 1);
  int q = 0, d = 0;
  for (int i = 0; i < nl; ++i) {
    const auto& l = m.links[i];
    expect(l.parent >= -1 && l.parent < i);  // parents come first: the recursions rely on it
    expect(l.body >= 0 && l.body < nb);
    expect(l.qadr == q && l.dadr == d);
    q += l.nq;
    d += l.nv;
    expect(std::isfinite(l.mass) && l.mass >= 0);
  }
  expect(m.nq == q && m.nv == d);
  expect(int(m.qpos0.size()) == m.nq);
  for (const auto& s : m.shapes) {
    expect(s.link >= -1 && s.link < nl);
    if (s.type == splatsim::rigid::ShapeType::Mesh) expect(s.mesh >= 0 && s.mesh < int(m.meshes.size()));
  }
  for (const auto& mesh : m.meshes) {
    expect(mesh.triangles.size() % 3 == 0);
    for (int v : mesh.triangles) expect(v >= 0 && v < int(mesh.vertices.size()));
  }
  for (const auto& a : m.actuators) expect(a.link >= 0 && a.link < nl);
}

// The folder a robot file sits in during fuzzing: small stand-ins for the meshes the seed robots
// reference (so that paths resolve without loading the real, large meshes on every input).
inline void add_robot_assets(const WorkDir& w) {
  for (int i = 0; i <= 7; ++i) {
    w.write("meshes/link_" + std::to_string(i) + ".stl", std::string(tetrahedron_stl()));
    w.write("meshes/link_" + std::to_string(i) + ".obj", std::string(tetrahedron_obj()));
  }
  w.write("tet.obj", std::string(tetrahedron_obj()));
  w.write("tet.stl", std::string(tetrahedron_stl()));
}

}  // namespace splatsim_fuzz
