// Hostile input that used to crash or hang, each now a named error with exit 2 and no output
// (issue 15): an MJCF that includes itself through another file, a URDF joint from a link to
// itself, a mesh .ply whose header never ends, absurd physics whose stable time step is below the
// floor (1e-8 of a frame), a max_dt below it; and a duration that is not a whole number of
// frames simulates exactly that duration.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

namespace fs = std::filesystem;

namespace {

struct Cli {
  int exit_code = -1;
  std::string err, out;
  fs::path dir;  // the test's scratch directory (removed by the fixture)
};

class Hardening : public testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("splatsim_hardening_" + std::to_string(::getpid()) + "_" +
            testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  void write(const std::string& name, const std::string& text) const { std::ofstream(dir_ / name) << text; }
  static std::string slurp(const fs::path& p) {
    std::ifstream in(p);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
  }
  // `splatsim ARGS` in the scratch directory, 60 s at most (a hang fails the test, not CI).
  Cli run(const std::string& args) const {
    const std::string cmd = "cd '" + dir_.string() + "' && timeout 60 '" + SPLATSIM_EXE + "' " + args +
                            " > stdout.txt 2> stderr.txt";
    const int status = std::system(cmd.c_str());
    Cli r;
    r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    r.err = slurp(dir_ / "stderr.txt");
    r.out = slurp(dir_ / "stdout.txt");
    r.dir = dir_;
    return r;
  }
  fs::path dir_;
};

const char* kInertial = "<inertial><mass value=\"1\"/><inertia ixx=\"1\" iyy=\"1\" izz=\"1\" ixy=\"0\" ixz=\"0\" iyz=\"0\"/></inertial>";
const char* kJointLimits = "<axis xyz=\"0 0 1\"/><limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/>";

std::string jelly_scene(const std::string& max_dt, const std::string& density, const std::string& youngs,
                        const std::string& duration = "0.1") {
  return "[simulation]\nduration = " + duration + "\nfps = 30\nmax_dt = " + max_dt +
         "\n[domain]\nmin = [0, 0, 0]\nmax = [0.2, 0.2, 0.2]\n[mpm]\ncell_size = 0.02\n[output]\nply = false\n"
         "[[object]]\nname = \"jelly\"\nshape = \"box\"\ncenter = [0.1, 0.1, 0.05]\nsize = [0.06, 0.06, 0.06]\n"
         "[object.material]\nmodel = \"fixed_corotated\"\ndensity = " + density + "\nyoungs_modulus = " + youngs +
         "\npoisson_ratio = 0.3\n";
}

}  // namespace

