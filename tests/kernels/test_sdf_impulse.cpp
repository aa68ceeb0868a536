// The rigid <-> MPM SDF-impulse kernel (kernels/coupling/sdf_impulse.hpp) on the device against
// a plain host loop over the same nodes: identical node velocities and identical fixed-point
// impulses (integers, so any thread order must give exactly the serial sums), the momentum the
// nodes gain equal to minus what the body gets, and SPEC section 6's response at single nodes.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "geometry/sdf_factory.hpp"
#include "kernels/coupling/sdf_impulse.hpp"
#include "support/test_space.hpp"

using namespace splatsim;
using splatsim::test::TestDevice;
using splatsim::test::TestExecSpace;

namespace {
using Grid = mpm::GridNodes<double, TestDevice>;
using Link = coupling::BodyLinkState<double>;
constexpr double kQ = 1.0 / 1099511627776.0;  // 2^-40 N s, as the rigid solver's body face

mpm::GridGeom<double> grid_geometry(int n, double dx) {
  mpm::GridGeom<double> g;
  for (int a = 0; a < 3; ++a) {
    g.origin[a] = 0;
    g.n[a] = n;
    g.lo[a] = 0;
    g.hi[a] = (n - 1) * dx;
  }
  g.dx = dx;
  g.inv_dx = 1 / dx;
  g.wall = mpm::kWallSlip;
  g.friction = 0;
  return g;
}

coupling::SdfImpulseParams<double> params(double dx) {
  coupling::SdfImpulseParams<double> p;
  p.softness = 0.25 * dx;
  p.band = 6.907755278982137 * p.softness;
  p.restitution = 0.3;
  p.friction = 0.4;
  p.linear_quantum = kQ;
  p.angular_quantum = kQ;
  return p;
}
}  // namespace

TEST(SdfImpulse, DeviceMatchesSerialLoopExactlyAndConservesMomentum) {
  const int n = 24;
  const double dx = 0.02;
  const mpm::GridGeom<double> g = grid_geometry(n, dx);
  Grid grid("grid", size_t(g.nodes()));
  auto h = Kokkos::create_mirror_view(grid);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int i = 0; i < g.nodes(); ++i) {
    h(i, 0) = (i % 5 == 0) ? 0.0 : 1e-3 * (1.5 + u(rng));  // some empty nodes
    for (int a = 1; a < 4; ++a) h(i, a) = u(rng);
  }
  const auto before = Kokkos::create_mirror(grid);
  Kokkos::deep_copy(before, h);
  Kokkos::deep_copy(grid, h);
  // A sphere of radius 0.1 at the grid's centre, moving and spinning.
  Link body{};
  const double c[3] = {0.23, 0.23, 0.23};
  for (int a = 0; a < 3; ++a) {
    body.p[a] = body.com[a] = c[a];
    for (int b = 0; b < 3; ++b) body.R[a][b] = a == b;
  }
  body.v[0] = 0.3, body.v[1] = -0.2, body.v[2] = 0.1;
  body.w[0] = 1.0, body.w[1] = 2.0, body.w[2] = -3.0;
  body.mass = 5;
  body.dynamic = 1;
  Kokkos::View<Link*, TestDevice> links("links", 1);
  auto hl = Kokkos::create_mirror_view(links);
  hl(0) = body;
  Kokkos::deep_copy(links, hl);
  const auto sdf = geometry::make_sdf_sampler<double, TestDevice>(
      geometry::sdf_translate(geometry::sdf_sphere<double>(0.1), c[0], c[1], c[2]));
  Kokkos::View<long long* [6], TestDevice> impulse("impulse", 1);
  const coupling::SdfImpulseParams<double> p = params(dx);
  const coupling::NodeBox box{{0, 0, 0}, {n - 1, n - 1, n - 1}};
  const long touched = coupling::sdf_impulse_nodes(TestExecSpace(), grid, g, box, sdf,
                                                   Kokkos::View<const Link*, TestDevice>(links), 0, 0.4, p, impulse);
  Kokkos::fence();

  // The same on the host, node after node.
  const auto hsdf = geometry::make_sdf_sampler<double, Kokkos::HostSpace::device_type>(
      geometry::sdf_translate(geometry::sdf_sphere<double>(0.1), c[0], c[1], c[2]));
  long long ref[6] = {0, 0, 0, 0, 0, 0};
  long ref_touched = 0;
  auto expect = Kokkos::create_mirror(grid);
  Kokkos::deep_copy(expect, before);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k) {
        const int node = g.flat(i, j, k);
        const double m = before(node, 0);
        if (!(m > 0)) continue;
        const double x[3] = {i * dx, j * dx, k * dx};
        if (!(hsdf.distance(x) <= p.band)) continue;
        double nrm[3];
        const double d = hsdf.distance_normal(x, nrm);
        double vb[3], vnew[3];
        body.point_velocity(x, vb);
        const double v[3] = {before(node, 1), before(node, 2), before(node, 3)};
        if (!coupling::sdf_impulse_velocity(v, vb, d, nrm, p, 0.4, vnew)) continue;
        long long q[3];
        for (int a = 0; a < 3; ++a) q[a] = static_cast<long long>(std::floor(m * (vnew[a] - v[a]) / kQ + 0.5));
        for (int a = 0; a < 3; ++a) expect(node, a + 1) = v[a] + double(q[a]) * kQ / m;
        const double r[3] = {x[0] - c[0], x[1] - c[1], x[2] - c[2]};
        const double J[3] = {-double(q[0]) * kQ, -double(q[1]) * kQ, -double(q[2]) * kQ};
        const double L[3] = {r[1] * J[2] - r[2] * J[1], r[2] * J[0] - r[0] * J[2], r[0] * J[1] - r[1] * J[0]};
        for (int a = 0; a < 3; ++a) {
          ref[a] -= q[a];
          ref[3 + a] += static_cast<long long>(std::floor(L[a] / kQ + 0.5));
        }
        ++ref_touched;
      }
  ASSERT_GT(ref_touched, 500);
  EXPECT_EQ(touched, ref_touched);
  const auto got = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), grid);
  const auto gi = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), impulse);
  for (int a = 0; a < 6; ++a) EXPECT_EQ(gi(0, a), ref[a]) << "component " << a;
  double dP[3] = {0, 0, 0}, scale = 0;
  for (int i = 0; i < g.nodes(); ++i)
    for (int a = 0; a < 3; ++a) {
      ASSERT_EQ(got(i, a + 1), expect(i, a + 1)) << "node " << i;
      dP[a] += got(i, 0) * (got(i, a + 1) - before(i, a + 1));
      scale += std::abs(got(i, 0) * before(i, a + 1));
    }
  // Momentum: the nodes gain exactly what the body loses (to the round-off of v += q Q / m).
  for (int a = 0; a < 3; ++a) EXPECT_NEAR(dP[a], -double(gi(0, a)) * kQ, 1e-14 * scale) << a;
  EXPECT_GT(std::abs(double(gi(0, 0)) * kQ), 1e-4);  // a real exchange happened
}

