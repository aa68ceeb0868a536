// Opens a `splatsim view` page in headless Chromium (software WebGL) through the DevTools
// protocol and waits until it has shown `want` frames; prints the page's status and then its
// coverage() (fraction of non-black pixels of the WebGL canvas) once it is not blank, as one JSON line. Exit 0 when it got there, 1 otherwise.
// Usage: node --experimental-websocket web_view_check.mjs CHROMIUM PAGE [want=2] [timeout_s=90]
import { spawn } from "node:child_process";
import { mkdtempSync, rmSync, writeFileSync } from "node:fs";
import { tmpdir } from "node:os";
import { join } from "node:path";

const [chromium, page, wantArg, timeoutArg] = process.argv.slice(2);
const want = Number(wantArg || 2), timeoutMs = 1000 * Number(timeoutArg || 90);
const profile = mkdtempSync(join(tmpdir(), "splatsim-chromium-"));
const proc = spawn(chromium, ["--headless=new", "--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
  "--ignore-gpu-blocklist", "--window-size=640,360", "--remote-debugging-port=0", `--user-data-dir=${profile}`,
  "--no-first-run", "about:blank"], { stdio: ["ignore", "ignore", "pipe"] });
const result = { status: "no browser", coverage: null, frames_shown: 0 };
const finish = (code) => {
  console.log(JSON.stringify(result));
  proc.kill("SIGKILL");
  try { rmSync(profile, { recursive: true, force: true }); } catch (e) {}
  process.exit(code);
};
setTimeout(() => finish(1), timeoutMs);

let stderr = "";
const wsUrl = await new Promise((resolve) => {
  proc.stderr.on("data", (d) => {
    stderr += d;
    const m = stderr.match(/DevTools listening on (ws:\/\/\S+)/);
    if (m) resolve(m[1]);
  });
  proc.on("exit", () => { result.status = "browser exited: " + stderr.slice(-500); finish(1); });
});
const ws = new WebSocket(wsUrl);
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
  if (result.frames_shown >= want) {
    // coverage() until it is not blank, up to 15 tries 0.2 s apart (between two frames the
    // canvas is blank until the new frame's first sort has run).
    result.coverage = 0;
    for (let i = 0; i < 15 && !(result.coverage > 0.01); ++i) {
      await new Promise((r) => setTimeout(r, 200));
      const c = await send("Runtime.evaluate", { expression: "coverage()", returnByValue: true }, sessionId);
      if (c.result && c.result.result) result.coverage = Math.max(result.coverage, c.result.result.value);
    }
    if (process.env.SPLATSIM_SCREENSHOT) {  // optional: a PNG of what the page shows
      const shot = await send("Page.captureScreenshot", { format: "png" }, sessionId);
      if (shot.result) writeFileSync(process.env.SPLATSIM_SCREENSHOT, Buffer.from(shot.result.data, "base64"));
    }
    finish(0);
  }
}
