#include "render/preview.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "common/errors.hpp"
#include "io/png_image.hpp"
#include "io/ply_gaussians.hpp"
#include "splat/splat_transform.hpp"
#include "render/camera_keys.hpp"
#include "render/splat_rasterizer.hpp"
#include "scene/scene.hpp"

namespace fs = std::filesystem;

namespace splatsim {

void parse_camera_option(const std::string& text, CameraSpec& spec) {
  std::vector<double> v;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    char* end = nullptr;
    const double x = std::strtod(item.c_str(), &end);
    if (item.empty() || end == item.c_str() || *end != '\0' || !std::isfinite(x))
      throw InputError("--camera: '" + item + "' is not a number (want px,py,pz,lx,ly,lz[,fov_deg])");
    v.push_back(x);
  }
  if (v.size() != 6 && v.size() != 7)
    throw InputError("--camera: " + std::to_string(v.size()) + " numbers given, want px,py,pz,lx,ly,lz[,fov_deg]");
  spec.position = {v[0], v[1], v[2]};
  spec.look_at = {v[3], v[4], v[5]};
  if (v.size() == 7) {
    if (!(v[6] > 0 && v[6] < 180)) throw InputError("--camera: fov_deg must be in (0, 180)");
    spec.fov_deg = v[6];
  }
  spec.has_position = true;
  make_pinhole(spec);  // throws for a degenerate camera
}

namespace {
std::string shell_quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

bool have_program(const char* name) {
  return std::system(("command -v " + std::string(name) + " >/dev/null 2>&1").c_str()) == 0;
}

// The scene gives the camera table and the frame rate: the one given, else summary.json's
// (a warning and defaults when that one no longer loads).
bool resolve_scene(const std::string& run_dir, const std::string& given, std::ostream* warnings, Scene& scene) {
  const fs::path run(run_dir);
  std::string scene_path = given;
  if (scene_path.empty() && fs::exists(run / "summary.json")) {
    try {
      std::ifstream in(run / "summary.json");
      const nlohmann::json j = nlohmann::json::parse(in);
      if (j.contains("scene") && j["scene"].is_string()) scene_path = j["scene"].get<std::string>();
    } catch (const std::exception& e) {
      if (warnings) *warnings << "splatsim: warning: " << (run / "summary.json").string() << ": " << e.what() << "\n";
    }
    if (scene_path.empty()) return false;
    try {
      scene = load_scene(scene_path);
      return true;
    } catch (const std::exception& e) {
      if (warnings)
        *warnings << "splatsim: warning: the run's scene does not load (" << e.what() << "); default camera and 30 fps\n";
      return false;
    }
  }
  if (scene_path.empty()) return false;
  scene = load_scene(scene_path);  // given on the command line: bad input is an error
  return true;
}
}  // namespace

PreviewCamera preview_camera(const std::string& run_dir, const std::string& scene_path, const std::string& first_frame,
                             std::ostream* warnings) {
  Scene scene;
  const bool have_scene = resolve_scene(run_dir, scene_path, warnings, scene);
  PreviewCamera c;
  c.spec = have_scene ? camera_spec(scene) : CameraSpec{};
  c.fps = have_scene ? scene.sim.fps / std::max(scene.output.every, 1) : 30.0;
  if (!c.spec.has_position) {
    const fs::path stat = fs::path(run_dir) / "ply" / "static.ply";
    const SplatTransform tf = have_scene ? splat_transform_of(scene.splat) : SplatTransform{};
    GaussianCloud background, frame = read_gaussian_ply(first_frame);
    to_simulation_frame(frame, tf);
    std::vector<const GaussianCloud*> clouds{&frame};
    if (fs::exists(stat)) {
      background = read_gaussian_ply(stat.string());
      to_simulation_frame(background, tf);
      clouds.push_back(&background);
    }
    c.spec = frame_on_bounds(c.spec, clouds);
  }
  return c;
}

CameraSpec orbit_view(const CameraSpec& start, int k, int n) {
  const double a = 2.0 * 3.14159265358979323846 * k / n, c = std::cos(a), s = std::sin(a);
  Vec3d u = start.up;
  const double len = std::sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
  for (int i = 0; i < 3; ++i) u[i] /= len;
  Vec3d d;
  for (int i = 0; i < 3; ++i) d[i] = start.position[i] - start.look_at[i];
  const double ud = u[0] * d[0] + u[1] * d[1] + u[2] * d[2];
  const Vec3d cross{u[1] * d[2] - u[2] * d[1], u[2] * d[0] - u[0] * d[2], u[0] * d[1] - u[1] * d[0]};
  CameraSpec v = start;
  for (int i = 0; i < 3; ++i) v.position[i] = start.look_at[i] + d[i] * c + cross[i] * s + u[i] * ud * (1 - c);
  return v;
}

