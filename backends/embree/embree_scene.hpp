#pragma once
// Host-only Embree 3 backend: one BVH per rigid shape, answering exact queries on the host
// (Embree's GPU path is SYCL on Intel only, so device kernels get baked fields instead, see
// src/assets/sdf_bake.hpp). The BVH is in float (Embree); closest points and distances are
// computed in double against the mesh's own double vertices, so only the culling is in float.
// Every query is thread-safe; the batched forms run a Kokkos host parallel loop over the batch.
#include <array>
#include <cstdint>
#include <limits>
#include <memory>
#include <vector>

#include "assets/mesh.hpp"

namespace splatsim::embree {

struct ClosestHit {
  double distance = std::numeric_limits<double>::infinity();  // unsigned, m
  Vec3d point{0, 0, 0};                                       // closest point on the surface
  std::uint32_t face = UINT32_MAX;                            // triangle index, UINT32_MAX if none within the radius
  bool found() const { return face != UINT32_MAX; }
};

struct Ray {
  Vec3d origin{0, 0, 0};
  Vec3d dir{0, 0, 1};  // need not be unit; t is in units of |dir|
  double tnear = 0;
  double tfar = std::numeric_limits<double>::infinity();
};

struct RayHit {
  bool hit = false;
  double t = std::numeric_limits<double>::infinity();
  std::uint32_t face = UINT32_MAX;
  Vec3d normal{0, 0, 0};  // unit geometric normal of the face hit (its winding's outward side)
  Vec3d point{0, 0, 0};
};

class EmbreeScene {
 public:
  // Builds the BVH (threads: the Kokkos host concurrency, or `threads` if > 0).
  explicit EmbreeScene(const TriMesh& mesh, int threads = 0);
  ~EmbreeScene();
  EmbreeScene(EmbreeScene&&) noexcept;
  EmbreeScene& operator=(EmbreeScene&&) noexcept;
  EmbreeScene(const EmbreeScene&) = delete;
  EmbreeScene& operator=(const EmbreeScene&) = delete;

  const TriMesh& mesh() const;

  // Nearest surface point within max_radius (not found beyond it).
  ClosestHit closest_point(const Vec3d& p, double max_radius = std::numeric_limits<double>::infinity()) const;
  // First hit along the ray in (tnear, tfar).
  RayHit intersect(const Ray& ray) const;
  // Number of distinct surface crossings along the ray in (tnear, tfar): every hit is collected
  // in one traversal (an intersection filter rejects each), and hits closer than 1e-7 of the
  // mesh size along the ray (a ray through an edge or vertex shared by several triangles)
  // count once.
  int hit_count(const Ray& ray) const;
  // Inside by a vote of `rays` rays in fixed, well-spread random directions (odd crossing
  // count = inside); true if more than half say inside. For watertight meshes any ray is
  // right; the vote is a fallback where the winding number is not wanted.
  bool inside_by_rays(const Vec3d& p, int rays = 7) const;

  // Batched forms (Kokkos::DefaultHostExecutionSpace parallel loops).
  std::vector<ClosestHit> closest_points(const std::vector<Vec3d>& points,
                                         double max_radius = std::numeric_limits<double>::infinity()) const;
  std::vector<RayHit> intersect(const std::vector<Ray>& rays) const;
  std::vector<int> hit_counts(const std::vector<Ray>& rays) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Closest point to p on triangle (a, b, c) (Ericson, Real-Time Collision Detection 5.1.5).
Vec3d closest_point_on_triangle(const Vec3d& p, const Vec3d& a, const Vec3d& b, const Vec3d& c);

}  // namespace splatsim::embree
