// Checkpoint and resume (`splatsim run --resume`): a run killed (kill -9) or stopped (SIGTERM)
// mid-way and resumed writes every later frame exactly as an uninterrupted run does (PLY byte
// for byte, HDF5 state by data); a changed scene is refused; an output folder holding a run is
// refused unless --overwrite, which removes the old run's frames.
#include <gtest/gtest.h>
#include <hdf5.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace fs = std::filesystem;

namespace {
// A ball dropped on a jelly and a crate tumbling onto the ground: MPM, rigid bodies (with the
// contact solver's warm start) and their coupler all carry state across frames.
const char* kScene = R"(
[simulation]
duration = 0.5
fps = 30
max_dt = 1e-3
gravity = [0, 0, -9.81]
[domain]
min = [0, 0, 0]
max = [0.6, 0.6, 0.6]
boundary = "friction"
friction = 0.5
[mpm]
cell_size = 0.025
[rigid]
ground = true
[[object]]
name = "jelly"
solver = "mpm"
shape = "box"
center = [0.3, 0.3, 0.1]
size = [0.3, 0.3, 0.15]
[object.material]
density = 1000
youngs_modulus = 3e4
poisson_ratio = 0.3
damping = 2
[[object]]
name = "ball"
solver = "rigid"
shape = "sphere"
center = [0.33, 0.3, 0.32]
radius = 0.06
angular_velocity = [0, 3, 0]
material = { density = 800 }
[[object]]
name = "crate"
solver = "rigid"
shape = "box"
center = [0.08, 0.08, 0.09]
size = [0.1, 0.1, 0.1]
rotation = [10, 20, 0]
material = { density = 500 }
)";

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

struct Dir {
  fs::path path;
  explicit Dir(const std::string& name, const char* scene = kScene)
      : path(fs::temp_directory_path() / (name + "_" + std::to_string(::getpid()))) {
    fs::remove_all(path);
    fs::create_directories(path);
    std::ofstream(path / "scene.toml") << scene;
  }
  ~Dir() { fs::remove_all(path); }
};

