// XPBD against analytic answers (SPEC 5.3, issue 12): the static stretch of a hanging mass on a
// compliant distance constraint (alpha m g, whatever the iteration count and step; plain PBD's
// depends on both, exactly as k = w / (w + alpha~) per iteration predicts), the period of a rigid
// pendulum (complete elliptic integral), the dihedral bending gradient against finite
// differences, the fused (gradient-free) XPBD steps of bending and distance against the generic
// update, and the isometric bending matrix Q (Bergou et al. 2006): zero energy and gradient under
// rigid motions of its flat rest stencil, the energy of a fold, its gradient by finite differences.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <utility>

#include "solvers/xpbd/xpbd_solver.hpp"

namespace splatsim {
namespace {

constexpr double kG = 9.81;
constexpr double kPi = 3.14159265358979323846;

Domain big_domain() {
  Domain d;
  d.min = {-3, -3, -3};
  d.max = {3, 3, 3};
  return d;
}

// A kinematic anchor at the origin and a mass m hanging below it on one distance constraint.
XpbdModel hanging_mass(double rest, double mass, double alpha) {
  XpbdModel m;
  m.objects.push_back(XpbdObject{"link"});
  m.add_particle({0, 0, 0}, {0, 0, 0}, 0, 1e-3);
  m.add_particle({0, 0, -rest}, {0, 0, 0}, mass, 1e-3);
  m.add_constraint("distance", {0, 1}, {rest}, alpha, 0);
  m.objects[0].end = 2;
  return m;
}

// Stretch |x1 - x0| - rest after `seconds`, World substeps of dt.
double settled_stretch(const XpbdSettings& s, double dt, double seconds, double rest, double mass, double alpha) {
  XpbdSolver solver(s, {0, 0, -kG}, big_domain(), hanging_mass(rest, mass, alpha));
  StepContext ctx;
  ctx.dt = dt;
  const int steps = static_cast<int>(std::lround(seconds / dt));
  for (int k = 0; k < steps; ++k) {
    ctx.t = k * dt;
    ctx.step = k;
    solver.project(ctx);
  }
  const std::vector<Vec3d> x = solver.positions();
  const double d = std::sqrt(std::pow(x[1][0] - x[0][0], 2) + std::pow(x[1][1] - x[0][1], 2) + std::pow(x[1][2] - x[0][2], 2));
  return d - rest;
}

TEST(XpbdHangingMass, StaticStretchIsAlphaMgForAnyIterationsAndStep) {
  const double rest = 0.5, mass = 2.0, alpha = 5e-4;  // alpha m g = 9.81 mm
  const double expected = alpha * mass * kG;
  struct Case {
    int substeps, iterations;
    double dt;
  };
  for (const Case c : {Case{1, 1, 1e-3}, Case{20, 1, 1e-2}, Case{5, 10, 1e-2}, Case{1, 20, 4e-3}, Case{50, 1, 1.0 / 30}}) {
    XpbdSettings s;
    s.substeps = c.substeps;
    s.iterations = c.iterations;
    s.damping = 40;  // 1/s, near critical for sqrt(1/(alpha m)) = 22 rad/s: settles within 1 s; leaves the rest state alone
    const double stretch = settled_stretch(s, c.dt, 1.0, rest, mass, alpha);
    EXPECT_NEAR(stretch, expected, 0.01 * expected)
        << "substeps " << c.substeps << ", iterations " << c.iterations << ", dt " << c.dt;
    std::printf("substeps %d iterations %d dt %.4f: stretch %.6e m (alpha m g %.6e, error %.1e)\n", c.substeps,
                c.iterations, c.dt, stretch, expected, (stretch - expected) / expected);
  }
}

TEST(XpbdHangingMass, PlainPbdStretchDependsOnIterationsAsAStiffnessPerIteration) {
  const double rest = 0.5, mass = 2.0, alpha = 5e-4;
  const double h = 1e-3;
  double stretch[2] = {0, 0};
  const int iters[2] = {1, 10};
  for (int k = 0; k < 2; ++k) {
    XpbdSettings s;
    s.pbd = true;
    s.substeps = 1;
    s.iterations = iters[k];
    s.damping = 40;
    stretch[k] = settled_stretch(s, h, 1.0, rest, mass, alpha);
    // Rest state of PBD: s = (s + g h^2) q with q = (1 - k)^n, k = w / (w + alpha / h^2).
    const double w = 1 / mass, kk = w / (w + alpha / (h * h));
    const double q = std::pow(1 - kk, iters[k]);
    const double predicted = kG * h * h * q / (1 - q);
    EXPECT_NEAR(stretch[k], predicted, 0.01 * predicted) << iters[k] << " iterations";
  }
  // 1 iteration: 9.81 mm like XPBD (k is XPBD's first step); 10 iterations: far stiffer.
  EXPECT_GT(stretch[0] / stretch[1], 5.0);
}

// Complete elliptic integral of the first kind K(k) by the arithmetic-geometric mean.
double elliptic_k(double k) {
  double a = 1, b = std::sqrt(1 - k * k);
  for (int i = 0; i < 40; ++i) {
    const double an = 0.5 * (a + b);
    b = std::sqrt(a * b);
    a = an;
  }
  return kPi / (2 * a);
}

// The period between the first two upward crossings of x = 0 (linear interpolation between
// World steps of 2 ms), with XPBD substeps of h = 2 ms / substeps.
double pendulum_period(double theta0_deg, int substeps) {
  const double L = 1, th = theta0_deg * kPi / 180;
  XpbdModel m;
  m.objects.push_back(XpbdObject{"pendulum"});
  m.add_particle({0, 0, 0}, {0, 0, 0}, 0, 1e-3);
  m.add_particle({L * std::sin(th), 0, -L * std::cos(th)}, {0, 0, 0}, 1.0, 1e-3);
  m.add_constraint("distance", {0, 1}, {L}, 0.0, 0);
  m.objects[0].end = 2;
  XpbdSettings s;
  s.substeps = substeps;
  XpbdSolver solver(s, {0, 0, -kG}, big_domain(), std::move(m));
  StepContext ctx;
  ctx.dt = 2e-3;
  double prev_x = solver.positions()[1][0];
  std::vector<double> crossings;
  for (int k = 0; k < 4000 && crossings.size() < 2; ++k) {
    ctx.t = k * ctx.dt;
    solver.project(ctx);
    const double x = solver.positions()[1][0];
    if (prev_x < 0 && x >= 0) crossings.push_back(ctx.t + ctx.dt * (-prev_x) / (x - prev_x));
    prev_x = x;
  }
  EXPECT_EQ(crossings.size(), 2u);
  return crossings.size() == 2 ? crossings[1] - crossings[0] : 0;
}

// T = 2 K(sin(theta0 / 2)) / pi T0. The projection's period error is first order in h (at 90
// degrees: -3.6e-3 with h = 2e-4 s, -9.2e-4 with h = 5e-5 s), so 90 degrees takes h = 1e-4 s.
void expect_period(double deg, int substeps) {
  const double T0 = 2 * kPi * std::sqrt(1.0 / kG);
  const double exact = 2 * elliptic_k(std::sin(0.5 * deg * kPi / 180)) / kPi * T0;
  const double T = pendulum_period(deg, substeps);
  EXPECT_NEAR(T, exact, 0.005 * exact) << deg << " degrees";
  std::printf("pendulum %.0f deg, h = %.1e s: period %.6f s, exact %.6f s, error %.2e\n", deg, 2e-3 / substeps, T, exact,
              (T - exact) / exact);
}

TEST(XpbdPendulum, RigidPeriodMatchesTheEllipticIntegralAt10Degrees) { expect_period(10, 10); }
TEST(XpbdPendulum, RigidPeriodMatchesTheEllipticIntegralAt90Degrees) { expect_period(90, 20); }

TEST(XpbdPendulum, RigidLinkKeepsItsLength) {
  XpbdModel m;
  m.objects.push_back(XpbdObject{"pendulum"});
  m.add_particle({0, 0, 0}, {0, 0, 0}, 0, 1e-3);
  m.add_particle({1, 0, 0}, {0, 0, 0}, 1.0, 1e-3);
  m.add_constraint("distance", {0, 1}, {1.0}, 0.0, 0);
  m.objects[0].end = 2;
  XpbdSettings s;
  s.substeps = 10;
  XpbdSolver solver(s, {0, 0, -kG}, big_domain(), std::move(m));
  StepContext ctx;
  ctx.dt = 1e-3;
  double worst = 0;
  for (int k = 0; k < 300; ++k) {
    solver.project(ctx);
    const Vec3d p = solver.positions()[1];
    worst = std::max(worst, std::fabs(std::sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]) - 1));
  }
  EXPECT_LT(worst, 1e-12);  // one constraint, alpha = 0: projected exactly every substep
}

