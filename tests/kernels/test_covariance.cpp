// Gaussian covariance kernels: deform_gaussian rebuilds F Sigma F^T, covariance round trips,
// pure rotations rotate the quaternion. Computed on TestExecSpace, checked on the host against
// a long-double reference.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "kernels/splat/covariance.hpp"
#include "support/test_space.hpp"

namespace {

using splatsim::GaussianShape;
using splatsim::Mat3;
using splatsim::Quat;
using splatsim::Vec3;
using Space = splatsim::test::TestExecSpace;
using Ld = long double;

// ---- host reference helpers (long double) -------------------------------------------------

struct LMat {
  Ld m[3][3];
};

LMat quat_to_matrix_ld(Ld w, Ld x, Ld y, Ld z) {
  const Ld n = std::sqrt(w * w + x * x + y * y + z * z);
  w /= n; x /= n; y /= n; z /= n;
  LMat R;
  R.m[0][0] = 1 - 2 * (y * y + z * z); R.m[0][1] = 2 * (x * y - w * z);     R.m[0][2] = 2 * (x * z + w * y);
  R.m[1][0] = 2 * (x * y + w * z);     R.m[1][1] = 1 - 2 * (x * x + z * z); R.m[1][2] = 2 * (y * z - w * x);
  R.m[2][0] = 2 * (x * z - w * y);     R.m[2][1] = 2 * (y * z + w * x);     R.m[2][2] = 1 - 2 * (x * x + y * y);
  return R;
}

// R diag(s^2) R^T
LMat cov_ld(const LMat& R, const Ld s[3]) {
  LMat C;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      Ld a = 0;
      for (int k = 0; k < 3; ++k) a += R.m[i][k] * s[k] * s[k] * R.m[j][k];
      C.m[i][j] = a;
    }
  return C;
}

// F C F^T
LMat congruence_ld(const double F[9], const LMat& C) {
  LMat FC, out;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      Ld a = 0;
      for (int k = 0; k < 3; ++k) a += Ld(F[3 * i + k]) * C.m[k][j];
      FC.m[i][j] = a;
    }
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      Ld a = 0;
      for (int k = 0; k < 3; ++k) a += FC.m[i][k] * Ld(F[3 * j + k]);
      out.m[i][j] = a;
    }
  return out;
}

Ld rel_frob(const LMat& a, const LMat& ref) {
  Ld num = 0, den = 0;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      num += (a.m[i][j] - ref.m[i][j]) * (a.m[i][j] - ref.m[i][j]);
      den += ref.m[i][j] * ref.m[i][j];
    }
  return std::sqrt(num / den);
}

// Random rotation matrix (row-major doubles) from a random unit quaternion.
void random_rotation(std::mt19937_64& rng, double R[9]) {
  std::normal_distribution<double> n01(0.0, 1.0);
  const LMat L = quat_to_matrix_ld(n01(rng), n01(rng), n01(rng), n01(rng));
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) R[3 * i + j] = double(L.m[i][j]);
}

void matmul(const double A[9], const double B[9], double C[9]) {
  double T[9];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      double a = 0;
      for (int k = 0; k < 3; ++k) a += A[3 * i + k] * B[3 * k + j];
      T[3 * i + j] = a;
    }
  std::copy(T, T + 9, C);
}

// Random rest Gaussians like trained files: log sigma in [-10, -1] (sigma 4.5e-5 .. 0.37),
// quaternions not normalised (|q| 0.6 .. 2.7).
void random_rest(std::mt19937_64& rng, double sigma[3], double q[4]) {
  std::uniform_real_distribution<double> logs(-10.0, -1.0), qn(0.6, 2.7);
  std::normal_distribution<double> n01(0.0, 1.0);
  for (int k = 0; k < 3; ++k) sigma[k] = std::exp(logs(rng));
  double n = 0;
  for (int k = 0; k < 4; ++k) { q[k] = n01(rng); n += q[k] * q[k]; }
  const double scale = qn(rng) / std::sqrt(n);
  for (int k = 0; k < 4; ++k) q[k] *= scale;
}

// Kinds of deformation gradient in the 1000-sample test.
enum FKind { kGeneral = 0, kNearSingular, kInverted, kRankDeficient, kHugeStretch, kNumKinds };

