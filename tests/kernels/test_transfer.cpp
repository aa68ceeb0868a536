// P2G / G2P transfers: mass and linear momentum conserved to round-off (stress included);
// APIC keeps angular momentum and reproduces an affine (rigidly rotating) velocity field.
#include <gtest/gtest.h>

#include <random>

#include "kernels/mpm/materials/fixed_corotated.hpp"
#include "kernels/mpm/g2p.hpp"
#include "kernels/mpm/grid_update.hpp"
#include "kernels/mpm/p2g.hpp"
#include "support/test_space.hpp"

using namespace splatsim;
using splatsim::test::TestDevice;
using splatsim::test::TestExecSpace;

namespace {
using P = mpm::Particles<double, TestDevice>;
using G = mpm::GridNodes<double, TestDevice>;
using Scatter = ksv::ScatterView<double* [4], Kokkos::LayoutRight, TestDevice, ksv::ScatterSum>;

mpm::GridGeom<double> geometry(int cells, double dx) {
  mpm::GridGeom<double> g;
  for (int a = 0; a < 3; ++a) {
    g.origin[a] = -2 * dx;
    g.n[a] = cells + 5;
    g.lo[a] = 0;
    g.hi[a] = cells * dx;
  }
  g.dx = dx;
  g.inv_dx = 1 / dx;
  g.wall = mpm::kWallSlip;
  g.friction = 0;
  return g;
}

const mpm::FixedCorotated::Params<double> kElastic{1e3, 2e3};  // mu, lambda: Pa

P make_particles(int n) {
  P p;
  p.x = decltype(p.x)("x", n);
  p.v = decltype(p.v)("v", n);
  p.F = decltype(p.F)("F", n);
  p.C = decltype(p.C)("C", n);
  p.mass = decltype(p.mass)("m", n);
  p.vol0 = decltype(p.vol0)("V0", n);
  p.object = decltype(p.object)("obj", n);
  return p;
}

// Particles in a ball of radius 0.25 around (0.5, 0.5, 0.5) with velocity omega x (x - c).
void fill(P& p, bool rigid_rotation, std::uint32_t seed) {
  const int n = p.size();
  auto hx = Kokkos::create_mirror_view(p.x);
  auto hv = Kokkos::create_mirror_view(p.v);
  auto hF = Kokkos::create_mirror_view(p.F);
  auto hC = Kokkos::create_mirror_view(p.C);
  auto hm = Kokkos::create_mirror_view(p.mass);
  auto hV = Kokkos::create_mirror_view(p.vol0);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> uni(-1, 1);
  const double w[3] = {0.3, -1.1, 0.7};
  for (int i = 0; i < n; ++i) {
    double r[3];
    do {
      for (double& c : r) c = 0.25 * uni(rng);
    } while (r[0] * r[0] + r[1] * r[1] + r[2] * r[2] > 0.0625);
    for (int a = 0; a < 3; ++a) hx(i, a) = 0.5 + r[a];
    const double vr[3] = {w[1] * r[2] - w[2] * r[1], w[2] * r[0] - w[0] * r[2], w[0] * r[1] - w[1] * r[0]};
    const double Wx[3][3] = {{0, -w[2], w[1]}, {w[2], 0, -w[0]}, {-w[1], w[0], 0}};
    for (int a = 0; a < 3; ++a) {
      hv(i, a) = rigid_rotation ? vr[a] : uni(rng);
      for (int b = 0; b < 3; ++b) {
        hC(i, a, b) = rigid_rotation ? Wx[a][b] : 0.5 * uni(rng);
        hF(i, a, b) = (a == b ? 1.0 : 0.0) + (rigid_rotation ? 0.0 : 0.2 * uni(rng));
      }
    }
    hm(i) = 0.5 + 0.5 * (uni(rng) + 1);
    hV(i) = 1e-4;
  }
  Kokkos::deep_copy(p.x, hx);
  Kokkos::deep_copy(p.v, hv);
  Kokkos::deep_copy(p.F, hF);
  Kokkos::deep_copy(p.C, hC);
  Kokkos::deep_copy(p.mass, hm);
  Kokkos::deep_copy(p.vol0, hV);
}

// Angular momentum about the origin: particles carry sum m x x v plus the APIC spin term
// m (D C^T) contribution, i.e. L_p = m x_p x v_p + m * eps : (C_p D)^T with D = dx^2/4 I.
void particle_angular_momentum(const P& p, double dx, double L[3]) {
  auto hx = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p.x);
  auto hv = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p.v);
  auto hC = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p.C);
  auto hm = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p.mass);
  const double D = dx * dx / 4;
  L[0] = L[1] = L[2] = 0;
  for (int i = 0; i < p.size(); ++i) {
    const double m = hm(i);
    L[0] += m * (hx(i, 1) * hv(i, 2) - hx(i, 2) * hv(i, 1)) + m * D * (hC(i, 2, 1) - hC(i, 1, 2));
    L[1] += m * (hx(i, 2) * hv(i, 0) - hx(i, 0) * hv(i, 2)) + m * D * (hC(i, 0, 2) - hC(i, 2, 0));
    L[2] += m * (hx(i, 0) * hv(i, 1) - hx(i, 1) * hv(i, 0)) + m * D * (hC(i, 1, 0) - hC(i, 0, 1));
  }
}
}  // namespace

