// The [splat] transform (capture units and axes -> the simulation's metres, z up) and the
// output frames: positions, covariances and view-dependent colour turned consistently, frames
// written back in the capture's frame so they overlay it, and the background written as read.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <random>
#include <unistd.h>

#include "assets/assets.hpp"
#include "io/ply_gaussians.hpp"
#include "kernels/math/rotation.hpp"
#include "kernels/splat/covariance.hpp"
#include "kernels/splat/spherical_harmonics.hpp"
#include "scene/scene.hpp"
#include "splat/selection.hpp"
#include "splat/splat_transform.hpp"
#include "world/run.hpp"

using namespace splatsim;
namespace fs = std::filesystem;

namespace {
const std::string kShared = SPLATSIM_SHARED_DIR;
const std::string kDonut = kShared + "/data/gs/gshairlod_donut_fused.ply";

GaussianCloud random_cloud(std::size_t n, int degree) {
  std::mt19937 rng(7);
  std::normal_distribution<float> N(0.f, 1.f);
  GaussianCloud c;
  c.sh_degree = degree;
  c.resize(n);
  for (float& v : c.xyz) v = N(rng);
  for (float& v : c.normal) v = 0;
  for (float& v : c.f_dc) v = N(rng);
  for (float& v : c.f_rest) v = 0.3f * N(rng);
  for (float& v : c.opacity) v = N(rng);
  for (float& v : c.scale) v = -3 + 0.5f * N(rng);
  for (float& v : c.rot) v = N(rng);
  return c;
}

Mat3<double> cov_of(const GaussianCloud& c, std::size_t g) {
  const Vec3<double> s = vec3<double>(std::exp(double(c.scale[g * 3])), std::exp(double(c.scale[g * 3 + 1])),
                                      std::exp(double(c.scale[g * 3 + 2])));
  const Quat<double> q{c.rot[g * 4], c.rot[g * 4 + 1], c.rot[g * 4 + 2], c.rot[g * 4 + 3]};
  return covariance_from_scale_rot(s, normalized(q));
}

SplatTransform example_transform() {
  SplatTransform tf;
  tf.scale = 2.5;
  tf.R = euler_xyz_deg_to_matrix({30, -50, 70});
  tf.t = {{1.0, -2.0, 0.5}};
  return tf;
}
}  // namespace

