#pragma once
// One frame of simulation state, copied to the host for the HDF5 writer.
#include <cstdint>
#include <string>
#include <vector>

namespace splatsim {

struct ObjectState {
  std::string name;
  std::string solver;
  std::size_t count = 0;
  std::vector<double> x;  // count * 3, m
  std::vector<double> v;  // count * 3, m/s
  std::vector<double> F;  // count * 9, row-major deformation gradient (rigid bodies: rotation)
  // Surface objects (XPBD cloth): 3 particle indices (0-based, into x) per triangle; empty otherwise.
  std::vector<std::int64_t> triangles;
  // Volumetric objects (XPBD soft bodies): 4 particle indices per tetrahedron; empty otherwise.
  std::vector<std::int64_t> tets;
  // Articulations only (empty otherwise): body names (count) and joint state, MuJoCo's layout.
  std::vector<std::string> body_names;
  std::vector<double> qpos;  // rad / m, quaternions w x y z
  std::vector<double> qvel;  // rad/s / m/s
  // Extra per-particle scalars (count values each), written as /objects/<name>/<name>, e.g. an
  // SPH fluid's density rho and pressure p.
  struct Scalar {
    std::string name;
    std::string unit;
    std::vector<double> values;
  };
  std::vector<Scalar> scalars;
};

struct StateFrame {
  int frame = 0;
  double time = 0;         // s
  std::int64_t step = 0;   // substeps taken since the start
  std::vector<ObjectState> objects;
};

}  // namespace splatsim
