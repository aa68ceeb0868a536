// MPM <-> SPH and MPM <-> XPBD two-way coupling by grid-mediated momentum exchange (SPEC
// section 6, item 3; issue 13): linear momentum kept to round-off through head-on collisions
// (wall-free, zero gravity), a jelly floating on SPH water near the density ratio's draft, a
// cloth landing on a sand pile without sinking into it, and the broad phase.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "couplers/grid_exchange/grid_exchange_coupler.hpp"
#include "solvers/mpm/mpm_solver.hpp"
#include "solvers/sph/sph_solver.hpp"
#include "solvers/xpbd/xpbd_solver.hpp"
#include "support/scene_world.hpp"

using namespace splatsim;

namespace {

struct SceneRun : test::SceneWorld {
  explicit SceneRun(const std::string& text, const std::string& path = "grid_exchange_test.toml")
      : SceneWorld(text, path) {}
  MpmSolver& mpm() { return solver<MpmSolver>("mpm"); }
  ParticleFace& other(const std::string& name) { return *world->find(name)->particle_face(); }
  const GridExchangeCoupler& coupler() {
    for (const auto& c : world->couplers())
      if (auto* g = dynamic_cast<const GridExchangeCoupler*>(c.coupler.get())) return *g;
    throw std::logic_error("no grid_exchange coupler");
  }
};

struct Moments {
  double m = 0, P[3] = {0, 0, 0}, c[3] = {0, 0, 0};  // mass, momentum, centre of mass
  double lo[3] = {1e30, 1e30, 1e30}, hi[3] = {-1e30, -1e30, -1e30};
};

template <class X, class V, class M>
Moments moments(const X& x, const V& v, const M& mass) {
  auto hx = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), x);
  auto hv = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), v);
  auto hm = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), mass);
  Moments r;
  for (size_t p = 0; p < hm.extent(0); ++p) {
    r.m += hm(p);
    for (int a = 0; a < 3; ++a) {
      r.P[a] += double(hm(p)) * double(hv(p, a));
      r.c[a] += double(hm(p)) * double(hx(p, a));
      r.lo[a] = std::min(r.lo[a], double(hx(p, a)));
      r.hi[a] = std::max(r.hi[a], double(hx(p, a)));
    }
  }
  for (int a = 0; a < 3; ++a) r.c[a] /= r.m;
  return r;
}
Moments mpm_moments(MpmSolver& s) { return moments(s.particles().x, s.particles().v, s.particles().mass); }
Moments face_moments(const ParticleFace& f) { return moments(f.x, f.v, f.mass); }

double norm3(const double v[3]) { return std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]); }

std::string jelly(const std::string& center, const std::string& size, const std::string& extra, double density,
                  double youngs) {
  return "[[object]]\nname = \"jelly\"\nsolver = \"mpm\"\nshape = \"box\"\ncenter = " + center + "\nsize = " + size +
         "\n" + extra + "\n[object.material]\nmodel = \"fixed_corotated\"\ndensity = " + std::to_string(density) +
         "\nyoungs_modulus = " + std::to_string(youngs) + "\npoisson_ratio = 0.3\n";
}

const char* kZeroG = R"(
[simulation]
duration = 0.2
fps = 10
max_dt = 1e-3
gravity = [0, 0, 0]
[domain]
min = [0, 0, 0]
max = [1, 1, 1]
[mpm]
cell_size = 0.025
)";

