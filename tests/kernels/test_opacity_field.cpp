// Opacity field, inside cells and cavity filling (kernels/splat/opacity_field.hpp) on
// TestExecSpace: closed-form values for two overlapping anisotropic Gaussians, the integral of
// one Gaussian, clamping of a huge Gaussian (bounded work), skipping of non-finite Gaussians,
// bit-identical results for different chunk sizes, and the cavity rule on hand-built masks.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <vector>

#include "kernels/splat/opacity_field.hpp"
#include "support/test_space.hpp"

namespace {

using namespace splatsim;
using namespace splatsim::splat;
using Space = test::TestExecSpace;
using Mem = Space::memory_space;
using Ld = long double;

struct RawSplat {
  float xyz[3];
  float log_scale[3];
  float rot[4];
  float logit;
};

RawSplat make_splat(double x, double y, double z, double sx, double sy, double sz, double qw, double qx, double qy,
                    double qz, double alpha) {
  RawSplat s;
  s.xyz[0] = float(x); s.xyz[1] = float(y); s.xyz[2] = float(z);
  s.log_scale[0] = float(std::log(sx)); s.log_scale[1] = float(std::log(sy)); s.log_scale[2] = float(std::log(sz));
  s.rot[0] = float(qw); s.rot[1] = float(qx); s.rot[2] = float(qy); s.rot[3] = float(qz);
  s.logit = float(std::log(alpha / (1 - alpha)));
  return s;
}

// Owns the device arrays behind a SplatViews.
struct DeviceSplats {
  Kokkos::View<float* [3], Kokkos::LayoutRight, Mem> xyz, ls;
  Kokkos::View<float* [4], Kokkos::LayoutRight, Mem> rot;
  Kokkos::View<float*, Mem> logit;
  SplatViews<Mem> views() const {
    SplatViews<Mem> v;
    v.xyz = xyz;
    v.log_scale = ls;
    v.rot = rot;
    v.logit = logit;
    return v;
  }
};

DeviceSplats upload(const std::vector<RawSplat>& s) {
  const std::size_t n = s.size();
  DeviceSplats d{decltype(DeviceSplats::xyz)("xyz", n), decltype(DeviceSplats::ls)("ls", n),
                 decltype(DeviceSplats::rot)("rot", n), decltype(DeviceSplats::logit)("logit", n)};
  auto hx = Kokkos::create_mirror_view(d.xyz);
  auto hs = Kokkos::create_mirror_view(d.ls);
  auto hr = Kokkos::create_mirror_view(d.rot);
  auto hl = Kokkos::create_mirror_view(d.logit);
  for (std::size_t i = 0; i < n; ++i) {
    for (int a = 0; a < 3; ++a) {
      hx(i, a) = s[i].xyz[a];
      hs(i, a) = s[i].log_scale[a];
    }
    for (int a = 0; a < 4; ++a) hr(i, a) = s[i].rot[a];
    hl(i) = s[i].logit;
  }
  Kokkos::deep_copy(d.xyz, hx);
  Kokkos::deep_copy(d.ls, hs);
  Kokkos::deep_copy(d.rot, hr);
  Kokkos::deep_copy(d.logit, hl);
  return d;
}

FieldGrid<double> make_grid(double lo, double dx, int n) {
  FieldGrid<double> g;
  g.lo[0] = g.lo[1] = g.lo[2] = lo;
  g.dx = dx;
  g.n[0] = g.n[1] = g.n[2] = n;
  return g;
}

struct FieldRun {
  std::vector<FieldAccum> acc;
  OpacityFieldStats stats;
  double value(const FieldGrid<double>& g, int i, int j, int k) const { return field_value(acc[g.flat(i, j, k)]); }
};

FieldRun run_field(const std::vector<RawSplat>& s, const FieldGrid<double>& g, const OpacityFieldParams& p,
                   int chunk = 0) {
  const DeviceSplats d = upload(s);
  Kokkos::View<FieldAccum*, Mem> field("field", g.cells());
  FieldRun r;
  r.stats = accumulate_opacity_field<double>(Space(), d.views(), g, p, field, chunk);
  auto h = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), field);
  r.acc.assign(h.data(), h.data() + h.extent(0));
  return r;
}

