// von Mises metal: P = dPsi/dF, the cached stress is that of the returned F_E, the radial return lands on the (hardened) yield surface, keeps
// det F_E, is idempotent, leaves elastic states alone, is frame-indifferent, and a proportional
// strain path run in many device steps matches the one-step closed form of linear hardening.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "kernels/mpm/materials/von_mises.hpp"
#include "support/test_space.hpp"

using namespace splatsim;
using splatsim::test::TestExecSpace;
using VM = mpm::VonMises;

namespace {
// E = 2e6 Pa, nu = 0.3, yield 2e4 Pa (yield strain 1e-2), hardening H = 2e5 Pa.
const double kValues[] = {2e6, 0.3, 2e4, 2e5, 0};
const VM::Params<double> kP = VM::params<double>(kValues);
const double kValuesPerfect[] = {2e6, 0.3, 2e4, 0, 0};
const VM::Params<double> kPerfect = VM::params<double>(kValuesPerfect);
const double* const kNone = nullptr;  // energy and stress do not read alpha

Mat3<double> rotation(double ax, double ay, double az, double angle) {
  const double n = std::sqrt(ax * ax + ay * ay + az * az);
  const double x = ax / n, y = ay / n, z = az / n, c = std::cos(angle), s = std::sin(angle), t = 1 - c;
  Mat3<double> R;
  R(0, 0) = t * x * x + c; R(0, 1) = t * x * y - s * z; R(0, 2) = t * x * z + s * y;
  R(1, 0) = t * x * y + s * z; R(1, 1) = t * y * y + c; R(1, 2) = t * y * z - s * x;
  R(2, 0) = t * x * z - s * y; R(2, 1) = t * y * z + s * x; R(2, 2) = t * z * z + c;
  return R;
}

// |dev tau|, the quantity the yield surface bounds.
double dev_norm(const Mat3<double>& tau) {
  const double m = trace(tau) / 3;
  Mat3<double> d = tau;
  for (int a = 0; a < 3; ++a) d(a, a) -= m;
  return frobenius(d);
}

Mat3<double> random_F(std::mt19937& rng, double amp) {
  std::uniform_real_distribution<double> uni(-amp, amp);
  Mat3<double> F = identity3<double>();
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) F(a, b) += uni(rng);
  return F;
}
}  // namespace

TEST(VonMises, PiolaMatchesFiniteDifferenceOfEnergyAndTauIsPFt) {
  std::mt19937 rng(11);
  for (int trial = 0; trial < 40; ++trial) {
    const Mat3<double> F = random_F(rng, 0.3);
    ASSERT_GT(det(F), 0.05);
    const Mat3<double> P = VM::piola(kP, F);
    const double h = 1e-6;
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) {
        Mat3<double> Fp = F, Fm = F;
        Fp(a, b) += h;
        Fm(a, b) -= h;
        const double fd = (VM::energy_density(kP, Fp, kNone) - VM::energy_density(kP, Fm, kNone)) / (2 * h);
        EXPECT_NEAR(P(a, b), fd, 1e-5 * (kP.mu + kP.lambda)) << "trial " << trial << " entry " << a << b;
      }
    EXPECT_LT(frobenius(VM::stress_of(kP, F) - mul_abt(P, F)), 1e-9 * (kP.mu + kP.lambda));
  }
  // Zero stress and energy at a rotation.
  const Mat3<double> R = rotation(1, 2, 3, 0.7);
  EXPECT_LT(frobenius(VM::stress_of(kP, R)), 1e-9 * kP.mu);
  EXPECT_LT(VM::energy_density(kP, R, kNone), 1e-20 * kP.mu);
}

