// Fast and degenerate states that used to give silently wrong output (issue 15): rigid bodies
// faster than their travel per step across a thin obstacle (speculative contacts), absurd rigid
// speeds (the guard, exit 3), an MPM impact whose time step must see the loaded state coming,
// MPM speeds whose square overflows, and inverted / collapsed MPM particles (counted, warned).
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "solvers/mpm/mpm_solver.hpp"
#include "solvers/rigid/rigid_solver.hpp"
#include "support/scene_world.hpp"

using namespace splatsim;
namespace fs = std::filesystem;

namespace {

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// `splatsim run` of `scene` in a scratch folder: exit code, stderr, summary.json.
struct Cli {
  int exit_code = -1;
  std::string err;
  nlohmann::json summary;
};
Cli run_cli(const std::string& tag, const std::string& scene) {
  const fs::path dir = fs::temp_directory_path() / ("splatsim_fast_" + std::to_string(::getpid()) + "_" + tag);
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::ofstream(dir / "s.toml") << scene;
  const std::string cmd = "cd '" + dir.string() + "' && timeout 120 '" + SPLATSIM_EXE +
                          "' run s.toml --out out --quiet > stdout.txt 2> stderr.txt";
  const int status = std::system(cmd.c_str());
  Cli r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.err = slurp(dir / "stderr.txt");
  if (fs::exists(dir / "out" / "summary.json")) r.summary = nlohmann::json::parse(slurp(dir / "out" / "summary.json"));
  fs::remove_all(dir);
  return r;
}

// A 5 cm ball (density 1000) in zero gravity, no ground, thrown along +x at `speed` from x0 at a
// 2 cm slab collider whose near face is at x = 1, with 2 ms steps.
std::string ball_at_slab(double x0, double speed, const std::string& rigid_extra = "") {
  std::ostringstream s;
  s << "[simulation]\nduration = 0.05\nfps = 100\nmax_dt = 2e-3\ngravity = [0, 0, 0]\n"
    << "[rigid]\nground = false\n" << rigid_extra << "\n"
    << "[[collider]]\nname = \"slab\"\nshape = \"box\"\ncenter = [1.01, 0, 0.5]\nsize = [0.02, 1, 1]\n"
    << "[[object]]\nname = \"ball\"\nsolver = \"rigid\"\nshape = \"sphere\"\ncenter = [" << x0 << ", 0, 0.5]\n"
    << "radius = 0.05\nvelocity = [" << speed << ", 0, 0]\nmaterial = { density = 1000 }\ngaussian_spacing = 0\n";
  return s.str();
}

struct RigidRun : test::SceneWorld {
  explicit RigidRun(const std::string& text) : SceneWorld(text, "fast.toml") {}
  RigidSolver& rigid() { return solver<RigidSolver>("rigid"); }
};

// A jelly cube (6 cm, fixed corotated) in a 20 cm box, at the default 30 fps.
std::string jelly(double youngs, double vz, double duration, double cell = 0.02) {
  std::ostringstream s;
  s << "[simulation]\nduration = " << duration << "\nfps = 30\n"
    << "[domain]\nmin = [0, 0, 0]\nmax = [0.2, 0.2, 0.2]\n[mpm]\ncell_size = " << cell
    << "\n[output]\nply = false\nhdf5 = false\n"
    << "[[object]]\nname = \"jelly\"\nshape = \"box\"\ncenter = [0.1, 0.1, 0.1]\nsize = [0.06, 0.06, 0.06]\n"
    << "velocity = [0, 0, " << vz << "]\n"
    << "[object.material]\nmodel = \"fixed_corotated\"\ndensity = 1000\nyoungs_modulus = " << youngs
    << "\npoisson_ratio = 0.3\n";
  return s.str();
}

struct MpmRun : test::SceneWorld {
  explicit MpmRun(const std::string& text) : SceneWorld(text, "jelly.toml") {}
  MpmSolver& mpm() { return solver<MpmSolver>("mpm"); }
  double counter(const std::string& name) {
    for (const auto& [k, v] : mpm().counters())
      if (k == name) return v;
    return std::nan("");
  }
};

// Sets particle i's x velocity on the device (a free function: nvcc rejects extended lambdas in a
// gtest body).
template <class View>
void set_vx(const View& v, int i, double value) {
  Kokkos::parallel_for(Kokkos::RangePolicy<typename View::execution_space>(i, i + 1),
                       KOKKOS_LAMBDA(int k) { v(k, 0) = value; });
}

}  // namespace

