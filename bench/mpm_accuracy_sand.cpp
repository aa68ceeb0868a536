// Accuracy versus run time for the sand material: granular column collapse, aspect ratio
// a = H0/L0 = 2, planar (a slab one column wide in y between slip walls, spreading along +x from
// a slip back wall onto a frictional floor). The published planar runout relation for a < a0
// (VALIDATION.md 3; Lube et al. 2005, PRE 72 041301) is (L_inf - L0)/L0 = 1.2 a = 2.4, and
// Lajeunesse et al. 2005 (Phys. Fluids 17 103302) give 1.8 a = 3.6: the band [2.4, 3.6] that
// tests/host/test_mpm_column_collapse.cpp asserts. Reported for a series of cell sizes and CFL
// numbers: the runout, its relative error against Lube's 1.2 a, how far it lies outside the band
// (0 inside), the final height, the kinetic energy left, and the wall time per simulated second.
// Usage: bench_mpm_accuracy_sand [--csv FILE] [--phi DEG] [--mu FLOOR] [--E PA] [--duration S]
//        [--cells N [--cfl C]]   (one run, printing the front and energies every 0.05 s)
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

#include "plan/plan.hpp"
#include "scene/scene.hpp"
#include "solvers/mpm/mpm_solver.hpp"
#include "world/world.hpp"

using namespace splatsim;

namespace {
constexpr double kL0 = 0.1, kAspect = 2, kFloor = 0.02;  // m; the floor plane sits at z = kFloor

struct Setup {
  int cells = 16;        // cells across the column's length L0
  double cfl = 0.4;
  double phi = 25;       // friction angle, degrees: a plane-strain Mohr-Coulomb angle of 34.6 (see the test)
  double floor_mu = 0.6; // Coulomb coefficient of the floor
  double duration = 0.8; // s: the pile is at rest from about 0.55 s
  double youngs = 3.537e5;
};

std::string scene_text(const Setup& s) {
  const double dx = kL0 / s.cells, width = 4 * dx, h0 = kAspect * kL0;
  char buf[2048];
  std::snprintf(buf, sizeof buf, R"(
[simulation]
duration = %.17g
fps = 100
max_dt = 1e-3
cfl = %.17g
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
normal = [0, 0, 1]
boundary = "friction"
friction = %.17g
[[object]]
name = "sand"
shape = "box"
center = [%.17g, %.17g, %.17g]
size = [%.17g, %.17g, %.17g]
[object.material]
model = "sand"
density = 1600
youngs_modulus = %.17g
poisson_ratio = 0.3
friction_angle = %.17g
)",
                s.duration, s.cfl, 6 * kL0, width, kFloor + h0 + 3 * dx, dx, kFloor, s.floor_mu, 0.5 * kL0,
                0.5 * width, kFloor + 0.5 * h0, kL0, width, h0, s.youngs, s.phi);
  return buf;
}

struct Result {
  Setup setup;
  long particles = 0;
  long long substeps = 0;
  double seconds = 0, runout = 0, height = 0, ke_ratio = 0;
};

// Front of the deposit and its height at the back wall: extreme particle coordinates plus half
// the particle spacing. The front is the farthest particle with at least 3 others within 1.5
// cells, so the odd grain thrown ahead of the deposit does not count (as in the experiments).
void measure(const MpmSolver& mpm, double dx, double spacing, double& front, double& height) {
  auto x = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), mpm.particles().x);
  const size_t n = x.extent(0);
  std::vector<size_t> order(n);
  for (size_t p = 0; p < n; ++p) order[p] = p;
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return x(a, 0) > x(b, 0); });
  front = 0, height = 0;
  const double r2 = (1.5 * dx) * (1.5 * dx);
  for (size_t k = 0; k < n && front == 0; ++k) {
    const size_t p = order[k];
    int near = 0;
    for (size_t j = 0; j < n && near < 3; ++j) {
      if (x(order[j], 0) < x(p, 0) - 1.5 * dx) break;  // sorted: the rest are farther away in x
      const double d0 = x(order[j], 0) - x(p, 0), d1 = x(order[j], 1) - x(p, 1), d2 = x(order[j], 2) - x(p, 2);
      near += order[j] != p && d0 * d0 + d1 * d1 + d2 * d2 < r2;
    }
    if (near >= 3) front = x(p, 0) + 0.5 * spacing;
  }
  for (size_t p = 0; p < n; ++p)
    if (x(p, 0) < kL0 / 8) height = std::max(height, x(p, 2) + 0.5 * spacing - kFloor);
}

Result run(const Setup& s, bool verbose) {
  const Scene scene = parse_scene(scene_text(s), "sand_column.toml");
  const Assets assets = load_assets(scene);
  const Plan plan = make_plan(scene, SolverRegistry::builtin());
  World world(scene, assets, plan);
  auto& mpm = *dynamic_cast<MpmSolver*>(world.find("mpm"));
  Result r;
  r.setup = s;
  r.particles = static_cast<long>(world.particle_count());
  const double dx = kL0 / s.cells;
  const double spacing = std::cbrt(kL0 * 4 * dx * kAspect * kL0 / r.particles);
  double front0, height0;
  measure(mpm, dx, spacing, front0, height0);
  const EnergyBudget e0 = world.energy();
  const auto t0 = std::chrono::steady_clock::now();
  for (int k = 1; k <= int(std::lround(s.duration / 0.05)); ++k) {
    world.advance_to(0.05 * k);
    if (verbose) {
      double f, h;
      measure(mpm, dx, spacing, f, h);
      const EnergyBudget e = world.energy();
      std::printf("  t %.2f front %.4f height %.4f ke %.3e pe %.4e el %.3e\n", world.time(), f, h, e.kinetic,
                  e.potential, e.elastic);
    }
  }
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  r.substeps = world.steps();
  double front, height;
  measure(mpm, dx, spacing, front, height);
  const EnergyBudget e = world.energy();
  if (const char* dump = std::getenv("SAND_DUMP")) {  // final particle positions, for a look
    auto x = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), mpm.particles().x);
    std::ofstream f(dump);
    for (size_t p = 0; p < x.extent(0); ++p) f << x(p, 0) << " " << x(p, 1) << " " << x(p, 2) << "\n";
  }
  r.runout = (front - front0) / kL0;
  r.height = height / kL0;
  r.ke_ratio = e.kinetic / (e0.potential - e.potential);
  (void)height0;
  return r;
}
}  // namespace

