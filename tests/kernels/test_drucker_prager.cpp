// Sand (Drucker-Prager, Klar et al. 2016): a material point driven along a strain path stays on or
// inside the cone after every return, the return is idempotent, tension goes to the apex, the
// elastic region keeps the trial F bit for bit, the hardening state q grows by the plastic strain
// with phi(q) as in the paper, the volume correction recovers the volume lost at the apex, and
// tau = dPsi/dF F^T, and the stress project() stores for P2G is that of the F it returns. The cone
// is checked in Kirchhoff stress from stress_of(F), independently of the strain-space return.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "kernels/mpm/materials/drucker_prager.hpp"
#include "support/test_space.hpp"

using namespace splatsim;
using splatsim::test::TestExecSpace;
using DP = mpm::DruckerPrager;

namespace {
constexpr double kPi = 3.14159265358979323846;
constexpr double kE = 3.537e5, kNu = 0.3;
const double kMu = kE / (2 * (1 + kNu)), kLambda = kE * kNu / ((1 + kNu) * (1 - 2 * kNu));

// Key values in DP::keys order: E, nu, friction_angle, cohesion, h1, h2, h3, volume_correction.
DP::Params<double> make(double phi_deg, double cohesion = 0, double h1 = 0, double h2 = 0, double h3 = 0,
                        double beta = 1) {
  const double v[DP::num_keys] = {kE, kNu, phi_deg, cohesion, h1, h2, h3, beta};
  return DP::params<double>(v);
}
const DP::Params<double> kConst30 = make(30);
const DP::Params<double> kKlar = make(35, 0, 9, 0.2, 10);      // the paper's hardening sand
const DP::Params<double> kCohesive = make(30, 2000);          // c = 2 kPa
const double* const kNoState = nullptr;                       // energy_density reads no state

Mat3<double> rotation(double ax, double ay, double az, double angle) {
  const double n = std::sqrt(ax * ax + ay * ay + az * az);
  const double x = ax / n, y = ay / n, z = az / n, c = std::cos(angle), s = std::sin(angle), t = 1 - c;
  Mat3<double> R;
  R(0, 0) = t * x * x + c; R(0, 1) = t * x * y - s * z; R(0, 2) = t * x * z + s * y;
  R(1, 0) = t * x * y + s * z; R(1, 1) = t * y * y + c; R(1, 2) = t * y * z - s * x;
  R(2, 0) = t * x * z - s * y; R(2, 1) = t * y * z + s * x; R(2, 2) = t * z * z + c;
  return R;
}

double phi_of(const DP::Params<double>& p, double q) {  // the paper's law, independently, radians
  const double deg = p.h0 * 180 / kPi + (p.h1 * 180 / kPi * q - p.h3 * 180 / kPi) * std::exp(-p.h2 * q);
  return deg * kPi / 180;
}

// Drucker-Prager yield function in Kirchhoff stress (Pa): <= 0 on or inside the cone.
double yield(const DP::Params<double>& p, const Mat3<double>& F, double q) {
  const Mat3<double> tau = DP::stress_of(p, F);
  const double tr = trace(tau);
  const double dev = std::sqrt(std::max(0.0, ddot(tau, tau) - tr * tr / 3));
  const double phi = phi_of(p, q), sp = std::sin(phi);
  const double alpha = std::sqrt(2.0 / 3.0) * 2 * sp / (3 - sp);
  const double pt = p.cohesion > 0 ? p.cohesion * std::cos(phi) / sp : 0;
  return dev + alpha * (tr - 3 * pt);
}

double max_abs_diff(const Mat3<double>& a, const Mat3<double>& b) {
  double m = 0;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) m = std::max(m, std::abs(a(i, j) - b(i, j)));
  return m;
}

Mat3<double> diag_exp(double a, double b, double c) { return diag3(std::exp(a), std::exp(b), std::exp(c)); }
}  // namespace

