// `splatsim run BAD.toml --out DIR`: exit code 2, "splatsim: error: <file>:<line>: <key>: ..."
// on stderr, and no output directory.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace fs = std::filesystem;

namespace {

std::string fixture(const std::string& name) {
  return std::string(SPLATSIM_SOURCE_DIR) + "/tests/host/data/bad_scenes/" + name + ".toml";
}

std::string quoted(const std::string& s) { return "'" + s + "'"; }

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

struct CliResult {
  int exit_code = -1;
  std::string err;
  bool out_exists = true;
};

// Runs the CLI (`run`, or `plan`) on `scene` in a fresh temporary directory and removes it afterwards.
CliResult run_cli(const std::string& scene, const std::string& command = "run") {
  const auto* info = testing::UnitTest::GetInstance()->current_test_info();
  const fs::path tmp = fs::temp_directory_path() /
                       ("splatsim_cli_bad_" + std::to_string(::getpid()) + "_" + info->name());
  fs::remove_all(tmp);
  fs::create_directories(tmp);
  const fs::path out = tmp / "out";
  const std::string cmd = quoted(SPLATSIM_EXE) + " " + command + " " + quoted(scene) +
                          (command == "run" ? " --out " + quoted(out.string()) : std::string()) + " > " + quoted((tmp / "stdout.txt").string()) +
                          " 2> " + quoted((tmp / "stderr.txt").string());
  const int status = std::system(cmd.c_str());
  CliResult r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.err = slurp(tmp / "stderr.txt");
  r.out_exists = fs::exists(out);
  fs::remove_all(tmp);
  return r;
}

void expect_rejected(const std::string& scene, int line, const std::string& key, const std::string& command = "run") {
  const CliResult r = run_cli(scene, command);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  const std::string where = "splatsim: error: " + scene + ":" + std::to_string(line) + ":";
  EXPECT_NE(r.err.find(where), std::string::npos) << "stderr: " << r.err << "\nwanted: " << where;
  EXPECT_NE(r.err.find(key), std::string::npos) << "stderr: " << r.err << "\nwanted key: " << key;
  EXPECT_FALSE(r.out_exists) << "an output directory was created for bad input";
}

}  // namespace

TEST(CliBadInput, UnknownKey) { expect_rejected(fixture("unknown_key"), 11, "object[0].colour"); }

TEST(CliBadInput, WrongType) { expect_rejected(fixture("wrong_type"), 3, "simulation.fps"); }

TEST(CliBadInput, PoissonRatioHalf) {
  expect_rejected(fixture("poisson_half"), 15, "object[0].material.poisson_ratio");
}

TEST(CliBadInput, ObjectOutsideDomain) {
  expect_rejected(fixture("outside_domain"), 9, "object[0].center");
}

TEST(CliBadInput, DuplicateName) { expect_rejected(fixture("duplicate_name"), 18, "object[1].name"); }

TEST(CliBadInput, MissingRequiredKey) { expect_rejected(fixture("missing_name"), 6, "object[0].name"); }

TEST(CliBadInput, MalformedToml) { expect_rejected(fixture("malformed"), 4, "invalid TOML"); }

TEST(CliBadInput, MissingFile) {
  expect_rejected(fixture("does_not_exist"), 0, "cannot open scene file");
}

TEST(CliBadInput, RigidUnknownJoint) {
  expect_rejected(fixture("rigid_unknown_joint"), 9, "object[0].initial.elbow: no hinge or slide joint named \"elbow\"");
}
TEST(CliBadInput, RigidMissingRobotFile) { expect_rejected(fixture("rigid_missing_robot"), 5, "object[0].robot"); }
TEST(CliBadInput, RigidMeshWithoutVolume) { expect_rejected(fixture("rigid_open_mesh"), 2, "encloses no positive volume"); }
TEST(CliBadInput, RigidMjcfWithoutWorldbody) {
  expect_rejected(fixture("rigid_no_worldbody"), 5, "no_worldbody.xml: no <worldbody>");
}

// `plan` rejects what `run` rejects, with the same file, line and key (it loads the robot
// files and prepares every planned solver's inputs, then discards them).
TEST(CliBadInput, PlanRejectsWhatRunRejects) {
  expect_rejected(fixture("rigid_missing_robot"), 5, "object[0].robot", "plan");
  expect_rejected(fixture("rigid_no_worldbody"), 5, "no <worldbody>", "plan");
  expect_rejected(fixture("rigid_unknown_joint"), 9, "object[0].initial.elbow: no hinge or slide joint named \"elbow\"", "plan");
  expect_rejected(fixture("rigid_open_mesh"), 2, "encloses no positive volume", "plan");
  expect_rejected(fixture("unknown_key"), 11, "object[0].colour", "plan");
}
