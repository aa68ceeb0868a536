// Opens a `splatsim view` page in headless Chromium (software WebGL) through the DevTools
// protocol and waits until it has played `want` frames on its own; then pauses it, checks that it
// stays paused, seeks frame 0 and frame 1 with its time slider's seek() and takes a snapshot of
// each (the WebGL canvas on 160 x 90: fraction of non-black pixels, their centroid, the mask).
// Prints one JSON line: status, frames_shown, coverage_0/1, changed (fraction of pixels whose
// mask differs between the two), shift_x/shift_y (centroid, pixels of 160 x 90), paused_held,
// summary (the text of the page's summary panel). Exit 0 when it got there, 1 otherwise.
// SPLATSIM_SCREENSHOT=PREFIX also writes PREFIX_0.png and PREFIX_1.png.
// Node >= 22 has WebSocket; older ones use the `ws` package that scripts/web_viewer_setup.sh
// installs next to the viewer's libraries (WEB_VIEWER_DIR, default as in web_view.cpp).
// Usage: node web_view_check.mjs CHROMIUM PAGE [want=2] [timeout_s=90]
import { spawn } from "node:child_process";
import { mkdtempSync, rmSync, writeFileSync } from "node:fs";
import { tmpdir } from "node:os";
import { join } from "node:path";
import { homedir } from "node:os";
import { pathToFileURL } from "node:url";

const viewerDir = process.env.WEB_VIEWER_DIR ||
  join(process.env.SPLATSIM_DEPS || join(homedir(), ".cache", "splatsim"), "npm", "web-viewer");
const WS = typeof WebSocket === "function" ? WebSocket
  : (await import(pathToFileURL(join(viewerDir, "node_modules", "ws", "wrapper.mjs")).href)).WebSocket;

const [chromium, page, wantArg, timeoutArg] = process.argv.slice(2);
const want = Number(wantArg || 2), timeoutMs = 1000 * Number(timeoutArg || 90);
const profile = mkdtempSync(join(tmpdir(), "splatsim-chromium-"));
const proc = spawn(chromium, ["--headless=new", "--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
  "--ignore-gpu-blocklist", "--window-size=640,360", "--remote-debugging-port=0", `--user-data-dir=${profile}`,
  "--no-first-run", "about:blank"], { stdio: ["ignore", "ignore", "pipe"] });
const result = { status: "no browser", frames_shown: 0, coverage_0: null, coverage_1: null, changed: null };
const finish = (code) => {
  console.log(JSON.stringify(result));
  proc.kill("SIGKILL");
  try { rmSync(profile, { recursive: true, force: true }); } catch (e) {}
  process.exit(code);
};
setTimeout(() => finish(1), timeoutMs);
process.on("unhandledRejection", (e) => { result.status = "check failed: " + e; finish(1); });

let stderr = "";
const wsUrl = await new Promise((resolve) => {
  proc.stderr.on("data", (d) => {
    stderr += d;
    const m = stderr.match(/DevTools listening on (ws:\/\/\S+)/);
    if (m) resolve(m[1]);
  });
  proc.on("exit", () => { result.status = "browser exited: " + stderr.slice(-500); finish(1); });
});
const ws = new WS(wsUrl);
await new Promise((r) => ws.addEventListener("open", r));
let nextId = 1;
const pending = new Map();
ws.addEventListener("message", (ev) => {
  const msg = JSON.parse(ev.data);
  if (msg.id && pending.has(msg.id)) { pending.get(msg.id)(msg); pending.delete(msg.id); }
});
const send = (method, params = {}, sessionId) => new Promise((resolve) => {
  const id = nextId++;
  pending.set(id, resolve);
  ws.send(JSON.stringify({ id, method, params, ...(sessionId ? { sessionId } : {}) }));
});
const { result: { targetId } } = await send("Target.createTarget", { url: "file://" + page });
const { result: { sessionId } } = await send("Target.attachToTarget", { targetId, flatten: true });
result.status = "opened";
for (;;) {
  await new Promise((r) => setTimeout(r, 500));
  const r = await send("Runtime.evaluate", { expression:
    "JSON.stringify({s: document.body ? document.body.dataset.status : ''})",
    returnByValue: true }, sessionId);
  if (!r.result || !r.result.result) continue;
  const v = JSON.parse(r.result.result.value || "{}");
  result.status = v.s;
  const m = /\((\d+) shown/.exec(v.s || "");
  result.frames_shown = m ? Number(m[1]) : 0;
  if (/^error/.test(v.s || "")) finish(1);
  if (result.frames_shown >= want) break;
}
const evaluate = async (expression) => {
  const r = await send("Runtime.evaluate", { expression, returnByValue: true, awaitPromise: true }, sessionId);
  if (r.result && r.result.exceptionDetails) throw new Error(expression + ": " + JSON.stringify(r.result.exceptionDetails));
  return r.result && r.result.result ? r.result.result.value : undefined;
};
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));
// Paused, the page must not move on.
await evaluate("window.splatsim.pause()");
for (let i = 0; i < 100 && await evaluate("window.splatsim.busy()"); ++i) await sleep(100);  // a swap under way ends
const before = await evaluate("window.splatsim.shown()");
await sleep(1500);
result.paused_held = (await evaluate("window.splatsim.shown()")) === before;
// A snapshot once the canvas shows the frame: not blank and the same mask twice 0.2 s apart
// (after a swap the canvas is blank until the new frame's first sort has run).
const still = async () => {
  let last = null;
  for (let i = 0; i < 40; ++i) {
    await sleep(200);
    const s = await evaluate("window.splatsim.snapshot()");
    if (s.coverage > 0.01 && last && s.mask === last.mask) return s;
    last = s;
  }
  return last;
};
const shots = [];
for (const k of [0, 1]) {
  await evaluate(`window.splatsim.seek(${k})`);
  shots.push(await still());
  result["coverage_" + k] = shots[k].coverage;
  if (process.env.SPLATSIM_SCREENSHOT) {
    const shot = await send("Page.captureScreenshot", { format: "png" }, sessionId);
    if (shot.result) writeFileSync(`${process.env.SPLATSIM_SCREENSHOT}_${k}.png`, Buffer.from(shot.result.data, "base64"));
  }
}
let diff = 0;
for (let i = 0; i < shots[0].mask.length; ++i) if (shots[0].mask[i] !== shots[1].mask[i]) ++diff;
result.changed = diff / shots[0].mask.length;
result.shift_x = shots[1].cx - shots[0].cx;
result.shift_y = shots[1].cy - shots[0].cy;
result.frame_after_seek = await evaluate("window.splatsim.frame()");
result.summary = await evaluate("document.getElementById('summary').textContent");
result.status = await evaluate("document.body.dataset.status");
finish(0);