void random_F(std::mt19937_64& rng, int kind, double F[9]) {
  std::uniform_real_distribution<double> u(-2.0, 2.0), lg(-1.0, 1.0);
  double U[9], V[9], D[9] = {0, 0, 0, 0, 0, 0, 0, 0, 0};
  random_rotation(rng, U);
  random_rotation(rng, V);
  switch (kind) {
    case kGeneral:
      for (int i = 0; i < 9; ++i) F[i] = u(rng);
      return;
    case kNearSingular:  // singular values 1 .. 1e-3 .. 1e-9
      D[0] = std::pow(10.0, lg(rng));
      D[4] = 1e-3 * std::pow(10.0, lg(rng));
      D[8] = 1e-9 * std::pow(10.0, lg(rng));
      break;
    case kInverted:  // det < 0, moderate stretches
      D[0] = std::pow(10.0, lg(rng));
      D[4] = std::pow(10.0, lg(rng));
      D[8] = -std::pow(10.0, lg(rng));
      break;
    case kRankDeficient:  // exactly rank 2 or rank 1 (up to round-off of U D V^T)
      D[0] = std::pow(10.0, lg(rng));
      D[4] = (rng() & 1) ? std::pow(10.0, lg(rng)) : 0.0;
      D[8] = 0.0;
      break;
    default:  // large stretch and compression together, sometimes inverted
      D[0] = 1e3 * std::pow(10.0, lg(rng));
      D[4] = std::pow(10.0, lg(rng));
      D[8] = ((rng() & 1) ? -1e-4 : 1e-4) * std::pow(10.0, lg(rng));
      break;
  }
  double UD[9], Vt[9];
  matmul(U, D, UD);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) Vt[3 * i + j] = V[3 * j + i];
  matmul(UD, Vt, F);
}

double det9(const double F[9]) {
  return F[0] * (F[4] * F[8] - F[5] * F[7]) - F[1] * (F[3] * F[8] - F[5] * F[6]) + F[2] * (F[3] * F[7] - F[4] * F[6]);
}

// Views: inputs F (n x 9), rest sigma (n x 3), rest quat (n x 4); outputs sigma' (n x 3), quat' (n x 4).
using View2 = Kokkos::View<double**, Kokkos::LayoutRight, Space>;

struct DeformFunctor {
  View2 F, s0, q0, s1, q1;
  KOKKOS_INLINE_FUNCTION void operator()(const int i) const {
    Mat3<double> f;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) f(r, c) = F(i, 3 * r + c);
    const Vec3<double> sig = splatsim::vec3(s0(i, 0), s0(i, 1), s0(i, 2));
    const Quat<double> q{q0(i, 0), q0(i, 1), q0(i, 2), q0(i, 3)};
    const GaussianShape<double> g = splatsim::deform_gaussian(f, sig, q);
    for (int k = 0; k < 3; ++k) s1(i, k) = g.sigma[k];
    q1(i, 0) = g.rot.w; q1(i, 1) = g.rot.x; q1(i, 2) = g.rot.y; q1(i, 3) = g.rot.z;
  }
};

// Run deform_gaussian on the device for host arrays (row-major, n rows).
void run_deform(const std::vector<double>& F, const std::vector<double>& s0, const std::vector<double>& q0,
                std::vector<double>& s1, std::vector<double>& q1) {
  const int n = int(s0.size() / 3);
  DeformFunctor fn{View2("F", n, 9), View2("s0", n, 3), View2("q0", n, 4), View2("s1", n, 3), View2("q1", n, 4)};
  auto hF = Kokkos::create_mirror_view(fn.F);
  auto hs0 = Kokkos::create_mirror_view(fn.s0);
  auto hq0 = Kokkos::create_mirror_view(fn.q0);
  for (int i = 0; i < n; ++i) {
    for (int k = 0; k < 9; ++k) hF(i, k) = F[9 * i + k];
    for (int k = 0; k < 3; ++k) hs0(i, k) = s0[3 * i + k];
    for (int k = 0; k < 4; ++k) hq0(i, k) = q0[4 * i + k];
  }
  Kokkos::deep_copy(fn.F, hF);
  Kokkos::deep_copy(fn.s0, hs0);
  Kokkos::deep_copy(fn.q0, hq0);
  Kokkos::parallel_for("deform_gaussian", Kokkos::RangePolicy<Space>(0, n), fn);
  Kokkos::fence();
  auto hs1 = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), fn.s1);
  auto hq1 = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), fn.q1);
  s1.assign(3 * n, 0.0);
  q1.assign(4 * n, 0.0);
  for (int i = 0; i < n; ++i) {
    for (int k = 0; k < 3; ++k) s1[3 * i + k] = hs1(i, k);
    for (int k = 0; k < 4; ++k) q1[4 * i + k] = hq1(i, k);
  }
}

