// The weakly compressible MPM fluid (kernels/mpm/materials/fluid.hpp): its equation of state and
// stress, storage (J only, no F), the dam break against Martin & Moyce 1952 (VALIDATION.md 1a),
// the hydrostatic pressure at the bottom of a resting column and of a released one, the energy
// budget, re-sorting, the exported Gaussians, and a 2-thread run against a 1-thread run.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numeric>
#include <random>
#include <string>
#include <vector>

#include "kernels/mpm/materials/fluid.hpp"
#include "solvers/mpm/mpm_keys.hpp"
#include "solvers/mpm/mpm_solver.hpp"
#include "support/hdf5_dataset.hpp"
#include "support/scene_world.hpp"

using namespace splatsim;
namespace fs = std::filesystem;

namespace {

std::string num(double v) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.17g", v);
  return buf;
}

// The dam break of Martin & Moyce 1952 (n^2 = 2): a water column a wide and 2a high against the
// wall x = 0, in a plane-strain slab 4 cells thick with slip walls. `cells` across a.
constexpr double kA = 0.1, kG = 9.81;
std::string dam_break(int cells, double duration = 1.0) {
  const double dx = kA / cells;
  return "[simulation]\nduration = " + num(duration) + "\nfps = 20\nmax_dt = 1e-3\ncfl = 0.4\ngravity = [0, 0, " +
         num(-kG) + "]\n[domain]\nmin = [0, 0, 0]\nmax = [" + num(4 * kA) + ", " + num(4 * dx) + ", " +
         num(2 * kA + 4 * dx) + "]\nboundary = \"slip\"\n[mpm]\ncell_size = " + num(dx) +
         "\n[output]\nply = false\n[[object]]\nname = \"water\"\nshape = \"box\"\ncenter = [" + num(0.5 * kA) + ", " +
         num(2 * dx) + ", " + num(kA) + "]\nsize = [" + num(kA) + ", " + num(4 * dx) + ", " + num(2 * kA) +
         "]\nsample_spacing = 0.5\n[object.material]\nmodel = \"fluid\"\ndensity = 1000\nviscosity = 1e-3\n";
}

struct FluidRun : test::SceneWorld {
  explicit FluidRun(const std::string& text) : SceneWorld(text, "fluid.toml") {}
  MpmSolver& mpm() const { return solver<MpmSolver>("mpm"); }
  template <class View>
  static auto host(const View& v) {
    return Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), v);
  }
  double leading_x() const {
    const auto x = host(mpm().particles().x);
    double front = -1e300;
    for (size_t p = 0; p < x.extent(0); ++p) front = std::max(front, x(p, 0));
    return front;
  }
};

const double* const kNoState = nullptr;  // the fluid has no plastic state

mpm::Fluid::Params<double> fluid_params(double K, double gamma, double eta) {
  const double v[3] = {K, gamma, eta};
  return mpm::Fluid::params<double>(v);
}

}  // namespace

