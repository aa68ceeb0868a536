// The captured scene as a collider ([splat.collider]): an object cut out of the real donut splat
// falls onto the rest of the capture and stays on it instead of falling through.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "backends/exec_space.hpp"
#include "geometry/sdf_factory.hpp"
#include "rigid/contact_sdf.hpp"
#include "solvers/mpm/mpm_solver.hpp"
#include "solvers/rigid/rigid_solver.hpp"
#include "support/scene_world.hpp"

using namespace splatsim;

namespace {
const std::string kShared = SPLATSIM_SHARED_DIR;
constexpr double kCell = 0.01;  // m, MPM

// The donut's upper half (z > 4.5 cm) as a jelly above its lower half, the static background.
std::string top_half_scene(bool collider) {
  return R"(
[simulation]
duration = 0.4
fps = 10
max_dt = 1e-3
gravity = [0, 0, -9.81]
[domain]
min = [-0.15, -0.15, -0.06]
max = [0.15, 0.15, 0.15]
boundary = "friction"
friction = 0.5
[mpm]
cell_size = )" + std::to_string(kCell) + R"(
[splat]
file = ")" + kShared + R"(/data/gs/gshairlod_donut_fused.ply"
)" + (collider ? "[splat.collider]\ncell_size = 0.004\n" : "") + R"(
[[object]]
name = "top"
velocity = [0.0, 0.0, 0.6]  # m/s: tossed 1.8 cm up, clear of the cut, then it lands
[object.select]
shape = "box"
center = [0.0, 0.0, 0.0725]
size = [0.3, 0.3, 0.055]
[object.material]
density = 1000
youngs_modulus = 5e4
poisson_ratio = 0.3
)";
}

struct Result {
  double min_z = 0, max_speed = 0, min_d = 0;
};

Result drop(bool collider) {
  test::SceneWorld s(top_half_scene(collider), "background_collider.toml");
  s.world->advance_to(s.scene.sim.duration);
  const auto& p = s.solver<MpmSolver>("mpm").particles();
  auto x = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p.x);
  auto v = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p.v);
  Result r;
  r.min_z = 1e30;
  r.min_d = 1e30;
  for (size_t i = 0; i < x.extent(0); ++i) {
    r.min_z = std::min(r.min_z, double(x(i, 2)));
    r.max_speed = std::max(r.max_speed, std::sqrt(double(v(i, 0) * v(i, 0) + v(i, 1) * v(i, 1) + v(i, 2) * v(i, 2))));
  }
  if (collider) {
    EXPECT_TRUE(s.assets.background);
    const auto sdf = geometry::make_sdf_sampler<double, rigid::HostDevice>(to_sdf_grid<rigid::HostDevice>(*s.assets.background));
    for (size_t i = 0; i < x.extent(0); ++i) {
      const double q[3] = {double(x(i, 0)), double(x(i, 1)), double(x(i, 2))};
      r.min_d = std::min(r.min_d, sdf.distance(q));
    }
    EXPECT_NE(std::find(s.plan.solvers[0].effects.begin(), s.plan.solvers[0].effects.end(), "background_collider"),
              s.plan.solvers[0].effects.end());
  }
  std::printf("collider %d: %zu particles, %ld substeps, lowest z %.4f m, min SDF %.4f m, max speed %.4f m/s\n",
              int(collider), size_t(x.extent(0)), long(s.world->steps()), r.min_z, r.min_d, r.max_speed);
  return r;
}
}  // namespace

TEST(BackgroundCollider, JellyCutFromTheDonutRestsOnTheRestOfIt) {
  const Result with = drop(true);
  // Resting on the background surface: no particle deeper in it than one cell, the lowest one
  // within a cell of it, and at rest.
  EXPECT_GT(with.min_d, -kCell) << "min z " << with.min_z;
  EXPECT_LT(with.min_d, kCell);
  EXPECT_LT(with.max_speed, 0.05);
  EXPECT_GT(with.min_z, 0.0);  // held by the lower half (its top is at ~4.5 cm)
  // Without the collider the same jelly falls through the lower half towards the floor.
  const Result without = drop(false);
  EXPECT_LT(without.min_z, with.min_z - 0.03);
  RecordProperty("min_sdf_with_collider_m", std::to_string(with.min_d));
}

// Rigid bodies take the background as a static collider too: a ball wider than the donut's hole
// (all of the donut is background here) comes to rest on the rim of the hole, not on the floor.
TEST(BackgroundCollider, RigidBallRestsOnTheCapturedDonut) {
  const std::string text = R"(
[simulation]
duration = 0.8
fps = 10
max_dt = 1e-3
gravity = [0, 0, -9.81]
[domain]
min = [-0.15, -0.15, -0.01]
max = [0.15, 0.15, 0.2]
[rigid]
ground = true
[splat]
file = ")" + kShared + R"(/data/gs/gshairlod_donut_fused.ply"
[splat.collider]
cell_size = 0.003
[[object]]
name = "ball"
solver = "rigid"
shape = "sphere"
center = [0.003, 0.002, 0.15]
radius = 0.045
material = { density = 1000 }
)";
  test::SceneWorld s(text, "background_rigid.toml");
  s.world->advance_to(0.8);
  const auto& qpos = s.solver<RigidSolver>("rigid").qpos();
  const double z = qpos[2];  // the free joint's position (x, y, z, quaternion)
  const auto sdf = geometry::make_sdf_sampler<double, rigid::HostDevice>(to_sdf_grid<rigid::HostDevice>(*s.assets.background));
  const double c[3] = {qpos[0], qpos[1], qpos[2]};
  const double gap = sdf.distance(c) - 0.045;  // ball surface to the background surface
  std::printf("ball at (%.4f, %.4f, %.4f) m, gap to the captured surface %.4f m\n", c[0], c[1], c[2], gap);
  EXPECT_GT(z, 0.045 + 0.02);  // held by the rim, 2 cm or more above where the floor would hold it
  EXPECT_NEAR(gap, 0.0, 0.003);  // resting on the surface within one collider cell
}