TEST(DruckerPrager, StrainPathStaysOnOrInsideTheCone) {
  for (const DP::Params<double>* p : {&kConst30, &kKlar, &kCohesive}) {
    Mat3<double> F = identity3<double>();
    double state[8];
    DP::init_state(*p, state);
    int plastic = 0, apex = 0;
    for (int step = 0; step < 400; ++step) {
      // 0-199: compression 2e-4 per axis and simple shear 2e-3 per step; 200-399: expansion with shear.
      Mat3<double> L = zero3<double>();
      const double vol = step < 200 ? -2e-4 : 8e-4;
      L(0, 0) = L(1, 1) = L(2, 2) = vol;
      L(0, 1) = 2e-3;
      L(2, 0) = step < 200 ? 0.0 : -1e-3;
      const Mat3<double> trial = (identity3<double>() + L) * F;
      const double q_before = state[0];
      F = DP::project(*p, trial, state);
      plastic += max_abs_diff(F, trial) > 1e-12;
      const Svd3<double> d = svd3(F);
      apex += std::abs(std::log(d.s[0] * d.s[1] * d.s[2]) - 3 * DP::apex_strain(*p, phi_of(*p, q_before))) < 1e-12;
      // The cone of the friction angle the return used (the state's before this step).
      EXPECT_LE(yield(*p, F, q_before), 1e-9 * kE) << "step " << step;
      EXPECT_GE(state[0], q_before);  // q never decreases
      EXPECT_GT(det(F), 0.0);
      // P2G's kirchhoff() reads the stress project() stored: that of the returned F.
      EXPECT_LT(max_abs_diff(DP::kirchhoff(*p, F, state), DP::stress_of(*p, F)), 1e-9 * kE);
    }
    EXPECT_GT(plastic, 150);  // the path does yield (shear beyond the cone, then tension)
    EXPECT_GT(apex, 100);     // and the expansion reaches the apex
  }
}

TEST(DruckerPrager, ReturnIsIdempotent) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> uni(-1, 1);
  int cases[3] = {0, 0, 0};  // elastic, cone, apex
  for (const DP::Params<double>* p : {&kConst30, &kKlar, &kCohesive})
    for (int trial = 0; trial < 300; ++trial) {
      const Mat3<double> R1 = rotation(uni(rng), uni(rng), uni(rng) + 1e-3, kPi * uni(rng));
      const Mat3<double> R2 = rotation(uni(rng), uni(rng), uni(rng) + 1e-3, kPi * uni(rng));
      const double vol = 0.02 * uni(rng);
      const Mat3<double> F = R1 * diag_exp(vol + 0.03 * uni(rng), vol + 0.03 * uni(rng), vol + 0.03 * uni(rng)) *
                             transpose(R2);
      double s1[8] = {0.3 * (1 + uni(rng)), 0};
      const double q0 = s1[0];
      const Mat3<double> F1 = DP::project(*p, F, s1);
      const double dF = max_abs_diff(F1, F);
      cases[dF == 0 ? 0 : (std::abs(std::log(det(F1)) - 3 * DP::apex_strain(*p, phi_of(*p, q0))) < 1e-12 ? 2 : 1)]++;
      double s2[8] = {s1[0], s1[1]};
      const Mat3<double> F2 = DP::project(*p, F1, s2);
      EXPECT_LT(max_abs_diff(F2, F1), 1e-12) << "trial " << trial;
      EXPECT_LT(std::abs(s2[0] - s1[0]), 1e-12);
      EXPECT_LT(std::abs(s2[1] - s1[1]), 1e-12);
    }
  EXPECT_GT(cases[0], 50);
  EXPECT_GT(cases[1], 50);
  EXPECT_GT(cases[2], 50);
}