TEST(XpbdBending, DihedralGradientMatchesFiniteDifferencesAndSumsToZero) {
  Vec3<double> p[4] = {vec3(0.3, 1.0, 0.2), vec3(0.6, -0.9, 0.5), vec3(0.0, 0.05, 0.0), vec3(1.1, 0.0, -0.1)};
  Vec3<double> g[4];
  bool ok = false;
  const double theta = xpbd::DihedralBending::angle<double>(p, g, ok);
  ASSERT_TRUE(ok);
  EXPECT_GT(std::fabs(theta), 0.3);  // a clearly bent configuration
  const double eps = 1e-6;
  for (int k = 0; k < 4; ++k)
    for (int a = 0; a < 3; ++a) {
      Vec3<double> q[4] = {p[0], p[1], p[2], p[3]};
      q[k][a] += eps;
      const double up = xpbd::DihedralBending::angle<double>(q, nullptr, ok);
      q[k][a] -= 2 * eps;
      const double down = xpbd::DihedralBending::angle<double>(q, nullptr, ok);
      EXPECT_NEAR(g[k][a], (up - down) / (2 * eps), 1e-7) << "particle " << k << " axis " << a;
    }
  for (int a = 0; a < 3; ++a) EXPECT_NEAR(g[0][a] + g[1][a] + g[2][a] + g[3][a], 0, 1e-12);
  // Flat: angle 0, and folding the wings the same way about the edge gives opposite signs of theta's change.
  Vec3<double> flat[4] = {vec3(0.5, 1.0, 0.0), vec3(0.5, -1.0, 0.0), vec3(0.0, 0.0, 0.0), vec3(1.0, 0.0, 0.0)};
  EXPECT_NEAR(xpbd::DihedralBending::angle<double>(flat, nullptr, ok), 0, 1e-15);
}

