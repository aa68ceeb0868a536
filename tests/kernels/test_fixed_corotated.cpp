// Fixed-corotated: zero stress under rotation, P = dPsi/dF, tau = P F^T, inverted F finite.
#include <gtest/gtest.h>

#include <random>

#include "kernels/mpm/materials/fixed_corotated.hpp"
#include "support/test_space.hpp"

using namespace splatsim;
using splatsim::test::TestExecSpace;
using FC = mpm::FixedCorotated;

namespace {
Mat3<double> rotation(double ax, double ay, double az, double angle) {
  const double n = std::sqrt(ax * ax + ay * ay + az * az);
  const double x = ax / n, y = ay / n, z = az / n, c = std::cos(angle), s = std::sin(angle), t = 1 - c;
  Mat3<double> R;
  R(0, 0) = t * x * x + c; R(0, 1) = t * x * y - s * z; R(0, 2) = t * x * z + s * y;
  R(1, 0) = t * x * y + s * z; R(1, 1) = t * y * y + c; R(1, 2) = t * y * z - s * x;
  R(2, 0) = t * x * z - s * y; R(2, 1) = t * y * z + s * x; R(2, 2) = t * z * z + c;
  return R;
}
const double kMu = 3.8e4, kLambda = 5.7e4;
const FC::Params<double> kP{kMu, kLambda};
const double* const kNoState = nullptr;  // elastic: no plastic state
}  // namespace

TEST(FixedCorotated, ZeroStressAndEnergyAtPureRotations) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> uni(-1, 1);
  for (int i = 0; i < 200; ++i) {
    const Mat3<double> R = rotation(uni(rng), uni(rng), uni(rng) + 1e-3, 3.14159 * uni(rng));
    EXPECT_LT(frobenius(FC::piola(kP, R)), 1e-9 * kMu);
    EXPECT_LT(std::abs(FC::energy_density(kP, R, kNoState)), 1e-20 * kMu + 1e-9);
  }
}

TEST(FixedCorotated, PiolaMatchesFiniteDifferenceOfEnergy) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> uni(-0.4, 0.4);
  for (int trial = 0; trial < 50; ++trial) {
    Mat3<double> F = identity3<double>();
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) F(a, b) += uni(rng);
    if (trial % 5 == 0) F = diag3(1.0, 1.0, -1.0) * F;  // inverted element
    const Mat3<double> P = FC::piola(kP, F);
    const double h = 1e-6;
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) {
        Mat3<double> Fp = F, Fm = F;
        Fp(a, b) += h;
        Fm(a, b) -= h;
        const double fd = (FC::energy_density(kP, Fp, kNoState) - FC::energy_density(kP, Fm, kNoState)) / (2 * h);
        EXPECT_NEAR(P(a, b), fd, 1e-5 * (kMu + kLambda)) << "trial " << trial << " entry " << a << b;
      }
    const Mat3<double> tau = FC::kirchhoff(kP, F, kNoState);
    EXPECT_LT(frobenius(tau - mul_abt(P, F)), 1e-9 * (kMu + kLambda));
  }
}

// nvcc: an extended __host__ __device__ lambda may not sit in a gtest TestBody (private), so
// the device loops of these tests live in free functions.
namespace {
void degenerate_stress_finite(const Kokkos::View<double*, TestExecSpace>& out) {
  const int n = int(out.extent(0));
  Kokkos::parallel_for(
      Kokkos::RangePolicy<TestExecSpace>(0, n), KOKKOS_LAMBDA(const int i) {
        Mat3<double> F = identity3<double>();
        if (i == 0) F = zero3<double>();                // collapsed to a point
        if (i == 1) F(2, 2) = 0;                        // flattened
        if (i == 2) F(2, 2) = -0.5;                     // inverted
        if (i == 3) { F(0, 1) = 1e8; }                  // huge shear
        const Mat3<double> P = FC::piola(FC::Params<double>{1.0, 1.0}, F);
        double s = 0;
        for (int a = 0; a < 3; ++a)
          for (int b = 0; b < 3; ++b) s += P(a, b);
        out(i) = kmath::isfinite(s) ? 1.0 : 0.0;
      });
}
}  // namespace

TEST(FixedCorotated, StressIsFiniteForDegenerateAndInvertedOnDevice) {
  const int n = 4;
  Kokkos::View<double*, TestExecSpace> out("out", n);
  degenerate_stress_finite(out);
  auto h = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), out);
  for (int i = 0; i < n; ++i) EXPECT_EQ(h(i), 1.0) << "case " << i;
  // The collapsed element pushes back: Psi(0) = 3 mu + lambda/2 > 0 and P(0) points to expansion.
  EXPECT_NEAR(FC::energy_density(kP, zero3<double>(), kNoState), 3 * kMu + 0.5 * kLambda, 1e-6);
}