TEST(DruckerPrager, CohesionlessTensionReturnsToTheApex) {
  const Mat3<double> R1 = rotation(1, 2, 3, 0.7), R2 = rotation(-1, 0.5, 2, 1.9);
  const double e[3] = {std::log(1.1), std::log(1.05), std::log(0.99)};  // net expansion, one axis shortened
  const double tr = e[0] + e[1] + e[2];
  for (double beta : {1.0, 0.0, 0.5}) {
    const DP::Params<double> p = make(30, 0, 0, 0, 0, beta);
    double state[8] = {0, 0};
    const Mat3<double> F = DP::project(p, R1 * diag_exp(e[0], e[1], e[2]) * transpose(R2), state);
    // F_E = U V^T: a pure rotation, here R1 R2^T; no stress.
    EXPECT_LT(max_abs_diff(F, R1 * transpose(R2)), 1e-13);
    EXPECT_LT(frobenius(DP::kirchhoff(p, F, state)), 1e-8);
    EXPECT_NEAR(state[0], std::sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2]), 1e-14);  // q += |eps|
    EXPECT_NEAR(state[1], beta * tr, 1e-14);  // v_c stores the volume thrown away
  }
}

TEST(DruckerPrager, CohesiveTensionReturnsToTheShiftedApex) {
  // With cohesion the apex is the hydrostatic tension c cot(phi): tau = c cot(phi) I there.
  double state[8] = {0, 0};
  const Mat3<double> F = DP::project(kCohesive, rotation(0, 1, 1, 0.4) * diag_exp(0.05, 0.02, 0.01), state);
  const Mat3<double> tau = DP::kirchhoff(kCohesive, F, state);
  const double pt = 2000 / std::tan(30 * kPi / 180);
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) EXPECT_NEAR(tau(a, b), a == b ? pt : 0.0, 1e-9 * pt);
  // A small tension below c cot(phi) is elastic: the sand holds it.
  double s2[8] = {0, 0};
  const Mat3<double> small = diag_exp(1e-3, 0, 0);
  const Mat3<double> F2 = DP::project(kCohesive, small, s2);
  EXPECT_EQ(max_abs_diff(F2, small), 0.0);
}

TEST(DruckerPrager, InsideTheConeTheTrialIsKeptBitForBit) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> uni(-1, 1);
  for (int trial = 0; trial < 200; ++trial) {
    // Compression -0.03 in volume, deviatoric strain at most 0.01 < 1.06 * 0.03 (phi = 30, nu = 0.3).
    const double d[3] = {0.005 * uni(rng), 0.005 * uni(rng), 0.005 * uni(rng)};
    const double m = (d[0] + d[1] + d[2]) / 3;
    const Mat3<double> R1 = rotation(uni(rng), uni(rng), uni(rng) + 1e-3, kPi * uni(rng));
    const Mat3<double> R2 = rotation(uni(rng), uni(rng), uni(rng) + 1e-3, kPi * uni(rng));
    const Mat3<double> F = R1 * diag_exp(d[0] - m - 0.01, d[1] - m - 0.01, d[2] - m - 0.01) * transpose(R2);
    for (const DP::Params<double>* p : {&kConst30, &kKlar}) {
      double state[8] = {0.25, 0};
      const Mat3<double> out = DP::project(*p, F, state);
      EXPECT_EQ(max_abs_diff(out, F), 0.0);
      EXPECT_EQ(state[0], 0.25);
      EXPECT_EQ(state[1], 0.0);
      EXPECT_LT(yield(*p, F, 0.25), 0.0);
    }
  }
}