// A ball at 300 m/s travels 0.6 m per 2 ms step, thirty times the slab's thickness. With the
// speculative reach capped at 0.25 m it crossed the slab from 5 of these 12 starts (found at
// x = 15.5 m after 0.05 s); now from every phase of its last step before the slab it stops
// touching the near face (restitution 0).
TEST(FastRigid, BallAt300MetresPerSecondStopsAtA2cmSlab) {
  for (int k = 0; k < 12; ++k) {
    const double x0 = 0.1 + 0.05 * k;  // the gap before the last step takes twelve values in (0, 0.6] m
    RigidRun run(ball_at_slab(x0, 300));
    run.world->advance_to(0.05);
    const double x = run.rigid().qpos()[0], vx = run.rigid().qvel()[0];
    EXPECT_NEAR(x, 1.0 - 0.05, 1e-3) << "start " << x0 << ": the ball's centre, 5 cm before the slab's face at x = 1";
    EXPECT_LT(std::abs(vx), 1e-6) << "start " << x0;
  }
}

TEST(FastRigid, BallAt300MetresPerSecondBouncesOffA2cmSlab) {
  RigidRun run(ball_at_slab(0.33, 300, "restitution = 0.5\n"));
  run.world->advance_to(0.01);  // it reaches the slab after 2.1 ms
  EXPECT_NEAR(run.rigid().qvel()[0], -150, 1e-6 * 150);
  EXPECT_LT(run.rigid().qpos()[0], 0.95);
}

// 1e5 m/s is beyond rigid.max_speed (1e3 m/s): the initial state is refused before it is stepped
// (exit 3, frame 0 written), as is 1e300 m/s; with the bound raised, the ball that would have
// moved 100 m through the ground in its first step stops on it.
TEST(FastRigid, AbsurdSpeedIsANumericalFailureNamingTheObject) {
  const std::string scene = "[simulation]\nduration = 0.1\nfps = 30\n[output]\nhdf5 = false\n"
                            "[[object]]\nname = \"ball\"\nsolver = \"rigid\"\nshape = \"sphere\"\ncenter = [0, 0, 1]\n"
                            "radius = 0.05\nmaterial = { density = 1000 }\ngaussian_spacing = 0\nvelocity = [0, 0, ";
  for (const char* v : {"-1e5", "-1e300"}) {
    const Cli r = run_cli(std::string("absurd") + v, scene + v + "]\n");
    EXPECT_EQ(r.exit_code, 3) << r.err;
    EXPECT_NE(r.err.find("rigid object \"ball\", joint \"ball/freejoint\": speed "), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("exceeds the physical bound 1000 m/s (rigid.max_speed"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("entering the substep at t = 0 s"), std::string::npos) << r.err;
    EXPECT_EQ(r.summary["status"], "numerical_failure");
    EXPECT_EQ(r.summary["frames_written"], 1);
  }
  RigidRun run("[rigid]\nmax_speed = 2e5\n" + scene + "-1e5]\n");
  run.world->advance_to(0.1);
  EXPECT_NEAR(run.rigid().qpos()[2], 0.05, 1e-3) << "resting on the ground, not under it";
  EXPECT_LT(std::abs(run.rigid().qvel()[2]), 0.1);
}

// Largest particle speed x dt / dx: the cells a particle crossed in the last substep.
double realised_cfl(const MpmSolver& mpm, double dt) {
  auto v = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), mpm.particles().v);
  double v2 = 0;
  for (std::size_t i = 0; i < v.extent(0); ++i) v2 = std::max(v2, v(i, 0) * v(i, 0) + v(i, 1) * v(i, 1) + v(i, 2) * v(i, 2));
  return std::sqrt(v2) * dt / double(mpm.geometry().dx);
}

// A 100 m/s jelly impact on the floor at 30 fps (the default), stiff enough to take it (E = 1e7:
// rho v^2 = 1e7 Pa): it rebounds. Every substep moves a particle at most cfl (0.4) cells, energy
// never grows (MPM and the slip floor only dissipate), no particle collapses or inverts.
TEST(FastMpm, HundredMetresPerSecondImpactIsStable) {
  MpmRun run(jelly(1e7, -100, 0.05, 0.01));
  const double e0 = run.world->energy().total();
  std::vector<double> dts, cfls;
  double e_max = e0;
  while (run.world->time() < 0.05 - 1e-12) {
    dts.push_back(run.world->substep(0.05 - run.world->time()));
    cfls.push_back(realised_cfl(run.mpm(), dts.back()));
    e_max = std::max(e_max, run.world->energy().total());
  }
  EXPECT_LE(e_max, e0 * (1 + 1e-9)) << "energy grew";
  EXPECT_LE(*std::max_element(cfls.begin(), cfls.end()), 0.4 * (1 + 1e-9));
  EXPECT_EQ(run.counter("inverted_particles_max.jelly"), 0);
  EXPECT_EQ(run.counter("collapsed_particles_max.jelly"), 0);
  EXPECT_GT(run.counter("min_J.jelly"), 1e-3);
  double mz = 0, pz = 0;  // it rebounds: upward momentum
  {
    auto v = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), run.mpm().particles().v);
    auto m = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), run.mpm().particles().mass);
    for (std::size_t i = 0; i < v.extent(0); ++i) {
      mz += m(i);
      pz += m(i) * v(i, 2);
    }
  }
  EXPECT_GT(pz / mz, 1.0) << "mean vertical velocity after the impact";
  std::cout << "substeps " << dts.size() << ", max realised cfl " << *std::max_element(cfls.begin(), cfls.end())
            << ", mean vz at the end " << pz / mz << " m/s\n";
}

