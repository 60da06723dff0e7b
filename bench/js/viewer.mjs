// The viewer over a local HTTP server that answers every request after an
// added delay (a stand-in for network latency): time and bytes to the first
// coarse frame and to full detail, against the file size and against one
// plain download of the whole file over the same server.
//
//   node bench/js/viewer.mjs --svdag build/tools/svdag [--resolution 512] [--delays 0,20,50]
//
// Prints one line per file and delay: js_viewer file=.. delay_ms=.. key=value ...

import { execFileSync } from "node:child_process";
import { createServer } from "node:http";
import { mkdtempSync, readFileSync, rmSync } from "node:fs";
import { tmpdir } from "node:os";
import { dirname, extname, join, resolve } from "node:path";
import { fileURLToPath, pathToFileURL } from "node:url";

const here = dirname(fileURLToPath(import.meta.url));
const root = resolve(here, "..", "..");
const viewerDir = join(root, "bindings", "js", "viewer");
const { launchChromium } = await import(pathToFileURL(join(viewerDir, "test", "harness.mjs")).href);

const args = Object.fromEntries(process.argv.slice(2).reduce((a, v, i, all) => (v.startsWith("--") ? [...a, [v.slice(2), all[i + 1]]] : a), []));
const svdag = args.svdag ?? join(root, "build", "tools", "svdag");
const resolution = Number(args.resolution ?? 512);
const delays = (args.delays ?? "0,20,50").split(",").map(Number);
const spot = join(root, "..", "shared", "data", "mesh_textured", "spot");
const work = mkdtempSync(join(tmpdir(), "svdag-viewer-bench-"));

execFileSync(svdag, ["voxelize", join(spot, "spot_triangulated.obj"), join(work, "raw.svdag"), "--resolution", String(resolution), "--texture", join(spot, "spot_texture.png"), "--quiet"]);
execFileSync(svdag, ["encode", join(work, "raw.svdag"), join(work, "native-chunked.svdag"), "--codec", "native", "--error", "0.03", "--chunk", "65536", "--quiet"]);

const files = { "index.html": readFileSync(join(viewerDir, "index.html")), "dist/viewer.js": readFileSync(join(viewerDir, "dist", "viewer.js")) };
for (const f of ["raw.svdag", "native-chunked.svdag"]) files[f] = readFileSync(join(work, f));
const types = { ".html": "text/html", ".js": "application/javascript" };
let delay = 0;
let requests = 0;
const server = createServer((req, res) => {
  const name = decodeURIComponent(new URL(req.url, "http://x").pathname.slice(1));
  const body = files[name];
  const answer = () => {
    if (!body) { res.writeHead(404).end(); return; }
    if (name.endsWith(".svdag")) requests++;
    const m = /^bytes=(\d+)-(\d+)$/.exec(req.headers.range ?? "");
    if (!m) { res.writeHead(200, { "Content-Type": types[extname(name)] ?? "application/octet-stream", "Content-Length": body.length }).end(body); return; }
    const a = Number(m[1]), b = Math.min(Number(m[2]), body.length - 1);
    res.writeHead(206, { "Content-Range": `bytes ${a}-${b}/${body.length}`, "Content-Length": b - a + 1 }).end(body.subarray(a, b + 1));
  };
  if (name.endsWith(".svdag") && delay > 0) setTimeout(answer, delay);
  else answer();
});
await new Promise((r) => server.listen(0, "127.0.0.1", r));
const base = `http://127.0.0.1:${server.address().port}`;
const browser = await launchChromium();

for (const d of delays) {
  delay = d;
  for (const file of ["raw.svdag", "native-chunked.svdag"]) {
    const page = await browser.newPage();
    await page.setViewport({ width: 1000, height: 720 });
    await page.goto(`${base}/index.html?size=512`);
    // The baseline: the whole file in one request over the same server.
    const whole = await page.evaluate(async (u) => {
      const t0 = performance.now();
      const b = await (await fetch(u, { cache: "no-store" })).arrayBuffer();
      return { ms: performance.now() - t0, bytes: b.byteLength };
    }, `${base}/${file}`);
    requests = 0;
    await page.evaluate((u) => window.svdagViewer.openUrl(u), `${base}/${file}`);
    await page.waitForFunction(() => window.svdagViewer.events.some((e) => e.kind === "full") || window.svdagViewer.state === "error", { timeout: 300000, polling: 50 });
    const events = await page.evaluate(() => window.svdagViewer.events);
    const frames = await page.evaluate(() => window.svdagViewer.frames);
    const lastByte = Math.max(...events.filter((e) => ["level", "colors", "chunk"].includes(e.kind)).map((e) => e.ms));
    const coarse = events.find((e) => e.kind === "coarse");
    const full = events.find((e) => e.kind === "full");
    const size = files[file].length;
    console.log(`js_viewer file=${file} delay_ms=${d} file_bytes=${size} requests=${requests} ` +
      `first_frame_ms=${coarse.ms} first_frame_bytes=${coarse.bytes} first_frame_level=${coarse.level} ` +
      `full_ms=${full.ms} full_bytes=${full.bytes} full_bytes_share=${(full.bytes / size).toFixed(3)} ` +
      `last_byte_ms=${lastByte} frames=${frames} whole_download_ms=${whole.ms.toFixed(0)}`);
    await page.close();
  }
}
await browser.close();
server.close();
rmSync(work, { recursive: true, force: true });
