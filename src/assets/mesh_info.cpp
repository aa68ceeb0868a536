#include "assets/mesh_info.hpp"

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <sstream>

namespace splatsim {

MeshInfo mesh_info(const LoadedMesh& lm, const std::string& path) {
  MeshInfo i;
  i.path = path;
  i.vertices = lm.mesh.vertices.size();
  i.faces = lm.mesh.faces.size();
  i.bounds = mesh_bounds(lm.mesh);
  i.area = mesh_area(lm.mesh);
  i.volume = mesh_volume(lm.mesh);
  i.report = lm.report;
  i.volume_exact = lm.report.watertight && lm.report.misoriented_edges == 0;
  return i;
}

MeshInfo mesh_info(const std::string& path, const MeshTransform& xf) { return mesh_info(load_mesh(path, xf), path); }

bool looks_like_mesh_path(const std::string& path) {
  const auto dot = path.find_last_of('.');
  if (dot == std::string::npos) return false;
  std::string ext = path.substr(dot + 1);
  for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
  static const char* kExt[] = {"obj", "stl", "ply", "gltf", "glb", "dae", "off", "3ds", "fbx"};
  return std::find(std::begin(kExt), std::end(kExt), ext) != std::end(kExt);
}

namespace {
std::string num(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.6g", v);
  return b;
}
}  // namespace

std::string format_mesh_info(const MeshInfo& i) {
  const MeshReport& r = i.report;
  std::ostringstream s;
  s << "mesh: " << i.path << "\n";
  s << "vertices: " << i.vertices << "  faces: " << i.faces << "\n";
  s << "bounds: [" << num(i.bounds.lo[0]) << ", " << num(i.bounds.lo[1]) << ", " << num(i.bounds.lo[2]) << "] .. ["
    << num(i.bounds.hi[0]) << ", " << num(i.bounds.hi[1]) << ", " << num(i.bounds.hi[2]) << "] m\n";
  s << "watertight: " << (r.watertight ? "yes" : "no") << "  (boundary edges " << r.boundary_edges
    << ", non-manifold edges " << r.nonmanifold_edges << ", misoriented edges " << r.misoriented_edges << ")\n";
  s << "area: " << num(i.area) << " m^2  volume: " << num(i.volume) << " m^3"
    << (i.volume_exact ? "" : " (approximate: surface not closed)") << "\n";
  s << "repaired: " << r.repaired() << " (degenerate triangles " << r.degenerate_removed << ", duplicate triangles "
    << r.duplicate_removed << ", unused vertices " << r.unused_vertices_removed << ")";
  if (r.far_vertices_removed)
    s << "\ndropped: " << r.far_vertices_removed << " vertices beyond 1e6 m and the " << r.far_faces_removed << " faces using them";
  if (r.non_triangles_ignored) s << "\nignored: " << r.non_triangles_ignored << " point/line primitives";
  return s.str();
}

std::string mesh_info_json(const MeshInfo& i) {
  const MeshReport& r = i.report;
  nlohmann::json j;
  j["path"] = i.path;
  j["vertices"] = i.vertices;
  j["faces"] = i.faces;
  j["bounds"] = {{"min", {i.bounds.lo[0], i.bounds.lo[1], i.bounds.lo[2]}},
                 {"max", {i.bounds.hi[0], i.bounds.hi[1], i.bounds.hi[2]}}};
  j["area"] = i.area;
  j["volume"] = i.volume;
  j["volume_exact"] = i.volume_exact;
  j["watertight"] = r.watertight;
  j["boundary_edges"] = r.boundary_edges;
  j["nonmanifold_edges"] = r.nonmanifold_edges;
  j["misoriented_edges"] = r.misoriented_edges;
  j["repaired"] = {{"degenerate_triangles", r.degenerate_removed},
                   {"duplicate_triangles", r.duplicate_removed},
                   {"unused_vertices", r.unused_vertices_removed},
                   {"far_vertices", r.far_vertices_removed},
                   {"far_faces", r.far_faces_removed},
                   {"total", r.repaired()}};
  j["input"] = {{"vertices", r.input_vertices},
                {"faces", r.input_faces},
                {"welded_vertices", r.welded_vertices},
                {"non_triangles_ignored", r.non_triangles_ignored}};
  return j.dump(2);
}

}  // namespace splatsim
