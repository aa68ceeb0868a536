// Robust SVD: reconstruction, orthogonality, det(U) = det(V) = +1, sign of det F on s[2].
#include <gtest/gtest.h>

#include <random>

#include "kernels/math/svd3.hpp"
#include "support/test_space.hpp"

using namespace splatsim;
using splatsim::test::TestExecSpace;

namespace {
template <class T>
Mat3<T> random_rotation(std::mt19937& rng) {
  std::normal_distribution<double> g;
  double q[4] = {g(rng), g(rng), g(rng), g(rng)};
  const double n = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  const double w = q[0] / n, x = q[1] / n, y = q[2] / n, z = q[3] / n;
  Mat3<T> R;
  R(0, 0) = T(1 - 2 * (y * y + z * z)); R(0, 1) = T(2 * (x * y - w * z)); R(0, 2) = T(2 * (x * z + w * y));
  R(1, 0) = T(2 * (x * y + w * z)); R(1, 1) = T(1 - 2 * (x * x + z * z)); R(1, 2) = T(2 * (y * z - w * x));
  R(2, 0) = T(2 * (x * z - w * y)); R(2, 1) = T(2 * (y * z + w * x)); R(2, 2) = T(1 - 2 * (x * x + y * y));
  return R;
}

// Test matrices: random dense, near-singular, exactly singular, inverted, repeated singular values.
template <class T>
std::vector<Mat3<T>> cases(int n) {
  std::mt19937 rng(1234);
  std::uniform_real_distribution<double> uni(-2, 2), mag(0.05, 3);
  std::vector<Mat3<T>> out;
  for (int c = 0; c < n; ++c) {
    Mat3<T> F;
    const int kind = c % 6;
    if (kind == 0) {
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) F(a, b) = T(uni(rng));
    } else {
      double s[3] = {mag(rng), mag(rng), mag(rng)};
      if (kind == 1) s[2] = 1e-7 * mag(rng);                // near-singular
      if (kind == 2) s[1] = s[2] = 0;                       // rank 1
      if (kind == 3) s[0] = -s[0];                          // inverted
      if (kind == 4) s[1] = s[0];                           // repeated
      if (kind == 5) { s[0] = s[1] = s[2] = 1; }            // pure rotation
      F = random_rotation<T>(rng) * diag3(T(s[0]), T(s[1]), T(s[2])) * random_rotation<T>(rng);
    }
    out.push_back(F);
  }
  return out;
}

template <class T>
void check_svd(double tol) {
  const std::vector<Mat3<T>> host_cases = cases<T>(600);
  const int n = static_cast<int>(host_cases.size());
  Kokkos::View<T* [3][3], TestExecSpace> F("F", n), U("U", n), V("V", n);
  Kokkos::View<T* [3], TestExecSpace> S("S", n);
  auto hF = Kokkos::create_mirror_view(F);
  for (int c = 0; c < n; ++c)
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) hF(c, a, b) = host_cases[static_cast<size_t>(c)](a, b);
  Kokkos::deep_copy(F, hF);
  Kokkos::parallel_for(
      Kokkos::RangePolicy<TestExecSpace>(0, n), KOKKOS_LAMBDA(const int c) {
        Mat3<T> f;
        for (int a = 0; a < 3; ++a)
          for (int b = 0; b < 3; ++b) f(a, b) = F(c, a, b);
        const Svd3<T> d = svd3(f);
        for (int a = 0; a < 3; ++a) {
          S(c, a) = d.s[a];
          for (int b = 0; b < 3; ++b) { U(c, a, b) = d.U(a, b); V(c, a, b) = d.V(a, b); }
        }
      });
  auto hU = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), U);
  auto hV = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), V);
  auto hS = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), S);
  for (int c = 0; c < n; ++c) {
    Mat3<double> Ud, Vd, Fd;
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) { Ud(a, b) = hU(c, a, b); Vd(a, b) = hV(c, a, b); Fd(a, b) = hF(c, a, b); }
    const Mat3<double> R = Ud * diag3<double>(hS(c, 0), hS(c, 1), hS(c, 2)) * transpose(Vd);
    const double scale = std::max(1.0, frobenius(Fd));
    EXPECT_LT(frobenius(R - Fd) / scale, tol) << "case " << c;
    EXPECT_LT(frobenius(Ud * transpose(Ud) - identity3<double>()), tol) << "case " << c;
    EXPECT_LT(frobenius(Vd * transpose(Vd) - identity3<double>()), tol) << "case " << c;
    EXPECT_NEAR(det(Ud), 1.0, tol) << "case " << c;
    EXPECT_NEAR(det(Vd), 1.0, tol) << "case " << c;
    EXPECT_GE(hS(c, 0), hS(c, 1));
    EXPECT_GE(hS(c, 1) + tol * scale, std::abs(hS(c, 2)));
    EXPECT_GE(hS(c, 1), 0.0);
    // det F = s0 s1 s2: inverted elements carry their sign on s2
    EXPECT_NEAR(hS(c, 0) * hS(c, 1) * hS(c, 2), det(Fd), tol * scale * scale * scale) << "case " << c;
  }
}
}  // namespace

TEST(Svd3, DoubleReconstructsTo1e12) { check_svd<double>(1e-12); }
TEST(Svd3, FloatReconstructsTo1e5) { check_svd<float>(1e-5); }

TEST(Svd3, ZeroMatrixGivesRotationsAndZeroValues) {
  const Svd3<double> d = svd3(zero3<double>());
  EXPECT_EQ(d.s[0], 0.0);
  EXPECT_EQ(d.s[1], 0.0);
  EXPECT_EQ(d.s[2], 0.0);
  EXPECT_NEAR(det(d.U), 1.0, 1e-15);
  EXPECT_NEAR(det(d.V), 1.0, 1e-15);
}