// Starts `splatsim run` (2 threads) in the background; returns its pid.
pid_t start(const Dir& d, const std::string& flags) {
  const pid_t pid = fork();
  if (pid == 0) {
    const std::string cmd = "cd '" + d.path.string() + "' && OMP_NUM_THREADS=2 OMP_PROC_BIND=false exec '" +
                            SPLATSIM_EXE + "' run scene.toml --out out --quiet " + flags + " > log.txt 2>&1";
    execl("/bin/sh", "sh", "-c", cmd.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  return pid;
}
int wait_exit(pid_t pid) {
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}
int run(const Dir& d, const std::string& flags = "") { return wait_exit(start(d, flags)); }

// Waits until the run's summary says it has checkpointed at least `frames` frames, then signals it.
// Returns false when the run ended before (a machine too fast to catch it mid-way).
bool interrupt_after(const Dir& d, pid_t pid, int frames, int sig) {
  const fs::path summary = d.path / "out" / "summary.json";
  for (int i = 0; i < 60000; ++i) {
    const std::string s = slurp(summary);
    if (s.find("\"status\": \"running\"") != std::string::npos) {
      const auto at = s.find("\"frames_written\": ");
      if (at != std::string::npos && std::atoi(s.c_str() + at + 18) >= frames + 1) {
        kill(pid, sig);
        return true;
      }
    } else if (!s.empty()) {
      return false;  // finished
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return false;
}

// Every value of /objects/<name>/x and v in a state file.
std::vector<double> state_data(const fs::path& file) {
  std::vector<double> out;
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (f < 0) return out;
  for (const char* obj : {"jelly", "ball", "crate", "water", "cloth"})
    for (const char* field : {"x", "v"}) {
      const std::string path = std::string("/objects/") + obj + "/" + field;
      if (H5Lexists(f, ("/objects/" + std::string(obj)).c_str(), H5P_DEFAULT) <= 0) continue;
      const hid_t ds = H5Dopen2(f, path.c_str(), H5P_DEFAULT);
      if (ds < 0) continue;
      const hid_t sp = H5Dget_space(ds);
      const hssize_t n = H5Sget_simple_extent_npoints(sp);
      std::vector<double> v(static_cast<size_t>(n));
      H5Dread(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
      out.insert(out.end(), v.begin(), v.end());
      H5Sclose(sp);
      H5Dclose(ds);
    }
  H5Fclose(f);
  return out;
}

// Frames 0..last of two runs are identical: PLY bytes and HDF5 data.
void expect_same_frames(const fs::path& a, const fs::path& b, int last = 15) {
  for (int f = 0; f <= last; ++f) {
    char name[32];
    std::snprintf(name, sizeof name, "frame_%05d", f);
    const std::string pa = slurp(a / "ply" / (std::string(name) + ".ply")), pb = slurp(b / "ply" / (std::string(name) + ".ply"));
    ASSERT_FALSE(pa.empty()) << name;
    EXPECT_TRUE(pa == pb) << name << ".ply differs";
    const std::vector<double> sa = state_data(a / "state" / (std::string(name) + ".h5")),
                              sb = state_data(b / "state" / (std::string(name) + ".h5"));
    ASSERT_FALSE(sa.empty()) << name;
    EXPECT_TRUE(sa == sb) << name << ".h5 differs";
  }
  EXPECT_EQ(slurp(a / "state.xdmf"), slurp(b / "state.xdmf"));
}
}  // namespace

TEST(CheckpointResume, KilledRunResumesBitIdentically) {
  Dir straight("splatsim_ckpt_straight"), killed("splatsim_ckpt_killed");
  ASSERT_EQ(run(straight), 0) << slurp(straight.path / "log.txt");
  const pid_t pid = start(killed, "");
  const bool caught = interrupt_after(killed, pid, 5, SIGKILL);
  wait_exit(pid);
  if (caught) EXPECT_NE(slurp(killed.path / "out" / "summary.json").find("\"status\": \"running\""), std::string::npos);
  ASSERT_EQ(run(killed, "--resume"), 0) << slurp(killed.path / "log.txt");
  expect_same_frames(straight.path / "out", killed.path / "out");
  EXPECT_NE(slurp(killed.path / "out" / "summary.json").find("\"status\": \"ok\""), std::string::npos);
  if (!caught) GTEST_SKIP() << "the run finished before it could be killed mid-way";
}

TEST(CheckpointResume, SigtermFinishesTheFrameAndResumes) {
  Dir straight("splatsim_ckpt_straight2"), stopped("splatsim_ckpt_term");
  ASSERT_EQ(run(straight), 0);
  const pid_t pid = start(stopped, "");
  const bool caught = interrupt_after(stopped, pid, 3, SIGTERM);
  const int code = wait_exit(pid);
  if (caught) {
    EXPECT_EQ(code, 128 + SIGTERM) << slurp(stopped.path / "log.txt");
    EXPECT_NE(slurp(stopped.path / "out" / "summary.json").find("\"status\": \"interrupted\""), std::string::npos);
  }
  ASSERT_EQ(run(stopped, "--resume"), 0) << slurp(stopped.path / "log.txt");
  expect_same_frames(straight.path / "out", stopped.path / "out");
}

TEST(CheckpointResume, ChangedSceneIsRefusedUnlessAnyway) {
  Dir d("splatsim_ckpt_changed");
  ASSERT_EQ(run(d), 0);
  std::ofstream(d.path / "scene.toml", std::ios::app) << "# edited\n";
  EXPECT_EQ(run(d, "--resume"), 2);
  EXPECT_NE(slurp(d.path / "log.txt").find("changed since the checkpoint"), std::string::npos) << slurp(d.path / "log.txt");
  EXPECT_EQ(run(d, "--resume-anyway"), 0) << slurp(d.path / "log.txt");
}

TEST(CheckpointResume, FolderHoldingARunNeedsOverwrite) {
  Dir d("splatsim_ckpt_folder");
  ASSERT_EQ(run(d), 0);
  EXPECT_EQ(run(d), 2);
  EXPECT_NE(slurp(d.path / "log.txt").find("holds another run"), std::string::npos) << slurp(d.path / "log.txt");
  // A shorter run with --overwrite leaves none of the longer run's frames.
  std::string text = kScene;
  text.replace(text.find("duration = 0.5"), 14, "duration = 0.2");
  std::ofstream(d.path / "scene.toml") << text;
  EXPECT_EQ(run(d, "--overwrite"), 0) << slurp(d.path / "log.txt");
  EXPECT_TRUE(fs::exists(d.path / "out/ply/frame_00006.ply"));
  EXPECT_FALSE(fs::exists(d.path / "out/ply/frame_00007.ply"));
  EXPECT_FALSE(fs::exists(d.path / "out/state/frame_00015.h5"));
  // Resuming a folder without a checkpoint is bad input too.
  Dir empty("splatsim_ckpt_none");
  EXPECT_EQ(run(empty, "--resume"), 2);
}

namespace {
// An SPH block breaking and an XPBD cloth falling onto a sphere collider (two solvers, no coupler).
const char* kFluidAndCloth = R"(
[simulation]
duration = 0.3
fps = 30
max_dt = 1e-3
cfl = 0.25
gravity = [0, 0, -9.81]
[domain]
min = [0, 0, 0]
max = [0.4, 0.2, 0.3]
boundary = "slip"
[sph]
particle_radius = 0.01
[[collider]]
name = "ball"
shape = "sphere"
center = [0.3, 0.1, 0.05]
radius = 0.05
[[object]]
name = "water"
solver = "sph"
shape = "box"
center = [0.06, 0.1, 0.08]
size = [0.12, 0.2, 0.16]
[object.material]
density = 1000
viscosity = 1e-3
[[object]]
name = "cloth"
solver = "xpbd"
shape = "grid"
center = [0.3, 0.1, 0.15]
size = [0.16, 0.16, 0]
resolution = [17, 17, 1]
density = 0.15
stretch_compliance = 1e-7
bending_compliance = 0.05
thickness = 0.003
)";
}  // namespace

TEST(CheckpointResume, SphAndXpbdResumeBitIdentically) {
  Dir straight("splatsim_ckpt_fluid", kFluidAndCloth), stopped("splatsim_ckpt_fluid_term", kFluidAndCloth);
  ASSERT_EQ(run(straight), 0) << slurp(straight.path / "log.txt");
  const pid_t pid = start(stopped, "");
  const bool caught = interrupt_after(stopped, pid, 3, SIGTERM);
  const int code = wait_exit(pid);
  if (caught) EXPECT_EQ(code, 128 + SIGTERM) << slurp(stopped.path / "log.txt");
  ASSERT_EQ(run(stopped, "--resume"), 0) << slurp(stopped.path / "log.txt");
  expect_same_frames(straight.path / "out", stopped.path / "out", 9);
  if (!caught) GTEST_SKIP() << "the run finished before it could be stopped mid-way";
}

