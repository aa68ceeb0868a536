// Position-based fluids in the XPBD solver (Macklin & Mueller 2013; issue 12): a water block
// settles in a tank and keeps its rest density (the compression the density constraints correct,
// mean and worst); the scene path builds a fluid block; 1 thread = 2 threads is covered by the
// Jacobi-from-snapshot structure of every PBF kernel.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "solvers/xpbd/xpbd_solver.hpp"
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
}

}  // namespace
}  // namespace splatsim
