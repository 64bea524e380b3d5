// Loads a page in headless Chromium (Debian's `chromium`) over the DevTools protocol, waits
// until its element `#probe` has text (what uavcov view's page says it drew), and prints that
// text as one line; with a third argument, a PNG screenshot of the page goes there.
//   node page.mjs URL TIMEOUT_MS [SHOT.png]
// Chromium's own --dump-dom cannot do this for a live page: its event stream never ends, so
// the page never finishes loading.
import { spawn } from "node:child_process";
import { mkdtempSync, readFileSync, rmSync, writeFileSync, existsSync } from "node:fs";
import { tmpdir } from "node:os";
import { join } from "node:path";
import WebSocket from "ws";

const [url, timeoutText, shot] = process.argv.slice(2);
const timeout = Number(timeoutText || 10000);
const profile = mkdtempSync(join(tmpdir(), "uavcov-chromium-"));
const browser = spawn("chromium", ["--headless=new", "--no-sandbox", "--disable-gpu", "--hide-scrollbars",
  "--window-size=1280,860", "--remote-debugging-port=0", "--user-data-dir=" + profile, "about:blank"],
  { stdio: ["ignore", "ignore", "ignore"] });
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));
const deadline = Date.now() + timeout;
function fail(why) {
  console.error("page.mjs: " + why);
  browser.kill("SIGKILL");
  rmSync(profile, { recursive: true, force: true });
  process.exit(1);
}

// Chromium writes its DevTools port into the profile.
let port = null;
while (port === null) {
  if (Date.now() > deadline) fail("chromium did not open its DevTools port");
  const file = join(profile, "DevToolsActivePort");
  if (existsSync(file)) port = Number(readFileSync(file, "utf8").split("\n")[0]);
  else await sleep(50);
}
let targets = [];
while (!targets.some((t) => t.type === "page")) {
  if (Date.now() > deadline) fail("no page target");
  try { targets = await (await fetch(`http://127.0.0.1:${port}/json/list`)).json(); } catch { await sleep(50); }
}
const ws = new WebSocket(targets.find((t) => t.type === "page").webSocketDebuggerUrl);
await new Promise((ok, bad) => { ws.once("open", ok); ws.once("error", bad); });
let next = 1;
const pending = new Map();
ws.on("message", (raw) => {
  const m = JSON.parse(raw);
  if (m.id && pending.has(m.id)) { pending.get(m.id)(m); pending.delete(m.id); }
});
const call = (method, params = {}) => new Promise((ok) => {
  const id = next++;
  pending.set(id, ok);
  ws.send(JSON.stringify({ id, method, params }));
});

await call("Page.enable");
await call("Page.navigate", { url });
let text = "";
while (!text) {
  if (Date.now() > deadline) fail("the page's #probe stayed empty for " + timeout + " ms");
  await sleep(100);
  const r = await call("Runtime.evaluate", { expression: "(document.getElementById('probe') || {}).textContent || ''", returnByValue: true });
  text = r.result && r.result.result ? r.result.result.value : "";
}
if (shot) {
  await sleep(300);  // the frame after the one probed, painted
  const r = await call("Page.captureScreenshot", { format: "png" });
  writeFileSync(shot, Buffer.from(r.result.data, "base64"));
}
console.log(text);
ws.close();
browser.kill("SIGTERM");
await sleep(200);
rmSync(profile, { recursive: true, force: true });
process.exit(0);