// Reference: alpha exp(-1/2 d^T Sigma^-1 d) with Sigma = R S^2 R^T inverted by cofactors in
// long double (independent of the kernel's R S^-2 R^T form).
Ld reference_kernel(const RawSplat& s, const Ld x[3]) {
  Ld w = s.rot[0], qx = s.rot[1], qy = s.rot[2], qz = s.rot[3];
  const Ld n = std::sqrt(w * w + qx * qx + qy * qy + qz * qz);
  w /= n; qx /= n; qy /= n; qz /= n;
  const Ld R[3][3] = {{1 - 2 * (qy * qy + qz * qz), 2 * (qx * qy - w * qz), 2 * (qx * qz + w * qy)},
                      {2 * (qx * qy + w * qz), 1 - 2 * (qx * qx + qz * qz), 2 * (qy * qz - w * qx)},
                      {2 * (qx * qz - w * qy), 2 * (qy * qz + w * qx), 1 - 2 * (qx * qx + qy * qy)}};
  Ld S[3];
  for (int a = 0; a < 3; ++a) S[a] = std::exp(Ld(s.log_scale[a]));
  Ld C[3][3];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      C[i][j] = 0;
      for (int k = 0; k < 3; ++k) C[i][j] += R[i][k] * S[k] * S[k] * R[j][k];
    }
  const Ld det = C[0][0] * (C[1][1] * C[2][2] - C[1][2] * C[2][1]) - C[0][1] * (C[1][0] * C[2][2] - C[1][2] * C[2][0]) +
                 C[0][2] * (C[1][0] * C[2][1] - C[1][1] * C[2][0]);
  Ld I[3][3];
  I[0][0] = (C[1][1] * C[2][2] - C[1][2] * C[2][1]) / det;
  I[0][1] = (C[0][2] * C[2][1] - C[0][1] * C[2][2]) / det;
  I[0][2] = (C[0][1] * C[1][2] - C[0][2] * C[1][1]) / det;
  I[1][0] = (C[1][2] * C[2][0] - C[1][0] * C[2][2]) / det;
  I[1][1] = (C[0][0] * C[2][2] - C[0][2] * C[2][0]) / det;
  I[1][2] = (C[0][2] * C[1][0] - C[0][0] * C[1][2]) / det;
  I[2][0] = (C[1][0] * C[2][1] - C[1][1] * C[2][0]) / det;
  I[2][1] = (C[0][1] * C[2][0] - C[0][0] * C[2][1]) / det;
  I[2][2] = (C[0][0] * C[1][1] - C[0][1] * C[1][0]) / det;
  const Ld d[3] = {x[0] - Ld(s.xyz[0]), x[1] - Ld(s.xyz[1]), x[2] - Ld(s.xyz[2])};
  Ld q = 0;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) q += d[i] * I[i][j] * d[j];
  const Ld alpha = 1 / (1 + std::exp(-Ld(s.logit)));
  return alpha * std::exp(-q / 2);
}

// Is the cell centre inside the (unclamped) 3-sigma box of s?
bool in_box(const RawSplat& s, const Ld x[3]) {
  SplatGaussian<double> G;
  Kokkos::View<const float* [3], Kokkos::LayoutRight, Kokkos::HostSpace, Kokkos::MemoryTraits<Kokkos::Unmanaged>> xyz(s.xyz, 1), ls(s.log_scale, 1);
  Kokkos::View<const float* [4], Kokkos::LayoutRight, Kokkos::HostSpace, Kokkos::MemoryTraits<Kokkos::Unmanaged>> rot(s.rot, 1);
  Kokkos::View<const float*, Kokkos::HostSpace, Kokkos::MemoryTraits<Kokkos::Unmanaged>> lg(&s.logit, 1);
  EXPECT_TRUE(decode_splat<double>(xyz, ls, rot, lg, 0, 0.0, G));
  const Vec3<double> h = splat_half_extent(G, 3.0);
  for (int a = 0; a < 3; ++a)
    if (std::fabs(double(x[a]) - G.mu[a]) > h[a]) return false;
  return true;
}

