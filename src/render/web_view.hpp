#pragma once
// `splatsim view RUN_DIR`: RUN_DIR/index.html, one self-contained offline page (no server, no
// network) that plays the run's ply/frame_*.ply over ply/static.ply as splats with three.js and
// @mkkellogg/gaussian-splats-3d (installed by scripts/web_viewer_setup.sh and copied in): orbit
// and zoom, play/pause, a time slider, the frame rate; beside it the run's summary.json (solvers,
// couplers, particles, wall time, a chart of the wall time per solver and coupler) and the preview
// video of `splatsim render` when there is one. The frames are embedded as base64 of the compact
// .splat layout (io/splat_format.hpp: 32 bytes a Gaussian, degree-0 colour), the summary as
// base64 of its JSON; the camera starts where `splatsim render` would put it.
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
