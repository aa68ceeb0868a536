// Fast polar rotation (scaled Newton) agrees with the SVD's U V^T wherever it is used, and
// hands inverted and degenerate F to the SVD path.
#include <gtest/gtest.h>

#include <random>

#include "kernels/math/polar3.hpp"
#include "support/test_space.hpp"

using namespace splatsim;
using splatsim::test::TestExecSpace;

namespace {
Mat3<double> random_matrix(std::mt19937& rng, double spread) {
  std::uniform_real_distribution<double> uni(-spread, spread);
  Mat3<double> F = identity3<double>();
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) F(a, b) += uni(rng);
  return F;
}
}  // namespace

// nvcc: an extended __host__ __device__ lambda may not sit in a gtest TestBody (private), so
// the device loops of these tests live in free functions.
namespace {
void rotation_errors(const Kokkos::View<double* [3][3], TestExecSpace>& F, const Kokkos::View<double*, TestExecSpace>& err) {
  const int n = int(F.extent(0));
  Kokkos::parallel_for(
      Kokkos::RangePolicy<TestExecSpace>(0, n), KOKKOS_LAMBDA(const int c) {
        Mat3<double> f;
        for (int a = 0; a < 3; ++a)
          for (int b = 0; b < 3; ++b) f(a, b) = F(c, a, b);
        const Mat3<double> R = rotation_of(f);
        const Mat3<double> Rs = polar_rotation(svd3(f));
        // agreement, orthogonality and det +1 in one number
        err(c) = frobenius(R - Rs) + frobenius(mul_abt(R, R) - identity3<double>()) + kmath::fabs(det(R) - 1.0);
      });
}
}  // namespace

TEST(Polar3, MatchesSvdRotationOnDevice) {
  std::mt19937 rng(99);
  const int n = 3000;
  Kokkos::View<double* [3][3], TestExecSpace> F("F", n);
  Kokkos::View<double*, TestExecSpace> err("err", n);
  auto hF = Kokkos::create_mirror_view(F);
  for (int c = 0; c < n; ++c) {
    // small strains (the common substep), large stretches, and inverted elements
    const double spread = c % 3 == 0 ? 0.02 : (c % 3 == 1 ? 0.9 : 2.0);
    Mat3<double> f = random_matrix(rng, spread);
    if (c % 7 == 0) f = diag3(1.0, 1.0, -1.0) * f;
    if (c % 11 == 0) f = diag3(5.0, 0.2, 1.0) * f;
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) hF(c, a, b) = f(a, b);
  }
  Kokkos::deep_copy(F, hF);
  rotation_errors(F, err);
  auto h = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), err);
  double worst = 0;
  for (int c = 0; c < n; ++c) worst = std::max(worst, h(c));
  EXPECT_LT(worst, 1e-11);
}

TEST(Polar3, FloatConvergesToFloatPrecision) {
  std::mt19937 rng(5);
  for (int c = 0; c < 500; ++c) {
    const Mat3<double> fd = random_matrix(rng, 0.3);
    Mat3<float> f;
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) f(a, b) = static_cast<float>(fd(a, b));
    const Mat3<float> R = rotation_of(f);
    const Mat3<double> Rs = polar_rotation(svd3(fd));
    double e = 0;
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) e = std::max(e, std::abs(double(R(a, b)) - Rs(a, b)));
    EXPECT_LT(e, 2e-5) << "case " << c;
  }
}