// Hamilton product a * b (w, x, y, z).
void qmul(const double a[4], const double b[4], double out[4]) {
  out[0] = a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3];
  out[1] = a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2];
  out[2] = a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1];
  out[3] = a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0];
}

}  // namespace

TEST(Covariance, DeformRebuildsCongruenceFor1000RandomF) {
  const int n = 1000;
  std::mt19937_64 rng(20240613);
  std::vector<double> F(9 * n), s0(3 * n), q0(4 * n);
  int inverted = 0, near_singular = 0;
  for (int i = 0; i < n; ++i) {
    random_F(rng, i % kNumKinds, &F[9 * i]);
    random_rest(rng, &s0[3 * i], &q0[4 * i]);
    if (det9(&F[9 * i]) < 0) ++inverted;
    if (i % kNumKinds == kNearSingular || i % kNumKinds == kRankDeficient) ++near_singular;
  }
  ASSERT_GE(inverted, 150);  // the kInverted class plus about half of the others
  ASSERT_EQ(near_singular, 400);
  std::vector<double> s1, q1;
  run_deform(F, s0, q0, s1, q1);

  Ld worst = 0;
  int worst_i = -1;
  for (int i = 0; i < n; ++i) {
    const double* q = &q0[4 * i];
    const Ld rest_s[3] = {s0[3 * i], s0[3 * i + 1], s0[3 * i + 2]};
    const LMat ref = congruence_ld(&F[9 * i], cov_ld(quat_to_matrix_ld(q[0], q[1], q[2], q[3]), rest_s));
    const double* qq = &q1[4 * i];
    const Ld qn = std::sqrt(Ld(qq[0]) * qq[0] + Ld(qq[1]) * qq[1] + Ld(qq[2]) * qq[2] + Ld(qq[3]) * qq[3]);
    EXPECT_NEAR(double(qn), 1.0, 1e-14) << "sample " << i;
    EXPECT_GE(qq[0], 0.0) << "sample " << i;
    for (int k = 0; k < 3; ++k) {
      EXPECT_GT(s1[3 * i + k], 0.0) << "sample " << i;
      EXPECT_TRUE(std::isfinite(std::log(s1[3 * i + k]))) << "sample " << i;
    }
    const Ld new_s[3] = {s1[3 * i], s1[3 * i + 1], s1[3 * i + 2]};
    const LMat rebuilt = cov_ld(quat_to_matrix_ld(qq[0], qq[1], qq[2], qq[3]), new_s);
    const Ld err = rel_frob(rebuilt, ref);
    EXPECT_LE(double(err), 1e-10) << "sample " << i << " kind " << i % kNumKinds;
    if (err > worst) { worst = err; worst_i = i; }
  }
  std::printf("deform_gaussian: worst relative Frobenius error of F Sigma F^T over %d samples: %.3g (sample %d)\n",
              n, double(worst), worst_i);
}

