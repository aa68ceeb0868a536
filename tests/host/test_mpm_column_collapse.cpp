// Granular column collapse with the sand material (Drucker-Prager, kernels/mpm/materials/
// drucker_prager.hpp): a planar column of aspect ratio a = H0/L0 = 2, L0 = 0.1 m, 10 cells across
// L0 (a slab 4 cells wide between slip walls in y, released against a slip back wall at x = 0 onto
// a floor with Coulomb friction 0.6) spreads and stops. Published planar runout relation for a
// below the transition a0 (VALIDATION.md 3, after Lagree, Staron & Popinet 2011, Eqs. 3.1-3.2):
// (L_inf - L0)/L0 = lambda1 a, with lambda1 = 1.2 (Lube et al. 2005, PRE 72 041301, sands) and
// 1.8 (Lajeunesse et al. 2005, Phys. Fluids 17 103302, glass beads): the band [2.4, 3.6] at a = 2.
// Final height H_inf/L0 in [0.8, 1.7] (Lube's lambda4 a^alpha = 2^0.4 = 1.32 and the mu(I)
// continuum's 0.65 2^0.35 = 0.83). The pile must come to rest (kinetic energy below 1e-6 of the
// potential energy it lost, over the last 0.1 s), the total energy (kinetic + potential + elastic)
// never rise above its initial value by more than 0.5 % of that drop, the exported Gaussians keep
// their rest shape, and a 1-thread run match the 2-thread run to 1e-10 m after 0.1 s (the OpenMP
// grid copies are summed in another order, so to round-off, not bit for bit).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "io/gaussian_cloud.hpp"
#include "solvers/mpm/mpm_solver.hpp"
#include "support/scene_world.hpp"

using namespace splatsim;

namespace {
constexpr double kL0 = 0.1, kAspect = 2, kFloor = 0.02;  // m; the floor plane at z = kFloor
constexpr int kCells = 10;                                // cells across L0
constexpr double kDx = kL0 / kCells, kWidth = 4 * kDx;
// Klar's cone is the Mohr-Coulomb one matched in triaxial compression; in plane-strain flow
// (no out-of-plane plastic strain) it acts as a Mohr-Coulomb friction angle phi_ps with
// sin phi_ps = 2 sqrt(3) sin phi / (3 - sin phi): phi = 25 gives phi_ps = 34.6 degrees, a sand.
constexpr double kFrictionAngle = 25;

std::string column_scene(double duration) {
  const double h0 = kAspect * kL0;
  char buf[2048];
  std::snprintf(buf, sizeof buf, R"(
[simulation]
duration = %.17g
fps = 50
max_dt = 1e-3
cfl = 0.4
gravity = [0, 0, -9.81]
[domain]
min = [0, 0, 0]
max = [%.17g, %.17g, %.17g]
boundary = "slip"
[mpm]
cell_size = %.17g
[[collider]]
name = "floor"
shape = "plane"
center = [0, 0, %.17g]
boundary = "friction"
friction = 0.6
[[object]]
name = "sand"
shape = "box"
center = [%.17g, %.17g, %.17g]
size = [%.17g, %.17g, %.17g]
[object.material]
model = "sand"
density = 1600
friction_angle = %.17g
)",
                duration, 6 * kL0, kWidth, kFloor + h0 + 3 * kDx, kDx, kFloor, 0.5 * kL0, 0.5 * kWidth,
                kFloor + 0.5 * h0, kL0, kWidth, h0, kFrictionAngle);
  return buf;
}

struct Column : test::SceneWorld {
  explicit Column(double duration) : SceneWorld(column_scene(duration), "sand_column.toml") {}
  MpmSolver& mpm() { return solver<MpmSolver>("mpm"); }
  // Positions in construction order (the solver re-sorts its particles now and then).
  std::vector<double> positions() const { return world->state(0).objects.at(0).x; }
  // Front of the deposit and its height at the back wall (within L0/8 of it): extreme particle
  // coordinates plus half the particle spacing (particles stand for cubes of their volume). The
  // front is the farthest particle with at least 3 others within 1.5 cells: a grain thrown
  // ahead of the deposit does not count, as in the experiments.
  void measure(double& front, double& height) const {
    const std::vector<double> x = positions();
    const size_t n = x.size() / 3;
    const double half = 0.5 * std::cbrt(kL0 * kAspect * kL0 * kWidth / double(n));
    std::vector<size_t> order(n);
    for (size_t p = 0; p < n; ++p) order[p] = p;
    std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return x[3 * a] > x[3 * b]; });
    front = height = 0;
    const double r = 1.5 * kDx;
    for (size_t k = 0; k < n && front == 0; ++k) {
      const double* q = &x[3 * order[k]];
      int near = 0;
      for (size_t j = 0; j < n && near < 3 && x[3 * order[j]] > q[0] - r; ++j) {
        const double* o = &x[3 * order[j]];
        const double d2 = (o[0] - q[0]) * (o[0] - q[0]) + (o[1] - q[1]) * (o[1] - q[1]) + (o[2] - q[2]) * (o[2] - q[2]);
        near += j != k && d2 < r * r;
      }
      if (near >= 3) front = q[0] + half;
    }
    for (size_t p = 0; p < n; ++p)
      if (x[3 * p] < kL0 / 8) height = std::max(height, x[3 * p + 2] + half - kFloor);
  }
};

