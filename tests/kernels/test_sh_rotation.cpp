// SH basis (3DGS eval_sh conventions) and SH coefficient rotation, computed on TestExecSpace and
// checked on the host:
//  - sh_basis / sh_eval match the eval_sh polynomials written out independently below;
//  - rotated coefficients reproduce the colour: sum k'_i Y_i(R d) = sum k_i Y_i(d) (200 dirs);
//  - band matrices: D(I) = I, D orthogonal, D(R1 R2) = D(R1) D(R2), D(R^T) = D(R)^T,
//    D_1 = signed permutation of R, rotations by 2 pi (and (2 pi / 5)^5) give I, D(-I) = (-1)^l I;
//  - rotate_sh (one channel) = band matrices applied to the coefficients.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "splat/sh_tables.hpp"
#include "support/test_space.hpp"

namespace {

using splatsim::Mat3;
using splatsim::ShRotationTables;
using splatsim::Vec3;
using Space = splatsim::test::TestExecSpace;
using Ld = long double;

constexpr double kPi = 3.14159265358979323846;

// ---- host helpers ----------------------------------------------------------------------------

// Row-major 3x3 rotation from a random unit quaternion (uniform on SO(3)).
void random_rotation(std::mt19937_64& rng, double R[9]) {
  std::normal_distribution<double> n01(0.0, 1.0);
  Ld w = n01(rng), x = n01(rng), y = n01(rng), z = n01(rng);
  const Ld n = std::sqrt(w * w + x * x + y * y + z * z);
  w /= n; x /= n; y /= n; z /= n;
  const Ld M[9] = {1 - 2 * (y * y + z * z), 2 * (x * y - w * z),     2 * (x * z + w * y),
                   2 * (x * y + w * z),     1 - 2 * (x * x + z * z), 2 * (y * z - w * x),
                   2 * (x * z - w * y),     2 * (y * z + w * x),     1 - 2 * (x * x + y * y)};
  for (int i = 0; i < 9; ++i) R[i] = double(M[i]);
}

// Rodrigues: rotation by angle about the unit axis a.
void axis_angle(const double a[3], double angle, double R[9]) {
  const double c = std::cos(angle), s = std::sin(angle), t = 1 - c;
  const double x = a[0], y = a[1], z = a[2];
  const double M[9] = {t * x * x + c,     t * x * y - s * z, t * x * z + s * y,
                       t * x * y + s * z, t * y * y + c,     t * y * z - s * x,
                       t * x * z - s * y, t * y * z + s * x, t * z * z + c};
  std::copy(M, M + 9, R);
}

void random_unit(std::mt19937_64& rng, double d[3]) {
  std::normal_distribution<double> n01(0.0, 1.0);
  double n = 0;
  do {
    for (int k = 0; k < 3; ++k) d[k] = n01(rng);
    n = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
  } while (n < 1e-3);
  for (int k = 0; k < 3; ++k) d[k] /= n;
}

void matmul3(const double A[9], const double B[9], double C[9]) {
  double T[9];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      double s = 0;
      for (int k = 0; k < 3; ++k) s += A[3 * i + k] * B[3 * k + j];
      T[3 * i + j] = s;
    }
  std::copy(T, T + 9, C);
}

