// Mesh loading, validation/repair, volume, info and the Embree queries (issue 4).
#include <assimp/scene.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <assimp/Exporter.hpp>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <random>
#include <string>
#include <vector>

#include "assets/mesh.hpp"
#include "assets/mesh_info.hpp"
#include "backends/embree/embree_scene.hpp"
#include "common/errors.hpp"
#include "support/test_meshes.hpp"

using namespace splatsim;
using splatsim::test::box_mesh;
using splatsim::test::icosphere;
namespace fs = std::filesystem;

namespace {

std::string tmpdir() {
  static std::string d = [] {
    fs::path p = fs::temp_directory_path() / ("splatsim_test_mesh_" + std::to_string(::getpid()));
    fs::create_directories(p);
    return p.string();
  }();
  return d;
}

void write_obj(const TriMesh& m, const std::string& path) {
  std::ofstream o(path);
  o.precision(17);
  o << "# icosphere\n";
  for (auto& v : m.vertices) o << "v " << v[0] << " " << v[1] << " " << v[2] << "\n";
  for (auto& f : m.faces) o << "f " << f[0] + 1 << " " << f[1] + 1 << " " << f[2] + 1 << "\n";
}

std::array<float, 3> fnormal(const TriMesh& m, const std::array<std::uint32_t, 3>& f) {
  const auto &a = m.vertices[f[0]], &b = m.vertices[f[1]], &c = m.vertices[f[2]];
  double e1[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, e2[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
  double n[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]};
  double l = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
  return {float(n[0] / l), float(n[1] / l), float(n[2] / l)};
}

void write_stl_ascii(const TriMesh& m, const std::string& path) {
  std::ofstream o(path);
  o.precision(9);
  o << "solid icosphere\n";
  for (auto& f : m.faces) {
    auto n = fnormal(m, f);
    o << " facet normal " << n[0] << " " << n[1] << " " << n[2] << "\n  outer loop\n";
    for (auto k : f) o << "   vertex " << float(m.vertices[k][0]) << " " << float(m.vertices[k][1]) << " " << float(m.vertices[k][2]) << "\n";
    o << "  endloop\n endfacet\n";
  }
  o << "endsolid icosphere\n";
}

void write_stl_binary(const TriMesh& m, const std::string& path) {
  std::ofstream o(path, std::ios::binary);
  char header[80] = {};
  std::strncpy(header, "binary icosphere", sizeof header);
  o.write(header, 80);
  const std::uint32_t n = std::uint32_t(m.faces.size());
  o.write(reinterpret_cast<const char*>(&n), 4);
  for (auto& f : m.faces) {
    auto nn = fnormal(m, f);
    o.write(reinterpret_cast<const char*>(nn.data()), 12);
    for (auto k : f) {
      float p[3] = {float(m.vertices[k][0]), float(m.vertices[k][1]), float(m.vertices[k][2])};
      o.write(reinterpret_cast<const char*>(p), 12);
    }
    const std::uint16_t attr = 0;
    o.write(reinterpret_cast<const char*>(&attr), 2);
  }
}

// Other formats through assimp's own exporters ("ply", "gltf2", "collada").
void write_assimp(const TriMesh& m, const std::string& path, const char* format) {
  aiScene s;
  s.mRootNode = new aiNode();
  s.mNumMaterials = 1;
  s.mMaterials = new aiMaterial*[1];
  s.mMaterials[0] = new aiMaterial();
  s.mNumMeshes = 1;
  s.mMeshes = new aiMesh*[1];
  aiMesh* am = new aiMesh();
  s.mMeshes[0] = am;
  am->mMaterialIndex = 0;
  am->mPrimitiveTypes = aiPrimitiveType_TRIANGLE;
  s.mRootNode->mNumMeshes = 1;
  s.mRootNode->mMeshes = new unsigned[1]{0};
  am->mNumVertices = unsigned(m.vertices.size());
  am->mVertices = new aiVector3D[am->mNumVertices];
  for (unsigned i = 0; i < am->mNumVertices; ++i)
    am->mVertices[i] = aiVector3D(float(m.vertices[i][0]), float(m.vertices[i][1]), float(m.vertices[i][2]));
  am->mNumFaces = unsigned(m.faces.size());
  am->mFaces = new aiFace[am->mNumFaces];
  for (unsigned i = 0; i < am->mNumFaces; ++i) {
    am->mFaces[i].mNumIndices = 3;
    am->mFaces[i].mIndices = new unsigned[3]{m.faces[i][0], m.faces[i][1], m.faces[i][2]};
  }
  Assimp::Exporter ex;
  ASSERT_EQ(ex.Export(&s, format, path), AI_SUCCESS) << format << ": " << ex.GetErrorString();
}

void write_text(const std::string& path, const std::string& text) {
  std::ofstream o(path, std::ios::binary);
  o << text;
}

template <class F>
std::string input_error_of(F&& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no InputError)";
}

}  // namespace