TEST_F(Hardening, MjcfIncludeCycleIsNamed) {
  write("a.xml", "<mujoco>\n  <include file=\"b.xml\"/>\n  <worldbody/>\n</mujoco>\n");
  write("b.xml", "<mujoco>\n  <include file=\"a.xml\"/>\n</mujoco>\n");
  write("self.xml", "<mujoco>\n  <include file=\"self.xml\"/>\n</mujoco>\n");
  for (const char* f : {"a.xml", "self.xml"}) {
    const Cli r = run(std::string("info ") + f);
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_NE(r.err.find("include cycle"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find(f), std::string::npos) << r.err;
  }
  const Cli r = run("info a.xml");
  EXPECT_NE(r.err.find("a.xml -> "), std::string::npos) << r.err;  // the chain
  EXPECT_NE(r.err.find("b.xml -> "), std::string::npos) << r.err;
}

TEST_F(Hardening, UrdfJointFromALinkToItselfIsNamed) {
  write("self.urdf", std::string("<robot name=\"r\">\n<link name=\"a\">") + kInertial + "</link>\n<link name=\"b\">" +
                         kInertial + "</link>\n<joint name=\"j1\" type=\"revolute\"><parent link=\"a\"/><child link=\"b\"/>" +
                         kJointLimits + "</joint>\n<joint name=\"j2\" type=\"revolute\"><parent link=\"b\"/><child link=\"b\"/>" +
                         kJointLimits + "</joint>\n</robot>\n");
  write("robot.toml", "[simulation]\nduration = 0.1\n[[object]]\nname = \"r\"\nsolver = \"rigid\"\nrobot = \"self.urdf\"\n");
  for (const char* args : {"info self.urdf", "run robot.toml --out out"}) {
    const Cli r = run(args);
    EXPECT_EQ(r.exit_code, 2) << args << ": " << r.err;
    EXPECT_NE(r.err.find("joint 'j2' has link 'b' as both parent and child"), std::string::npos) << r.err;
  }
  EXPECT_FALSE(fs::exists(dir_ / "out"));
}

TEST_F(Hardening, PlyMeshWithoutEndHeaderIsRefusedNotLoopedOn) {
  write("open.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                    "0 0 0\n1 0 0\n0 1 0\n");
  write("mesh.toml", "[simulation]\nduration = 0.1\n[[object]]\nname = \"m\"\nsolver = \"rigid\"\nshape = \"mesh\"\ncenter = [0, 0, 0.5]\n"
                     "file = \"open.ply\"\nmaterial = { density = 1000 }\n");
  for (const char* args : {"info open.ply", "run mesh.toml --out out"}) {
    const Cli r = run(args);
    EXPECT_EQ(r.exit_code, 2) << args << ": " << r.err;
    EXPECT_NE(r.err.find("open.ply: PLY header has no end_header line"), std::string::npos) << r.err;
  }
  EXPECT_FALSE(fs::exists(dir_ / "out"));
}

// Density 1e-300 or E = 1e300 make the wave-speed step ~1e-150 s: refused before any output,
// naming the solver that sets it. max_dt below the floor is a scene-key error.
TEST_F(Hardening, TimeStepBelowTheFloorIsRefusedUpFront) {
  for (const auto& [density, youngs] : {std::pair<const char*, const char*>{"1e-300", "1e5"}, {"1000", "1e300"}}) {
    write("t.toml", jelly_scene("1e-3", density, youngs));
    const Cli r = run("run t.toml --out out");
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_NE(r.err.find("the first stable time step"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("set by solver 'mpm'"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(dir_ / "out"));
  }
  write("t.toml", jelly_scene("1e-300", "1000", "1e5"));
  const Cli r = run("run t.toml --out out");
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("t.toml:4:"), std::string::npos) << r.err;  // file:line of the key
  EXPECT_NE(r.err.find("simulation.max_dt"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir_ / "out"));
}

// 0.05 s at 30 fps is 1.5 frames: two frames, the second ending at 0.05 s, not a rounded 0.0667 s.
TEST_F(Hardening, DurationThatIsNotWholeFramesIsSimulatedExactly) {
  write("t.toml", jelly_scene("1e-3", "1000", "1e5", "0.05"));
  const Cli r = run("run t.toml --out out");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(slurp(dir_ / "out" / "summary.json"));
  EXPECT_DOUBLE_EQ(j["simulated_seconds"].get<double>(), 0.05);
  EXPECT_EQ(j["frames_written"].get<int>(), 3);  // frames 0, 1 and the short 2
  write("t.toml", jelly_scene("1e-3", "1000", "1e5", "0.01"));  // a third of a frame: one short frame
  const Cli r2 = run("run t.toml --out out2");
  ASSERT_EQ(r2.exit_code, 0) << r2.err;
  EXPECT_DOUBLE_EQ(nlohmann::json::parse(slurp(dir_ / "out2" / "summary.json"))["simulated_seconds"].get<double>(), 0.01);
}

TEST_F(Hardening, MoreThan1e8FramesIsRefused) {
  write("t.toml", jelly_scene("1e-3", "1000", "1e5", "1e8"));  // 3e9 frames at 30 fps
  const Cli r = run("run t.toml --out out");
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("frames: more than the 1e8"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir_ / "out"));
}

// A 50 m sphere at gaussian_spacing 1e-4 m would need 3e12 surfels: the count overflowed an int
// and the body was exported with none; now a named error. The 200 m domain of this rigid-only
// scene is fine: the MPM grid bound (4 to 1024 cells per axis) applies only to scenes with MPM
// objects (and SPH's to scenes with SPH objects).
TEST_F(Hardening, SurfelCountOverflowIsNamedAndRigidOnlyScenesHaveNoMpmGridBound) {
  const std::string scene = "[simulation]\nduration = 0.05\n[domain]\nmin = [-100, -100, -100]\nmax = [100, 100, 100]\n"
                            "[output]\nhdf5 = false\n[[object]]\nname = \"s\"\nsolver = \"rigid\"\nshape = \"sphere\"\n"
                            "center = [0, 0, 60]\nradius = 50\nmaterial = { density = 1000 }\ngaussian_spacing = ";
  write("big.toml", scene + "1e-4\n");
  const Cli r = run("run big.toml --out out");
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("object[0].gaussian_spacing: object 's': 3.14e+12 surface Gaussians"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir_ / "out"));
  write("big.toml", scene + "1\n");
  const Cli ok = run("run big.toml --out out");
  EXPECT_EQ(ok.exit_code, 0) << ok.err;
}