TEST(OpacityField, TwoGaussiansMatchClosedForm) {
  const double dx = 0.01;
  const FieldGrid<double> g = make_grid(0.0, dx, 40);
  // Gaussian A centred on cell (20, 20, 20); B a rotated, anisotropic neighbour 1.5 sigma away.
  const double cA = g.center(0, 20);
  std::vector<RawSplat> s = {
      make_splat(cA, cA, cA, 0.02, 0.012, 0.008, 0.9, 0.2, -0.3, 0.25, 0.7),
      make_splat(cA + 0.017, cA - 0.011, cA + 0.006, 0.015, 0.03, 0.01, 0.3, -0.8, 0.4, 0.1, 0.45)};
  OpacityFieldParams p;
  p.max_radius_cells = 20;  // no clamping here
  const FieldRun r = run_field(s, g, p);
  EXPECT_EQ(r.stats.non_finite, 0);
  EXPECT_EQ(r.stats.clamped, 0);
  // At A's centre: alpha_A (times exp of the float rounding of its centre, ~1e-15) plus B.
  {
    const Ld x[3] = {g.center(0, 20), g.center(1, 20), g.center(2, 20)};
    ASSERT_TRUE(in_box(s[1], x));
    const Ld alphaA = 1 / (1 + std::exp(-Ld(s[0].logit)));
    const Ld expected = alphaA + reference_kernel(s[1], x);
    EXPECT_NEAR(r.value(g, 20, 20, 20), double(expected), 1e-6);
    EXPECT_NEAR(double(reference_kernel(s[0], x)), double(alphaA), 1e-9);
  }
  // Everywhere: the sum of the Gaussians whose 3-sigma box holds the cell centre.
  double worst = 0;
  int checked = 0;
  for (int i = 0; i < g.n[0]; ++i)
    for (int j = 0; j < g.n[1]; ++j)
      for (int k = 0; k < g.n[2]; ++k) {
        const Ld x[3] = {g.center(0, i), g.center(1, j), g.center(2, k)};
        Ld e = 0;
        for (const RawSplat& q : s)
          if (in_box(q, x)) e += reference_kernel(q, x);
        worst = std::max(worst, std::fabs(r.value(g, i, j, k) - double(e)));
        checked += e > 0 ? 1 : 0;
      }
  EXPECT_GT(checked, 1000);
  EXPECT_LT(worst, 1e-6);
}

TEST(OpacityField, IntegralOfOneGaussian) {
  // sum_cells d dx^3 = alpha (2 pi)^{3/2} sigma^3 erf(3/sqrt 2)^3 for an isotropic Gaussian
  // cut at its 3-sigma box.
  const double dx = 0.01, sigma = 0.025, alpha = 0.8;
  const FieldGrid<double> g = make_grid(0.0, dx, 40);
  const double c = 0.2 + 0.0031;
  OpacityFieldParams p;
  p.max_radius_cells = 10;
  const FieldRun r = run_field({make_splat(c, c, c, sigma, sigma, sigma, 1, 0, 0, 0, alpha)}, g, p);
  double sum = 0;
  for (FieldAccum a : r.acc) sum += field_value(a);
  const double expected = alpha * std::pow(2 * M_PI, 1.5) * std::pow(sigma, 3) * std::pow(std::erf(3 / std::sqrt(2.0)), 3);
  EXPECT_NEAR(sum * dx * dx * dx / expected, 1.0, 0.02);
}