TEST(SplatFrame, PositionsCovariancesAndColourTurnConsistently) {
  const GaussianCloud c = random_cloud(200, 3);
  GaussianCloud s = c;
  const SplatTransform tf = example_transform();
  to_simulation_frame(s, tf);
  const auto& R = tf.R;
  const int K = c.rest_per_gaussian() / 3;
  double worst_x = 0, worst_cov = 0, worst_colour = 0;
  for (std::size_t g = 0; g < c.count; ++g) {
    for (int a = 0; a < 3; ++a) {
      double want = tf.t[std::size_t(a)];
      for (int b = 0; b < 3; ++b) want += tf.scale * R[std::size_t(a * 3 + b)] * c.xyz[g * 3 + b];
      worst_x = std::max(worst_x, std::abs(s.xyz[g * 3 + a] - want));
    }
    // Sigma' = s^2 R Sigma R^T.
    const Mat3<double> S0 = cov_of(c, g), S1 = cov_of(s, g);
    double norm = 0;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) norm = std::max(norm, std::abs(tf.scale * tf.scale * S0(i, j)));
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) {
        double want = 0;
        for (int k = 0; k < 3; ++k)
          for (int l = 0; l < 3; ++l) want += R[std::size_t(i * 3 + k)] * S0(k, l) * R[std::size_t(j * 3 + l)];
        worst_cov = std::max(worst_cov, std::abs(S1(i, j) - tf.scale * tf.scale * want) / norm);
      }
    // The colour seen from R d in the simulation equals the capture's seen from d.
    for (int k = 0; k < 8; ++k) {
      Vec3<double> d = vec3<double>(std::cos(0.7 * k), std::sin(0.7 * k) * std::cos(1.3 * k), std::sin(1.3 * k));
      const double len = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
      for (int a = 0; a < 3; ++a) d[a] /= len;
      Vec3<double> e;
      for (int a = 0; a < 3; ++a) e[a] = R[std::size_t(a * 3)] * d[0] + R[std::size_t(a * 3 + 1)] * d[1] + R[std::size_t(a * 3 + 2)] * d[2];
      for (int ch = 0; ch < 3; ++ch) {
        double r0[15], r1[15];
        for (int j = 0; j < K; ++j) {
          r0[j] = c.f_rest[g * std::size_t(3 * K) + std::size_t(ch * K + j)];
          r1[j] = s.f_rest[g * std::size_t(3 * K) + std::size_t(ch * K + j)];
        }
        const double a0 = sh_eval_split(3, double(c.f_dc[g * 3 + ch]), r0, d);
        const double a1 = sh_eval_split(3, double(s.f_dc[g * 3 + ch]), r1, e);
        worst_colour = std::max(worst_colour, std::abs(a1 - a0));
      }
    }
  }
  EXPECT_LT(worst_x, 2e-6);       // float storage of |x| ~ 10
  EXPECT_LT(worst_cov, 2e-6);     // relative to the largest entry
  EXPECT_LT(worst_colour, 2e-6);  // colour units (f_dc ~ 1)
  EXPECT_EQ(std::memcmp(s.opacity.data(), c.opacity.data(), c.count * sizeof(float)), 0);
  EXPECT_EQ(std::memcmp(s.f_dc.data(), c.f_dc.data(), c.f_dc.size() * sizeof(float)), 0);

  GaussianCloud back = s;
  to_capture_frame(back, tf);
  double worst_back = 0;
  for (std::size_t i = 0; i < c.xyz.size(); ++i) worst_back = std::max(worst_back, double(std::abs(back.xyz[i] - c.xyz[i])));
  for (std::size_t i = 0; i < c.scale.size(); ++i) worst_back = std::max(worst_back, double(std::abs(back.scale[i] - c.scale[i])));
  for (std::size_t i = 0; i < c.f_rest.size(); ++i) worst_back = std::max(worst_back, double(std::abs(back.f_rest[i] - c.f_rest[i])));
  for (std::size_t g = 0; g < c.count; ++g) {  // same orientation (the sign of q is free)
    const Mat3<double> A = cov_of(c, g), B = cov_of(back, g);
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) worst_back = std::max(worst_back, std::abs(A(i, j) - B(i, j)) / std::abs(A(i, i)));
  }
  EXPECT_LT(worst_back, 4e-6);
}

namespace {
// The donut as a capture in millimetres with y up: x_capture = R^T x_sim / 0.001, R = Rx(90 deg).
std::string write_capture(const fs::path& dir) {
  GaussianCloud c = read_gaussian_ply(kDonut);
  SplatTransform tf;
  tf.scale = 0.001;
  tf.R = euler_xyz_deg_to_matrix({90, 0, 0});
  to_capture_frame(c, tf);
  const std::string file = (dir / "donut_mm_yup.ply").string();
  write_gaussian_ply(file, c);
  return file;
}

std::string capture_scene(const std::string& file, const std::string& out, double duration) {
  return R"(
[simulation]
duration = )" + std::to_string(duration) + R"(
fps = 25
max_dt = 1e-3
gravity = [0, 0, -9.81]
[domain]
min = [-0.15, -0.15, -0.06]
max = [0.15, 0.15, 0.2]
boundary = "slip"
[mpm]
cell_size = 0.01
[splat]
file = ")" + file + R"("
scale = 0.001
rotation = [90, 0, 0]
[output]
dir = ")" + out + R"("
hdf5 = false
[[object]]
name = "right"
[object.select]
shape = "box"
center = [0.075, 0.0, 0.04]
size = [0.15, 0.3, 0.2]
[object.material]
density = 1000
youngs_modulus = 1e5
poisson_ratio = 0.3
)";
}

bool same_floats(const std::vector<float>& a, const std::vector<float>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0;
}
}  // namespace

