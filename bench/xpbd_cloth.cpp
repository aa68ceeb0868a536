// XPBD cloth throughput (issue 12): a 1 m x 1 m cloth of 200 x 200 particles (distance
// constraints on the triangle edges + dihedral (or, --bending-model isometric, Bergou et al.'s
// isometric) bending across every interior edge) dropped onto a
// sphere collider (r = 0.25 m) and draping over it, 5 XPBD substeps of 1 iteration per step
// (step dt = 1/600 s by default: h = 1/3000 s; with dt = 1/120 s the hanging parts stretch by tens
// of percent and Jacobi diverges). Time per step (predict, constraints, walls, collider, velocity,
// the guards) for graph colouring (Gauss-Seidel per colour) and for Jacobi (atomics + averaging),
// with the constraint error reached (mean and max |C| / l0 of the distance constraints after the
// run), so the faster one can be checked to converge too. Run with OMP_NUM_THREADS=2.
// (Pinned at two corners with dt = 1/60 s, 5 x 1 sweeps cannot carry the corner loads of 40k
// particles: the corner links stretch without bound and the strain guard stops the run.)
// Usage: bench_xpbd_cloth [--n 200] [--steps 100] [--substeps 5] [--dt 0.0016667] [--bending 1e-2 (compliance, 1/(N m))]
//        [--bending-model dihedral|isometric] [--colouring-only] [--csv FILE (append one row per method)]
// (--bending isometric / dihedral is taken as --bending-model.)
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "bench_csv.hpp"
#include "geometry/sdf_factory.hpp"
#include "solvers/xpbd/xpbd_solver.hpp"

using namespace splatsim;

namespace {

struct Result {
  double mean_ms = 0, median_ms = 0, min_ms = 0, strain = 0, max_strain = 0;
  std::string failure;  // the guard's message, if the run diverged
  int constraints = 0, distance_colours = 0, bending_colours = 0;
};

Result run(int n, int steps, int substeps, double dt, bool jacobi, double bending, bool isometric) {
  XpbdModel m;
  const int res[3] = {n, n, 1};
  ClothParams p;
  p.density = 0.2;
  p.stretch_compliance = 0;
  p.bending_compliance = bending;
  p.isometric_bending = isometric;
  p.thickness = 0.005;
  add_cloth(m, "cloth", make_grid_mesh({0, 0, 0.3}, {1, 1, 0}, res, {0, 0, 0}), p, {1, 1, 1}, 0.9);
  Result r;
  for (const XpbdHostConstraints& s : m.constraints) r.constraints += s.size();
  XpbdSettings st;
  st.substeps = substeps;
  st.iterations = 1;
  st.jacobi = jacobi;
  Domain d;
  d.min = {-3, -3, -3};
  d.max = {3, 3, 3};
  MpmCollider ball;
  ball.name = "ball";
  ball.sdf = geometry::make_sdf_sampler<Real, Device>(geometry::sdf_translate(geometry::sdf_sphere<Real>(0.25), 0.0, 0.0, 0.0));
  ball.wall = 2;  // friction
  ball.friction = 0.3;
  XpbdSolver solver(st, {0, 0, -9.81}, d, std::move(m), {ball});
  r.distance_colours = solver.colours("distance");
  r.bending_colours = solver.colours(isometric ? "isometric_bending" : "bending");
  StepContext ctx;
  ctx.dt = dt;
  std::vector<double> t;
  for (int k = 0; k < steps + 10; ++k) {
    ctx.t = k * ctx.dt;
    ctx.step = k;
    Kokkos::fence();
    const auto t0 = std::chrono::steady_clock::now();
    solver.project(ctx);
    try {
      solver.check(ctx);
    } catch (const NumericalError& e) {
      r.failure = e.what();
      return r;
    }
    Kokkos::fence();
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    if (k >= 10) t.push_back(ms);  // the first 10 steps warm up
  }
  for (double v : t) r.mean_ms += v / t.size();
  std::sort(t.begin(), t.end());
  r.median_ms = t[t.size() / 2];
  r.min_ms = t.front();
  // Mean strain of the distance constraints at the end.
  const std::vector<Vec3d> x = solver.positions();
  const XpbdHostConstraints& s = solver.model().set("distance");
  double sum = 0;
  for (int c = 0; c < s.size(); ++c) {
    const Vec3d& a = x[size_t(s.idx[size_t(2 * c)])];
    const Vec3d& b = x[size_t(s.idx[size_t(2 * c + 1)])];
    const double len = std::sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2]));
    const double e = std::fabs(len - s.params[size_t(c)]) / s.params[size_t(c)];
    sum += e;
    r.max_strain = std::max(r.max_strain, e);
  }
  r.strain = sum / s.size();
  return r;
}

}  // namespace

