// Accuracy versus run time for the plastic solids, metal (von Mises) and snow (Stomakhin 2013),
// on the scenes of tests/host/test_mpm_metal_snow.cpp, for a series of cell sizes and CFL
// numbers. Neither has a closed-form answer, so each run is compared with the finest run of the
// series (self-convergence, as the sand bench does for its runout):
//   metal  a 0.24 x 0.06 x 0.06 m cantilever (E = 1 MPa, nu = 0.3, rho = 1000, sigma_y = 5 kPa)
//          clamped in the sticky x = 0 wall, struck by v = -0.25 m/s in z, no gravity: the
//          largest tip deflection of the first swing (m), and the permanent set after dynamic
//          relaxation (kinetic damping, velocities zeroed at each kinetic-energy peak).
//   snow   a snowball (r = 0.05 m, rho = 400, the paper's reference snow) thrown at 4 m/s
//          head-on at a slip wall 0.1 m away, 0.1 s: the kinetic energy left over the thrown one
//          (what the crushing dissipated) and the centre of mass's x velocity over the throw's
//          (< 0: the rebound).
// Usage: bench_mpm_accuracy_plastic [--case metal|snow|both] [--csv-dir DIR] [--quick]
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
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

struct Run {
  double dx = 0, cfl = 0;
  long particles = 0;
  long long substeps = 0;
  double simulated = 0, wall = 0;
  double a = 0, b = 0;  // the two measured quantities (metal: peak, set; snow: KE ratio, vx ratio)
};

std::unique_ptr<World> make_world(const std::string& text, const char* name, Scene& scene, Assets& assets) {
  scene = parse_scene(text, name);
  assets = load_assets(scene);
  const Plan plan = make_plan(scene, SolverRegistry::builtin());
  return std::make_unique<World>(scene, assets, plan);
}

std::vector<double> host_x(const MpmSolver& s) {
  auto hx = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), s.particles().x);
  const std::vector<int> at = s.export_order();
  std::vector<double> out(at.size() * 3);
  for (size_t q = 0; q < at.size(); ++q)
    for (int a = 0; a < 3; ++a) out[q * 3 + a] = hx(at[q], a);
  return out;
}

Run metal(double dx, double cfl) {
  char buf[1024];
  std::snprintf(buf, sizeof buf, R"(
[simulation]
duration = 1
fps = 10
max_dt = 1e-3
cfl = %.17g
gravity = [0, 0, 0]
[domain]
min = [0, 0, 0]
max = [0.3, 0.14, 0.24]
boundary = "sticky"
[mpm]
cell_size = %.17g
[[object]]
name = "bar"
shape = "box"
center = [0.12, 0.07, 0.12]
size = [0.24, 0.06, 0.06]
velocity = [0, 0, -0.25]
[object.material]
model = "von_mises"
density = 1000
youngs_modulus = 1e6
poisson_ratio = 0.3
yield_stress = 5e3
)", cfl, dx);
  Scene scene;
  Assets assets;
  auto world = make_world(buf, "metal_bar.toml", scene, assets);
  auto& s = *dynamic_cast<MpmSolver*>(world->find("mpm"));
  const std::vector<double> x0 = host_x(s);
  std::vector<size_t> tip;  // particles within 0.02 m of the free end
  for (size_t q = 0; q < x0.size() / 3; ++q)
    if (x0[q * 3] > 0.22) tip.push_back(q);
  auto tip_z = [&] {
    const std::vector<double> x = host_x(s);
    double z = 0;
    for (size_t q : tip) z += x[q * 3 + 2] - x0[q * 3 + 2];
    return z / double(tip.size());
  };
  Run r;
  r.dx = dx;
  r.cfl = cfl;
  r.particles = long(world->particle_count());
  const auto t0 = std::chrono::steady_clock::now();
  for (int k = 1; k <= 30; ++k) {  // the first swing: 0.15 s, sampled every 5 ms
    world->advance_to(0.005 * k);
    r.a = std::max(r.a, -tip_z());
  }
  const auto v = s.particles().v;
  const auto C = s.particles().C;
  double ke_prev = 0;
  while (world->time() < 0.6) {  // dynamic relaxation to the permanent set
    world->substep(1e-3);
    const double ke = world->energy().kinetic;
    if (ke < ke_prev) {
      Kokkos::deep_copy(v, Real(0));
      Kokkos::deep_copy(C, Real(0));
      ke_prev = 0;
    } else {
      ke_prev = ke;
    }
  }
  r.wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  r.b = -tip_z();
  r.simulated = world->time();
  r.substeps = world->steps();
  return r;
}

