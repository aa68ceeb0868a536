// SdfSampler on the device: analytic SDFs against closed forms, exact normals against finite
// differences, a baked 64^3 sphere grid against the analytic sphere (interpolation error inside,
// the far-field rule outside), and rigid placement.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "geometry/sdf_factory.hpp"
#include "support/test_space.hpp"

using namespace splatsim;
using namespace splatsim::geometry;
using splatsim::test::TestDevice;
using splatsim::test::TestExecSpace;

namespace {
using Sampler = SdfSampler<double, TestDevice>;
using Points = Kokkos::View<double* [3], TestDevice>;

struct Result {
  std::vector<double> d;
  std::vector<double> n;   // 3 per point: distance_normal's normal
  std::vector<double> dn;  // distance_normal's distance
  std::vector<double> g;   // 3 per point: distance_gradient
};

// Evaluate distance, distance_normal and distance_gradient at the points on the device.
Result evaluate(const Sampler& s, const std::vector<double>& pts) {
  const int n = static_cast<int>(pts.size() / 3);
  Points x("x", n), nrm("n", n), grad("g", n);
  Kokkos::View<double*, TestDevice> d("d", n), dn("dn", n);
  auto hx = Kokkos::create_mirror_view(x);
  for (int i = 0; i < n; ++i)
    for (int a = 0; a < 3; ++a) hx(i, a) = pts[3 * i + a];
  Kokkos::deep_copy(x, hx);
  Kokkos::parallel_for(
      "eval", Kokkos::RangePolicy<TestExecSpace>(0, n), KOKKOS_LAMBDA(const int i) {
        const double p[3] = {x(i, 0), x(i, 1), x(i, 2)};
        double nn[3], gg[3];
        d(i) = s.distance(p);
        dn(i) = s.distance_normal(p, nn);
        s.distance_gradient(p, gg);
        for (int a = 0; a < 3; ++a) {
          nrm(i, a) = nn[a];
          grad(i, a) = gg[a];
        }
      });
  Kokkos::fence();
  auto hd = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), d);
  auto hdn = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), dn);
  auto hn = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), nrm);
  auto hg = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), grad);
  Result r;
  for (int i = 0; i < n; ++i) {
    r.d.push_back(hd(i));
    r.dn.push_back(hdn(i));
    for (int a = 0; a < 3; ++a) {
      r.n.push_back(hn(i, a));
      r.g.push_back(hg(i, a));
    }
  }
  return r;
}

std::vector<double> random_points(int n, double half, std::uint32_t seed, double cx = 0, double cy = 0,
                                  double cz = 0) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-half, half);
  std::vector<double> p;
  const double c[3] = {cx, cy, cz};
  for (int i = 0; i < 3 * n; ++i) p.push_back(c[i % 3] + u(rng));
  return p;
}

// Closed-form references (independent formulas: closest points, not the sampler's expressions).
double ref_box(const double p[3], const double b[3]) {
  double out2 = 0;
  bool inside = true;
  for (int a = 0; a < 3; ++a) {
    const double c = std::clamp(p[a], -b[a], b[a]);
    out2 += (p[a] - c) * (p[a] - c);
    if (std::fabs(p[a]) > b[a]) inside = false;
  }
  if (!inside) return std::sqrt(out2);
  double m = 1e300;
  for (int a = 0; a < 3; ++a) m = std::min(m, b[a] - std::fabs(p[a]));
  return -m;
}
double ref_capsule(const double p[3], double r, double h) {
  const double cz = std::clamp(p[2], -h, h);
  return std::sqrt(p[0] * p[0] + p[1] * p[1] + (p[2] - cz) * (p[2] - cz)) - r;
}
double ref_cylinder(const double p[3], double r, double h) {
  const double rxy = std::hypot(p[0], p[1]);
  if (rxy <= r && std::fabs(p[2]) <= h) return -std::min(r - rxy, h - std::fabs(p[2]));
  return std::hypot(std::max(rxy - r, 0.0), std::max(std::fabs(p[2]) - h, 0.0));
}

