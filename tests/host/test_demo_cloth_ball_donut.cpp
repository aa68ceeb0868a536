// Demo scene 3 (scenes/cloth_ball_donut.toml), coarse: a cloth falls over the captured donut (a
// fixed rigid splat body) and drapes on its real shape, and a rigid ball rolls into the cloth's
// hem and shoves it.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>

#include "couplers/position_projection/position_projection_coupler.hpp"
#include "solvers/rigid/rigid_solver.hpp"
#include "solvers/xpbd/xpbd_solver.hpp"
#include "support/scene_world.hpp"

using namespace splatsim;

namespace {
std::string replaced(std::string s, const std::string& from, const std::string& to) {
  const auto at = s.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) s.replace(at, from.size(), to);
  return s;
}

// Smallest signed distance of the particles [0, n) from a body shape (m), on the device.
template <class Sampler>
double min_distance(const Kokkos::View<Real* [3], Device>& x, const Sampler& sdf) {
  using S = typename Sampler::value_type;
  double d = 1e30;
  Kokkos::parallel_reduce(
      "test::min_distance", Kokkos::RangePolicy<ExecSpace>(0, x.extent(0)),
      KOKKOS_LAMBDA(const int i, double& m) {
        const S p[3] = {static_cast<S>(x(i, 0)), static_cast<S>(x(i, 1)), static_cast<S>(x(i, 2))};
        const double di = static_cast<double>(sdf.distance(p));
        if (di < m) m = di;
      },
      Kokkos::Min<double>(d));
  return d;
}

double com_x(const XpbdSolver& s, double& z) {
  const std::vector<Vec3d> x = s.positions();
  double c = 0;
  z = 0;
  for (const Vec3d& p : x) {
    c += p[0];
    z += p[2];
  }
  z /= double(x.size());
  return c / double(x.size());
}
}  // namespace

TEST(DemoClothBallDonut, ClothDrapesOnTheCapturedDonutAndTheBallShovesIt) {
  const std::string path = std::string(SPLATSIM_SOURCE_DIR) + "/scenes/cloth_ball_donut.toml";
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  // Coarse: a 21 x 21 cloth (1.7 cm spacing), 1.2 s.
  std::string t = replaced(text.str(), "resolution = [41, 41, 1]", "resolution = [21, 21, 1]");
  t = replaced(t, "duration = 1.5", "duration = 1.2");
  test::SceneWorld s(t, path);
  auto& xpbd = s.solver<XpbdSolver>("xpbd");
  auto& rigid = s.solver<RigidSolver>("rigid");
  ASSERT_EQ(s.world->couplers().size(), 1u);
  const auto& coupler = *dynamic_cast<const PositionProjectionCoupler*>(s.world->couplers()[0].coupler.get());
  const BodyShape* donut = nullptr;
  for (const BodyShape& b : rigid.body_face()->shapes)
    if (b.name.rfind("donut/", 0) == 0) donut = &b;
  ASSERT_NE(donut, nullptr);
  const int ball = rigid.link_index("ball", "freejoint");
  ASSERT_GE(ball, 0);
  const double m_ball = rigid.model().links[size_t(ball)].mass;
  double worst = 1e30;  // deepest any cloth particle went into the donut, over the run
  double z0, x_before = 0, vx_before = 0;
  com_x(xpbd, z0);
  for (int f = 1; f <= 12; ++f) {
    s.world->advance_to(0.1 * f);
    worst = std::min(worst, min_distance(xpbd.particles().x, donut->sdf));
    rigid::V3 p;
    rigid::M3 R;
    rigid.link_pose(ball, p, R);
    const rigid::V3 v = rigid.point_velocity(ball, p);
    double z;
    const double cx = com_x(xpbd, z);
    std::printf("t = %.1f s: ball x %.3f m, vx %.3f m/s; cloth com x %.4f z %.4f m; deepest in the donut %.4f m\n",
                0.1 * f, p[0], v[0], cx, z, worst);
    if (f == 3) x_before = cx, vx_before = v[0];
  }
  double z_end;
  const double x_end = com_x(xpbd, z_end);
  const double r = 0.004;  // the cloth's thickness
  // The cloth drapes on the donut: it fell from 16 cm and now rests on the captured shape, its
  // particles never deeper than a radius into the donut's filled volume (radius r outside it at rest).
  EXPECT_GT(worst, -r) << "a particle went " << -worst << " m into the donut";
  EXPECT_LT(z_end, z0 - 0.05) << "the cloth fell";
  EXPECT_GT(z_end, 0.02) << "the cloth rests on the donut, not on the table";
  // The ball (1 m/s, from the left) runs into the cloth's hem after 0.3 s: the cloth is shoved
  // along +x and the ball loses momentum to it.
  const double J = coupler.total_impulse()[0];
  std::printf("cloth com moved %.4f m in x after t = 0.3 s; impulse on the ball %.4f N s (its momentum at 0.3 s %.4f N s)\n",
              x_end - x_before, J, m_ball * vx_before);
  EXPECT_GT(x_end - x_before, 0.005) << "the ball shoved the cloth";
  EXPECT_LT(J, -0.05 * m_ball * vx_before) << "the cloth pushed back on the ball";
  EXPECT_GT(coupler.skipped(), 0) << "the ball was out of reach at first";
  RecordProperty("cloth_com_dx_m", std::to_string(x_end - x_before));
  RecordProperty("impulse_on_ball_x_Ns", std::to_string(J));
}
