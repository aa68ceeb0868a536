#pragma once
// The page that `splatsim view` writes: its markup and its player script (the JavaScript that
// decodes the embedded .ply frames, drives @mkkellogg/gaussian-splats-3d, the controls, the
// summary panel and the time-per-stage chart). RUN is defined by web_view.cpp before the player.

namespace splatsim {

inline const char* kWebPageStyle =
    "html,body{margin:0;height:100%;background:#000;color:#ccc;font:13px sans-serif}"
    "#view{width:100%;height:100%}"
    "#panel{position:fixed;left:8px;top:6px;max-width:46%;max-height:80%;overflow:auto;"
    "background:rgba(0,0,0,.55);padding:4px 8px;border-radius:4px}"
    "#panel table{border-collapse:collapse}#panel td,#panel th{padding:0 6px;text-align:left}"
    "#controls{position:fixed;left:0;right:0;bottom:0;display:flex;gap:8px;align-items:center;"
    "padding:6px 10px;background:rgba(0,0,0,.6)}#slider{flex:1}#fps{width:4em}"
    "video{max-width:100%}summary{cursor:pointer}";

inline const char* kWebPageBody = R"HTML(<div id="view"></div>
<div id="panel"><div id="status"></div>
<details open><summary>run</summary><div id="summary">no summary.json in the run folder</div></details>
<details id="chart-box" hidden><summary>wall time per solver and coupler</summary><div id="chart"></div></details>
<details id="video-box" hidden><summary>preview video (splatsim render)</summary><video id="video" controls muted></video></details>
</div>
<div id="controls"><button id="play">pause</button>
<input id="slider" type="range" min="0" value="0" step="1">
<span id="clock"></span>
<label>frames/s <input id="fps" type="number" min="0.1" max="240" step="any"></label></div>
)HTML";

inline const char* kWebPlayer = R"JS(
const GS = window["Gaussian Splats 3D"];
const $ = (id) => document.getElementById(id);
const status = (s) => { console.log("splatsim-status: " + s); document.body.dataset.status = s; $("status").textContent = s; };
// Keep the WebGL drawing buffer so snapshot() can measure what the page shows.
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
  useBuiltInControls: true, rootElement: $("view")
});
const opts = (url) => ({format: GS.SceneFormat.Splat, showLoadingUI: false, progressiveLoad: false,
                        splatAlphaRemovalThreshold: 1});

// What the canvas shows, on a 160 x 90 copy: the fraction of non-black pixels, their centroid
// (pixels) and the mask itself as a string of 0/1 (scripts/web_view_check.mjs compares two).
function snapshot() {
  const src = viewer.renderer.domElement, c = document.createElement("canvas");
  c.width = 160; c.height = 90;
  const g = c.getContext("2d");
  g.drawImage(src, 0, 0, c.width, c.height);
  const d = g.getImageData(0, 0, c.width, c.height).data;
  let n = 0, sx = 0, sy = 0, mask = "";
  for (let i = 0, p = 0; i < d.length; i += 4, ++p) {
    const on = d[i] + d[i + 1] + d[i + 2] > 30;
    mask += on ? "1" : "0";
    if (on) { ++n; sx += p % c.width; sy += Math.floor(p / c.width); }
  }
  return {coverage: n / (c.width * c.height), cx: n ? sx / n : -1, cy: n ? sy / n : -1, mask};
}
const coverage = () => snapshot().coverage;

// Playback: one frame scene at a time over the static one; seek() queues while a swap runs.
const N = RUN.frames.length;
let frame = 0, busy = false, shown = 0, playing = true, fps = RUN.fps, timer = null, wanted = null;
const waiters = [];
function clock() {
  const t = RUN.frameTimes ? RUN.frameTimes[frame] : frame / RUN.fps;
  $("clock").textContent = "frame " + frame + " / " + (N - 1) + "  t = " + t.toFixed(3) + " s";
  $("slider").value = frame;
}
async function show(k) {
  busy = true;
  const idx = staticUrl ? 1 : 0;
  if (viewer.getSceneCount() > idx) await viewer.removeSplatScene(idx, false);
  await viewer.addSplatScene(frameUrls[k], opts(frameUrls[k]));
  frame = k; ++shown; busy = false;
  clock();
  status("frame " + k + " shown (" + shown + " shown, " + N + " frames)");
  if (wanted !== null) { const w = wanted; wanted = null; if (w !== frame) return show(w); }
  while (waiters.length) waiters.shift()();
}
function seek(k) {
  k = Math.max(0, Math.min(N - 1, Math.round(k)));
  const done = new Promise((r) => waiters.push(r));
  if (busy) wanted = k; else show(k);
  return done;
}
function setPlaying(p) { playing = p; $("play").textContent = playing ? "pause" : "play"; }
function setFps(f) {
  if (!(f > 0)) return;
  fps = f; $("fps").value = String(+f.toFixed(3));
  clearInterval(timer);
  timer = setInterval(() => { if (playing && !busy && N > 1) show((frame + 1) % N); }, 1000 / fps);
}
$("slider").max = String(N - 1);
$("slider").addEventListener("input", (e) => { setPlaying(false); seek(+e.target.value); });
$("play").addEventListener("click", () => setPlaying(!playing));
$("fps").addEventListener("change", (e) => setFps(+e.target.value));
window.splatsim = {seek, snapshot, play: () => setPlaying(true), pause: () => setPlaying(false),
                   frame: () => frame, shown: () => shown, busy: () => busy, playing: () => playing, fps: () => fps};