// ---- loading ---------------------------------------------------------------------------------

TEST(Mesh, EveryFormatLoadsToTheSameCounts) {
  const TriMesh s = icosphere(3, 0.25, {0.1, -0.2, 0.3});  // 642 vertices, 1280 faces
  ASSERT_EQ(s.vertices.size(), 642u);
  ASSERT_EQ(s.faces.size(), 1280u);
  const double v_ref = mesh_volume(s);
  const std::string d = tmpdir();
  write_obj(s, d + "/s.obj");
  write_stl_ascii(s, d + "/s_ascii.stl");
  write_stl_binary(s, d + "/s_bin.stl");
  write_assimp(s, d + "/s.ply", "ply");
  write_assimp(s, d + "/s.gltf", "gltf2");
  write_assimp(s, d + "/s.dae", "collada");
  for (const char* name : {"s.obj", "s_ascii.stl", "s_bin.stl", "s.ply", "s.gltf", "s.dae"}) {
    SCOPED_TRACE(name);
    const LoadedMesh lm = load_mesh(d + "/" + name);
    EXPECT_EQ(lm.mesh.vertices.size(), 642u);
    EXPECT_EQ(lm.mesh.faces.size(), 1280u);
    EXPECT_TRUE(lm.report.watertight);
    EXPECT_EQ(lm.report.boundary_edges, 0u);
    EXPECT_EQ(lm.report.misoriented_edges, 0u);
    EXPECT_EQ(lm.report.repaired(), 0u);
    EXPECT_NEAR(mesh_volume(lm.mesh), v_ref, 1e-6 * v_ref);  // float files: ~1e-7 relative
    const Aabb b = mesh_bounds(lm.mesh);
    EXPECT_NEAR(b.lo[0], 0.1 - 0.25, 1e-6);
    EXPECT_NEAR(b.hi[2], 0.3 + 0.25, 1e-6);
  }
  // STL stores three corners per triangle; after assimp's join and our weld: 642.
  const LoadedMesh stl = load_mesh(d + "/s_bin.stl");
  EXPECT_GE(stl.report.input_vertices, 642u);
  EXPECT_EQ(stl.report.input_vertices - stl.report.welded_vertices, 642u);
}

