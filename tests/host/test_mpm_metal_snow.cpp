// Plastic solids end to end: a von Mises cantilever struck past yield keeps a permanent bend,
// struck below yield springs back; a snowball thrown at a wall compacts (Jp falls) and breaks
// into fragments where an elastic ball of the same size bounces off in one piece. Energy never
// rises above the initial total. Both in one grid: 2 threads = 1 thread to round-off.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <numeric>
#include <string>
#include <vector>

#include "kernels/mpm/diagnostics.hpp"
#include "kernels/mpm/materials/von_mises.hpp"
#include "solvers/mpm/mpm_solver.hpp"
#include "support/hdf5_dataset.hpp"
#include "support/scene_world.hpp"

using namespace splatsim;
namespace fs = std::filesystem;

namespace {

struct SceneRun : test::SceneWorld {
  explicit SceneRun(const std::string& text) : SceneWorld(text, "test.toml") {}
  MpmSolver& mpm() { return solver<MpmSolver>("mpm"); }
};

// Host copies of positions (in construction order) and of plastic slot 0 (same order).
std::vector<double> positions(const MpmSolver& s) {
  auto hx = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), s.particles().x);
  const std::vector<int> at = s.export_order();
  std::vector<double> out(at.size() * 3);
  for (size_t q = 0; q < at.size(); ++q)
    for (int a = 0; a < 3; ++a) out[q * 3 + a] = hx(at[q], a);
  return out;
}
std::vector<double> plastic_state(const MpmSolver& s) {
  auto hp = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), s.particles().plastic);
  const std::vector<int> at = s.export_order();
  std::vector<double> out(at.size());
  for (size_t q = 0; q < at.size(); ++q) out[q] = hp(at[q], 0);
  return out;
}

// Kinetic energy from the particle velocities (host-side loop; the test's own relaxation).
double kinetic_energy(const MpmSolver& s) {
  auto hv = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), s.particles().v);
  auto hm = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), s.particles().mass);
  double ke = 0;
  for (size_t i = 0; i < hm.extent(0); ++i) ke += 0.5 * hm(i) * (hv(i, 0) * hv(i, 0) + hv(i, 1) * hv(i, 1) + hv(i, 2) * hv(i, 2));
  return ke;
}

// Largest von Mises stress sqrt(3/2) |dev tau| over the particles (von Mises material, E = 1e6,
// nu = 0.3: the bar below).
double max_von_mises_stress(const MpmSolver& s) {
  const double values[] = {1e6, 0.3, 1, 0, 0};  // the stress does not read the yield keys
  const auto p = mpm::VonMises::params<double>(values);
  auto hF = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), s.particles().F);
  double out = 0;
  for (size_t i = 0; i < hF.extent(0); ++i) {
    Mat3<double> F;
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) F(a, b) = hF(i, a, b);
    const Mat3<double> tau = mpm::VonMises::stress_of(p, F);
    const double m = trace(tau) / 3;
    double d2 = 0;
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) d2 += (tau(a, b) - (a == b ? m : 0)) * (tau(a, b) - (a == b ? m : 0));
    out = std::max(out, std::sqrt(1.5 * d2));
  }
  return out;
}

// ---------------------------------------------------------------------------------------------
// Cantilever: a 0.3 x 0.06 x 0.06 m bar, its root against the sticky x = 0 wall (the wall's
// nodes hold one cell of it: a clamp), no gravity, struck by a uniform initial velocity -z.
// The struck bar swings down, then dynamic relaxation (kinetic damping: velocities and APIC
// matrices zeroed at every peak of the kinetic energy, the standard way to find a static
// equilibrium without adding a damping law) brings it to rest, where the tip sits at the
// permanent set: zero for an elastic bar, a bend for a yielded one.
std::string bar_scene(double yield_stress) {
  char buf[1024];
  std::snprintf(buf, sizeof buf, R"(
[simulation]
duration = 10
fps = 10
max_dt = 1e-3
gravity = [0, 0, 0]
[domain]
min = [0, 0, 0]
max = [0.3, 0.14, 0.24]
boundary = "sticky"
[mpm]
cell_size = 0.02
[[object]]
name = "bar"
shape = "box"
center = [0.12, 0.07, 0.12]
size = [0.24, 0.06, 0.06]
velocity = [0, 0, -0.25]
[object.material]
model = "von_mises"
density = 1000
youngs_modulus = 1e6
poisson_ratio = 0.3
yield_stress = %.17g
)", yield_stress);
  return buf;
}

