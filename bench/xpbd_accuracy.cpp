// XPBD accuracy against run time at equal cost (issue 12): substeps x iterations held constant,
// split differently, on three problems with known answers:
//   chain     a 40-link chain pinned at both ends (alpha = 0) at rest after 6 s: worst |z - z_exact|
//             / span against the discrete catenary (40 sweeps per 10 ms step);
//   pendulum  a rigid pendulum of length 1 m released at 90 degrees: |T - T_exact| / T_exact with
//             T_exact = 2 K(sin 45 deg) / pi * 2 pi sqrt(L / g) (20 sweeps per 2 ms step);
//   tets      a stable Neo-Hookean cube (5^3 lattice, 384 tets) in confined compression by 10 %:
//             |F_top - 0.1 (mu + lambda) A0| / that after 0.3 s (10 sweeps per 1 ms step).
// Writes CSV to stdout: case, substeps, iterations, error, seconds (wall time of the run).
// Usage: bench_xpbd_accuracy > docs/bench_xpbd_accuracy.csv   (OMP_NUM_THREADS=2)
#include <chrono>
#include <cmath>
#include <cstdio>
#include <vector>

#include "solvers/xpbd/xpbd_solver.hpp"

using namespace splatsim;

namespace {
constexpr double kG = 9.81, kPi = 3.14159265358979323846;

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

double chain_error(int substeps, int iterations) {
  const int links = 40;
  const double D = 0.6, S = 0.8, z0 = 0.9, cx = 0.5, m = 0.01;
  XpbdModel model;
  model.objects.push_back(XpbdObject{"chain"});
  const double depth = std::sqrt(0.25 * S * S - 0.25 * D * D);
  for (int i = 0; i <= links; ++i) {
    const double s = double(i) / links;
    model.add_particle({cx - 0.5 * D + D * s, 0.5, z0 - depth * (1 - std::fabs(2 * s - 1))}, {0, 0, 0},
                       (i == 0 || i == links) ? 0 : m, 1e-3);
  }
  for (int i = 0; i < links; ++i) model.add_constraint("distance", {i, i + 1}, {S / links}, 0.0, 0);
  model.objects[0].end = links + 1;
  XpbdSettings st;
  st.substeps = substeps;
  st.iterations = iterations;
  st.damping = 3;
  XpbdSolver solver(st, {0, 0, -kG}, Domain{}, std::move(model));
  StepContext ctx;
  ctx.dt = 1.0 / 100;
  for (int k = 0; k < 600; ++k) solver.project(ctx);
  // Discrete catenary: link k carries V_k = m g (N/2 - k - 1/2) and H, with H such that the links span D.
  auto span_of = [&](double H, std::vector<double>* dz) {
    double sx = 0;
    for (int k = 0; k < links; ++k) {
      const double V = m * kG * (0.5 * links - k - 0.5), r = std::sqrt(H * H + V * V);
      sx += (S / links) * H / r;
      if (dz) dz->push_back(-(S / links) * V / r);
    }
    return sx;
  };
  double lo = 1e-6, hi = 1e3;
  for (int i = 0; i < 200; ++i) {
    const double mid = std::sqrt(lo * hi);
    (span_of(mid, nullptr) < D ? lo : hi) = mid;
  }
  std::vector<double> dz;
  span_of(std::sqrt(lo * hi), &dz);
  const std::vector<Vec3d> x = solver.positions();
  double worst = 0, z = z0;
  for (int i = 0; i <= links; ++i) {
    worst = std::max(worst, std::fabs(x[size_t(i)][2] - z));
    if (i < links) z += dz[size_t(i)];
  }
  return worst / D;
}

double elliptic_k(double k) {
  double a = 1, b = std::sqrt(1 - k * k);
  for (int i = 0; i < 40; ++i) {
    const double an = 0.5 * (a + b);
    b = std::sqrt(a * b);
    a = an;
  }
  return kPi / (2 * a);
}

double pendulum_error(int substeps, int iterations) {
  const double th = kPi / 2;
  XpbdModel model;
  model.objects.push_back(XpbdObject{"pendulum"});
  model.add_particle({0, 0, 0}, {0, 0, 0}, 0, 1e-3);
  model.add_particle({std::sin(th), 0, -std::cos(th)}, {0, 0, 0}, 1.0, 1e-3);
  model.add_constraint("distance", {0, 1}, {1.0}, 0.0, 0);
  model.objects[0].end = 2;
  XpbdSettings st;
  st.substeps = substeps;
  st.iterations = iterations;
  Domain d;
  d.min = {-3, -3, -3};
  d.max = {3, 3, 3};
  XpbdSolver solver(st, {0, 0, -kG}, d, std::move(model));
  StepContext ctx;
  ctx.dt = 2e-3;
  double prev = solver.positions()[1][0];
  std::vector<double> cross;
  for (int k = 0; k < 4000 && cross.size() < 2; ++k) {
    ctx.t = k * ctx.dt;
    solver.project(ctx);
    const double x = solver.positions()[1][0];
    if (prev < 0 && x >= 0) cross.push_back(ctx.t + ctx.dt * (-prev) / (x - prev));
    prev = x;
  }
  const double exact = 2 * elliptic_k(std::sin(th / 2)) / kPi * 2 * kPi * std::sqrt(1.0 / kG);
  return cross.size() == 2 ? std::fabs(cross[1] - cross[0] - exact) / exact : 1.0;
}

double tets_error(int substeps, int iterations) {
  const double E = 1e4, nu = 0.3, L = 0.1, s = 0.9;
  const double mu = E / (2 * (1 + nu)), lam = E * nu / ((1 + nu) * (1 - 2 * nu));
  const double expected = (1 - s) * (mu + lam) * L * L;
  XpbdModel m;
  const int res[3] = {5, 5, 5};
  SoftBodyParams p;
  p.youngs_modulus = E;
  p.poisson_ratio = nu;
  p.thickness = 1e-9;
  add_soft_body(m, "cube", {0.5, 0.5, L / 2}, {L, L, L}, res, p, {1, 1, 1}, 0.9);
  std::vector<int> top;
  for (int i = 0; i < m.particle_count(); ++i) {
    const double z = m.x[size_t(i)][2];
    if (z < 1e-12 || z > L - 1e-12) m.inv_mass[size_t(i)] = 0;
    if (z > L - 1e-12) top.push_back(i);
    m.x[size_t(i)][2] = z > L - 1e-12 ? s * L : z * (1 - 0.5 * (1 - s));
  }
  XpbdSettings st;
  st.substeps = substeps;
  st.iterations = iterations;
  st.damping = 20;
  Domain d;
  d.min = {0.5 - L / 2, 0.5 - L / 2, -1};
  d.max = {0.5 + L / 2, 0.5 + L / 2, 1};
  XpbdSolver solver(st, {0, 0, 0}, d, std::move(m));
  StepContext ctx;
  ctx.dt = 1e-3;
  for (int k = 0; k < 300; ++k) solver.project(ctx);
  const std::vector<Vec3d> f = solver.constraint_forces();
  double fz = 0;
  for (int i : top) fz += f[size_t(i)][2];
  return std::fabs(fz - expected) / expected;
}

}  // namespace

int main(int argc, char** argv) {
  Kokkos::ScopeGuard guard(argc, argv);
  std::printf("case,substeps,iterations,substeps_x_iterations,error,seconds\n");
  struct Split {
    int substeps, iterations;
  };
  auto run = [](const char* name, double (*f)(int, int), std::vector<Split> splits) {
    for (const Split& s : splits) {
      const auto t0 = std::chrono::steady_clock::now();
      const double e = f(s.substeps, s.iterations);
      std::printf("%s,%d,%d,%dx%d,%.3e,%.3f\n", name, s.substeps, s.iterations, s.substeps, s.iterations, e,
                  seconds_since(t0));
      std::fflush(stdout);
    }
  };
  run("chain", chain_error, {{40, 1}, {20, 2}, {10, 4}, {5, 8}, {2, 20}, {1, 40}});
  run("pendulum", pendulum_error, {{20, 1}, {10, 2}, {5, 4}, {2, 10}, {1, 20}});
  run("tets", tets_error, {{10, 1}, {5, 2}, {2, 5}, {1, 10}});
  return 0;
}