// Zero gravity, no wall within reach: the jelly and the blob's total momentum is kept through
// the impact to round-off, and a good share of it changed hands.
void head_on(SceneRun& r, const std::string& other) {
  ASSERT_EQ(r.world->couplers().size(), 1u);
  const Moments j0 = mpm_moments(r.mpm()), b0 = face_moments(r.other(other));
  double P0[3], scale = 0;
  for (int a = 0; a < 3; ++a) P0[a] = j0.P[a] + b0.P[a];
  scale = norm3(j0.P) + norm3(b0.P);
  double worst = 0;
  for (int f = 1; f <= 2; ++f) {  // the splash reaches the walls after 0.2 s
    r.world->advance_to(0.1 * f);
    const Moments j = mpm_moments(r.mpm()), b = face_moments(r.other(other));
    double d[3];
    for (int a = 0; a < 3; ++a) d[a] = j.P[a] + b.P[a] - P0[a];
    worst = std::max(worst, norm3(d) / scale);
    // Nothing came near a wall (walls would take momentum).
    for (int a = 0; a < 3; ++a) {  // nothing came near a wall (walls would take momentum)
      ASSERT_GT(std::min(j.lo[a], b.lo[a]), 0.1);
      ASSERT_LT(std::max(j.hi[a], b.hi[a]), 0.9);
    }
  }
  const Moments j = mpm_moments(r.mpm());
  const double* to_mpm = r.coupler().momentum_to_mpm();
  std::printf("%s: momentum drift %.3e (relative), jelly momentum %.4f -> %.4f N s, coupler says %.4f to mpm\n",
              other.c_str(), worst, j0.P[0], j.P[0], to_mpm[0]);
  EXPECT_LT(worst, 1e-10);
  EXPECT_LT(j.P[0], 0.6 * j0.P[0]) << "the jelly gave a good share of its momentum to the blob";
  EXPECT_NEAR(j.P[0] - j0.P[0], to_mpm[0], 1e-3 * j0.P[0]) << "the counter matches what the jelly lost";
  EXPECT_GT(r.coupler().node_exchanges(), 100);
}

}  // namespace

TEST(CouplingGridExchange, JellyHitsSphBlobHeadOnMomentumKept) {
  SceneRun r(std::string(kZeroG) + "[sph]\nparticle_radius = 0.01\n" +
        jelly("[0.36, 0.5, 0.5]", "[0.15, 0.15, 0.15]", "velocity = [1.5, 0, 0]", 1000, 2e4) + R"(
[[object]]
name = "water"
solver = "sph"
shape = "box"
center = [0.62, 0.5, 0.5]
size = [0.16, 0.16, 0.16]
velocity = [-0.5, 0, 0]
[object.material]
density = 1000
)");
  head_on(r, "sph");
}

TEST(CouplingGridExchange, JellyHitsPbfBlobHeadOnMomentumKept) {
  SceneRun r(std::string(kZeroG) +
        jelly("[0.36, 0.5, 0.5]", "[0.15, 0.15, 0.15]", "velocity = [1.5, 0, 0]", 1000, 2e4) + R"(
[[object]]
name = "water"
solver = "xpbd"
kind = "fluid"
shape = "box"
center = [0.62, 0.5, 0.5]
size = [0.14, 0.14, 0.14]
resolution = [8, 8, 8]
velocity = [-0.5, 0, 0]
density = 1000
)");
  head_on(r, "xpbd");
}

// Far apart, the broad phase skips every substep: no kernel runs, the skipped counter grows.
// Thrown at each other, they then meet and exchange.
TEST(CouplingGridExchange, FarApartNeverLaunchesThenMeets) {
  SceneRun r(std::string(kZeroG) + "[sph]\nparticle_radius = 0.01\n" +
        jelly("[0.2, 0.5, 0.5]", "[0.1, 0.1, 0.1]", "velocity = [1.5, 0, 0]", 1000, 2e4) + R"(
[[object]]
name = "water"
solver = "sph"
shape = "box"
center = [0.8, 0.5, 0.5]
size = [0.1, 0.1, 0.1]
velocity = [-1.5, 0, 0]
[object.material]
density = 1000
)");
  r.world->advance_to(0.1);  // gap 0.5 m -> 0.2 m: still far
  EXPECT_EQ(r.coupler().launches(), 0);
  EXPECT_GT(r.coupler().skipped(), 50);
  EXPECT_EQ(r.coupler().node_exchanges(), 0);
  r.world->advance_to(0.2);  // they meet near t = 0.17 s
  EXPECT_GT(r.coupler().launches(), 0);
  EXPECT_GT(r.coupler().node_exchanges(), 0);
  const Moments j = mpm_moments(r.mpm());
  EXPECT_LT(j.P[0], 0.9 * j.m * 1.5) << "the jelly was slowed";
}