TEST(DruckerPrager, ConeReturnIsRadialKeepsVolumeAndLandsOnTheCone) {
  // Trial log strain: volume -0.03, deviatoric (0.04, -0.01, -0.03): outside the 30-degree cone.
  const double e[3] = {0.04 - 0.01, -0.01 - 0.01, -0.03 - 0.01};
  const Mat3<double> R1 = rotation(0.3, -1, 0.2, 1.1), R2 = rotation(2, 1, -1, -0.6);
  const Mat3<double> trial = R1 * diag_exp(e[0], e[1], e[2]) * transpose(R2);
  double state[8] = {0, 0};
  const Mat3<double> F = DP::project(kConst30, trial, state);
  EXPECT_NEAR(det(F), det(trial), 1e-14);                  // no plastic volume change
  EXPECT_NEAR(yield(kConst30, F, 0), 0.0, 1e-9 * kE);      // exactly on the cone
  // Radial: the returned Hencky strain's deviator is the trial's, scaled by a factor in (0, 1).
  const Svd3<double> d = svd3(transpose(R1) * F * R2);
  const double out[3] = {std::log(d.s[0]), std::log(d.s[1]), std::log(d.s[2])};
  const double m = (out[0] + out[1] + out[2]) / 3, mt = (e[0] + e[1] + e[2]) / 3;
  const double k = (out[0] - m) / (e[0] - mt);
  EXPECT_GT(k, 0.0);
  EXPECT_LT(k, 1.0);
  for (int i = 1; i < 3; ++i) EXPECT_NEAR(out[i] - m, k * (e[i] - mt), 1e-13);
  // q grew by dgamma = |e^| + alpha (3 lambda + 2 mu)/(2 mu) tr e (Klar Alg. 2).
  const double hn = std::sqrt((e[0] - mt) * (e[0] - mt) + (e[1] - mt) * (e[1] - mt) + (e[2] - mt) * (e[2] - mt));
  const double sp = std::sin(30 * kPi / 180), alpha = std::sqrt(2.0 / 3.0) * 2 * sp / (3 - sp);
  const double dgamma = hn + alpha * (3 * kLambda + 2 * kMu) / (2 * kMu) * 3 * mt;
  EXPECT_GT(dgamma, 0.0);
  EXPECT_NEAR(state[0], dgamma, 1e-13);
  EXPECT_NEAR(hn * (1 - k), dgamma, 1e-13);  // the deviator shrank by exactly dgamma
}

TEST(DruckerPrager, HardeningFollowsThePaper) {
  // phi(q) = h0 + (h1 q - h3) exp(-h2 q), degrees: 25 at q = 0, rising to a peak near q = 6.11.
  EXPECT_NEAR(DP::friction_angle(kKlar, 0.0) * 180 / kPi, 25.0, 1e-12);
  EXPECT_NEAR(DP::friction_angle(kKlar, 1.0) * 180 / kPi, 35 + (9 - 10) * std::exp(-0.2), 1e-12);
  EXPECT_NEAR(DP::friction_angle(kKlar, 6.0) * 180 / kPi, 35 + (54 - 10) * std::exp(-1.2), 1e-12);
  EXPECT_NEAR(DP::friction_angle(kConst30, 5.0) * 180 / kPi, 30.0, 1e-12);  // no hardening: constant
  // A strain that yields at q = 0 (phi = 25) is inside the wider cone of hardened sand (q = 2:
  // phi = 35 + 8 e^-0.4 = 40.4 degrees) and is kept there.
  const Mat3<double> F = diag_exp(0.03 - 0.01, -0.005 - 0.01, -0.025 - 0.01);
  double fresh[8] = {0, 0}, hardened[8] = {2, 0};
  const Mat3<double> Ff = DP::project(kKlar, F, fresh);
  const Mat3<double> Fh = DP::project(kKlar, F, hardened);
  EXPECT_GT(max_abs_diff(Ff, F), 1e-4);
  EXPECT_GT(fresh[0], 1e-3);
  EXPECT_EQ(max_abs_diff(Fh, F), 0.0);
  EXPECT_EQ(hardened[0], 2.0);
  // Along the shear path of the first test, q is the sum of the returns' dgamma: it grows
  // monotonically and phi with it (q < 6).
  Mat3<double> G = identity3<double>();
  double s[8] = {0, 0};
  double last_phi = DP::friction_angle(kKlar, 0.0);
  for (int step = 0; step < 300; ++step) {
    Mat3<double> L = zero3<double>();
    L(0, 0) = L(1, 1) = L(2, 2) = -1e-4;
    L(0, 1) = 4e-3;
    G = DP::project(kKlar, (identity3<double>() + L) * G, s);
    const double phi = DP::friction_angle(kKlar, s[0]);
    EXPECT_GE(phi, last_phi);
    last_phi = phi;
  }
  EXPECT_GT(s[0], 0.5);
  EXPECT_LT(s[0], 1.3);  // shear 1.2 in total: q is about the plastic part of it, sqrt(1/2) |gamma|
}

