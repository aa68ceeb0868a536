// Objects cut out of real trained splats: selection counts, filling into particles, Gaussians
// driven by the velocity field, SH and covariance turned with the material, ghosts never exported.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <random>

#include "io/ply_gaussians.hpp"
#include "kernels/math/rotation.hpp"
#include "kernels/splat/covariance.hpp"
#include "kernels/splat/spherical_harmonics.hpp"
#include "plan/plan.hpp"
#include "solvers/mpm/mpm_solver.hpp"
#include "world/run.hpp"
#include "world/world.hpp"

#include "support/scene_world.hpp"
using namespace splatsim;
namespace fs = std::filesystem;

namespace {
const std::string kShared = SPLATSIM_SHARED_DIR;

std::string donut_scene(const std::string& fill_extra) {
  return R"(
[simulation]
duration = 0.1
fps = 20
max_dt = 1e-3
gravity = [0, 0, -9.81]
[domain]
min = [-0.15, -0.15, -0.05]
max = [0.15, 0.15, 0.25]
boundary = "slip"
[mpm]
cell_size = 0.01
[splat]
file = ")" + kShared + R"(/data/gs/gshairlod_donut_fused.ply"
[[object]]
name = "right"
velocity = [0.0, 0.0, 0.5]
[object.select]
shape = "box"
center = [0.075, 0.0, 0.04]
size = [0.15, 0.3, 0.2]
[object.fill]
threshold = 0.3
)" + fill_extra + R"(
[object.material]
density = 1000
youngs_modulus = 1e4
poisson_ratio = 0.3
)";
}

struct SplatSetup : test::SceneWorld {
  explicit SplatSetup(const std::string& text) : SceneWorld(text, "splat_test.toml") {}
  MpmSolver& mpm() { return solver<MpmSolver>("mpm"); }
};
}  // namespace

TEST(SplatObjects, SelectionTakesGaussiansAndTheRestIsStatic) {
  SplatSetup s(donut_scene(""));
  ASSERT_TRUE(s.assets.splat);
  EXPECT_EQ(s.assets.splat->count, 45624u);
  const size_t taken = s.assets.object_gaussians[0].size();
  EXPECT_GT(taken, 20000u);
  EXPECT_EQ(taken + s.assets.static_count(), 45624u);
  for (std::uint32_t g : s.assets.object_gaussians[0]) ASSERT_GE(s.assets.splat->xyz[g * 3], 0.0f);
  const std::string text = plan_text(s.scene, s.plan, &s.assets);
  EXPECT_NE(text.find(std::to_string(taken) + " Gaussians selected"), std::string::npos) << text;
  // The object is simulated as filled particles, and exports exactly its original Gaussians.
  EXPECT_GT(s.mpm().particle_count(), 1000u);
  EXPECT_EQ(s.world->gaussians().count, taken);
}

TEST(SplatObjects, GaussiansRideTheVelocityFieldInFreeFall) {
  SplatSetup s(donut_scene(""));
  const double t = 0.05;  // rises 2.5 cm minus 1.2 cm of gravity: no wall contact
  s.world->advance_to(t);
  const GaussianCloud c = s.world->gaussians();
  const auto& src = s.mpm().tracer_sources();
  const long long n = s.world->steps();
  const double dt = s.world->last_dt();
  ASSERT_NEAR(dt * double(n), t, 1e-12);  // equal substeps
  double worst = 0;
  for (size_t i = 0; i < c.count; ++i) {
    const size_t g = src[i];
    // symplectic Euler with n equal steps: z = z0 + v0 t - g dt^2 n (n + 1) / 2
    const double z = s.assets.splat->xyz[g * 3 + 2] + 0.5 * t - 0.5 * 9.81 * dt * dt * double(n) * double(n + 1);
    worst = std::max(worst, std::abs(c.xyz[i * 3 + 2] - z));
    worst = std::max(worst, double(std::abs(c.xyz[i * 3] - s.assets.splat->xyz[g * 3])));
  }
  EXPECT_LT(worst, 2e-6);  // a uniform velocity field is interpolated exactly (float storage)
}