TEST(XpbdBending, DeviceAtan2MatchesTheLibraryToRoundOff) {
  double worst = 0;
  unsigned state = 12345u;
  auto next = [&] {
    state = state * 1664525u + 1013904223u;
    return (state >> 8) / double(1u << 24) * 2 - 1;  // in [-1, 1)
  };
  for (int i = 0; i < 200000; ++i) {
    const double y = next() * std::pow(10.0, 3 * next()), x = next() * std::pow(10.0, 3 * next());
    worst = std::max(worst, std::fabs(xpbd::detail::atan2(y, x) - std::atan2(y, x)));
    const double small = 0.12 * next() * x;  // |y / x| < 0.12: the Taylor branch and its edge
    worst = std::max(worst, std::fabs(xpbd::detail::atan2(small, x) - std::atan2(small, x)));
  }
  for (double y : {0.0, 1.0, -1.0})
    for (double x : {0.0, 1.0, -1.0}) worst = std::max(worst, std::fabs(xpbd::detail::atan2(y, x) - std::atan2(y, x)));
  EXPECT_LT(worst, 1e-15);
}

// C::step (no gradients formed) against dlambda = (-C - at lambda) / (sum w |g|^2 + at),
// dx_k = w_k dlambda g_k from evaluate's gradients, on random configurations (for bending: bent,
// folded and nearly flat pairs), kinematic particles, with and without compliance and lambda.
// Returns the worst relative difference of dlambda and of dx (relative to the largest correction).
template <class C>
std::pair<double, double> fused_step_error(const double* prm_of_theta(double, double*)) {
  unsigned state = 777u;
  auto next = [&] {
    state = state * 1664525u + 1013904223u;
    return (state >> 8) / double(1u << 24) * 2 - 1;  // in [-1, 1)
  };
  double worst_dl = 0, worst_dx = 0;
  for (int i = 0; i < 20000; ++i) {
    const double scale = std::pow(10.0, -3 + 2 * (next() + 1));  // 1 mm .. 10 m
    Vec3<double> p[C::arity];
    for (int k = 0; k < C::arity; ++k) p[k] = vec3(scale * next(), scale * next(), (i % 3 == 0 ? 1e-3 : 1.0) * scale * next());
    double prm[4];
    prm_of_theta(i % 4 == 0 ? 0.0 : 3 * next(), prm);
    if (C::num_params == 1) prm[0] *= scale;  // a rest length
    double w[C::arity];
    for (int k = 0; k < C::arity; ++k) w[k] = (i + k) % 5 == 0 ? 0.0 : 1 + next();
    const double at = i % 2 ? 0.0 : std::fabs(next()) * 1e3, lam = i % 2 ? 0.0 : 1e-3 * next();
    Vec3<double> g[C::arity], dx[C::arity];
    const double value = C::template evaluate<double>(p, prm, g);
    double den = at;
    for (int k = 0; k < C::arity; ++k) den += w[k] * dot(g[k], g[k]);
    if (!(den > 0)) continue;
    double dl = 0;
    EXPECT_TRUE(C::template step<double>(p, prm, w, at, lam, dl, dx));
    const double ref = (-value - at * lam) / den;
    worst_dl = std::max(worst_dl, std::fabs(dl - ref) / std::max(std::fabs(ref), 1e-300));
    double gmax = 1e-300;
    for (int k = 0; k < C::arity; ++k) gmax = std::max(gmax, std::sqrt(dot(g[k], g[k])) * w[k] * std::fabs(ref));
    for (int k = 0; k < C::arity; ++k)
      for (int a = 0; a < 3; ++a) worst_dx = std::max(worst_dx, std::fabs(dx[k][a] - w[k] * ref * g[k][a]) / gmax);
  }
  std::printf("fused %s step: worst relative difference dlambda %.2e, dx %.2e\n", C::name, worst_dl, worst_dx);
  return {worst_dl, worst_dx};
}

