// SDF bake from meshes (issue 4): distance within half a cell of the analytic one inside the
// band, unit gradients, sign right on a real non-watertight bunny and on a punctured sphere.
#include <gtest/gtest.h>

#include <Kokkos_Core.hpp>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <map>
#include <random>
#include <vector>

#include "support/test_meshes.hpp"
#include "assets/mesh.hpp"
#include "assets/sdf_bake.hpp"
#include "common/errors.hpp"
#include "backends/embree/embree_scene.hpp"

using namespace splatsim;
using splatsim::test::box_mesh;
using splatsim::test::icosphere;

namespace {


using HostGrid = Kokkos::View<float***, Kokkos::LayoutRight, Kokkos::HostSpace>;

struct HostSdf {
  HostGrid d;
  Kokkos::View<float****, Kokkos::LayoutRight, Kokkos::HostSpace> g;
  double o[3], dx;
  int n[3];
  Vec3d node(int i, int j, int k) const { return {o[0] + i * dx, o[1] + j * dx, o[2] + k * dx}; }
  // Trilinear inside the grid (the tests only ask inside).
  double sample(const Vec3d& x) const {
    int id[3];
    double f[3];
    for (int a = 0; a < 3; ++a) {
      const double u = std::clamp((x[a] - o[a]) / dx, 0.0, double(n[a] - 1) - 1e-9);
      id[a] = std::min(int(u), n[a] - 2);
      f[a] = u - id[a];
    }
    double s = 0;
    for (int c = 0; c < 8; ++c) {
      const int di = c & 1, dj = (c >> 1) & 1, dk = (c >> 2) & 1;
      const double w = (di ? f[0] : 1 - f[0]) * (dj ? f[1] : 1 - f[1]) * (dk ? f[2] : 1 - f[2]);
      s += w * d(id[0] + di, id[1] + dj, id[2] + dk);
    }
    return s;
  }
};

HostSdf to_host(const SdfBake& b) {
  HostSdf h;
  h.d = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), b.grid.dist);
  if (b.grid.grad.extent(0)) h.g = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), b.grid.grad);
  for (int a = 0; a < 3; ++a) {
    h.o[a] = b.grid.origin[a];
    h.n[a] = b.grid.n[a];
  }
  h.dx = b.grid.dx;
  return h;
}

double box_sdf(const Vec3d& p, const Vec3d& h) {
  double q[3], out = 0, in = -1e300;
  for (int a = 0; a < 3; ++a) {
    q[a] = std::abs(p[a]) - h[a];
    out += std::max(q[a], 0.0) * std::max(q[a], 0.0);
    in = std::max(in, q[a]);
  }
  return std::sqrt(out) + std::min(in, 0.0);
}

// Interior nodes of the band where the analytic field is smooth get a central-difference
// gradient of the baked nodal field; returns the worst | |grad| - 1 | and counts them.
template <class Smooth>
double fd_gradient_error(const HostSdf& h, double band, Smooth smooth, int& count, double& baked_grad_err) {
  double worst = 0;
  count = 0;
  baked_grad_err = 0;
  for (int i = 1; i + 1 < h.n[0]; ++i)
    for (int j = 1; j + 1 < h.n[1]; ++j)
      for (int k = 1; k + 1 < h.n[2]; ++k) {
        if (std::abs(h.d(i, j, k)) > band || !smooth(h.node(i, j, k))) continue;
        const double gx = (h.d(i + 1, j, k) - h.d(i - 1, j, k)) / (2 * h.dx);
        const double gy = (h.d(i, j + 1, k) - h.d(i, j - 1, k)) / (2 * h.dx);
        const double gz = (h.d(i, j, k + 1) - h.d(i, j, k - 1)) / (2 * h.dx);
        worst = std::max(worst, std::abs(std::sqrt(gx * gx + gy * gy + gz * gz) - 1));
        if (h.g.extent(0)) {
          const double bx = h.g(i, j, k, 0), by = h.g(i, j, k, 1), bz = h.g(i, j, k, 2);
          baked_grad_err = std::max(baked_grad_err, std::abs(std::sqrt(bx * bx + by * by + bz * bz) - 1));
        }
        ++count;
      }
  return worst;
}

}  // namespace