struct Case {
  const char* name;
  SdfShape<double> shape;
};

// Distance to the kink set of each shape (where the SDF is not differentiable), for skipping
// finite-difference checks there.
double kink_distance(const SdfShape<double>& s, const double p[3]) {
  switch (s.kind) {
    case SdfKind::Plane: return 1e300;
    case SdfKind::Sphere: return std::sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]);
    case SdfKind::Box: {
      double q[3];
      for (int a = 0; a < 3; ++a) q[a] = std::fabs(p[a]) - s.a[a];
      if (q[0] > 0 || q[1] > 0 || q[2] > 0) return std::min({std::fabs(p[0]), std::fabs(p[1]), std::fabs(p[2])}) + 1;
      std::sort(q, q + 3);
      return std::min(q[2] - q[1], std::min({std::fabs(p[0]), std::fabs(p[1]), std::fabs(p[2])}));
    }
    case SdfKind::Capsule: return std::hypot(p[0], p[1]);
    case SdfKind::Cylinder: {
      const double rxy = std::hypot(p[0], p[1]);
      const double dr = rxy - s.a[0], dz = std::fabs(p[2]) - s.a[1];
      double k = std::min(rxy, std::fabs(p[2]));
      if (dr <= 0 && dz <= 0) k = std::min(k, std::fabs(dr - dz));
      return k;
    }
    default: return 0;
  }
}

double reference(const SdfShape<double>& s, const double p[3]) {
  switch (s.kind) {
    case SdfKind::Plane: return s.a[0] * p[0] + s.a[1] * p[1] + s.a[2] * p[2];
    case SdfKind::Sphere: return std::sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]) - s.a[0];
    case SdfKind::Box: return ref_box(p, s.a);
    case SdfKind::Capsule: return ref_capsule(p, s.a[0], s.a[1]);
    case SdfKind::Cylinder: return ref_cylinder(p, s.a[0], s.a[1]);
    default: return 0;
  }
}
}  // namespace

TEST(SdfSampler, AnalyticMatchesClosedFormAndFiniteDifferenceNormals) {
  const Case cases[] = {{"plane", sdf_plane(0.3, -0.4, 0.8)},
                        {"box", sdf_box(0.3, 0.5, 0.2)},
                        {"sphere", sdf_sphere(0.4)},
                        {"capsule", sdf_capsule(0.25, 0.4)},
                        {"cylinder", sdf_cylinder(0.35, 0.3)}};
  const int n = 4000;
  const double h = 1e-6;
  for (const Case& c : cases) {
    const Sampler s = make_sdf_sampler<double, TestDevice>(c.shape);
    const std::vector<double> pts = random_points(n, 1.0, 7);
    // Finite-difference stencil: 6 points per query point.
    std::vector<double> fd_pts;
    for (int i = 0; i < n; ++i)
      for (int a = 0; a < 3; ++a)
        for (int sgn = -1; sgn <= 1; sgn += 2) {
          for (int b = 0; b < 3; ++b) fd_pts.push_back(pts[3 * i + b] + (a == b ? sgn * h : 0.0));
        }
    const Result r = evaluate(s, pts);
    const Result f = evaluate(s, fd_pts);
    double max_derr = 0, max_unit = 0, max_fd = 0, max_dn = 0;
    int checked = 0;
    for (int i = 0; i < n; ++i) {
      const double* p = &pts[3 * i];
      max_derr = std::max(max_derr, std::fabs(r.d[i] - reference(c.shape, p)));
      max_dn = std::max(max_dn, std::fabs(r.d[i] - r.dn[i]));
      const double len = std::sqrt(r.n[3 * i] * r.n[3 * i] + r.n[3 * i + 1] * r.n[3 * i + 1] +
                                   r.n[3 * i + 2] * r.n[3 * i + 2]);
      max_unit = std::max(max_unit, std::fabs(len - 1));
      if (kink_distance(c.shape, p) < 1e-4) continue;
      ++checked;
      for (int a = 0; a < 3; ++a) {
        const double fd = (f.d[6 * i + 2 * a + 1] - f.d[6 * i + 2 * a]) / (2 * h);
        max_fd = std::max(max_fd, std::fabs(fd - r.n[3 * i + a]));
      }
    }
    std::printf("%-8s max |d - closed form| %.2e, max ||n|-1| %.2e, max |n - FD grad| %.2e (%d pts)\n", c.name,
                max_derr, max_unit, max_fd, checked);
    EXPECT_LT(max_derr, 1e-14) << c.name;
    EXPECT_EQ(max_dn, 0.0) << c.name;
    EXPECT_LT(max_unit, 1e-14) << c.name;
    EXPECT_LT(max_fd, 1e-6) << c.name;
    EXPECT_GT(checked, n * 9 / 10) << c.name;
  }
}

