// XPBD throughput on volumetric objects (issue 12), Gauss-Seidel by colour, steps of dt = 1/200 s:
//   pbf   a dam break: a 40 x 50 x 50 lattice (100,000 particles, 2 cm apart, kernel radius 4 cm)
//         of water (add_fluid_block, 1000 kg/m^3, XSPH 0.01) in the corner of a 2.4 x 1.0 x 1.5 m
//         tank (slip walls), 5 substeps x 4 iterations (the fluid test's split, kept for the rows'
//         history; --substeps 20 --iterations 1 runs the solver's default, stable since the density
//         solve is relaxed: before, it blew up within 3 steps, 160 m/s). Error: the density
//         constraint's compression C = max(rho / rho0 - 1, 0) at the last projection (mean, max),
//         and |rho / rho0 - 1| (dominated by the free surface's under-density, which PBF leaves);
//   tets  a 0.4 x 0.4 x 0.42 m lattice box of 20 x 20 x 21 cells (add_soft_body, Kuhn: 50,400
//         tets, 9,702 particles) of incompressible stable Neo-Hookean jelly (E = 1e5 Pa, nu = 0.5:
//         hydrostatic rows with alpha = 0, det F = 1 per tet) thrown down at 2 m/s from 9 cm onto
//         a friction floor (mu = 0.5), the solver's default 20 substeps x 1 iteration. Error:
//         |V / V0 - 1| of the total tet volume at the end (and the worst over the run, sampled
//         after every step, untimed).
// Each step is timed around project + check (fenced), after 3 warm-up steps. One row per case is
// appended to --csv FILE (bench_csv.hpp: header written when the file is new, checked otherwise). Run with OMP_NUM_THREADS=2 or 1.
// Usage: bench_xpbd_bodies [--case pbf|tets|all] [--steps N (default pbf 20, tets 100)] [--csv FILE]
//          [--substeps S] [--iterations I] [--dt 0.005] [--poisson 0.5 (tets)]
//          [--fluid-res 40x50x50] [--verbose 1 (pbf: max speed and bounding box after each step)]
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "bench_csv.hpp"
#include "solvers/xpbd/xpbd_solver.hpp"

using namespace splatsim;