TEST(OpacityField, HugeGaussianIsClampedAndWorkIsBounded) {
  const double dx = 0.01;
  const FieldGrid<double> g = make_grid(0.0, dx, 40);
  std::vector<RawSplat> s;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0.1, 0.3);
  for (int i = 0; i < 200; ++i) s.push_back(make_splat(u(rng), u(rng), u(rng), 0.008, 0.008, 0.008, 1, 0, 0, 0, 0.5));
  const double c = g.center(0, 20);
  s.push_back(make_splat(c, c, c, 1e3, 1e3, 1e3, 1, 0, 0, 0, 0.9));  // sigma = 1 km
  OpacityFieldParams p;
  p.max_radius_cells = 4;
  const FieldRun r = run_field(s, g, p);
  EXPECT_EQ(r.stats.clamped, 1);
  EXPECT_EQ(r.stats.non_finite, 0);
  // Small ones: 3 sigma = 2.4 cells -> at most 5^3 cells each; the huge one exactly 9^3.
  EXPECT_LE(r.stats.cell_updates, 200LL * 125 + 729);
  // The huge one adds ~0.9 to exactly the 9^3 cells around its centre and nothing elsewhere.
  int hot = 0;
  for (int i = 0; i < 40; ++i)
    for (int j = 0; j < 40; ++j)
      for (int k = 0; k < 40; ++k) {
        const bool box = std::abs(i - 20) <= 4 && std::abs(j - 20) <= 4 && std::abs(k - 20) <= 4;
        const double v = r.value(g, i, j, k);
        if (box) {
          EXPECT_GE(v, 0.9 - 1e-6);
        }
        hot += v >= 0.9 - 1e-6 ? 1 : 0;
      }
  EXPECT_LE(hot, 729 + 50);
}

TEST(OpacityField, NonFiniteGaussiansAreSkippedAndCounted) {
  const double dx = 0.01;
  const FieldGrid<double> g = make_grid(0.0, dx, 30);
  std::vector<RawSplat> good;
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(0.08, 0.22);
  for (int i = 0; i < 300; ++i) good.push_back(make_splat(u(rng), u(rng), u(rng), 0.01, 0.006, 0.012, 0.7, 0.1, 0.5, -0.2, 0.6));
  const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
  std::vector<RawSplat> bad(8, good[0]);
  bad[0].xyz[1] = nan;
  bad[1].log_scale[2] = nan;
  bad[2].log_scale[0] = inf;
  bad[3].rot[3] = nan;
  bad[4].logit = nan;
  bad[5].logit = -inf;
  bad[6].log_scale[1] = 1000.0f;   // exp overflows
  bad[7].log_scale[0] = -1000.0f;  // exp underflows to 0
  std::vector<RawSplat> mixed;
  for (std::size_t i = 0; i < good.size(); ++i) {
    mixed.push_back(good[i]);
    if (i % 37 == 0 && i / 37 < bad.size()) mixed.push_back(bad[i / 37]);
  }
  ASSERT_EQ(mixed.size(), good.size() + bad.size());
  OpacityFieldParams p;
  const FieldRun a = run_field(good, g, p), b = run_field(mixed, g, p);
  EXPECT_EQ(a.stats.non_finite, 0);
  EXPECT_EQ(b.stats.non_finite, 8);
  EXPECT_EQ(a.acc, b.acc);  // bit-identical: the bad ones contributed nothing
  // A zero quaternion is read as the identity, not skipped.
  RawSplat z = good[0];
  z.rot[0] = z.rot[1] = z.rot[2] = z.rot[3] = 0;
  RawSplat id = good[0];
  id.rot[0] = 1; id.rot[1] = id.rot[2] = id.rot[3] = 0;
  EXPECT_EQ(run_field({z}, g, p).acc, run_field({id}, g, p).acc);
}

TEST(OpacityField, IdenticalForEveryChunkSize) {
  const FieldGrid<double> g = make_grid(-0.1, 0.008, 50);
  std::vector<RawSplat> s;
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-0.05, 0.25), sc(0.002, 0.02), q(-1, 1), al(0.05, 0.99);
  for (int i = 0; i < 3000; ++i) s.push_back(make_splat(u(rng), u(rng), u(rng), sc(rng), sc(rng), sc(rng), q(rng), q(rng), q(rng), q(rng), al(rng)));
  OpacityFieldParams p;
  p.sigma_floor = 0.004;
  const FieldRun a = run_field(s, g, p, 0), b = run_field(s, g, p, 1), c = run_field(s, g, p, 97);
  EXPECT_EQ(a.acc, b.acc);
  EXPECT_EQ(a.acc, c.acc);
  EXPECT_EQ(a.stats.cell_updates, c.stats.cell_updates);
}