TEST(SdfSampler, DegeneratePointsGiveUnitNormals) {
  // Centre of a sphere, the axis of a capsule/cylinder, the centre of a box: still unit normals.
  const SdfShape<double> shapes[] = {sdf_sphere(0.4), sdf_capsule(0.2, 0.3), sdf_cylinder(0.2, 0.3),
                                     sdf_box(0.2, 0.2, 0.2)};
  for (const auto& sh : shapes) {
    const Result r = evaluate(make_sdf_sampler<double, TestDevice>(sh), {0, 0, 0, 0, 0, 0.1});
    for (int i = 0; i < 2; ++i) {
      const double len = std::sqrt(r.n[3 * i] * r.n[3 * i] + r.n[3 * i + 1] * r.n[3 * i + 1] +
                                   r.n[3 * i + 2] * r.n[3 * i + 2]);
      EXPECT_NEAR(len, 1.0, 1e-15);
      EXPECT_TRUE(std::isfinite(r.d[i]));
    }
  }
}

namespace {
// 64^3 grid on [-0.5, 0.5]^3 holding the analytic sphere of radius 0.3 (float), filled on the
// device from the analytic sampler.
constexpr double kR = 0.3;
SdfGrid<TestDevice> sphere_grid(int nodes, const double* centre = nullptr) {
  SdfGrid<TestDevice> g;
  g.dist = decltype(g.dist)("dist", nodes, nodes, nodes);
  for (int a = 0; a < 3; ++a) {
    g.n[a] = nodes;
    g.origin[a] = -0.5 + (centre ? centre[a] : 0.0);
  }
  g.dx = 1.0 / (nodes - 1);
  g.band = 0.2;
  SdfShape<double> sph = sdf_sphere(kR);
  if (centre) sph = sdf_translate(sph, centre[0], centre[1], centre[2]);
  const Sampler an = make_sdf_sampler<double, TestDevice>(sph);
  auto dist = g.dist;
  const double o[3] = {g.origin[0], g.origin[1], g.origin[2]};
  const double dx = g.dx;
  Kokkos::parallel_for(
      "fill", Kokkos::MDRangePolicy<TestExecSpace, Kokkos::Rank<3>>({0, 0, 0}, {nodes, nodes, nodes}),
      KOKKOS_LAMBDA(const int i, const int j, const int k) {
        const double p[3] = {o[0] + i * dx, o[1] + j * dx, o[2] + k * dx};
        dist(i, j, k) = static_cast<float>(an.distance(p));
      });
  Kokkos::fence();
  return g;
}
}  // namespace

