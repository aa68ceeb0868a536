// Position-based fluids in the XPBD solver (Macklin & Mueller 2013; issue 12): a water block
// settles in a tank and keeps its rest density (the compression the density constraints correct,
// mean and worst); a tall column is stable with the default substeps; the scene path builds a
// fluid block (and its memory estimate matches); 1 thread = 2 threads bit for bit (every PBF kernel
// reads a snapshot, the neighbour lists are in cell-walk order).
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <vector>

#include "solvers/xpbd/xpbd_solver.hpp"
#include "support/hdf5_dataset.hpp"
#include "support/scene_world.hpp"

namespace splatsim {
namespace {

TEST(XpbdFluid, TankKeepsItsRestDensityWithinOnePercent) {
  XpbdModel m;
  const int res[3] = {9, 9, 9};  // 729 particles, 2 cm apart
  FluidParams p;
  p.density = 1000;
  add_fluid_block(m, "water", {0.08, 0.08, 0.08}, {0.16, 0.16, 0.16}, res, p, {0.2, 0.4, 0.9}, 0.9);
  XpbdSettings s;
  s.substeps = 5;
  s.iterations = 4;
  s.damping = 2;
  Domain d;
  d.min = {-0.01, -0.01, -0.01};  // the particles' radius s / 2 = 0.01 m from the walls
  d.max = {0.17, 0.17, 1.0};
  XpbdSolver solver(s, {0, 0, -9.81}, d, std::move(m));
  StepContext ctx;
  ctx.dt = 1.0 / 200;
  for (int k = 0; k < 100; ++k) solver.project(ctx);  // 0.5 s
  const std::vector<double> rho = solver.fluid_density();
  double mean = 0, worst = 0;
  for (double r : rho) {
    const double c = std::max(r / 1000 - 1, 0.0);
    mean += c / rho.size();
    worst = std::max(worst, c);
  }
  const std::vector<Vec3d> x = solver.positions();
  double top = 0;
  for (const Vec3d& q : x) top = std::max(top, q[2]);
  double speed = 0;
  for (const Vec3d& v : solver.velocities()) speed = std::max(speed, std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]));
  std::printf("PBF tank: mean compression %.2e, worst %.2e, top particle at %.4f m (0.16 m at the start), max speed %.2e m/s\n", mean,
              worst, top, speed);
  EXPECT_LT(mean, 0.01);
  EXPECT_LT(worst, 0.01);
  // The column stands (without the density constraints it collapses onto the floor); its
  // under-dense surface layer (unclamped C < 0 is not corrected) settles by up to h / 2.
  EXPECT_GT(top, 0.16 - 0.02);
}

// Issue 12: a 1 m water column released in a tank's corner with the solver's default 20 substeps x
// 1 iteration. Without relaxation of the Jacobi density solve (eps ~ 0) its interior rings up
// within steps: the top rose 5 cm in 0.05 s and particles reached 1.4 m/s at t = 0.01 s (16 x 16 x 50;
// the 40 x 50 x 50 bench column reached 160 m/s in 3 steps). The column may only fall: its top
// stays put, and the energy (kinetic + potential) never exceeds the initial one.
TEST(XpbdFluid, TallColumnIsStableWithTheDefaultSubsteps) {
  XpbdModel m;
  const double s = 0.02;
  const int res[3] = {16, 16, 50};  // 12,800 particles, 0.3 x 0.3 x 0.98 m
  FluidParams p;  // 1000 kg/m^3, XSPH 0.01
  const Vec3d size{s * (res[0] - 1), s * (res[1] - 1), s * (res[2] - 1)};
  add_fluid_block(m, "water", {s / 2 + size[0] / 2, s / 2 + size[1] / 2, s / 2 + size[2] / 2}, size, res, p, {0.2, 0.4, 0.9}, 0.9);
  const std::vector<double> inv_mass = m.inv_mass;
  Domain d;
  d.min = {0, 0, 0};
  d.max = {1.2, 1.2, 1.5};
  const XpbdSettings defaults;
  ASSERT_EQ(defaults.substeps, 20);
  ASSERT_EQ(defaults.iterations, 1);
  XpbdSolver solver(defaults, {0, 0, -9.81}, d, std::move(m));
  const double g = 9.81;
  auto energy = [&] {
    const std::vector<Vec3d> x = solver.positions(), v = solver.velocities();
    double e = 0;
    for (size_t i = 0; i < x.size(); ++i)
      e += (0.5 * (v[i][0] * v[i][0] + v[i][1] * v[i][1] + v[i][2] * v[i][2]) + g * x[i][2]) / inv_mass[i];
    return e;
  };
  auto top = [&] {
    double z = 0;
    for (const Vec3d& q : solver.positions()) z = std::max(z, q[2]);
    return z;
  };
  const double e0 = energy(), top0 = top();
  StepContext ctx;
  ctx.dt = 1.0 / 200;
  double worst_gain = -1e30, highest = 0, fastest = 0;
  for (int k = 0; k < 10; ++k) {  // 0.05 s
    ctx.t = k * ctx.dt;
    solver.project(ctx);
    solver.check(ctx);
    worst_gain = std::max(worst_gain, (energy() - e0) / e0);
    highest = std::max(highest, top());
    for (const Vec3d& v : solver.velocities()) fastest = std::max(fastest, std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]));
  }
  std::printf("tall column, 20 x 1: top %.4f m (%.4f at the start), energy gain at most %.2e of E0, fastest %.3f m/s\n", highest, top0,
              worst_gain, fastest);
  // Unrelaxed: top 1.038 m, gain 2.6e-3 E0 (12 % of the kinetic energy at 0.05 s), 1.37 m/s.
  // Relaxed: the top only falls; 20 x 1 gains 5.4e-4 E0 (the kinetic energy is 2.5 % above the
  // potential energy released; 5 x 4 loses 3 %), fastest 1.12 m/s.
  EXPECT_LT(highest, top0 + 1e-3);
  EXPECT_LT(worst_gain, 1e-3);
  EXPECT_LT(fastest, 1.5);  // the front accelerates towards Ritter's 2 sqrt(g H) = 6.3 m/s, reached much later
}

