#include "render/web_view.hpp"

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <vector>

#include "common/errors.hpp"
#include "io/atomic_file.hpp"
#include "io/ply_gaussians.hpp"
#include "io/splat_format.hpp"
#include "render/preview.hpp"
#include "render/web_player.hpp"

namespace fs = std::filesystem;

namespace splatsim {

namespace {
std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  if (!in) throw InputError(p.string() + ": cannot read");
  return std::string(std::istreambuf_iterator<char>(in), {});
}

std::string base64(const std::string& s) {
  static const char* t = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((s.size() + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 2 < s.size(); i += 3) {
    const unsigned v = (unsigned char)s[i] << 16 | (unsigned char)s[i + 1] << 8 | (unsigned char)s[i + 2];
    out += t[v >> 18 & 63]; out += t[v >> 12 & 63]; out += t[v >> 6 & 63]; out += t[v & 63];
  }
  if (i + 1 == s.size()) {
    const unsigned v = (unsigned char)s[i] << 16;
    out += t[v >> 18 & 63]; out += t[v >> 12 & 63]; out += "==";
  } else if (i + 2 == s.size()) {
    const unsigned v = (unsigned char)s[i] << 16 | (unsigned char)s[i + 1] << 8;
    out += t[v >> 18 & 63]; out += t[v >> 12 & 63]; out += t[v >> 6 & 63]; out += '=';
  }
  return out;
}

// A .ply frame as base64 of the compact .splat layout (io/splat_format.hpp): 32 instead of up to
// 248 bytes a Gaussian, and the viewer takes it without parsing a header.
std::string splat_base64(const fs::path& ply) { return base64(to_splat_bytes(read_gaussian_ply(ply.string()))); }

std::string js_vec(const Vec3d& v) {
  std::ostringstream o;
  o.precision(9);
  o << "[" << v[0] << ", " << v[1] << ", " << v[2] << "]";
  return o.str();
}

fs::path library_dir(const std::string& given) {
  if (!given.empty()) return given;
  if (const char* d = std::getenv("SPLATSIM_DEPS")) return fs::path(d) / "npm" / "web-viewer";
  const char* home = std::getenv("HOME");
  return fs::path(home ? home : ".") / ".cache" / "splatsim" / "npm" / "web-viewer";
}

}  // namespace

WebViewResult write_web_view(const WebViewOptions& opt) {
  const fs::path run(opt.run_dir), ply = run / "ply";
  if (!fs::is_directory(ply)) throw InputError(opt.run_dir + ": no ply/ folder (not the output folder of splatsim run?)");
  std::vector<fs::path> frames;
  for (const auto& e : fs::directory_iterator(ply)) {
    const std::string name = e.path().filename().string();
    if (e.is_regular_file() && name.rfind("frame_", 0) == 0 && e.path().extension() == ".ply") frames.push_back(e.path());
  }
  std::sort(frames.begin(), frames.end());
  if (frames.empty()) throw InputError(ply.string() + ": no frame_*.ply files");
  const fs::path lib = library_dir(opt.library_dir);
  const fs::path three = lib / "node_modules/three/build/three.cjs";
  const fs::path gs3d = lib / "node_modules/@mkkellogg/gaussian-splats-3d/build/gaussian-splats-3d.umd.cjs";
  if (!fs::exists(three) || !fs::exists(gs3d))
    throw InputError(lib.string() + ": three.js / gaussian-splats-3d not installed (run scripts/web_viewer_setup.sh)");

  // The starting camera: the one `splatsim render` uses (scene [camera], else framed on frame 0).
  const PreviewCamera cam = preview_camera(opt.run_dir, opt.scene_path, frames.front().string());

  std::ostringstream html;
  html << "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>splatsim: " << run.filename().string()
       << "</title>\n<style>" << kWebPageStyle << "</style></head>\n<body data-status=\"starting\">\n" << kWebPageBody;
  html << "<script>var THREE = {};\n(function (exports) {\n" << slurp(three) << "\n})(THREE);\n</script>\n";
  html << "<script>\n" << slurp(gs3d) << "\n</script>\n";
  html << "<script>\nconst RUN = {fps: " << cam.fps << ", up: " << js_vec(cam.spec.up) << ", position: "
       << js_vec(cam.spec.position) << ", lookAt: " << js_vec(cam.spec.look_at) << ",\n  staticPly: ";
  if (fs::exists(ply / "static.ply"))
    html << "\"" << splat_base64(ply / "static.ply") << "\"";
  else
    html << "null";
  // summary.json goes in as base64 so that no text in it can end the script; the video is linked,
  // not embedded (the page lies in RUN_DIR, so the relative link works from file://).
  html << ",\n  summary: ";
  if (fs::exists(run / "summary.json"))
    html << "\"" << base64(slurp(run / "summary.json")) << "\"";
  else
    html << "null";
  html << ",\n  video: " << (fs::exists(run / "preview" / "preview.mp4") ? "\"preview/preview.mp4\"" : "null");
  html << ",\n  frameTimes: [";
  for (std::size_t i = 0; i < frames.size(); ++i)  // frame_NNNNN.ply is written at t = NNNNN / fps
    html << (i ? ", " : "") << std::atoi(frames[i].stem().string().c_str() + 6) / cam.fps;
  html << "],\n  frames: [\n";
  for (std::size_t i = 0; i < frames.size(); ++i) html << "\"" << splat_base64(frames[i]) << "\",\n";
  html << "]};\n" << kWebPlayer << "</script>\n</body></html>\n";

  WebViewResult r;
  r.page = (run / "index.html").string();
  const std::string text = html.str();
  write_file_atomic(r.page, text);
  r.frames = static_cast<int>(frames.size());
  r.fps = cam.fps;
  r.bytes = text.size();
  return r;
}

}  // namespace splatsim