// eval_sh of INRIA gaussian-splatting (utils/sh_utils.py), written out on its own: the 16
// basis values at (x, y, z), long double.
void eval_sh_reference(Ld x, Ld y, Ld z, Ld out[16]) {
  const Ld C0 = 0.28209479177387814L;
  const Ld C1 = 0.4886025119029199L;
  const Ld C2[5] = {1.0925484305920792L, -1.0925484305920792L, 0.31539156525252005L, -1.0925484305920792L,
                    0.5462742152960396L};
  const Ld C3[7] = {-0.5900435899266435L, 2.890611442640554L, -0.4570457994644658L, 0.3731763325901154L,
                    -0.4570457994644658L, 1.445305721320277L, -0.5900435899266435L};
  const Ld xx = x * x, yy = y * y, zz = z * z, xy = x * y, yz = y * z, xz = x * z;
  out[0] = C0;
  out[1] = -C1 * y;
  out[2] = C1 * z;
  out[3] = -C1 * x;
  out[4] = C2[0] * xy;
  out[5] = C2[1] * yz;
  out[6] = C2[2] * (2.0L * zz - xx - yy);
  out[7] = C2[3] * xz;
  out[8] = C2[4] * (xx - yy);
  out[9] = C3[0] * y * (3 * xx - yy);
  out[10] = C3[1] * xy * z;
  out[11] = C3[2] * y * (4 * zz - xx - yy);
  out[12] = C3[3] * z * (2 * zz - 3 * xx - 3 * yy);
  out[13] = C3[4] * x * (4 * zz - xx - yy);
  out[14] = C3[5] * z * (xx - yy);
  out[15] = C3[6] * x * (xx - 3 * yy);
}

template <class T>
using View1 = Kokkos::View<T*, Kokkos::LayoutRight, Space>;
template <class T>
using View2 = Kokkos::View<T**, Kokkos::LayoutRight, Space>;
template <class T>
using View3 = Kokkos::View<T***, Kokkos::LayoutRight, Space>;

template <class T>
KOKKOS_INLINE_FUNCTION Mat3<T> load_mat(const View2<T>& R, int i) {
  Mat3<T> M;
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) M(a, b) = R(i, 3 * a + b);
  return M;
}

template <class T>
View2<T> to_device(const std::vector<double>& h, int rows, int cols, const char* label) {
  View2<T> v(std::string(label), rows, cols);
  auto m = Kokkos::create_mirror_view(v);
  for (int i = 0; i < rows; ++i)
    for (int j = 0; j < cols; ++j) m(i, j) = T(h[size_t(i) * cols + j]);
  Kokkos::deep_copy(v, m);
  return v;
}

template <class T>
std::vector<double> to_host(const View2<T>& v) {
  auto m = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), v);
  std::vector<double> h(v.extent(0) * v.extent(1));
  for (size_t i = 0; i < v.extent(0); ++i)
    for (size_t j = 0; j < v.extent(1); ++j) h[i * v.extent(1) + j] = double(m(i, j));
  return h;
}

// ---- basis --------------------------------------------------------------------------------

