#pragma once
// A short summary of a triangle mesh (what `splatsim info MESH` prints), as text or JSON.
#include <string>

#include "assets/mesh.hpp"

namespace splatsim {

struct MeshInfo {
  std::string path;
  std::size_t vertices = 0;  // after welding and repair
  std::size_t faces = 0;
  Aabb bounds;               // m
  double area = 0;           // m^2
  double volume = 0;         // m^3, divergence theorem
  bool volume_exact = false; // false when the surface is open or non-manifold (volume approximate)
  MeshReport report;
};

// Loads (load_mesh: InputError for unreadable / empty / NaN meshes) and summarises.
MeshInfo mesh_info(const std::string& path, const MeshTransform& xf = {});
MeshInfo mesh_info(const LoadedMesh& mesh, const std::string& path);

// True for file names assimp would read as meshes (.obj .stl .ply .gltf .glb .dae .off .3ds
// .fbx); a .ply holding Gaussians is told apart by the caller.
bool looks_like_mesh_path(const std::string& path);

// A few human-readable lines, '\n'-separated, without a trailing newline.
std::string format_mesh_info(const MeshInfo& info);

// {"path", "vertices", "faces", "bounds": {"min": [..], "max": [..]}, "area", "volume",
//  "volume_exact", "watertight", "boundary_edges", "nonmanifold_edges", "misoriented_edges",
//  "repaired": {"degenerate_triangles", "duplicate_triangles", "unused_vertices", "total"},
//  "input": {"vertices", "faces", "welded_vertices", "non_triangles_ignored"}}
// (pretty-printed, 2-space indent).
std::string mesh_info_json(const MeshInfo& info);

}  // namespace splatsim