struct BarResult {
  double peak = 0;        // largest downward tip deflection while swinging, m
  double set = 0;         // tip deflection at rest after relaxation, m
  double max_alpha = 0;   // largest accumulated plastic strain
  double energy_rise = 0; // max over the swing of E(t) - E(0), J
  double e0 = 0;          // initial total energy, J
  double max_stress = 0;  // largest von Mises stress seen while swinging, Pa
  double ke_end = 0;      // kinetic energy at the end, J
};

BarResult strike_bar(double yield_stress) {
  SceneRun r(bar_scene(yield_stress));
  MpmSolver& s = r.mpm();
  const std::vector<double> x0 = positions(s);
  const size_t n = x0.size() / 3;
  std::vector<size_t> tip;  // particles in the last cell of the bar
  for (size_t q = 0; q < n; ++q)
    if (x0[q * 3] > 0.24 - 0.02) tip.push_back(q);
  auto tip_z = [&](const std::vector<double>& x) {
    double z = 0;
    for (size_t q : tip) z += x[q * 3 + 2] - x0[q * 3 + 2];
    return z / double(tip.size());
  };
  BarResult out;
  out.e0 = r.world->energy().total();
  // The swing: a quarter period of the first bending mode is ~0.07 s; 0.25 s covers the first
  // down-and-up swing.
  double ke_prev = 0;
  int zeroings = 0;
  while (r.world->time() < 0.15) {
    r.world->substep(1e-3);
    if (r.world->steps() % 10) continue;
    const EnergyBudget e = r.world->energy();
    out.energy_rise = std::max(out.energy_rise, e.total() - out.e0);
    out.peak = std::max(out.peak, -tip_z(positions(s)));
    out.max_stress = std::max(out.max_stress, max_von_mises_stress(s));
  }
  // Relaxation.
  const auto v = s.particles().v;
  const auto C = s.particles().C;
  while (r.world->time() < 0.6) {
    r.world->substep(1e-3);
    const double ke = kinetic_energy(s);
    if (ke < ke_prev) {
      Kokkos::deep_copy(v, 0.0);
      Kokkos::deep_copy(C, 0.0);
      ++zeroings;
      ke_prev = 0;
    } else {
      ke_prev = ke;
    }
  }
  out.set = -tip_z(positions(s));
  out.ke_end = r.world->energy().kinetic;
  const std::vector<double> alpha = plastic_state(s);
  out.max_alpha = *std::max_element(alpha.begin(), alpha.end());
  std::printf("yield %g: max von Mises stress %.4g Pa, peak %.5g m, set %.5g m, max alpha %.4g, energy rise %.3g J of %.4g J, ke end %.3g J, %d zeroings, %lld steps\n",
              yield_stress, out.max_stress, out.peak, out.set, out.max_alpha, out.energy_rise, out.e0, out.ke_end, zeroings,
              static_cast<long long>(r.world->steps()));
  return out;
}

}  // namespace

// Just below yield (sigma_y = 3e4 Pa; the swing's largest von Mises stress is 2.46e4 Pa, at the
// root): no particle yields and the tip comes back to within 1e-3 of its swing.
TEST(MetalBar, StruckBelowYieldSpringsBack) {
  const BarResult b = strike_bar(3e4);
  EXPECT_EQ(b.max_alpha, 0.0);
  EXPECT_GT(b.max_stress, 0.7 * 3e4);  // close to the surface: the test is about its position
  EXPECT_GT(b.peak, 0.01);
  EXPECT_LT(std::abs(b.set), 1e-3 * b.peak) << "elastic recovery " << 1 - std::abs(b.set) / b.peak;
  EXPECT_LT(b.ke_end, 1e-6 * b.e0);  // at rest
  // Energy: the clamp only takes energy out; never above E(0) by more than 0.5 % of it.
  EXPECT_LT(b.energy_rise, 5e-3 * b.e0);
}

