// `splatsim view RUN_DIR` writes one self-contained page that plays the run in a browser: opened
// from file:// in headless Chromium (software WebGL) through scripts/web_view_check.mjs, it must
// play on to the second frame of a two-frame run by itself, stay put when paused, draw the splat
// (non-black pixels above 2 %), show the object where it moved when the time slider seeks frame 1
// (the frame-1 snapshot differs from frame 0 and its centroid moved), and list the run's summary.
// Skipped with a message only when Chromium is not installed, and a failure even then when the
// environment variable CI is set. Needs node and the JavaScript of scripts/web_viewer_setup.sh
// (run by scripts/setup.sh).
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "io/gaussian_cloud.hpp"
#include "io/ply_gaussians.hpp"

namespace fs = std::filesystem;
using namespace splatsim;

namespace {
int run(const std::string& cmd) {
  const int status = std::system(cmd.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::string capture(const std::string& cmd) {
  std::string out;
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return out;
  std::array<char, 4096> buf;
  while (fgets(buf.data(), buf.size(), p)) out += buf.data();
  pclose(p);
  return out;
}

fs::path library_dir() {
  if (const char* d = std::getenv("SPLATSIM_DEPS")) return fs::path(d) / "npm" / "web-viewer";
  const char* home = std::getenv("HOME");
  return fs::path(home ? home : ".") / ".cache" / "splatsim" / "npm" / "web-viewer";
}

}  // namespace

TEST(WebView, HeadlessChromiumPlaysBothFrames) {
  if (run("command -v chromium > /dev/null 2>&1") != 0) {
    if (std::getenv("CI")) FAIL() << "chromium is not installed and CI is set (scripts/setup.sh installs it)";
    GTEST_SKIP() << "chromium is not installed (apt-get install chromium): the page is not checked";
  }
  ASSERT_EQ(run("command -v node > /dev/null 2>&1"), 0) << "the check needs node (scripts/setup.sh installs it)";
  ASSERT_TRUE(fs::exists(library_dir() / "node_modules/three/build/three.cjs") &&
              fs::exists(library_dir() / "node_modules/ws/wrapper.mjs"))
      << "three.js / gaussian-splats-3d / ws are not installed: run scripts/web_viewer_setup.sh";

  // Two frames: every 4th Gaussian of the donut, then the same moved 5 cm along x.
  const GaussianCloud donut = read_gaussian_ply(std::string(SPLATSIM_SHARED_DIR) + "/data/gs/gshairlod_donut_fused.ply");
  std::vector<std::uint32_t> every4;
  for (std::uint32_t g = 0; g < donut.count; g += 4) every4.push_back(g);
  GaussianCloud a = donut.subset(every4), b = a;
  for (std::size_t g = 0; g < b.count; ++g) b.xyz[3 * g] += 0.05f;
  const fs::path dir = fs::temp_directory_path() / ("splatsim_web_view_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir / "ply");
  write_gaussian_ply((dir / "ply" / "frame_00000.ply").string(), a);
  write_gaussian_ply((dir / "ply" / "frame_00001.ply").string(), b);

  {  // the summary a run writes, in its keys (what the page's panel and chart read)
    std::ofstream summary(dir / "summary.json");
    summary << R"({"backend": "OpenMP", "precision": "double", "scene": "scenes/demo_probe.toml", "status": "ok",
      "particles": 11297, "frames_written": 2, "substeps": 40, "simulated_seconds": 0.0333, "wall_seconds": 1.25,
      "solvers": [{"name": "mpm", "particles": 11297, "device_bytes": 4194304, "seconds": 0.75}],
      "couplers": [{"mechanism": "sdf_impulse", "pair": "mpm-rigid", "slot": "after_predict", "seconds": 0.125}]})";
  }
  ASSERT_EQ(run(std::string(SPLATSIM_EXE) + " view " + dir.string() + " > /dev/null"), 0);
  const fs::path page = dir / "index.html";
  ASSERT_TRUE(fs::exists(page));

  const std::string out = capture("node " + std::string(SPLATSIM_SOURCE_DIR) +
                                  "/scripts/web_view_check.mjs \"$(command -v chromium)\" " + page.string() + " 2 60");
  std::printf("web view: %s", out.c_str());
  auto number = [&](const std::string& key) {
    const auto at = out.find("\"" + key + "\":");
    EXPECT_NE(at, std::string::npos) << key << " missing: " << out;
    return at == std::string::npos ? -1.0 : std::atof(out.c_str() + at + key.size() + 3);
  };
  EXPECT_GE(number("frames_shown"), 2) << "the page did not play on to the second frame: " << out;
  EXPECT_NE(out.find("\"paused_held\":true"), std::string::npos) << "paused, the page moved on: " << out;
  EXPECT_EQ(number("frame_after_seek"), 1) << out;
  for (const char* k : {"coverage_0", "coverage_1"}) {
    EXPECT_GT(number(k), 0.02) << "the canvas stayed (nearly) black: " << out;
    EXPECT_LT(number(k), 0.9) << out;
  }
  // Frame 1 is frame 0 moved 5 cm: the masks differ and the centroid moves.
  EXPECT_GT(number("changed"), 0.002) << "frame 1 looks like frame 0: " << out;
  const double sx = number("shift_x"), sy = number("shift_y");
  EXPECT_GT(std::sqrt(sx * sx + sy * sy), 0.5) << "the object did not move on screen: " << out;
  for (const char* text : {"scenes/demo_probe.toml", "11,297", "sdf_impulse", "1.25"})
    EXPECT_NE(out.find(text), std::string::npos) << "summary panel lacks " << text << ": " << out;
  fs::remove_all(dir);
}
