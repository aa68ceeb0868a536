// apply_sdf_collider on the device: nodes inside a plane / sphere collider get apply_wall's
// response with the collider normal (slip, sticky, friction); nodes outside, nodes without mass
// and separating nodes are untouched.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "geometry/sdf_factory.hpp"
#include "kernels/mpm/sdf_collider.hpp"
#include "support/test_space.hpp"

using namespace splatsim;
using namespace splatsim::geometry;
using splatsim::test::TestDevice;
using splatsim::test::TestExecSpace;

namespace {
using G = mpm::GridNodes<double, TestDevice>;
using Sampler = SdfSampler<double, TestDevice>;

mpm::GridGeom<double> node_geometry(int nodes, double dx) {
  mpm::GridGeom<double> g;
  for (int a = 0; a < 3; ++a) {
    g.origin[a] = -0.5;
    g.n[a] = nodes;
    g.lo[a] = -0.5;
    g.hi[a] = -0.5 + (nodes - 1) * dx;
  }
  g.dx = dx;
  g.inv_dx = 1 / dx;
  g.wall = mpm::kWallSlip;
  g.friction = 0;
  return g;
}

struct Node {
  double m, v[3];
};

// Random masses (a tenth of the nodes empty) and velocities; every other node moves toward the
// origin (into a collider centred there) so both inward and separating cases occur.
std::vector<Node> random_nodes(const mpm::GridGeom<double>& g, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<Node> nodes(g.nodes());
  for (int i = 0; i < g.nodes(); ++i) {
    Node& n = nodes[i];
    n.m = u(rng) < -0.8 ? 0.0 : 1 + u(rng) * 0.5;
    for (double& c : n.v) c = u(rng);
  }
  return nodes;
}

std::vector<Node> run(const std::vector<Node>& in, const mpm::GridGeom<double>& g, const Sampler& s, int wall,
                      double mu, double skin) {
  G grid("grid", g.nodes());
  auto h = Kokkos::create_mirror_view(grid);
  for (int i = 0; i < g.nodes(); ++i) {
    h(i, 0) = in[i].m;
    for (int a = 0; a < 3; ++a) h(i, a + 1) = in[i].v[a];
  }
  Kokkos::deep_copy(grid, h);
  mpm::apply_sdf_collider(TestExecSpace(), grid, g, s, wall, mu, skin);
  Kokkos::fence();
  Kokkos::deep_copy(h, grid);
  std::vector<Node> out(g.nodes());
  for (int i = 0; i < g.nodes(); ++i) {
    out[i].m = h(i, 0);
    for (int a = 0; a < 3; ++a) out[i].v[a] = h(i, a + 1);
  }
  return out;
}

struct Collider {
  const char* name;
  SdfShape<double> shape;
  // Host closed-form distance and outward normal in the world frame.
  double (*dist)(const double x[3], double n[3]);
};

// Plane through (0, 0, -0.1) with outward normal (0.2, -0.3, 1)/|.| ; solid below.
double plane_ref(const double x[3], double n[3]) {
  const double l = std::sqrt(0.04 + 0.09 + 1.0);
  n[0] = 0.2 / l; n[1] = -0.3 / l; n[2] = 1 / l;
  return n[0] * x[0] + n[1] * x[1] + n[2] * (x[2] + 0.1);
}
// Sphere of radius 0.3 at (0.05, -0.02, 0.01).
double sphere_ref(const double x[3], double n[3]) {
  const double r[3] = {x[0] - 0.05, x[1] + 0.02, x[2] - 0.01};
  const double l = std::sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]);
  for (int a = 0; a < 3; ++a) n[a] = r[a] / l;
  return l - 0.3;
}
}  // namespace