template <class T>
void check_basis(double tol_basis, double tol_eval) {
  std::mt19937_64 rng(7);
  std::vector<double> dirs = {1, 0, 0, 0, 1, 0, 0, 0, 1, -1, 0, 0, 0.6, -0.8, 0};
  {
    const double s = 1 / std::sqrt(3.0);
    for (double v : {s, -s, s}) dirs.push_back(v);
  }
  for (int q = 0; q < 10; ++q) {
    double d[3];
    random_unit(rng, d);
    dirs.insert(dirs.end(), d, d + 3);
  }
  const int nd = int(dirs.size() / 3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<double> coeffs(16);
  for (auto& c : coeffs) c = u(rng);

  View2<T> D = to_device<T>(dirs, nd, 3, "dirs");
  View2<T> K = to_device<T>(coeffs, 1, 16, "coeffs");
  View2<T> basis("basis", nd, 16), evals("evals", nd, 5);  // evals: sh_eval degree 0..3, split deg 3
  Kokkos::parallel_for(
      "sh_basis", Kokkos::RangePolicy<Space>(0, nd), KOKKOS_LAMBDA(const int q) {
        const Vec3<T> d = splatsim::vec3(D(q, 0), D(q, 1), D(q, 2));
        T b[16];
        splatsim::sh_basis(3, d, b);
        for (int i = 0; i < 16; ++i) basis(q, i) = b[i];
        T k[16];
        for (int i = 0; i < 16; ++i) k[i] = K(0, i);
        for (int deg = 0; deg <= 3; ++deg) evals(q, deg) = splatsim::sh_eval(deg, k, d);
        evals(q, 4) = splatsim::sh_eval_split(3, k[0], k + 1, d);
      });
  Kokkos::fence();
  const auto hb = to_host(basis), he = to_host(evals);
  double worst_b = 0, worst_e = 0;
  for (int q = 0; q < nd; ++q) {
    Ld ref[16];
    eval_sh_reference(Ld(T(dirs[3 * q])), Ld(T(dirs[3 * q + 1])), Ld(T(dirs[3 * q + 2])), ref);
    for (int i = 0; i < 16; ++i) worst_b = std::max(worst_b, double(std::fabs(Ld(hb[16 * q + i]) - ref[i])));
    for (int deg = 0; deg <= 3; ++deg) {
      Ld s = 0;
      for (int i = 0; i < (deg + 1) * (deg + 1); ++i) s += Ld(T(coeffs[i])) * ref[i];
      worst_e = std::max(worst_e, double(std::fabs(Ld(he[5 * q + deg]) - s)));
      if (deg == 3) worst_e = std::max(worst_e, double(std::fabs(Ld(he[5 * q + 4]) - s)));
    }
  }
  EXPECT_LE(worst_b, tol_basis);
  EXPECT_LE(worst_e, tol_eval);
  std::printf("[sh_basis %s] worst basis error %.3e, worst sh_eval error %.3e\n", sizeof(T) == 4 ? "float" : "double",
              worst_b, worst_e);
}

TEST(ShBasis, MatchesEvalShPolynomialsDouble) { check_basis<double>(1e-15, 1e-14); }
TEST(ShBasis, MatchesEvalShPolynomialsFloat) { check_basis<float>(1e-6, 2e-6); }

TEST(ShBasis, Orthonormality) {
  // Monte Carlo is too coarse; use a product Gauss-Legendre (cos theta) x uniform (phi) rule,
  // exact for polynomials of degree <= 6 on the sphere with 8 x 16 nodes.
  const int nt = 8, np = 16;
  const double gx[8] = {-0.9602898564975363, -0.7966664774136267, -0.5255324099163290, -0.1834346424956498,
                        0.1834346424956498,  0.5255324099163290,  0.7966664774136267,  0.9602898564975363};
  const double gw[8] = {0.1012285362903763, 0.2223810344533745, 0.3137066458778873, 0.3626837833783620,
                        0.3626837833783620, 0.3137066458778873, 0.2223810344533745, 0.1012285362903763};
  double G[16][16] = {};
  for (int a = 0; a < nt; ++a)
    for (int b = 0; b < np; ++b) {
      const double ct = gx[a], st = std::sqrt(1 - ct * ct), ph = 2 * kPi * (b + 0.5) / np;
      double y[16];
      splatsim::sh_basis(3, splatsim::vec3(st * std::cos(ph), st * std::sin(ph), ct), y);
      const double w = gw[a] * 2 * kPi / np;
      for (int i = 0; i < 16; ++i)
        for (int j = 0; j < 16; ++j) G[i][j] += w * y[i] * y[j];
    }
  double worst = 0;
  for (int i = 0; i < 16; ++i)
    for (int j = 0; j < 16; ++j) worst = std::max(worst, std::fabs(G[i][j] - (i == j ? 1.0 : 0.0)));
  EXPECT_LE(worst, 1e-12);
}

// ---- colour invariance under rotate_sh_coefficients ------------------------------------------

// Rotates f_rest of n Gaussians on the device and evaluates, per Gaussian, channel and one of
// nd directions d: |sum k'_i Y_i(R d) - sum k_i Y_i(d)| in T.  Returns the worst error.
template <class T>
double colour_invariance(int degree, int n, int nd, bool improper, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const int K = splatsim::sh::num_rest(degree);
  std::vector<double> R(9 * size_t(n)), dc(3 * size_t(n)), rest(3 * size_t(K) * n), dirs(3 * size_t(nd));
  for (int i = 0; i < n; ++i) {
    random_rotation(rng, &R[9 * i]);
    if (improper && (i % 2 == 1))
      for (int k = 0; k < 9; ++k) R[9 * i + k] = -R[9 * i + k];  // det -1
  }
  for (auto& v : dc) v = u(rng);
  for (auto& v : rest) v = u(rng);
  for (int q = 0; q < nd; ++q) random_unit(rng, &dirs[3 * q]);

  View3<T> Rv("R", n, 3, 3);
  {
    auto h = Kokkos::create_mirror_view(Rv);
    for (int i = 0; i < n; ++i)
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) h(i, a, b) = T(R[9 * i + 3 * a + b]);
    Kokkos::deep_copy(Rv, h);
  }
  View2<T> DC = to_device<T>(dc, n, 3, "dc");
  View2<T> rest0 = to_device<T>(rest, n, 3 * K, "rest0");
  View2<T> rest1 = to_device<T>(rest, n, 3 * K, "rest1");
  View2<T> D = to_device<T>(dirs, nd, 3, "dirs");

  splatsim::splat::rotate_sh_coefficients(Space(), Rv, degree, rest1, splatsim::sh_rotation_tables());

  View1<T> err("err", size_t(n) * nd * 3);
  Kokkos::parallel_for(
      "colour_invariance", Kokkos::RangePolicy<Space>(0, n * nd), KOKKOS_LAMBDA(const int t) {
        const int i = t / nd, q = t % nd;
        const Vec3<T> d = splatsim::vec3(D(q, 0), D(q, 1), D(q, 2));
        Mat3<T> Ri;
        for (int a = 0; a < 3; ++a)
          for (int b = 0; b < 3; ++b) Ri(a, b) = Rv(i, a, b);
        const Vec3<T> Rd = Ri * d;
        for (int c = 0; c < 3; ++c) {
          const T before = splatsim::sh_eval_split(degree, DC(i, c), &rest0(i, c * K), d);
          const T after = splatsim::sh_eval_split(degree, DC(i, c), &rest1(i, c * K), Rd);
          err(3 * size_t(t) + c) = splatsim::kmath::fabs(after - before);
        }
      });
  Kokkos::fence();
  double worst = 0;
  Kokkos::parallel_reduce(
      "max_err", Kokkos::RangePolicy<Space>(0, int(err.extent(0))),
      KOKKOS_LAMBDA(const int t, double& m) {
        const double e = double(err(t));
        m = (e > m || e != e) ? e : m;  // NaN propagates
      },
      Kokkos::Max<double>(worst));
  // The coefficients did change (not a no-op), unless all rotations are trivial.
  const auto h0 = to_host(rest0), h1 = to_host(rest1);
  double moved = 0;
  for (size_t k = 0; k < h0.size(); ++k) moved = std::max(moved, std::fabs(h0[k] - h1[k]));
  EXPECT_GT(moved, 1e-2);
  return worst;
}

