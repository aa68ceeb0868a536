#pragma once
// Triangle meshes for rigid shapes, colliders and mesh-filled objects: loading (assimp: OBJ,
// ASCII/binary STL, PLY, glTF/GLB, DAE, ...), units and a placement applied at load, and a
// validation pass with a documented, counted repair.
//
// What happens to a bad mesh (MeshReport counts every repair; nothing here crashes):
//  - unreadable / missing file, unknown format            -> InputError (file + assimp's reason)
//  - no triangles (empty file, points or lines only)      -> InputError "no faces"
//  - a NaN/Inf vertex coordinate (in the file or after the transform) -> InputError naming it
//  - a face index out of range                            -> InputError
//  - a vertex with a coordinate beyond kFarVertex = 1e6 m (in the file or after the transform;
//    e.g. 1e30, a stray export value) -> dropped with every face using it, counted in
//    `far_vertices_removed` / `far_faces_removed`; mesh_warning() names both counts
//  - degenerate triangles (a repeated vertex index, or zero area: |e1 x e2| <= 1e-12 * (longest
//    edge)^2, i.e. collinear corners)                     -> removed, counted in `degenerate_removed`
//  - duplicate triangles (same three vertices as an earlier face, either orientation)
//                                                         -> removed, counted in `duplicate_removed`
//  - vertices no face uses (after the removals)           -> removed, counted in `unused_vertices_removed`
//  - open boundary edges (used by one face), non-manifold edges (used by three or more faces),
//    inconsistently oriented edges                        -> allowed, counted; watertight = false.
//    The signed distance bake (assets/sdf_bake.hpp) takes its sign from the generalized winding
//    number, which copes with such surfaces.
// Vertices at exactly the same position are welded into one (STL stores none shared; assimp
// keeps OBJ vertices apart when their normals/UVs differ): `welded_vertices` says how many.
// That is not a repair: it makes the topology (and the counts) the same whatever the format.
#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "common/geometry.hpp"

namespace splatsim {

// m: a vertex farther than this along an axis is no part of any scene (see the top of the file).
constexpr double kFarVertex = 1e6;

struct TriMesh {
  std::vector<std::array<double, 3>> vertices;        // m (after units and transform)
  std::vector<std::array<std::uint32_t, 3>> faces;    // counter-clockwise seen from outside
};

struct MeshReport {
  std::size_t input_vertices = 0;          // as the importer gave them (before welding)
  std::size_t input_faces = 0;             // triangles after triangulation
  std::size_t welded_vertices = 0;         // merged into an identical position (not a repair)
  std::size_t non_triangles_ignored = 0;   // point and line primitives in the file
  std::size_t degenerate_removed = 0;      // repeated index or zero-area triangles
  std::size_t duplicate_removed = 0;       // same vertex set as an earlier triangle
  std::size_t unused_vertices_removed = 0;
  std::size_t far_vertices_removed = 0;    // a coordinate beyond kFarVertex
  std::size_t far_faces_removed = 0;       // faces that used one of them
  std::size_t boundary_edges = 0;          // edges of exactly one triangle (open surface)
  std::size_t nonmanifold_edges = 0;       // edges of three or more triangles
  std::size_t misoriented_edges = 0;       // two-triangle edges walked the same way by both
  bool watertight = false;                 // no boundary, no non-manifold edge (closed 2-manifold)
  // Triangles and vertices removed by the repair.
  std::size_t repaired() const {
    return degenerate_removed + duplicate_removed + unused_vertices_removed + far_vertices_removed + far_faces_removed;
  }
};

// Placement applied at load: x_out = M * (unit_scale * x_file), M a row-major 4x4 affine
// (last row 0 0 0 1). A mirroring M (negative determinant) also flips the winding, so
// outward faces stay outward.
struct MeshTransform {
  double unit_scale = 1.0;  // file units -> m, see unit_scale_of
  std::array<double, 16> matrix{1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
  // M = T * R * S: scale per axis, then rotate by the quaternion (w, x, y, z; normalised
  // here, InputError if zero), then translate (m).
  static MeshTransform from_trs(const Vec3d& translation, const std::array<double, 4>& rotation_wxyz,
                                const Vec3d& scale, double unit_scale = 1.0);
  bool is_identity() const;
};

// "m", "cm", "mm", "um", "km", "in", "ft" (also "meter(s)", "millimeter(s)", "inch(es)", ...).
// Anything else is an InputError.
double unit_scale_of(const std::string& units);

struct LoadedMesh {
  TriMesh mesh;
  MeshReport report;
};

// Reads any format assimp reads (triangulated, identical vertices joined, normals/UVs/colours
// dropped, node transforms applied, all meshes of the file merged; DAE up-axis is ignored so
// coordinates are the file's), applies `xf`, welds and validates/repairs (see top of file).
LoadedMesh load_mesh(const std::string& path, const MeshTransform& xf = {});

// The validation and repair of load_mesh on a mesh already in memory (welding included);
// `what` names it in error messages (e.g. the file path).
MeshReport repair_mesh(TriMesh& mesh, const std::string& what);

// The warning a user should see for this repair (empty: none): vertices beyond kFarVertex
// dropped, with both counts; `what` names the mesh (its file).
std::string mesh_warning(const MeshReport& report, const std::string& what);

// Edge topology only (boundary / non-manifold / misoriented edges, watertight).
void analyze_topology(const TriMesh& mesh, MeshReport& report);

// Bounds of the vertices ({0,0,0},{0,0,0} for none).
Aabb mesh_bounds(const TriMesh& mesh);

// Enclosed volume by the divergence theorem: sum over faces of v0 . (v1 x v2) / 6 (m^3).
// Exact for a closed, consistently outward-oriented surface; for an open one it is the volume
// of the cone-closure towards the origin (depends on the origin: report it as approximate).
double mesh_volume(const TriMesh& mesh);

// Total surface area (m^2).
double mesh_area(const TriMesh& mesh);

}  // namespace splatsim