// dPsi/dJ = -p(J) (central difference), p(1) = 0, p > 0 under compression; the Kirchhoff stress
// is -p J I plus a traceless, symmetric viscous part 2 J eta dev(sym C).
TEST(FluidMaterial, PressureIsTheEnergysDerivativeAndViscosityIsDeviatoric) {
  for (double gamma : {1.0, 7.0}) {
    const auto p = fluid_params(2e6, gamma, 0.5);
    EXPECT_EQ(mpm::Fluid::pressure(p, 1.0), 0.0);
    for (double J : {0.9, 0.99, 1.0, 1.02, 1.3}) {
      const double h = 1e-6;
      const double dpsi = (mpm::Fluid::energy_density(p, J + h, kNoState) - mpm::Fluid::energy_density(p, J - h, kNoState)) / (2 * h);
      EXPECT_NEAR(dpsi, -mpm::Fluid::pressure(p, J), 1e-6 * 2e6) << "gamma " << gamma << " J " << J;
      EXPECT_GE(mpm::Fluid::energy_density(p, J, kNoState), 0.0);
    }
    EXPECT_GT(mpm::Fluid::pressure(p, 0.99), 0.0);
    EXPECT_LT(mpm::Fluid::pressure(p, 1.01), 0.0);
    // Whole-number gamma takes the multiplication path: the same as pow.
    EXPECT_EQ(p.igamma, static_cast<int>(gamma));
    for (double J : {0.93, 1.0001, 1.2})
      EXPECT_NEAR(mpm::Fluid::pressure(p, J), 2e6 / gamma * (std::pow(J, -gamma) - 1), 1e-12 * 2e6);
    // Small compression: p ~ K (1 - J) for any gamma.
    EXPECT_NEAR(mpm::Fluid::pressure(p, 1 - 1e-5), 2e6 * 1e-5, 2e6 * 1e-5 * 1e-3 * gamma);
  }
  const auto q = fluid_params(2e6, 6.5, 0);  // a fractional gamma goes through pow
  EXPECT_EQ(q.igamma, 0);
  EXPECT_NEAR(mpm::Fluid::pressure(q, 0.97), 2e6 / 6.5 * (std::pow(0.97, -6.5) - 1), 1e-9);
  const auto p = fluid_params(2e6, 7, 0.5);
  Mat3<double> C;
  const double c[3][3] = {{0.3, -1.2, 0.5}, {2.0, -0.7, 0.1}, {0.4, 0.9, 1.1}};
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) C(a, b) = c[a][b];
  const double J = 0.995;
  const Mat3<double> tau = mpm::Fluid::kirchhoff(p, J, C, kNoState);
  EXPECT_NEAR(trace(tau) / 3, -mpm::Fluid::pressure(p, J) * J, 1e-9);
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) {
      EXPECT_NEAR(tau(a, b), tau(b, a), 1e-12);
      if (a != b) EXPECT_NEAR(tau(a, b), J * 0.5 * (C(a, b) + C(b, a)), 1e-12);
    }
  EXPECT_DOUBLE_EQ(mpm::Fluid::wave_speed(std::vector<double>{1e6, 7, 0}.data(), 1000), std::sqrt(1e3));
}

// A fluid written without youngs_modulus; fluid particles get a J row and no F row: a jelly and a
// fluid in one grid keep F for the jelly only, whatever order the file lists them in.
TEST(MpmFluid, FluidParticlesStoreJAndNoDeformationGradient) {
  const std::string base = R"(
[simulation]
duration = 0.1
[domain]
min = [0, 0, 0]
max = [0.4, 0.4, 0.4]
boundary = "slip"
[mpm]
cell_size = 0.02
[[object]]
name = "water"
shape = "box"
center = [0.2, 0.2, 0.05]
size = [0.3, 0.3, 0.1]
[object.material]
model = "fluid"
density = 1000
)";
  const std::string jelly = R"(
