#pragma once
// `splatsim view RUN_DIR`: RUN_DIR/index.html, one self-contained offline page (no server, no
// network) that plays the run's ply/frame_*.ply over ply/static.ply as splats with three.js and
// @mkkellogg/gaussian-splats-3d (installed by scripts/web_viewer_setup.sh and copied in). The
// .ply files are embedded as base64; the camera starts where `splatsim render` would put it.
#include <string>

namespace splatsim {

struct WebViewOptions {
  std::string run_dir;
  std::string scene_path;   // as for render: empty = summary.json's scene
  std::string library_dir;  // empty: $SPLATSIM_DEPS/npm/web-viewer, else ~/.cache/splatsim/npm/web-viewer
};

struct WebViewResult {
  std::string page;
  int frames = 0;
  double fps = 30;
  std::size_t bytes = 0;
};

// Throws InputError for a folder without frames or when the libraries are not installed.
WebViewResult write_web_view(const WebViewOptions& options);

}  // namespace splatsim