TEST(SdfSampler, GridSphereMatchesAnalyticInside) {
  const SdfGrid<TestDevice> g = sphere_grid(64);
  const Sampler s = make_sdf_sampler<double, TestDevice>(g);
  const double dx = g.dx;
  std::vector<double> pts;
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-0.5, 0.5);
  while (pts.size() < 3 * 20000) {
    const double p[3] = {u(rng), u(rng), u(rng)};
    if (std::sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]) < 0.1) continue;  // the cone point at the centre
    pts.insert(pts.end(), p, p + 3);
  }
  const Result r = evaluate(s, pts);
  double max_ratio = 0, max_err = 0, max_err_shell = 0, max_unit = 0, max_glen_shell = 0, max_nerr_shell = 0,
         max_glen_ratio = 0, max_nerr_ratio = 0;
  for (size_t i = 0; i < r.d.size(); ++i) {
    const double* p = &pts[3 * i];
    const double len = std::sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]);
    const double err = std::fabs(r.d[i] - (len - kR));
    // Trilinear error bound for |x| - R: dx^2/8 * sum of |f_aa| <= dx^2 / (4 (|x| - sqrt3 dx)).
    const double bound = dx * dx / (4 * (len - std::sqrt(3.0) * dx)) + 1e-6;  // + float storage
    max_ratio = std::max(max_ratio, err / bound);
    max_err = std::max(max_err, err);
    const double* nn = &r.n[3 * i];
    const double* gg = &r.g[3 * i];
    max_unit = std::max(max_unit, std::fabs(std::sqrt(nn[0] * nn[0] + nn[1] * nn[1] + nn[2] * nn[2]) - 1));
    const double glen = std::sqrt(gg[0] * gg[0] + gg[1] * gg[1] + gg[2] * gg[2]);
    const double nerr = std::sqrt(std::pow(nn[0] - p[0] / len, 2) + std::pow(nn[1] - p[1] / len, 2) +
                                  std::pow(nn[2] - p[2] / len, 2));
    // The gradient's length and direction errors scale as (dx / |x|)^2 (curvature of the level
    // sets over one cell).
    const double s2 = (dx / (len - 2 * dx)) * (dx / (len - 2 * dx));  // the stencil reaches 2 dx closer
    // (One-sided differences in the last cell of the box are first order: skipped here.)
    const double edge = 0.5 - std::max({std::fabs(p[0]), std::fabs(p[1]), std::fabs(p[2])});
    if (edge > 2 * dx) {
      max_glen_ratio = std::max(max_glen_ratio, std::fabs(glen - 1) / s2);
      max_nerr_ratio = std::max(max_nerr_ratio, nerr / s2);
    }
    if (std::fabs(len - kR) < 2 * dx) {  // the surface shell
      max_err_shell = std::max(max_err_shell, err);
      max_glen_shell = std::max(max_glen_shell, std::fabs(glen - 1));
      max_nerr_shell = std::max(max_nerr_shell, nerr);
    }
  }
  std::printf("grid 64^3 dx %.4f (dx^2 %.2e): max |d - analytic| %.2e (max err/bound %.3f), surface shell %.2e\n",
              dx, dx * dx, max_err, max_ratio, max_err_shell);
  std::printf("  normals: max ||n|-1| %.2e; surface shell: max ||grad|-1| %.2e, max |n - x/|x|| %.2e; "
              "max over |x|>=0.1, 2dx inside the box, of ||grad|-1|/(dx/(|x|-2dx))^2 %.3f, |n - x/|x||/(dx/(|x|-2dx))^2 %.3f\n",
              max_unit, max_glen_shell, max_nerr_shell, max_glen_ratio, max_nerr_ratio);
  EXPECT_LT(max_ratio, 1.0);
  EXPECT_LT(max_err_shell, dx * dx);
  EXPECT_LT(max_unit, 1e-12);
  EXPECT_LT(max_nerr_shell, 1e-3);
  EXPECT_LT(max_glen_shell, 2.5e-3);
  EXPECT_LT(max_glen_ratio, 1.5);
  EXPECT_LT(max_nerr_ratio, 1.0);
}