[[object]]
name = "jelly"
shape = "sphere"
radius = 0.05
center = [0.2, 0.2, 0.3]
[object.material]
model = "fixed_corotated"
density = 1000
youngs_modulus = 1e5
poisson_ratio = 0.3
)";
  const FluidRun fluid(base);
  const MpmSolver& s = fluid.mpm();
  const int n = s.particles().size();
  ASSERT_GT(n, 1000);
  EXPECT_EQ(s.particles().F.extent(0), 0u);  // not a single F
  EXPECT_EQ(s.particles().J.extent(0), static_cast<size_t>(n));
  EXPECT_EQ(s.particles().j_begin, 0);
  EXPECT_EQ(s.particles().plastic.extent(0), 0u);
  // The same particles as a jelly (same shape, spacing and seed): 8 more scalars per particle.
  std::string as_jelly = base;
  as_jelly.replace(as_jelly.find("model = \"fluid\""), 15, "model = \"fixed_corotated\"\nyoungs_modulus = 1e5\npoisson_ratio = 0.3");
  const FluidRun solid(as_jelly);
  ASSERT_EQ(solid.mpm().particles().size(), n);
  EXPECT_EQ(solid.mpm().particles().F.extent(0), static_cast<size_t>(n));
  EXPECT_EQ(solid.mpm().particles().J.extent(0), 0u);
  EXPECT_EQ(solid.mpm().device_bytes() - s.device_bytes(), static_cast<size_t>(n) * 8 * sizeof(Real));

  // Mixed, the fluid listed first: the jelly's range comes first and alone has F rows.
  const FluidRun mixed(base + jelly);
  const MpmSolver& m = mixed.mpm();
  ASSERT_EQ(m.objects().size(), 2u);
  EXPECT_EQ(m.objects()[0].name, "jelly");
  EXPECT_TRUE(m.objects()[0].stores_F);
  EXPECT_FALSE(m.objects()[1].stores_F);
  const int n_jelly = m.objects()[0].end - m.objects()[0].begin;
  EXPECT_EQ(m.particles().F.extent(0), static_cast<size_t>(n_jelly));
  EXPECT_EQ(m.particles().j_begin, n_jelly);
  EXPECT_EQ(m.particles().J.extent(0), static_cast<size_t>(m.particles().size() - n_jelly));
  // The state file writes the fluid's F as the isotropic J^(1/3) I of its volume ratio.
  mixed.world->advance_to(0.05);
  const StateFrame f = mixed.world->state(0);
  ASSERT_EQ(f.objects.size(), 2u);
  const auto J = FluidRun::host(m.particles().J);
  double Jmin = 1e300, Jmax = -1e300;
  for (size_t q = 0; q < J.extent(0); ++q) Jmin = std::min(Jmin, J(q)), Jmax = std::max(Jmax, J(q));
  EXPECT_LT(Jmin, 1.0 - 1e-4);  // the water, resting on the floor, compresses under its weight
  for (const ObjectState& o : f.objects) {
    if (o.name != "water") continue;
    ASSERT_EQ(o.F.size(), o.count * 9);
    for (size_t q = 0; q < o.count; ++q) {
      const double* F = &o.F[q * 9];
      EXPECT_EQ(F[1], 0.0);
      EXPECT_EQ(F[0], F[4]);
      EXPECT_EQ(F[0], F[8]);
      EXPECT_GE(F[0] * F[0] * F[0], Jmin * (1 - 1e-12));
      EXPECT_LE(F[0] * F[0] * F[0], Jmax * (1 + 1e-12));
    }
  }
}

// Fluid Gaussians keep the rest sphere of their particle's volume through the flow; the jelly's
// in the same scene are deformed by F.
TEST(MpmFluid, ExportedFluidGaussiansAreRestSpheres) {
  const std::string text = R"(
[simulation]
duration = 0.2
[domain]
min = [0, 0, 0]
max = [0.4, 0.4, 0.4]
boundary = "slip"
[mpm]
cell_size = 0.025
[[object]]
name = "water"
shape = "box"
center = [0.1, 0.2, 0.15]
size = [0.15, 0.3, 0.25]
velocity = [1, 0, 0]
[object.material]
model = "fluid"
density = 1000
[[object]]
name = "jelly"
shape = "box"
center = [0.3, 0.2, 0.05]
size = [0.1, 0.1, 0.1]
velocity = [0, 0, -2]
[object.material]
model = "fixed_corotated"
density = 1000
youngs_modulus = 2e4
poisson_ratio = 0.3
)";
  const FluidRun r(text);
  r.world->advance_to(0.1);  // sloshing water, a squashed jelly
  const MpmSolver& s = r.mpm();
  const GaussianCloud c = r.world->gaussians();
  ASSERT_EQ(c.count, s.particle_count());
  // Exported range by range (the jelly's first: materials with F lead), in construction order.
  const auto vol0 = FluidRun::host(s.particles().vol0);
  const std::vector<int> at = s.export_order();
  size_t g = 0;
  double jelly_anisotropy = 0;
  for (const MpmSolver::ObjectRange& o : s.objects()) {
    for (int q = o.begin; q < o.end; ++q, ++g) {
      const double sigma0 = std::cbrt(3 * vol0(static_cast<size_t>(at[static_cast<size_t>(q)])) / (4 * M_PI));
      if (o.name == "water") {
        for (int a = 0; a < 3; ++a) ASSERT_NEAR(c.scale[g * 3 + a], std::log(sigma0), 1e-6) << "water Gaussian " << g;
        ASSERT_EQ(c.rot[g * 4], 1.0f);
        ASSERT_EQ(c.rot[g * 4 + 1], 0.0f);
      } else {
        const float* sc = &c.scale[g * 3];
        jelly_anisotropy = std::max(jelly_anisotropy, double(std::max({sc[0], sc[1], sc[2]}) - std::min({sc[0], sc[1], sc[2]})));
      }
    }
  }
  EXPECT_EQ(g, c.count);
  EXPECT_GT(jelly_anisotropy, 0.05);  // the jelly's Gaussians did deform
}

