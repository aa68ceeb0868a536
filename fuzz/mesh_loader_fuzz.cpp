// libFuzzer target for the mesh front end (src/assets/mesh.cpp): assimp's readers behind
// load_mesh, then the project's welding, validation and repair, the topology analysis and the
// measures the solvers use (bounds, volume, area).
// Input: one format byte, then the file: 0 OBJ, 1 STL (ASCII or binary), 2 PLY, 3 OFF; 4 and up:
// the bytes are a triangle soup (float32 x y z per vertex, then uint16 triples) given to
// repair_mesh directly, past any reader.
#include <cmath>
#include <cstring>
#include <string>

#include "assets/mesh.hpp"
#include "common/errors.hpp"
#include "fuzz_support.hpp"

using splatsim_fuzz::expect;

namespace {

// What load_mesh and repair_mesh promise about a mesh they return.
void check_mesh(const splatsim::TriMesh& m) {
  expect(!m.faces.empty());
  for (const auto& t : m.faces)
    for (int k = 0; k < 3; ++k) expect(std::size_t(t[k]) < m.vertices.size());
  for (const auto& v : m.vertices)
    for (int k = 0; k < 3; ++k) expect(std::isfinite(v[k]));
  (void)splatsim::mesh_bounds(m);
  expect(!std::isnan(splatsim::mesh_volume(m)));
  expect(splatsim::mesh_area(m) >= 0);
}

splatsim::TriMesh soup(const std::uint8_t* data, std::size_t size) {
  splatsim::TriMesh m;
  if (size < 2) return m;
  const std::size_t nv = std::size_t(data[0]) + 1;  // vertex count, 1..256
  data += 1;
  size -= 1;
  for (std::size_t i = 0; i < nv && size >= 12; ++i, data += 12, size -= 12) {
    float f[3];
    std::memcpy(f, data, sizeof f);
    m.vertices.push_back({double(f[0]), double(f[1]), double(f[2])});
  }
  for (; size >= 6; data += 6, size -= 6) {
    std::uint16_t i[3];
    std::memcpy(i, data, sizeof i);
    // indices up to nv + 1: some out of range, which repair_mesh must reject
    m.faces.push_back({std::uint32_t(i[0] % (nv + 2)), std::uint32_t(i[1] % (nv + 2)), std::uint32_t(i[2] % (nv + 2))});
  }
  return m;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const splatsim_fuzz::WorkDir work;
  if (size == 0) return 0;
  static const char* const ext[] = {"obj", "stl", "ply", "off"};
  try {
    if (data[0] < 4) {
      const std::string path = work.write(std::string("mesh.") + ext[data[0]], data + 1, size - 1);
      const splatsim::LoadedMesh m = splatsim::load_mesh(path);
      check_mesh(m.mesh);
      (void)splatsim::mesh_warning(m.report, path);
    } else {
      splatsim::TriMesh m = soup(data + 1, size - 1);
      const splatsim::MeshReport r = splatsim::repair_mesh(m, "soup");
      check_mesh(m);
      splatsim::MeshReport topo;
      splatsim::analyze_topology(m, topo);
      (void)splatsim::mesh_warning(r, "soup");
    }
  } catch (const splatsim::InputError&) {
    // unreadable, empty or unusable mesh, reported with the file and reason
  }
  return 0;
}