// Past yield (sigma_y = 5e3 Pa, a fifth of the elastic swing's peak stress): a plastic hinge
// forms at the root and most of the swing stays.
TEST(MetalBar, StruckPastYieldKeepsABend) {
  const BarResult b = strike_bar(5e3);
  EXPECT_GT(b.max_alpha, 0.01);
  EXPECT_LT(b.max_stress, 5e3 * (1 + 1e-9));  // perfectly plastic: never past the yield stress
  EXPECT_GT(b.set, 0.3 * b.peak);
  EXPECT_GT(b.set, 0.005);  // 5 mm of permanent droop at the tip of a 24 cm bar
  EXPECT_LT(b.ke_end, 1e-6 * b.e0);
  EXPECT_LT(b.energy_rise, 5e-3 * b.e0);
}

namespace {
// ---------------------------------------------------------------------------------------------
// Fragments: particles closer than `link` belong to one piece (union-find over a hash grid of
// cell `link`). Returns each piece's share of the particle count (all particles weigh the same
// in one object: V0 and rho are uniform), largest first.
std::vector<double> fragment_fractions(const std::vector<double>& x, double link) {
  const size_t n = x.size() / 3;
  std::vector<size_t> parent(n);
  std::iota(parent.begin(), parent.end(), size_t(0));
  auto find = [&](size_t a) {
    while (parent[a] != a) a = parent[a] = parent[parent[a]];
    return a;
  };
  auto key = [&](long i, long j, long k) { return (i * 73856093L) ^ (j * 19349663L) ^ (k * 83492791L); };
  std::multimap<long, size_t> cells;
  std::vector<long> ci(n * 3);
  for (size_t q = 0; q < n; ++q) {
    for (int a = 0; a < 3; ++a) ci[q * 3 + a] = long(std::floor(x[q * 3 + a] / link));
    cells.emplace(key(ci[q * 3], ci[q * 3 + 1], ci[q * 3 + 2]), q);
  }
  for (size_t q = 0; q < n; ++q)
    for (long di = -1; di <= 1; ++di)
      for (long dj = -1; dj <= 1; ++dj)
        for (long dk = -1; dk <= 1; ++dk) {
          auto range = cells.equal_range(key(ci[q * 3] + di, ci[q * 3 + 1] + dj, ci[q * 3 + 2] + dk));
          for (auto it = range.first; it != range.second; ++it) {
            const size_t p = it->second;
            if (p <= q) continue;
            double d2 = 0;
            for (int a = 0; a < 3; ++a) d2 += (x[p * 3 + a] - x[q * 3 + a]) * (x[p * 3 + a] - x[q * 3 + a]);
            if (d2 < link * link) parent[find(p)] = find(q);
          }
        }
  std::map<size_t, size_t> size;
  for (size_t q = 0; q < n; ++q) ++size[find(q)];
  std::vector<double> out;
  for (const auto& kv : size) out.push_back(double(kv.second) / double(n));
  std::sort(out.rbegin(), out.rend());
  return out;
}

// The ball thrown at 4 m/s at the top edge of a low wall: a 4 cm thick board across the domain
// whose top is at the ball's centre height, so its lower half strikes the board.
std::string edge_scene(const std::string& material) {
  return R"(
[simulation]
duration = 1
fps = 100
max_dt = 1e-3
gravity = [0, 0, -9.81]
[domain]
min = [0, 0, 0]
max = [0.8, 0.3, 0.3]
boundary = "slip"
[mpm]
cell_size = 0.01
[[collider]]
name = "wall"
shape = "box"
center = [0.37, 0.15, 0.075]
size = [0.04, 0.4, 0.15]
boundary = "slip"
[[object]]
name = "ball"
shape = "sphere"
center = [0.2, 0.15, 0.15]
radius = 0.05
velocity = [4, 0, 0]
[object.material]
)" + material;
}
const char* kSnow = "model = \"snow\"\ndensity = 400\n";  // the paper's reference snow
const char* kJelly = "model = \"fixed_corotated\"\ndensity = 400\nyoungs_modulus = 1.4e5\npoisson_ratio = 0.2\n";

