#include "assets/mesh.hpp"

#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <algorithm>
#include <assimp/Importer.hpp>
#include <cctype>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <unordered_map>

#include "common/errors.hpp"

namespace splatsim {
namespace {

std::string lower(std::string s) {
  for (char& c : s) c = char(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

std::string fmt_vertex(const std::array<double, 3>& v) {
  char b[128];
  std::snprintf(b, sizeof b, "(%g, %g, %g)", v[0], v[1], v[2]);
  return b;
}

struct PosHash {
  std::size_t operator()(const std::array<double, 3>& p) const {
    std::uint64_t h = 1469598103934665603ull;
    for (double d : p) {
      if (d == 0.0) d = 0.0;  // -0 and +0 weld together
      std::uint64_t u;
      std::memcpy(&u, &d, 8);
      h ^= u + 0x9e3779b97f4a7c15ull + (h << 6) + (h >> 2);
    }
    return std::size_t(h);
  }
};
struct PosEq {
  bool operator()(const std::array<double, 3>& a, const std::array<double, 3>& b) const {
    return a[0] == b[0] && a[1] == b[1] && a[2] == b[2];
  }
};

std::uint64_t edge_key(std::uint32_t a, std::uint32_t b) {
  if (a > b) std::swap(a, b);
  return (std::uint64_t(a) << 32) | b;
}

}  // namespace

double unit_scale_of(const std::string& units_in) {
  const std::string u = lower(units_in);
  if (u == "m" || u == "meter" || u == "meters" || u == "metre" || u == "metres") return 1.0;
  if (u == "cm" || u == "centimeter" || u == "centimeters" || u == "centimetre" || u == "centimetres") return 1e-2;
  if (u == "mm" || u == "millimeter" || u == "millimeters" || u == "millimetre" || u == "millimetres") return 1e-3;
  if (u == "um" || u == "micrometer" || u == "micrometers" || u == "micron" || u == "microns") return 1e-6;
  if (u == "km" || u == "kilometer" || u == "kilometers") return 1e3;
  if (u == "in" || u == "inch" || u == "inches") return 0.0254;
  if (u == "ft" || u == "foot" || u == "feet") return 0.3048;
  throw InputError("unknown mesh units '" + units_in + "' (use m, cm, mm, um, km, in or ft)");
}

MeshTransform MeshTransform::from_trs(const Vec3d& t, const std::array<double, 4>& q_in, const Vec3d& s,
                                      double unit_scale) {
  const double qn = std::sqrt(q_in[0] * q_in[0] + q_in[1] * q_in[1] + q_in[2] * q_in[2] + q_in[3] * q_in[3]);
  if (!(qn > 0) || !std::isfinite(qn)) throw InputError("mesh rotation quaternion is zero or not finite");
  const double w = q_in[0] / qn, x = q_in[1] / qn, y = q_in[2] / qn, z = q_in[3] / qn;
  const double R[3][3] = {{1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)},
                          {2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)},
                          {2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)}};
  MeshTransform m;
  m.unit_scale = unit_scale;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) m.matrix[4 * i + j] = R[i][j] * s[j];
    m.matrix[4 * i + 3] = t[i];
  }
  return m;
}

bool MeshTransform::is_identity() const {
  static const MeshTransform id;
  return unit_scale == 1.0 && matrix == id.matrix;
}

Aabb mesh_bounds(const TriMesh& m) {
  Aabb b;
  if (m.vertices.empty()) return b;
  b.lo = b.hi = m.vertices[0];
  for (const auto& v : m.vertices)
    for (int k = 0; k < 3; ++k) {
      b.lo[k] = std::min(b.lo[k], v[k]);
      b.hi[k] = std::max(b.hi[k], v[k]);
    }
  return b;
}

double mesh_volume(const TriMesh& m) {
  // Signed tetrahedra against the bounds' centre (same value for a closed surface, and a
  // smaller rounding error than against the origin when the mesh sits far from it).
  const Aabb b = mesh_bounds(m);
  const double c[3] = {0.5 * (b.lo[0] + b.hi[0]), 0.5 * (b.lo[1] + b.hi[1]), 0.5 * (b.lo[2] + b.hi[2])};
  double v = 0;
  for (const auto& f : m.faces) {
    double a[3], p[3], q[3];
    for (int k = 0; k < 3; ++k) {
      a[k] = m.vertices[f[0]][k] - c[k];
      p[k] = m.vertices[f[1]][k] - c[k];
      q[k] = m.vertices[f[2]][k] - c[k];
    }
    v += a[0] * (p[1] * q[2] - p[2] * q[1]) + a[1] * (p[2] * q[0] - p[0] * q[2]) + a[2] * (p[0] * q[1] - p[1] * q[0]);
  }
  return v / 6.0;
}