// Far-field water level: over the lattice columns (2r wide) outside the jelly's column, the mean
// of each column's top particle, plus r (the lattice starts r below the surface).
double far_level(const ParticleFace& f, double r, double cx, double cy, double half) {
  auto hx = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), f.x);
  std::map<std::pair<int, int>, double> top;
  for (size_t p = 0; p < hx.extent(0); ++p) {
    if (std::abs(hx(p, 0) - cx) < half && std::abs(hx(p, 1) - cy) < half) continue;
    const std::pair<int, int> c{int(std::floor(hx(p, 0) / (2 * r))), int(std::floor(hx(p, 1) / (2 * r)))};
    auto it = top.find(c);
    if (it == top.end()) top[c] = hx(p, 2);
    else it->second = std::max(it->second, double(hx(p, 2)));
  }
  double sum = 0;
  for (const auto& c : top) sum += c.second;
  return sum / double(top.size()) + r;
}

double min_z(const MpmSolver& s) {
  auto hx = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), s.particles().x);
  double z = 1e30;
  for (size_t p = 0; p < hx.extent(0); ++p) z = std::min(z, double(hx(p, 2)));
  return z;
}

// A jelly thrown (zero gravity) at a cloth whose every particle is pinned (compliance 0: kinematic):
// the pinned particles count as infinitely heavy, so they never move and the nodes they reach
// take their velocity (zero): the jelly is stopped in front of the cloth and, being elastic,
// bounces back (measured: momentum 1.0 -> -0.84 N s, its front never past x = 0.49 m).
TEST(CouplingGridExchange, PinnedParticlesAreInfinitelyHeavy) {
  SceneRun r(std::string(kZeroG) + jelly("[0.45, 0.5, 0.5]", "[0.1, 0.1, 0.1]", "velocity = [1.0, 0, 0]", 1000, 2e4) +
             R"(
[[object]]
name = "screen"
solver = "xpbd"
kind = "cloth"
shape = "grid"
center = [0.6, 0.5, 0.5]
size = [0, 0.2, 0.2]
resolution = [1, 5, 5]
density = 0.1
)" + std::string(R"([[object.pin]]
point = [0.6, 0.40, 0.40]
[[object.pin]]
point = [0.6, 0.40, 0.45]
[[object.pin]]
point = [0.6, 0.40, 0.50]
[[object.pin]]
point = [0.6, 0.40, 0.55]
[[object.pin]]
point = [0.6, 0.40, 0.60]
[[object.pin]]
point = [0.6, 0.45, 0.40]
[[object.pin]]
point = [0.6, 0.45, 0.45]
[[object.pin]]
point = [0.6, 0.45, 0.50]
[[object.pin]]
point = [0.6, 0.45, 0.55]
[[object.pin]]
point = [0.6, 0.45, 0.60]
[[object.pin]]
point = [0.6, 0.50, 0.40]
[[object.pin]]
point = [0.6, 0.50, 0.45]
[[object.pin]]
point = [0.6, 0.50, 0.50]
[[object.pin]]
point = [0.6, 0.50, 0.55]
[[object.pin]]
point = [0.6, 0.50, 0.60]
[[object.pin]]
point = [0.6, 0.55, 0.40]
[[object.pin]]
point = [0.6, 0.55, 0.45]
[[object.pin]]
point = [0.6, 0.55, 0.50]
[[object.pin]]
point = [0.6, 0.55, 0.55]
[[object.pin]]
point = [0.6, 0.55, 0.60]
[[object.pin]]
point = [0.6, 0.60, 0.40]
[[object.pin]]
point = [0.6, 0.60, 0.45]
[[object.pin]]
point = [0.6, 0.60, 0.50]
[[object.pin]]
point = [0.6, 0.60, 0.55]
[[object.pin]]
point = [0.6, 0.60, 0.60]
)"));
  const auto x0 = r.solver<XpbdSolver>("xpbd").positions();
  const Moments j0 = mpm_moments(r.mpm());
  r.world->advance_to(0.2);
  const auto x1 = r.solver<XpbdSolver>("xpbd").positions();
  double moved = 0;
  for (size_t q = 0; q < x0.size(); ++q)
    for (int a = 0; a < 3; ++a) moved = std::max(moved, std::abs(x1[q][a] - x0[q][a]));
  const Moments j = mpm_moments(r.mpm());
  std::printf("pinned cloth moved %.3e m; jelly momentum %.4f -> %.4f N s, front at x = %.4f m\n", moved, j0.P[0],
              j.P[0], j.hi[0]);
  EXPECT_EQ(moved, 0.0);
  EXPECT_LT(j.P[0], 0.2 * j0.P[0]) << "the jelly was stopped (and bounced)";
  EXPECT_LT(j.hi[0], 0.6) << "in front of the cloth";
  EXPECT_GT(r.coupler().node_exchanges(), 0);
}