TEST(ShRotation, ColourInvarianceDouble) {
  for (int degree = 1; degree <= 3; ++degree) {
    const double e = colour_invariance<double>(degree, 32, 200, false, 100 + degree);
    std::printf("[colour double] degree %d: worst |c'(Rd) - c(d)| = %.3e\n", degree, e);
    EXPECT_LE(e, 1e-10) << "degree " << degree;
  }
}

TEST(ShRotation, ColourInvarianceFloat) {
  for (int degree = 1; degree <= 3; ++degree) {
    const double e = colour_invariance<float>(degree, 32, 200, false, 200 + degree);
    std::printf("[colour float]  degree %d: worst |c'(Rd) - c(d)| = %.3e\n", degree, e);
    EXPECT_LE(e, 1e-5) << "degree " << degree;
  }
}

TEST(ShRotation, ColourInvarianceImproperDouble) {
  const double e = colour_invariance<double>(3, 16, 200, true, 300);
  std::printf("[colour double, det -1 half] degree 3: worst error %.3e\n", e);
  EXPECT_LE(e, 1e-10);
}

TEST(ShRotation, DegreeZeroAndBadArguments) {
  View3<double> R("R", 2, 3, 3);
  View2<double> rest0("rest0", 2, 0), rest3("rest3", 2, 45), rest_bad("rest_bad", 2, 44);
  const auto& tab = splatsim::sh_rotation_tables();
  EXPECT_NO_THROW(splatsim::splat::rotate_sh_coefficients(Space(), R, 0, rest0, tab));
  EXPECT_THROW(splatsim::splat::rotate_sh_coefficients(Space(), R, 4, rest3, tab), std::invalid_argument);
  EXPECT_THROW(splatsim::splat::rotate_sh_coefficients(Space(), R, 3, rest_bad, tab), std::invalid_argument);
  View3<double> R1("R1", 1, 3, 3);
  EXPECT_THROW(splatsim::splat::rotate_sh_coefficients(Space(), R1, 3, rest3, tab), std::invalid_argument);
}

