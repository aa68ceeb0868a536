// SPH smoothing kernels (kernels/sph/smoothing_kernel.hpp) evaluated on the device: each
// integrates to 1 over its support, vanishes at r >= h, and grad_factor is dW/dr / r (against a
// central difference of W); the wall table (src/solvers/sph/sph_setup.cpp) is a scaled volume
// fraction, falling monotonically to 0 at d = h, that gives a lattice particle at d = r the rest
// density.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "kernels/sph/smoothing_kernel.hpp"
#include "solvers/sph/sph_setup.hpp"
#include "support/test_space.hpp"

using namespace splatsim;
using splatsim::test::TestExecSpace;

namespace {
// out(i, 0) = W(r_i), out(i, 1) = grad_factor(r_i), r_i = (i + 0.5) h / n (midpoints), on the device.
void sample(int kind, double h, int n, const Kokkos::View<double* [2], TestExecSpace>& out) {
  const auto K = sph::SmoothingKernel<double>::make(kind, h);
  Kokkos::parallel_for(
      Kokkos::RangePolicy<TestExecSpace>(0, n), KOKKOS_LAMBDA(const int i) {
        const double r = (i + 0.5) * h / n;
        out(i, 0) = K.W(r);
        out(i, 1) = K.grad_factor(r);
      });
}
}  // namespace

TEST(SphKernels, NormalisedCompactAndGradientConsistent) {
  for (int kind : {int(sph::kCubicSpline), int(sph::kWendlandC2)}) {
    const double h = 0.04;
    const int n = 20000;
    Kokkos::View<double* [2], TestExecSpace> d("samples", n);
    sample(kind, h, n, d);
    const auto s = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), d);
    double integral = 0;
    for (int i = 0; i < n; ++i) {
      const double r = (i + 0.5) * h / n;
      integral += 4 * M_PI * r * r * s(i, 0) * h / n;
    }
    EXPECT_NEAR(integral, 1.0, 1e-7) << kind;
    const auto K = sph::SmoothingKernel<double>::make(kind, h);
    EXPECT_EQ(K.W(h), 0.0);
    EXPECT_EQ(K.W(1.5 * h), 0.0);
    EXPECT_EQ(K.grad_factor(h), 0.0);
    EXPECT_EQ(K.grad_factor(0.0), 0.0);
    for (int i = 1; i < n - 1; i += 97) {
      const double r = (i + 0.5) * h / n, e = 1e-7 * h;
      const double fd = (K.W(r + e) - K.W(r - e)) / (2 * e);
      EXPECT_NEAR(s(i, 1) * r, fd, 1e-6 * std::abs(K.W(0)) / h) << kind << " r/h " << r / h;
      EXPECT_LE(s(i, 1), 0.0);  // W falls off monotonically
    }
  }
}

TEST(SphKernels, WallTableIsAVolumeFractionCalibratedAtTheFirstLayer) {
  for (int kind : {int(sph::kCubicSpline), int(sph::kWendlandC2)}) {
    const double r = 0.01, h = 4 * r;
    const int n = 257;
    const std::vector<double> t = sph_boundary_table(kind, h, r, n);
    const double step = 2 * h / (n - 1);
    EXPECT_EQ(t[size_t(n - 1) * 2], 0.0);             // Psi(h) = 0
    // Deep inside, the whole support times the calibration scale (the lattice's missing layers at
    // d = r hold less than the continuum's half space beyond r: 0.80 of it for the cubic spline,
    // 0.72 for Wendland C2); at d = 0 half of that.
    EXPECT_GT(t[0], 0.6);
    EXPECT_LT(t[0], 1.0);
    EXPECT_NEAR(t[size_t(n / 2) * 2] / t[0], 0.5, 0.01);
    for (int k = 1; k < n; ++k) EXPECT_LE(t[size_t(k) * 2], t[size_t(k - 1) * 2] + 1e-15) << kind << " " << k;
    for (int k = 0; k < n; ++k) EXPECT_GE(t[size_t(k) * 2 + 1], 0.0);
    // The lattice particle at d = r: fluid (the half lattice k >= 0) plus wall = rest density.
    const auto K = sph::SmoothingKernel<double>::make(kind, h);
    double full = 0, half = 0;
    for (int i = -4; i <= 4; ++i)
      for (int j = -4; j <= 4; ++j)
        for (int k = -4; k <= 4; ++k) {
          const double w = K.W(2 * r * std::sqrt(double(i * i + j * j + k * k)));
          full += w;
          if (k >= 0) half += w;
        }
    const double at = (r + h) / step;
    const int k0 = static_cast<int>(at);
    const double psi = t[size_t(k0) * 2] + (at - k0) * (t[size_t(k0 + 1) * 2] - t[size_t(k0) * 2]);
    EXPECT_NEAR(half / full + psi, 1.0, 1e-4) << kind;
    EXPECT_NEAR(sph_lattice_kernel_sum(kind, h, r), full, 1e-9 * full);
  }
}
