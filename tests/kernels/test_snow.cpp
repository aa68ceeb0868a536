// Snow (Stomakhin 2013): the return clamps F_E's singular values to [1 - theta_c, 1 + theta_s],
// keeps the total volume Jp det F_E, lowers Jp under compression, leaves states inside the clamp
// alone and is idempotent; the Lame parameters scale by exp(xi (1 - Jp)) up to the cap; P2G's
// tau is P F^T with P = dPsi/dF at fixed Jp.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "kernels/mpm/materials/snow.hpp"
#include "support/test_space.hpp"

using namespace splatsim;
using splatsim::test::TestExecSpace;
using Snow = mpm::Snow;
using FC = mpm::FixedCorotated;

namespace {
// The paper's reference snow: E0 = 1.4e5 Pa, nu = 0.2, theta_c = 2.5e-2, theta_s = 7.5e-3, xi = 10.
const double kValues[] = {1.4e5, 0.2, 2.5e-2, 7.5e-3, 10, 5};
const Snow::Params<double> kP = Snow::params<double>(kValues);
const double* const kNone = nullptr;  // fixed-corotated reads no state

Mat3<double> random_F(std::mt19937& rng, double amp) {
  std::uniform_real_distribution<double> uni(-amp, amp);
  Mat3<double> F = identity3<double>();
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) F(a, b) += uni(rng);
  return F;
}
}  // namespace

TEST(Snow, ParametersAreThePapersAndTheWaveSpeedIsTheCappedOne) {
  EXPECT_DOUBLE_EQ(kP.mu0, 1.4e5 / 2.4);
  EXPECT_DOUBLE_EQ(kP.lambda0, 1.4e5 * 0.2 / (1.2 * 0.6));
  EXPECT_DOUBLE_EQ(kP.lo, 0.975);
  EXPECT_DOUBLE_EQ(kP.hi, 1.0075);
  // sqrt(5 (lambda0 + 2 mu0) / rho) for rho = 400.
  EXPECT_NEAR(Snow::wave_speed(kValues, 400), std::sqrt(5 * (kP.lambda0 + 2 * kP.mu0) / 400), 1e-12);
}

TEST(Snow, ReturnClampsSingularValuesAndKeepsTotalVolume) {
  std::mt19937 rng(5);
  int clamped = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const Mat3<double> F = random_F(rng, 0.08);
    double Jp[1] = {0.7 + 0.002 * trial};
    const double total = Jp[0] * det(F);
    const Mat3<double> Fe = Snow::project(kP, F, Jp);
    const Svd3<double> d = svd3(Fe);
    for (int i = 0; i < 3; ++i) {
      EXPECT_GE(d.s[i], kP.lo * (1 - 1e-13)) << "trial " << trial;
      EXPECT_LE(d.s[i], kP.hi * (1 + 1e-13)) << "trial " << trial;
    }
    EXPECT_NEAR(Jp[0] * det(Fe), total, 1e-13 * std::abs(total)) << "trial " << trial;
    // The polar rotation is untouched: only the stretches are clamped.
    EXPECT_LT(frobenius(polar_rotation(d) - polar_rotation(svd3(F))), 1e-11) << "trial " << trial;
    clamped += frobenius(Fe - F) > 1e-12;
  }
  EXPECT_GT(clamped, 250);  // perturbations of 0.08 mostly leave the [0.975, 1.0075] band
}

TEST(Snow, CompressionLowersJpAndStretchRaisesIt) {
  double Jp[1] = {1};
  const Mat3<double> Fe = Snow::project(kP, diag3(0.9, 0.9, 0.9), Jp);
  EXPECT_NEAR(Jp[0], std::pow(0.9 / 0.975, 3), 1e-14);
  EXPECT_NEAR(Fe(0, 0), 0.975, 1e-14);
  EXPECT_NEAR(Fe(1, 1), 0.975, 1e-14);
  EXPECT_NEAR(Fe(2, 2), 0.975, 1e-14);
  double Js[1] = {1};
  Snow::project(kP, diag3(1.1, 1.0, 1.0), Js);
  EXPECT_NEAR(Js[0], 1.1 / 1.0075, 1e-14);
}

TEST(Snow, StateInsideTheClampIsKeptAndTheReturnIsIdempotent) {
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> inside(0.976, 1.007);
  for (int trial = 0; trial < 50; ++trial) {
    const Mat3<double> R = polar_rotation(svd3(random_F(rng, 0.5)));
    const Mat3<double> F = R * diag3(inside(rng), inside(rng), inside(rng));
    double Jp[1] = {0.9};
    const Mat3<double> Fe = Snow::project(kP, F, Jp);
    EXPECT_LT(frobenius(Fe - F), 1e-13) << "trial " << trial;
    EXPECT_NEAR(Jp[0], 0.9, 1e-15) << "trial " << trial;
  }
  for (int trial = 0; trial < 50; ++trial) {
    const Mat3<double> F = random_F(rng, 0.1);
    double Jp[1] = {1};
    const Mat3<double> F1 = Snow::project(kP, F, Jp);
    const double Jp1 = Jp[0];
    const Mat3<double> F2 = Snow::project(kP, F1, Jp);
    EXPECT_LT(frobenius(F2 - F1), 1e-14) << "trial " << trial;
    EXPECT_NEAR(Jp[0], Jp1, 1e-14) << "trial " << trial;
  }
}

