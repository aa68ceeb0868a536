// Real geometry in MPM scenes: a mesh filled with jelly, and a static bowl mesh as a collider.
#include <gtest/gtest.h>

#include <cmath>

#include "solvers/mpm/mpm_keys.hpp"
#include "assets/sdf_bake.hpp"
#include "geometry/sdf_factory.hpp"
#include "kernels/mpm/diagnostics.hpp"
#include "plan/plan.hpp"
#include "solvers/mpm/mpm_solver.hpp"
#include "world/world.hpp"

using namespace splatsim;

namespace {
struct MeshSetup {
  Scene scene;
  Assets assets;
  Plan plan;
  std::unique_ptr<World> world;
  explicit MeshSetup(const std::string& text) {
    scene = parse_scene(text, std::string(SPLATSIM_SOURCE_DIR) + "/scenes/test.toml");
    assets = load_assets(scene);
    plan = make_plan(scene, SolverRegistry::builtin());
    world = std::make_unique<World>(scene, assets, plan);
  }
  MpmSolver& mpm() { return *dynamic_cast<MpmSolver*>(world->find("mpm")); }
};
}  // namespace

TEST(MeshObjects, FilledMeshVolumeMatchesTheMeshWithin2Percent) {
  const std::string text = R"(
[domain]
min = [-0.1, -0.1, -0.12]
max = [0.1, 0.1, 0.12]
[mpm]
cell_size = 0.003
[[object]]
name = "bunny"
shape = "mesh"
file = ")" + std::string(SPLATSIM_SHARED_DIR) + R"(/data/meshes/bullet3_bunny_lowres.obj"
scale = 0.1
center = [0.0, 0.0, 0.0]
[object.material]
density = 1000
youngs_modulus = 1e4
poisson_ratio = 0.3
)";
  MeshSetup s(text);
  const double mesh_volume = splatsim::mesh_volume(s.assets.object_meshes[0]->mesh);  // divergence theorem
  EXPECT_NEAR(mesh_volume, 0.832353e-3, 1e-7);  // 0.832353 m^3 at scale 1 (splatsim info)
  double m[8];
  mpm::particle_moments(ExecSpace(), s.mpm().particles(), m);
  const double particle_volume = m[0] / 1000.0;  // sum of V0 = mass / density
  EXPECT_NEAR(particle_volume / mesh_volume, 1.0, 0.02);
  // Every particle is inside the mesh (its SDF), none stray outside.
  auto hx = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), s.mpm().particles().x);
  const SdfBake bake = bake_sdf(s.assets.object_meshes[0]->mesh);
  const auto sdf = geometry::make_sdf_sampler<double, Kokkos::HostSpace>(
      geometry::SdfGrid<Kokkos::HostSpace>{Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), bake.grid.dist),
                                           {bake.grid.origin[0], bake.grid.origin[1], bake.grid.origin[2]}, bake.grid.dx,
                                           {bake.grid.n[0], bake.grid.n[1], bake.grid.n[2]}, bake.grid.band, {}});
  double worst = -1;
  for (size_t p = 0; p < hx.extent(0); ++p) {
    const double q[3] = {hx(p, 0), hx(p, 1), hx(p, 2)};
    worst = std::max(worst, sdf.distance(q));
  }
  EXPECT_LT(worst, 0.5 * bake.grid.dx + 1e-9);
}

TEST(MeshObjects, JellyBallInABowlStaysInsideAndComesToRest) {
  MeshSetup s(R"(
[simulation]
max_dt = 1e-3
[domain]
min = [-0.15, -0.15, -0.15]
max = [0.15, 0.15, 0.2]
boundary = "slip"
[mpm]
cell_size = 0.006
[[collider]]
name = "bowl"
shape = "mesh"
file = "assets/bowl.obj"
center = [0.0, 0.0, -0.06]
boundary = "friction"
friction = 0.3
[[object]]
name = "jelly"
shape = "sphere"
center = [0.02, 0.0, 0.07]
radius = 0.035
[object.material]
density = 1000
youngs_modulus = 3e4
poisson_ratio = 0.3
)");
  const std::string effects = [&] {
    std::string e;
    for (const auto& x : s.plan.solvers[0].effects) e += x + " ";
    return e;
  }();
  EXPECT_NE(effects.find("sdf_colliders:1"), std::string::npos) << effects;
  const double dx = mpm_settings(s.scene).cell_size;
  const double drop = 1000 * (4.0 / 3.0) * M_PI * std::pow(0.035, 3) * 9.81 * 0.13;  // m g h to the bottom
  double lowest = 1e30, widest = 0;
  for (int f = 1; f <= 50; ++f) {  // 2.5 s
    s.world->advance_to(0.05 * f);
    auto hx = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), s.mpm().particles().x);
    for (size_t p = 0; p < hx.extent(0); ++p) {
      // The bowl's cavity is the ball of radius 0.10 about (0, 0, 0) below the rim z = 0.
      const double r = std::sqrt(hx(p, 0) * hx(p, 0) + hx(p, 1) * hx(p, 1) + hx(p, 2) * hx(p, 2));
      if (hx(p, 2) < 0) widest = std::max(widest, r);
      lowest = std::min(lowest, hx(p, 2));
    }
  }
  EXPECT_LT(widest, 0.10 + 0.5 * dx) << "a particle went into the bowl's wall by more than half a cell";
  EXPECT_GT(lowest, -0.10 - 0.5 * dx);
  EXPECT_LT(s.world->energy().kinetic, 0.02 * drop) << "the ball did not come to rest";
  double m[8];
  mpm::particle_moments(ExecSpace(), s.mpm().particles(), m);
  EXPECT_LT(m[7] / m[0], -0.05);  // it sits at the bottom of the bowl
}