TEST(VonMises, ReturnLandsOnTheHardenedSurfaceAndKeepsVolume) {
  std::mt19937 rng(7);
  int plastic = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const Mat3<double> F = random_F(rng, 0.25);
    if (det(F) < 0.1) continue;
    double alpha[VM::state_slots] = {trial % 3 == 0 ? 0.0 : 0.01 * (trial % 7)};  // some already hardened
    const double alpha0 = alpha[0];
    const double trial_dev = dev_norm(VM::stress_of(kP, F));
    const Mat3<double> Fe = VM::project(kP, F, alpha);
    const double r = VM::yield_radius(kP, alpha[0]);
    const double after = dev_norm(VM::stress_of(kP, Fe));
    EXPECT_LE(after, r * (1 + 1e-12)) << "trial " << trial;
    EXPECT_NEAR(det(Fe), det(F), 1e-12 * det(F)) << "trial " << trial;  // isochoric flow
    EXPECT_GE(alpha[0], alpha0);
    // The stress P2G reads is the one the return stored: that of F_E.
    EXPECT_LT(frobenius(VM::kirchhoff(kP, F, alpha) - VM::stress_of(kP, Fe)), 1e-12 * (kP.mu + kP.lambda))
        << "trial " << trial;
    if (trial_dev > VM::yield_radius(kP, alpha0)) {
      ++plastic;
      EXPECT_NEAR(after, r, 1e-10 * r) << "trial " << trial;  // on the surface, not inside it
      EXPECT_GT(alpha[0], alpha0);
      // The hydrostatic stress is unchanged: the return only removes deviatoric strain.
      EXPECT_NEAR(trace(VM::stress_of(kP, Fe)), trace(VM::stress_of(kP, F)),
                  1e-9 * (kP.mu + kP.lambda));
    } else {
      EXPECT_EQ(alpha[0], alpha0);
    }
  }
  EXPECT_GT(plastic, 100);  // the sample reaches well past the yield strain 1e-2
}

TEST(VonMises, ReturnIsIdempotentAndFrameIndifferent) {
  std::mt19937 rng(3);
  const Mat3<double> R = rotation(0.3, -1, 0.5, 1.1);
  for (int trial = 0; trial < 100; ++trial) {
    const Mat3<double> F = random_F(rng, 0.3);
    if (det(F) < 0.1) continue;
    double a1[VM::state_slots] = {0};
    const Mat3<double> F1 = VM::project(kP, F, a1);
    double a2[VM::state_slots] = {a1[0]};
    const Mat3<double> F2 = VM::project(kP, F1, a2);
    EXPECT_LT(frobenius(F2 - F1), 1e-12) << "trial " << trial;
    EXPECT_NEAR(a2[0], a1[0], 1e-14) << "trial " << trial;
    double ar[VM::state_slots] = {0};
    const Mat3<double> Fr = VM::project(kP, R * F, ar);  // a rotated trial state returns rotated
    EXPECT_LT(frobenius(Fr - R * F1), 1e-12) << "trial " << trial;
    EXPECT_NEAR(ar[0], a1[0], 1e-13) << "trial " << trial;
  }
}

TEST(VonMises, ElasticStateIsLeftExactlyAlone) {
  // A shear with |dev eps| at 0.9 of the yield strain, 6 % of volume change, under a rotation.
  const double a = 0.9 * std::sqrt(2.0 / 3.0) * kP.yield / (2 * kP.mu) / std::sqrt(2.0);
  const Mat3<double> F = rotation(1, 1, 0, 0.4) * diag3(1.02 * std::exp(a), 1.02 * std::exp(-a), 1.02);
  double alpha[VM::state_slots] = {0.02};
  const Mat3<double> Fe = VM::project(kP, F, alpha);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) EXPECT_EQ(Fe(i, j), F(i, j));
  EXPECT_EQ(alpha[0], 0.02);
  // Just past the surface of the unhardened material it does yield.
  const double b = 1.1 * std::sqrt(2.0 / 3.0) * kPerfect.yield / (2 * kPerfect.mu) / std::sqrt(2.0);
  double a0[VM::state_slots] = {0};
  VM::project(kPerfect, diag3(std::exp(b), std::exp(-b), 1.0), a0);
  EXPECT_GT(a0[0], 0);
}

