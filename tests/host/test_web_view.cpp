// `splatsim view RUN_DIR` writes one self-contained page that plays the run in a browser: opened
// from file:// in headless Chromium (software WebGL) through scripts/web_view_check.mjs, it must
// show both frames of a two-frame run one after the other and cover part of its canvas. Skipped
// with a message only when Chromium is not installed, and a failure even then when the
// environment variable CI is set. Node >= 20.10 (its WebSocket) and the JavaScript libraries of
// scripts/web_viewer_setup.sh (run by scripts/setup.sh) are required.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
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
  ASSERT_EQ(run("node --experimental-websocket -e 'process.exit(typeof WebSocket === \"function\" ? 0 : 1)' > /dev/null 2>&1"), 0)
      << "the check needs node >= 20.10 (--experimental-websocket)";
  ASSERT_TRUE(fs::exists(library_dir() / "node_modules/three/build/three.cjs"))
      << "three.js / gaussian-splats-3d are not installed: run scripts/web_viewer_setup.sh";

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

  ASSERT_EQ(run(std::string(SPLATSIM_EXE) + " view " + dir.string() + " > /dev/null"), 0);
  const fs::path page = dir / "index.html";
  ASSERT_TRUE(fs::exists(page));

  const std::string out = capture("node --experimental-websocket " + std::string(SPLATSIM_SOURCE_DIR) +
                                  "/scripts/web_view_check.mjs \"$(command -v chromium)\" " + page.string() + " 2 60");
  std::printf("web view: %s", out.c_str());
  const auto f = out.find("\"frames_shown\":");
  ASSERT_NE(f, std::string::npos) << out;
  EXPECT_GE(std::atoi(out.c_str() + f + 15), 2) << "the page did not play on to the second frame: " << out;
  const auto c = out.find("\"coverage\":");
  ASSERT_NE(c, std::string::npos) << out;
  const double coverage = std::atof(out.c_str() + c + 11);
  EXPECT_GT(coverage, 0.02) << "the canvas stayed (nearly) black: " << out;
  EXPECT_LT(coverage, 0.9) << out;
  fs::remove_all(dir);
}