struct BallResult {
  std::vector<double> fragments;     // mass fractions at the end, largest first (link 1.0 dx)
  std::vector<double> fragments_15;  // the same with link 1.5 dx (reported)
  double min_jp = 1;                 // smallest Jp seen
  double compacted = 0;              // largest mass fraction with Jp < 1 - theta_c seen
  double energy_rise = 0, e0 = 0;    // max of E(t) - E(0); E(0), J
  double x_min = 0, x_max = 0;       // extent along the throw at the end, m
};

BallResult throw_ball(const char* material, double until) {
  SceneRun r(edge_scene(material));
  MpmSolver& s = r.mpm();
  BallResult out;
  out.e0 = r.world->energy().total();
  const bool snow = s.particles().plastic.extent(1) > 0;
  for (int f = 1; f * 0.005 <= until + 1e-9; ++f) {
    r.world->advance_to(f * 0.005);
    out.energy_rise = std::max(out.energy_rise, r.world->energy().total() - out.e0);
    if (!snow) continue;
    const std::vector<double> jp = plastic_state(s);
    double compacted = 0;
    for (double j : jp) {
      out.min_jp = std::min(out.min_jp, j);
      compacted += j < 0.975 ? 1.0 / double(jp.size()) : 0.0;
    }
    out.compacted = std::max(out.compacted, compacted);
  }
  const std::vector<double> x = positions(s);
  out.fragments = fragment_fractions(x, 1.0 * 0.01);
  out.fragments_15 = fragment_fractions(x, 1.5 * 0.01);
  out.x_min = 1e30;
  out.x_max = -1e30;
  for (size_t q = 0; q < x.size() / 3; ++q) {
    out.x_min = std::min(out.x_min, x[q * 3]);
    out.x_max = std::max(out.x_max, x[q * 3]);
  }
  std::printf("%s at t = %.3f s: %zu fragments (link 1.0 dx), largest", s.objects()[0].name.c_str(), r.world->time(),
              out.fragments.size());
  for (size_t i = 0; i < std::min<size_t>(4, out.fragments.size()); ++i) std::printf(" %.3f", out.fragments[i]);
  std::printf("; link 1.5 dx: %zu, largest %.3f; min Jp %.3f, compacted %.3f; x in [%.3f, %.3f]; energy rise %.3g J of %.4g J, %lld steps\n",
              out.fragments_15.size(), out.fragments_15[0], out.min_jp, out.compacted, out.x_min, out.x_max,
              out.energy_rise, out.e0, static_cast<long long>(r.world->steps()));
  return out;
}

// Mass fraction held by fragments of at least `share` each, and how many there are.
int pieces_of_at_least(const std::vector<double>& fr, double share) {
  return int(std::count_if(fr.begin(), fr.end(), [&](double f) { return f >= share; }));
}
}  // namespace

// Criterion: a fragment is a connected set of particles, two particles linked when closer than
// 1.0 dx (particles start at ~0.5 dx spacing, so every intact piece is one set and a link
// broken means a gap of a cell). 0.12 s after the throw: the snowball struck the wall's top edge
// at 0.025 s, its lower part was stopped and crushed, the upper part tore off and flew on.
TEST(Snowball, BreaksOnAWallEdgeAndCompacts) {
  const BallResult snow = throw_ball(kSnow, 0.12);
  EXPECT_GE(pieces_of_at_least(snow.fragments, 0.10), 2) << "the snowball did not break";
  EXPECT_LE(snow.fragments[0], 0.85);
  // Compaction: the crushed front lost volume into Jp (Jp det F_E is the total volume).
  EXPECT_LT(snow.min_jp, 0.5);
  EXPECT_GT(snow.compacted, 0.2);
  // Energy: impacts only dissipate; never above E(0) by more than 0.5 % of it.
  EXPECT_LT(snow.energy_rise, 5e-3 * snow.e0);
}