Run snow(double dx, double cfl) {
  char buf[1024];
  std::snprintf(buf, sizeof buf, R"(
[simulation]
duration = 1
fps = 100
max_dt = 1e-3
cfl = %.17g
gravity = [0, 0, -9.81]
[domain]
min = [0, 0, 0]
max = [0.4, 0.3, 0.3]
boundary = "slip"
[mpm]
cell_size = %.17g
[[collider]]
name = "wall"
shape = "box"
center = [0.37, 0.15, 0.15]
size = [0.04, 0.4, 0.4]
boundary = "slip"
[[object]]
name = "ball"
shape = "sphere"
center = [0.2, 0.15, 0.15]
radius = 0.05
velocity = [4, 0, 0]
[object.material]
model = "snow"
density = 400
)", cfl, dx);
  Scene scene;
  Assets assets;
  auto world = make_world(buf, "snowball.toml", scene, assets);
  auto& s = *dynamic_cast<MpmSolver*>(world->find("mpm"));
  Run r;
  r.dx = dx;
  r.cfl = cfl;
  r.particles = long(world->particle_count());
  const double ke0 = world->energy().kinetic;
  const auto t0 = std::chrono::steady_clock::now();
  world->advance_to(0.1);
  r.wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  r.a = world->energy().kinetic / ke0;
  auto hv = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), s.particles().v);
  const size_t n = hv.extent(0);
  for (size_t q = 0; q < n; ++q) r.b += hv(q, 0) / (4.0 * double(n));  // uniform masses: the mean is the COM's
  r.simulated = world->time();
  r.substeps = world->steps();
  return r;
}

void write(const std::string& path, const char* qa, const char* qb, std::vector<Run> runs) {
  // The reference: the finest cell size at the smallest CFL.
  const Run ref = *std::min_element(runs.begin(), runs.end(), [](const Run& x, const Run& y) {
    return x.dx != y.dx ? x.dx < y.dx : x.cfl < y.cfl;
  });
  std::ofstream f(path);
  f << "dx,cfl,particles,substeps,simulated_s,wall_s,seconds_per_sim_s," << qa << "," << qb << ",change_vs_finest_"
    << qa << ",change_vs_finest_" << qb << ",change_vs_finest\n";
  for (const Run& r : runs) {
    const double ea = std::abs(r.a - ref.a) / std::abs(ref.a), eb = std::abs(r.b - ref.b) / std::abs(ref.b);
    f << r.dx << "," << r.cfl << "," << r.particles << "," << r.substeps << "," << r.simulated << "," << r.wall << ","
      << r.wall / r.simulated << "," << r.a << "," << r.b << "," << ea << "," << eb << "," << std::max(ea, eb) << "\n";
  }
  std::printf("wrote %s (reference: dx %g, cfl %g)\n", path.c_str(), ref.dx, ref.cfl);
}

}  // namespace

int main(int argc, char** argv) {
  Kokkos::ScopeGuard guard(argc, argv);
  std::string which = "both", dir = ".";
  bool quick = false;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--case") && i + 1 < argc) which = argv[++i];
    else if (!std::strcmp(argv[i], "--csv-dir") && i + 1 < argc) dir = argv[++i];
    else if (!std::strcmp(argv[i], "--quick")) quick = true;
  }
  const std::vector<double> cfls = {0.4, 0.2};
  auto series = [&](const char* name, Run (*f)(double, double), std::vector<double> dxs, const char* qa,
                    const char* qb) {
    std::vector<Run> runs;
    for (double dx : dxs)
      for (double cfl : cfls) {
        runs.push_back(f(dx, cfl));
        const Run& r = runs.back();
        std::printf("%s dx %.4g cfl %.2g: %ld particles, %lld substeps, %.2f s wall (%.1f s per simulated s), %s %.6g, %s %.6g\n",
                    name, dx, cfl, r.particles, r.substeps, r.wall, r.wall / r.simulated, qa, r.a, qb, r.b);
        std::fflush(stdout);
      }
    write(dir + "/bench_mpm_accuracy_" + name + ".csv", qa, qb, runs);
  };
  if (which == "metal" || which == "both")
    series("metal", metal, quick ? std::vector<double>{0.03, 0.02} : std::vector<double>{0.03, 0.02, 0.015, 0.01, 0.0075},
           "peak_m", "set_m");
  if (which == "snow" || which == "both")
    series("snow", snow, quick ? std::vector<double>{0.02, 0.015} : std::vector<double>{0.02, 0.015, 0.01, 0.0075, 0.005},
           "ke_ratio", "vx_ratio");
  return 0;
}
