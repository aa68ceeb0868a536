// Demo scene 1 (scenes/arm_pushes_sand.toml), coarse: the iiwa's sweep ploughs through the sand
// heap, pushing the sand the way the forearm moves, and the sand pushes back on the arm.
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "couplers/sdf_impulse/sdf_impulse_coupler.hpp"
#include "kernels/mpm/diagnostics.hpp"
#include "solvers/mpm/mpm_solver.hpp"
#include "support/scene_world.hpp"

using namespace splatsim;

namespace {
std::string replaced(std::string s, const std::string& from, const std::string& to) {
  const auto at = s.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) s.replace(at, from.size(), to);
  return s;
}

void sand_com(const MpmSolver& s, double c[3]) {
  double m[8];
  mpm::particle_moments(ExecSpace(), s.particles(), m);
  for (int a = 0; a < 3; ++a) c[a] = m[5 + a] / m[0];
}
}  // namespace

TEST(DemoArmPushesSand, TheSweepPloughsTheHeapAndTheSandPushesBack) {
  const std::string path = std::string(SPLATSIM_SOURCE_DIR) + "/scenes/arm_pushes_sand.toml";
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  // Coarse and short: 2.5 cm cells, the column collapses for 0.25 s, the sweep takes 0.5 s.
  std::string t = replaced(text.str(), "cell_size = 0.008", "cell_size = 0.025");
  t = replaced(t, "duration = 1.6", "duration = 0.8");
  t = replaced(t, "time = 0.5 ", "time = 0.25 ");
  t = replaced(t, "time = 1.4 ", "time = 0.75 ");
  test::SceneWorld s(t, path);
  auto& mpm = s.solver<MpmSolver>("mpm");
  ASSERT_EQ(s.world->couplers().size(), 1u);
  const auto& coupler = *dynamic_cast<const SdfImpulseCoupler*>(s.world->couplers()[0].coupler.get());
  s.world->advance_to(0.25);
  double before[3], after[3];
  sand_com(mpm, before);
  const double j_before = coupler.total_impulse()[1];
  s.world->advance_to(0.8);
  sand_com(mpm, after);
  const double j = coupler.total_impulse()[1] - j_before;
  // The forearm sweeps from -y to +y through the heap: the sand's centre of mass follows it.
  EXPECT_GT(after[1] - before[1], 0.02) << "sand centre of mass moved " << after[1] - before[1] << " m in y";
  // The sand pushes back on the arm (-y), and the arm's shapes were launched only when near.
  EXPECT_LT(j, -0.05) << "impulse on the arm " << j << " N s";
  EXPECT_GT(coupler.launches_skipped(), 0);
  RecordProperty("sand_com_dy_m", std::to_string(after[1] - before[1]));
  RecordProperty("impulse_on_arm_y_Ns", std::to_string(j));
}