TEST(Mesh, UnitsAndTransformAppliedAtLoad) {
  const TriMesh s = icosphere(2, 100.0);  // 100 mm radius
  const std::string p = tmpdir() + "/mm.obj";
  write_obj(s, p);
  // mm -> m, then scale 2 along x, rotate 90 deg about z (x -> y), translate (1, 2, 3) m.
  const double h = std::sqrt(0.5);
  const MeshTransform xf = MeshTransform::from_trs({1, 2, 3}, {h, 0, 0, h}, {2, 1, 1}, unit_scale_of("mm"));
  const LoadedMesh lm = load_mesh(p, xf);
  const Aabb b = mesh_bounds(lm.mesh);
  EXPECT_NEAR(b.lo[0], 1 - 0.1, 1e-9);
  EXPECT_NEAR(b.hi[0], 1 + 0.1, 1e-9);
  EXPECT_NEAR(b.lo[1], 2 - 0.2, 1e-9);  // the x-stretch now lies along y
  EXPECT_NEAR(b.hi[1], 2 + 0.2, 1e-9);
  EXPECT_NEAR(b.hi[2], 3 + 0.1, 1e-9);
  const double v = mesh_volume(lm.mesh);
  EXPECT_NEAR(v, 2 * 1e-9 * mesh_volume(s), 1e-6 * v);  // det = 2 * (1e-3)^3; assimp reads float32
  // A mirror keeps the volume positive (winding flipped with it).
  MeshTransform mir;
  mir.matrix[0] = -1;
  EXPECT_NEAR(mesh_volume(load_mesh(p, mir).mesh), mesh_volume(s), 1e-6 * mesh_volume(s));
  EXPECT_DOUBLE_EQ(unit_scale_of("inch"), 0.0254);
  EXPECT_NE(input_error_of([] { unit_scale_of("furlong"); }).find("furlong"), std::string::npos);
}

// ---- volume ----------------------------------------------------------------------------------

TEST(Mesh, VolumeByDivergenceTheorem) {
  const double r = 0.7;
  const TriMesh s = icosphere(4, r, {3, -1, 2});  // 5120 faces, off the origin
  const double v = mesh_volume(s);
  const double v_sphere = 4.0 / 3.0 * M_PI * r * r * r;
  // The polyhedron is inscribed: it lies between the ball of its smallest face-plane distance
  // and the sphere.
  double rin = r;
  for (const auto& f : s.faces) {
    const auto &a = s.vertices[f[0]], &b = s.vertices[f[1]], &c = s.vertices[f[2]];
    const double cen[3] = {(a[0] + b[0] + c[0]) / 3 - 3, (a[1] + b[1] + c[1]) / 3 + 1, (a[2] + b[2] + c[2]) / 3 - 2};
    auto n = fnormal(s, f);
    rin = std::min(rin, std::abs(cen[0] * n[0] + cen[1] * n[1] + cen[2] * n[2]));
  }
  const double v_in = 4.0 / 3.0 * M_PI * rin * rin * rin;
  std::printf("icosphere(4) r=%.2f: volume %.6f, sphere %.6f (rel %.3e), inscribed-ball bound %.6f\n", r, v, v_sphere,
              (v_sphere - v) / v_sphere, v_in);
  EXPECT_LT(v, v_sphere);
  EXPECT_GT(v, v_in);
  EXPECT_LT((v_sphere - v) / v_sphere, 3e-3);
  // Box: exact.
  EXPECT_NEAR(mesh_volume(box_mesh({0.3, 0.2, 0.1}, {5, 5, 5})), 8 * 0.3 * 0.2 * 0.1, 1e-12);
  EXPECT_NEAR(mesh_area(box_mesh({0.3, 0.2, 0.1})), 8 * (0.06 + 0.03 + 0.02), 1e-12);
}

// ---- bad meshes ------------------------------------------------------------------------------

TEST(Mesh, NoFacesIsAnInputError) {
  const std::string p = tmpdir() + "/points.obj";
  write_text(p, "v 0 0 0\nv 1 0 0\nv 0 1 0\n");
  const std::string e = input_error_of([&] { load_mesh(p); });
  EXPECT_NE(e.find(p), std::string::npos) << e;
  EXPECT_NE(e.find("no faces"), std::string::npos) << e;
  TriMesh m;
  m.vertices = {{0, 0, 0}};
  EXPECT_NE(input_error_of([&] { repair_mesh(m, "mem"); }).find("no faces"), std::string::npos);
  // Only degenerate triangles: nothing left after the repair.
  TriMesh d;
  d.vertices = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}};
  d.faces = {{0, 1, 2}, {0, 0, 1}};
  EXPECT_NE(input_error_of([&] { repair_mesh(d, "mem"); }).find("no faces left"), std::string::npos);
}