const double* cos_sin(double theta, double* prm) {
  prm[0] = std::cos(theta);
  prm[1] = std::sin(theta);
  return prm;
}
const double* rest_length(double theta, double* prm) {
  prm[0] = 0.5 + std::fabs(theta);  // times the scale
  return prm;
}

// Q = k k^T of an irregular flat rest stencil whose shape depends on theta (for fused_step_error).
const double* isometric_k(double theta, double* prm) {
  Vec3<double> rest[4] = {vec3(0.3 + 0.1 * theta, 0.9, 0.0), vec3(0.7 - 0.1 * theta, -1.1, 0.0), vec3(0.0, 0.0, 0.0),
                          vec3(1.0, 0.05, 0.0)};
  bool ok = false;
  xpbd::IsometricBending::coefficients<double>(rest, prm, ok);
  return prm;
}

TEST(XpbdBending, FusedStepsAreTheGenericXpbdUpdateToRoundOff) {
  const auto [iso_dl, iso_dx] = fused_step_error<xpbd::IsometricBending>(isometric_k);
  EXPECT_LT(iso_dl, 1e-13);
  EXPECT_LT(iso_dx, 1e-13);
  const auto [bend_dl, bend_dx] = fused_step_error<xpbd::DihedralBending>(cos_sin);
  EXPECT_LT(bend_dl, 1e-11);  // nearly flat wings (1e-3 thin) lose a few digits in both forms
  EXPECT_LT(bend_dx, 1e-11);
  const auto [dist_dl, dist_dx] = fused_step_error<xpbd::Distance>(rest_length);
  EXPECT_LT(dist_dl, 1e-13);
  EXPECT_LT(dist_dx, 1e-13);
}