namespace {

struct Options {
  std::string which = "all", csv;
  int steps = 0;  // 0: the case's default
  int substeps = 0, iterations = 0;  // 0: the case's default (pbf 5 x 4, tets the solver's 20 x 1)
  double dt = 1.0 / 200, poisson = 0.5;
  int fluid_res[3] = {40, 50, 50};  // pbf lattice
  bool verbose = false;  // pbf: max speed and bounding box after every step
};

struct Row {
  std::string name, kind, error_name;
  long elements = 0, particles = 0;
  int colours = 0, steps = 0, substeps = 0, iterations = 0;
  double ms = 0, median_ms = 0, min_ms = 0, error = 0;
};

// Runs `steps` timed steps after 3 warm-up ones; after_step (untimed) sees every step's index.
template <class After>
void timed_steps(XpbdSolver& solver, double dt, int steps, Row& row, After&& after_step) {
  StepContext ctx;
  ctx.dt = dt;
  std::vector<double> t;
  const int warm = 3;
  for (int k = 0; k < steps + warm; ++k) {
    ctx.t = k * dt;
    ctx.step = k;
    Kokkos::fence();
    const auto t0 = std::chrono::steady_clock::now();
    solver.project(ctx);
    solver.check(ctx);
    Kokkos::fence();
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    if (k >= warm) t.push_back(ms);
    after_step(k, ms);
  }
  for (double v : t) row.ms += v / double(t.size());
  std::sort(t.begin(), t.end());
  row.median_ms = t[t.size() / 2];
  row.min_ms = t.front();
  row.steps = steps;
  row.substeps = solver.settings().substeps;
  row.iterations = solver.settings().iterations;
}

// The case's settings: the solver's defaults except where o or the case says otherwise.
XpbdSettings settings_of(const Options& o, int substeps, int iterations) {
  XpbdSettings s;
  if (substeps > 0) s.substeps = substeps;
  if (iterations > 0) s.iterations = iterations;
  if (o.substeps > 0) s.substeps = o.substeps;
  if (o.iterations > 0) s.iterations = o.iterations;
  return s;
}

Row run_pbf(const Options& o) {
  XpbdModel m;
  const double s = 0.02;  // m
  const int* res = o.fluid_res;
  FluidParams p;  // 1000 kg/m^3, XSPH 0.01
  // Particles s / 2 from the tank's walls at x = 0, y = 0 and y = 1, z = 0.
  const Vec3d size{s * (res[0] - 1), s * (res[1] - 1), s * (res[2] - 1)};
  add_fluid_block(m, "water", {s / 2 + size[0] / 2, s / 2 + size[1] / 2, s / 2 + size[2] / 2}, size, res, p, {0.2, 0.4, 0.9},
                  0.9);
  Domain d;
  d.min = {0, 0, 0};
  d.max = {2.4, 1.0, 1.5};
  XpbdSolver solver(settings_of(o, 5, 4), {0, 0, -9.81}, d, std::move(m));
  Row row;
  row.name = "pbf";
  row.kind = "particles";
  row.particles = row.elements = long(solver.particle_count());
  timed_steps(solver, o.dt, o.steps > 0 ? o.steps : 20, row, [&](int k, double ms) {
    if (!o.verbose) return;
    const std::vector<Vec3d> x = solver.positions(), v = solver.velocities();
    double vmax = 0, lo[3] = {1e30, 1e30, 1e30}, hi[3] = {-1e30, -1e30, -1e30};
    size_t fast = 0;
    for (size_t i = 0; i < x.size(); ++i) {
      const double sp = std::sqrt(v[i][0] * v[i][0] + v[i][1] * v[i][1] + v[i][2] * v[i][2]);
      if (sp > vmax) vmax = sp, fast = i;
      for (int a = 0; a < 3; ++a) lo[a] = std::min(lo[a], x[i][a]), hi[a] = std::max(hi[a], x[i][a]);
    }
    std::printf("  step %d (%.0f ms): max speed %.3f m/s (particle %zu at %.3f %.3f %.3f), box %.3f..%.3f %.3f..%.3f %.3f..%.3f\n", k, ms, vmax, fast,
                x[fast][0], x[fast][1], x[fast][2], lo[0], hi[0], lo[1], hi[1], lo[2], hi[2]);
  });
  const std::vector<double> rho = solver.fluid_density();
  double mean = 0, worst = 0, mean_abs = 0, max_abs = 0;
  for (double r : rho) {
    const double c = std::max(r / p.density - 1, 0.0);
    mean += c / double(rho.size());
    worst = std::max(worst, c);
    mean_abs += std::fabs(r / p.density - 1) / double(rho.size());
    max_abs = std::max(max_abs, std::fabs(r / p.density - 1));
  }
  double front = 0, vmax = 0;
  for (const Vec3d& x : solver.positions()) front = std::max(front, x[0]);
  for (const Vec3d& v : solver.velocities()) vmax = std::max(vmax, std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]));
  std::printf("pbf: %ld particles, %d steps of %.4f s (%.3f s simulated after the warm-up), front at x = %.3f m (%.2f m at the start), max speed %.2f m/s\n",
              row.particles, row.steps, o.dt, (row.steps + 3) * o.dt, front, s * res[0], vmax);
  std::printf("pbf: compression max(rho/rho0 - 1, 0): mean %.3e, max %.3e; |rho/rho0 - 1|: mean %.3e, max %.3e (surface under-density)\n",
              mean, worst, mean_abs, max_abs);
  row.error_name = "mean_compression";
  row.error = mean;
  return row;
}

double total_volume(const XpbdModel& m, const std::vector<Vec3d>& x) {
  double v = 0;
  for (const auto& t : m.tets) {
    const Vec3d &a = x[size_t(t[0])], &b = x[size_t(t[1])], &c = x[size_t(t[2])], &e = x[size_t(t[3])];
    const double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, w[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]},
                 z[3] = {e[0] - a[0], e[1] - a[1], e[2] - a[2]};
    v += (u[0] * (w[1] * z[2] - w[2] * z[1]) + u[1] * (w[2] * z[0] - w[0] * z[2]) + u[2] * (w[0] * z[1] - w[1] * z[0])) / 6;
  }
  return v;
}