TEST(Covariance, IdentityAndPureRotationKeepSigmaAndRotateQuaternion) {
  const int n = 200;
  std::mt19937_64 rng(7);
  std::vector<double> F(9 * n), s0(3 * n), q0(4 * n);
  for (int i = 0; i < n; ++i) {
    if (i < 10) {
      for (int k = 0; k < 9; ++k) F[9 * i + k] = (k % 4 == 0) ? 1.0 : 0.0;  // identity
    } else {
      random_rotation(rng, &F[9 * i]);
    }
    random_rest(rng, &s0[3 * i], &q0[4 * i]);  // unsorted, distinct sigmas
  }
  std::vector<double> s1, q1;
  run_deform(F, s0, q0, s1, q1);
  for (int i = 0; i < n; ++i) {
    for (int k = 0; k < 3; ++k)
      EXPECT_NEAR(s1[3 * i + k] / s0[3 * i + k], 1.0, 1e-12) << "sample " << i << " axis " << k;
    // quaternion of R: Shepperd on the double matrix (reference only needs ~1e-15).
    const double* R = &F[9 * i];
    double qr[4];
    {
      const double tr = R[0] + R[4] + R[8];
      // F is a proper rotation from a quaternion: recover it robustly (largest component).
      const double c[4] = {1 + tr, 1 + R[0] - R[4] - R[8], 1 - R[0] + R[4] - R[8], 1 - R[0] - R[4] + R[8]};
      const int b = int(std::max_element(c, c + 4) - c);
      const double s = 2 * std::sqrt(c[b]);
      if (b == 0) { qr[0] = s / 4; qr[1] = (R[7] - R[5]) / s; qr[2] = (R[2] - R[6]) / s; qr[3] = (R[3] - R[1]) / s; }
      if (b == 1) { qr[0] = (R[7] - R[5]) / s; qr[1] = s / 4; qr[2] = (R[1] + R[3]) / s; qr[3] = (R[2] + R[6]) / s; }
      if (b == 2) { qr[0] = (R[2] - R[6]) / s; qr[1] = (R[1] + R[3]) / s; qr[2] = s / 4; qr[3] = (R[5] + R[7]) / s; }
      if (b == 3) { qr[0] = (R[3] - R[1]) / s; qr[1] = (R[2] + R[6]) / s; qr[2] = (R[5] + R[7]) / s; qr[3] = s / 4; }
    }
    double q0n[4], expect[4];
    const double n0 = std::sqrt(q0[4 * i] * q0[4 * i] + q0[4 * i + 1] * q0[4 * i + 1] + q0[4 * i + 2] * q0[4 * i + 2] +
                                q0[4 * i + 3] * q0[4 * i + 3]);
    for (int k = 0; k < 4; ++k) q0n[k] = q0[4 * i + k] / n0;
    qmul(qr, q0n, expect);
    const double sgn = (expect[0] * q1[4 * i] + expect[1] * q1[4 * i + 1] + expect[2] * q1[4 * i + 2] +
                        expect[3] * q1[4 * i + 3]) < 0 ? -1.0 : 1.0;
    for (int k = 0; k < 4; ++k) EXPECT_NEAR(q1[4 * i + k], sgn * expect[k], 1e-12) << "sample " << i << " comp " << k;
  }
}

namespace {
struct RoundTripFunctor {
  View2 s, q, cov, cov2, s2;
  KOKKOS_INLINE_FUNCTION void operator()(const int i) const {
    const Vec3<double> sig = splatsim::vec3(s(i, 0), s(i, 1), s(i, 2));
    const Quat<double> qq{q(i, 0), q(i, 1), q(i, 2), q(i, 3)};
    const Mat3<double> C = splatsim::covariance_from_scale_rot(sig, qq);
    const GaussianShape<double> g = splatsim::gaussian_from_covariance(C);
    const Mat3<double> C2 = splatsim::covariance(g);
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) {
        cov(i, 3 * r + c) = C(r, c);
        cov2(i, 3 * r + c) = C2(r, c);
      }
    for (int k = 0; k < 3; ++k) s2(i, k) = g.sigma[k];
  }
};
}  // namespace