TEST(SdfBake, SphereWithinHalfACellAndUnitGradient) {
  const double r = 0.5;
  const Vec3d c{0.3, -0.2, 0.1};
  const TriMesh s = icosphere(5, r, c);  // 20480 faces; sag 1.5e-4 r
  SdfBakeOptions o;  // defaults: 64 cells across the longest extent, band 3 cells
  const SdfBake b = bake_sdf(s, o);
  const HostSdf h = to_host(b);
  EXPECT_NEAR(b.grid.dx, 2 * r / 64, 1e-3 * r / 64);
  EXPECT_NEAR(b.grid.band, 3 * b.grid.dx, 1e-12);
  EXPECT_EQ(b.grid.n[0], 71);
  double worst = 0;
  std::size_t nodes = 0;
  for (int i = 0; i < h.n[0]; ++i)
    for (int j = 0; j < h.n[1]; ++j)
      for (int k = 0; k < h.n[2]; ++k) {
        const Vec3d x = h.node(i, j, k);
        const double rho = std::sqrt((x[0] - c[0]) * (x[0] - c[0]) + (x[1] - c[1]) * (x[1] - c[1]) + (x[2] - c[2]) * (x[2] - c[2]));
        const double exact = rho - r;
        if (std::abs(exact) > b.grid.band) continue;
        worst = std::max(worst, std::abs(h.d(i, j, k) - exact));
        ++nodes;
      }
  // Trilinear samples at random points of the band.
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-r - b.grid.band, r + b.grid.band);
  double worst_tri = 0;
  for (int q = 0; q < 20000; ++q) {
    const Vec3d x{c[0] + u(rng), c[1] + u(rng), c[2] + u(rng)};
    const double rho = std::sqrt((x[0] - c[0]) * (x[0] - c[0]) + (x[1] - c[1]) * (x[1] - c[1]) + (x[2] - c[2]) * (x[2] - c[2]));
    if (std::abs(rho - r) > b.grid.band) continue;
    worst_tri = std::max(worst_tri, std::abs(h.sample(x) - (rho - r)));
  }
  int fd_nodes = 0;
  double baked_err = 0;
  const double fd = fd_gradient_error(
      h, b.grid.band,
      [&](const Vec3d& x) {
        const double rho = std::sqrt((x[0] - c[0]) * (x[0] - c[0]) + (x[1] - c[1]) * (x[1] - c[1]) + (x[2] - c[2]) * (x[2] - c[2]));
        return rho > 0.6 * r;
      },
      fd_nodes, baked_err);
  std::printf("sphere: dx %.5f, %zu band nodes: max |d - exact| = %.3e (%.3f cells); trilinear %.3e (%.3f cells)\n",
              b.grid.dx, nodes, worst, worst / b.grid.dx, worst_tri, worst_tri / b.grid.dx);
  std::printf("sphere: central-difference gradient of the baked nodes (%d nodes): max ||g| - 1| = %.3e; "
              "baked grad View: %.3e\n", fd_nodes, fd, baked_err);
  std::printf("sphere: bake %.3f s bvh, %.3f s distance, %.3f s sign (%zu nodes)\n", b.stats.seconds_bvh,
              b.stats.seconds_distance, b.stats.seconds_sign, b.stats.nodes);
  EXPECT_LT(worst, 0.5 * b.grid.dx);
  EXPECT_LT(worst_tri, 0.5 * b.grid.dx);
  // Central differences of the baked nodes are limited by the grid, not the bake: the distance
  // to a sphere curves at 1/rho and to its polyhedron much more near edges and vertices, so
  // a step of one cell (dx = r/32) gives O((dx/rho)^2) ~ 4e-3. At the step the bake is exact
  // for, central differences (step 1e-4 dx) of the exact Embree distance, signed by the
  // winding number, have unit length within 1e-3 at band points.
  EXPECT_GT(fd_nodes, 10000);
  EXPECT_LT(fd, 1e-2);
  EXPECT_LT(baked_err, 1e-5);
  embree::EmbreeScene scene(s);
  WindingNumber wn(s);
  auto sd = [&](const Vec3d& x) { return scene.closest_point(x).distance * (wn(x) > 0.5 ? -1 : 1); };
  double worst_exact_fd = 0;
  int exact_pts = 0;
  const double hs = 1e-4 * b.grid.dx;
  for (int q = 0; q < 20000 && exact_pts < 2000; ++q) {
    const Vec3d x{c[0] + u(rng), c[1] + u(rng), c[2] + u(rng)};
    const double d0 = sd(x);
    if (std::abs(d0) > b.grid.band || std::abs(d0) < 0.25 * b.grid.dx) continue;
    double gr[3];
    for (int a = 0; a < 3; ++a) {
      Vec3d xp = x, xm = x;
      xp[a] += hs;
      xm[a] -= hs;
      gr[a] = (sd(xp) - sd(xm)) / (2 * hs);
    }
    worst_exact_fd = std::max(worst_exact_fd, std::abs(std::sqrt(gr[0] * gr[0] + gr[1] * gr[1] + gr[2] * gr[2]) - 1));
    ++exact_pts;
  }
  std::printf("sphere: central differences (step %.1e) of the exact distance at %d band points: max ||g| - 1| = %.3e\n",
              hs, exact_pts, worst_exact_fd);
  EXPECT_EQ(exact_pts, 2000);
  EXPECT_LT(worst_exact_fd, 1e-3);
}