int main(int argc, char** argv) {
  Kokkos::ScopeGuard guard(argc, argv);
  std::string csv = "bench_mpm_accuracy_sand.csv";
  Setup one;
  bool single = false;
  for (int i = 1; i + 1 < argc; ++i) {
    if (!std::strcmp(argv[i], "--csv")) csv = argv[++i];
    else if (!std::strcmp(argv[i], "--cells")) one.cells = std::atoi(argv[++i]), single = true;
    else if (!std::strcmp(argv[i], "--cfl")) one.cfl = std::atof(argv[++i]);
    else if (!std::strcmp(argv[i], "--phi")) one.phi = std::atof(argv[++i]);
    else if (!std::strcmp(argv[i], "--mu")) one.floor_mu = std::atof(argv[++i]);
    else if (!std::strcmp(argv[i], "--E")) one.youngs = std::atof(argv[++i]);
    else if (!std::strcmp(argv[i], "--duration")) one.duration = std::atof(argv[++i]);
  }
  if (single) {
    const Result r = run(one, true);
    std::printf("cells %d cfl %.2f particles %ld substeps %lld seconds %.2f runout %.3f height %.3f ke/dPE %.2e\n",
                one.cells, one.cfl, r.particles, r.substeps, r.seconds, r.runout, r.height, r.ke_ratio);
    return 0;
  }
  // The series: cell sizes L0/8 .. L0/24 at CFL 0.4, and the coarser ones again at CFL 0.2.
  std::vector<Setup> series;
  for (double cfl : {0.4, 0.2})
    for (int cells : {8, 12, 16, 24}) {
      if (cfl < 0.4 && cells > 16) continue;
      Setup s = one;
      s.cells = cells;
      s.cfl = cfl;
      series.push_back(s);
    }
  std::printf("sand column collapse a = 2, phi = %.1f deg, floor mu = %.2f, E = %.3g Pa, %.2f s simulated, %d threads\n",
              one.phi, one.floor_mu, one.youngs, one.duration, ExecSpace().concurrency());
  std::printf("runout (L_inf - L0)/L0 against Lube et al. 2005, 1.2 a = 2.4 (band to Lajeunesse 2005, 1.8 a = 3.6)\n");
  std::printf("%6s %9s %5s %9s %9s %9s %10s %8s %8s %9s %9s\n", "cells", "dx", "cfl", "particles", "substeps", "wall s",
              "s per sim s", "runout", "H/L0", "err Lube", "KE/drop");
  std::vector<Result> results;
  for (const Setup& s : series) {
    const Result r = run(s, false);
    std::printf("%6d %9.5f %5.2f %9ld %9lld %9.2f %10.2f %8.3f %8.3f %+9.3f %9.2e\n", s.cells, kL0 / s.cells, s.cfl,
                r.particles, r.substeps, r.seconds, r.seconds / s.duration, r.runout, r.height, (r.runout - 2.4) / 2.4,
                r.ke_ratio);
    std::fflush(stdout);
    results.push_back(r);
  }
  // runout_error_rel: |runout - 1.2 a| / (1.2 a), against Lube et al. 2005 (sands); signed errors
  // against Lube and against Lajeunesse et al. 2005 (1.8 a); how far outside [2.4, 3.6] (0 inside);
  // change_vs_finest: |runout - runout of the finest grid at cfl 0.4| / that (the discretisation's part).
  double finest = 0;
  int finest_cells = 0;
  for (const Result& r : results)
    if (r.setup.cfl == 0.4 && r.setup.cells > finest_cells) finest_cells = r.setup.cells, finest = r.runout;
  std::ofstream out(csv);
  out << "cells_per_L0,dx,cfl,particles,substeps,simulated_s,wall_s,seconds_per_sim_s,runout_rel,height_rel,"
         "runout_error_rel,err_vs_lube_signed,err_vs_lajeunesse_signed,outside_band,ke_over_drop,change_vs_finest\n";
  for (const Result& r : results) {
    const Setup& s = r.setup;
    const double err = (r.runout - 2.4) / 2.4;
    const double outside = r.runout < 2.4 ? 2.4 - r.runout : (r.runout > 3.6 ? r.runout - 3.6 : 0.0);
    out << s.cells << "," << kL0 / s.cells << "," << s.cfl << "," << r.particles << "," << r.substeps << "," << s.duration
        << "," << r.seconds << "," << r.seconds / s.duration << "," << r.runout << "," << r.height << ","
        << std::abs(err) << "," << err << "," << (r.runout - 3.6) / 3.6 << "," << outside << "," << r.ke_ratio << ","
        << std::abs(r.runout - finest) / finest << "\n";
  }
  std::printf("wrote %s\n", csv.c_str());
  return 0;
}