// The same throw with an elastic (fixed-corotated) ball of the snow's E0, nu and density.
TEST(Snowball, JellyBallOfTheSameSizeBouncesOffWhole) {
  const BallResult jelly = throw_ball(kJelly, 0.12);
  ASSERT_EQ(jelly.fragments.size(), 1u) << "the elastic ball broke";
  EXPECT_EQ(jelly.fragments_15.size(), 1u);
  EXPECT_LT(jelly.x_max, 0.35);  // it bounced back off the wall face (x = 0.35), over nothing
  EXPECT_LT(jelly.energy_rise, 5e-3 * jelly.e0);
}

using test::read_dataset;

// Metal and snow in one grid through the CLI, OMP_NUM_THREADS=1 against =2: the snowball of the
// edge test and a soft von Mises block (yield 2e3 Pa) thrown onto the floor, 0.05 s (~560
// substeps, both materials yielding). P2G sums the per-thread grid copies in another order, so
// only round-off may differ: positions agree to 1e-10 m.
TEST(MetalAndSnow, TwoThreadsMatchOneThread) {
  const fs::path dir = fs::temp_directory_path() / ("splatsim_metal_snow_threads_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::string scene = edge_scene(kSnow);
  scene.replace(scene.find("duration = 1"), 12, "duration = 0.05");
  scene.replace(scene.find("fps = 100"), 9, "fps = 20");
  scene += R"(
[[object]]
name = "bar"
shape = "box"
center = [0.65, 0.15, 0.05]
size = [0.06, 0.06, 0.05]
velocity = [0, 0, -2]
[object.material]
model = "von_mises"
density = 1000
youngs_modulus = 1e5
poisson_ratio = 0.3
yield_stress = 2e3
)";
  std::ofstream(dir / "scene.toml") << scene;
  std::vector<double> x[2][2];
  for (int threads = 1; threads <= 2; ++threads) {
    const fs::path out = dir / ("out" + std::to_string(threads));
    const std::string cmd = "OMP_NUM_THREADS=" + std::to_string(threads) + " OMP_PROC_BIND=false \"" + SPLATSIM_EXE +
                            "\" run \"" + (dir / "scene.toml").string() + "\" --out \"" + out.string() + "\" > \"" +
                            (dir / "log.txt").string() + "\" 2>&1";
    ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
    x[threads - 1][0] = read_dataset(out / "state/frame_00001.h5", "/objects/ball/x");
    x[threads - 1][1] = read_dataset(out / "state/frame_00001.h5", "/objects/bar/x");
  }
  for (int o = 0; o < 2; ++o) {
    const char* name = o == 0 ? "ball" : "bar";
    ASSERT_GT(x[0][o].size(), 1000u) << name;
    ASSERT_EQ(x[0][o].size(), x[1][o].size()) << name;
    const std::vector<double> x0 = read_dataset(dir / "out1/state/frame_00000.h5", std::string("/objects/") + name + "/x");
    double dx = 0, moved = 0;
    for (size_t i = 0; i < x[0][o].size(); ++i) {
      dx = std::max(dx, std::abs(x[0][o][i] - x[1][o][i]));
      moved = std::max(moved, std::abs(x[0][o][i] - x0[i]));
    }
    std::printf("%s: 1 vs 2 threads max |dx| %.2e m (largest displacement %.3f m)\n", name, dx, moved);
    EXPECT_GT(moved, 0.02) << name;
    EXPECT_LT(dx, 1e-10) << name;
  }
  fs::remove_all(dir);
}