constexpr double kThreadCheckTime = 0.1;  // s: the column breaking up, the violent start
const char* const kChildOut = "SPLATSIM_COLUMN_CHILD_OUT";
}  // namespace

TEST(ColumnCollapse, RunoutAndHeightInThePublishedBandPileComesToRestEnergyNeverRises) {
  const double duration = 0.8;
  Column c(duration);
  double front0, height0;
  c.measure(front0, height0);
  EXPECT_NEAR(front0, kL0, 0.05 * kL0);
  EXPECT_NEAR(height0, kAspect * kL0, 0.05 * kL0);
  const EnergyBudget e0 = c.world->energy();
  const double total0 = e0.kinetic + e0.potential + e0.elastic;
  double max_rise = -1e300, late_ke = 0;  // late: the largest kinetic energy over the last 0.1 s
  for (int k = 1; k <= int(std::lround(duration / 0.01)); ++k) {
    c.world->advance_to(0.01 * k);
    const EnergyBudget e = c.world->energy();
    max_rise = std::max(max_rise, e.kinetic + e.potential + e.elastic - total0);
    if (0.01 * k > duration - 0.1 + 1e-9) late_ke = std::max(late_ke, e.kinetic);
  }
  double front, height;
  c.measure(front, height);
  const EnergyBudget e = c.world->energy();
  const double drop = e0.potential - e.potential;
  const double runout = (front - front0) / kL0, h = height / kL0;
  std::printf("runout (L_inf - L0)/L0 = %.3f, H_inf/L0 = %.3f, max KE over the last 0.1 s / drop = %.2e, "
              "max energy rise / drop = %.2e\n", runout, h, late_ke / drop, max_rise / drop);
  EXPECT_GE(runout, 2.4);
  EXPECT_LE(runout, 3.6);
  EXPECT_GE(h, 0.8);
  EXPECT_LE(h, 1.7);
  EXPECT_GT(drop, 0.3 * e0.potential);  // the column did fall (its centre from 0.12 m to about 0.06 m)
  EXPECT_LT(late_ke, 1e-6 * drop);  // at rest, and staying there
  EXPECT_LT(max_rise, 5e-3 * drop);
  // Sand exports rest-shape Gaussians (gaussians_deform = false): after the flow every particle's
  // Gaussian is still the isotropic sphere of its rest volume, however its F_E has turned.
  const GaussianCloud g = c.world->gaussians();
  const auto vol0 = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), c.mpm().particles().vol0);
  ASSERT_EQ(g.count, vol0.extent(0));
  const double rest = std::log(std::cbrt(3 * vol0(0) / (4 * M_PI)));
  double worst = 0;
  for (size_t i = 0; i < g.count; ++i) {
    for (int a = 0; a < 3; ++a) worst = std::max(worst, std::abs(g.scale[3 * i + a] - rest));
    worst = std::max(worst, std::abs(g.rot[4 * i] - 1.0));
  }
  EXPECT_LT(worst, 2e-6);  // float export
}

// Not a check by itself: the 1-thread child of the test below writes its positions and stops.
TEST(ColumnCollapse, ChildWritesPositionsWhenAsked) {
  const char* out = std::getenv(kChildOut);
  if (!out) GTEST_SKIP() << "runs only as the child of TwoThreadsMatchOneThread";
  Column c(kThreadCheckTime);
  c.world->advance_to(kThreadCheckTime);
  std::vector<double> x = c.positions();
  x.insert(x.begin(), double(ExecSpace().concurrency()));  // the parent checks it ran on 1 thread
  std::ofstream f(out, std::ios::binary);
  f.write(reinterpret_cast<const char*>(x.data()), std::streamsize(x.size() * sizeof(double)));
}

TEST(ColumnCollapse, TwoThreadsMatchOneThread) {
  ASSERT_GE(ExecSpace().concurrency(), 2) << "run with OMP_NUM_THREADS=2 (ctest sets it)";
  const std::string path = "column_collapse_1thread.bin";
  std::remove(path.c_str());
  const std::string self = std::filesystem::read_symlink("/proc/self/exe").string();  // this test binary
  const std::string cmd = std::string(kChildOut) + "=" + path + " OMP_NUM_THREADS=1 \"" + self +
                          "\" --gtest_filter=ColumnCollapse.ChildWritesPositionsWhenAsked"
                          " --kokkos-threads=1 > column_collapse_child.log 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << "the 1-thread child failed: see column_collapse_child.log";
  Column c(kThreadCheckTime);
  c.world->advance_to(kThreadCheckTime);
  const std::vector<double> x2 = c.positions();
  std::vector<double> x1(x2.size() + 1);
  std::ifstream f(path, std::ios::binary);
  f.read(reinterpret_cast<char*>(x1.data()), std::streamsize(x1.size() * sizeof(double)));
  ASSERT_EQ(f.gcount(), std::streamsize(x1.size() * sizeof(double)));
  ASSERT_EQ(x1[0], 1.0) << "the child did not run on one thread";
  x1.erase(x1.begin());
  double max_diff = 0;
  for (size_t i = 0; i < x1.size(); ++i) max_diff = std::max(max_diff, std::abs(x1[i] - x2[i]));
  std::printf("max |x(1 thread) - x(2 threads)| after %.2f s = %.3e m\n", kThreadCheckTime, max_diff);
  EXPECT_LT(max_diff, 1e-10);  // m (1e-9 L0); a race in the scatter would show as ~1e-6 or more
}
