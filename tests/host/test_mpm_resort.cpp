// MPM particle re-sorting (src/solvers/mpm/mpm_resort.cpp) is invisible except for speed: the
// exported state and Gaussians keep the construction order, every per-particle array (device
// and host) moves together, object ranges stay contiguous, guards name construction indices,
// and a run re-sorted every substep matches a never re-sorted one to round-off.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numeric>
#include <random>
#include <string>

#include "plan/plan.hpp"
#include "support/scene_world.hpp"
#include "scene/scene.hpp"
#include "solvers/mpm/mpm_solver.hpp"
#include "world/world.hpp"

using namespace splatsim;

namespace {
const std::string kShared = SPLATSIM_SHARED_DIR;

// Two jelly blocks flying at each other, through ~10 cells in 100 substeps: particles change cells.
std::string two_blocks() {
  return R"(
[simulation]
duration = 0.5
fps = 20
max_dt = 1e-3
gravity = [0, 0, -9.81]
[domain]
min = [0, 0, 0]
max = [0.6, 0.6, 0.6]
boundary = "slip"
[mpm]
cell_size = 0.03
[[object]]
name = "left"
shape = "box"
size = [0.12, 0.12, 0.12]
center = [0.15, 0.3, 0.2]
velocity = [3.0, 0.0, 0.0]
[object.material]
model = "fixed_corotated"
density = 1000
youngs_modulus = 2e4
poisson_ratio = 0.3
[[object]]
name = "right"
shape = "sphere"
radius = 0.07
center = [0.45, 0.3, 0.22]
velocity = [-2.0, 0.0, 0.5]
[object.material]
model = "fixed_corotated"
density = 800
youngs_modulus = 3e4
poisson_ratio = 0.35
)";
}

struct SceneRun : test::SceneWorld {
  explicit SceneRun(const std::string& text) : SceneWorld(text, "resort.toml") {}
  MpmSolver& mpm() { return solver<MpmSolver>("mpm"); }
};

// A random permutation within each object's range (the worst order a run could drift into).
void shuffle_particles(MpmSolver& s, unsigned seed) {
  std::vector<int> order(static_cast<size_t>(s.particles().size()));
  std::iota(order.begin(), order.end(), 0);
  std::mt19937 rng(seed);
  for (const auto& o : s.objects()) std::shuffle(order.begin() + o.begin, order.begin() + o.end, rng);
  Kokkos::View<int*, Device> d("order", order.size());
  auto h = Kokkos::create_mirror_view(d);
  for (size_t k = 0; k < order.size(); ++k) h(k) = order[k];
  Kokkos::deep_copy(d, h);
  s.permute_particles(ExecSpace(), d);
}

bool is_identity(const std::vector<int>& v) {
  for (size_t i = 0; i < v.size(); ++i)
    if (v[i] != static_cast<int>(i)) return false;
  return true;
}

double max_abs_diff(const std::vector<double>& a, const std::vector<double>& b) {
  EXPECT_EQ(a.size(), b.size());
  double d = 0;
  for (size_t i = 0; i < std::min(a.size(), b.size()); ++i) d = std::max(d, std::abs(a[i] - b[i]));
  return d;
}

void expect_same_gaussians(const GaussianCloud& a, const GaussianCloud& b) {
  ASSERT_EQ(a.count, b.count);
  EXPECT_EQ(a.xyz, b.xyz);
  EXPECT_EQ(a.scale, b.scale);
  EXPECT_EQ(a.rot, b.rot);
  EXPECT_EQ(a.f_dc, b.f_dc);
  EXPECT_EQ(a.opacity, b.opacity);
}

void expect_same_state(const StateFrame& a, const StateFrame& b) {
  ASSERT_EQ(a.objects.size(), b.objects.size());
  for (size_t k = 0; k < a.objects.size(); ++k) {
    EXPECT_EQ(a.objects[k].x, b.objects[k].x) << a.objects[k].name;
    EXPECT_EQ(a.objects[k].v, b.objects[k].v) << a.objects[k].name;
    EXPECT_EQ(a.objects[k].F, b.objects[k].F) << a.objects[k].name;
  }
}
}  // namespace

TEST(MpmResort, PermutingLeavesEveryExportBitIdentical) {
  SceneRun plain(two_blocks()), shuffled(two_blocks());
  plain.mpm().set_sort_every(0);
  shuffled.mpm().set_sort_every(0);
  plain.world->advance_to(0.02);  // moving and deformed
  shuffled.world->advance_to(0.02);
  shuffle_particles(shuffled.mpm(), 7);
  ASSERT_FALSE(is_identity(shuffled.mpm().export_order()));
  expect_same_state(plain.world->state(1), shuffled.world->state(1));
  expect_same_gaussians(plain.world->gaussians(), shuffled.world->gaussians());
  // Ranges stay contiguous: every particle still carries its own object's index.
  auto obj = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), shuffled.mpm().particles().object);
  const auto& objects = shuffled.mpm().objects();
  for (size_t k = 0; k < objects.size(); ++k)
    for (int p = objects[k].begin; p < objects[k].end; ++p) ASSERT_EQ(obj(p), static_cast<int>(k));
}

