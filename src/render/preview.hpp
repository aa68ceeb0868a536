#pragma once
// `splatsim render RUN_DIR`: every ply/frame_*.ply of a run (with ply/static.ply, the background,
// when present) rasterized to RUN_DIR/preview/frame_*.png, and RUN_DIR/preview/preview.mp4 when
// the ffmpeg program is on PATH. `splatsim render SPLAT.ply`: one trained splat, into
// SPLAT_preview/ beside it. `--orbit N`: N views of the first frame, the camera turned once about
// its up axis through the look-at point.
#include <iosfwd>
#include <string>

#include "render/camera.hpp"

namespace splatsim {

struct PreviewOptions {
  std::string run_dir;       // a run's output folder, or one .ply splat
  std::string out_dir;       // empty: RUN_DIR/preview, or SPLAT_preview/ beside a .ply
  int orbit = 0;             // > 0: that many views turning about the first frame
  std::string scene_path;   // empty: summary.json's "scene" (if it still loads; else defaults)
  std::string camera;       // --camera "px,py,pz,lx,ly,lz[,fov_deg]"; empty: [camera] or framed
  int width = 0, height = 0;  // > 0: override the size
  bool video = true;
  std::ostream* progress = nullptr;  // one line per frame with ETA
  std::ostream* warnings = nullptr;
};

struct PreviewResult {
  int frames = 0;
  std::string png_dir;
  std::string video;        // empty when none was made
  std::string video_note;   // why not, when none was made
  double fps = 30;
  CameraSpec camera;
  double seconds = 0;       // wall time of the whole command
};

// Throws InputError (exit 2) for a folder with no frames, an unreadable .ply, a bad --camera.
PreviewResult render_preview(const PreviewOptions& options);

// The camera and frame rate `render` would use for a run without overrides: the scene's [camera]
// (scene_path, else summary.json's scene), else framed on first_frame (+ static.ply).
struct PreviewCamera {
  CameraSpec spec;
  double fps = 30;
};
PreviewCamera preview_camera(const std::string& run_dir, const std::string& scene_path, const std::string& first_frame,
                             std::ostream* warnings = nullptr);

// The k-th of n orbit views: start's position turned about its up axis through the look-at point
// by 2 pi k / n (Rodrigues' rotation), at the same distance and height.
CameraSpec orbit_view(const CameraSpec& start, int k, int n);

// "px,py,pz,lx,ly,lz" or with a seventh value fov_deg; throws InputError naming --camera.
void parse_camera_option(const std::string& text, CameraSpec& spec);

}  // namespace splatsim
