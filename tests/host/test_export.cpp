// Export of MPM particles as 3DGS Gaussians (Sigma' = F Sigma_rest F^T) and a full run's outputs.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include <nlohmann/json.hpp>

#include "io/ply_gaussians.hpp"
#include "kernels/math/rotation.hpp"
#include "plan/plan.hpp"
#include "solvers/mpm/mpm_solver.hpp"
#include "world/run.hpp"
#include "world/world.hpp"

using namespace splatsim;
namespace fs = std::filesystem;

namespace {
const char* kScene = R"(
[simulation]
duration = 0.2
fps = 10
max_dt = 1e-3
[domain]
min = [0, 0, 0]
max = [0.5, 0.5, 0.5]
boundary = "sticky"
[mpm]
cell_size = 0.025
[output]
every = 1
[[object]]
name = "cube"
shape = "box"
center = [0.25, 0.25, 0.12]
size = [0.1, 0.1, 0.1]
velocity = [0.5, 0, -1]
color = [0.2, 0.6, 0.9]
opacity = 0.8
[object.material]
density = 800
youngs_modulus = 3e4
poisson_ratio = 0.35
)";
}  // namespace

TEST(Export, GaussiansCarryDeformedCovarianceColourAndOpacity) {
  const Scene scene = parse_scene(kScene, "export.toml");
  const Plan plan = make_plan(scene, SolverRegistry::builtin());
  const Assets assets = load_assets(scene);
  World world(scene, assets, plan);
  world.advance_to(0.15);  // landed and squashed: F far from identity
  const auto* mpm = dynamic_cast<const MpmSolver*>(world.find("mpm"));
  const GaussianCloud c = world.gaussians();
  ASSERT_EQ(c.count, mpm->particle_count());
  EXPECT_EQ(c.sh_degree, 3);
  EXPECT_EQ(c.rest_per_gaussian(), 45);
  auto hx = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), mpm->particles().x);
  auto hF = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), mpm->particles().F);
  auto hV = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), mpm->particles().vol0);
  const std::vector<int> at = mpm->export_order();  // Gaussian p is the particle created p-th (re-sorts move it)
  double worst = 0, max_strain = 0;
  for (size_t p = 0; p < c.count; ++p) {
    const size_t i = static_cast<size_t>(at[p]);
    Mat3<double> F;
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) F(a, b) = hF(i, a, b);
    max_strain = std::max(max_strain, frobenius(F - identity3<double>()));
    const double s0 = std::cbrt(3 * hV(i) / (4 * M_PI));
    const Mat3<double> expect = (s0 * s0) * mul_abt(F, F);
    const Quat<double> q{c.rot[p * 4], c.rot[p * 4 + 1], c.rot[p * 4 + 2], c.rot[p * 4 + 3]};
    const Mat3<double> R = quat_to_matrix(q);
    const Mat3<double> S2 = diag3(std::exp(2.0 * c.scale[p * 3]), std::exp(2.0 * c.scale[p * 3 + 1]),
                                  std::exp(2.0 * c.scale[p * 3 + 2]));
    const Mat3<double> got = R * S2 * transpose(R);
    worst = std::max(worst, frobenius(got - expect) / frobenius(expect));
    for (int a = 0; a < 3; ++a) ASSERT_EQ(c.xyz[p * 3 + a], static_cast<float>(hx(i, a)));
    EXPECT_NEAR(0.5 + kShC0 * c.f_dc[p * 3 + 2], 0.9, 1e-6);
    EXPECT_NEAR(1 / (1 + std::exp(-c.opacity[p])), 0.8, 1e-6);
  }
  EXPECT_GT(max_strain, 0.05) << "the test needs a deformed state";
  EXPECT_LT(worst, 1e-5);  // float storage of log-scale and quaternion
}

TEST(Export, RunWritesEveryFrameStateAndSummary) {
  const fs::path out = fs::temp_directory_path() / "splatsim_test_export_run";
  fs::remove_all(out);
  Scene scene = parse_scene(kScene, "export.toml");
  RunOptions opt;
  opt.out_dir = out.string();
  const RunResult r = run_scene(scene, opt);
  EXPECT_EQ(r.frames_written, 3);  // frames 0, 1, 2 at 10 fps over 0.2 s
  for (int f = 0; f <= 2; ++f) {
    char name[32];
    std::snprintf(name, sizeof name, "frame_%05d", f);
    const GaussianCloud c = read_gaussian_ply((out / "ply" / (std::string(name) + ".ply")).string());
    EXPECT_EQ(c.count, r.particles);
    EXPECT_TRUE(fs::exists(out / "state" / (std::string(name) + ".h5")));
  }
  EXPECT_TRUE(fs::exists(out / "state.xdmf"));
  std::ifstream in(out / "summary.json");
  const nlohmann::json j = nlohmann::json::parse(in);
  EXPECT_EQ(j["status"], "ok");
  EXPECT_EQ(j["frames_written"], 3);
  EXPECT_EQ(j["particles"], r.particles);
  EXPECT_EQ(j["substeps"], r.substeps);
  EXPECT_NEAR(j["simulated_seconds"].get<double>(), 0.2, 1e-12);
  EXPECT_EQ(j["solvers"].size(), 1u);
  EXPECT_EQ(j["solvers"][0]["name"], "mpm");
  for (const auto& e : fs::recursive_directory_iterator(out)) EXPECT_NE(e.path().extension(), ".tmp") << e.path();
  fs::remove_all(out);
}
