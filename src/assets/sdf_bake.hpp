#pragma once
// Signed distance fields baked from a triangle mesh into a device View (geometry::SdfGrid),
// on the host, once per rigid shape; device kernels sample them with
// kernels/geometry/sdf_sampler.hpp.
//
// Grid: in the body (mesh) frame, nodes at origin + (i, j, k) * dx spanning the mesh bounds
// plus `band` on every side (origin = bounds.lo - band, n = ceil(extent + 2 band) / dx + 1).
// Default: dx = longest extent / 64, band = 3 cells.
//
// Distance: exact unsigned distance to the triangles at every node (Embree closest-point
// query, computed in double; each node's search radius is the distance to the previous node's
// closest triangle, a safe upper bound that keeps the query small).
//
// Sign (SdfSignMethod::WindingNumber, the default): inside where the generalized winding number
// w(x) = (1/4pi) sum of the triangles' signed solid angles seen from x is above 0.5 (Jacobson et
// al. 2013). It is exactly 1 inside / 0 outside a closed outward-oriented surface, and degrades
// gracefully on open, non-manifold or self-intersecting ones (holes, scanned bunnies), where
// parity of ray crossings fails. It is evaluated with the hierarchical approximation of Barill
// et al. 2018 ("Fast winding numbers"): a BVH over the triangles, the exact Van Oosterom–
// Strackee solid angle for near triangles and a first-order (dipole) expansion of a cluster
// when the point is further than beta (default 2) times the cluster radius from its
// area-weighted centre. Its error against the exact sum, measured more than a cell away from
// the surface, is below 0.07 on the bunny and 0.04 on a punctured sphere (tests), well inside
// the margin to the 0.5 threshold, where the exact value is ~0 or ~1 except in a hole's mouth.
// SdfSignMethod::RayVote: majority of `vote_rays` ray-crossing parities instead (slower).
//
// Gradient (optional, default on): the exact unit gradient sign * (x - closest) / |x - closest|
// at each node (the face normal where x lies on the surface), into SdfGrid::grad.
#include <cstddef>
#include <memory>

#include "assets/mesh.hpp"
#include "backends/embree/embree_scene.hpp"
#include "backends/exec_space.hpp"
#include "kernels/geometry/sdf.hpp"

namespace splatsim {

enum class SdfSignMethod { WindingNumber, RayVote };

struct SdfBakeOptions {
  int resolution = 64;  // cells along the longest axis of the mesh bounds (when dx <= 0)
  double dx = 0;        // node spacing, m; > 0 overrides resolution
  double band = -1;     // padding beyond the mesh bounds, m; < 0: 3 cells
  bool gradient = true; // also bake SdfGrid::grad
  SdfSignMethod sign = SdfSignMethod::WindingNumber;
  double winding_threshold = 0.5;  // inside where w > this
  double winding_beta = 2.0;       // far-field acceptance: |x - c| > beta * r
  int vote_rays = 7;               // RayVote only
};

struct SdfBakeStats {
  double seconds_bvh = 0;       // Embree BVH + winding-number tree build
  double seconds_distance = 0;  // closest point at every node
  double seconds_sign = 0;      // winding number (or ray vote) at every node
  double seconds_copy = 0;      // host -> device copy
  std::size_t nodes = 0;
  std::size_t inside_nodes = 0;
};

struct SdfBake {
  geometry::SdfGrid<Device> grid;
  SdfBakeStats stats;
};

// Builds an Embree scene for the mesh and bakes (the mesh must have passed repair_mesh).
SdfBake bake_sdf(const TriMesh& mesh, const SdfBakeOptions& options = {});
// Bakes against an existing scene (its mesh).
SdfBake bake_sdf(const embree::EmbreeScene& scene, const SdfBakeOptions& options = {});

// Generalized winding number of a triangle mesh.
class WindingNumber {
 public:
  explicit WindingNumber(const TriMesh& mesh, double beta = 2.0);
  ~WindingNumber();
  WindingNumber(WindingNumber&&) noexcept;
  WindingNumber& operator=(WindingNumber&&) noexcept;
  double operator()(const Vec3d& x) const;  // hierarchical approximation
  double exact(const Vec3d& x) const;       // brute-force sum over every triangle
 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Brute-force generalized winding number (reference).
double winding_number_exact(const TriMesh& mesh, const Vec3d& x);

}  // namespace splatsim