// A jelly slab (500 kg/m^3, 0.2 x 0.2 x 0.1 m: wide enough to float upright; a cube of half the
// water's density tips over) set on SPH water (1000 kg/m^3) with slip contact floats steadily,
// with no water getting into it, at a draft near the density ratio's. Measured over the last 0.6 s:
// the far-field level rise gives the displaced volume, which over the slab's footprint is 21 %
// short of H rho_j / rho_w at this resolution (10 cells across): the contact acts over about a cell
// around the slab, so its bottom edges also rest on the water beside it (a wider effective
// footprint). Without slip the water beside the slab sticks to it and carries more (38 % short).
TEST(CouplingGridExchange, JellyFloatsOnSphWaterNearTheDensityRatiosDraft) {
  const double H = 0.1, W = 0.2, rho_j = 500, rho_w = 1000, r_sph = 0.01, L = 0.32, depth = 0.16, dx = 0.02;
  SceneRun r(R"(
[simulation]
duration = 2.0
fps = 10
max_dt = 1e-3
[domain]
min = [0, 0, 0]
max = [0.32, 0.32, 0.32]
[mpm]
cell_size = 0.02
[sph]
particle_radius = 0.01
[coupling.grid_exchange]
slip = true
[[object]]
name = "water"
solver = "sph"
shape = "box"
center = [0.16, 0.16, 0.08]
size = [0.32, 0.32, 0.16]
[object.material]
density = 1000
viscosity = 0.05
)" + jelly("[0.16, 0.16, 0.215]", "[0.2, 0.2, 0.1]", "", rho_j, 2e4));
  const double offset = min_z(r.mpm()) - (0.215 - 0.5 * H);  // lowest particle above the slab's face
  const double draft = H * rho_j / rho_w;
  double sum_rise = 0, sum_gap = 0, bottom_lo = 1, bottom_hi = 0;
  int samples = 0, most_inside = 0;
  for (int f = 1; f <= 20; ++f) {
    r.world->advance_to(0.1 * f);
    const double bottom = min_z(r.mpm()) - offset;
    const double level = far_level(r.other("sph"), r_sph, 0.16, 0.16, 0.5 * W + 0.02);
    if (f <= 14) continue;
    auto hx = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), r.other("sph").x);
    int inside = 0;  // water above the slab's bottom within its footprint
    for (size_t p = 0; p < hx.extent(0); ++p)
      if (std::abs(hx(p, 0) - 0.16) < 0.5 * W && std::abs(hx(p, 1) - 0.16) < 0.5 * W && hx(p, 2) > bottom) ++inside;
    most_inside = std::max(most_inside, inside);
    bottom_lo = std::min(bottom_lo, bottom);
    bottom_hi = std::max(bottom_hi, bottom);
    sum_rise += level - depth;
    sum_gap += bottom - (level - draft);
    ++samples;
  }
  const double displaced = sum_rise / samples * L * L / (W * W), gap = sum_gap / samples;
  std::printf("displaced volume / footprint %.4f m, density ratio's draft %.4f m (%.1f %%); slab bottom %.4f m "
              "(%.2f cells) above level - draft, moved %.4f m in the last 0.6 s, %d water particles inside\n",
              displaced, draft, 100 * (displaced - draft) / draft, gap, gap / dx, bottom_hi - bottom_lo, most_inside);
  EXPECT_NEAR(displaced, draft, 0.3 * draft);
  EXPECT_LT(std::abs(gap), 1.5 * dx);
  EXPECT_LT(bottom_hi - bottom_lo, 0.25 * dx) << "floats steadily";
  EXPECT_LE(most_inside, 2) << "no water gets into the jelly";
}