TEST(OpacityField, SigmaFloorThickensThinGaussians) {
  // A flat disk (thickness 1e-4 m) between cell-centre planes is invisible without the floor.
  const double dx = 0.01;
  const FieldGrid<double> g = make_grid(0.0, dx, 20);
  const double c = 0.1;  // a cell face: centres are 0.005 away on both sides
  const std::vector<RawSplat> s = {make_splat(0.1 + 0.0013, 0.1 - 0.0021, c, 0.02, 0.02, 1e-4, 1, 0, 0, 0, 0.9)};
  OpacityFieldParams p;
  p.max_radius_cells = 8;
  const FieldRun off = run_field(s, g, p);
  double vmax = 0;
  for (FieldAccum a : off.acc) vmax = std::max(vmax, field_value(a));
  EXPECT_LT(vmax, 1e-100 + 1e-12);
  p.sigma_floor = 0.5 * dx;
  const FieldRun on = run_field(s, g, p);
  vmax = 0;
  for (FieldAccum a : on.acc) vmax = std::max(vmax, field_value(a));
  EXPECT_GT(vmax, 0.9 * std::exp(-0.5) * 0.8);
}

// ---- inside cells and cavities ----------------------------------------------------------------

std::vector<std::uint8_t> run_cavity(const std::vector<std::uint8_t>& in, int n, CavityStats* st = nullptr) {
  const FieldGrid<double> g = make_grid(0.0, 1.0, n);
  Kokkos::View<std::uint8_t*, Mem> state("state", in.size());
  auto h = Kokkos::create_mirror_view(state);
  long long inside = 0;
  for (std::size_t c = 0; c < in.size(); ++c) {
    h(c) = in[c] ? kCellInside : kCellEmpty;
    inside += in[c] ? 1 : 0;
  }
  Kokkos::deep_copy(state, h);
  const CavityStats s = fill_cavities(Space(), g, state, inside);
  if (st) *st = s;
  Kokkos::deep_copy(h, state);
  return std::vector<std::uint8_t>(h.data(), h.data() + h.extent(0));
}

TEST(Cavity, HollowShellIsFilledAndOpenShellIsNot) {
  const int n = 20;
  const FieldGrid<double> g = make_grid(0.0, 1.0, n);
  std::vector<std::uint8_t> m(g.cells(), 0);
  auto shell = [](int i, int j, int k) {
    const bool in = i >= 4 && i <= 15 && j >= 4 && j <= 15 && k >= 4 && k <= 15;
    const bool core = i >= 5 && i <= 14 && j >= 5 && j <= 14 && k >= 5 && k <= 14;
    return in && !core;
  };
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k) m[g.flat(i, j, k)] = shell(i, j, k);
  CavityStats st;
  std::vector<std::uint8_t> r = run_cavity(m, n, &st);
  EXPECT_EQ(st.cavity_cells, 10 * 10 * 10);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k) {
        const bool solid = i >= 4 && i <= 15 && j >= 4 && j <= 15 && k >= 4 && k <= 15;
        ASSERT_EQ(r[g.flat(i, j, k)], solid ? 1 : 0) << i << " " << j << " " << k;
      }
  // A one-cell hole in the shell lets the outside in: nothing is added.
  m[g.flat(4, 10, 10)] = 0;
  r = run_cavity(m, n, &st);
  EXPECT_EQ(st.cavity_cells, 0);
  m[g.flat(4, 10, 10)] = 1;
  r = run_cavity(m, n, &st);
  EXPECT_EQ(st.cavity_cells, 1000);
}