// ---- band matrices ----------------------------------------------------------------------------

constexpr int kBandOff[4] = {0, 0, 9, 34};  // offset of D_l in an 83-value row (9 + 25 + 49)

// D_1, D_2, D_3 of each rotation (rows of R: 9 values, row-major), computed on the device.
template <class T>
std::vector<double> band_matrices(const std::vector<double>& R) {
  const int n = int(R.size() / 9);
  View2<T> Rv = to_device<T>(R, n, 9, "R");
  View2<T> Dv("D", n, 83);
  const ShRotationTables tab = splatsim::sh_rotation_tables();
  Kokkos::parallel_for(
      "band_matrices", Kokkos::RangePolicy<Space>(0, n), KOKKOS_LAMBDA(const int i) {
        const Mat3<T> M = load_mat(Rv, i);
        T D[49];
        int off = 0;
        for (int l = 1; l <= 3; ++l) {
          splatsim::sh_band_rotation_matrix(M, l, tab, D);
          for (int k = 0; k < (2 * l + 1) * (2 * l + 1); ++k) Dv(i, off + k) = D[k];
          off += (2 * l + 1) * (2 * l + 1);
        }
      });
  Kokkos::fence();
  return to_host(Dv);
}

const double* band(const std::vector<double>& D, int i, int l) { return &D[83 * size_t(i) + kBandOff[l]]; }

double dist_identity(const double* A, int n, double sign = 1.0) {
  double w = 0;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) w = std::max(w, std::fabs(A[i * n + j] - (i == j ? sign : 0.0)));
  return w;
}

double orth_error(const double* A, int n) {
  double w = 0;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      double s = 0;
      for (int k = 0; k < n; ++k) s += A[i * n + k] * A[j * n + k];
      w = std::max(w, std::fabs(s - (i == j ? 1.0 : 0.0)));
    }
  return w;
}