// A cloth (XPBD) dropped onto a sand pile (MPM) lying on the floor comes to rest on it: no cloth
// particle ends up deeper than one MPM cell below the sand's surface beneath it (the highest sand
// particle within half a cell in x and y), and the cloth stays well above the floor.
TEST(CouplingGridExchange, ClothLandsOnSandPileWithoutSinkingIn) {
  const double dx = 0.02;
  SceneRun r(R"(
[simulation]
duration = 0.5
fps = 10
max_dt = 1e-3
[domain]
min = [0, 0, 0]
max = [0.4, 0.4, 0.3]
boundary = "friction"
friction = 0.5
[mpm]
cell_size = 0.02
[[object]]
name = "sand"
solver = "mpm"
shape = "box"
center = [0.2, 0.2, 0.04]
size = [0.2, 0.2, 0.08]
[object.material]
model = "sand"
density = 1600
youngs_modulus = 3.5e5
poisson_ratio = 0.3
friction_angle = 30
[[object]]
name = "cloth"
solver = "xpbd"
kind = "cloth"
shape = "grid"
center = [0.2, 0.2, 0.13]
size = [0.16, 0.16, 0]
resolution = [17, 17, 1]
density = 0.5
thickness = 0.005
)");
  ASSERT_EQ(r.world->couplers().size(), 1u);
  r.world->advance_to(0.5);
  auto hs = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), r.mpm().particles().x);
  auto hc = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), r.other("xpbd").x);
  auto hv = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), r.other("xpbd").v);
  double worst = -1e30, lowest = 1e30, vmax = 0;
  int over_sand = 0;
  for (size_t c = 0; c < hc.extent(0); ++c) {
    double surface = -1e30;
    for (size_t p = 0; p < hs.extent(0); ++p)
      if (std::abs(hs(p, 0) - hc(c, 0)) < 0.5 * dx && std::abs(hs(p, 1) - hc(c, 1)) < 0.5 * dx)
        surface = std::max(surface, double(hs(p, 2)));
    lowest = std::min(lowest, double(hc(c, 2)));
    vmax = std::max(vmax, std::sqrt(hv(c, 0) * hv(c, 0) + hv(c, 1) * hv(c, 1) + hv(c, 2) * hv(c, 2)));
    if (surface < -1e29) continue;
    ++over_sand;
    worst = std::max(worst, surface - double(hc(c, 2)));
  }
  std::printf("cloth particles over sand %d of %zu; deepest below the sand surface %.4f m (%.2f cells); lowest cloth "
              "particle at z = %.4f m; fastest %.3f m/s; %lld node exchanges\n",
              over_sand, hc.extent(0), worst, worst / dx, lowest, vmax, r.coupler().node_exchanges());
  EXPECT_GT(over_sand, 200);
  EXPECT_LT(worst, dx) << "no interpenetration beyond one cell";
  EXPECT_GT(lowest, 0.03) << "the cloth rests on the sand, not on the floor";
  EXPECT_LT(lowest, 0.11) << "it fell from 0.13 m onto the sand (top near 0.08 m)";
  EXPECT_LT(vmax, 0.2) << "and has come to rest";
}

// Sand (1.3 kg) dropped onto a light cloth (0.05 kg) pinned at its corners: the cloth sags like a
// hammock and carries it; no sand gets through (every sand particle stays above the cloth's
// lowest point less a cell), though the velocity exchange alone would give the cloth little say.
TEST(CouplingGridExchange, PinnedClothCarriesSand) {
  const double dx = 0.02;
  SceneRun r(R"([simulation]
duration = 0.6
fps = 10
max_dt = 1e-3
[domain]
min = [0, 0, 0]
max = [0.4, 0.4, 0.4]
boundary = "friction"
friction = 0.5
[mpm]
cell_size = 0.02
[[object]]
name = "sand"
solver = "mpm"
shape = "box"
center = [0.2, 0.2, 0.3]
size = [0.1, 0.1, 0.08]
[object.material]
model = "sand"
density = 1600
youngs_modulus = 5e4
poisson_ratio = 0.3
friction_angle = 30
[[object]]
name = "cloth"
solver = "xpbd"
kind = "cloth"
shape = "grid"
center = [0.2, 0.2, 0.2]
size = [0.3, 0.3, 0]
resolution = [16, 16, 1]
density = 0.5
thickness = 0.005
[[object.pin]]
point = [0.05, 0.05, 0.2]
[[object.pin]]
point = [0.35, 0.05, 0.2]
[[object.pin]]
point = [0.05, 0.35, 0.2]
[[object.pin]]
point = [0.35, 0.35, 0.2]
)");
  r.world->advance_to(0.6);
  auto hs = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), r.mpm().particles().x);
  const auto cloth = r.solver<XpbdSolver>("xpbd").positions();
  double sand_lo = 1e30, cloth_lo = 1e30;
  for (size_t p = 0; p < hs.extent(0); ++p) sand_lo = std::min(sand_lo, double(hs(p, 2)));
  for (const Vec3d& c : cloth) cloth_lo = std::min(cloth_lo, c[2]);
  std::printf("lowest sand particle %.4f m, lowest cloth particle %.4f m (pins at 0.2 m)\n", sand_lo, cloth_lo);
  EXPECT_LT(cloth_lo, 0.2 - 0.002) << "the cloth sagged under the sand";
  EXPECT_GT(sand_lo, cloth_lo - dx) << "no sand fell through";
  EXPECT_GT(sand_lo, 0.15);
}

