// Accuracy versus run time for the MPM fluid: the 2-D dam break of Martin & Moyce 1952
// (VALIDATION.md 1a, ../shared/data/validation/martin_moyce_1952_front_n2eq2_table.csv).
// A water column a wide and 2a high (n^2 = 2, a = 0.1 m) against the wall x = 0 of a slip-walled
// tank, in a thin plane-strain slab (4 cells across y, slip walls: no flow across), released at
// t = 0. The surge front Z = x_front / a against T = t sqrt(2 g / a) is compared with the
// experiment at its tabulated T <= 2.5 with Lethe's gate-opening shift (the simulated front at
// T - 0.175 against the measured one at T). The front is the leading particle: Z = 1 + (x_lead(t)
// - x_lead(0)) / a, x_lead the largest particle x. The experiment's first point (T = 0.41, one
// quarter inch from the gate) falls in the gate's opening, which the shift does not model (the
// water there is ahead of even an instantaneous release): it is reported on its own; the error
// over T = 0.84 ... 2.5 is the one the test (tests/host/test_mpm_fluid.cpp) bounds by 5 %. For a
// series of cell sizes and CFL numbers we report those errors, the error without the shift and
// the wall time per simulated second.
// Usage: bench_mpm_accuracy_dambreak [--csv FILE] [--cells 8,12,16,24] [--cfl 0.2,0.4,0.6]
//        [--curve] (print Z(T) of every run)
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "plan/plan.hpp"
#include "solvers/mpm/mpm_keys.hpp"
#include "solvers/mpm/mpm_solver.hpp"
#include "world/world.hpp"

using namespace splatsim;

namespace {
constexpr double kA = 0.1, kG = 9.81, kRho = 1000;
// Martin & Moyce 1952, n^2 = 2 (the table of VALIDATION.md 1a), T <= 2.5.
constexpr double kT[] = {0.41, 0.84, 1.19, 1.43, 1.63, 1.82, 1.97, 2.20, 2.32, 2.50};
constexpr double kZ[] = {1.11, 1.23, 1.44, 1.67, 1.89, 2.11, 2.33, 2.56, 2.78, 3.00};
constexpr int kPoints = 10;

// Lethe's gate-opening shift (VALIDATION.md 1a): the experiment's gate took time to lift, so the
// simulated front at T - kShift is compared with the measured one at T.
constexpr double kShift = 0.175;

struct Result {
  int cells;  // cells across the column width a
  double cfl;
  long particles;
  long long substeps;
  double seconds, sim_seconds;
  double max_error, mean_error;      // simulated Z(T - kShift) against the experiment's Z(T), T >= 0.84
  double first_error;                // the same at T = 0.41 (in the gate's opening)
  double max_error_raw;              // without the shift, all points
  std::vector<double> Z;             // at T - kShift
};

// Z(T) sampled every kStep in T, linear in between.
constexpr double kStep = 0.025;
double sample(const std::vector<double>& Z, double T) {
  const double u = T / kStep;
  const size_t i = std::min(static_cast<size_t>(u), Z.size() - 2);
  const double f = u - static_cast<double>(i);
  return (1 - f) * Z[i] + f * Z[i + 1];
}

Result run(int cells, double cfl) {
  const double dx = kA / cells;
  Scene s;
  s.path = "dam_break";
  s.sim.gravity = {0, 0, -kG};
  s.sim.max_dt = 1e-3;
  s.sim.cfl = cfl;
  set_mpm_settings(s, MpmSettings{dx});
  s.domain.min = {0, 0, 0};
  s.domain.max = {4 * kA, 4 * dx, 2 * kA + 4 * dx};
  s.domain.boundary = WallKind::Slip;
  ObjectSpec o;
  o.name = "water";
  o.shape.kind = ShapeKind::Box;
  o.shape.center = {0.5 * kA, 2 * dx, kA};
  o.shape.size = {kA, 4 * dx, 2 * kA};
  set_mpm_spec(o, {make_mpm_material("fluid", kRho, {{"viscosity", 1e-3}})});  // water's viscosity, default K
  o.sample_spacing = 0.5;
  s.objects.push_back(o);
  const Assets assets = load_assets(s);
  const Plan plan = make_plan(s, SolverRegistry::builtin());
  World world(s, assets, plan);
  auto& mpm = *dynamic_cast<MpmSolver*>(world.find("mpm"));
  Result r{cells, cfl, static_cast<long>(world.particle_count()), 0, 0, 0, 0, 0, 0, 0, {}};
  const double tscale = std::sqrt(kA / (2 * kG));  // t = T tscale
  const double T_end = kT[kPoints - 1];
  std::vector<double> Z;
  const auto t0 = std::chrono::steady_clock::now();
  for (int k = 0; k * kStep <= T_end + 1e-9; ++k) {
    world.advance_to(k * kStep * tscale);
    const auto x = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), mpm.particles().x);
    double front = 0;
    for (size_t p = 0; p < x.extent(0); ++p) front = std::max(front, x(p, 0));
    Z.push_back(front / kA);
  }
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  r.sim_seconds = T_end * tscale;
  r.substeps = world.steps();
  const double lead0 = Z[0];
  for (double& z : Z) z = 1 + (z - lead0);  // the leading particle's displacement from the gate
  for (int k = 0; k < kPoints; ++k) {
    const double z = sample(Z, kT[k] - kShift);
    r.Z.push_back(z);
    const double e = std::abs(z - kZ[k]) / kZ[k];
    if (k == 0) {
      r.first_error = e;
    } else {
      r.max_error = std::max(r.max_error, e);
      r.mean_error += e / (kPoints - 1);
    }
    r.max_error_raw = std::max(r.max_error_raw, std::abs(sample(Z, kT[k]) - kZ[k]) / kZ[k]);
  }
  return r;
}