TEST(XpbdFluid, SceneBoxBecomesAFluidBlockWithGaussians) {
  const std::string text = R"([simulation]
duration = 0.02
max_dt = 0.005

[[object]]
name = "water"
solver = "xpbd"
kind = "fluid"
shape = "box"
center = [0.5, 0.5, 0.2]
size = [0.1, 0.1, 0.1]
resolution = [6, 6, 6]
density = 1000
xsph = 0.02
color = [0.2, 0.4, 0.9]
)";
  test::SceneWorld w(text);
  XpbdSolver& s = w.solver<XpbdSolver>("xpbd");
  EXPECT_EQ(s.particle_count(), 216u);
  w.world->advance_to(0.02);
  GaussianCloud g;
  s.append_gaussians(g);
  EXPECT_EQ(g.count, 216u);
  EXPECT_NEAR(g.scale[0], std::log(0.01), 1e-6);  // sigma = spacing / 2
  // The plan's memory estimate against what the solver allocated (its neighbour list included).
  const PlanMemory& est = w.world->memory_estimate();
  ASSERT_EQ(est.solvers.size(), 1u);
  const double ratio = double(est.solvers[0].estimate.bytes) / double(s.device_bytes());
  std::printf("xpbd fluid: estimated %zu B, allocated %zu B: ratio %.3f\n", est.solvers[0].estimate.bytes, s.device_bytes(), ratio);
  EXPECT_GT(ratio, 0.75);
  EXPECT_LT(ratio, 1.33);
}

// A dam break through the CLI with 1 and 2 threads: the same bits (the neighbour lists, built in
// parallel, hold each particle's neighbours in the same order whatever the thread count).
TEST(XpbdFluid, TwoThreadsEqualOneThread) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("splatsim_pbf_threads_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  {
    std::ofstream(dir / "dam.toml") << R"([simulation]
duration = 0.1
fps = 50
max_dt = 0.005

[domain]
min = [0, 0, 0]
max = [0.6, 0.2, 0.4]

[[object]]
name = "water"
solver = "xpbd"
kind = "fluid"
shape = "box"
center = [0.1, 0.1, 0.15]
size = [0.18, 0.18, 0.28]
resolution = [10, 10, 15]
density = 1000
)";
  }
  std::vector<double> x[2], v[2];
  for (int threads = 1; threads <= 2; ++threads) {
    const fs::path out = dir / ("out" + std::to_string(threads));
    const std::string cmd = "OMP_NUM_THREADS=" + std::to_string(threads) + " OMP_PROC_BIND=false \"" + SPLATSIM_EXE +
                            "\" run \"" + (dir / "dam.toml").string() + "\" --out \"" + out.string() + "\" --quiet > \"" +
                            (dir / "log.txt").string() + "\" 2>&1";
    ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
    x[threads - 1] = test::read_dataset(out / "state/frame_00005.h5", "/objects/water/x");
    v[threads - 1] = test::read_dataset(out / "state/frame_00005.h5", "/objects/water/v");
  }
  ASSERT_EQ(x[0].size(), size_t(3 * 1500));
  ASSERT_EQ(x[0].size(), x[1].size());
  size_t differ = 0;
  double front = 0;
  for (size_t i = 0; i < x[0].size(); ++i) differ += x[0][i] != x[1][i] || v[0][i] != v[1][i];
  for (size_t i = 0; i < x[0].size(); i += 3) front = std::max(front, x[0][i]);
  EXPECT_EQ(differ, 0u);
  std::printf("PBF dam break, 0.1 s: front at x = %.3f m (0.19 m at the start)\n", front);
  EXPECT_GT(front, 0.25);  // the column has collapsed along x
  fs::remove_all(dir);
}

}  // namespace
}  // namespace splatsim