TEST(SplatObjects, GhostsAreSimulatedButNeverExported) {
  SplatSetup s(donut_scene("interior_gaussians = true\nghost_spacing = 0.3"));
  const size_t simulated = s.mpm().particle_count();
  StateFrame state = s.world->state(0);
  ASSERT_EQ(state.objects.size(), 1u);
  EXPECT_EQ(state.objects[0].count, simulated);  // ghosts are in the state
  const GaussianCloud c = s.world->gaussians();
  SplatSetup plain(donut_scene("interior_gaussians = true"));
  const size_t real_particles = plain.mpm().particle_count();
  EXPECT_GT(simulated, real_particles + 1000) << "ghosts were added";
  // exported: one per real (non-ghost) particle, then the original Gaussians
  EXPECT_EQ(c.count, s.assets.object_gaussians[0].size() + real_particles);
  // Interior Gaussians take the colour and opacity of the nearest original Gaussian.
  const GaussianCloud& src = *s.assets.splat;
  auto hx = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), s.mpm().particles().x);
  size_t checked = 0;
  for (size_t i = 0; i < real_particles && checked < 200; i += 97, ++checked) {
    double best = 1e300;
    size_t nearest = 0;
    for (std::uint32_t g : s.assets.object_gaussians[0]) {
      double d2 = 0;
      for (int a = 0; a < 3; ++a) d2 += std::pow(double(src.xyz[g * 3 + a]) - double(c.xyz[i * 3 + a]), 2);
      if (d2 < best) best = d2, nearest = g;
    }
    for (int a = 0; a < 3; ++a) ASSERT_EQ(c.f_dc[i * 3 + a], src.f_dc[nearest * 3 + a]) << "particle " << i;
    ASSERT_EQ(c.opacity[i], src.opacity[nearest]);
  }
  EXPECT_GT(checked, 20u);
}

TEST(SplatObjects, RigidRotationTurnsCovarianceAndShOfEveryGaussian) {
  // The full-SH real file: degree 3, so the view-dependent colour must turn with the object.
  const std::string text = R"(
[domain]
min = [0.4, -0.1, -2.3]
max = [1.1, 0.35, -1.95]
[mpm]
cell_size = 0.01
[splat]
file = ")" + kShared + R"(/data/gs/supersplat_fruit_drops_minimal.ply"
[[object]]
name = "all"
[object.select]
shape = "box"
center = [0.75, 0.12, -2.13]
size = [0.6, 0.3, 0.3]
[object.material]
density = 1000
youngs_modulus = 1e4
poisson_ratio = 0.3
)";
  SplatSetup s(text);
  ASSERT_EQ(s.assets.splat->sh_degree, 3);
  auto& tr = s.mpm().tracers();
  const int n = tr.size();
  ASSERT_GT(n, 4000);
  // Drive every Gaussian by the same rigid rotation R (as the MPM velocity field of a spinning body would).
  const Quat<double> qr = normalized(Quat<double>{0.8, 0.3, -0.4, 0.33});
  const Mat3<double> R = quat_to_matrix(qr);
  auto hF = Kokkos::create_mirror_view(tr.F);
  for (int i = 0; i < n; ++i)
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) hF(i, a, b) = R(a, b);
  Kokkos::deep_copy(tr.F, hF);
  const GaussianCloud c = s.world->gaussians();
  ASSERT_EQ(c.count, static_cast<size_t>(n));
  ASSERT_EQ(c.sh_degree, 3);
  const auto& src = s.mpm().tracer_sources();
  const GaussianCloud& orig = *s.assets.splat;
  std::mt19937 rng(2);
  std::normal_distribution<double> nd;
  double worst_cov = 0, worst_sh = 0;
  for (int i = 0; i < n; ++i) {
    const size_t g = src[static_cast<size_t>(i)];
    auto cov = [](const GaussianCloud& cl, size_t k) {
      const Quat<double> q{cl.rot[k * 4], cl.rot[k * 4 + 1], cl.rot[k * 4 + 2], cl.rot[k * 4 + 3]};
      return covariance_from_scale_rot(vec3(std::exp(double(cl.scale[k * 3])), std::exp(double(cl.scale[k * 3 + 1])),
                                            std::exp(double(cl.scale[k * 3 + 2]))),
                                       normalized(q));
    };
    const Mat3<double> expect = R * cov(orig, g) * transpose(R);
    worst_cov = std::max(worst_cov, frobenius(cov(c, size_t(i)) - expect) / frobenius(expect));
    for (int k = 0; k < 4; ++k) {
      Vec3<double> d = vec3(nd(rng), nd(rng), nd(rng));
      d = (1.0 / norm(d)) * d;
      const Vec3<double> Rd = R * d;
      for (int ch = 0; ch < 3; ++ch) {
        const double before = sh_eval_split(3, double(orig.f_dc[g * 3 + ch]),
                                            std::vector<double>(orig.f_rest.begin() + long(g * 45 + ch * 15),
                                                                orig.f_rest.begin() + long(g * 45 + ch * 15 + 15)).data(), d);
        const double after = sh_eval_split(3, double(c.f_dc[size_t(i) * 3 + ch]),
                                           std::vector<double>(c.f_rest.begin() + long(size_t(i) * 45 + ch * 15),
                                                               c.f_rest.begin() + long(size_t(i) * 45 + ch * 15 + 15)).data(), Rd);
        worst_sh = std::max(worst_sh, std::abs(after - before));
      }
    }
  }
  EXPECT_LT(worst_cov, 1e-5);
  EXPECT_LT(worst_sh, 1e-5);
}