TEST(VonMises, PureShearReturnMatchesClosedForm) {
  // eps = (g, -g, 0): |dev eps| = sqrt(2) g. Radial return with linear hardening in closed form.
  const double g = 0.05;
  double alpha[VM::state_slots] = {0};
  const Mat3<double> Fe = VM::project(kP, diag3(std::exp(g), std::exp(-g), 1.0), alpha);
  const double e = std::sqrt(2.0) * g;
  const double dgamma = (2 * kP.mu * e - std::sqrt(2.0 / 3.0) * kP.yield) / (2 * kP.mu + 2.0 / 3.0 * kP.hardening);
  EXPECT_NEAR(alpha[0], std::sqrt(2.0 / 3.0) * dgamma, 1e-14);
  const double g_after = (e - dgamma) / std::sqrt(2.0);
  EXPECT_NEAR(Fe(0, 0), std::exp(g_after), 1e-13);
  EXPECT_NEAR(Fe(1, 1), std::exp(-g_after), 1e-13);
  EXPECT_NEAR(Fe(2, 2), 1.0, 1e-13);
  // The von Mises stress sqrt(3/2)|dev tau| equals the hardened yield stress.
  EXPECT_NEAR(std::sqrt(1.5) * dev_norm(VM::stress_of(kP, Fe)), kP.yield + kP.hardening * alpha[0],
              1e-9 * kP.yield);
}

// nvcc: device loops live in free functions, not in gtest bodies.
namespace {
// n increments of the pure-shear stretch diag(e^(g/n), e^(-g/n), 1), each followed by the
// return, as G2P does; out = {alpha, F_E(0,0), F_E(1,1), F_E(2,2)}.
void shear_path_on_device(int n, double g, const Kokkos::View<double*, TestExecSpace>& out) {
  const VM::Params<double> p = kP;
  Kokkos::parallel_for(
      Kokkos::RangePolicy<TestExecSpace>(0, 1), KOKKOS_LAMBDA(const int) {
        Mat3<double> F = identity3<double>();
        const Mat3<double> step = diag3(kmath::exp(g / n), kmath::exp(-g / n), 1.0);
        double alpha[VM::state_slots] = {0};
        for (int k = 0; k < n; ++k) F = VM::project(p, step * F, alpha);
        out(0) = alpha[0];
        out(1) = F(0, 0);
        out(2) = F(1, 1);
        out(3) = F(2, 2);
      });
}
}  // namespace

TEST(VonMises, ProportionalPathInManyDeviceStepsEqualsOneStep) {
  // Radial return is exact for proportional loading with linear hardening: 200 small steps
  // reach the same alpha and F_E as one big one.
  Kokkos::View<double*, TestExecSpace> out("out", 4);
  shear_path_on_device(200, 0.05, out);
  auto h = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), out);
  double alpha[VM::state_slots] = {0};
  const Mat3<double> Fe = VM::project(kP, diag3(std::exp(0.05), std::exp(-0.05), 1.0), alpha);
  EXPECT_NEAR(h(0), alpha[0], 1e-12);
  EXPECT_NEAR(h(1), Fe(0, 0), 1e-12);
  EXPECT_NEAR(h(2), Fe(1, 1), 1e-12);
  EXPECT_NEAR(h(3), 1.0, 1e-12);
}

// The SVD-free radial return (strain tensors from the log and exp series) equals the return on
// the SVD: F_E, alpha and the stored stress, elastic and plastic trials, hardened and perfect.
TEST(VonMises, ReturnWithoutTheSvdEqualsTheSvdReturn) {
  std::mt19937 rng(9);
  int taken = 0, plastic = 0;
  for (const VM::Params<double>* p : {&kP, &kPerfect})
    for (int trial = 0; trial < 300; ++trial) {
      const Mat3<double> F = rotation(trial, 1, 2, 0.1 * trial) * random_F(rng, 0.04);
      double s1[VM::state_slots] = {0.01 * (trial % 5)}, s2[VM::state_slots] = {0.01 * (trial % 5)};
      Mat3<double> F1;
      if (!VM::project_without_svd(*p, F, s1, F1)) continue;
      ++taken;
      const Mat3<double> F2 = VM::project_with_svd(*p, F, s2);
      plastic += s2[0] > 0.01 * (trial % 5);
      EXPECT_LT(frobenius(F1 - F2), 1e-13) << "trial " << trial;
      EXPECT_NEAR(s1[0], s2[0], 1e-14);
      for (int k = 1; k < VM::state_slots; ++k) EXPECT_NEAR(s1[k], s2[k], 1e-12 * (kP.mu + kP.lambda)) << "slot " << k;
    }
  EXPECT_GT(taken, 550);
  EXPECT_GT(plastic, 100);
}
