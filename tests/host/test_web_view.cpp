// `splatsim view RUN_DIR` writes one self-contained page that plays the run in a browser: opened
// from file:// in headless Chromium (software WebGL) through scripts/web_view_check.mjs, it must
// show both frames of a two-frame run one after the other and cover part of its canvas. Skipped
// with a message when Chromium, Node's WebSocket or the JavaScript libraries are missing, unless
// the environment variable CI is set: then that is a failure.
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

// Missing tools: a skip with the reason, or a failure under CI.
#define SKIP_OR_FAIL(why)                                                                  \
  do {                                                                                     \
    if (std::getenv("CI")) FAIL() << (why) << " (CI is set, so this is a failure)";        \
    GTEST_SKIP() << (why);                                                                 \
  } while (0)
}  // namespace

TEST(WebView, HeadlessChromiumPlaysBothFrames) {
  if (run("command -v chromium > /dev/null 2>&1") != 0) SKIP_OR_FAIL("chromium is not installed (apt-get install chromium)");
  if (run("node --experimental-websocket -e 'process.exit(typeof WebSocket === \"function\" ? 0 : 1)' > /dev/null 2>&1") != 0)
    SKIP_OR_FAIL("node with --experimental-websocket (Node >= 20.10) is missing");
  if (!fs::exists(library_dir() / "node_modules/three/build/three.cjs"))
    SKIP_OR_FAIL("three.js / gaussian-splats-3d not installed (scripts/web_viewer_setup.sh)");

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
  EXPECT_NE(out.find("\"frames_shown\":2"), std::string::npos) << out;
  const auto c = out.find("\"coverage\":");
  ASSERT_NE(c, std::string::npos) << out;
  const double coverage = std::atof(out.c_str() + c + 11);
  EXPECT_GT(coverage, 0.02) << "the canvas stayed (nearly) black: " << out;
  EXPECT_LT(coverage, 0.9) << out;
  fs::remove_all(dir);
}