namespace {
std::string shipped_scene(const std::string& name, const std::vector<std::pair<std::string, std::string>>& edits) {
  std::ifstream in(std::string(SPLATSIM_SOURCE_DIR) + "/scenes/" + name);
  std::stringstream ss;
  ss << in.rdbuf();
  std::string text = ss.str();
  for (const auto& e : edits) {
    const size_t at = text.find(e.first);
    if (at == std::string::npos) throw std::logic_error("scene text not found: " + e.first);
    text.replace(at, e.first.size(), e.second);
  }
  return text;
}
}  // namespace

// scenes/jelly_into_water.toml, coarse (MPM cells 2 cm, SPH radius 1 cm): the donut jelly flies
// over the pool wall, splashes in (water thrown above the wall's top) and is stopped by the water,
// which took its downward momentum through the coupler; at t = 0.7 s it floats in the pool
// (measured: fastest fall 1.23 m/s sampled, 16.5 N s from the water, vz -0.035 m/s at the end).
TEST(CouplingGridExchange, JellyIntoWaterSceneCoarse) {
  SceneRun r(shipped_scene("jelly_into_water.toml", {{"cell_size = 0.01 ", "cell_size = 0.02 "},
                                                     {"particle_radius = 0.006", "particle_radius = 0.01 "}}),
             std::string(SPLATSIM_SOURCE_DIR) + "/scenes/jelly_into_water.toml");
  const double m = mpm_moments(r.mpm()).m;
  double splash = 0, fastest_down = 0;
  for (int f = 1; f <= 14; ++f) {
    r.world->advance_to(0.05 * f);
    const Moments j = mpm_moments(r.mpm()), w = face_moments(r.other("sph"));
    splash = std::max(splash, w.hi[2]);
    fastest_down = std::min(fastest_down, j.P[2] / j.m);
  }
  const Moments j = mpm_moments(r.mpm());
  const double* to_mpm = r.coupler().momentum_to_mpm();
  std::printf("donut %.3f kg at (%.3f, %.3f, %.3f) m, vz %.3f m/s (fastest down %.3f); water up to z = %.3f m; "
              "momentum from the water %.3f N s (z)\n",
              m, j.c[0], j.c[1], j.c[2], j.P[2] / m, fastest_down, splash, to_mpm[2]);
  EXPECT_GT(j.c[0], 0.45) << "in the pool";
  EXPECT_LT(j.c[2], 0.12) << "in the water, not above it";
  EXPECT_GT(splash, 0.16) << "a splash above the wall";
  EXPECT_LT(fastest_down, -1.0) << "sampled every 0.05 s";
  EXPECT_GT(j.P[2] / m, 0.5 * fastest_down) << "the water stopped it";
  EXPECT_GT(to_mpm[2], m * -fastest_down) << "its fall was stopped and it is held up";
}

