// Quadratic B-spline: partition of unity, zero gradient sum, exact first moment (APIC needs it).
#include <gtest/gtest.h>

#include <random>

#include "kernels/mpm/bspline.hpp"
#include "support/test_space.hpp"

using namespace splatsim;
using splatsim::test::TestExecSpace;

// nvcc: an extended __host__ __device__ lambda may not sit in a gtest TestBody (private), so
// the device loops of these tests live in free functions.
namespace {
void weight_sums(const Kokkos::View<double*, TestExecSpace>& gx, const Kokkos::View<double* [4], TestExecSpace>& out) {
  const int n = int(gx.extent(0));
  Kokkos::parallel_for(
      Kokkos::RangePolicy<TestExecSpace>(0, n), KOKKOS_LAMBDA(const int i) {
        const mpm::Bspline1d<double> b = mpm::quadratic_bspline(gx(i));
        out(i, 0) = b.w[0] + b.w[1] + b.w[2];
        out(i, 1) = b.dw[0] + b.dw[1] + b.dw[2];
        // sum_i w_i (x_i - x_p) = 0: the moment APIC relies on
        out(i, 2) = b.w[0] * (0 - b.fx) + b.w[1] * (1 - b.fx) + b.w[2] * (2 - b.fx);
        out(i, 3) = (b.fx >= 0.5 && b.fx < 1.5 && b.w[0] >= 0 && b.w[1] >= 0 && b.w[2] >= 0) ? 1.0 : 0.0;
      });
}
}  // namespace

TEST(Bspline, WeightsSumToOneGradientsToZeroFirstMomentZero) {
  const int n = 10000;
  Kokkos::View<double*, TestExecSpace> gx("gx", n);
  auto hgx = Kokkos::create_mirror_view(gx);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> uni(0.5, 40.0);
  for (int i = 0; i < n; ++i) hgx(i) = uni(rng);
  Kokkos::deep_copy(gx, hgx);
  Kokkos::View<double* [4], TestExecSpace> out("out", n);
  weight_sums(gx, out);
  auto h = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), out);
  for (int i = 0; i < n; ++i) {
    EXPECT_NEAR(h(i, 0), 1.0, 1e-14);
    EXPECT_NEAR(h(i, 1), 0.0, 1e-14);
    EXPECT_NEAR(h(i, 2), 0.0, 1e-14);
    EXPECT_EQ(h(i, 3), 1.0);
  }
}

TEST(Bspline, GradientMatchesFiniteDifference) {
  for (double gx : {0.73, 1.2, 3.49, 7.999}) {
    const auto b = mpm::quadratic_bspline(gx);
    const double h = 1e-6;
    const auto bp = mpm::quadratic_bspline(gx + h), bm = mpm::quadratic_bspline(gx - h);
    ASSERT_EQ(bp.base, b.base);
    ASSERT_EQ(bm.base, b.base);
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(b.dw[k], (bp.w[k] - bm.w[k]) / (2 * h), 1e-8);
  }
}
