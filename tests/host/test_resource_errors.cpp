// Resource failures are exit code 4 with a message naming the path or the memory (issue 15): an
// output folder below a regular file; a frame whose PLY or HDF5 file cannot be written (a
// temporary that is a link to /dev/full: ENOSPC, as root too) after earlier frames were, which stay
// intact, with summary.json "failed" and a resume that then finishes; an allocation beyond a
// `ulimit -v`; and a plan beyond the free memory (a 1000^3 MPM grid) refused before allocating,
// with both numbers. The memory estimates are checked against what the solvers then allocate.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "backends/device_memory.hpp"
#include "plan/memory.hpp"
#include "support/scene_world.hpp"

namespace fs = std::filesystem;
using namespace splatsim;

namespace {

struct Cli {
  int exit_code = -1;
  std::string err, out;
};

class ResourceErrors : public testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("splatsim_resource_" + std::to_string(::getpid()) + "_" +
                                        testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  void write(const std::string& name, const std::string& text) const { std::ofstream(dir_ / name) << text; }
  static std::string slurp(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
  }
  // `prefix splatsim ARGS` in the scratch directory through bash, 60 s at most.
  Cli run(const std::string& args, const std::string& prefix = "") const {
    const std::string cmd = "cd '" + dir_.string() + "' && timeout 60 bash -c \"" + prefix + " exec '" + SPLATSIM_EXE +
                            "' " + args + "\" > stdout.txt 2> stderr.txt";
    const int status = std::system(cmd.c_str());
    Cli r;
    r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    r.err = slurp(dir_ / "stderr.txt");
    r.out = slurp(dir_ / "stdout.txt");
    return r;
  }
  fs::path dir_;
};

// A jelly cube of `size` m on an MPM grid of `cells` per axis over a 1 m domain, `frames` frames at 30 fps.
std::string jelly(int frames, int cells = 10, bool ply = true, bool hdf5 = false, double size = 0.3) {
  return "[simulation]\nduration = " + std::to_string(frames / 30.0) + "\nfps = 30\n[domain]\nmin = [0, 0, 0]\nmax = [1, 1, 1]\n"
         "[mpm]\ncell_size = " + std::to_string(1.0 / cells) + "\n[output]\nply = " + (ply ? "true" : "false") +
         "\nhdf5 = " + (hdf5 ? "true" : "false") +
         "\n[[object]]\nname = \"jelly\"\nshape = \"box\"\ncenter = [0.5, 0.5, 0.2]\nsize = [" + std::to_string(size) + ", " +
         std::to_string(size) + ", " + std::to_string(size) + "]\n"
         "[object.material]\nmodel = \"fixed_corotated\"\ndensity = 1000\nyoungs_modulus = 1e4\npoisson_ratio = 0.3\n";
}

}  // namespace