std::vector<double> parse_list(const char* s) {
  std::vector<double> out;
  std::stringstream ss(s);
  std::string tok;
  while (std::getline(ss, tok, ',')) out.push_back(std::stod(tok));
  return out;
}
}  // namespace

int main(int argc, char** argv) {
  Kokkos::ScopeGuard guard(argc, argv);
  std::string csv = "bench_mpm_accuracy_dambreak.csv";
  std::vector<double> cells = {8, 12, 16, 24}, cfls = {0.2, 0.4, 0.6};
  bool curve = false;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--csv") && i + 1 < argc) csv = argv[++i];
    else if (!std::strcmp(argv[i], "--cells") && i + 1 < argc) cells = parse_list(argv[++i]);
    else if (!std::strcmp(argv[i], "--cfl") && i + 1 < argc) cfls = parse_list(argv[++i]);
    else if (!std::strcmp(argv[i], "--curve")) curve = true;
  }
  std::ofstream out(csv);
  out << "cells_per_a,dx,cfl,particles,substeps,seconds,seconds_per_simulated_second,max_front_error_rel,"
         "mean_front_error_rel,first_point_error_rel,max_front_error_rel_unshifted\n";
  std::printf("dam break (Martin & Moyce 1952, n^2 = 2, a = %.2f m), T <= 2.5: relative error of the front Z\n", kA);
  std::printf("simulated front at T - %.3f (gate opening, VALIDATION.md 1a); max and mean over T = 0.84..2.5,\n"
              "T=0.41 the first point alone, unshifted: the largest error without the shift\n", kShift);
  std::printf("%6s %8s %5s %9s %9s %9s %12s %9s %9s %9s %9s\n", "cells", "dx", "cfl", "particles", "substeps", "seconds",
              "s per sim s", "max err", "mean err", "T=0.41", "unshifted");
  for (double cfl : cfls)
    for (double c : cells) {
      const Result r = run(static_cast<int>(c), cfl);
      const double dx = kA / r.cells;
      std::printf("%6d %8.5f %5.2f %9ld %9lld %9.3f %12.3f %9.4f %9.4f %9.4f %9.4f\n", r.cells, dx, r.cfl, r.particles,
                  r.substeps, r.seconds, r.seconds / r.sim_seconds, r.max_error, r.mean_error, r.first_error,
                  r.max_error_raw);
      if (curve) {
        std::printf("  T-%.3f:", kShift);
        for (int k = 0; k < kPoints; ++k) std::printf(" %5.2f", kT[k]);
        std::printf("\n        Z:");
        for (int k = 0; k < kPoints; ++k) std::printf(" %5.2f", r.Z[static_cast<size_t>(k)]);
        std::printf("\n      ref:");
        for (int k = 0; k < kPoints; ++k) std::printf(" %5.2f", kZ[k]);
        std::printf("\n");
      }
      out << r.cells << "," << dx << "," << r.cfl << "," << r.particles << "," << r.substeps << "," << r.seconds << ","
          << r.seconds / r.sim_seconds << "," << r.max_error << "," << r.mean_error << "," << r.first_error << ","
          << r.max_error_raw << "\n";
      std::fflush(stdout);
    }
  std::printf("wrote %s\n", csv.c_str());
  return 0;
}