// Re-sorting moves J with its particle: a mixed run from a shuffled start, re-sorted every
// second substep (~150 re-sorts), matches a never re-sorted one to round-off.
TEST(MpmFluid, ResortingKeepsJWithItsParticle) {
  const std::string text = dam_break(8, 0.2) + R"(
[[object]]
name = "jelly"
shape = "box"
center = [0.3, 0.0166, 0.05]
size = [0.05, 0.03, 0.05]
[object.material]
model = "fixed_corotated"
density = 1000
youngs_modulus = 1e5
poisson_ratio = 0.3
)";
  FluidRun sorted(text), plain(text);
  {  // a random order within each range, through the solver's own permutation
    MpmSolver& s = sorted.mpm();
    std::vector<int> order(static_cast<size_t>(s.particles().size()));
    std::iota(order.begin(), order.end(), 0);
    std::mt19937 rng(3);
    for (const auto& o : s.objects()) std::shuffle(order.begin() + o.begin, order.begin() + o.end, rng);
    Kokkos::View<int*, Device> d("order", order.size());
    Kokkos::deep_copy(d, Kokkos::View<int*, Kokkos::HostSpace>(order.data(), order.size()));
    s.permute_particles(ExecSpace(), d);
  }
  sorted.mpm().set_sort_every(2);
  plain.mpm().set_sort_every(0);
  sorted.world->advance_to(0.05);
  plain.world->advance_to(0.05);
  ASSERT_EQ(sorted.world->steps(), plain.world->steps());
  const StateFrame a = sorted.world->state(0), b = plain.world->state(0);
  ASSERT_EQ(a.objects.size(), b.objects.size());
  for (size_t k = 0; k < a.objects.size(); ++k) {
    double dx = 0, dF = 0;
    for (size_t i = 0; i < a.objects[k].x.size(); ++i) dx = std::max(dx, std::abs(a.objects[k].x[i] - b.objects[k].x[i]));
    for (size_t i = 0; i < a.objects[k].F.size(); ++i) dF = std::max(dF, std::abs(a.objects[k].F[i] - b.objects[k].F[i]));
    EXPECT_LT(dx, 1e-9) << a.objects[k].name;
    EXPECT_LT(dF, 1e-9) << a.objects[k].name;
  }
}

