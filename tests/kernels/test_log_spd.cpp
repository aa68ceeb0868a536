// Matrix functions near the identity without an eigendecomposition: the logarithm of an SPD
// matrix by the atanh series (kernels/math/log_spd.hpp) against the spectral log U diag(log s^2) U^T
// of the SVD of F (b = F F^T), from strains of 1e-6 to the series limit, on the device, and the
// exponential of a small symmetric matrix (exp_small.hpp) as its inverse; both refuse beyond their limits.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "kernels/math/exp_small.hpp"
#include "kernels/math/log_spd.hpp"
#include "kernels/math/svd3.hpp"
#include "support/test_space.hpp"

using namespace splatsim;
using splatsim::test::TestExecSpace;

namespace {
Mat3<double> random_rotation(std::mt19937& rng) {
  std::normal_distribution<double> g;
  double q[4] = {g(rng), g(rng), g(rng), g(rng)};
  const double n = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  const double w = q[0] / n, x = q[1] / n, y = q[2] / n, z = q[3] / n;
  Mat3<double> R;
  R(0, 0) = 1 - 2 * (y * y + z * z); R(0, 1) = 2 * (x * y - w * z); R(0, 2) = 2 * (x * z + w * y);
  R(1, 0) = 2 * (x * y + w * z); R(1, 1) = 1 - 2 * (x * x + z * z); R(1, 2) = 2 * (y * z - w * x);
  R(2, 0) = 2 * (x * z - w * y); R(2, 1) = 2 * (y * z + w * x); R(2, 2) = 1 - 2 * (x * x + y * y);
  return R;
}

// F = R1 diag(exp e) R2 with principal Hencky strains e of magnitude `strain`.
std::vector<Mat3<double>> stretches(double strain, int n, std::vector<Vec3<double>>& e_out) {
  std::mt19937 rng(static_cast<unsigned>(1e6 * strain) + 7);
  std::uniform_real_distribution<double> uni(-1, 1);
  std::vector<Mat3<double>> out;
  for (int c = 0; c < n; ++c) {
    const Vec3<double> e = vec3(strain * uni(rng), strain * uni(rng), strain * uni(rng));
    e_out.push_back(e);
    out.push_back(random_rotation(rng) * diag3(std::exp(e[0]), std::exp(e[1]), std::exp(e[2])) *
                  random_rotation(rng));
  }
  return out;
}

// log(F F^T) of each F on the test's execution space (a free function: nvcc takes no device
// lambda inside a TEST body).
void log_on_device(const std::vector<Mat3<double>>& Fs, const Kokkos::View<double* [3][3], TestExecSpace>& L,
                   const Kokkos::View<int*, TestExecSpace>& ok) {
  const int n = static_cast<int>(Fs.size());
  Kokkos::View<double* [3][3], TestExecSpace> F("F", n);
  auto hF = Kokkos::create_mirror_view(F);
  for (int c = 0; c < n; ++c)
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) hF(c, a, b) = Fs[size_t(c)](a, b);
  Kokkos::deep_copy(F, hF);
  Kokkos::parallel_for(
      Kokkos::RangePolicy<TestExecSpace>(0, n), KOKKOS_LAMBDA(const int c) {
        Mat3<double> f;
        for (int a = 0; a < 3; ++a)
          for (int b = 0; b < 3; ++b) f(a, b) = F(c, a, b);
        Mat3<double> l;
        ok(c) = log_spd_near_identity(mul_abt(f, f), l);
        for (int a = 0; a < 3; ++a)
          for (int b = 0; b < 3; ++b) L(c, a, b) = l(a, b);
      });
}
}  // namespace