TEST(SplatObjects, RunWritesStaticBackgroundOnceAndMovingGaussiansEveryFrame) {
  const fs::path out = fs::temp_directory_path() / "splatsim_test_splat_run";
  fs::remove_all(out);
  const Scene scene = parse_scene(donut_scene(""), "splat_test.toml");
  RunOptions opt;
  opt.out_dir = out.string();
  const RunResult r = run_scene(scene, opt);
  EXPECT_EQ(r.frames_written, 3);
  const GaussianCloud st = read_gaussian_ply((out / "ply" / "static.ply").string());
  const GaussianCloud f2 = read_gaussian_ply((out / "ply" / "frame_00002.ply").string());
  EXPECT_EQ(st.count + f2.count, 45624u);
  EXPECT_EQ(f2.sh_degree, 0);      // the splat's own layout is kept
  EXPECT_FALSE(f2.has_normals);
  for (size_t i = 0; i < st.count; ++i) ASSERT_LT(st.xyz[i * 3], 0.0f);  // the left half
  fs::remove_all(out);
}

TEST(SplatObjects, MissingSplatAndEmptySelectionAreBadInput) {
  std::string text = donut_scene("");
  const std::string good = kShared + "/data/gs/gshairlod_donut_fused.ply";
  std::string missing = text;
  missing.replace(missing.find(good), good.size(), "/no/such/file.ply");
  const Scene sm = parse_scene(missing, "splat_test.toml");
  try {
    load_assets(sm);
    FAIL();
  } catch (const SceneError& e) {
    EXPECT_EQ(e.key(), "splat.file");
    EXPECT_GT(e.loc().line, 0);
  }
  std::string empty = text;
  empty.replace(empty.find("center = [0.075, 0.0, 0.04]"), 27, "center = [0.0, 0.0, 0.2]  ");
  empty.replace(empty.find("size = [0.15, 0.3, 0.2]"), 23, "size = [0.01, 0.01, 0.01]");
  const Scene se = parse_scene(empty, "splat_test.toml");
  try {
    load_assets(se);
    FAIL();
  } catch (const SceneError& e) {
    EXPECT_EQ(e.key(), "object[0].select");
    EXPECT_NE(std::string(e.what()).find("selects no Gaussians"), std::string::npos);
  }
}

TEST(SplatObjects, BadGaussiansAreSkippedRepairedOrClampedAndCounted) {
  GaussianCloud c = read_gaussian_ply(kShared + "/data/gs/gshairlod_donut_fused.ply");
  // Three Gaussians of the selected (x > 0) half go bad in three ways.
  std::vector<size_t> right;
  for (size_t g = 0; g < c.count && right.size() < 3; ++g)
    if (c.xyz[g * 3] > 0.02f) right.push_back(g);
  c.xyz[right[0] * 3 + 1] = std::nanf("");
  for (int a = 0; a < 4; ++a) c.rot[right[1] * 4 + a] = 0.0f;
  c.scale[right[2] * 3] = 40.0f;  // exp(40) m
  const fs::path bad = fs::temp_directory_path() / "splatsim_bad_donut.ply";
  write_gaussian_ply(bad.string(), c);
  std::string text = donut_scene("");
  const std::string good = kShared + "/data/gs/gshairlod_donut_fused.ply";
  text.replace(text.find(good), good.size(), bad.string());
  SplatSetup s(text);
  EXPECT_EQ(s.assets.health.non_finite, 1u);
  EXPECT_EQ(s.assets.health.zero_rotation, 1u);
  EXPECT_EQ(s.assets.health.absurd_scale, 1u);
  EXPECT_EQ(s.assets.warnings.size(), 3u);
  const auto& sel = s.assets.object_gaussians[0];
  EXPECT_EQ(std::count(sel.begin(), sel.end(), std::uint32_t(right[0])), 0);  // skipped
  EXPECT_EQ(std::count(sel.begin(), sel.end(), std::uint32_t(right[1])), 1);  // repaired, kept
  EXPECT_LE(s.assets.splat->scale[right[2] * 3], std::log(0.6f));             // clamped to the domain diagonal
  EXPECT_EQ(sel.size() + s.assets.static_count() + 1, c.count);
  // The simulation runs on the repaired data and exports finite Gaussians only.
  s.world->advance_to(0.01);
  const GaussianCloud out = s.world->gaussians();
  for (float v : out.scale) ASSERT_TRUE(std::isfinite(v));
  for (float v : out.xyz) ASSERT_TRUE(std::isfinite(v));
  fs::remove(bad);
}