TEST(SplatFrame, CaptureInMillimetresWithYUpFallsAlongItsOwnMinusY) {
  const fs::path dir = fs::temp_directory_path() / ("splatsim_frame_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string file = write_capture(dir);
  const GaussianCloud capture = read_gaussian_ply(file);
  const double duration = 0.08;  // s: free fall of 31.4 mm, before the donut reaches the floor
  const Scene scene = parse_scene(capture_scene(file, (dir / "out").string(), duration), (dir / "s.toml").string());
  RunOptions opt;
  opt.out_dir = (dir / "out").string();
  const RunResult r = run_scene(scene, opt);
  ASSERT_EQ(r.frames_written, 3);

  // Which Gaussians the object took: x_sim > 0 - margin, i.e. x_capture > 0 (R = Rx keeps x).
  std::vector<std::uint32_t> moving, still;
  for (std::uint32_t g = 0; g < capture.count; ++g)
    (capture.xyz[g * 3] * 0.001 >= 0.0 ? moving : still).push_back(g);
  // The background: exactly the file's values.
  const GaussianCloud stat = read_gaussian_ply((dir / "out/ply/static.ply").string());
  const GaussianCloud want = capture.subset(still);
  ASSERT_EQ(stat.count, want.count);
  EXPECT_TRUE(same_floats(stat.xyz, want.xyz));
  EXPECT_TRUE(same_floats(stat.scale, want.scale));
  EXPECT_TRUE(same_floats(stat.rot, want.rot));
  EXPECT_TRUE(same_floats(stat.opacity, want.opacity));

  // Frame 0 overlays the capture: the object's Gaussians where the file has them (mm).
  const GaussianCloud f0 = read_gaussian_ply((dir / "out/ply/frame_00000.ply").string());
  ASSERT_EQ(f0.count, moving.size());
  const GaussianCloud mine = capture.subset(moving);
  double worst = 0;
  for (std::size_t i = 0; i < mine.xyz.size(); ++i) worst = std::max(worst, double(std::abs(f0.xyz[i] - mine.xyz[i])));
  EXPECT_LT(worst, 1e-3);  // mm: float round-off of the two transforms (positions ~100 mm)
  // The last frame: fallen 1/2 g t^2 = 31.4 mm along the capture's -y, not along its z or x.
  const GaussianCloud fN = read_gaussian_ply((dir / "out/ply/frame_00002.ply").string());
  ASSERT_EQ(fN.count, moving.size());
  double d[3] = {0, 0, 0};
  for (std::size_t g = 0; g < fN.count; ++g)
    for (int a = 0; a < 3; ++a) d[a] += (fN.xyz[g * 3 + a] - mine.xyz[g * 3 + a]) / double(fN.count);
  const double fall_mm = 0.5 * 9.81 * duration * duration * 1000;
  EXPECT_NEAR(d[1], -fall_mm, 0.03 * fall_mm);
  EXPECT_LT(std::abs(d[0]), 0.5);
  EXPECT_LT(std::abs(d[2]), 0.5);
  fs::remove_all(dir);
}

TEST(SplatFrame, BackgroundOfARigidOnlySceneIsWrittenAsRead) {
  // A domain far smaller than the splat would clamp the scales (diagonal 0.017 m): the
  // background must not see it.
  const fs::path dir = fs::temp_directory_path() / ("splatsim_bg_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  const std::string text = R"(
[simulation]
duration = 0.04
fps = 25
[domain]
min = [0.3, 0.3, 0.3]
max = [0.31, 0.31, 0.31]
[splat]
file = ")" + kDonut + R"("
[output]
dir = ")" + (dir / "out").string() + R"("
hdf5 = false
[[object]]
name = "ball"
solver = "rigid"
shape = "sphere"
center = [0.5, 0.5, 0.5]
radius = 0.05
[object.material]
density = 1000
)";
  const Scene scene = parse_scene(text, (dir / "s.toml").string());
  EXPECT_GT(load_assets(scene).health.absurd_scale, 500u);  // 553 clamped in the simulation's copy
  RunOptions opt;
  opt.out_dir = (dir / "out").string();
  run_scene(scene, opt);
  const GaussianCloud in = read_gaussian_ply(kDonut);
  const GaussianCloud stat = read_gaussian_ply((dir / "out/ply/static.ply").string());
  ASSERT_EQ(stat.count, in.count);
  EXPECT_TRUE(same_floats(stat.xyz, in.xyz));
  EXPECT_TRUE(same_floats(stat.scale, in.scale));
  EXPECT_TRUE(same_floats(stat.rot, in.rot));
  EXPECT_TRUE(same_floats(stat.f_dc, in.f_dc));
  EXPECT_TRUE(same_floats(stat.opacity, in.opacity));
  fs::remove_all(dir);
}

