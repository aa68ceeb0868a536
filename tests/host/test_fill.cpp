// Splats to particles (src/splat/selection, src/splat/fill; SPEC §2): selections, the volume
// of a solid sphere and of a hollow shell of Gaussians (cavity rule), trained-style thin surface
// splats, minimum particle distance, determinism, a huge Gaussian, NaN Gaussians, ghosts, bad
// options, and a real captured object.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <unordered_map>
#include <vector>

#include "common/errors.hpp"
#include "io/ply_gaussians.hpp"
#include "splat/fill.hpp"
#include "splat/selection.hpp"

namespace {

using namespace splatsim;

void add_gaussian(GaussianCloud& c, const Vec3d& x, const Vec3d& sigma, const std::array<double, 4>& q, double alpha) {
  const std::size_t i = c.count;
  c.resize(i + 1);
  for (int a = 0; a < 3; ++a) {
    c.xyz[3 * i + a] = float(x[a]);
    c.scale[3 * i + a] = float(std::log(sigma[a]));
  }
  for (int a = 0; a < 4; ++a) c.rot[4 * i + a] = float(q[a]);
  c.opacity[i] = float(std::log(alpha / (1 - alpha)));
}

std::vector<std::uint32_t> all_of(const GaussianCloud& c) {
  std::vector<std::uint32_t> v(c.count);
  for (std::size_t i = 0; i < c.count; ++i) v[i] = static_cast<std::uint32_t>(i);
  return v;
}

double ball(double r) { return 4.0 / 3.0 * M_PI * r * r * r; }

// Gaussians on a cubic lattice of spacing a (offset from the centre) where rin <= |x - c| <= rout.
// Isotropic sigma = 0.8 a, so the summed field is smooth (lattice ripple ~1e-5) and its interior
// value is alpha (2 pi)^{3/2} (sigma / a)^3 erf(3 / sqrt 2)^3 (3-sigma box truncation).
struct LatticeBall {
  Vec3d c{0.5, 0.4, 0.3};
  double a = 0.016, rin = 0, rout = 0.3, alpha = 0.5;
  double sigma() const { return 0.8 * a; }
  double interior() const { return alpha * std::pow(2 * M_PI, 1.5) * 0.512 * std::pow(std::erf(3 / std::sqrt(2.0)), 3); }
  GaussianCloud cloud() const {
    GaussianCloud g;
    const int m = static_cast<int>(rout / a) + 2;
    for (int i = -m; i <= m; ++i)
      for (int j = -m; j <= m; ++j)
        for (int k = -m; k <= m; ++k) {
          const Vec3d d{(i + 0.31) * a, (j + 0.17) * a, (k + 0.73) * a};
          const double r = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
          if (r > rout || r < rin) continue;
          add_gaussian(g, {c[0] + d[0], c[1] + d[1], c[2] + d[2]}, {sigma(), sigma(), sigma()}, {1, 0, 0, 0}, alpha);
        }
    return g;
  }
};

double min_pair_distance(const std::vector<Vec3d>& pts, double r) {
  std::unordered_map<long long, std::vector<int>> cells;
  auto key = [](long long i, long long j, long long k) { return (i * 1000003LL + j) * 1000033LL + k; };
  auto idx = [&](double x) { return static_cast<long long>(std::floor(x / r)); };
  for (int p = 0; p < static_cast<int>(pts.size()); ++p) cells[key(idx(pts[p][0]), idx(pts[p][1]), idx(pts[p][2]))].push_back(p);
  double best = std::numeric_limits<double>::infinity();
  for (int p = 0; p < static_cast<int>(pts.size()); ++p) {
    const long long i = idx(pts[p][0]), j = idx(pts[p][1]), k = idx(pts[p][2]);
    for (long long a = i - 1; a <= i + 1; ++a)
      for (long long b = j - 1; b <= j + 1; ++b)
        for (long long c = k - 1; c <= k + 1; ++c) {
          auto it = cells.find(key(a, b, c));
          if (it == cells.end()) continue;
          for (int q : it->second) {
            if (q <= p) continue;
            const double dx = pts[p][0] - pts[q][0], dy = pts[p][1] - pts[q][1], dz = pts[p][2] - pts[q][2];
            best = std::min(best, std::sqrt(dx * dx + dy * dy + dz * dz));
          }
        }
  }
  return best;
}

void print(const char* what, const FillResult& f) {
  std::printf("[ %s ] grid %dx%dx%d, inside %zu (threshold %zu + cavity %zu), volume %.6g m^3, %zu real + %zu ghost, "
              "V0 %.4g, clamped %zu, non-finite %zu, %.3f s (field %.3f, inside %.3f, sample %.3f)\n",
              what, f.grid_dims[0], f.grid_dims[1], f.grid_dims[2], f.inside_cells, f.threshold_cells, f.cavity_cells,
              f.volume, f.real_count, f.ghost_count, f.particle_volume, f.clamped, f.non_finite, f.timings.total,
              f.timings.field, f.timings.inside, f.timings.sampling);
}

// ---- selection -------------------------------------------------------------------------------

TEST(Selection, PrimitivesContainAndBound) {
  const Selection b = Selection::box({1, 2, 3}, {2, 4, 6});
  EXPECT_TRUE(b.contains({1.9, 3.9, 5.9}));
  EXPECT_TRUE(b.contains({0, 0, 0}));  // boundary inclusive
  EXPECT_FALSE(b.contains({2.1, 2, 3}));
  EXPECT_EQ(b.bounds().lo, (Vec3d{0, 0, 0}));
  EXPECT_EQ(b.bounds().hi, (Vec3d{2, 4, 6}));

  // 90 degrees about z: the local x edge (length 4) lies along world y.
  const Selection o = Selection::oriented_box({0, 0, 0}, {4, 1, 1}, {0, 0, 90});
  EXPECT_TRUE(o.contains({0, 1.9, 0}));
  EXPECT_FALSE(o.contains({1.9, 0, 0}));
  EXPECT_NEAR(o.bounds().hi[1], 2.0, 1e-12);
  EXPECT_NEAR(o.bounds().hi[0], 0.5, 1e-12);
  // Extrinsic x then y then z: rotate (1,0,0) by 90 about y -> (0,0,-1), then about z stays.
  const auto R = euler_xyz_deg_to_matrix({0, 90, 90});
  EXPECT_NEAR(R[2 * 3 + 0], -1.0, 1e-12);  // R * e_x = (0, 0, -1)
  const Selection o45 = Selection::oriented_box({0, 0, 0}, {2, 2, 2}, {0, 0, 45});
  EXPECT_TRUE(o45.contains({1.4, 0, 0}));   // along the diagonal of the rotated square
  EXPECT_FALSE(o45.contains({0.9, 0.9, 0}));
  EXPECT_NEAR(o45.bounds().hi[0], std::sqrt(2.0), 1e-12);

  const Selection s = Selection::sphere({0, 0, 0}, 1);
  EXPECT_TRUE(s.contains({0.57, 0.57, 0.57}));
  EXPECT_FALSE(s.contains({0.58, 0.58, 0.58}));
  const Selection c = Selection::cylinder({0, 0, 0}, 1, 4, 0);
  EXPECT_TRUE(c.contains({1.9, 0.7, 0.7}));
  EXPECT_FALSE(c.contains({2.1, 0, 0}));
  EXPECT_FALSE(c.contains({0, 0.8, 0.8}));
  EXPECT_EQ(c.bounds().hi, (Vec3d{2, 1, 1}));

  const Selection u = Selection::union_of({s, Selection::box({5, 0, 0}, {1, 1, 1})});
  EXPECT_TRUE(u.contains({5.4, 0, 0}));
  EXPECT_TRUE(u.contains({0, 0, 0.9}));
  EXPECT_FALSE(u.contains({3, 0, 0}));
  EXPECT_EQ(u.bounds().lo, (Vec3d{-1, -1, -1}));
  EXPECT_EQ(u.bounds().hi, (Vec3d{5.5, 1, 1}));
  const Selection none = Selection::union_of({});
  EXPECT_FALSE(none.contains({0, 0, 0}));
  EXPECT_GT(none.bounds().lo[0], none.bounds().hi[0]);
  EXPECT_FALSE(b.contains({std::nan(""), 2, 3}));
}

TEST(Selection, SelectsCentresFastOnAMillion) {
  GaussianCloud g;
  const std::size_t n = 1000000;
  g.resize(n);
  std::mt19937 rng(1);
  std::uniform_real_distribution<float> u(-1, 1);
  for (float& x : g.xyz) x = u(rng);
  g.xyz[3 * 17] = std::numeric_limits<float>::quiet_NaN();
  const Selection sel = Selection::union_of({Selection::sphere({0, 0, 0}, 0.5),
                                             Selection::oriented_box({0.5, 0.5, 0.5}, {0.4, 0.4, 0.4}, {10, 20, 30}),
                                             Selection::cylinder({-0.5, 0, 0}, 0.2, 1.0, 1)});
  const auto t0 = std::chrono::steady_clock::now();
  const std::vector<std::uint32_t> idx = select_gaussians(g, sel);
  const double t = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("[ select ] %zu of %zu in %.4f s\n", idx.size(), n, t);
  EXPECT_LT(t, 0.5);
  std::size_t brute = 0;
  for (std::size_t i = 0; i < n; ++i) brute += sel.contains({g.xyz[3 * i], g.xyz[3 * i + 1], g.xyz[3 * i + 2]}) ? 1 : 0;
  EXPECT_EQ(idx.size(), brute);
  for (std::size_t k = 1; k < idx.size(); ++k) ASSERT_LT(idx[k - 1], idx[k]);
  for (std::uint32_t i : idx) ASSERT_NE(i, 17u);
  // The sphere alone selects ~ (4/3 pi 0.5^3) / 8 of a uniform cube.
  const std::size_t in_sphere = select_gaussians(g, Selection::sphere({0, 0, 0}, 0.5)).size();
  EXPECT_NEAR(double(in_sphere) / n, ball(0.5) / 8, 0.003);
}

// ---- filling ---------------------------------------------------------------------------------

FillOptions sphere_options(const LatticeBall& b) {
  FillOptions o;
  o.cell_size = 0.02;
  o.threshold = 0.5 * b.interior();
  return o;
}

TEST(Fill, SolidSphereVolumeAndSpacing) {
  const LatticeBall b;
  const GaussianCloud g = b.cloud();
  const FillOptions o = sphere_options(b);
  const FillResult f = fill_gaussians(g, all_of(g), o);
  print("solid sphere", f);
  const double v = ball(b.rout);
  std::printf("[ solid sphere ] %zu Gaussians, volume / sphere = %.4f, %.3f particles per inside cell\n", g.count,
              f.volume / v, double(f.real_count) / double(f.inside_cells));
  EXPECT_NEAR(f.volume / v, 1.0, 0.03);
  EXPECT_EQ(f.volume, double(f.inside_cells) * 0.02 * 0.02 * 0.02);
  EXPECT_NEAR(f.particle_volume * double(f.real_count), f.volume, 1e-12 * f.volume);
  EXPECT_EQ(f.ghost_count, 0u);
  EXPECT_EQ(f.clamped, 0u);
  EXPECT_EQ(f.non_finite, 0u);
  // Quasi-uniform at r = 0.5 dx: every pair at >= r, about 5+ particles per inside cell.
  EXPECT_GE(min_pair_distance(f.positions, f.spacing), f.spacing * (1 - 1e-12));
  EXPECT_GT(double(f.real_count) / double(f.inside_cells), 5.0);
  // Particles stay within the object (the inside cells), up to a cell of the sphere's surface.
  for (const Vec3d& p : f.positions) {
    const double r = std::sqrt((p[0] - b.c[0]) * (p[0] - b.c[0]) + (p[1] - b.c[1]) * (p[1] - b.c[1]) +
                               (p[2] - b.c[2]) * (p[2] - b.c[2]));
    ASSERT_LT(r, b.rout + 0.04);
  }
}

TEST(Fill, HollowShellCavityIsFilled) {
  LatticeBall b;
  b.rin = 0.2;  // a 0.1 m thick shell around an empty ball of radius 0.2
  const GaussianCloud g = b.cloud();
  FillOptions o = sphere_options(b);
  const FillResult f = fill_gaussians(g, all_of(g), o);
  print("hollow shell", f);
  const double v = ball(b.rout);
  EXPECT_NEAR(f.volume / v, 1.0, 0.05);
  EXPECT_GT(f.cavity_cells, 0.25 * v / (0.02 * 0.02 * 0.02));
  std::size_t centre = 0;
  for (const Vec3d& p : f.positions) {
    const double d2 = (p[0] - b.c[0]) * (p[0] - b.c[0]) + (p[1] - b.c[1]) * (p[1] - b.c[1]) + (p[2] - b.c[2]) * (p[2] - b.c[2]);
    centre += d2 < 0.03 * 0.03 ? 1 : 0;
  }
  EXPECT_GT(centre, 40u);  // ball of radius 1.5 dx: ~14 cells * 5.4 = 76 expected
  // Without the cavity rule only the shell is inside.
  o.fill_cavities = false;
  const FillResult s = fill_gaussians(g, all_of(g), o);
  EXPECT_NEAR(s.volume / (v - ball(b.rin)), 1.0, 0.08);
  EXPECT_EQ(s.cavity_cells, 0u);
}

// A trained-style surface: flat disks (thickness 1e-4 m) tangent to a sphere.
GaussianCloud thin_surface(const Vec3d& c, double R, double a, double alpha) {
  GaussianCloud g;
  const int n = static_cast<int>(4 * M_PI * R * R / (a * a));
  const double golden = M_PI * (3 - std::sqrt(5.0));
  for (int i = 0; i < n; ++i) {
    const double z = 1 - 2 * (i + 0.5) / n, rho = std::sqrt(1 - z * z), phi = golden * i;
    const Vec3d nrm{rho * std::cos(phi), rho * std::sin(phi), z};
    // Quaternion taking e_z to the normal, deliberately NOT normalised (x 3.7).
    std::array<double, 4> q = {1 + nrm[2], -nrm[1], nrm[0], 0};
    if (q[0] < 1e-9) q = {0, 1, 0, 0};
    for (double& e : q) e *= 3.7;
    add_gaussian(g, {c[0] + R * nrm[0], c[1] + R * nrm[1], c[2] + R * nrm[2]}, {a, a, 1e-4}, q, alpha);
  }
  return g;
}

TEST(Fill, ThinSurfaceSplatsSealWithTheSigmaFloor) {
  const double dx = 0.02, R = 0.3;
  const GaussianCloud g = thin_surface({0, 0, 0}, R, 0.6 * dx, 0.8);
  FillOptions o;
  o.cell_size = dx;  // defaults: threshold 0.3, sigma floor 0.5 dx
  const FillResult f = fill_gaussians(g, all_of(g), o);
  print("thin surface", f);
  EXPECT_GT(f.volume, ball(R - dx));
  EXPECT_LT(f.volume, ball(R + 2 * dx));
  EXPECT_GT(f.cavity_cells, f.threshold_cells);
  std::size_t centre = 0;
  for (const Vec3d& p : f.positions) centre += p[0] * p[0] + p[1] * p[1] + p[2] * p[2] < 0.05 * 0.05 ? 1 : 0;
  EXPECT_GT(centre, 100u);
  // The SPEC formula without the floor: cell centres almost never hit a 1e-4 m thick disk.
  o.sigma_floor_cells = 0;
  const FillResult bare = fill_gaussians(g, all_of(g), o);
  print("thin surface, no floor", bare);
  EXPECT_LT(bare.volume, 0.2 * ball(R));
}

TEST(Fill, DeterministicForASeed) {
  LatticeBall b;
  b.rout = 0.15;
  const GaussianCloud g = b.cloud();
  FillOptions o = sphere_options(b);
  const FillResult a = fill_gaussians(g, all_of(g), o), c = fill_gaussians(g, all_of(g), o);
  EXPECT_EQ(a.positions, c.positions);
  EXPECT_EQ(a.inside_cells, c.inside_cells);
  o.seed = 2;
  const FillResult d = fill_gaussians(g, all_of(g), o);
  EXPECT_NE(a.positions, d.positions);
  EXPECT_EQ(a.inside_cells, d.inside_cells);
  // The order of the selected indices does not matter either (integer field accumulation).
  std::vector<std::uint32_t> rev = all_of(g);
  std::reverse(rev.begin(), rev.end());
  o.seed = 1;
  EXPECT_EQ(fill_gaussians(g, rev, o).positions, a.positions);
}

TEST(Fill, HugeGaussianIsClampedAndBounded) {
  LatticeBall b;
  b.rout = 0.15;
  GaussianCloud g = b.cloud();
  const std::size_t n = g.count;
  FillOptions o = sphere_options(b);
  const FillResult ref = fill_gaussians(g, all_of(g), o);
  add_gaussian(g, b.c, {1e3, 1e3, 1e3}, {1, 0, 0, 0}, 0.9);  // scale 1 km, centred in the object
  const auto t0 = std::chrono::steady_clock::now();
  const FillResult f = fill_gaussians(g, all_of(g), o);
  const double t = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  print("huge gaussian", f);
  EXPECT_EQ(f.clamped, 1u);
  const long long box = 9 * 9 * 9;  // (2 * max_radius_cells + 1)^3
  EXPECT_LE(f.field_cell_updates, ref.field_cell_updates + box);
  EXPECT_LE(f.inside_cells, ref.inside_cells + static_cast<std::size_t>(box));
  EXPECT_EQ(f.grid_dims, ref.grid_dims);
  EXPECT_LT(t, 10 * ref.timings.total + 1.0);
  (void)n;
}

TEST(Fill, NonFiniteGaussiansAreSkippedAndCounted) {
  LatticeBall b;
  b.rout = 0.15;
  const GaussianCloud clean = b.cloud();
  GaussianCloud g = clean;
  const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
  for (int v = 0; v < 6; ++v) {
    add_gaussian(g, b.c, {0.01, 0.01, 0.01}, {1, 0, 0, 0}, 0.9);
    const std::size_t i = g.count - 1;
    switch (v) {
      case 0: g.xyz[3 * i] = nan; break;
      case 1: g.xyz[3 * i + 2] = 1e30f * 1e30f; break;  // inf
      case 2: g.scale[3 * i + 1] = nan; break;
      case 3: g.rot[4 * i + 2] = inf; break;
      case 4: g.opacity[i] = nan; break;
      default: g.scale[3 * i] = 5000.0f; break;  // exp overflows
    }
  }
  const FillOptions o = sphere_options(b);
  const FillResult ref = fill_gaussians(clean, all_of(clean), o);
  const FillResult f = fill_gaussians(g, all_of(g), o);
  EXPECT_EQ(f.non_finite, 6u);
  EXPECT_EQ(f.gaussians, clean.count + 6);
  EXPECT_EQ(f.positions, ref.positions);  // bit-identical: skipped entirely, bounds included
  EXPECT_EQ(f.inside_cells, ref.inside_cells);
  // Only broken Gaussians: an empty result, no throw.
  GaussianCloud broken;
  add_gaussian(broken, {0, 0, 0}, {0.01, 0.01, 0.01}, {1, 0, 0, 0}, 0.5);
  broken.xyz[0] = nan;
  const FillResult e = fill_gaussians(broken, all_of(broken), o);
  EXPECT_EQ(e.non_finite, 1u);
  EXPECT_TRUE(e.positions.empty());
  EXPECT_EQ(e.volume, 0.0);
}

TEST(Fill, GhostsFillToTheTargetSpacing) {
  LatticeBall b;
  b.rout = 0.15;
  const GaussianCloud g = b.cloud();
  FillOptions o = sphere_options(b);
  const FillResult plain = fill_gaussians(g, all_of(g), o);
  o.ghost_spacing = 0.3 * o.cell_size;
  const FillResult f = fill_gaussians(g, all_of(g), o);
  print("ghosts", f);
  ASSERT_GT(f.ghost_count, f.real_count);  // (0.5 / 0.3)^3 = 4.6x the density
  EXPECT_EQ(f.positions.size(), f.real_count + f.ghost_count);
  EXPECT_EQ(f.real_count, plain.real_count);
  EXPECT_TRUE(std::equal(plain.positions.begin(), plain.positions.end(), f.positions.begin()));
  std::size_t flagged = 0;
  for (std::size_t p = 0; p < f.is_ghost.size(); ++p) {
    flagged += f.is_ghost[p];
    ASSERT_EQ(f.is_ghost[p], p >= f.real_count ? 1 : 0);
  }
  EXPECT_EQ(flagged, f.ghost_count);
  EXPECT_DOUBLE_EQ(f.particle_volume, f.volume / double(f.real_count + f.ghost_count));  // SPEC 2.2
  EXPECT_GE(min_pair_distance(f.positions, o.ghost_spacing), o.ghost_spacing * (1 - 1e-12));
  const double ratio = double(f.real_count + f.ghost_count) / double(f.real_count);
  EXPECT_GT(ratio, 0.85 * std::pow(0.5 / 0.3, 3));
}

TEST(Fill, BadOptionsAndHugeGrids) {
  LatticeBall b;
  b.rout = 0.1;
  GaussianCloud g = b.cloud();
  FillOptions o = sphere_options(b);
  FillOptions bad = o;
  bad.cell_size = 0;
  EXPECT_THROW(fill_gaussians(g, all_of(g), bad), std::invalid_argument);
  bad = o;
  bad.ghost_spacing = o.cell_size;  // not below the particle spacing
  EXPECT_THROW(fill_gaussians(g, all_of(g), bad), std::invalid_argument);
  EXPECT_THROW(fill_gaussians(g, {static_cast<std::uint32_t>(g.count)}, o), std::invalid_argument);
  EXPECT_TRUE(fill_gaussians(g, {}, o).positions.empty());
  // One stray Gaussian 10 km away makes the grid absurd: refused with a message, nothing allocated.
  add_gaussian(g, {1e4, 0, 0}, {0.01, 0.01, 0.01}, {1, 0, 0, 0}, 0.5);
  EXPECT_THROW(fill_gaussians(g, all_of(g), o), InputError);
}

TEST(Fill, RealCapturedDonut) {
  const GaussianCloud g = read_gaussian_ply(std::string(SPLATSIM_SHARED_DIR) + "/data/gs/gshairlod_donut_fused.ply");
  ASSERT_EQ(g.count, 45624u);
  FillOptions o;
  o.cell_size = 0.004;
  const Selection sel = Selection::box({0, 0, 0.04}, {0.3, 0.3, 0.2});
  const std::vector<std::uint32_t> idx = select_gaussians(g, sel);
  const FillResult f = fill_gaussians(g, idx, o);
  print("donut", f);
  EXPECT_EQ(idx.size(), g.count);
  // The donut is about 0.21 x 0.21 x 0.095 m: its filled volume is a good part of that box.
  const double box = 0.21 * 0.21 * 0.095;
  EXPECT_GT(f.volume, 0.2 * box);
  EXPECT_LT(f.volume, 1.0 * box);
  EXPECT_GT(f.real_count, 5 * f.inside_cells);
  EXPECT_GE(min_pair_distance(f.positions, f.spacing), f.spacing * (1 - 1e-12));
}

}  // namespace