TEST(DruckerPrager, VolumeCorrectionRecoversTheVolumeLostAtTheApex) {
  // Expand by tr eps = 0.06 (apex, two steps), then compress by 0.06: with the correction the sand is back
  // where it started without stress; without it, the same compression loads it.
  const double third = 0.02;
  for (double beta : {1.0, 0.0}) {
    const DP::Params<double> p = make(30, 0, 0, 0, 0, beta);
    double s[8] = {0, 0};
    Mat3<double> F = DP::project(p, diag_exp(third / 2, third / 2, third / 2), s);  // in two steps:
    F = DP::project(p, diag_exp(third / 2, third / 2, third / 2) * F, s);            // v_c accumulates
    EXPECT_LT(max_abs_diff(F, identity3<double>()), 1e-14);
    EXPECT_NEAR(s[1], beta * 3 * third, 1e-14);
    F = DP::project(p, diag_exp(-third, -third, -third) * F, s);
    const double pressure = -trace(DP::kirchhoff(p, F, s)) / 3;
    if (beta == 1.0) {
      EXPECT_LT(max_abs_diff(F, identity3<double>()), 1e-14);
      EXPECT_LT(std::abs(s[1]), 1e-14);
      EXPECT_LT(std::abs(pressure), 1e-8);
      // Further compression is elastic again and the correction is used up.
      const Mat3<double> more = diag_exp(-0.001, -0.001, -0.001) * F;
      const Mat3<double> F3 = DP::project(p, more, s);
      EXPECT_LT(max_abs_diff(F3, more), 1e-14);
      EXPECT_NEAR(-trace(DP::kirchhoff(p, F3, s)) / 3, (3 * kLambda + 2 * kMu) / 3 * 0.003, 1e-6);
    } else {
      EXPECT_NEAR(pressure, (3 * kLambda + 2 * kMu) / 3 * 3 * third, 1e-6);  // K * 0.06
    }
  }
}

TEST(DruckerPrager, KirchhoffIsEnergyDerivativeTimesFTransposed) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> uni(-0.3, 0.3);
  for (int trial = 0; trial < 40; ++trial) {
    Mat3<double> F = identity3<double>();
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) F(a, b) += uni(rng);
    if (det(F) < 0.2) continue;
    const double h = 1e-6;
    Mat3<double> P;
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) {
        Mat3<double> Fp = F, Fm = F;
        Fp(a, b) += h;
        Fm(a, b) -= h;
        P(a, b) = (DP::energy_density(kConst30, Fp, kNoState) - DP::energy_density(kConst30, Fm, kNoState)) / (2 * h);
      }
    EXPECT_LT(max_abs_diff(DP::stress_of(kConst30, F), mul_abt(P, F)), 1e-5 * (kMu + kLambda))
        << "trial " << trial;
  }
}

// nvcc: no extended lambda in a gtest body; the device loop lives here.
namespace {
void project_on_device(const Kokkos::View<double* [9], TestExecSpace>& F, const Kokkos::View<double* [8], TestExecSpace>& s,
                       const DP::Params<double>& p) {
  Kokkos::parallel_for(
      Kokkos::RangePolicy<TestExecSpace>(0, int(F.extent(0))), KOKKOS_LAMBDA(const int i) {
        Mat3<double> M;
        for (int a = 0; a < 3; ++a)
          for (int b = 0; b < 3; ++b) M(a, b) = F(i, 3 * a + b);
        double st[8];
        for (int k = 0; k < 8; ++k) st[k] = s(i, k);
        M = DP::project(p, M, st);
        for (int a = 0; a < 3; ++a)
          for (int b = 0; b < 3; ++b) F(i, 3 * a + b) = M(a, b);
        for (int k = 0; k < 8; ++k) s(i, k) = st[k];
      });
}
}  // namespace