TEST(SdfBake, BoxWithinHalfACellAndUnitGradient) {
  const Vec3d hb{0.3, 0.2, 0.15}, c{-1, 2, 0.5};
  const TriMesh m = box_mesh(hb, c);
  const SdfBake b = bake_sdf(m);
  const HostSdf h = to_host(b);
  double worst = 0;
  std::size_t nodes = 0;
  for (int i = 0; i < h.n[0]; ++i)
    for (int j = 0; j < h.n[1]; ++j)
      for (int k = 0; k < h.n[2]; ++k) {
        const Vec3d x = h.node(i, j, k);
        const double exact = box_sdf({x[0] - c[0], x[1] - c[1], x[2] - c[2]}, hb);
        if (std::abs(exact) > b.grid.band) continue;
        worst = std::max(worst, std::abs(h.d(i, j, k) - exact));
        ++nodes;
      }
  // Smooth: the closest feature is one face's interior, 2 cells clear of any other feature.
  const double dx = b.grid.dx;
  auto smooth = [&](const Vec3d& x) {
    double q[3];
    int out = 0;
    for (int a = 0; a < 3; ++a) {
      q[a] = std::abs(x[a] - c[a]) - hb[a];
      out += q[a] > -2 * dx;
    }
    if (*std::max_element(q, q + 3) > 0) return out == 1;  // outside: over exactly one face
    double s[3] = {q[0], q[1], q[2]};
    std::sort(s, s + 3);  // inside: nearest face clearly nearer than the second
    return s[2] - s[1] > 2.5 * dx;
  };
  int fd_nodes = 0;
  double baked_err = 0;
  const double fd = fd_gradient_error(h, b.grid.band, smooth, fd_nodes, baked_err);
  std::printf("box: dx %.5f, %zu band nodes: max |d - exact| = %.3e (%.3f cells); FD gradient (%d nodes) "
              "max ||g| - 1| = %.3e; baked grad %.3e\n", dx, nodes, worst, worst / dx, fd_nodes, fd, baked_err);
  EXPECT_LT(worst, 0.5 * dx);
  EXPECT_GT(fd_nodes, 1000);
  EXPECT_LT(fd, 1e-3);
  EXPECT_LT(baked_err, 1e-5);
  EXPECT_GT(b.stats.inside_nodes, 0u);
}

// Sign at 1,000 random points against the exact (brute-force) generalized winding number;
// points within one cell of the surface are left out (the sign of a trilinear sample there is
// the discretisation's, not the method's), and so are points where the exact winding number
// is ambiguous (|w - 0.5| < 0.1: only in a hole's mouth of an open mesh).
struct SignCheck {
  int checked = 0, skipped_near = 0, skipped_ambiguous = 0, wrong = 0;
  double fast_vs_exact = 0;
};

template <class Ref>
SignCheck check_sign(const TriMesh& m, const SdfBake& b, Ref inside_ref, unsigned seed) {
  const HostSdf h = to_host(b);
  embree::EmbreeScene scene(m);
  WindingNumber wn(m);
  std::mt19937 rng(seed);
  SignCheck s;
  double lo[3], hi[3];
  for (int a = 0; a < 3; ++a) {
    lo[a] = h.o[a];
    hi[a] = h.o[a] + (h.n[a] - 1) * h.dx;
  }
  for (int q = 0; q < 1000; ++q) {
    Vec3d x;
    for (int a = 0; a < 3; ++a) x[a] = std::uniform_real_distribution<double>(lo[a], hi[a])(rng);
    const double w = wn.exact(x);
    if (scene.closest_point(x).distance < h.dx) {
      ++s.skipped_near;
      continue;
    }
    if (std::abs(w - 0.5) < 0.1) {
      ++s.skipped_ambiguous;
      continue;
    }
    ++s.checked;
    s.fast_vs_exact = std::max(s.fast_vs_exact, std::abs(wn(x) - w));  // at the checked points
    const bool ref = inside_ref(x, w);
    if ((h.sample(x) < 0) != ref) ++s.wrong;
  }
  return s;
}