PreviewResult render_preview(const PreviewOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  const fs::path run(opt.run_dir);
  // A run folder (its ply/frame_*.ply over ply/static.ply), or one splat .ply file.
  const bool single = fs::is_regular_file(run) && run.extension() == ".ply";
  const fs::path ply = single ? run.parent_path() : run / "ply";
  std::vector<fs::path> frames;
  if (single) {
    frames.push_back(run);
  } else {
    if (!fs::is_directory(ply))
      throw InputError(opt.run_dir + ": neither a .ply file nor the output folder of splatsim run (no ply/ folder)");
    for (const auto& e : fs::directory_iterator(ply)) {
      const std::string name = e.path().filename().string();
      if (e.is_regular_file() && name.rfind("frame_", 0) == 0 && e.path().extension() == ".ply") frames.push_back(e.path());
    }
    std::sort(frames.begin(), frames.end());
    if (frames.empty()) throw InputError(ply.string() + ": no frame_*.ply files");
  }
  if (opt.orbit < 0 || opt.orbit > 100000) throw InputError("--orbit: want a number of views in [1, 100000]");
  if (opt.orbit > 0) frames.resize(1);  // an orbit turns the camera about the first frame

  Scene scene;
  const bool have_scene =
      single ? (!opt.scene_path.empty() && (scene = load_scene(opt.scene_path), true))
             : resolve_scene(opt.run_dir, opt.scene_path, opt.warnings, scene);
  PreviewResult r;
  CameraSpec cam = have_scene ? camera_spec(scene) : CameraSpec{};
  if (opt.width > 0) cam.width = opt.width;
  if (opt.height > 0) cam.height = opt.height;
  if (!opt.camera.empty()) parse_camera_option(opt.camera, cam);
  r.fps = have_scene ? scene.sim.fps / std::max(scene.output.every, 1) : 30.0;

  // Frames are written in the capture's frame; the camera is in the simulation's ([splat] transform).
  const SplatTransform tf = have_scene && !single ? splat_transform_of(scene.splat) : SplatTransform{};
  GaussianCloud background;
  const bool has_static = !single && fs::exists(ply / "static.ply");
  if (has_static) {
    background = read_gaussian_ply((ply / "static.ply").string());
    to_simulation_frame(background, tf);
  }
  const fs::path out = !opt.out_dir.empty() ? fs::path(opt.out_dir)
                       : single            ? run.parent_path() / (run.stem().string() + "_preview")
                                           : run / "preview";
  fs::create_directories(out);
  // PNGs of an earlier render (a longer run in the same folder) would end up in the video.
  for (const auto& e : fs::directory_iterator(out)) {
    const std::string name = e.path().filename().string();
    if (name.rfind("frame_", 0) == 0 && e.path().extension() == ".png") fs::remove(e.path());
  }
  r.png_dir = out.string();

  SplatRasterizer raster;
  const float black[3] = {0, 0, 0};
  double render_s = 0;
  const std::size_t views = opt.orbit > 0 ? static_cast<std::size_t>(opt.orbit) : frames.size();
  GaussianCloud moving;
  for (std::size_t i = 0; i < views; ++i) {
    const auto f0 = std::chrono::steady_clock::now();
    auto lap = [](std::chrono::steady_clock::time_point& t) {
      const auto n = std::chrono::steady_clock::now();
      const double d = std::chrono::duration<double>(n - t).count();
      t = n;
      return d;
    };
    auto t = f0;
    if (opt.orbit == 0 || i == 0) {  // an orbit reads and uploads its one frame once
      moving = read_gaussian_ply(frames[opt.orbit > 0 ? 0 : i].string());
      to_simulation_frame(moving, tf);
    }
    const double read_s = lap(t);
    std::vector<const GaussianCloud*> clouds;
    if (has_static) clouds.push_back(&background);
    clouds.push_back(&moving);
    if (i == 0 && !cam.has_position) cam = frame_on_bounds(cam, clouds);
    if (opt.orbit == 0 || i == 0) raster.upload(clouds);
    const CameraSpec view = opt.orbit > 0 ? orbit_view(cam, static_cast<int>(i), opt.orbit) : cam;
    const RenderedImage img = raster.render(make_pinhole(view), black);
    const double raster_s = lap(t);
    char orbit_name[32];
    std::snprintf(orbit_name, sizeof orbit_name, "frame_%05zu", i);
    const fs::path png = out / ((opt.orbit > 0 || single ? std::string(orbit_name) : frames[i].stem().string()) + ".png");
    write_png_rgb8(png.string(), img.width, img.height, to_rgb8(img.rgb));
    const double png_s = lap(t);
    ++r.frames;
    render_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - f0).count();
    if (opt.progress) {
      const double eta = render_s / r.frames * static_cast<double>(views - r.frames);
      *opt.progress << "render " << r.frames << "/" << views << "  " << img.width << "x" << img.height << "  "
                    << raster.stats().gaussians << " Gaussians  " << std::fixed << std::setprecision(2)
                    << render_s / r.frames << " s/frame (this one: read " << read_s << ", render " << raster_s
                    << ", png " << png_s << ")  ETA " << std::setprecision(1) << eta << " s\n"
                    << std::defaultfloat << std::setprecision(6) << std::flush;
    }
  }
  r.camera = cam;

  if (!opt.video) {
    r.video_note = "--no-video";
  } else if (!have_program("ffmpeg")) {
    r.video_note = "ffmpeg is not installed";
  } else {
    const fs::path mp4 = out / "preview.mp4";
    std::ostringstream cmd;
    cmd << "ffmpeg -y -loglevel error -framerate " << std::setprecision(10) << r.fps << " -pattern_type glob -i "
        << shell_quote((out / "frame_*.png").string())
        << " -vf 'pad=ceil(iw/2)*2:ceil(ih/2)*2' -c:v libx264 -pix_fmt yuv420p -crf 20 " << shell_quote(mp4.string())
        << " </dev/null";
    if (std::system(cmd.str().c_str()) == 0)
      r.video = mp4.string();
    else
      r.video_note = "ffmpeg failed: " + cmd.str();
  }
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

}  // namespace splatsim