// E = 1e5 Pa cannot take a 100 m/s impact (rho v^2 = 100 E; fixed corotated has no volume barrier):
// the jelly is crushed flat. Whatever follows (the crushed, inverted state may blow up, by chance
// at one frame rate and not another), it is never silent: the collapse is counted and warned when
// it happens, and a numerical failure after it says so.
TEST(FastMpm, ImpactThatCrushesTheMaterialIsFlagged) {
  MpmRun run(jelly(1e5, -100, 0.05, 0.01));
  std::string failure;
  try {
    run.world->advance_to(0.05);
  } catch (const NumericalError& e) {
    failure = e.what();
  }
  EXPECT_GT(run.counter("collapsed_particles_max.jelly"), 100);
  EXPECT_LT(run.counter("first_collapsed_s.jelly"), 2e-3) << "within a millisecond of the impact at 0.7 ms";
  ASSERT_FALSE(run.mpm().warnings().empty());
  EXPECT_NE(run.mpm().warnings()[0].find("mpm object 'jelly': "), std::string::npos) << run.mpm().warnings()[0];
  if (!failure.empty()) EXPECT_NE(failure.find("had collapsed or inverted (from t = "), std::string::npos) << failure;
  std::cout << "crushed: collapsed max " << run.counter("collapsed_particles_max.jelly") << " from t = "
            << run.counter("first_collapsed_s.jelly") << " s; " << (failure.empty() ? "ran to the end" : failure) << "\n";
}

// |v| = 1e200 m/s: |v|^2 overflows to inf; the guard names the particle instead of the time step
// comparing against inf (and stable_dt is 0, never inf or NaN).
TEST(FastMpm, SpeedWhoseSquareOverflowsNamesTheParticle) {
  MpmRun run(jelly(1e5, 0, 0.1));
  set_vx(run.mpm().particles().v, 5, 1e200);
  try {
    run.world->advance_to(1.0 / 30);
    FAIL() << "no numerical failure";
  } catch (const NumericalError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("object 'jelly' (mpm), particle "), std::string::npos) << m;
    EXPECT_NE(m.find("or a speed or speed change of 1e15 m/s or more"), std::string::npos) << m;
  }
  EXPECT_EQ(run.mpm().stable_dt(0.4), 0.0);
}

// E = 1 Pa cannot hold a jelly's own weight: it collapses onto the floor. Counted per object and
// warned once per kind (object, first particle, time); the run itself goes on (exit 0).
TEST(DegenerateMpm, SoftBlockCollapseIsCountedAndWarned) {
  MpmRun run(jelly(1, 0, 0.5));
  run.world->advance_to(0.5);
  const double collapsed = run.counter("collapsed_particles_max.jelly"), inverted = run.counter("inverted_particles_max.jelly");
  const double min_J = run.counter("min_J.jelly");
  std::cout << "E = 1: inverted max " << inverted << ", collapsed max " << collapsed << ", min J " << min_J << "\n";
  EXPECT_GT(collapsed + inverted, 0);
  EXPECT_LT(min_J, 1e-3);
  std::string all;
  for (const std::string& w : run.mpm().warnings()) all += w + "\n";
  EXPECT_NE(all.find("mpm object 'jelly': "), std::string::npos) << all;
  EXPECT_NE(all.find("the first particle "), std::string::npos) << all;
  // A stiff jelly dropped from rest has none.
  MpmRun stiff(jelly(1e5, 0, 0.5));
  stiff.world->advance_to(0.5);
  EXPECT_EQ(stiff.counter("inverted_particles_max.jelly"), 0);
  EXPECT_EQ(stiff.counter("collapsed_particles_max.jelly"), 0);
  EXPECT_GT(stiff.counter("min_J.jelly"), 0.5);
  EXPECT_TRUE(stiff.mpm().warnings().empty());
}

TEST(DegenerateMpm, CollapseIsAWarningOnStderrAndInSummary) {
  const Cli r = run_cli("collapse", jelly(1, 0, 0.5));
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("splatsim: warning: mpm object 'jelly': "), std::string::npos) << r.err;
  ASSERT_TRUE(r.summary.contains("solvers")) << r.err;
  const nlohmann::json& c = r.summary["solvers"][0]["counters"];
  EXPECT_LT(c["min_J.jelly"].get<double>(), 1e-3) << c.dump();
  EXPECT_GT(c["collapsed_particles_max.jelly"].get<double>() + c["inverted_particles_max.jelly"].get<double>(), 0);
}
