// MPM substep throughput: particle-steps per second at ~10k, 100k and 1M particles,
// fixed-corotated jelly resting on a slip floor, ~8 particles per cell. Median of runs.
// Usage: bench_mpm_throughput [--sizes 10000,100000,1000000] [--runs 5] [--csv FILE (append)]
//        [--sort-every N] (re-sort period, default the solver's; 0 never)
//        [--shuffle] (particles start in random order, as after long mixing)
//        [--material NAME] (default fixed_corotated; others with their default keys)
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <numeric>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "bench_csv.hpp"
#include "plan/plan.hpp"
#include "solvers/mpm/mpm_keys.hpp"
#include "solvers/mpm/mpm_solver.hpp"
#include "world/world.hpp"

using namespace splatsim;

namespace {
Scene block_scene(long target_particles, double dx, double spacing, const std::string& material) {
  // Poisson-disk at 0.43 dx gives ~8 particles per cell; size the cube for the target count.
  const double ppc_estimate = 8.0;
  const double cells_side = std::cbrt(static_cast<double>(target_particles) / ppc_estimate);
  const double side = cells_side * dx;
  Scene s;
  s.path = "bench";
  s.sim.duration = 1;
  s.sim.max_dt = 1e-4;
  set_mpm_settings(s, MpmSettings{dx});
  s.domain.min = {0, 0, 0};
  s.domain.max = {side + 8 * dx, side + 8 * dx, side + 8 * dx};
  s.domain.boundary = WallKind::Slip;
  ObjectSpec o;
  o.name = "block";
  o.shape.kind = ShapeKind::Box;
  o.shape.center = {0.5 * s.domain.max[0], 0.5 * s.domain.max[1], 0.5 * side + dx};
  o.shape.size = {side, side, side};
  if (material == "fixed_corotated")
    set_mpm_spec(o, {make_mpm_material(material, 1000, {{"youngs_modulus", 1e5}, {"poisson_ratio", 0.3}})});
  else if (material == "von_mises")  // the jelly's moduli; yield 1e4 Pa: the resting block stays elastic
    set_mpm_spec(o, {make_mpm_material(material, 1000, {{"youngs_modulus", 1e5}, {"poisson_ratio", 0.3}, {"yield_stress", 1e4}})});
  else  // another material with its default keys (sand: E = 3.537e5 Pa, its own wave speed)
    set_mpm_spec(o, {make_mpm_material(material, 1000, {})});
  o.sample_spacing = spacing;
  s.objects.push_back(o);
  return s;
}
}  // namespace

int main(int argc, char** argv) {
  Kokkos::ScopeGuard guard(argc, argv);
  std::vector<long> sizes = {10000, 100000, 1000000};
  int runs = 5;
  std::string csv;  // --csv FILE: append one row per size (bench_csv.hpp)
  double spacing = 0.43;
  int sort_every = -1;
  bool shuffle = false;
  std::string material = "fixed_corotated";
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--sizes") && i + 1 < argc) {
      sizes.clear();
      std::stringstream ss(argv[++i]);
      std::string tok;
      while (std::getline(ss, tok, ',')) sizes.push_back(std::stol(tok));
    } else if (!std::strcmp(argv[i], "--runs") && i + 1 < argc) {
      runs = std::stoi(argv[++i]);
    } else if (!std::strcmp(argv[i], "--csv") && i + 1 < argc) {
      csv = argv[++i];
    } else if (!std::strcmp(argv[i], "--sort-every") && i + 1 < argc) {
      sort_every = std::stoi(argv[++i]);
    } else if (!std::strcmp(argv[i], "--shuffle")) {
      shuffle = true;
    } else if (!std::strcmp(argv[i], "--material") && i + 1 < argc) {
      material = argv[++i];
    } else if (!std::strcmp(argv[i], "--spacing") && i + 1 < argc) {
      spacing = std::stod(argv[++i]);
    }
  }
  bench::CsvRows out(csv, "material,start_order,sort_every,backend,precision,threads,particles,particles_per_cell,"
                         "grid_nodes,substeps_per_run,runs,median_particle_steps_per_s,min_particle_steps_per_s,"
                         "max_particle_steps_per_s,p2g_ns,g2p_ns");
  std::printf("material %s, backend %s, %s, concurrency %d, sort_every %s%s\n", material.c_str(), exec_space_name(), sizeof(Real) == 8 ? "double" : "float",
              ExecSpace().concurrency(), sort_every < 0 ? "default" : std::to_string(sort_every).c_str(),
              shuffle ? ", shuffled start" : "");
  std::printf("%10s %6s %10s %8s %16s %16s\n", "particles", "ppc", "grid", "steps", "median p-steps/s", "range");
  const double dx = 0.01;
  for (long target : sizes) {
    const Scene scene = block_scene(target, dx, spacing, material);
    const Plan plan = make_plan(scene, SolverRegistry::builtin());
    const Assets assets = load_assets(scene);
    World world(scene, assets, plan);
    auto* mpm = dynamic_cast<MpmSolver*>(world.find("mpm"));
    if (sort_every >= 0) mpm->set_sort_every(sort_every);
    if (shuffle) {  // a random order within the object, through the solver's own permutation
      std::vector<int> order(static_cast<size_t>(mpm->particles().size()));
      std::iota(order.begin(), order.end(), 0);
      std::shuffle(order.begin(), order.end(), std::mt19937(1));
      Kokkos::View<int*, Device> d("order", order.size());
      Kokkos::deep_copy(d, Kokkos::View<int*, Kokkos::HostSpace>(order.data(), order.size()));
      mpm->permute_particles(ExecSpace(), d);
    }
    const long n = static_cast<long>(world.particle_count());
    const double cells = scene.objects[0].shape.volume() / (dx * dx * dx);
    const int steps = static_cast<int>(std::max(10L, 4000000L / n));
    for (int w = 0; w < 3; ++w) world.substep(1e-4);
    std::vector<double> rates;
    for (int r = 0; r < runs; ++r) {
      Kokkos::fence();
      const auto t0 = std::chrono::steady_clock::now();
      for (int k = 0; k < steps; ++k) world.substep(1e-4);
      Kokkos::fence();
      const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      rates.push_back(static_cast<double>(n) * steps / s);
    }
    // One more fenced run for the split between stages.
    mpm->enable_stage_timing(true);
    for (int k = 0; k < steps; ++k) world.substep(1e-4);
    mpm->enable_stage_timing(false);
    const auto& st = mpm->stage_times();
    const double per = 1e9 / (static_cast<double>(n) * steps);
    std::printf("   stage ns/particle-step: clear %.1f  p2g %.1f  grid %.1f  g2p %.1f\n", st.clear * per, st.p2g * per,
                st.grid * per, st.g2p * per);
    std::sort(rates.begin(), rates.end());
    const double median = rates[rates.size() / 2];
    std::printf("%10ld %6.2f %10d %8d %16.3e %8.2e..%8.2e\n", n, n / cells, mpm->geometry().nodes(), steps, median,
                rates.front(), rates.back());
    out.row(material, shuffle ? "shuffled" : "cell", sort_every, exec_space_name(), sizeof(Real) == 8 ? "double" : "float",
            bench::threads(), n, n / cells, mpm->geometry().nodes(), steps, runs, median, rates.front(), rates.back(),
            st.p2g * per, st.g2p * per);
  }
  if (!csv.empty()) std::printf("appended to %s\n", csv.c_str());
  return 0;
}
