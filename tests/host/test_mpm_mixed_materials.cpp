// Several MPM materials in one grid: a jelly cube (fixed-corotated) and a block of water (fluid,
// F-less) fall into a bed of sand (Drucker-Prager) in a thin slab between slip walls. One grid
// carries all three; each object's particles are launched with their own material. The jelly
// lands on the sand and stays on it, whole; the water spreads over the sand; sand holds up both;
// only the F-materials' particles hold an F; the total energy never rises.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "solvers/mpm/mpm_solver.hpp"
#include "support/scene_world.hpp"

using namespace splatsim;

namespace {
constexpr double kBed = 0.08;  // m, top of the sand bed

const char* kScene = R"(
[simulation]
duration = 1.0
fps = 20
max_dt = 1e-3
cfl = 0.4
gravity = [0, 0, -9.81]
[domain]
min = [0, 0, 0]
max = [0.4, 0.04, 0.3]
boundary = "slip"
[mpm]
cell_size = 0.01
[[object]]
name = "water"
shape = "box"
center = [0.3, 0.02, 0.2]
size = [0.08, 0.04, 0.06]
[object.material]
model = "fluid"
density = 1000
bulk_modulus = 1e5
[[object]]
name = "sand"
shape = "box"
center = [0.2, 0.02, 0.04]
size = [0.4, 0.04, 0.08]
[object.material]
model = "sand"
density = 1600
friction_angle = 30
[[object]]
name = "jelly"
shape = "box"
center = [0.1, 0.02, 0.2]
size = [0.06, 0.04, 0.06]
[object.material]
model = "fixed_corotated"
density = 1000
youngs_modulus = 5e4
poisson_ratio = 0.3
damping = 5
)";

struct Box {
  double lo[3] = {1e300, 1e300, 1e300}, hi[3] = {-1e300, -1e300, -1e300}, com[3] = {0, 0, 0};
};

Box bounds(const ObjectState& o) {
  Box b;
  for (std::size_t p = 0; p < o.count; ++p)
    for (int a = 0; a < 3; ++a) {
      const double x = o.x[3 * p + std::size_t(a)];
      b.lo[a] = std::min(b.lo[a], x);
      b.hi[a] = std::max(b.hi[a], x);
      b.com[a] += x / double(o.count);
    }
  return b;
}

const ObjectState& object(const StateFrame& f, const std::string& name) {
  for (const ObjectState& o : f.objects)
    if (o.name == name) return o;
  throw std::runtime_error("no object " + name);
}
}  // namespace

TEST(MpmMixedMaterials, JellyAndWaterFallOntoSandInOneGrid) {
  test::SceneWorld w(kScene, "mixed.toml");
  MpmSolver& mpm = w.solver<MpmSolver>("mpm");
  // Only jelly and sand keep F; the water keeps J alone.
  int f_particles = 0, j_particles = 0;
  for (const MpmSolver::ObjectRange& o : mpm.objects()) (o.stores_F ? f_particles : j_particles) += o.end - o.begin;
  ASSERT_GT(j_particles, 0);
  EXPECT_EQ(int(mpm.particles().F.extent(0)), f_particles);
  EXPECT_EQ(int(mpm.particles().J.extent(0)), j_particles);

  const StateFrame f0 = w.world->state(0);
  const Box jelly0 = bounds(object(f0, "jelly")), water0 = bounds(object(f0, "water"));
  const EnergyBudget e0 = w.world->energy();
  const double total0 = e0.kinetic + e0.potential + e0.elastic;
  double max_rise = -1e300, jelly_lowest = 1e300;
  for (int k = 1; k <= 50; ++k) {
    w.world->advance_to(0.02 * k);
    const EnergyBudget e = w.world->energy();
    max_rise = std::max(max_rise, e.kinetic + e.potential + e.elastic - total0);
    jelly_lowest = std::min(jelly_lowest, bounds(object(w.world->state(0), "jelly")).lo[2]);
  }
  const EnergyBudget e1 = w.world->energy();
  const double drop = e0.potential - e1.potential;
  const StateFrame f1 = w.world->state(0);
  const Box jelly = bounds(object(f1, "jelly")), water = bounds(object(f1, "water")), sand = bounds(object(f1, "sand"));
  std::printf("jelly lowest %.4f m (bed top %.2f), final bottom %.4f, height %.4f of %.4f; water top %.4f, "
              "width %.3f of %.3f; sand top %.4f; KE/drop %.2e; max energy rise/drop %.2e\n",
              jelly_lowest, kBed, jelly.lo[2], jelly.hi[2] - jelly.lo[2], jelly0.hi[2] - jelly0.lo[2], water.hi[2],
              water.hi[0] - water.lo[0], water0.hi[0] - water0.lo[0], sand.hi[2], e1.kinetic / drop, max_rise / drop);
  ASSERT_GT(drop, 0);
  // The sand holds the jelly up: it digs in by less than a quarter of the bed and ends near the
  // bed's top, whole (an elastic body's height comes back to within 15 %).
  EXPECT_GT(jelly_lowest, 0.75 * kBed);
  EXPECT_NEAR(jelly.lo[2], kBed, 0.02);
  EXPECT_NEAR(jelly.hi[2] - jelly.lo[2], jelly0.hi[2] - jelly0.lo[2], 0.15 * (jelly0.hi[2] - jelly0.lo[2]));
  // The water has landed on the sand and spread over it.
  EXPECT_LT(water.hi[2], kBed + 0.06);
  EXPECT_GT(water.lo[2], 0.5 * kBed);
  EXPECT_GT(water.hi[0] - water.lo[0], 1.5 * (water0.hi[0] - water0.lo[0]));
  // Settling, and no energy from nowhere (explicit MPM dissipates; 1 % of the drop allows for
  // the elastic energy's round-off and the grid's interpolation).
  EXPECT_LT(e1.kinetic, 0.02 * drop);
  EXPECT_LT(max_rise, 0.01 * drop);
}