TEST(XpbdBending, CompliantBendingHoldsAFoldedPairAtRestAngle) {
  // Two triangles folded to 60 degrees: the rest angle is kept while a small push is undone.
  XpbdModel m;
  m.objects.push_back(XpbdObject{"hinge"});
  const double c = std::cos(kPi / 3), s = std::sin(kPi / 3);
  m.add_particle({0.5, 1, 0}, {0, 0, 0}, 1, 1e-3);
  m.add_particle({0.5, -c, s}, {0, 0, 0}, 1, 1e-3);
  m.add_particle({0, 0, 0}, {0, 0, 0}, 0, 1e-3);
  m.add_particle({1, 0, 0}, {0, 0, 0}, 0, 1e-3);
  Vec3<double> p[4];
  for (int k = 0; k < 4; ++k) p[k] = vec3(m.x[size_t(k)][0], m.x[size_t(k)][1], m.x[size_t(k)][2]);
  bool ok = false;
  const double theta0 = xpbd::DihedralBending::angle<double>(p, nullptr, ok);
  EXPECT_NEAR(std::fabs(theta0), kPi / 3, 1e-12);
  m.add_constraint("bending", {0, 1, 2, 3}, {std::cos(theta0), std::sin(theta0)}, 0.0, 0);
  m.add_constraint("distance", {0, 2}, {std::sqrt(1.25)}, 0.0, 0);
  m.add_constraint("distance", {0, 3}, {std::sqrt(1.25)}, 0.0, 0);
  m.add_constraint("distance", {1, 2}, {std::sqrt(1.25)}, 0.0, 0);
  m.add_constraint("distance", {1, 3}, {std::sqrt(1.25)}, 0.0, 0);
  m.x[1][2] += 0.1;  // pushed off the rest angle
  m.objects[0].end = 4;
  XpbdSettings st;
  st.substeps = 20;
  st.damping = 5;
  XpbdSolver solver(st, {0, 0, 0}, big_domain(), std::move(m));
  StepContext ctx;
  ctx.dt = 1e-2;
  for (int k = 0; k < 300; ++k) solver.project(ctx);
  const std::vector<Vec3d> x = solver.positions();
  for (int k = 0; k < 4; ++k) p[k] = vec3(x[size_t(k)][0], x[size_t(k)][1], x[size_t(k)][2]);
  EXPECT_NEAR(xpbd::DihedralBending::angle<double>(p, nullptr, ok), theta0, 1e-6);
}

// An irregular flat stencil: wings A = p[0], B = p[1] on either side of the edge p[2] -> p[3].
void flat_stencil(Vec3<double>* p) {
  p[0] = vec3(0.35, 0.8, 0.0);
  p[1] = vec3(0.7, -1.2, 0.0);
  p[2] = vec3(0.0, 0.0, 0.0);
  p[3] = vec3(1.1, 0.1, 0.0);
}

// Q_ij = k_i k_j; E = 1/2 sum_ij Q_ij x_i . x_j and grad_i E = sum_j Q_ij x_j (PBD's form).
double q_energy(const double* k, const Vec3<double>* x, Vec3<double>* grad) {
  double e = 0;
  for (int i = 0; i < 4; ++i) {
    grad[i] = vec3(0.0, 0.0, 0.0);
    for (int j = 0; j < 4; ++j) {
      e += 0.5 * k[i] * k[j] * dot(x[i], x[j]);
      grad[i] = grad[i] + (k[i] * k[j]) * x[j];
    }
  }
  return e;
}

TEST(XpbdIsometricBending, FlatRestStencilMovedRigidlyHasZeroEnergyAndGradient) {
  Vec3<double> rest[4];
  flat_stencil(rest);
  double k[4];
  bool ok = false;
  xpbd::IsometricBending::coefficients<double>(rest, k, ok);
  ASSERT_TRUE(ok);
  double kmax = 0;
  for (double v : k) kmax = std::max(kmax, std::fabs(v));
  EXPECT_GT(kmax, 1.0);
  EXPECT_NEAR(k[0] + k[1] + k[2] + k[3], 0, 1e-14 * kmax);  // rows of Q sum to zero: translations are free
  // A rotation (about an oblique axis by 1.3 rad) and a translation.
  const double ax[3] = {0.48, -0.6, 0.64}, c = std::cos(1.3), s = std::sin(1.3);
  double R[3][3];
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) {
      const int e = 3 - a - b;  // the third axis for a != b
      const double skew = a == b ? 0.0 : ((a + 1) % 3 == b ? -1.0 : 1.0) * ax[e];
      R[a][b] = (a == b ? c : 0.0) + (1 - c) * ax[a] * ax[b] + s * skew;
    }
  Vec3<double> moved[4], g[4], gq[4];
  for (int i = 0; i < 4; ++i)
    for (int a = 0; a < 3; ++a)
      moved[i][a] = 2.5 * (a + 1) + R[a][0] * rest[i][0] + R[a][1] * rest[i][1] + R[a][2] * rest[i][2];
  for (const Vec3<double>* x : {rest, moved}) {
    const double e = q_energy(k, x, gq);
    EXPECT_NEAR(e, 0, 1e-12 * kmax * kmax * 100);  // |x| ~ 10 m: the round-off of x^T Q x formed from x directly
    const double C = xpbd::IsometricBending::evaluate<double>(x, k, g);
    EXPECT_LT(C, 1e-12 * kmax * 10);
    for (int i = 0; i < 4; ++i) EXPECT_LT(std::sqrt(dot(gq[i], gq[i])), 1e-12 * kmax * kmax * 10) << "particle " << i;
  }
}