namespace {
// Whether p lies in the tet (a, b, c, d) (barycentric coordinates all >= 0).
bool in_tet(const Vec3d& p, const Vec3d& a, const Vec3d& b, const Vec3d& c, const Vec3d& d) {
  const auto sub = [](const Vec3d& u, const Vec3d& v) { return Vec3d{u[0] - v[0], u[1] - v[1], u[2] - v[2]}; };
  const auto det = [](const Vec3d& u, const Vec3d& v, const Vec3d& w) {
    return u[0] * (v[1] * w[2] - v[2] * w[1]) - u[1] * (v[0] * w[2] - v[2] * w[0]) + u[2] * (v[0] * w[1] - v[1] * w[0]);
  };
  const Vec3d e1 = sub(b, a), e2 = sub(c, a), e3 = sub(d, a), q = sub(p, a);
  const double D = det(e1, e2, e3);
  if (!(std::abs(D) > 0)) return false;
  const double l1 = det(q, e2, e3) / D, l2 = det(e1, q, e3) / D, l3 = det(e1, e2, q) / D;
  return l1 >= 0 && l2 >= 0 && l3 >= 0 && l1 + l2 + l3 <= 1;
}
}  // namespace

// scenes/sand_on_bunny.toml, coarse (MPM cells 1.6 cm, a 10^3 lattice bunny): the sand lands on the
// bunny, which is pressed down, and sheds onto the floor around it; no sand particle is inside
// the bunny's tets deeper than one cell from its surface (the nearest surface particle), and
// the bunny carried the sand's weight while it lay on it (momentum to the sand upwards).
TEST(CouplingGridExchange, SandOnBunnySceneCoarse) {
  const double dx = 0.016;
  SceneRun r(shipped_scene("sand_on_bunny.toml", {{"cell_size = 0.008 ", "cell_size = 0.016 "},
                                                  {"resolution = [17, 17, 17]", "resolution = [10, 10, 10]"}}),
             std::string(SPLATSIM_SOURCE_DIR) + "/scenes/sand_on_bunny.toml");
  XpbdSolver& bunny = r.solver<XpbdSolver>("xpbd");
  const auto top = [&] {
    double z = 0;
    for (const Vec3d& p : bunny.positions()) z = std::max(z, p[2]);
    return z;
  };
  const double top0 = top();
  double lowest_top = top0;
  for (int f = 1; f <= 8; ++f) {
    r.world->advance_to(0.1 * f);
    lowest_top = std::min(lowest_top, top());
  }
  const std::vector<Vec3d> x = bunny.positions();
  std::vector<char> on_surface(x.size(), 0);
  for (const auto& t : bunny.model().triangles)
    for (int k : t) on_surface[size_t(k)] = 1;
  auto hs = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), r.mpm().particles().x);
  int inside = 0, deep = 0, on_floor = 0;
  double deepest = 0;
  for (size_t p = 0; p < hs.extent(0); ++p) {
    const Vec3d s{hs(p, 0), hs(p, 1), hs(p, 2)};
    if (s[2] < 0.03) ++on_floor;
    bool in = false;
    for (const auto& t : bunny.model().tets)
      if (in_tet(s, x[size_t(t[0])], x[size_t(t[1])], x[size_t(t[2])], x[size_t(t[3])])) {
        in = true;
        break;
      }
    if (!in) continue;
    ++inside;
    double d = 1e30;
    for (size_t q = 0; q < x.size(); ++q)
      if (on_surface[q])
        d = std::min(d, std::hypot(s[0] - x[q][0], s[1] - x[q][1], s[2] - x[q][2]));
    deepest = std::max(deepest, d);
    if (d > dx) ++deep;
  }
  const double* to_mpm = r.coupler().momentum_to_mpm();
  std::printf("bunny top %.4f -> lowest %.4f m; %zu sand particles, %d on the floor, %d inside the bunny's tets "
              "(deepest %.4f m = %.2f cells from its surface, %d beyond a cell); momentum to the sand %.3f N s (z)\n",
              top0, lowest_top, hs.extent(0), on_floor, inside, deepest, deepest / dx, deep, to_mpm[2]);
  EXPECT_LT(lowest_top, top0 - 0.005) << "the bunny was pressed down";
  EXPECT_GT(on_floor, int(hs.extent(0) / 4)) << "sand shed onto the floor";
  EXPECT_EQ(deep, 0) << "no sand deeper than a cell inside the bunny";
  EXPECT_GT(to_mpm[2], 0.5) << "the bunny pushed the sand up";
}