Row run_tets(const Options& o) {
  XpbdModel m;
  const int res[3] = {21, 21, 22};  // 20 x 20 x 21 cells, 2 cm
  SoftBodyParams p;                 // 1000 kg/m^3, E = 1e5 Pa, thickness 5 mm
  p.poisson_ratio = o.poisson;
  p.velocity = {0, 0, -2};
  add_soft_body(m, "jelly", {0.5, 0.5, 0.3}, {0.4, 0.4, 0.42}, res, p, {1, 1, 1}, 0.9);
  const double v0 = total_volume(m, m.x);
  Domain d;
  d.min = {-0.5, -0.5, 0};
  d.max = {1.5, 1.5, 1.5};
  d.boundary = WallKind::Friction;
  d.friction = 0.5;
  XpbdSolver solver(settings_of(o, 0, 0), {0, 0, -9.81}, d, XpbdModel(m));
  Row row;
  row.name = "tets";
  row.kind = "tets";
  row.elements = long(m.tets.size());
  row.particles = long(solver.particle_count());
  row.colours = solver.colours("neo_hookean");
  double worst = 0, lowest = 1e30;
  timed_steps(solver, o.dt, o.steps > 0 ? o.steps : 100, row, [&](int, double) {
    const std::vector<Vec3d> x = solver.positions();
    worst = std::max(worst, std::fabs(total_volume(m, x) / v0 - 1));
    for (const Vec3d& q : x) lowest = std::min(lowest, q[2]);
  });
  const double err = std::fabs(total_volume(m, solver.positions()) / v0 - 1);
  std::printf("tets: %ld tets, %ld particles, %d colours, nu = %.3g, %d steps of %.4f s (%.3f s simulated after the warm-up), lowest z %.4f m\n",
              row.elements, row.particles, row.colours, o.poisson, row.steps, o.dt, (row.steps + 3) * o.dt, lowest);
  std::printf("tets: total volume error |V/V0 - 1|: %.3e at the end, worst %.3e over the run\n", err, worst);
  row.error_name = "total_volume_error";
  row.error = err;
  return row;
}

void report(bench::CsvRows& csv, const Row& r) {
  const int threads = bench::threads();
  const double per_s = 1000.0 / r.ms;
  const double elem_steps = double(r.elements) * per_s;
  const double particle_substeps = double(r.particles) * r.substeps * per_s;
  std::printf("%s: %.2f ms per step (median %.2f, min %.2f), %.3e %s-steps/s, %.3e particle-substeps/s (%d substeps x %d iterations, %d threads)\n",
              r.name.c_str(), r.ms, r.median_ms, r.min_ms, elem_steps, r.kind.c_str(), particle_substeps, r.substeps, r.iterations, threads);
  csv.row(r.name, r.elements, r.kind, r.particles, r.substeps, r.iterations, threads, r.ms, elem_steps, particle_substeps, r.error_name,
          r.error);
}

}  // namespace

int main(int argc, char** argv) {
  Kokkos::ScopeGuard guard(argc, argv);
  Options o;
  for (int i = 1; i + 1 < argc; ++i) {
    if (!std::strcmp(argv[i], "--case")) o.which = argv[i + 1];
    if (!std::strcmp(argv[i], "--steps")) o.steps = std::atoi(argv[i + 1]);
    if (!std::strcmp(argv[i], "--csv")) o.csv = argv[i + 1];
    if (!std::strcmp(argv[i], "--substeps")) o.substeps = std::atoi(argv[i + 1]);
    if (!std::strcmp(argv[i], "--iterations")) o.iterations = std::atoi(argv[i + 1]);
    if (!std::strcmp(argv[i], "--dt")) o.dt = std::atof(argv[i + 1]);
    if (!std::strcmp(argv[i], "--poisson")) o.poisson = std::atof(argv[i + 1]);
    if (!std::strcmp(argv[i], "--fluid-res")) std::sscanf(argv[i + 1], "%dx%dx%d", &o.fluid_res[0], &o.fluid_res[1], &o.fluid_res[2]);
    if (!std::strcmp(argv[i], "--verbose")) o.verbose = std::atoi(argv[i + 1]) != 0;
  }
  if (o.which != "pbf" && o.which != "tets" && o.which != "all") {
    std::fprintf(stderr, "bench_xpbd_bodies: --case is pbf, tets or all\n");
    return 2;
  }
  std::printf("# XPBD bodies: steps of %.4f s, %s with %d threads\n", o.dt, exec_space_name(), ExecSpace().concurrency());
  bench::CsvRows csv(o.csv, "case,elements,element_kind,particles,substeps,iterations,threads,ms_per_step,elements_steps_per_s,"
                            "particle_substeps_per_s,error_name,error");
  try {
    if (o.which != "tets") report(csv, run_pbf(o));
    std::fflush(stdout);
    if (o.which != "pbf") report(csv, run_tets(o));
  } catch (const NumericalError& e) {
    std::printf("diverged: %s\n", e.what());
    return 3;
  }
  return 0;
}
