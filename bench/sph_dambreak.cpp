// 3-D dam break with the SPH solver (src/solvers/sph): time per substep and particle-steps/s for
// DFSPH and WCSPH. Setup: a water column 0.4 x 0.4 x 0.8 m (rho0 = 1000 kg/m^3, viscosity 1e-3
// Pa s) in the corner x, y, z >= 0 of a 1.6 x 0.4 x 1.0 m tank with slip walls, g = 9.81 m/s^2,
// particle radius r (default 0.0064 m: lattice spacing 0.0128 m, 31 x 31 x 62 = 59,582
// particles), h = 4 r, cubic spline; max_dt 1e-3, cfl 0.4; DFSPH tolerances 0.01 % (density)
// and 0.1 % (divergence); WCSPH stiffness 1e4 m^2/s^2. The clock runs over `steps` substeps after
// `warmup` substeps from the start of the release. Besides the wall time it prints the process's
// CPU time per substep (all threads together): on a machine shared with other jobs, the 1-thread
// CPU time is the steadier figure for comparing two versions.
// Usage: bench_sph_dambreak [r] [steps] [warmup] [CSV_FILE (append one row per method)]
#include <chrono>
#include <ctime>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "bench_csv.hpp"
#include "plan/plan.hpp"
#include "scene/scene.hpp"
#include "solvers/sph/sph_solver.hpp"
#include "world/world.hpp"

using namespace splatsim;

namespace {
std::string scene_text(double r, const std::string& method) {
  char buf[2048];
  std::snprintf(buf, sizeof buf,
                "[simulation]\nduration = 10\nmax_dt = 1e-3\ncfl = 0.4\ngravity = [0, 0, -9.81]\n"
                "[domain]\nmin = [0, 0, 0]\nmax = [1.6, 0.4, 1.0]\nboundary = \"slip\"\n"
                "[sph]\nparticle_radius = %.17g\nmethod = \"%s\"\n[output]\nply = false\nhdf5 = false\n"
                "[[object]]\nname = \"water\"\nsolver = \"sph\"\nshape = \"box\"\ncenter = [0.2, 0.2, 0.4]\n"
                "size = [0.4, 0.4, 0.8]\n[object.material]\ndensity = 1000\nviscosity = 1e-3\nstiffness = 1e4\n",
                r, method.c_str());
  return buf;
}
}  // namespace

int main(int argc, char** argv) {
  Kokkos::ScopeGuard kokkos(argc, argv);
  const double r = argc > 1 ? std::atof(argv[1]) : 0.0064;
  const int steps = argc > 2 ? std::atoi(argv[2]) : 50;
  const int warmup = argc > 3 ? std::atoi(argv[3]) : 10;
  bench::CsvRows csv(argc > 4 ? argv[4] : "", "method,threads,particles,substeps,ms_per_substep,cpu_ms_per_substep,"
                                             "particle_steps_per_s,mean_dt_s,divergence_iterations,density_iterations");
  std::printf("bench_sph_dambreak: r = %.4g m, %d threads (%s), %d substeps after %d\n", r, ExecSpace().concurrency(),
              exec_space_name(), steps, warmup);
  for (const std::string method : {"dfsph", "wcsph"}) {
    const Scene scene = parse_scene(scene_text(r, method), "sph_dambreak.toml");
    const Plan plan = make_plan(scene, SolverRegistry::builtin());
    const Assets assets = load_assets(scene);
    World world(scene, assets, plan);
    const SphSolver& s = *dynamic_cast<SphSolver*>(world.find("sph"));
    for (int k = 0; k < warmup; ++k) world.substep(1e30);
    const auto c0 = s.solve_counters();
    const double t0 = world.time();
    Kokkos::fence();
    const auto start = std::chrono::steady_clock::now();
    const std::clock_t cpu0 = std::clock();
    for (int k = 0; k < steps; ++k) world.substep(1e30);
    Kokkos::fence();
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    const double cpu = double(std::clock() - cpu0) / CLOCKS_PER_SEC;
    const auto& c = s.solve_counters();
    const double n = double(s.particle_count());
    std::printf("%s: %zu particles, %.2f ms per substep (CPU %.2f ms), %.3g particle-steps/s, mean dt %.3g s, simulated "
                "%.4f s",
                method.c_str(), s.particle_count(), 1e3 * wall / steps, 1e3 * cpu / steps, n * steps / wall,
                (world.time() - t0) / steps, world.time());
    if (method == "dfsph")
      std::printf(", iterations per substep: divergence %.2f, density %.2f",
                  double(c.divergence_iterations - c0.divergence_iterations) / steps,
                  double(c.density_iterations - c0.density_iterations) / steps);
    std::printf("\n");
    const bool df = method == "dfsph";
    csv.row(method, bench::threads(), s.particle_count(), steps, 1e3 * wall / steps, 1e3 * cpu / steps, n * steps / wall,
            (world.time() - t0) / steps, df ? double(c.divergence_iterations - c0.divergence_iterations) / steps : 0.0,
            df ? double(c.density_iterations - c0.density_iterations) / steps : 0.0);
  }
  return 0;
}