// The run's summary.json: what ran, how big, how long; and where the wall time went.
function cell(tr, text, tag) { const td = document.createElement(tag || "td"); td.textContent = text; tr.appendChild(td); }
function table(rows, head) {
  const t = document.createElement("table");
  if (head) { const tr = t.insertRow(); head.forEach((h) => cell(tr, h, "th")); }
  rows.forEach((r) => { const tr = t.insertRow(); r.forEach((v) => cell(tr, v)); });
  return t;
}
const fmt = (v, digits) => typeof v === "number" ? (Number.isInteger(v) ? v.toLocaleString("en") : v.toPrecision(digits || 4)) : String(v);
function showSummary(s) {
  const box = $("summary");
  box.textContent = "";
  const rows = [["status", s.status], ["scene", s.scene], ["backend", s.backend + ", " + s.precision],
                ["particles", fmt(s.particles)], ["frames", fmt(s.frames_written)], ["substeps", fmt(s.substeps)],
                ["simulated", fmt(s.simulated_seconds) + " s"], ["wall time", fmt(s.wall_seconds) + " s"]]
      .filter((r) => !/undefined/.test(String(r[1])));
  box.appendChild(table(rows));
  const solvers = (s.solvers || []).map((x) => [x.name, fmt(x.particles), fmt((x.device_bytes || 0) / 1048576, 3) + " MiB",
                                                x.seconds !== undefined ? fmt(x.seconds) + " s" : ""]);
  if (solvers.length) box.appendChild(table(solvers, ["solver", "particles", "device memory", "wall"]));
  const couplers = (s.couplers || []).map((c) => [c.mechanism, c.pair || "", c.slot || "",
                                                  c.seconds !== undefined ? fmt(c.seconds) + " s" : ""]);
  if (couplers.length) box.appendChild(table(couplers, ["coupler", "pair", "slot", "wall"]));
  const bars = [].concat((s.solvers || []).map((x) => [x.name, x.seconds]),
                         (s.couplers || []).map((c) => [c.mechanism + " (" + (c.pair || "") + ")", c.seconds]))
      .filter((b) => typeof b[1] === "number");
  if (bars.length) { chart(bars, s.wall_seconds); $("chart-box").hidden = false; }
}
// A horizontal bar chart in SVG: seconds per stage, against the run's wall time.
function chart(bars, wall) {
  const ns = "http://www.w3.org/2000/svg", w = 360, rowH = 18, left = 150;
  const max = Math.max(wall || 0, ...bars.map((b) => b[1])) || 1;
  const svg = document.createElementNS(ns, "svg");
  svg.setAttribute("width", w); svg.setAttribute("height", rowH * bars.length + 22);
  const text = (x, y, s, anchor) => {
    const t = document.createElementNS(ns, "text");
    t.setAttribute("x", x); t.setAttribute("y", y); t.setAttribute("fill", "#ccc"); t.setAttribute("font-size", "11");
    if (anchor) t.setAttribute("text-anchor", anchor);
    t.textContent = s; svg.appendChild(t);
  };
  bars.forEach(([name, sec], i) => {
    const y = i * rowH, len = (w - left - 60) * sec / max;
    const r = document.createElementNS(ns, "rect");
    r.setAttribute("x", left); r.setAttribute("y", y + 3); r.setAttribute("width", Math.max(len, 1));
    r.setAttribute("height", rowH - 6); r.setAttribute("fill", "#5a9bd5"); svg.appendChild(r);
    text(left - 4, y + rowH - 5, name, "end");
    text(left + len + 4, y + rowH - 5, fmt(sec, 3) + " s");
  });
  if (wall) text(left, rowH * bars.length + 16, "bar length: share of the run's wall time, " + fmt(wall, 4) + " s");
  $("chart").appendChild(svg);
}
try { if (RUN.summary) showSummary(JSON.parse(atob(RUN.summary))); } catch (e) { $("summary").textContent = "summary.json unreadable: " + e; }
if (RUN.video) { $("video").src = RUN.video; $("video-box").hidden = false; }

async function main() {
  status("loading");
  viewer.start();
  if (staticUrl) await viewer.addSplatScene(staticUrl, opts(staticUrl));
  await show(0);
  setFps(RUN.fps);
}
main().catch((e) => status("error: " + e));
)JS";

}  // namespace splatsim