TEST(SdfBake, SignRightOnTheBunny) {
  const LoadedMesh lm = load_mesh(SPLATSIM_SHARED_DIR "/data/meshes/mujoco_stanford_bunny.obj");
  EXPECT_FALSE(lm.report.watertight);  // the scan has holes in its base
  EXPECT_EQ(lm.report.boundary_edges, 42u);
  const SdfBake b = bake_sdf(lm.mesh);
  const SignCheck s = check_sign(lm.mesh, b, [](const Vec3d&, double w) { return w > 0.5; }, 11);
  // Parity of 7 rays as a second reference on the same points.
  embree::EmbreeScene scene(lm.mesh);
  std::printf("bunny (%zu faces, %zu boundary edges): %d checked, %d within a cell, %d ambiguous, %d wrong; "
              "fast vs exact winding number max %.2e; inside nodes %zu of %zu\n",
              lm.mesh.faces.size(), lm.report.boundary_edges, s.checked, s.skipped_near, s.skipped_ambiguous, s.wrong,
              s.fast_vs_exact, b.stats.inside_nodes, b.stats.nodes);
  EXPECT_GT(s.checked, 800);
  EXPECT_EQ(s.wrong, 0);
  EXPECT_LT(s.fast_vs_exact, 0.1);  // beta 2, dipole order: far from the 0.5 threshold
  // The ray-vote method agrees on those points too.
  SdfBakeOptions rv;
  rv.sign = SdfSignMethod::RayVote;
  const SdfBake b2 = bake_sdf(lm.mesh, rv);
  const SignCheck s2 = check_sign(lm.mesh, b2, [](const Vec3d&, double w) { return w > 0.5; }, 11);
  std::printf("bunny, 7-ray vote: %d checked, %d wrong\n", s2.checked, s2.wrong);
  EXPECT_LE(s2.wrong, 5);
}

TEST(SdfBake, SignRightOnAPuncturedSphere) {
  const double r = 0.4;
  TriMesh m = icosphere(4, r);
  // Punch a hole: remove every face around vertex 0 (its one-ring: 5 triangles) and a few next to it.
  std::vector<std::array<std::uint32_t, 3>> kept;
  std::size_t removed = 0;
  const auto v0 = m.vertices[0];
  for (const auto& f : m.faces) {
    bool near = false;
    for (auto k : f) {
      const auto& p = m.vertices[k];
      near |= (p[0] - v0[0]) * (p[0] - v0[0]) + (p[1] - v0[1]) * (p[1] - v0[1]) + (p[2] - v0[2]) * (p[2] - v0[2]) < 0.0025 * r * r;
    }
    if (near) ++removed;
    else kept.push_back(f);
  }
  m.faces = kept;
  const MeshReport rep = repair_mesh(m, "punctured");
  EXPECT_FALSE(rep.watertight);
  EXPECT_GE(removed, 5u);
  const SdfBake b = bake_sdf(m);
  const SignCheck s = check_sign(m, b,
                                 [&](const Vec3d& x, double) { return x[0] * x[0] + x[1] * x[1] + x[2] * x[2] < r * r; }, 5);
  std::printf("punctured sphere (%zu faces removed, %zu boundary edges): %d checked, %d within a cell, %d ambiguous, "
              "%d wrong vs the analytic ball; fast vs exact winding number max %.2e\n",
              removed, rep.boundary_edges, s.checked, s.skipped_near, s.skipped_ambiguous, s.wrong, s.fast_vs_exact);
  EXPECT_GT(s.checked, 800);
  EXPECT_EQ(s.wrong, 0);
  // A node right under the hole is still inside.
  const HostSdf h = to_host(b);
  EXPECT_LT(h.sample({0.8 * v0[0], 0.8 * v0[1], 0.8 * v0[2]}), 0);
}

TEST(SdfBake, OptionsAndBadInput) {
  const TriMesh m = box_mesh({0.5, 0.5, 0.5});
  SdfBakeOptions o;
  o.dx = 0.1;
  o.band = 0.2;
  o.gradient = false;
  const SdfBake b = bake_sdf(m, o);
  EXPECT_EQ(b.grid.n[0], 15);  // (1 + 0.4) / 0.1 + 1
  EXPECT_NEAR(b.grid.origin[0], -0.7, 1e-12);
  EXPECT_EQ(b.grid.grad.extent(0), 0u);
  const HostSdf h = to_host(b);
  EXPECT_NEAR(h.d(7, 7, 7), -0.5, 1e-6);  // the centre
  SdfBakeOptions bad;
  bad.resolution = 1;
  EXPECT_THROW(bake_sdf(m, bad), InputError);
}