TEST(Mesh, NanVertexIsAnInputError) {
  TriMesh m = icosphere(1, 1);
  m.vertices[7][1] = std::nan("");
  const std::string e = input_error_of([&] { repair_mesh(m, "nan-mesh"); });
  EXPECT_NE(e.find("vertex 7 is not finite"), std::string::npos) << e;
  // In a file (the OBJ reader takes "nan"/"inf" or not: either way an InputError, never a crash).
  const std::string p = tmpdir() + "/nan.obj";
  write_text(p, "v 0 0 0\nv 1 0 0\nv nan 1 0\nv 0 0 inf\nf 1 2 3\nf 1 2 4\n");
  const std::string ef = input_error_of([&] { load_mesh(p); });
  std::printf("nan.obj: %s\n", ef.c_str());
  EXPECT_NE(ef.find(p), std::string::npos) << ef;
  EXPECT_NE(ef, "(no InputError)");
  // A transform that overflows.
  MeshTransform big;
  big.unit_scale = 1e308;
  const std::string ok = tmpdir() + "/big.obj";
  write_obj(icosphere(0, 10), ok);
  EXPECT_NE(input_error_of([&] { load_mesh(ok, big); }).find("not finite"), std::string::npos);
}

// A PLY face without corners made assimp's post-processing abort the process (an ai_assert in
// its Triangulate step; found by fuzz/mesh_loader_fuzz): it is dropped and counted instead.
TEST(Mesh, PlyFaceWithoutCornersIsDroppedNotAborted) {
  const std::string p = tmpdir() + "/empty_face.ply";
  write_text(p,
             "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n"
             "element face 4\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n"
             "3 0 2 1\n3 0 1 3\n3 0 3 2\n0\n");
  const LoadedMesh m = load_mesh(p);
  EXPECT_EQ(m.mesh.faces.size(), 3u);
  EXPECT_EQ(m.report.non_triangles_ignored, 1u);
}

TEST(Mesh, UnreadableAndMissingFilesAreInputErrors) {
  const std::string p = tmpdir() + "/garbage.stl";
  static const char garbage[] = "\x01\x02garbage that is no mesh\xff\xfe";
  write_text(p, std::string(garbage, sizeof garbage - 1));  // every byte but the terminator
  const std::string e = input_error_of([&] { load_mesh(p); });
  EXPECT_NE(e.find(p), std::string::npos) << e;
  const std::string q = tmpdir() + "/missing.obj";
  EXPECT_NE(input_error_of([&] { load_mesh(q); }).find("not found"), std::string::npos);
}

TEST(Mesh, DegenerateAndDuplicateTrianglesAreRemovedAndCounted) {
  TriMesh m = icosphere(2, 1);  // 320 faces, closed
  const std::size_t nf = m.faces.size();
  const auto f0 = m.faces[0], f1 = m.faces[1];
  m.faces.push_back({f0[0], f0[0], f0[1]});                    // repeated index
  m.vertices.push_back({0.5 * (m.vertices[f0[0]][0] + m.vertices[f0[1]][0]),
                        0.5 * (m.vertices[f0[0]][1] + m.vertices[f0[1]][1]),
                        0.5 * (m.vertices[f0[0]][2] + m.vertices[f0[1]][2])});
  m.faces.push_back({f0[0], f0[1], std::uint32_t(m.vertices.size() - 1)});  // collinear: zero area
  m.faces.push_back({f0[1], f0[1], f0[1]});                    // a point
  m.faces.push_back(f1);                                       // duplicate
  m.faces.push_back({f1[0], f1[2], f1[1]});                    // duplicate, reversed
  const MeshReport r = repair_mesh(m, "mem");
  EXPECT_EQ(r.degenerate_removed, 3u);
  EXPECT_EQ(r.duplicate_removed, 2u);
  EXPECT_EQ(r.unused_vertices_removed, 1u);  // the collinear midpoint
  EXPECT_EQ(r.repaired(), 6u);
  EXPECT_EQ(m.faces.size(), nf);
  EXPECT_TRUE(r.watertight);
  // Through a file too (an OBJ with a zero-area triangle appended).
  TriMesh s = icosphere(1, 1);
  const std::string p = tmpdir() + "/degenerate.obj";
  write_obj(s, p);
  { std::ofstream o(p, std::ios::app); o << "f 1 1 2\nf 1 2 3\nf 1 2 3\n"; }
  const LoadedMesh lm = load_mesh(p);
  EXPECT_EQ(lm.report.degenerate_removed, 1u);
  // "f 1 2 3" may or may not exist in the sphere; both copies beyond the first are duplicates.
  EXPECT_GE(lm.report.duplicate_removed, 1u);
}

