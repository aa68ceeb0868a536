// The SPH solver (src/solvers/sph) as the engine sees it: solver = "sph" planned with its
// effects, the exported Gaussians and HDF5 fields, the NaN guard, momentum of a free blob in zero
// gravity, and the CLI at 1 and 2 threads.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "solvers/sph/sph_solver.hpp"
#include "support/hdf5_dataset.hpp"
#include "support/scene_world.hpp"

using namespace splatsim;
namespace fs = std::filesystem;

namespace {

// A water sphere (r = 0.1 m) moving at (1, 0.5, -0.25) m/s in the middle of a 1 m box.
std::string blob(const std::string& method, double gravity, const std::string& material_extra = "") {
  return R"([simulation]
duration = 0.1
fps = 10
max_dt = 2e-3
gravity = [0, 0, )" + std::to_string(gravity) + R"(]
[domain]
min = [0, 0, 0]
max = [1, 1, 1]
[sph]
particle_radius = 0.01
method = ")" + method + R"("
[output]
ply = false
[[object]]
name = "drop"
solver = "sph"
shape = "sphere"
center = [0.4, 0.4, 0.5]
radius = 0.1
velocity = [1, 0.5, -0.25]
color = [0.1, 0.3, 0.9]
opacity = 0.8
[object.material]
density = 1000
)" + material_extra;
}

struct SphRun : test::SceneWorld {
  explicit SphRun(const std::string& text) : SceneWorld(text, "sph.toml") {}
  SphSolver& sph() const { return solver<SphSolver>("sph"); }
};

double momentum(const StateFrame& f, const SphSolver& s, int axis) {
  const auto m = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), s.particles().mass);
  const std::vector<int> at = s.export_order();
  double sum = 0;
  for (size_t q = 0; q < f.objects[0].count; ++q) sum += m(at[q]) * f.objects[0].v[q * 3 + size_t(axis)];
  return sum;
}

}  // namespace

TEST(SphSolver, IsPlannedWithItsEffectsAndExportsGaussiansAndState) {
  const SphRun r(blob("dfsph", -9.81, "viscosity = 1e-3\nxsph = 0.05\n"));
  ASSERT_EQ(r.plan.solvers.size(), 1u);
  EXPECT_EQ(r.plan.solvers[0].solver, "sph");
  const SphSolver& s = r.sph();
  // Lattice points of spacing 2 r inside the sphere: 4/3 pi (0.1 / 0.02)^3 = 523.6 on average.
  EXPECT_NEAR(double(s.particle_count()), 523.6, 30);
  r.world->advance_to(0.02);
  const GaussianCloud c = r.world->gaussians();
  ASSERT_EQ(c.count, s.particle_count());
  const float log_sigma = static_cast<float>(std::log(0.01 * std::cbrt(6 / M_PI)));
  for (size_t g = 0; g < c.count; ++g) {
    for (int a = 0; a < 3; ++a) ASSERT_FLOAT_EQ(c.scale[g * 3 + a], log_sigma);
    ASSERT_EQ(c.rot[g * 4], 1.0f);
    ASSERT_NEAR(0.5 + kShC0 * c.f_dc[g * 3 + 2], 0.9, 1e-6);
    ASSERT_NEAR(c.opacity[g], std::log(0.8 / 0.2), 1e-6);
  }
  const StateFrame f = r.world->state(1);
  ASSERT_EQ(f.objects.size(), 1u);
  const ObjectState& o = f.objects[0];
  EXPECT_EQ(o.solver, "sph");
  ASSERT_EQ(o.scalars.size(), 2u);
  EXPECT_EQ(o.scalars[0].name, "rho");
  EXPECT_EQ(o.scalars[1].name, "p");
  ASSERT_EQ(o.scalars[0].values.size(), o.count);
  double rho_max = 0;
  for (double v : o.scalars[0].values) rho_max = std::max(rho_max, v);
  EXPECT_GT(rho_max, 900);
  EXPECT_LT(rho_max, 1000 * (1 + 0.01));  // incompressible to the solver's tolerance
  // The falling, moving drop: centre of mass moved by v t + g t^2 / 2 (no wall reached).
  double cx = 0, cz = 0;
  for (size_t q = 0; q < o.count; ++q) cx += o.x[q * 3], cz += o.x[q * 3 + 2];
  cx /= double(o.count);
  cz /= double(o.count);
  EXPECT_NEAR(cx, 0.4 + 1 * 0.02, 2e-4);
  EXPECT_NEAR(cz, 0.5 - 0.25 * 0.02 - 0.5 * 9.81 * 0.02 * 0.02, 2e-4);
  // The summary's counters: both solves ran.
  bool has_iterations = false;
  for (const auto& [k, v] : s.counters())
    if (k == "density_iterations") has_iterations = v >= 2.0 * double(s.solve_counters().substeps);
  EXPECT_TRUE(has_iterations);
}