TEST(DruckerPrager, DeviceReturnEqualsHost) {
  const int n = 64;
  Kokkos::View<double* [9], TestExecSpace> F("F", n);
  Kokkos::View<double* [8], TestExecSpace> s("s", n);
  auto hF = Kokkos::create_mirror(F);  // own copies: a host-space mirror view would alias F
  auto hs = Kokkos::create_mirror(s);
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> uni(-0.1, 0.1);
  for (int i = 0; i < n; ++i) {
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) hF(i, 3 * a + b) = (a == b) + uni(rng);
    hs(i, 0) = 0.1 * i / n;
    hs(i, 1) = i % 2 ? 0.01 : 0;
  }
  Kokkos::deep_copy(F, hF);
  Kokkos::deep_copy(s, hs);
  project_on_device(F, s, kKlar);
  auto dF = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), F);
  auto ds = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), s);
  for (int i = 0; i < n; ++i) {
    Mat3<double> M;
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) M(a, b) = hF(i, 3 * a + b);
    double st[8];
    for (int k = 0; k < 8; ++k) st[k] = hs(i, k);
    M = DP::project(kKlar, M, st);
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) EXPECT_NEAR(dF(i, 3 * a + b), M(a, b), 1e-14);
    for (int k = 0; k < 8; ++k) EXPECT_NEAR(ds(i, k), st[k], 1e-14 * (k < 2 ? 1 : kE));
  }
}

// The SVD-free return (project_without_svd: strain tensors from the log and exp series) and the
// SVD return (Klar's Alg. 2 on the singular values) agree on F, q, v_c and the stored stress
// for trials in all three cases, with and without a volume correction and hardening; the
// SVD-free path takes all but the most strained of them.
TEST(DruckerPrager, ReturnWithoutTheSvdEqualsTheSvdReturn) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> uni(-1, 1);
  int taken = 0, cases[3] = {0, 0, 0};
  for (const DP::Params<double>* p : {&kConst30, &kKlar, &kCohesive})
    for (int trial = 0; trial < 400; ++trial) {
      const Mat3<double> R1 = rotation(uni(rng), uni(rng), uni(rng) + 1e-3, kPi * uni(rng));
      const Mat3<double> R2 = rotation(uni(rng), uni(rng), uni(rng) + 1e-3, kPi * uni(rng));
      const double vol = 0.03 * uni(rng), shear = trial % 4 == 0 ? 1e-4 : 0.05;
      const Mat3<double> F = R1 * diag_exp(vol + shear * uni(rng), vol + shear * uni(rng), vol + shear * uni(rng)) *
                             transpose(R2);
      const double q0 = 0.3 * (1 + uni(rng)), vc0 = trial % 3 == 0 ? 0.02 * (1 + uni(rng)) : 0.0;
      const double phi = DP::friction_angle(*p, q0);
      const double alpha = p->hardening ? DP::alpha_of(phi) : p->alpha0;
      const double apex = p->hardening ? DP::apex_strain(*p, phi) : p->apex0;
      double s1[8] = {q0, vc0}, s2[8] = {q0, vc0};
      Mat3<double> F1;
      const bool fast = DP::project_without_svd(*p, F, alpha, apex, s1, F1);
      taken += fast;
      if (!fast) continue;
      const Mat3<double> F2 = DP::project_with_svd(*p, F, alpha, apex, s2);
      const double dF = max_abs_diff(F2, F);
      cases[dF == 0 ? 0 : (std::abs(s2[0] - q0) > 0 && s2[1] > 0 ? 2 : 1)]++;
      EXPECT_LT(max_abs_diff(F1, F2), 1e-13) << "trial " << trial;
      EXPECT_NEAR(s1[0], s2[0], 1e-13);
      EXPECT_NEAR(s1[1], s2[1], 1e-13);
      for (int k = 2; k < 8; ++k) EXPECT_NEAR(s1[k], s2[k], 1e-12 * kE) << "trial " << trial << " slot " << k;
    }
  EXPECT_GT(taken, 1100);  // the rest (|Z|_F > 0.1, strains past ~0.1) take the SVD
  EXPECT_GT(cases[0], 50);  // inside, kept
  EXPECT_GT(cases[1], 50);  // returned (cone, or inside with a volume correction used)
  EXPECT_GT(cases[2], 20);  // apex, volume correction stored
}