TEST(Mesh, OpenAndNonManifoldSurfacesAreReported) {
  TriMesh open = icosphere(2, 1);
  open.faces.erase(open.faces.begin());  // one triangle out: a triangular hole
  MeshReport r = repair_mesh(open, "open");
  EXPECT_FALSE(r.watertight);
  EXPECT_EQ(r.boundary_edges, 3u);
  EXPECT_EQ(r.nonmanifold_edges, 0u);
  TriMesh fin = icosphere(2, 1);
  const auto f = fin.faces[0];
  fin.vertices.push_back({2, 2, 2});
  fin.faces.push_back({f[0], f[1], std::uint32_t(fin.vertices.size() - 1)});  // a third face on one edge
  r = repair_mesh(fin, "fin");
  EXPECT_FALSE(r.watertight);
  EXPECT_EQ(r.nonmanifold_edges, 1u);
  EXPECT_EQ(r.boundary_edges, 2u);
  TriMesh flip = icosphere(2, 1);
  std::swap(flip.faces[5][1], flip.faces[5][2]);
  r = repair_mesh(flip, "flip");
  EXPECT_TRUE(r.watertight);
  EXPECT_EQ(r.misoriented_edges, 3u);
  // The cloth in shared data: an open sheet.
  const LoadedMesh cloth = load_mesh(SPLATSIM_SHARED_DIR "/data/meshes/bullet3_cloth_z_up.obj");
  EXPECT_FALSE(cloth.report.watertight);
  EXPECT_GT(cloth.report.boundary_edges, 0u);
}

TEST(Mesh, InfoOfTheBunny) {
  const std::string p = SPLATSIM_SHARED_DIR "/data/meshes/mujoco_stanford_bunny.obj";
  const MeshInfo i = mesh_info(p);
  std::printf("%s\n", format_mesh_info(i).c_str());
  EXPECT_EQ(i.report.input_faces, 4968u);
  EXPECT_GT(i.faces, 4900u);
  EXPECT_GT(i.volume, 0);
  const auto j = nlohmann::json::parse(mesh_info_json(i));
  EXPECT_EQ(j["faces"].get<std::size_t>(), i.faces);
  EXPECT_EQ(j["watertight"].get<bool>(), i.report.watertight);
  EXPECT_EQ(j["repaired"]["total"].get<std::size_t>(), i.report.repaired());
  EXPECT_TRUE(looks_like_mesh_path("a/b.STL"));
  EXPECT_FALSE(looks_like_mesh_path("scene.toml"));
}

// ---- Embree ----------------------------------------------------------------------------------