TEST(SdfCollider, MatchesApplyWallInsideAndLeavesOutsideAlone) {
  const mpm::GridGeom<double> g = node_geometry(24, 1.0 / 23);
  const Collider colliders[] = {
      {"plane", sdf_plane(0.2, -0.3, 1.0, 0.0, 0.0, -0.1), plane_ref},
      {"sphere", sdf_translate(sdf_sphere(0.3), 0.05, -0.02, 0.01), sphere_ref},
  };
  const int walls[] = {mpm::kWallSlip, mpm::kWallSticky, mpm::kWallFriction};
  const char* wall_names[] = {"slip", "sticky", "friction"};
  const double mu = 0.4;
  for (const Collider& c : colliders) {
    const Sampler s = make_sdf_sampler<double, TestDevice>(c.shape);
    for (double skin : {0.0, 0.5 * g.dx}) {
      for (int w = 0; w < 3; ++w) {
        const std::vector<Node> in = random_nodes(g, 3 + w);
        const std::vector<Node> out = run(in, g, s, walls[w], mu, skin);
        int inside = 0, inward = 0, changed_outside = 0;
        double max_err = 0, max_vn_after = 0, min_vt_ratio = 1e300, max_vt_ratio = 0;
        for (int node = 0; node < g.nodes(); ++node) {
          const int idx[3] = {node / (g.n[1] * g.n[2]), (node / g.n[2]) % g.n[1], node % g.n[2]};
          double x[3], n[3];
          for (int a = 0; a < 3; ++a) x[a] = g.origin[a] + idx[a] * g.dx;
          const double d = c.dist(x, n);
          const Node& a = in[node];
          const Node& b = out[node];
          ASSERT_EQ(a.m, b.m);
          if (!(a.m > 0) || d > skin) {
            for (int k = 0; k < 3; ++k)
              if (a.v[k] != b.v[k]) ++changed_outside;
            continue;
          }
          ++inside;
          // apply_wall's formula written out by hand.
          double v[3] = {a.v[0], a.v[1], a.v[2]};
          const double vn = v[0] * n[0] + v[1] * n[1] + v[2] * n[2];
          if (vn < 0) ++inward;
          if (walls[w] == mpm::kWallSticky) {
            v[0] = v[1] = v[2] = 0;
          } else if (vn < 0) {
            for (int k = 0; k < 3; ++k) v[k] -= vn * n[k];
            const double vt0 = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
            if (walls[w] == mpm::kWallFriction) {
              const double sc = vt0 > 0 ? std::max(0.0, 1 - mu * (-vn) / vt0) : 0.0;
              for (double& vk : v) vk *= sc;
            }
            const double vt1 = std::sqrt(b.v[0] * b.v[0] + b.v[1] * b.v[1] + b.v[2] * b.v[2]);
            if (vt0 > 0) {
              min_vt_ratio = std::min(min_vt_ratio, vt1 / vt0);
              max_vt_ratio = std::max(max_vt_ratio, vt1 / vt0);
            }
            max_vn_after = std::max(max_vn_after, std::fabs(b.v[0] * n[0] + b.v[1] * n[1] + b.v[2] * n[2]));
          }
          for (int k = 0; k < 3; ++k) max_err = std::max(max_err, std::fabs(b.v[k] - v[k]));
        }
        std::printf("%-6s %-8s skin %.3f: %5d nodes in (%4d inward), max |v - apply_wall| %.2e, max |v.n| after "
                    "%.2e, |vt| after/before in [%.3f, %.3f], changed outside %d\n",
                    c.name, wall_names[w], skin, inside, inward, max_err, max_vn_after,
                    inward ? min_vt_ratio : 0.0, inward ? max_vt_ratio : 0.0, changed_outside);
        EXPECT_GT(inside, 500);
        EXPECT_LT(max_err, 1e-14);
        EXPECT_EQ(changed_outside, 0);
        if (walls[w] == mpm::kWallSlip) {
          EXPECT_GT(inward, 200);
          EXPECT_LT(max_vn_after, 1e-14);
          EXPECT_NEAR(min_vt_ratio, 1.0, 1e-14);  // slip keeps the tangential part
          EXPECT_NEAR(max_vt_ratio, 1.0, 1e-14);
        }
        if (walls[w] == mpm::kWallFriction) {
          EXPECT_GT(inward, 200);
          EXPECT_LT(max_vn_after, 1e-14);
          EXPECT_LT(min_vt_ratio, 1e-14);  // some nodes stick (mu |vn| >= |vt|)
          EXPECT_LT(max_vt_ratio, 1.0);    // every inward node loses tangential speed
        }
      }
    }
  }
}

