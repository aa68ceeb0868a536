// SPH boundaries (src/solvers/sph, kernels/sph/integrate.hpp): a particle shot at a thin wall
// does not tunnel through it, and the sweep stops paths that jump clean across it.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "geometry/sdf_factory.hpp"
#include "kernels/sph/integrate.hpp"
#include "solvers/sph/sph_solver.hpp"
#include "support/scene_world.hpp"

using namespace splatsim;

namespace {

std::string num(double v) {
  char b[64];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}

struct SphRun : test::SceneWorld {
  explicit SphRun(const std::string& text) : SceneWorld(text, "flow.toml") {}
  SphSolver& sph() const { return solver<SphSolver>("sph"); }
  double leading_x() const {
    const StateFrame f = world->state(0);
    double front = -1e300;
    for (size_t q = 0; q < f.objects[0].count; ++q) front = std::max(front, f.objects[0].x[q * 3]);
    return front;
  }
};

}  // namespace

// One particle shot at 20 m/s at a wall 2 mm thick (a box collider): the boundary's pressure
// throws it back before it touches the wall, and at no time is it past the wall's near face.
TEST(SphCollider, FastParticleDoesNotTunnelThroughAThinWall) {
  for (const char* method : {"dfsph", "wcsph"}) {
    const std::string text = R"([simulation]
duration = 0.1
max_dt = 1e-3
gravity = [0, 0, 0]
[domain]
min = [0, 0, 0]
max = [1, 0.2, 0.2]
[sph]
particle_radius = 0.01
method = ")" + std::string(method) + R"("
[output]
ply = false
[[object]]
name = "shot"
solver = "sph"
shape = "box"
center = [0.1, 0.1, 0.1]
size = [0.02, 0.02, 0.02]
velocity = [20, 1, 0]
[object.material]
density = 1000
[[collider]]
name = "wall"
shape = "box"
center = [0.5, 0.1, 0.1]
size = [0.002, 0.5, 0.5]
)";
    const SphRun r(text);
    ASSERT_EQ(r.sph().particle_count(), 1u);
    double x_max = 0;
    for (int k = 1; k <= 50; ++k) {
      r.world->advance_to(0.002 * k);
      x_max = std::max(x_max, r.world->state(0).objects[0].x[0]);
    }
    const StateFrame f = r.world->state(0);
    std::printf("%s: largest x %.6f m (wall face at 0.499 m), final x %.4f m, v = (%.3f, %.3f, %.3f) m/s\n", method, x_max,
                f.objects[0].x[0], f.objects[0].v[0], f.objects[0].v[1], f.objects[0].v[2]);
    EXPECT_LE(x_max, 0.499 - 0.005 + 1e-9) << method;
    EXPECT_GT(x_max, 0.45) << method;  // it got close
  }
}

namespace {
// The sweep alone (kernels/sph/integrate.hpp): paths that jump clean across a 2 mm wall in one
// substep (both ends outside it) stop r/2 before its face; the velocity into the wall is removed.
void sweep_across_wall(int kind, std::vector<double>& x_end, std::vector<double>& v_end) {
  using P = sph::Particles<Real, Device>;
  P p;
  const int n = 3;
  p.x = decltype(p.x)("x", n);
  p.v = decltype(p.v)("v", n);
  p.a = decltype(p.a)("a", n);
  auto hx = Kokkos::create_mirror_view(p.x);
  auto hv = Kokkos::create_mirror_view(p.v);
  const double start[3] = {0.45, 0.47, 0.4985};  // the last already inside the margin
  for (int i = 0; i < n; ++i) {
    hx(i, 0) = start[i], hx(i, 1) = 0.1, hx(i, 2) = 0.1;
    hv(i, 0) = 20, hv(i, 1) = 1, hv(i, 2) = 0;
  }
  Kokkos::deep_copy(p.x, hx);
  Kokkos::deep_copy(p.v, hv);
  const Real R[3][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}, t[3] = {Real(0.5), Real(0.1), Real(0.1)};
  const auto sdf = geometry::make_sdf_sampler<Real, Device>(
      geometry::sdf_place(geometry::sdf_box<Real>(Real(0.001), Real(0.25), Real(0.25)), R, t));
  sph::trial_positions(ExecSpace(), p, Real(5e-3));  // a 0.1 m path
  sph::collide_sdf(ExecSpace(), p, sdf, Real(0.005), kind, Real(0));
  const auto hy = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p.a);
  const auto hw = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p.v);
  for (int i = 0; i < n; ++i)
    for (int a = 0; a < 3; ++a) x_end.push_back(hy(i, a)), v_end.push_back(hw(i, a));
}
}  // namespace

TEST(SphCollider, SweepStopsPathsThatJumpAcrossAThinWall) {
  for (int kind : {int(sph::kSlip), int(sph::kSticky)}) {
    std::vector<double> x, v;
    sweep_across_wall(kind, x, v);
    for (int i = 0; i < 3; ++i) {
      EXPECT_LE(x[size_t(i) * 3], 0.499 - 0.005 + 1e-12) << "particle " << i;
      EXPECT_GT(x[size_t(i) * 3], 0.499 - 0.005 - 1e-5) << "particle " << i;  // the tracing's tolerance
      EXPECT_EQ(v[size_t(i) * 3], 0.0);
      if (kind == int(sph::kSlip)) {
        EXPECT_NEAR(v[size_t(i) * 3 + 1], 1.0, 1e-12);
        EXPECT_GT(x[size_t(i) * 3 + 1], 0.1);  // it slid along the face for the rest of the substep
      } else {
        EXPECT_EQ(v[size_t(i) * 3 + 1], 0.0);
      }
    }
  }
}