TEST(SdfSampler, GridGradientIsContinuousAcrossCellFaces) {
  // Central differences of the interpolant are continuous; the raw trilinear derivative is not.
  const SdfGrid<TestDevice> g = sphere_grid(64);
  const Sampler s = make_sdf_sampler<double, TestDevice>(g);
  std::vector<double> pts;
  const double eps = 1e-9;
  for (int i = 5; i < 58; i += 4) {
    const double xf = g.origin[0] + i * g.dx;  // a cell face at x = xf
    for (double sgn : {-1.0, 1.0}) {
      const double p[3] = {xf + sgn * eps, 0.11 + 0.003 * i, -0.07};
      pts.insert(pts.end(), p, p + 3);
    }
  }
  const Result r = evaluate(s, pts);
  double jump = 0;
  for (size_t i = 0; i + 1 < r.d.size(); i += 2)
    for (int a = 0; a < 3; ++a) jump = std::max(jump, std::fabs(r.g[3 * i + a] - r.g[3 * (i + 1) + a]));
  std::printf("max gradient jump across cell faces: %.2e\n", jump);
  EXPECT_LT(jump, 1e-6);
}

TEST(SdfSampler, GridFarFieldIsConsistentAndNeverGarbage) {
  const SdfGrid<TestDevice> g = sphere_grid(64);
  const Sampler s = make_sdf_sampler<double, TestDevice>(g);
  const double lo = -0.5, hi = 0.5, dx = g.dx;
  std::vector<double> pts = random_points(5000, 3.0, 21);
  // Far away in every direction, up to 1e6 m.
  for (double r : {10.0, 1e3, 1e6})
    for (int a = 0; a < 3; ++a)
      for (double sgn : {-1.0, 1.0}) {
        double p[3] = {0.1 * r, -0.2 * r, 0.05 * r};
        p[a] = sgn * r;
        pts.insert(pts.end(), p, p + 3);
      }
  // The clamped points (inside the box) and the queries.
  std::vector<double> clamped;
  for (double v : pts) clamped.push_back(std::clamp(v, lo, hi));
  const Result r = evaluate(s, pts);
  const Result rc = evaluate(s, clamped);
  double max_rule = 0, min_margin = 1e300, max_nerr = 0;
  int outside = 0;
  for (size_t i = 0; i < r.d.size(); ++i) {
    const double* p = &pts[3 * i];
    const double* c = &clamped[3 * i];
    const double e = std::sqrt((p[0] - c[0]) * (p[0] - c[0]) + (p[1] - c[1]) * (p[1] - c[1]) +
                               (p[2] - c[2]) * (p[2] - c[2]));
    ASSERT_TRUE(std::isfinite(r.d[i])) << i;
    for (int a = 0; a < 3; ++a) ASSERT_TRUE(std::isfinite(r.n[3 * i + a])) << i;
    if (e == 0) continue;
    ++outside;
    const double rule = rc.d[i] + e;
    max_rule = std::max(max_rule, std::fabs(r.d[i] - rule) / std::max(1.0, rule));
    const double truth = std::sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]) - kR;
    min_margin = std::min(min_margin, r.d[i] - (truth - dx));
    for (int a = 0; a < 3; ++a) max_nerr = std::max(max_nerr, std::fabs(r.n[3 * i + a] - (p[a] - c[a]) / e));
  }
  std::printf("far field: %d outside points, max rel |d - (clamped + box dist)| %.2e, min (d - (true - dx)) %.3e, "
              "max |n - box dir| %.2e\n",
              outside, max_rule, min_margin, max_nerr);
  EXPECT_GT(outside, 4000);
  EXPECT_LT(max_rule, 1e-12);
  EXPECT_GE(min_margin, 0.0);
  EXPECT_LT(max_nerr, 1e-12);
}