TEST(SdfCollider, GridColliderStopsInwardMotion) {
  // A baked bowl-like collider: a grid holding the sphere SDF, nodes falling onto it lose the
  // inward normal velocity and keep the tangential one (slip).
  const int nn = 48;
  SdfGrid<TestDevice> sg;
  sg.dist = decltype(sg.dist)("dist", nn, nn, nn);
  for (int a = 0; a < 3; ++a) {
    sg.n[a] = nn;
    sg.origin[a] = -0.6;
  }
  sg.dx = 1.2 / (nn - 1);
  {
    auto h = Kokkos::create_mirror_view(sg.dist);
    for (int i = 0; i < nn; ++i)
      for (int j = 0; j < nn; ++j)
        for (int k = 0; k < nn; ++k) {
          const double p[3] = {-0.6 + i * sg.dx, -0.6 + j * sg.dx, -0.6 + k * sg.dx};
          h(i, j, k) = static_cast<float>(std::sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]) - 0.3);
        }
    Kokkos::deep_copy(sg.dist, h);
  }
  const Sampler s = make_sdf_sampler<double, TestDevice>(sg);
  const mpm::GridGeom<double> g = node_geometry(24, 1.0 / 23);
  std::vector<Node> in(g.nodes());
  for (auto& n : in) {
    n.m = 1;
    n.v[0] = 0.3; n.v[1] = 0; n.v[2] = -1;  // falling and sliding
  }
  const std::vector<Node> out = run(in, g, s, mpm::kWallSlip, 0.0, 0.0);
  int inside = 0;
  double max_vn = 0, max_err_analytic = 0;
  for (int node = 0; node < g.nodes(); ++node) {
    const int idx[3] = {node / (g.n[1] * g.n[2]), (node / g.n[2]) % g.n[1], node % g.n[2]};
    double x[3];
    for (int a = 0; a < 3; ++a) x[a] = g.origin[a] + idx[a] * g.dx;
    const double r = std::sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2]);
    if (r > 0.3 - 2 * g.dx || r < 0.15) continue;  // well inside, away from the centre
    ++inside;
    const double n[3] = {x[0] / r, x[1] / r, x[2] / r};
    const double vn = out[node].v[0] * n[0] + out[node].v[1] * n[1] + out[node].v[2] * n[2];
    const double vn_in = in[node].v[0] * n[0] + in[node].v[1] * n[1] + in[node].v[2] * n[2];
    if (vn_in < -0.05) max_vn = std::max(max_vn, -vn);
    // Compared with the analytic sphere's slip response.
    double v[3] = {in[node].v[0], in[node].v[1], in[node].v[2]};
    mpm::apply_wall(v, n, mpm::kWallSlip, 0.0);
    for (int k = 0; k < 3; ++k) max_err_analytic = std::max(max_err_analytic, std::fabs(v[k] - out[node].v[k]));
  }
  std::printf("grid collider: %d nodes checked, max inward v.n left %.2e, max |v - analytic slip| %.2e\n", inside,
              max_vn, max_err_analytic);
  EXPECT_GT(inside, 200);
  // Removed along the grid normal, within (dx/r)^2-scale of the analytic one.
  EXPECT_LT(max_vn, 5e-3);
  EXPECT_LT(max_err_analytic, 5e-3);
}