TEST(Covariance, CovarianceRoundTrip) {
  const int n = 1000;
  std::mt19937_64 rng(99);
  RoundTripFunctor fn{View2("s", n, 3), View2("q", n, 4), View2("cov", n, 9), View2("cov2", n, 9), View2("s2", n, 3)};
  auto hs = Kokkos::create_mirror_view(fn.s);
  auto hq = Kokkos::create_mirror_view(fn.q);
  for (int i = 0; i < n; ++i) {
    double s[3], q[4];
    random_rest(rng, s, q);
    if (i % 10 == 0) s[1] = s[0];  // some with a repeated axis length
    if (i % 25 == 0) s[2] = s[1] = s[0];  // some isotropic
    for (int k = 0; k < 3; ++k) hs(i, k) = s[k];
    for (int k = 0; k < 4; ++k) hq(i, k) = q[k];
  }
  Kokkos::deep_copy(fn.s, hs);
  Kokkos::deep_copy(fn.q, hq);
  Kokkos::parallel_for("cov_round_trip", Kokkos::RangePolicy<Space>(0, n), fn);
  Kokkos::fence();
  auto hc = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), fn.cov);
  auto hc2 = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), fn.cov2);
  auto hs2 = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), fn.s2);
  double worst = 0;
  for (int i = 0; i < n; ++i) {
    double num = 0, den = 0;
    for (int k = 0; k < 9; ++k) {
      num += (hc2(i, k) - hc(i, k)) * (hc2(i, k) - hc(i, k));
      den += hc(i, k) * hc(i, k);
    }
    EXPECT_EQ(hc(i, 1), hc(i, 3));  // exactly symmetric
    EXPECT_EQ(hc(i, 2), hc(i, 6));
    EXPECT_EQ(hc(i, 5), hc(i, 7));
    const double err = std::sqrt(num / den);
    EXPECT_LE(err, 1e-12) << "sample " << i;
    worst = std::max(worst, err);
    // Standard deviations come back sorted descending; the largest is accurate to round-off.
    double in[3] = {hs(i, 0), hs(i, 1), hs(i, 2)};
    std::sort(in, in + 3, [](double a, double b) { return a > b; });
    EXPECT_GE(hs2(i, 0), hs2(i, 1));
    EXPECT_GE(hs2(i, 1), hs2(i, 2));
    EXPECT_NEAR(hs2(i, 0) / in[0], 1.0, 1e-13) << "sample " << i;
    // Smaller ones to eps * (s_max / s)^2 (an eigenvalue's error is eps * lambda_max).
    for (int k = 1; k < 3; ++k) {
      const double tol = 64 * 2.2e-16 * (in[0] / in[k]) * (in[0] / in[k]) + 1e-13;
      EXPECT_NEAR(hs2(i, k) / in[k], 1.0, tol) << "sample " << i << " axis " << k;
    }
  }
  std::printf("covariance round trip: worst relative Frobenius error %.3g\n", worst);
}

namespace {
struct DegenerateFunctor {
  View2 out;
  KOKKOS_INLINE_FUNCTION void operator()(const int i) const {
    Mat3<double> F = splatsim::zero3<double>();
    if (i == 1) F(0, 0) = 1.0;                 // rank 1
    if (i == 2) { F(0, 1) = 2.0; F(1, 2) = -3.0; }  // rank 2
    const Vec3<double> s0 = splatsim::vec3(0.01, 0.002, 0.0003);
    const Quat<double> q0{0.9, 0.1, -0.3, 0.2};
    const GaussianShape<double> g = splatsim::deform_gaussian(F, s0, q0);
    for (int k = 0; k < 3; ++k) out(i, k) = splatsim::kmath::log(g.sigma[k]);
    out(i, 3) = g.rot.w * g.rot.w + g.rot.x * g.rot.x + g.rot.y * g.rot.y + g.rot.z * g.rot.z;
    // Float instantiation: the identity returns the rest shape.
    const GaussianShape<float> gf = splatsim::deform_gaussian(
        splatsim::identity3<float>(), splatsim::vec3(0.01f, 0.002f, 0.0003f), Quat<float>{0.9f, 0.1f, -0.3f, 0.2f});
    for (int k = 0; k < 3; ++k) out(i, 4 + k) = double(gf.sigma[k]);
  }
};
}  // namespace

TEST(Covariance, DegenerateFKeepsLogSigmaFinite) {
  DegenerateFunctor fn{View2("out", 3, 7)};
  Kokkos::parallel_for("degenerate", Kokkos::RangePolicy<Space>(0, 3), fn);
  Kokkos::fence();
  auto h = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), fn.out);
  for (int i = 0; i < 3; ++i) {
    for (int k = 0; k < 3; ++k) EXPECT_TRUE(std::isfinite(h(i, k))) << "case " << i << " axis " << k;
    EXPECT_NEAR(h(i, 3), 1.0, 1e-14);
    EXPECT_NEAR(h(i, 4), 0.01, 1e-8);
    EXPECT_NEAR(h(i, 5), 0.002, 1e-9);
    EXPECT_NEAR(h(i, 6), 0.0003, 1e-10);
  }
  // Rank 1: F maps everything onto x; the two collapsed axes sit at the relative floor.
  const double smax = std::max({h(1, 0), h(1, 1), h(1, 2)});
  int floored = 0;
  for (int k = 0; k < 3; ++k) floored += (h(1, k) < smax + std::log(1e-11)) ? 1 : 0;
  EXPECT_EQ(floored, 2);
}