int main(int argc, char** argv) {
  Kokkos::ScopeGuard guard(argc, argv);
  int n = 200, steps = 100, substeps = 5;
  double bending = 1e-2;  // 1/(N m)
  double dt = 1.0 / 600;  // s
  std::string csv_path;
  bool isometric = false, colouring_only = false;
  for (int i = 1; i + 1 < argc; ++i) {
    if (!std::strcmp(argv[i], "--n")) n = std::atoi(argv[i + 1]);
    if (!std::strcmp(argv[i], "--steps")) steps = std::atoi(argv[i + 1]);
    if (!std::strcmp(argv[i], "--substeps")) substeps = std::atoi(argv[i + 1]);
    if (!std::strcmp(argv[i], "--bending") || !std::strcmp(argv[i], "--bending-model")) {
      if (!std::strcmp(argv[i + 1], "isometric") || !std::strcmp(argv[i + 1], "dihedral"))
        isometric = !std::strcmp(argv[i + 1], "isometric");
      else
        bending = std::atof(argv[i + 1]);
    }
    if (!std::strcmp(argv[i], "--dt")) dt = std::atof(argv[i + 1]);
    if (!std::strcmp(argv[i], "--csv")) csv_path = argv[i + 1];
  }
  for (int i = 1; i < argc; ++i)
    if (!std::strcmp(argv[i], "--colouring-only")) colouring_only = true;
  std::printf("# XPBD cloth %d x %d particles onto a sphere, %s bending (compliance %g 1/(N m)), %d substeps x 1 iteration per step of %.5f s, %d steps, %s with %d threads\n",
              n, n, isometric ? "isometric" : "dihedral", bending, substeps, dt, steps, exec_space_name(), ExecSpace().concurrency());
  std::printf("parallel,constraints,distance_colours,bending_colours,mean_ms_per_step,median_ms_per_step,min_ms_per_step,mean_strain,max_strain\n");
  bench::CsvRows csv(csv_path, "parallel,threads,particles,constraints,distance_colours,bending_colours,mean_ms_per_step,"
                               "median_ms_per_step,min_ms_per_step,mean_strain,max_strain,target_ms");
  for (bool jacobi : {false, true}) {
    if (jacobi && colouring_only) break;
    const Result r = run(n, steps, substeps, dt, jacobi, bending, isometric);
    if (!r.failure.empty()) {
      std::printf("%s,%d,%d,%d,diverged: %s\n", jacobi ? "jacobi" : "colouring", r.constraints, r.distance_colours,
                  r.bending_colours, r.failure.c_str());
      continue;
    }
    std::printf("%s,%d,%d,%d,%.2f,%.2f,%.2f,%.2e,%.2e\n", jacobi ? "jacobi" : "colouring", r.constraints, r.distance_colours,
                r.bending_colours, r.mean_ms, r.median_ms, r.min_ms, r.strain, r.max_strain);
    csv.row(jacobi ? "jacobi" : "colouring", bench::threads(), n * n, r.constraints, r.distance_colours, r.bending_colours,
            r.mean_ms, r.median_ms, r.min_ms, r.strain, r.max_strain, n == 200 ? 28.0 : 0.0);
    std::fflush(stdout);
  }
  return 0;
}