TEST(XpbdIsometricBending, FoldEnergyIsTheQuadraticFormOfTheFoldAngle) {
  // Folding wing B about the edge by theta: C^2 = x^T Q x = 12 |e|^2 / (A0 + A1) sin^2(theta / 2)
  // (v = |e| (dA + dB), dA, dB the unit perpendiculars from the wings to the edge).
  Vec3<double> rest[4];
  flat_stencil(rest);
  double k[4];
  bool ok = false;
  xpbd::IsometricBending::coefficients<double>(rest, k, ok);
  ASSERT_TRUE(ok);
  const Vec3<double> e = rest[3] - rest[2];
  const double le = std::sqrt(dot(e, e));
  const Vec3<double> t = (1 / le) * e;
  const Vec3<double> na = cross(e, rest[0] - rest[2]), nb = cross(e, rest[1] - rest[2]);
  const double area = 0.5 * (std::sqrt(dot(na, na)) + std::sqrt(dot(nb, nb)));
  double worst = 0;
  for (double theta : {1e-3, 0.1, 0.5, 1.0, 2.0, 3.0}) {
    // Rodrigues rotation of wing B about the edge's line.
    const Vec3<double> r = rest[1] - rest[2];
    const Vec3<double> rot = std::cos(theta) * r + std::sin(theta) * cross(t, r) + ((1 - std::cos(theta)) * dot(t, r)) * t;
    Vec3<double> x[4] = {rest[0], rest[2] + rot, rest[2], rest[3]}, g[4], gq[4];
    const double expected = 12 * le * le / area * std::sin(0.5 * theta) * std::sin(0.5 * theta);
    const double C = xpbd::IsometricBending::evaluate<double>(x, k, g);
    worst = std::max(worst, std::fabs(C * C - expected) / expected);
    EXPECT_NEAR(2 * q_energy(k, x, gq), expected, 1e-10 * expected + 1e-14) << "theta " << theta;  // PBD form: absolute round-off
  }
  std::printf("isometric fold: worst relative error of C^2 against 12 |e|^2 / A sin^2(theta/2): %.2e\n", worst);
  EXPECT_LT(worst, 1e-10);
}

TEST(XpbdIsometricBending, GradientMatchesFiniteDifferences) {
  Vec3<double> rest[4];
  flat_stencil(rest);
  double k[4];
  bool ok = false;
  xpbd::IsometricBending::coefficients<double>(rest, k, ok);
  ASSERT_TRUE(ok);
  // A bent, stretched and moved stencil.
  Vec3<double> p[4] = {vec3(0.4, 0.7, 0.3), vec3(0.6, -1.1, 0.45), vec3(0.05, -0.02, 0.0), vec3(1.0, 0.12, -0.1)};
  Vec3<double> g[4], gq[4], dummy[4];
  const double C = xpbd::IsometricBending::evaluate<double>(p, k, g);
  q_energy(k, p, gq);
  EXPECT_GT(C, 0.1);
  const double eps = 1e-6;
  double worst_c = 0, worst_e = 0;
  for (int i = 0; i < 4; ++i)
    for (int a = 0; a < 3; ++a) {
      Vec3<double> q[4] = {p[0], p[1], p[2], p[3]};
      q[i][a] += eps;
      const double cu = xpbd::IsometricBending::evaluate<double>(q, k, dummy), eu = q_energy(k, q, dummy);
      q[i][a] -= 2 * eps;
      const double cd = xpbd::IsometricBending::evaluate<double>(q, k, dummy), ed = q_energy(k, q, dummy);
      worst_c = std::max(worst_c, std::fabs(g[i][a] - (cu - cd) / (2 * eps)));
      worst_e = std::max(worst_e, std::fabs(gq[i][a] - (eu - ed) / (2 * eps)));
    }
  std::printf("isometric gradients against central differences: C %.2e, E = 1/2 x^T Q x %.2e\n", worst_c, worst_e);
  EXPECT_LT(worst_c, 1e-6);
  EXPECT_LT(worst_e, 1e-6);
  for (int a = 0; a < 3; ++a) EXPECT_NEAR(g[0][a] + g[1][a] + g[2][a] + g[3][a], 0, 1e-12);
}

}  // namespace
}  // namespace splatsim