TEST(ShRotation, BandMatrixProperties) {
  std::mt19937_64 rng(11);
  const int nr = 40;
  // Layout of R: [0] identity, [1] -I, then triples (R1, R2, R1 R2), then pairs (R, R^T).
  std::vector<double> R = {1, 0, 0, 0, 1, 0, 0, 0, 1, -1, 0, 0, 0, -1, 0, 0, 0, -1};
  for (int t = 0; t < nr; ++t) {
    double a[9], b[9], ab[9];
    random_rotation(rng, a);
    random_rotation(rng, b);
    matmul3(a, b, ab);
    R.insert(R.end(), a, a + 9);
    R.insert(R.end(), b, b + 9);
    R.insert(R.end(), ab, ab + 9);
  }
  const int pair0 = int(R.size() / 9);
  for (int t = 0; t < nr; ++t) {
    double a[9], at[9];
    random_rotation(rng, a);
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) at[3 * i + j] = a[3 * j + i];
    R.insert(R.end(), a, a + 9);
    R.insert(R.end(), at, at + 9);
  }
  const std::vector<double> D = band_matrices<double>(R);

  double w_id = 0, w_neg = 0, w_orth = 0, w_hom = 0, w_tr = 0;
  for (int l = 1; l <= 3; ++l) {
    const int n = 2 * l + 1;
    w_id = std::max(w_id, dist_identity(band(D, 0, l), n));
    w_neg = std::max(w_neg, dist_identity(band(D, 1, l), n, (l % 2) ? -1.0 : 1.0));
    for (int i = 2; i < int(R.size() / 9); ++i) w_orth = std::max(w_orth, orth_error(band(D, i, l), n));
    for (int t = 0; t < nr; ++t) {
      const double *A = band(D, 2 + 3 * t, l), *B = band(D, 3 + 3 * t, l), *AB = band(D, 4 + 3 * t, l);
      for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j) {
          double s = 0;
          for (int k = 0; k < n; ++k) s += A[i * n + k] * B[k * n + j];
          w_hom = std::max(w_hom, std::fabs(s - AB[i * n + j]));
        }
      const double *P = band(D, pair0 + 2 * t, l), *Pt = band(D, pair0 + 2 * t + 1, l);
      for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j) w_tr = std::max(w_tr, std::fabs(P[i * n + j] - Pt[j * n + i]));
    }
  }
  std::printf("[band matrices double] |D(I)-I| %.3e  |D(-I)-(-1)^l I| %.3e  |DD^T-I| %.3e  "
              "|D(R1R2)-D(R1)D(R2)| %.3e  |D(R^T)-D(R)^T| %.3e\n",
              w_id, w_neg, w_orth, w_hom, w_tr);
  EXPECT_LE(w_id, 1e-14);
  EXPECT_LE(w_neg, 1e-14);
  EXPECT_LE(w_orth, 1e-13);
  EXPECT_LE(w_hom, 1e-13);
  EXPECT_LE(w_tr, 1e-13);
}

TEST(ShRotation, BandMatrixOrthogonalFloat) {
  std::mt19937_64 rng(12);
  std::vector<double> R;
  for (int t = 0; t < 64; ++t) {
    double a[9];
    random_rotation(rng, a);
    R.insert(R.end(), a, a + 9);
  }
  const std::vector<double> D = band_matrices<float>(R);
  double w = 0;
  for (int i = 0; i < 64; ++i)
    for (int l = 1; l <= 3; ++l) w = std::max(w, orth_error(band(D, i, l), 2 * l + 1));
  std::printf("[band matrices float] |DD^T-I| %.3e\n", w);
  EXPECT_LE(w, 2e-6);
}

// Y_1 = C1 (-y, z, -x) = C1 P d, so D_1 = P R P^T: D_1[i][j] = s_i s_j R[pi_i][pi_j].
TEST(ShRotation, DegreeOneIsSignedPermutationOfR) {
  std::mt19937_64 rng(13);
  std::vector<double> R;
  for (int t = 0; t < 50; ++t) {
    double a[9];
    random_rotation(rng, a);
    R.insert(R.end(), a, a + 9);
  }
  const std::vector<double> D = band_matrices<double>(R);
  const int pi[3] = {1, 2, 0};
  const double s[3] = {-1, 1, -1};
  double w = 0;
  for (int t = 0; t < 50; ++t) {
    const double* D1 = band(D, t, 1);
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) w = std::max(w, std::fabs(D1[3 * i + j] - s[i] * s[j] * R[9 * t + 3 * pi[i] + pi[j]]));
  }
  std::printf("[degree 1] |D_1 - P R P^T| %.3e\n", w);
  EXPECT_LE(w, 1e-15);
}