TEST(Transfer, P2GConservesMassAndMomentumToRoundOff) {
  const double dx = 1.0 / 32;
  const auto g = geometry(32, dx);
  P p = make_particles(20000);
  fill(p, false, 11);
  G grid("grid", static_cast<size_t>(g.nodes()));
  Scatter sv(grid);
  sv.reset();
  mpm::p2g<mpm::FixedCorotated>(TestExecSpace(), 0, p.size(), p, sv, g, 1e-4, kElastic);
  ksv::contribute(grid, sv);
  auto hg = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), grid);
  auto hm = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p.mass);
  auto hv = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p.v);
  double gm = 0, pm = 0, gp[3] = {0, 0, 0}, pp[3] = {0, 0, 0}, pabs = 0;
  for (size_t i = 0; i < hg.extent(0); ++i) {
    gm += hg(i, 0);
    for (int a = 0; a < 3; ++a) gp[a] += hg(i, a + 1);
  }
  for (int i = 0; i < p.size(); ++i) {
    pm += hm(i);
    for (int a = 0; a < 3; ++a) {
      pp[a] += hm(i) * hv(i, a);
      pabs += std::abs(hm(i) * hv(i, a));
    }
  }
  EXPECT_NEAR(gm, pm, 1e-12 * pm);
  for (int a = 0; a < 3; ++a) EXPECT_NEAR(gp[a], pp[a], 1e-12 * pabs) << "axis " << a;
}

TEST(Transfer, ApicRigidRotationKeepsAngularMomentumAndVelocityField) {
  const double dx = 1.0 / 32;
  auto g = geometry(32, dx);
  P p = make_particles(20000);
  fill(p, true, 12);
  auto v_before = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p.v);
  auto C_before = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p.C);
  auto x_before = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p.x);
  double L0[3];
  particle_angular_momentum(p, dx, L0);

  G grid("grid", static_cast<size_t>(g.nodes()));
  Scatter sv(grid);
  sv.reset();
  mpm::p2g<mpm::FixedCorotated>(TestExecSpace(), 0, p.size(), p, sv, g, 1e-4, kElastic);  // F = I: no stress
  ksv::contribute(grid, sv);
  mpm::grid_update(TestExecSpace(), grid, g, 1e-4, vec3(0.0, 0.0, 0.0));  // far from walls, no gravity

  // Grid angular momentum sum m_i x_i x v_i equals the particles' (APIC's defining property).
  auto hg = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), grid);
  double Lg[3] = {0, 0, 0};
  for (int i = 0; i < g.n[0]; ++i)
    for (int j = 0; j < g.n[1]; ++j)
      for (int k = 0; k < g.n[2]; ++k) {
        const int node = g.flat(i, j, k);
        const double m = hg(node, 0), x[3] = {g.origin[0] + i * dx, g.origin[1] + j * dx, g.origin[2] + k * dx};
        const double* v = &hg(node, 1);
        Lg[0] += m * (x[1] * v[2] - x[2] * v[1]);
        Lg[1] += m * (x[2] * v[0] - x[0] * v[2]);
        Lg[2] += m * (x[0] * v[1] - x[1] * v[0]);
      }
  const double scale = std::abs(L0[0]) + std::abs(L0[1]) + std::abs(L0[2]);
  for (int a = 0; a < 3; ++a) EXPECT_NEAR(Lg[a], L0[a], 1e-11 * scale) << "grid axis " << a;

  // G2P with dt = 0 returns the same velocities and C exactly (affine fields are reproduced).
  mpm::g2p<mpm::FixedCorotated>(TestExecSpace(), 0, p.size(), p, grid, g, 0.0, kElastic);
  auto v_after = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p.v);
  auto C_after = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p.C);
  double max_dv = 0, max_dC = 0;
  for (int i = 0; i < p.size(); ++i)
    for (int a = 0; a < 3; ++a) {
      max_dv = std::max(max_dv, std::abs(v_after(i, a) - v_before(i, a)));
      for (int b = 0; b < 3; ++b) max_dC = std::max(max_dC, std::abs(C_after(i, a, b) - C_before(i, a, b)));
    }
  EXPECT_LT(max_dv, 1e-12);
  EXPECT_LT(max_dC, 1e-10);
  double L1[3];
  particle_angular_momentum(p, dx, L1);
  for (int a = 0; a < 3; ++a) EXPECT_NEAR(L1[a], L0[a], 1e-11 * scale) << "particle axis " << a;
  (void)x_before;
}

