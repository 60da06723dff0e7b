// What the browser test and the viewer benchmark share: nginx serving a
// folder on 127.0.0.1 with byte ranges and a request log, headless Chromium
// with the software GL path, the svdag tool, PNG comparison.

import { execFileSync, spawn } from "node:child_process";
import { cpSync, existsSync, mkdirSync, readFileSync, writeFileSync } from "node:fs";
import { createServer } from "node:net";
import { dirname, join, resolve } from "node:path";
import { fileURLToPath } from "node:url";
import { PNG } from "pngjs";

const here = dirname(fileURLToPath(import.meta.url));
export const VIEWER = resolve(here, "..");
export const REPO = resolve(VIEWER, "..", "..", "..");
export const SHARED = resolve(REPO, "..", "shared");
export const SVDAG = process.env.SVDAG ?? join(REPO, "build", "tools", "svdag");
export const CHROMIUM = process.env.CHROMIUM ?? "/usr/bin/chromium";
export const NGINX = process.env.NGINX ?? "/usr/sbin/nginx";
export const SPOT = join(SHARED, "data", "mesh_textured", "spot");

/** Why the browser test cannot run here, or null. */
export function missing() {
  if (!existsSync(SVDAG)) return `no svdag tool at ${SVDAG} (build it: cmake --build build --target svdag_tool)`;
  if (!existsSync(CHROMIUM)) return `no ${CHROMIUM} (Debian package chromium)`;
  if (!existsSync(NGINX)) return `no ${NGINX} (Debian package nginx)`;
  if (!existsSync(join(SPOT, "spot_triangulated.obj"))) return `no shared data at ${SPOT}`;
  if (!existsSync(join(VIEWER, "dist", "viewer.js"))) return "the viewer is not built (npm run build)";
  return null;
}

export function svdag(...args) {
  return execFileSync(SVDAG, args, { encoding: "utf8", stdio: ["ignore", "pipe", "pipe"] });
}

async function freePort() {
  return new Promise((resolvePort, reject) => {
    const s = createServer();
    s.once("error", reject);
    s.listen(0, "127.0.0.1", () => {
      const { port } = s.address();
      s.close(() => resolvePort(port));
    });
  });
}

/** nginx serving `root` (the viewer's page and dist/ are copied in), every
 * request logged as `METHOD URI "RANGE" STATUS BYTES`; `rate` (nginx
 * limit_rate, e.g. "1m") slows each response down to a link's speed. */
export async function startNginx(root, rate = "0") {
  // Copied, not linked: nginx's workers run as another user when the test
  // runs as root, and may not enter the checkout's folders (a clone in a
  // private temporary folder, as fresh-check makes).
  for (const name of ["index.html", "dist"]) {
    if (!existsSync(join(root, name))) cpSync(join(VIEWER, name), join(root, name), { recursive: true });
  }
  const port = await freePort();
  const conf = join(root, "..", "nginx.conf");
  const log = join(root, "..", "access.log");
  writeFileSync(log, "");
  writeFileSync(conf, `daemon off;
worker_processes 1;
pid ${join(root, "..", "nginx.pid")};
error_log ${join(root, "..", "error.log")};
events { worker_connections 64; }
http {
  types { text/html html; application/javascript js; application/json map; application/octet-stream svdag; }
  log_format ranges '$request_method $uri "$http_range" $status $body_bytes_sent';
  access_log ${log} ranges;
  client_body_temp_path ${join(root, "..")};
  proxy_temp_path ${join(root, "..")};
  fastcgi_temp_path ${join(root, "..")};
  uwsgi_temp_path ${join(root, "..")};
  scgi_temp_path ${join(root, "..")};
  server { listen 127.0.0.1:${port}; root ${root}; location ~ \.svdag$ { limit_rate ${rate}; } }
}
`);
  const child = spawn(NGINX, ["-c", conf, "-p", join(root, "..")], { stdio: ["ignore", "ignore", "pipe"] });
  let stderr = "";
  child.stderr.on("data", (d) => (stderr += d));
  const url = `http://127.0.0.1:${port}`;
  for (let i = 0; i < 100; i++) {
    try {
      const r = await fetch(`${url}/index.html`);
      if (r.ok) break;
    } catch {
      if (child.exitCode !== null) throw new Error(`nginx exited: ${stderr}`);
      await new Promise((r) => setTimeout(r, 50));
    }
  }
  const requests = () => readFileSync(log, "utf8").split("\n").filter(Boolean).map((line) => {
    const m = /^(\S+) (\S+) "([^"]*)" (\d+) (\d+)$/.exec(line);
    return { method: m[1], uri: m[2], range: m[3], status: Number(m[4]), bytes: Number(m[5]) };
  });
  return {
    url,
    requests,
    clearLog: () => writeFileSync(log, ""),
    stop: () => new Promise((r) => { child.once("exit", r); child.kill("SIGTERM"); }),
  };
}

export async function launchChromium() {
  const { default: puppeteer } = await import("puppeteer-core");
  return puppeteer.launch({
    executablePath: CHROMIUM,
    headless: true,
    args: ["--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--disable-gpu-driver-bug-workarounds"],
  });
}

export function readPng(path) {
  return PNG.sync.read(readFileSync(path));
}

export function pngFromDataUrl(url) {
  return PNG.sync.read(Buffer.from(url.split(",")[1], "base64"));
}

/** PSNR over RGB of two images of the same size, in dB. */
export function psnr(a, b) {
  if (a.width !== b.width || a.height !== b.height) throw new Error(`sizes differ: ${a.width}x${a.height} and ${b.width}x${b.height}`);
  let se = 0;
  for (let i = 0; i < a.width * a.height; i++) {
    for (let c = 0; c < 3; c++) {
      const e = a.data[4 * i + c] - b.data[4 * i + c];
      se += e * e;
    }
  }
  const mse = se / (3 * a.width * a.height);
  return mse === 0 ? Infinity : 10 * Math.log10((255 * 255) / mse);
}

/** Share of pixels that are not the background colour. */
export function coverage(png, background = [48, 52, 60]) {
  let hit = 0;
  for (let i = 0; i < png.width * png.height; i++) {
    if (png.data[4 * i] !== background[0] || png.data[4 * i + 1] !== background[1] || png.data[4 * i + 2] !== background[2]) hit++;
  }
  return hit / (png.width * png.height);
}

/** [start, end) of each range request; throws on a request without a
 * range, an answer other than 206, or two requests for the same bytes. */
export function rangesOf(requests, uri) {
  const ranges = [];
  for (const r of requests.filter((q) => q.uri === uri)) {
    const m = /^bytes=(\d+)-(\d+)$/.exec(r.range);
    if (!m) throw new Error(`a request for ${uri} without a byte range: ${JSON.stringify(r)}`);
    if (r.status !== 206) throw new Error(`a range request answered ${r.status}: ${JSON.stringify(r)}`);
    ranges.push([Number(m[1]), Number(m[2]) + 1]);
  }
  const sorted = [...ranges].sort((a, b) => a[0] - b[0]);
  for (let i = 1; i < sorted.length; i++) {
    if (sorted[i][0] < sorted[i - 1][1]) throw new Error(`bytes fetched twice: ranges [${sorted[i - 1]}) and [${sorted[i]})`);
  }
  return ranges;
}

export function ensureDir(path) {
  mkdirSync(path, { recursive: true });
  return path;
}