double mesh_area(const TriMesh& m) {
  double s = 0;
  for (const auto& f : m.faces) {
    const auto &a = m.vertices[f[0]], &b = m.vertices[f[1]], &c = m.vertices[f[2]];
    const double e1[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
    const double e2[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
    const double x = e1[1] * e2[2] - e1[2] * e2[1], y = e1[2] * e2[0] - e1[0] * e2[2], z = e1[0] * e2[1] - e1[1] * e2[0];
    s += 0.5 * std::sqrt(x * x + y * y + z * z);
  }
  return s;
}

void analyze_topology(const TriMesh& m, MeshReport& r) {
  // Per undirected edge: face count and the net direction (+1 for a->b with a<b, -1 otherwise).
  struct E {
    std::uint32_t count = 0;
    int net = 0;
  };
  std::unordered_map<std::uint64_t, E> edges;
  edges.reserve(m.faces.size() * 2);
  for (const auto& f : m.faces)
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t a = f[k], b = f[(k + 1) % 3];
      E& e = edges[edge_key(a, b)];
      ++e.count;
      e.net += a < b ? 1 : -1;
    }
  r.boundary_edges = r.nonmanifold_edges = r.misoriented_edges = 0;
  for (const auto& kv : edges) {
    if (kv.second.count == 1) ++r.boundary_edges;
    else if (kv.second.count > 2) ++r.nonmanifold_edges;
    else if (kv.second.net != 0) ++r.misoriented_edges;
  }
  r.watertight = !m.faces.empty() && r.boundary_edges == 0 && r.nonmanifold_edges == 0;
}

std::string mesh_warning(const MeshReport& r, const std::string& what) {
  if (r.far_vertices_removed == 0) return {};
  return what + ": " + std::to_string(r.far_vertices_removed) + " vertices with a coordinate beyond 1e6 m dropped, with the " +
         std::to_string(r.far_faces_removed) + " faces using them";
}

MeshReport repair_mesh(TriMesh& m, const std::string& what) {
  MeshReport r;
  r.input_vertices = m.vertices.size();
  r.input_faces = m.faces.size();
  for (std::size_t i = 0; i < m.vertices.size(); ++i) {
    const auto& v = m.vertices[i];
    if (!std::isfinite(v[0]) || !std::isfinite(v[1]) || !std::isfinite(v[2]))
      throw InputError(what + ": vertex " + std::to_string(i) + " is not finite " + fmt_vertex(v) +
                       " (NaN/Inf coordinates are not repaired)");
  }
  if (m.faces.empty()) throw InputError(what + ": mesh has no faces (no triangles to build a surface from)");
  for (std::size_t i = 0; i < m.faces.size(); ++i)
    for (int k = 0; k < 3; ++k)
      if (m.faces[i][k] >= m.vertices.size())
        throw InputError(what + ": face " + std::to_string(i) + " uses vertex " + std::to_string(m.faces[i][k]) +
                         " of " + std::to_string(m.vertices.size()));

  // Vertices beyond kFarVertex (1e30 in a file: a stray export value) go with every face using
  // them: their bounds would make the SDF bake and any grid over the mesh absurd.
  {
    std::vector<std::uint32_t> remap(m.vertices.size(), UINT32_MAX);
    std::vector<std::array<double, 3>> kept;
    kept.reserve(m.vertices.size());
    for (std::size_t i = 0; i < m.vertices.size(); ++i) {
      const auto& v = m.vertices[i];
      if (std::abs(v[0]) > kFarVertex || std::abs(v[1]) > kFarVertex || std::abs(v[2]) > kFarVertex) continue;
      remap[i] = std::uint32_t(kept.size());
      kept.push_back(v);
    }
    r.far_vertices_removed = m.vertices.size() - kept.size();
    if (r.far_vertices_removed > 0) {
      std::vector<std::array<std::uint32_t, 3>> faces;
      faces.reserve(m.faces.size());
      for (const auto& f : m.faces)
        if (remap[f[0]] != UINT32_MAX && remap[f[1]] != UINT32_MAX && remap[f[2]] != UINT32_MAX)
          faces.push_back({remap[f[0]], remap[f[1]], remap[f[2]]});
      r.far_faces_removed = m.faces.size() - faces.size();
      m.faces.swap(faces);
      m.vertices.swap(kept);
    }
  }

  // Weld identical positions.
  {
    std::unordered_map<std::array<double, 3>, std::uint32_t, PosHash, PosEq> index;
    index.reserve(m.vertices.size());
    std::vector<std::uint32_t> remap(m.vertices.size());
    std::vector<std::array<double, 3>> out;
    out.reserve(m.vertices.size());
    for (std::size_t i = 0; i < m.vertices.size(); ++i) {
      auto it = index.emplace(m.vertices[i], std::uint32_t(out.size()));
      if (it.second) out.push_back(m.vertices[i]);
      remap[i] = it.first->second;
    }
    r.welded_vertices = m.vertices.size() - out.size();
    m.vertices.swap(out);
    for (auto& f : m.faces)
      for (auto& k : f) k = remap[k];
  }

  // Degenerate and duplicate triangles.
  {
    struct Key {
      std::uint32_t a, b, c;
      bool operator==(const Key& o) const { return a == o.a && b == o.b && c == o.c; }
    };
    struct KeyHash {
      std::size_t operator()(const Key& k) const {
        std::uint64_t h = k.a;
        h = h * 0x9e3779b97f4a7c15ull ^ k.b;
        h = h * 0x9e3779b97f4a7c15ull ^ k.c;
        return std::size_t(h ^ (h >> 29));
      }
    };
    std::unordered_map<Key, char, KeyHash> seen;
    seen.reserve(m.faces.size());
    std::vector<std::array<std::uint32_t, 3>> out;
    out.reserve(m.faces.size());
    for (const auto& f : m.faces) {
      if (f[0] == f[1] || f[1] == f[2] || f[0] == f[2]) {
        ++r.degenerate_removed;
        continue;
      }
      const auto &a = m.vertices[f[0]], &b = m.vertices[f[1]], &c = m.vertices[f[2]];
      const double e1[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
      const double e2[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
      const double e3[3] = {c[0] - b[0], c[1] - b[1], c[2] - b[2]};
      const double x = e1[1] * e2[2] - e1[2] * e2[1], y = e1[2] * e2[0] - e1[0] * e2[2],
                   z = e1[0] * e2[1] - e1[1] * e2[0];
      const double cr = std::sqrt(x * x + y * y + z * z);
      const double l2 = std::max({e1[0] * e1[0] + e1[1] * e1[1] + e1[2] * e1[2],
                                  e2[0] * e2[0] + e2[1] * e2[1] + e2[2] * e2[2],
                                  e3[0] * e3[0] + e3[1] * e3[1] + e3[2] * e3[2]});
      if (!(cr > 1e-12 * l2)) {
        ++r.degenerate_removed;
        continue;
      }
      std::uint32_t s[3] = {f[0], f[1], f[2]};
      std::sort(s, s + 3);
      if (!seen.emplace(Key{s[0], s[1], s[2]}, 0).second) {
        ++r.duplicate_removed;
        continue;
      }
      out.push_back(f);
    }
    m.faces.swap(out);
  }
  if (m.faces.empty())
    throw InputError(what + ": mesh has no faces left after removing " + std::to_string(r.degenerate_removed) +
                     " degenerate and " + std::to_string(r.duplicate_removed) + " duplicate triangles" +
                     (r.far_faces_removed ? " and " + std::to_string(r.far_faces_removed) + " with vertices beyond 1e6 m" : ""));

  // Unused vertices.
  {
    std::vector<std::uint32_t> remap(m.vertices.size(), UINT32_MAX);
    for (const auto& f : m.faces)
      for (auto k : f) remap[k] = 0;
    std::vector<std::array<double, 3>> out;
    out.reserve(m.vertices.size());
    for (std::size_t i = 0; i < m.vertices.size(); ++i)
      if (remap[i] == 0) {
        remap[i] = std::uint32_t(out.size());
        out.push_back(m.vertices[i]);
      }
    r.unused_vertices_removed = m.vertices.size() - out.size();
    m.vertices.swap(out);
    for (auto& f : m.faces)
      for (auto& k : f) k = remap[k];
  }
  analyze_topology(m, r);
  return r;
}

namespace {
// assimp's PLY reader loops forever on a header without end_header: check the header first.
// A file that starts with the PLY magic must close its header within the first 1 MiB.
void check_ply_header(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::string line;
  if (!std::getline(in, line) || line.rfind("ply", 0) != 0) return;  // not a PLY: assimp decides
  std::size_t read = line.size() + 1;
  int number = 1;
  while (std::getline(in, line) && read < (std::size_t(1) << 20)) {
    read += line.size() + 1;
    ++number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line == "end_header") return;
  }
  throw InputError(path + ": PLY header has no end_header line (read " + std::to_string(number) +
                   " lines): not a complete PLY file");
}
}  // namespace

LoadedMesh load_mesh(const std::string& path, const MeshTransform& xf) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw InputError(path + ": mesh file not found");
  if (std::filesystem::is_directory(path, ec)) throw InputError(path + ": is a directory, not a mesh file");
  if (!(xf.unit_scale > 0) || !std::isfinite(xf.unit_scale))
    throw InputError(path + ": mesh unit scale must be a positive finite number");
  for (double v : xf.matrix)
    if (!std::isfinite(v)) throw InputError(path + ": mesh transform has a non-finite entry");

  check_ply_header(path);
  Assimp::Importer imp;
  imp.SetPropertyInteger(AI_CONFIG_PP_RVC_FLAGS, aiComponent_NORMALS | aiComponent_TANGENTS_AND_BITANGENTS |
                                                     aiComponent_COLORS | aiComponent_TEXCOORDS |
                                                     aiComponent_BONEWEIGHTS | aiComponent_ANIMATIONS |
                                                     aiComponent_TEXTURES | aiComponent_LIGHTS |
                                                     aiComponent_CAMERAS | aiComponent_MATERIALS);
  imp.SetPropertyBool(AI_CONFIG_IMPORT_COLLADA_IGNORE_UP_DIRECTION, true);
  const aiScene* sc = imp.ReadFile(path, aiProcess_ValidateDataStructure);
  if (!sc) throw InputError(path + ": cannot read mesh: " + imp.GetErrorString());
  // assimp's readers can leave a mesh's primitive types claiming polygons that no face has (a
  // malformed PLY face with no corners); its Triangulate step then aborts the whole process (an
  // ai_assert; mesh_loader_fuzz found it). So they are recomputed from the faces before
  // post-processing. A face without corners (which PreTransformVertices would count as a polygon)
  // becomes a point at vertex 0, dropped below with the other non-triangles and counted.
  for (unsigned mi = 0; mi < sc->mNumMeshes; ++mi) {
    aiMesh* am = sc->mMeshes[mi];  // the importer's own scene, which its post-processing edits too
    unsigned types = 0;
    for (unsigned f = 0; f < am->mNumFaces; ++f) {
      aiFace& face = am->mFaces[f];
      if (face.mNumIndices == 0) {
        if (am->mNumVertices == 0) throw InputError(path + ": cannot read mesh: faces without vertices");
        delete[] face.mIndices;
        face.mIndices = new unsigned[1]{0};
        face.mNumIndices = 1;
      }
      const unsigned n = face.mNumIndices;
      types |= n == 1 ? aiPrimitiveType_POINT : n == 2 ? aiPrimitiveType_LINE : n == 3 ? aiPrimitiveType_TRIANGLE
                                                                                  : aiPrimitiveType_POLYGON;
    }
    am->mPrimitiveTypes = types;
  }
  sc = imp.ApplyPostProcessing(aiProcess_Triangulate | aiProcess_JoinIdenticalVertices | aiProcess_RemoveComponent |
                               aiProcess_PreTransformVertices);
  if (!sc) throw InputError(path + ": cannot read mesh: " + imp.GetErrorString());

  LoadedMesh out;
  TriMesh& m = out.mesh;
  std::size_t non_tri = 0;
  for (unsigned mi = 0; mi < sc->mNumMeshes; ++mi) {
    const aiMesh* am = sc->mMeshes[mi];
    const std::uint32_t base = std::uint32_t(m.vertices.size());
    for (unsigned v = 0; v < am->mNumVertices; ++v)
      m.vertices.push_back({double(am->mVertices[v].x), double(am->mVertices[v].y), double(am->mVertices[v].z)});
    for (unsigned f = 0; f < am->mNumFaces; ++f) {
      const aiFace& af = am->mFaces[f];
      if (af.mNumIndices != 3) {
        ++non_tri;
        continue;
      }
      m.faces.push_back({base + af.mIndices[0], base + af.mIndices[1], base + af.mIndices[2]});
    }
  }
  // Units and placement.
  if (!xf.is_identity()) {
    const auto& M = xf.matrix;
    for (auto& v : m.vertices) {
      const double p[3] = {v[0] * xf.unit_scale, v[1] * xf.unit_scale, v[2] * xf.unit_scale};
      for (int i = 0; i < 3; ++i) v[i] = M[4 * i] * p[0] + M[4 * i + 1] * p[1] + M[4 * i + 2] * p[2] + M[4 * i + 3];
    }
    const double det = M[0] * (M[5] * M[10] - M[6] * M[9]) - M[1] * (M[4] * M[10] - M[6] * M[8]) +
                       M[2] * (M[4] * M[9] - M[5] * M[8]);
    if (det == 0) throw InputError(path + ": mesh transform is singular");
    if (det < 0)
      for (auto& f : m.faces) std::swap(f[1], f[2]);
  }
  out.report = repair_mesh(m, path);
  out.report.non_triangles_ignored = non_tri;
  return out;
}

}  // namespace splatsim