TEST(ShRotation, FullTurnIsIdentity) {
  std::mt19937_64 rng(14);
  // Rotations by 2 pi about random axes (and the coordinate axes), and by 2 pi / 5 (applied
  // five times on the host).
  std::vector<double> R;
  std::vector<double> axes = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  for (int t = 0; t < 10; ++t) {
    double a[3];
    random_unit(rng, a);
    axes.insert(axes.end(), a, a + 3);
  }
  const int na = int(axes.size() / 3);
  for (int t = 0; t < na; ++t) {
    double M[9];
    axis_angle(&axes[3 * t], 2 * kPi, M);
    R.insert(R.end(), M, M + 9);
  }
  for (int t = 0; t < na; ++t) {
    double M[9];
    axis_angle(&axes[3 * t], 2 * kPi / 5, M);
    R.insert(R.end(), M, M + 9);
  }
  const std::vector<double> D = band_matrices<double>(R);
  double w_full = 0, w_fifth = 0, w_not_id = 1e300;
  for (int l = 1; l <= 3; ++l) {
    const int n = 2 * l + 1;
    for (int t = 0; t < na; ++t) {
      w_full = std::max(w_full, dist_identity(band(D, t, l), n));
      const double* F = band(D, na + t, l);
      w_not_id = std::min(w_not_id, dist_identity(F, n));
      std::vector<double> P(n * n, 0.0), Q(n * n);
      for (int i = 0; i < n; ++i) P[i * n + i] = 1;
      for (int r = 0; r < 5; ++r) {
        for (int i = 0; i < n; ++i)
          for (int j = 0; j < n; ++j) {
            double s = 0;
            for (int k = 0; k < n; ++k) s += F[i * n + k] * P[k * n + j];
            Q[i * n + j] = s;
          }
        P = Q;
      }
      w_fifth = std::max(w_fifth, dist_identity(P.data(), n));
    }
  }
  std::printf("[full turn] |D(rot 2pi) - I| %.3e  |D(rot 2pi/5)^5 - I| %.3e  (min |D(rot 2pi/5) - I| %.3f)\n",
              w_full, w_fifth, w_not_id);
  EXPECT_LE(w_full, 1e-14);
  EXPECT_LE(w_fifth, 1e-13);
  EXPECT_GT(w_not_id, 0.1);
}

// rotate_sh (degree 3, one channel of 15 values per row) on the device.
std::vector<double> rotate_sh_on_device(const std::vector<double>& R, const std::vector<double>& k) {
  const int n = int(R.size() / 9);
  View2<double> Rv = to_device<double>(R, n, 9, "R");
  View2<double> kv = to_device<double>(k, n, 15, "k");
  const ShRotationTables tab = splatsim::sh_rotation_tables();
  Kokkos::parallel_for(
      "rotate_sh", Kokkos::RangePolicy<Space>(0, n), KOKKOS_LAMBDA(const int i) {
        double c[15];
        for (int j = 0; j < 15; ++j) c[j] = kv(i, j);
        splatsim::rotate_sh(load_mat(Rv, i), 3, tab, c);
        for (int j = 0; j < 15; ++j) kv(i, j) = c[j];
      });
  Kokkos::fence();
  return to_host(kv);
}

// rotate_sh on one channel = the band matrices applied to its coefficients.
TEST(ShRotation, RotateShMatchesBandMatrices) {
  std::mt19937_64 rng(15);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const int n = 20;
  std::vector<double> R, k(15 * size_t(n));
  for (int t = 0; t < n; ++t) {
    double a[9];
    random_rotation(rng, a);
    R.insert(R.end(), a, a + 9);
  }
  for (auto& v : k) v = u(rng);
  const std::vector<double> D = band_matrices<double>(R);
  const std::vector<double> k1 = rotate_sh_on_device(R, k);
  double w = 0;
  for (int t = 0; t < n; ++t)
    for (int l = 1; l <= 3; ++l) {
      const int m = 2 * l + 1, o = l * l - 1;
      const double* Dl = band(D, t, l);
      for (int i = 0; i < m; ++i) {
        double s = 0;
        for (int j = 0; j < m; ++j) s += Dl[i * m + j] * k[15 * t + o + j];
        w = std::max(w, std::fabs(s - k1[15 * t + o + i]));
      }
    }
  EXPECT_LE(w, 1e-13);
}

}  // namespace