// Martin & Moyce 1952, n^2 = 2 (VALIDATION.md 1a): the surge front Z = x/a against
// T = t sqrt(2g/a), at the default resolution a/12 (8.3 mm cells for a = 0.1 m, ~7000
// particles). The simulated front at T - 0.175 (Lethe's gate-opening shift, VALIDATION.md 1a)
// is within 5 % of every tabulated point from T = 0.84 to 2.5. The first point, T = 0.41 (a
// quarter inch from the gate, in its opening, which the shift does not model: the water there
// leads even an instantaneous release), is within 10 %. Without the shift the front leads the
// experiment by up to 14 % (bench_mpm_accuracy_dambreak, docs/accuracy.md). The front is the
// leading particle: Z = 1 + (x_lead(t) - x_lead(0)) / a. Along the way, the total energy
// (kinetic + potential + the equation of state's stored energy) never exceeds its initial value
// by more than 1e-3 of the initial potential energy above the floor.
TEST(MpmFluid, DamBreakFrontFollowsMartinMoyce) {
  const FluidRun r(dam_break(12, 1.0));
  const double tscale = std::sqrt(kA / (2 * kG));
  const double T_ref[] = {0.41, 0.84, 1.19, 1.43, 1.63, 1.82, 1.97, 2.20, 2.32, 2.50};
  const double Z_ref[] = {1.11, 1.23, 1.44, 1.67, 1.89, 2.11, 2.33, 2.56, 2.78, 3.00};
  const double shift = 0.175;
  const double lead0 = r.leading_x();
  const EnergyBudget e0 = r.world->energy();
  ASSERT_GT(e0.potential, 0);
  double worst_rise = -1e300;
  for (int k = 0; k < 10; ++k) {
    const double T = T_ref[k] - shift;
    // Energy sampled densely on the way to each point.
    const double t_prev = r.world->time();
    for (int j = 1; j <= 5; ++j) {
      r.world->advance_to(t_prev + (T * tscale - t_prev) * j / 5);
      worst_rise = std::max(worst_rise, r.world->energy().total() - e0.total());
    }
    const double Z = 1 + (r.leading_x() - lead0) / kA;
    const double err = std::abs(Z - Z_ref[k]) / Z_ref[k];
    std::printf("T = %.2f: Z = %.3f (Martin & Moyce %.2f, %+.1f %%)\n", T_ref[k], Z, Z_ref[k], 100 * (Z - Z_ref[k]) / Z_ref[k]);
    EXPECT_LT(err, k == 0 ? 0.10 : 0.05) << "T = " << T_ref[k];
  }
  std::printf("largest energy rise %.3e J of %.3e J potential\n", worst_rise, e0.potential);
  EXPECT_LT(worst_rise, 1e-3 * e0.potential);
  // The energy went somewhere: the surge has kinetic energy and the potential dropped.
  const EnergyBudget e = r.world->energy();
  EXPECT_LT(e.potential, 0.8 * e0.potential);
  EXPECT_GT(e.kinetic, 0.05 * e0.potential);
}