TEST(SdfSampler, NaNQueryDoesNotCrash) {
  const SdfGrid<TestDevice> g = sphere_grid(16);
  const Sampler s = make_sdf_sampler<double, TestDevice>(g);
  const double nan = std::nan("");
  const Result r = evaluate(s, {nan, 0, 0, 0, nan, 0});
  EXPECT_TRUE(std::isnan(r.d[0]));
  EXPECT_TRUE(std::isnan(r.d[1]));
}

TEST(SdfSampler, PlacementRotationAndTranslation) {
  // R = rotation about axis (1, 2, 3)/|.| by 0.7 rad (Rodrigues).
  double k[3] = {1, 2, 3};
  const double kl = std::sqrt(14.0);
  for (double& c : k) c /= kl;
  const double th = 0.7, cs = std::cos(th), sn = std::sin(th);
  const double K[3][3] = {{0, -k[2], k[1]}, {k[2], 0, -k[0]}, {-k[1], k[0], 0}};
  double R[3][3];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      double kk = 0;
      for (int m = 0; m < 3; ++m) kk += K[i][m] * K[m][j];
      R[i][j] = (i == j ? 1.0 : 0.0) + sn * K[i][j] + (1 - cs) * kk;
    }
  const double t[3] = {0.4, -1.2, 2.5};
  const std::vector<double> world = random_points(3000, 1.0, 5, t[0], t[1], t[2]);
  std::vector<double> body;
  for (size_t i = 0; i < world.size(); i += 3)
    for (int a = 0; a < 3; ++a) {
      double s = 0;
      for (int b = 0; b < 3; ++b) s += R[b][a] * (world[i + b] - t[b]);  // R^T (x - t)
      body.push_back(s);
    }
  // Analytic box and a baked sphere grid off-centre in its body frame.
  const double gc[3] = {0.1, -0.05, 0.02};
  const SdfGrid<TestDevice> grid = sphere_grid(32, gc);
  const SdfShape<double> box = sdf_box(0.3, 0.5, 0.2);
  const Sampler placed[2] = {make_sdf_sampler<double, TestDevice>(sdf_place(box, R, t)),
                             make_sdf_sampler<double, TestDevice>(grid, sdf_place(SdfShape<double>(), R, t))};
  const Sampler local[2] = {make_sdf_sampler<double, TestDevice>(box), make_sdf_sampler<double, TestDevice>(grid)};
  for (int c = 0; c < 2; ++c) {
    const Result rw = evaluate(placed[c], world);
    const Result rb = evaluate(local[c], body);
    double max_d = 0, max_n = 0;
    for (size_t i = 0; i < rw.d.size(); ++i) {
      max_d = std::max(max_d, std::fabs(rw.d[i] - rb.d[i]));
      for (int a = 0; a < 3; ++a) {
        double nb = 0;
        for (int b = 0; b < 3; ++b) nb += R[a][b] * rb.n[3 * i + b];  // R n_body
        max_n = std::max(max_n, std::fabs(rw.n[3 * i + a] - nb));
      }
    }
    std::printf("placement %s: max |d_world - d_body| %.2e, max |n_world - R n_body| %.2e\n", c ? "grid" : "box",
                max_d, max_n);
    EXPECT_LT(max_d, 1e-12);
    EXPECT_LT(max_n, 1e-9);
  }
}

TEST(SdfSampler, HostHelpersRejectBadInput) {
  EXPECT_THROW(sdf_plane(0.0, 0.0, 0.0), std::invalid_argument);
  EXPECT_THROW(sdf_sphere(-1.0), std::invalid_argument);
  SdfShape<double> gshape;
  gshape.kind = SdfKind::Grid;
  EXPECT_THROW((make_sdf_sampler<double, TestDevice>(gshape)), std::invalid_argument);
  SdfGrid<TestDevice> g;
  g.dist = decltype(g.dist)("d", 1, 4, 4);
  g.n[0] = 1; g.n[1] = g.n[2] = 4;
  g.dx = 0.1;
  EXPECT_THROW((make_sdf_sampler<double, TestDevice>(g)), std::invalid_argument);
}
