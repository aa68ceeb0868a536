#pragma once
// Several articulations in one model (a forest rooted at the world), so that one contact solve
// sees every robot and free body of a scene: a robot arm can push a box only if both are in
// the same constraint system. The mass matrix stays block diagonal and the sparse LTDL
// factorisation (kernels/rigid/ldlt.hpp) costs nothing for the coupling that is not there.
#include <string>

#include "rigid/model.hpp"

namespace splatsim::rigid {

// Where an appended articulation landed in the combined model (half-open ranges).
struct ArticulationRange {
  std::string name;
  int link_begin = 0, link_end = 0;
  int body_begin = 0, body_end = 0;  // body 0 (the world) is shared, not in the range
  int q_begin = 0, q_end = 0;
  int v_begin = 0, v_end = 0;
  int shape_begin = 0, shape_end = 0;
};

// Rigid transform x -> R(quat) x + pos.
struct Placement {
  V3 pos{{0, 0, 0}};
  double quat[4] = {1, 0, 0, 0};  // w x y z
};

// Appends `m` to `world`: links, bodies, sites, shapes and meshes renumbered; link and body
// names prefixed "prefix/". Links attached to the world are placed by `base` (a free root's
// qpos0 pose is transformed instead, as its joint carries the world pose); world-fixed shapes
// (link -1) are placed by `base` too. Its shapes get a collision group of their own (so
// `self_collision = false` means within one articulation). world.gravity, timestep and ground are left as they are
// (the scene decides them).
ArticulationRange append_articulation(ArticulationModel& world, const ArticulationModel& m, const Placement& base,
                                      const std::string& prefix);

// An empty model: only the world body.
ArticulationModel empty_world();

}  // namespace splatsim::rigid