namespace {

// A column h = 0.2 m deep filling a slip-walled tank 0.1 m long and 4 cells thick (default
// K = 1e6 Pa), cells of dx, and what it reads over [t0, t1]: the bottom pressure from J through
// the equation of state (the mean p(J_p) over the particles of the bottom cell layer z < dx, plus
// rho g times their mean height: the hydrostatic increment down to the floor) sampled every
// 0.01 s, its mean and worst deviation from rho g h (rho h is the column's mass per floor area,
// so the target holds however much the water compressed), the largest change of sum V0 J and of
// the surface (the 99th percentile of the particle heights) from their values at t0, the most
// particles on a side wall, the largest kinetic energy and energy rise over the initial total.
struct ColumnReading {
  double mean_rel, worst_rel, volume_drift, surface_drift, kinetic_rel, rise_rel;
  int on_side_walls, particles;
};
constexpr double kColumnH = 0.2, kWater = 1000;

ColumnReading hydrostatic_column(double dx, bool hydrostatic_start, double t0, double t1) {
  const double ny = 4 * dx;
  const std::string text = "[simulation]\nduration = " + num(t1) +
                           "\nfps = 20\nmax_dt = 1e-3\ngravity = [0, 0, " + num(-kG) +
                           "]\n[domain]\nmin = [0, 0, 0]\nmax = [0.1, " + num(ny) + ", 0.25]\nboundary = \"slip\"\n"
                           "[mpm]\ncell_size = " + num(dx) + "\n[[object]]\nname = \"water\"\nshape = \"box\"\n"
                           "center = [0.05, " + num(ny / 2) + ", " + num(kColumnH / 2) + "]\nsize = [0.1, " + num(ny) +
                           ", " + num(kColumnH) + "]\nsample_spacing = 0.5\n[object.material]\nmodel = \"fluid\"\n"
                           "density = 1000\nviscosity = 1e-3\nhydrostatic_start = " + (hydrostatic_start ? "1" : "0") +
                           "\n";
  const FluidRun r(text);
  const MpmSolver& s = r.mpm();
  const auto params = mpm::Fluid::params<double>(s.objects()[0].material_values.data());
  const size_t jb = static_cast<size_t>(s.particles().j_begin);
  if (hydrostatic_start) {  // p(J) = rho g d, d the depth below the top particle
    const auto x = FluidRun::host(s.particles().x);
    const auto J = FluidRun::host(s.particles().J);
    double top = 0;
    for (size_t q = 0; q < x.extent(0); ++q) top = std::max(top, double(x(q, 2)));
    EXPECT_NEAR(top, kColumnH, 0.05 * dx);
    for (size_t q = 0; q < x.extent(0); ++q)
      EXPECT_NEAR(mpm::Fluid::pressure(params, double(J(q - jb))), kWater * kG * (top - x(q, 2)), 1e-6) << q;
  }
  const auto vol0 = FluidRun::host(s.particles().vol0);
  struct Sample {
    double p, volume, top;
    int on_side_walls;
  };
  auto read = [&] {
    const auto x = FluidRun::host(s.particles().x);
    const auto J = FluidRun::host(s.particles().J);
    Sample out{0, 0, 0, 0};
    double p = 0, z = 0;
    int n = 0;
    std::vector<double> heights;
    for (size_t q = 0; q < x.extent(0); ++q) {
      const double Jq = J(q - jb);
      out.volume += vol0(q) * Jq;
      heights.push_back(x(q, 2));
      out.on_side_walls += x(q, 0) <= 0 || x(q, 0) >= 0.1 || x(q, 1) <= 0 || x(q, 1) >= ny;
      if (x(q, 2) < dx) p += mpm::Fluid::pressure(params, Jq), z += x(q, 2), ++n;
    }
    std::sort(heights.begin(), heights.end());
    out.top = heights[heights.size() * 99 / 100];
    out.p = p / n + kWater * kG * z / n;
    return out;
  };
  const EnergyBudget e0 = r.world->energy();
  const double expected = kWater * kG * kColumnH;
  ColumnReading out{0, 0, 0, 0, 0, -1e300, 0, static_cast<int>(s.particle_count())};
  Sample first{};
  int samples = 0;
  const int k0 = static_cast<int>(std::lround(100 * t0)), k1 = static_cast<int>(std::lround(100 * t1));
  for (int k = 1; k <= k1; ++k) {
    r.world->advance_to(0.01 * k);
    const EnergyBudget e = r.world->energy();
    out.rise_rel = std::max(out.rise_rel, (e.total() - e0.total()) / e0.potential);
    if (k < k0) continue;
    const Sample now = read();
    if (k == k0) first = now;
    out.mean_rel += (now.p - expected) / expected, ++samples;
    out.worst_rel = std::max(out.worst_rel, std::abs(now.p - expected) / expected);
    out.kinetic_rel = std::max(out.kinetic_rel, e.kinetic / e0.potential);
    out.volume_drift = std::max(out.volume_drift, std::abs(now.volume - first.volume) / first.volume);
    out.surface_drift = std::max(out.surface_drift, std::abs(now.top - first.top));
    out.on_side_walls = std::max(out.on_side_walls, now.on_side_walls);
  }
  out.mean_rel /= samples;
  std::printf("dx %.3f, %s: bottom pressure %+.2f %% of rho g h over %.2f-%.2f s (worst sample %.2f %%), kinetic "
              "%.2e of the potential; sum V0 J drift %.2e, surface drift %.2e m, %d of %d particles on side walls\n",
              dx, hydrostatic_start ? "hydrostatic start" : "from J = 1", 100 * out.mean_rel, t0, t1,
              100 * out.worst_rel, out.kinetic_rel, out.volume_drift, out.surface_drift, out.on_side_walls,
              out.particles);
  return out;
}

}  // namespace

// The column at dx = h/20, started at rest in hydrostatic equilibrium (hydrostatic_start = 1:
// each particle's J from the equation of state for p = rho g d, d its depth below the surface),
// read over 0.4 ... 0.8 s. Measured: mean +0.31 %, the worst sample 1.7 %. The state does not
// drift: sum V0 J (2e-5 of the volume; the compression it holds is 1e-3) and the surface
// (0.02 mm) hold, and 1 particle of 4825 touches a side wall. Before the grid update matched wall nodes
// with a tolerance, the walls at x = 0.1 m and y = 0.04 m (their nodes at 0.09999999999999999 and
// 0.039999999999999994) were missed, 6 to 15 % of the particles piled into those planes and the
// reading fell to -18 % at 1 s (docs/accuracy.md).
TEST(MpmFluid, HydrostaticPressureAtTheBottom) {
  const double dx = 0.01;
  const ColumnReading c = hydrostatic_column(dx, true, 0.4, 0.8);
  EXPECT_NEAR(c.mean_rel, 0, 0.02);
  EXPECT_LT(c.worst_rel, 0.03);
  EXPECT_LT(c.volume_drift, 1e-4);
  EXPECT_LT(c.surface_drift, 0.05 * dx);  // half a millimetre
  EXPECT_LE(c.on_side_walls, c.particles / 1000);
  EXPECT_LT(c.kinetic_rel, 1e-5);
  EXPECT_LT(c.rise_rel, 1e-3);
}