TEST(Snow, InsideTestWithoutSvdIsConservative) {
  // Never "inside" when a singular value is outside the band; "inside" for most states well
  // within it (the bounds are q -+ 2p on the squared singular values).
  std::mt19937 rng(21);
  std::uniform_real_distribution<double> s_any(0.95, 1.03), s_in(0.985, 1.0);
  int inside = 0, claimed = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    const Mat3<double> R1 = polar_rotation(svd3(random_F(rng, 0.5)));
    const Mat3<double> R2 = polar_rotation(svd3(random_F(rng, 0.5)));
    const bool narrow = trial % 2 == 0;
    const double a = narrow ? s_in(rng) : s_any(rng), b = narrow ? s_in(rng) : s_any(rng),
                 c = narrow ? s_in(rng) : s_any(rng);
    const Mat3<double> F = R1 * diag3(a, b, c) * transpose(R2);
    const bool truth = std::min({a, b, c}) >= kP.lo && std::max({a, b, c}) <= kP.hi;
    const bool says = Snow::surely_inside(F, kP.lo, kP.hi);
    if (says) EXPECT_TRUE(truth) << "trial " << trial << ": " << a << " " << b << " " << c;
    inside += narrow;
    claimed += narrow && says;
  }
  EXPECT_GT(claimed, 0.9 * inside);
  EXPECT_FALSE(Snow::surely_inside(diag3(1.0, 1.0, -1.0), kP.lo, kP.hi));  // inverted
}

TEST(Snow, LameParametersScaleByExpXiOneMinusJpUpToTheCap) {
  std::mt19937 rng(2);
  const Mat3<double> F = random_F(rng, 0.01);
  const Mat3<double> tau0 = FC::kirchhoff(FC::Params<double>{kP.mu0, kP.lambda0, 0}, F, kNone);
  for (double Jp : {1.0, 0.95, 0.9, 1.05, 1.3}) {
    const double h = std::exp(10 * (1 - Jp));  // e^0.5 at 0.95, e^1 at 0.9, all under the cap 5
    ASSERT_LT(h, 5.0);
    const double s[1] = {Jp};
    EXPECT_LT(frobenius(Snow::kirchhoff(kP, F, s) - h * tau0), 1e-12 * h * frobenius(tau0)) << "Jp " << Jp;
    EXPECT_NEAR(Snow::energy_density(kP, F, s), h * FC::energy_density(FC::Params<double>{kP.mu0, kP.lambda0, 0}, F, kNone),
                1e-12 * h * kP.mu0);
  }
  const double crushed[1] = {0.5};  // e^5 = 148 is capped at max_hardening = 5
  EXPECT_LT(frobenius(Snow::kirchhoff(kP, F, crushed) - 5.0 * tau0), 1e-12 * 5 * frobenius(tau0));
  EXPECT_DOUBLE_EQ(Snow::hardening_factor(kP, 0.5), 5.0);
}

TEST(Snow, KirchhoffIsPFtOfTheEnergyGradientAtFixedJp) {
  std::mt19937 rng(4);
  const double s[1] = {0.93};
  const FC::Params<double> e = Snow::elastic(kP, 0.93);
  for (int trial = 0; trial < 20; ++trial) {
    const Mat3<double> F = random_F(rng, 0.2);
    Mat3<double> P;
    const double h = 1e-6;
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) {
        Mat3<double> Fp = F, Fm = F;
        Fp(a, b) += h;
        Fm(a, b) -= h;
        P(a, b) = (Snow::energy_density(kP, Fp, s) - Snow::energy_density(kP, Fm, s)) / (2 * h);
      }
    EXPECT_LT(frobenius(Snow::kirchhoff(kP, F, s) - mul_abt(P, F)), 1e-5 * (e.mu + e.lambda)) << "trial " << trial;
  }
}

// nvcc: device loops live in free functions, not in gtest bodies.
namespace {
// n steps of uniform compression by c and a shear, each followed by the return, as G2P does;
// out = {Jp, det F_E, s_min, s_max}.
void compression_path_on_device(int n, double c, const Kokkos::View<double*, TestExecSpace>& out) {
  const Snow::Params<double> p = kP;
  Kokkos::parallel_for(
      Kokkos::RangePolicy<TestExecSpace>(0, 1), KOKKOS_LAMBDA(const int) {
        Mat3<double> step = diag3(c, c, c);
        step(0, 1) = 0.002;  // a little shear too
        Mat3<double> F = identity3<double>();
        double Jp[1] = {1};
        for (int k = 0; k < n; ++k) F = Snow::project(p, step * F, Jp);
        const Svd3<double> d = svd3(F);
        out(0) = Jp[0];
        out(1) = det(F);
        out(2) = kmath::min(d.s[0], kmath::min(d.s[1], d.s[2]));
        out(3) = kmath::max(d.s[0], kmath::max(d.s[1], d.s[2]));
      });
}
}  // namespace

TEST(Snow, CompressionPathOnDeviceCompactsAndKeepsTotalVolume) {
  Kokkos::View<double*, TestExecSpace> out("out", 4);
  const int n = 40;
  compression_path_on_device(n, 0.99, out);
  auto h = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), out);
  // det(step) = c^3 exactly (upper triangular): the total volume ratio after n steps is c^(3n).
  const double total = std::pow(0.99, 3 * n);
  EXPECT_NEAR(h(0) * h(1), total, 1e-12 * total);
  EXPECT_LT(h(0), 0.35);  // most of the 70 % volume loss went into the plastic part
  EXPECT_GE(h(2), kP.lo * (1 - 1e-13));
  EXPECT_LE(h(3), kP.hi * (1 + 1e-13));
}