TEST(Cavity, EdgeOnlyGapsDoNotConnect) {
  // Two-cell-thick walls; an outer-layer hole and an inner-layer hole that share only an edge
  // leave the cavity sealed (face connectivity); opening the cell between them connects it.
  const int n = 20;
  const FieldGrid<double> g = make_grid(0.0, 1.0, n);
  std::vector<std::uint8_t> m(g.cells(), 0);
  for (int i = 4; i <= 15; ++i)
    for (int j = 4; j <= 15; ++j)
      for (int k = 4; k <= 15; ++k) {
        const bool core = i >= 6 && i <= 13 && j >= 6 && j <= 13 && k >= 6 && k <= 13;
        m[g.flat(i, j, k)] = !core;
      }
  m[g.flat(4, 10, 10)] = 0;  // outer layer
  m[g.flat(5, 11, 10)] = 0;  // inner layer, edge-adjacent to the outer hole
  CavityStats st;
  std::vector<std::uint8_t> r = run_cavity(m, n, &st);
  EXPECT_EQ(st.cavity_cells, 8 * 8 * 8 + 1);
  EXPECT_EQ(r[g.flat(4, 10, 10)], 0);
  EXPECT_EQ(r[g.flat(5, 11, 10)], 1);
  m[g.flat(5, 10, 10)] = 0;
  r = run_cavity(m, n, &st);
  EXPECT_EQ(st.cavity_cells, 0);
}

TEST(Cavity, WindingTunnelReachesTheCavity) {
  // A solid block with a cavity connected to the border by a zig-zag tunnel: the cavity is
  // outside (reachable), which takes several sweep rounds.
  const int n = 24;
  const FieldGrid<double> g = make_grid(0.0, 1.0, n);
  std::vector<std::uint8_t> m(g.cells(), 0);
  for (int i = 2; i < 22; ++i)
    for (int j = 2; j < 22; ++j)
      for (int k = 2; k < 22; ++k) m[g.flat(i, j, k)] = 1;
  for (int i = 10; i <= 13; ++i)
    for (int j = 10; j <= 13; ++j)
      for (int k = 10; k <= 13; ++k) m[g.flat(i, j, k)] = 0;  // cavity
  // Tunnel: from (0, 4, 4) along +x to x=6, +y to 8, +x... a staircase into the cavity.
  int x = 0, y = 4, z = 4;
  auto carve = [&](int i, int j, int k) { m[g.flat(i, j, k)] = 0; };
  const int path[][3] = {{6, 4, 4}, {6, 18, 4}, {16, 18, 4}, {16, 18, 11}, {16, 6, 11}, {11, 6, 11}, {11, 11, 11}};
  for (const auto& p : path) {
    while (x != p[0] || y != p[1] || z != p[2]) {
      carve(x, y, z);
      x += (p[0] > x) - (p[0] < x);
      y += (p[1] > y) - (p[1] < y);
      z += (p[2] > z) - (p[2] < z);
    }
    carve(x, y, z);
  }
  CavityStats st;
  const std::vector<std::uint8_t> r = run_cavity(m, n, &st);
  EXPECT_EQ(st.cavity_cells, 0);
  EXPECT_EQ(r[g.flat(11, 11, 11)], 0);
  EXPECT_GE(st.rounds, 2);
  // Closing the tunnel mouth turns the tunnel and the cavity inside.
  m[g.flat(2, 4, 4)] = 1;
  const std::vector<std::uint8_t> r2 = run_cavity(m, n, &st);
  EXPECT_EQ(r2[g.flat(11, 11, 11)], 1);
  EXPECT_GT(st.cavity_cells, 64);
}

TEST(Inside, ThresholdIsStrict) {
  Kokkos::View<FieldAccum*, Mem> f("f", 3);
  auto h = Kokkos::create_mirror_view(f);
  h(0) = field_threshold(0.5);
  h(1) = field_threshold(0.5) + 1;
  h(2) = 0;
  Kokkos::deep_copy(f, h);
  Kokkos::View<std::uint8_t*, Mem> s("s", 3);
  EXPECT_EQ(classify_inside(Space(), f, 0.5, s), 1);
  auto hs = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), s);
  EXPECT_EQ(hs(0), kCellEmpty);
  EXPECT_EQ(hs(1), kCellInside);
  EXPECT_EQ(classify_inside(Space(), f, 0.0, s), 2);
}

}  // namespace