// Released from J = 1 (hydrostatic_start = 0, the default) the column rings in a slow volumetric
// mode (period 0.7 s at dx = h/20, 0.55 s at h/10, docs/accuracy.md; +27 % at 0.3 s at h/20), but
// settles onto the same state without drifting. At h/10 (cheap), over 1.0 ... 1.5 s, measured:
// mean -0.68 %, the worst sample 2.5 %; sum V0 J (4.5e-5) and the surface (0.1 mm) hold, 2 of
// 1256 particles on a side wall.
TEST(MpmFluid, ReleasedColumnSettlesWithoutDrift) {
  const double dx = 0.02;
  const ColumnReading c = hydrostatic_column(dx, false, 1.0, 1.5);
  EXPECT_NEAR(c.mean_rel, 0, 0.02);
  EXPECT_LT(c.worst_rel, 0.04);
  EXPECT_LT(c.volume_drift, 1e-4);
  EXPECT_LT(c.surface_drift, 0.05 * dx);
  EXPECT_LE(c.on_side_walls, c.particles / 200);
  EXPECT_LT(c.kinetic_rel, 1e-4);
  EXPECT_LT(c.rise_rel, 1e-3);
}

using test::read_dataset;

// The CLI with OMP_NUM_THREADS=1 and =2 on the dam break (a/8, 0.1 s, ~630 substeps): the
// fluid's positions and velocities agree to 1e-12 m and 1e-10 m/s (P2G sums the per-thread grid
// copies in a different order, so only round-off differs; measured 2.5e-16 m, 3.7e-15 m/s).
TEST(MpmFluid, TwoThreadsMatchOneThread) {
  const fs::path dir = fs::temp_directory_path() / ("splatsim_fluid_threads_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::string scene = dam_break(8, 0.1);
  scene.replace(scene.find("fps = 20"), 8, "fps = 10");
  {
    std::ofstream(dir / "dam.toml") << scene;
  }
  std::vector<double> x[2], v[2];
  for (int threads = 1; threads <= 2; ++threads) {
    const fs::path out = dir / ("out" + std::to_string(threads));
    const std::string cmd = "OMP_NUM_THREADS=" + std::to_string(threads) + " OMP_PROC_BIND=false \"" + SPLATSIM_EXE +
                            "\" run \"" + (dir / "dam.toml").string() + "\" --out \"" + out.string() + "\" > \"" +
                            (dir / "log.txt").string() + "\" 2>&1";
    ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
    x[threads - 1] = read_dataset(out / "state/frame_00001.h5", "/objects/water/x");
    v[threads - 1] = read_dataset(out / "state/frame_00001.h5", "/objects/water/v");
  }
  ASSERT_GT(x[0].size(), 3000u);
  ASSERT_EQ(x[0].size(), x[1].size());
  double dx = 0, dv = 0, moved = 0;
  const std::vector<double> x0 = read_dataset(dir / "out1/state/frame_00000.h5", "/objects/water/x");
  for (size_t i = 0; i < x[0].size(); ++i) {
    dx = std::max(dx, std::abs(x[0][i] - x[1][i]));
    dv = std::max(dv, std::abs(v[0][i] - v[1][i]));
    moved = std::max(moved, std::abs(x[0][i] - x0[i]));
  }
  std::printf("1 vs 2 threads: max |dx| %.2e m, max |dv| %.2e m/s (largest displacement %.3f m)\n", dx, dv, moved);
  EXPECT_GT(moved, 0.02);  // the front did move
  EXPECT_LT(dx, 1e-12);
  EXPECT_LT(dv, 1e-10);
  fs::remove_all(dir);
}