TEST(Transfer, WallsStopInflowSlipKeepsTangentFrictionBrakesIt) {
  double v[3] = {1.0, 0.5, -2.0};
  const double n[3] = {0, 0, 1};  // floor
  mpm::apply_wall(v, n, mpm::kWallSlip, 0.0);
  EXPECT_EQ(v[2], 0.0);
  EXPECT_EQ(v[0], 1.0);
  double f[3] = {1.0, 0.0, -0.5};
  mpm::apply_wall(f, n, mpm::kWallFriction, 0.4);  // |vt| 1 -> 1 - 0.4 * 0.5 = 0.8
  EXPECT_NEAR(f[0], 0.8, 1e-15);
  EXPECT_EQ(f[2], 0.0);
  double s[3] = {1.0, 0.0, -0.1};
  mpm::apply_wall(s, n, mpm::kWallFriction, 20.0);  // friction cone holds: stops
  EXPECT_EQ(s[0], 0.0);
  double up[3] = {1.0, 0.0, 0.3};
  mpm::apply_wall(up, n, mpm::kWallSlip, 0.0);  // separating: untouched
  EXPECT_EQ(up[2], 0.3);
  double st[3] = {1.0, 2.0, 3.0};
  mpm::apply_wall(st, n, mpm::kWallSticky, 0.0);
  EXPECT_EQ(st[0] + st[1] + st[2], 0.0);
}

// A wall on a node plane constrains that plane's nodes although origin + i dx misses it by
// round-off: with origin -0.02 m and dx = 0.01 m the node of the wall at 0.1 m sits at
// 0.09999999999999999 (before the tolerance it was left free, and material flowed a cell beyond
// the wall where the particle clamp held it: the MPM hydrostatic column's drift).
TEST(Transfer, GridUpdateFindsWallNodesDespiteRoundOff) {
  const auto g = geometry(10, 0.01);
  ASSERT_LT(g.origin[0] + 12 * g.dx, g.hi[0]);  // the round-off this is about
  G grid("grid", static_cast<size_t>(g.nodes()));
  auto h = Kokkos::create_mirror_view(grid);
  for (int i = 0; i < g.nodes(); ++i) {
    const double sign = (i / (g.n[1] * g.n[2])) > g.n[0] / 2 ? 1.0 : -1.0;  // outward in x on each side
    h(i, 0) = 2.0;
    for (int a = 1; a < 4; ++a) h(i, a) = 2.0 * sign;
  }
  Kokkos::deep_copy(grid, h);
  mpm::grid_update(TestExecSpace(), grid, g, 1e-4, vec3(0.0, 0.0, 0.0));
  Kokkos::deep_copy(h, grid);
  const int j = 5, k = 5;
  for (int i : {12, 13, 14}) EXPECT_EQ(h(g.flat(i, j, k), 1), 0.0) << "node " << i << " beyond the high x wall";
  EXPECT_EQ(h(g.flat(11, j, k), 1), 1.0);  // inside: free
  EXPECT_EQ(h(g.flat(12, j, k), 2), 1.0);  // the tangential part slips
  for (int i : {0, 1, 2}) EXPECT_EQ(h(g.flat(i, j, k), 1), 0.0) << "node " << i << " beyond the low x wall";
  EXPECT_EQ(h(g.flat(3, j, k), 1), -1.0);
}
