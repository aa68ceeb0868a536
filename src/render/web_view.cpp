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
#include "render/preview.hpp"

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

// The page's own script: decode the embedded .ply files into blob URLs, show the static scene
// and frame 0, then swap the frame scene at the run's frame rate; document.body.dataset.status
// says how far it got (the headless test reads it).
const char* kPlayer = R"JS(
const GS = window["Gaussian Splats 3D"];
const status = (s) => { console.log("splatsim-status: " + s); document.body.dataset.status = s;
                        document.getElementById("status").textContent = s; };
// Keep the WebGL drawing buffer so coverage() can measure what the page shows.
const getContext = HTMLCanvasElement.prototype.getContext;
HTMLCanvasElement.prototype.getContext = function (type, attrs) {
  if (type === "webgl2" || type === "webgl") attrs = Object.assign({}, attrs || {}, {preserveDrawingBuffer: true});
  return getContext.call(this, type, attrs);
};
// Pages opened from file:// cannot start workers from blob: URLs in Chromium; the splat library
// makes its sort worker from one, so hand it the same script as a data: URL.
const NativeWorker = window.Worker;
window.Worker = function (url, options) {
  let u = String(url);
  if (u.startsWith("blob:") && WORKER_SOURCES.has(u))
    u = "data:text/javascript;base64," + btoa(unescape(encodeURIComponent(WORKER_SOURCES.get(u))));
  return new NativeWorker(u, options);
};
const WORKER_SOURCES = new Map();
const nativeCreateObjectURL = URL.createObjectURL;
URL.createObjectURL = function (obj) {
  const url = nativeCreateObjectURL.call(URL, obj);
  if (obj instanceof Blob && /javascript/.test(obj.type) && obj.__text !== undefined) WORKER_SOURCES.set(url, obj.__text);
  return url;
};
const NativeBlob = window.Blob;
window.Blob = function (parts, options) {
  const b = new NativeBlob(parts, options);
  if (options && /javascript/.test(options.type || "") && parts.every((p) => typeof p === "string")) b.__text = parts.join("");
  return b;
};
window.Blob.prototype = NativeBlob.prototype;
const toUrl = (b64) => {
  const bin = atob(b64), bytes = new Uint8Array(bin.length);
  for (let i = 0; i < bin.length; ++i) bytes[i] = bin.charCodeAt(i);
  return nativeCreateObjectURL.call(URL, new NativeBlob([bytes], {type: "application/octet-stream"}));
};
const frameUrls = RUN.frames.map(toUrl);
const staticUrl = RUN.staticPly ? toUrl(RUN.staticPly) : null;
const viewer = new GS.Viewer({
  cameraUp: RUN.up, initialCameraPosition: RUN.position, initialCameraLookAt: RUN.lookAt,
  sharedMemoryForWorkers: false, gpuAcceleratedSort: false, dynamicScene: false, selfDrivenMode: true,
  useBuiltInControls: true, rootElement: document.getElementById("view")
});
const opts = (url) => ({format: GS.SceneFormat.Ply, showLoadingUI: false, progressiveLoad: false,
                        splatAlphaRemovalThreshold: 1});
// Fraction of non-black pixels of the WebGL canvas, on a 160 x 90 copy (scripts/web_view_check.mjs).
function coverage() {
  const src = viewer.renderer.domElement, c = document.createElement("canvas");
  c.width = 160; c.height = 90;
  const g = c.getContext("2d");
  g.drawImage(src, 0, 0, c.width, c.height);
  const d = g.getImageData(0, 0, c.width, c.height).data;
  let n = 0;
  for (let i = 0; i < d.length; i += 4) if (d[i] + d[i + 1] + d[i + 2] > 30) ++n;
  return n / (c.width * c.height);
}
let frame = 0, busy = false, shown = 0;
async function show(k) {
  busy = true;
  const idx = staticUrl ? 1 : 0;
  if (viewer.getSceneCount() > idx) await viewer.removeSplatScene(idx, false);
  await viewer.addSplatScene(frameUrls[k], opts(frameUrls[k]));
  frame = k; ++shown; busy = false;
  status("frame " + k + " shown (" + shown + " shown, " + RUN.frames.length + " frames)");
}
async function main() {
  status("loading");
  viewer.start();
  if (staticUrl) await viewer.addSplatScene(staticUrl, opts(staticUrl));
  await show(0);
  setInterval(() => { if (!busy && RUN.frames.length > 1) show((frame + 1) % RUN.frames.length); }, 1000 / RUN.fps);
}
main().catch((e) => status("error: " + e));
)JS";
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
       << "</title>\n<style>html,body{margin:0;height:100%;background:#000;color:#ccc;font:13px sans-serif}"
          "#view{width:100%;height:100%}#status{position:fixed;left:8px;top:6px}</style></head>\n"
          "<body data-status=\"starting\"><div id=\"view\"></div><div id=\"status\"></div>\n";
  html << "<script>var THREE = {};\n(function (exports) {\n" << slurp(three) << "\n})(THREE);\n</script>\n";
  html << "<script>\n" << slurp(gs3d) << "\n</script>\n";
  html << "<script>\nconst RUN = {fps: " << cam.fps << ", up: " << js_vec(cam.spec.up) << ", position: "
       << js_vec(cam.spec.position) << ", lookAt: " << js_vec(cam.spec.look_at) << ",\n  staticPly: ";
  if (fs::exists(ply / "static.ply"))
    html << "\"" << base64(slurp(ply / "static.ply")) << "\"";
  else
    html << "null";
  html << ",\n  frames: [\n";
  for (std::size_t i = 0; i < frames.size(); ++i) html << "\"" << base64(slurp(frames[i])) << "\",\n";
  html << "]};\n" << kPlayer << "</script>\n</body></html>\n";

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