// Re-sorting every substep from a shuffled start vs never: P2G sums in another order, so the
// runs differ only by round-off. Measured after 100 substeps (0.1 s, ~10 cells of travel):
// 4e-16 m in x, 1e-14 m/s in v, 8e-15 in F; asserted: 1e-12 m, 1e-10 m/s, 1e-10.
TEST(MpmResort, SortingEveryStepMatchesNeverSortingToRoundOff) {
  SceneRun never(two_blocks()), every(two_blocks());
  never.mpm().set_sort_every(0);
  every.mpm().set_sort_every(1);
  shuffle_particles(every.mpm(), 3);
  for (int k = 0; k < 100; ++k) {
    never.world->substep(1e-3);
    every.world->substep(1e-3);
  }
  ASSERT_EQ(never.world->steps(), 100);
  ASSERT_EQ(every.world->time(), never.world->time());
  // The runs really ran in different orders, and the jelly really moved.
  const std::vector<int> at = every.mpm().export_order();
  EXPECT_FALSE(is_identity(at));
  const StateFrame a = never.world->state(1), b = every.world->state(1);
  ASSERT_EQ(a.objects.size(), 2u);
  for (size_t k = 0; k < 2; ++k) {
    const double dx = max_abs_diff(a.objects[k].x, b.objects[k].x);
    const double dv = max_abs_diff(a.objects[k].v, b.objects[k].v);
    const double dF = max_abs_diff(a.objects[k].F, b.objects[k].F);
    std::printf("%s: max |dx| %.3g m, |dv| %.3g m/s, |dF| %.3g\n", a.objects[k].name.c_str(), dx, dv, dF);
    EXPECT_LT(dx, 1e-12) << a.objects[k].name;
    EXPECT_LT(dv, 1e-10) << a.objects[k].name;
    EXPECT_LT(dF, 1e-10) << a.objects[k].name;
  }
  // The bodies moved several cells (so the comparison above is across different orders; the
  // never-sorted run exports in construction order trivially).
  SceneRun start(two_blocks());
  const StateFrame s0 = start.world->state(0);
  EXPECT_GT(max_abs_diff(s0.objects[0].x, b.objects[0].x), 0.15);
}

TEST(MpmResort, DefaultResortIsDeterministicAndKeepsResultsUnchanged) {
  // The default (every 50 substeps) against never: 120 substeps include sorts at 0, 50, 100.
  SceneRun never(two_blocks()), dflt(two_blocks());
  never.mpm().set_sort_every(0);
  EXPECT_EQ(dflt.mpm().sort_every(), 50);
  for (int k = 0; k < 120; ++k) {
    never.world->substep(1e-3);
    dflt.world->substep(1e-3);
  }
  EXPECT_FALSE(is_identity(dflt.mpm().export_order()));  // the bodies crossed cells: the sort moved them
  const StateFrame a = never.world->state(1), b = dflt.world->state(1);
  for (size_t k = 0; k < a.objects.size(); ++k) EXPECT_LT(max_abs_diff(a.objects[k].x, b.objects[k].x), 1e-12);
}

TEST(MpmResort, GuardNamesTheConstructionIndexAfterSorting) {
  SceneRun r(two_blocks());
  r.mpm().set_sort_every(1);
  shuffle_particles(r.mpm(), 11);
  r.world->substep(1e-3);
  // A particle of "left" that the shuffle and sort moved away from its construction index.
  const std::vector<int> at = r.mpm().export_order();
  const auto& left = r.mpm().objects()[0];
  ASSERT_EQ(left.name, "left");
  int q = left.begin + 17;
  while (q < left.end && at[static_cast<size_t>(q)] == q) ++q;
  ASSERT_LT(q, left.end);
  const int now = at[static_cast<size_t>(q)];
  ASSERT_EQ(r.mpm().original_index(now), q);
  test::poison_y(r.mpm().particles().x, now);
  try {
    r.world->substep(1e-3);  // re-sorts first (the NaN particle moves to a border cell's slot)
    FAIL() << "a NaN position was not detected";
  } catch (const NumericalError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("'left'"), std::string::npos) << msg;
    EXPECT_NE(msg.find("particle " + std::to_string(q - left.begin) + ","), std::string::npos) << msg;
  }
}

TEST(MpmResort, SplatObjectGhostsAndColourSourcesFollowTheirParticles) {
  // Host-side per-particle vectors: ghosts (never exported) and the colour source of interior
  // Gaussians must move with their particles, or a shuffled export would differ.
  const std::string text = R"(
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
cell_size = 0.015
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
interior_gaussians = true
ghost_spacing = 0.3
[object.material]
density = 1000
youngs_modulus = 1e4
poisson_ratio = 0.3
)";
  SceneRun plain(text), shuffled(text);
  plain.mpm().set_sort_every(0);
  shuffled.mpm().set_sort_every(0);
  shuffle_particles(shuffled.mpm(), 5);
  const GaussianCloud a = plain.world->gaussians(), b = shuffled.world->gaussians();
  ASSERT_GT(a.count, 1000u);
  ASSERT_LT(a.count, plain.mpm().particle_count() + plain.mpm().tracers().size());  // ghosts left out
  expect_same_gaussians(a, b);
  expect_same_state(plain.world->state(0), shuffled.world->state(0));
}