TEST(LogSpd, MatchesTheSpectralLogarithmFromTinyStrainsToTheLimit) {
  for (double strain : {1e-6, 1e-3, 1e-2, 0.04}) {  // |Z|_F up to ~0.07, inside the default max_z
    std::vector<Vec3<double>> e;
    const std::vector<Mat3<double>> Fs = stretches(strain, 200, e);
    const int n = static_cast<int>(Fs.size());
    Kokkos::View<double* [3][3], TestExecSpace> L("L", n);
    Kokkos::View<int*, TestExecSpace> ok("ok", n);
    log_on_device(Fs, L, ok);
    auto hL = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), L);
    auto hok = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), ok);
    double worst = 0;
    for (int c = 0; c < n; ++c) {
      ASSERT_TRUE(hok(c)) << "strain " << strain << " case " << c;
      const Svd3<double> d = svd3(Fs[size_t(c)]);
      // log(F F^T) = U diag(2 log s) U^T, compared entry by entry.
      const Mat3<double> ref =
          d.U * diag3(2 * std::log(d.s[0]), 2 * std::log(d.s[1]), 2 * std::log(d.s[2])) * transpose(d.U);
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) worst = std::max(worst, std::abs(hL(c, a, b) - ref(a, b)));
      // The trace is log det b = 2 (e0 + e1 + e2), to round-off.
      const double tr = hL(c, 0, 0) + hL(c, 1, 1) + hL(c, 2, 2);
      EXPECT_NEAR(tr, 2 * (e[size_t(c)][0] + e[size_t(c)][1] + e[size_t(c)][2]), 1e-14 + 1e-13 * strain);
    }
    std::printf("strain %g: largest |L - log b| %.2e\n", strain, worst);
    EXPECT_LT(worst, 1e-14 + 1e-13 * strain) << "strain " << strain;  // round-off of the inputs, not the series
  }
}

TEST(LogSpd, RefusesFarFromTheIdentityAndNonPositiveMatrices) {
  Mat3<double> L;
  EXPECT_FALSE(log_spd_near_identity(diag3(1.5, 1.0, 1.0), L));  // Z = 0.2 > 0.1
  EXPECT_TRUE(log_spd_near_identity(diag3(1.5, 1.0, 1.0), L, 0.25));
  EXPECT_NEAR(L(0, 0), std::log(1.5), 1e-15);
  EXPECT_EQ(L(1, 1), 0.0);
  EXPECT_FALSE(log_spd_near_identity(diag3(-1.0, 1.0, 1.0), L, 100.0));  // b + I singular
  EXPECT_TRUE(log_spd_near_identity(identity3<double>(), L));
  EXPECT_EQ(frobenius(L), 0.0);
}

// exp_small_symmetric (kernels/math/exp_small.hpp) inverts the series logarithm: exp(L/2)^2 = b,
// and equals U diag(exp d) U^T for a rotated diagonal; it refuses beyond max_norm.
TEST(ExpSmall, InvertsTheLogarithmAndMatchesTheSpectralExponential) {
  for (double strain : {1e-6, 1e-3, 1e-2, 0.04}) {
    std::vector<Vec3<double>> e;
    for (const Mat3<double>& F : stretches(strain, 100, e)) {
      Mat3<double> L, E;
      ASSERT_TRUE(log_spd_near_identity(mul_abt(F, F), L));
      ASSERT_TRUE(exp_small_symmetric(0.5 * L, E));
      EXPECT_LT(frobenius(E * E - mul_abt(F, F)), 1e-14) << "strain " << strain;
    }
  }
  std::mt19937 rng(3);
  const Mat3<double> R = random_rotation(rng);
  const double d[3] = {0.3, -0.1, 0.05};  // |A|_F = 0.32
  Mat3<double> E;
  ASSERT_TRUE(exp_small_symmetric(R * diag3(d[0], d[1], d[2]) * transpose(R), E));
  EXPECT_LT(frobenius(E - R * diag3(std::exp(d[0]), std::exp(d[1]), std::exp(d[2])) * transpose(R)), 2e-15);
  EXPECT_FALSE(exp_small_symmetric(diag3(0.6, 0.0, 0.0), E));
  EXPECT_TRUE(exp_small_symmetric(diag3(0.6, 0.0, 0.0), E, 1.0));
  EXPECT_NEAR(E(0, 0), std::exp(0.6), 1e-15);
}
