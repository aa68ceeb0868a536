// Accuracy versus run time for MPM: the 1-D vibrating bar (VALIDATION.md 4a; Bardenhagen 2002).
// A bar of length L = 25, E = 100, rho = 1, nu = 0, fixed at x = 0 (sticky wall) and free at
// x = L, starts with v(x) = v0 sin(beta1 x); its centre-of-mass velocity is exactly
// v_cm(t) = (2 v0 / pi) cos(omega1 t), omega1 = 0.628319 (period 10). For a series of cell sizes
// and CFL numbers we report the error of v_cm over one period against the run time.
// Usage: bench_mpm_accuracy_bar [--csv FILE]
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <string>

#include "kernels/mpm/diagnostics.hpp"
#include "plan/plan.hpp"
#include "solvers/mpm/mpm_keys.hpp"
#include "solvers/mpm/mpm_solver.hpp"
#include "world/world.hpp"

using namespace splatsim;

namespace {
constexpr double kL = 25, kE = 100, kRho = 1, kV0 = 0.1;
const double kBeta = M_PI / (2 * kL), kOmega = kBeta * std::sqrt(kE / kRho);

struct Result {
  double dx, cfl;
  long particles;
  long long substeps;
  double seconds, max_error, period_error;
};

Result run(double dx, double cfl) {
  Scene s;
  s.path = "vibrating_bar";
  s.sim.gravity = {0, 0, 0};
  s.sim.max_dt = 1.0;
  s.sim.cfl = cfl;
  set_mpm_settings(s, MpmSettings{dx});
  // A fixed cross-section (so the sampled boundary layer shrinks with dx), away from the side walls.
  const double h = 2.5, margin = 3 * dx;
  s.domain.min = {0, 0, 0};
  s.domain.max = {kL + 8 * dx, h + 2 * margin, h + 2 * margin};
  s.domain.boundary = WallKind::Sticky;  // x = 0 holds the bar; the other walls are never reached
  ObjectSpec o;
  o.name = "bar";
  o.shape.kind = ShapeKind::Box;
  o.shape.center = {0.5 * kL, margin + 0.5 * h, margin + 0.5 * h};
  o.shape.size = {kL, h, h};
  set_mpm_spec(o, {make_mpm_material("fixed_corotated", kRho, {{"youngs_modulus", kE}, {"poisson_ratio", 0}})});
  o.sample_spacing = 0.5;
  s.objects.push_back(o);
  const Assets assets = load_assets(s);
  const Plan plan = make_plan(s, SolverRegistry::builtin());
  World world(s, assets, plan);
  auto& mpm = *dynamic_cast<MpmSolver*>(world.find("mpm"));
  // Mode-1 initial velocity and its gradient (the APIC affine field).
  auto x = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), mpm.particles().x);
  auto v = Kokkos::create_mirror_view(mpm.particles().v);
  auto C = Kokkos::create_mirror_view(mpm.particles().C);
  Kokkos::deep_copy(C, 0.0);
  for (size_t p = 0; p < x.extent(0); ++p) {
    v(p, 0) = kV0 * std::sin(kBeta * x(p, 0));
    v(p, 1) = v(p, 2) = 0;
    C(p, 0, 0) = kV0 * kBeta * std::cos(kBeta * x(p, 0));
  }
  Kokkos::deep_copy(mpm.particles().v, v);
  Kokkos::deep_copy(mpm.particles().C, C);

  const double amp = 2 * kV0 / M_PI, period = 2 * M_PI / kOmega;
  double max_err = 0, last_v = amp, crossing = -1;
  int crossings = 0;
  const auto t0 = std::chrono::steady_clock::now();
  const int samples = 200;
  for (int k = 1; k <= samples; ++k) {
    const double t = period * k / samples;
    world.advance_to(t);
    double m[8];
    mpm::particle_moments(ExecSpace(), mpm.particles(), m);
    const double vcm = m[1] / m[0];
    max_err = std::max(max_err, std::abs(vcm - amp * std::cos(kOmega * t)));
    if ((last_v > 0) != (vcm > 0) && crossings < 2) {  // the first zero crossing is at period / 4
      const double tc = t - period / samples * vcm / (vcm - last_v);
      if (crossings == 0) crossing = tc;
      ++crossings;
    }
    last_v = vcm;
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return {dx, cfl, static_cast<long>(world.particle_count()), world.steps(), seconds, max_err / amp,
          crossing > 0 ? std::abs(4 * crossing - period) / period : 1.0};
}
}  // namespace

int main(int argc, char** argv) {
  Kokkos::ScopeGuard guard(argc, argv);
  std::string csv = "bench_mpm_accuracy_bar.csv";
  for (int i = 1; i + 1 < argc; ++i)
    if (!std::strcmp(argv[i], "--csv")) csv = argv[++i];
  std::ofstream out(csv);
  out << "dx,cfl,particles,substeps,seconds,max_vcm_error_rel,period_error_rel\n";
  std::printf("vibrating bar, one period (10 s): error of v_cm relative to its amplitude 0.063662\n");
  std::printf("%8s %5s %9s %9s %9s %12s %12s\n", "dx", "cfl", "particles", "substeps", "seconds", "max v_cm err",
              "period err");
  for (double cfl : {0.4, 0.1})
    for (double dx : {1.25, 0.625, 0.3125, 0.15625}) {
      const Result r = run(dx, cfl);
      std::printf("%8.4f %5.2f %9ld %9lld %9.3f %12.3e %12.3e\n", r.dx, r.cfl, r.particles, r.substeps, r.seconds,
                  r.max_error, r.period_error);
      out << r.dx << "," << r.cfl << "," << r.particles << "," << r.substeps << "," << r.seconds << "," << r.max_error
          << "," << r.period_error << "\n";
    }
  std::printf("wrote %s\n", csv.c_str());
  return 0;
}
