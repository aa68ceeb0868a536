// MPM <-> SPH and MPM <-> XPBD two-way coupling by grid-mediated momentum exchange (SPEC
// section 6, item 3; issue 13): linear momentum kept to round-off through head-on collisions
// (wall-free, zero gravity), a jelly floating on SPH water at the density ratio's draft, a cloth
// landing on a sand pile without sinking into it, and the broad phase.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "couplers/grid_exchange/grid_exchange_coupler.hpp"
#include "solvers/mpm/mpm_solver.hpp"
#include "solvers/sph/sph_solver.hpp"
#include "solvers/xpbd/xpbd_solver.hpp"
#include "support/scene_world.hpp"

using namespace splatsim;

namespace {

struct SceneRun : test::SceneWorld {
  explicit SceneRun(const std::string& text) : SceneWorld(text, "grid_exchange_test.toml") {}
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