TEST(Embree, ClosestPointRayAndHitCount) {
  const double r = 0.5;
  const Vec3d c{0.2, 0.1, -0.3};
  const TriMesh s = icosphere(4, r, c);
  embree::EmbreeScene scene(s);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.5, 1.5);
  std::vector<Vec3d> pts;
  for (int i = 0; i < 2000; ++i) pts.push_back({c[0] + u(rng), c[1] + u(rng), c[2] + u(rng)});
  const auto hits = scene.closest_points(pts);
  double worst = 0;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const double rho = std::sqrt((pts[i][0] - c[0]) * (pts[i][0] - c[0]) + (pts[i][1] - c[1]) * (pts[i][1] - c[1]) +
                                 (pts[i][2] - c[2]) * (pts[i][2] - c[2]));
    worst = std::max(worst, std::abs(hits[i].distance - std::abs(rho - r)));
    // batch == single, and the reported point is at the reported distance
    const auto h1 = scene.closest_point(pts[i]);
    ASSERT_EQ(h1.face, hits[i].face);
    const double e = std::sqrt((h1.point[0] - pts[i][0]) * (h1.point[0] - pts[i][0]) +
                               (h1.point[1] - pts[i][1]) * (h1.point[1] - pts[i][1]) +
                               (h1.point[2] - pts[i][2]) * (h1.point[2] - pts[i][2]));
    ASSERT_NEAR(e, h1.distance, 1e-12);
  }
  std::printf("closest point vs sphere: max |d - |rho - r|| = %.3e (polyhedral sag of icosphere(4))\n", worst);
  EXPECT_LT(worst, 2e-3 * r);
  // Against brute force over every triangle on a few points (exact same answer).
  for (int i = 0; i < 50; ++i) {
    double best = 1e300;
    for (const auto& f : s.faces) {
      const Vec3d q = embree::closest_point_on_triangle(pts[i], s.vertices[f[0]], s.vertices[f[1]], s.vertices[f[2]]);
      best = std::min(best, std::sqrt((q[0] - pts[i][0]) * (q[0] - pts[i][0]) + (q[1] - pts[i][1]) * (q[1] - pts[i][1]) +
                                      (q[2] - pts[i][2]) * (q[2] - pts[i][2])));
    }
    ASSERT_NEAR(hits[i].distance, best, 1e-12);
  }
  // Radius-limited: nothing within 0.01 of the centre.
  EXPECT_FALSE(scene.closest_point(c, 0.01).found());
  // Ray from outside through the centre: first hit at ~2 - r, two crossings; from inside one.
  embree::Ray ray;
  ray.origin = {c[0] - 2, c[1], c[2]};
  ray.dir = {1, 0, 0};
  const auto h = scene.intersect(ray);
  ASSERT_TRUE(h.hit);
  EXPECT_NEAR(h.t, 2 - r, 2e-3 * r);
  EXPECT_LT(h.normal[0], -0.99);  // outward normal faces the ray
  EXPECT_EQ(scene.hit_count(ray), 2);
  embree::Ray in_ray;
  in_ray.origin = c;
  in_ray.dir = {0.3, -0.5, 0.8};
  EXPECT_EQ(scene.hit_count(in_ray), 1);
  EXPECT_TRUE(scene.inside_by_rays(c));
  EXPECT_FALSE(scene.inside_by_rays({c[0] + 0.6, c[1], c[2]}));
  // Batched rays: 500 rays from inside, every one crosses once; misses report no hit.
  std::vector<embree::Ray> rays;
  for (int i = 0; i < 500; ++i) {
    embree::Ray q;
    q.origin = {c[0] + 0.25 * u(rng) / 1.5, c[1] + 0.25 * u(rng) / 1.5, c[2] + 0.25 * u(rng) / 1.5};  // |o - c| < 0.44
    q.dir = {u(rng), u(rng), u(rng) + 1e-3};
    rays.push_back(q);
  }
  const auto counts = scene.hit_counts(rays);
  const auto first = scene.intersect(rays);
  int ones = 0, hits_all = 0;
  for (std::size_t i = 0; i < rays.size(); ++i) {
    ones += counts[i] == 1;
    hits_all += first[i].hit;
  }
  for (std::size_t i = 0; i < rays.size(); ++i)
    if (!first[i].hit)
      std::printf("miss: o %.17g %.17g %.17g d %.17g %.17g %.17g\n", rays[i].origin[0], rays[i].origin[1], rays[i].origin[2],
                  rays[i].dir[0], rays[i].dir[1], rays[i].dir[2]);
  EXPECT_EQ(ones, 500);
  EXPECT_EQ(hits_all, 500);
  embree::Ray miss;
  miss.origin = {c[0] + 2, c[1], c[2]};
  miss.dir = {1, 0, 0};
  EXPECT_FALSE(scene.intersect(miss).hit);
  EXPECT_EQ(scene.hit_count(miss), 0);
}