// A non-finite particle stops the run with a NumericalError naming the object, the particle
// (its index in the object, construction order) and the time.
TEST(SphSolver, NonFiniteParticleIsReported) {
  for (const char* method : {"dfsph", "wcsph"}) {
    const SphRun r(blob(method, -9.81));
    r.world->advance_to(0.01);
    SphSolver& s = r.sph();
    const std::vector<int> at = s.export_order();
    test::poison_y(s.particles().x, at[17]);
    try {
      r.world->advance_to(0.02);
      FAIL() << method << ": no error";
    } catch (const NumericalError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("object 'drop' (sph), particle 17"), std::string::npos) << what;
      EXPECT_NE(what.find("at t = "), std::string::npos) << what;
    }
  }
}

// Zero gravity, far from the walls: pressure (both solves), Morris viscosity and XSPH are pair
// forces equal and opposite, so the linear momentum stays what it was to round-off, while the
// drop's particles do move relative to each other (it starts with its surface under-dense).
TEST(SphSolver, FreeBlobKeepsLinearMomentum) {
  for (const char* method : {"dfsph", "wcsph"}) {
    const SphRun r(blob(method, 0.0, "viscosity = 0.01\nxsph = 0.1\n"));
    const StateFrame f0 = r.world->state(0);
    const SphSolver& s = r.sph();
    const double P0[3] = {momentum(f0, s, 0), momentum(f0, s, 1), momentum(f0, s, 2)};
    r.world->advance_to(0.1);
    const StateFrame f = r.world->state(1);
    double worst = 0;
    for (int a = 0; a < 3; ++a) worst = std::max(worst, std::abs(momentum(f, s, a) - P0[a]));
    const double scale = std::abs(P0[0]);
    std::printf("%s: %lld substeps, |dP| = %.3e of |P_x| = %.3e kg m/s\n", method, static_cast<long long>(r.world->steps()), worst, scale);
    EXPECT_LT(worst, 1e-12 * scale) << method;
    EXPECT_GT(r.world->steps(), 40);
  }
}

// The CLI at OMP_NUM_THREADS=1 and 2 on a falling drop hitting the floor (DFSPH, viscous): every
// per-particle sum runs over a neighbour list in a fixed order and the solves' error sums are
// integers, so the runs agree to round-off; asserted below 1e-12 m and 1e-10 m/s.
TEST(SphSolver, TwoThreadsMatchOneThread) {
  const fs::path dir = fs::temp_directory_path() / ("splatsim_sph_threads_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::string scene = blob("dfsph", -9.81, "viscosity = 1e-3\nxsph = 0.02\n");
  scene.replace(scene.find("center = [0.4, 0.4, 0.5]"), 24, "center = [0.4, 0.4, 0.15]");
  scene.replace(scene.find("duration = 0.1"), 14, "duration = 0.2");
  scene.replace(scene.find("fps = 10"), 8, "fps = 5");
  std::ofstream(dir / "drop.toml") << scene;
  std::vector<double> x[2], v[2], p[2];
  for (int threads = 1; threads <= 2; ++threads) {
    const fs::path out = dir / ("out" + std::to_string(threads));
    const std::string cmd = "OMP_NUM_THREADS=" + std::to_string(threads) + " OMP_PROC_BIND=false \"" + SPLATSIM_EXE +
                            "\" run \"" + (dir / "drop.toml").string() + "\" --out \"" + out.string() + "\" > \"" +
                            (dir / "log.txt").string() + "\" 2>&1";
    ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
    x[threads - 1] = test::read_dataset(out / "state/frame_00001.h5", "/objects/drop/x");
    v[threads - 1] = test::read_dataset(out / "state/frame_00001.h5", "/objects/drop/v");
    p[threads - 1] = test::read_dataset(out / "state/frame_00001.h5", "/objects/drop/p");
  }
  ASSERT_GT(x[0].size(), 1500u);
  ASSERT_EQ(x[0].size(), x[1].size());
  ASSERT_EQ(p[0].size() * 3, x[0].size());
  double dx = 0, dv = 0, zmin = 1e9;
  for (size_t i = 0; i < x[0].size(); ++i) {
    dx = std::max(dx, std::abs(x[0][i] - x[1][i]));
    dv = std::max(dv, std::abs(v[0][i] - v[1][i]));
    if (i % 3 == 2) zmin = std::min(zmin, x[0][i]);
  }
  std::printf("1 vs 2 threads: max |dx| %.2e m, max |dv| %.2e m/s (lowest particle z = %.4f m)\n", dx, dv, zmin);
  EXPECT_LT(zmin, 0.01);  // the drop reached the floor
  EXPECT_GE(zmin, 0.005 - 1e-12);  // and stayed r/2 above it
  EXPECT_LT(dx, 1e-12);
  EXPECT_LT(dv, 1e-10);
  fs::remove_all(dir);
}