TEST_F(ResourceErrors, OutputFolderBelowARegularFileIsExit4NamingThePath) {
  write("scene.toml", jelly(2));
  write("blocker", "a regular file where the output folder's parent should be\n");
  const Cli r = run("run scene.toml --quiet --out blocker/run");
  EXPECT_EQ(r.exit_code, 4) << r.err;
  EXPECT_NE(r.err.find("blocker/run"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("cannot create the output folder"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("internal error"), std::string::npos) << r.err;
  EXPECT_TRUE(fs::is_regular_file(dir_ / "blocker"));
}

TEST_F(ResourceErrors, FrameWriteFailuresAreExit4AndKeepEarlierFrames) {
  if (!fs::exists("/dev/full")) GTEST_SKIP() << "no /dev/full";
  write("scene.toml", jelly(3, 10, true, true));
  ASSERT_EQ(run("run scene.toml --quiet --out out").exit_code, 0);
  std::string before[4];
  for (int f = 0; f <= 3; ++f) before[f] = slurp(dir_ / "out/ply" / ("frame_0000" + std::to_string(f) + ".ply"));
  ASSERT_FALSE(before[3].empty());

  // Six frames now; frame 5's PLY goes through a temporary that is /dev/full (ENOSPC).
  write("scene.toml", jelly(6, 10, true, true));
  fs::create_symlink("/dev/full", dir_ / "out/ply/frame_00005.ply.tmp");
  Cli r = run("run scene.toml --quiet --out out --resume-anyway");
  EXPECT_EQ(r.exit_code, 4) << r.err;
  EXPECT_NE(r.err.find("frame_00005.ply"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("No space left on device"), std::string::npos) << r.err;
  for (int f = 0; f <= 3; ++f)
    EXPECT_EQ(slurp(dir_ / "out/ply" / ("frame_0000" + std::to_string(f) + ".ply")), before[f]) << "frame " << f;
  EXPECT_TRUE(fs::exists(dir_ / "out/ply/frame_00004.ply"));
  EXPECT_FALSE(fs::exists(dir_ / "out/ply/frame_00005.ply"));
  EXPECT_FALSE(fs::exists(dir_ / "out/ply/frame_00005.ply.tmp"));
  nlohmann::json s = nlohmann::json::parse(slurp(dir_ / "out/summary.json"));
  EXPECT_EQ(s["status"], "failed");
  EXPECT_NE(s["error"].get<std::string>().find("frame_00005.ply"), std::string::npos) << s["error"];
  EXPECT_EQ(s["frames_written"], 5);

  // The checkpoint of frame 4 resumes; frame 6's HDF5 file is /dev/full this time.
  fs::create_symlink("/dev/full", dir_ / "out/state/frame_00006.h5.tmp");
  r = run("run scene.toml --quiet --out out --resume");
  EXPECT_EQ(r.exit_code, 4) << r.err;
  EXPECT_NE(r.err.find("frame_00006.h5"), std::string::npos) << r.err;
  EXPECT_TRUE(fs::exists(dir_ / "out/state/frame_00005.h5"));
  EXPECT_FALSE(fs::exists(dir_ / "out/state/frame_00006.h5"));
  EXPECT_EQ(nlohmann::json::parse(slurp(dir_ / "out/summary.json"))["status"], "failed");
  EXPECT_EQ(slurp(dir_ / "out/ply/frame_00000.ply"), before[0]);

  // With the disk "freed", the run finishes.
  r = run("run scene.toml --quiet --out out --resume");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(fs::exists(dir_ / "out/ply/frame_00006.ply"));
  EXPECT_TRUE(fs::exists(dir_ / "out/state/frame_00006.h5"));
  EXPECT_EQ(nlohmann::json::parse(slurp(dir_ / "out/summary.json"))["status"], "ok");
}

// A 300^3 grid (with the scatter copies of 2 threads, ~2.7 GB) in a process limited to 1.5 GB of
// address space: Kokkos' allocation fails inside the MPM solver; the plan's own check refuses it
// instead on a machine with less free memory than that. Both are exit 4, before any output.
// Under AddressSanitizer (scripts/sanitize.sh), whose shadow memory needs terabytes of address
// space, the limit is ASan's largest allocation instead (200 MB: the grid's 216 MB mass array
// is refused) of ulimit -v.
#if defined(__SANITIZE_ADDRESS__)
#define SPLATSIM_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define SPLATSIM_ASAN 1
#endif
#endif
TEST_F(ResourceErrors, AllocationFailureIsExit4) {
  write("scene.toml", jelly(2, 300, false, false, 0.02));
#ifdef SPLATSIM_ASAN
  const char* limit = "export ASAN_OPTIONS=\"$ASAN_OPTIONS:allocator_may_return_null=1:max_allocation_size_mb=200\";";
#else
  const char* limit = "ulimit -v 1500000;";
#endif
  const Cli r = run("run scene.toml --quiet --out out", limit);
  EXPECT_EQ(r.exit_code, 4) << r.err;
  const bool kokkos = r.err.find("out of memory: Kokkos failed to allocate") != std::string::npos;
  const bool planned = r.err.find("of device memory") != std::string::npos;
  EXPECT_TRUE(kokkos || planned) << r.err;
  EXPECT_FALSE(fs::exists(dir_ / "out"));
}

TEST_F(ResourceErrors, PlanBeyondTheFreeMemoryIsRefusedWithBothNumbers) {
  // 1005^3 nodes x 4 x 8 B = 32.5 GB, times 3 with the scatter copies of 2 threads.
  const DeviceMemory mem = device_memory();
  if (mem.known && mem.free > 90e9) GTEST_SKIP() << "this machine has " << mem.free << " bytes free";
  write("scene.toml", jelly(2, 1000, false, false, 0.02));
  for (const char* cmd : {"run scene.toml --quiet --out out", "plan scene.toml", "info scene.toml"}) {
    const Cli r = run(cmd);
    EXPECT_EQ(r.exit_code, 4) << cmd << ": " << r.err;
    EXPECT_NE(r.err.find("scene.toml: the plan needs about"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("grid 1005x1005x1005 nodes"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find(" GB free ("), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(dir_ / "out"));
  }
  // A scene that fits: `plan` and `info` print the estimate.
  write("small.toml", jelly(2, 20, false, false));
  for (const char* cmd : {"plan small.toml", "info small.toml"}) {
    const Cli r = run(cmd);
    EXPECT_EQ(r.exit_code, 0) << r.err;
    EXPECT_NE(r.out.find("memory: ~"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("grid 25x25x25 nodes"), std::string::npos) << r.out;
  }
  const Cli j = run("plan small.toml --json");
  ASSERT_EQ(j.exit_code, 0) << j.err;
  const nlohmann::json plan = nlohmann::json::parse(j.out);
  EXPECT_GT(plan["memory"]["estimated_bytes"].get<double>(), 25.0 * 25 * 25 * 32);
  EXPECT_TRUE(plan["memory"]["fits"].get<bool>());
}

// Each solver's estimate against what it then allocated (device_bytes, as summary.json reports).
TEST(MemoryEstimate, WithinAThirdOfWhatTheSolversAllocate) {
  const std::string text = R"([simulation]
duration = 0.1
fps = 10
[domain]
min = [0, 0, 0]
max = [1, 1, 1]
[mpm]
cell_size = 0.05
[sph]
particle_radius = 0.02
[[object]]
name = "jelly"
shape = "sphere"
center = [0.3, 0.3, 0.3]
radius = 0.15
[object.material]
model = "fixed_corotated"
density = 1000
youngs_modulus = 1e4
poisson_ratio = 0.3
[[object]]
name = "sand"
shape = "box"
center = [0.7, 0.3, 0.2]
size = [0.2, 0.3, 0.2]
[object.material]
model = "sand"
density = 1600
youngs_modulus = 1e5
poisson_ratio = 0.3
[[object]]
name = "water"
solver = "sph"
shape = "box"
center = [0.5, 0.7, 0.3]
size = [0.3, 0.2, 0.3]
[object.material]
density = 1000
[[object]]
name = "cloth"
solver = "xpbd"
shape = "grid"
center = [0.5, 0.5, 0.8]
size = [0.6, 0.6, 0]
resolution = [30, 30, 1]
[[object]]
name = "block"
solver = "xpbd"
kind = "soft_body"
shape = "box"
center = [0.5, 0.5, 0.6]
size = [0.2, 0.2, 0.1]
resolution = [9, 9, 5]
[[object]]
name = "crate"
solver = "rigid"
shape = "box"
center = [2, 2, 0.1]
size = [0.2, 0.2, 0.2]
gaussian_spacing = 0.01
[object.material]
density = 500
[[object]]
name = "arm"
solver = "rigid"
robot = ")" + std::string(SPLATSIM_SHARED_DIR) + R"(/data/robots/pybullet_kuka_iiwa/model.urdf"
gaussian_spacing = 0.01
)";
  test::SceneWorld w(text);
  w.world->substep(1e-4);  // what the first substep allocates too (cell lists, re-sort arrays)
  const PlanMemory& est = w.world->memory_estimate();
  ASSERT_EQ(est.solvers.size(), 4u);
  for (const PlanMemory::Entry& e : est.solvers) {
    const Solver* s = w.world->find(e.solver);
    ASSERT_TRUE(s && e.estimated) << e.solver;
    const double ratio = double(e.estimate.bytes) / double(s->device_bytes());
    std::printf("%s: estimated %zu B (%s), allocated %zu B for %zu particles: ratio %.3f\n", e.solver.c_str(),
                e.estimate.bytes, e.estimate.detail.c_str(), s->device_bytes(), s->particle_count(), ratio);
    EXPECT_GT(ratio, 0.75) << e.solver;
    EXPECT_LT(ratio, 1.33) << e.solver;
  }
}