TEST(SdfImpulse, NodeResponseFollowsSpec) {
  coupling::SdfImpulseParams<double> p = params(0.02);
  const double n[3] = {0, 0, 1}, vb[3] = {0, 0, 0};
  double out[3];
  // Deep inside (w = 1), approaching at -2 m/s with 1 m/s slip: normal -> +e 2 = 0.6, slip
  // reduced by mu |v_n| = 0.8 to 0.2.
  const double v[3] = {1, 0, -2};
  ASSERT_TRUE(coupling::sdf_impulse_velocity(v, vb, -0.01, n, p, 0.4, out));
  EXPECT_NEAR(out[0], 0.2, 1e-15);
  EXPECT_NEAR(out[1], 0.0, 1e-15);
  EXPECT_NEAR(out[2], 0.6, 1e-15);
  // Separating nodes are left alone; at d = eps the response is blended with w = e^-1.
  const double away[3] = {1, 0, 0.5};
  EXPECT_FALSE(coupling::sdf_impulse_velocity(away, vb, -0.01, n, p, 0.4, out));
  ASSERT_TRUE(coupling::sdf_impulse_velocity(v, vb, p.softness, n, p, 0.4, out));
  const double w = std::exp(-1.0);
  EXPECT_NEAR(out[2], w * 0.6 + (1 - w) * -2.0, 1e-14);
  EXPECT_NEAR(out[0], w * 0.2 + (1 - w) * 1.0, 1e-14);
  // Sticky: the node takes the body's velocity inside, even when separating.
  p.sticky = 1;
  const double vb2[3] = {0.5, 0, 0};
  ASSERT_TRUE(coupling::sdf_impulse_velocity(away, vb2, -0.01, n, p, 0.4, out));
  for (int a = 0; a < 3; ++a) EXPECT_NEAR(out[a], vb2[a], 1e-15);
}
