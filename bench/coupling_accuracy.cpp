// Accuracy versus run time for the rigid <-> MPM coupling (sdf_impulse): a jelly block resting
// on a free box that rests on the rigid ground. The known answer is the ground's normal force,
// (m_box + m_jelly) g, once the jelly has settled; the second measure is the height of the
// jelly's lowest particles over the box's top face (a gap the band holds open, or penetration
// when negative). For a series of cell sizes and softness lengths we report the relative force
// error (averaged over the last 0.3 s of 1.2 s) and that gap against the run time.
// Usage: bench_coupling_accuracy [--csv FILE]
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <string>

#include "kernels/mpm/diagnostics.hpp"
#include "plan/plan.hpp"
#include "scene/scene.hpp"
#include "solvers/mpm/mpm_solver.hpp"
#include "solvers/rigid/rigid_solver.hpp"
#include "world/world.hpp"

using namespace splatsim;

namespace {
struct Result {
  double dx, softness_cells;
  long particles;
  long long substeps;
  double seconds, force_error, gap;
};

Result run(double dx, double softness_cells) {
  char text[2048];
  std::snprintf(text, sizeof text, R"(
[simulation]
duration = 1.2
fps = 10
max_dt = 1e-3
[domain]
min = [0, 0, 0]
max = [0.6, 0.6, 0.5]
boundary = "slip"
[mpm]
cell_size = %.17g
[rigid]
ground = true
[coupling.sdf_impulse]
softness = %.17g
[[object]]
name = "box"
solver = "rigid"
shape = "box"
center = [0.3, 0.3, 0.06]
size = [0.3, 0.3, 0.12]
material = { density = 500 }
[[object]]
name = "jelly"
solver = "mpm"
shape = "box"
center = [0.3, 0.3, 0.18]
size = [0.16, 0.16, 0.12]
[object.material]
model = "fixed_corotated"
density = 1000
youngs_modulus = 1e5
poisson_ratio = 0.3
)",
                dx, softness_cells * dx);
  const Scene scene = parse_scene(text, "coupling_accuracy.toml");
  const Plan plan = make_plan(scene, SolverRegistry::builtin());
  const Assets assets = load_assets(scene);
  const auto t0 = std::chrono::steady_clock::now();
  World world(scene, assets, plan);
  auto& mpm = *dynamic_cast<MpmSolver*>(world.find("mpm"));
  auto& rigid = *dynamic_cast<RigidSolver*>(world.find("rigid"));
  double m[8];
  mpm::particle_moments(ExecSpace(), mpm.particles(), m);
  const double g = 9.81, expected = (m[0] + rigid.model().links[0].mass) * g;
  world.advance_to(0.9);
  double impulse = 0, time = 0;
  while (world.time() < 1.2 - 1e-9) {
    const double dt = world.substep(1.2 - world.time());
    for (const rigid::Contact& c : rigid.stepper().contacts())
      if (c.link_b == -1 || c.link_a == -1) impulse += c.impulse[0];
    time += dt;
  }
  Result r{dx, softness_cells, static_cast<long>(mpm.particle_count()), world.steps(), 0, 0, 0};
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  r.force_error = std::abs(impulse / time - expected) / expected;
  // Lowest particle over the box's top face (z = 0.12): > 0 a gap the band holds open, < 0 penetration.
  auto hx = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), mpm.particles().x);
  r.gap = 1e30;
  for (size_t p = 0; p < hx.extent(0); ++p)
    if (std::abs(hx(p, 0) - 0.3) < 0.15 && std::abs(hx(p, 1) - 0.3) < 0.15) r.gap = std::min(r.gap, hx(p, 2) - 0.12);
  return r;
}
}  // namespace

int main(int argc, char** argv) {
  Kokkos::ScopeGuard kokkos(argc, argv);
  std::string csv;
  for (int i = 1; i < argc; ++i)
    if (!std::strcmp(argv[i], "--csv") && i + 1 < argc) csv = argv[++i];
  std::printf("%8s %9s %10s %9s %9s %12s %14s\n", "dx_m", "eps_cells", "particles", "substeps", "seconds",
              "force_error", "gap_m");
  std::ofstream out;
  if (!csv.empty()) {
    out.open(csv);
    out << "dx_m,softness_cells,particles,substeps,seconds,force_error,gap_m\n";
  }
  for (double dx : {0.04, 0.02, 0.0133333333333})
    for (double eps : {0.125, 0.25, 0.5}) {
      const Result r = run(dx, eps);
      std::printf("%8.4f %9.3f %10ld %9lld %9.2f %12.3e %14.3e\n", r.dx, r.softness_cells, r.particles, r.substeps,
                  r.seconds, r.force_error, r.gap);
      if (out) out << r.dx << "," << r.softness_cells << "," << r.particles << "," << r.substeps << "," << r.seconds
                   << "," << r.force_error << "," << r.gap << "\n";
    }
  return 0;
}
