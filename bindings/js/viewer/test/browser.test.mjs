// The viewer in headless Chromium (WebGL2 on SwiftShader) against nginx on
// 127.0.0.1: a shared textured mesh voxelized by `svdag voxelize`, shown
// coarse to fine, compared with `svdag render` of the same view.
//
// PSNR threshold: 40 dB. Measured here, the viewer matches `svdag render`
// at 66-68 dB at full detail (a handful of silhouette pixels differ: the
// shader steps rays in float32, the tool in float64). Real defects measured
// against the same reference fall far below: the camera turned by 0.25
// degrees 25 dB, zoomed by 0.5% 24.7 dB, one level too coarse 23.7 dB,
// flat instead of lambert shading 19.7 dB. 40 dB is what about 26 pixels of
// 512^2 flipping from black to white would give.
//
// SVDAG_UPDATE_IMAGES=1 copies the screenshots to docs/images/;
// SVDAG_KEEP_SHOTS=1 keeps them and the references in the temporary folder.

import { test, before, after } from "node:test";
import assert from "node:assert/strict";
import { copyFileSync, mkdtempSync, readFileSync, rmSync, writeFileSync } from "node:fs";
import { tmpdir } from "node:os";
import { join } from "node:path";
import { coverage, ensureDir, launchChromium, missing, pngFromDataUrl, psnr, rangesOf, readPng, REPO, SPOT, startNginx, svdag } from "./harness.mjs";

const PSNR_MIN = 40;
const SIZE = 512;
const skip = missing() ?? false;
const work = mkdtempSync(join(tmpdir(), "svdag-viewer-"));
const root = ensureDir(join(work, "www"));
const shots = ensureDir(join(work, "shots"));
let server, browser;

before(async () => {
  if (skip) return;
  svdag("voxelize", join(SPOT, "spot_triangulated.obj"), join(root, "spot.svdag"), "--resolution", "512", "--texture", join(SPOT, "spot_texture.png"), "--quiet");
  svdag("encode", join(root, "spot.svdag"), join(root, "spot-native.svdag"), "--codec", "native", "--chunk", "65536", "--quiet");
  svdag("voxelize", join(SPOT, "spot_triangulated.obj"), join(root, "spot-normals.svdag"), "--resolution", "256", "--texture", join(SPOT, "spot_texture.png"), "--normals", "--quiet");
  // A malformed twin: one byte of a geometry level changed, so its
  // section checksum no longer matches [DIR-005].
  const bad = readFileSync(join(root, "spot.svdag"));
  bad[20000] ^= 0x10;
  writeFileSync(join(root, "bad.svdag"), bad);
  // A link of 512 KB/s: on loopback every level would be in before the
  // first animation frame, and the first frame would already be the finest
  // (the geometry of the test file is 428 KB: 0.8 s at this rate).
  server = await startNginx(root, "512k");
  browser = await launchChromium();
});

after(async () => {
  if (browser) await browser.close();
  if (server) await server.stop();
  if (process.env.SVDAG_KEEP_SHOTS === "1") console.log(`screenshots and references kept in ${shots}`);
  else rmSync(work, { recursive: true, force: true });
});

async function openViewer(query) {
  const page = await browser.newPage();
  const errors = [];
  page.on("pageerror", (e) => errors.push(e.message));
  await page.setViewport({ width: 1000, height: 720 });
  await page.goto(`${server.url}/index.html?size=${SIZE}&${query}`);
  return { page, errors };
}

async function waitFor(page, kind, timeout = 240000) {
  await page.waitForFunction((k) => window.svdagViewer && (window.svdagViewer.events.some((e) => e.kind === k) || window.svdagViewer.state === "error"), { timeout, polling: 100 }, kind);
  const state = await page.evaluate(() => ({ state: window.svdagViewer.state, error: window.svdagViewer.error }));
  assert.notEqual(state.state, "error", state.error);
}

async function canvasShot(page, name) {
  const path = join(shots, name);
  await (await page.$("#canvas")).screenshot({ path });
  return readPng(path);
}

function reference(file, name, ...args) {
  const path = join(shots, name);
  svdag("render", join(root, file), path, "--size", `${SIZE}x${SIZE}`, "--quiet", ...args);
  return readPng(path);
}

function publish(name, as) {
  if (process.env.SVDAG_UPDATE_IMAGES === "1") copyFileSync(join(shots, name), join(REPO, "docs", "images", as));
}

test("the viewer streams a voxelized mesh coarse to fine and matches svdag render", { skip }, async () => {
  const { page, errors } = await openViewer("url=spot.svdag&keepFirstFrame=1");
  await waitFor(page, "full");
  const events = await page.evaluate(() => window.svdagViewer.events);
  const levels = events.filter((e) => e.kind === "level");
  const coarse = events.find((e) => e.kind === "coarse");
  const full = events.find((e) => e.kind === "full");
  const fileSize = readFileSync(join(root, "spot.svdag")).length;
  // Coarse first: the first frame shows a coarse level, long before the end.
  assert.equal(levels.length, 8);
  assert.ok(coarse.level < 9, `the first frame shows level ${coarse.level}`);
  assert.ok(coarse.bytes < fileSize / 5, `first frame after ${coarse.bytes} of ${fileSize} bytes`);
  assert.ok(levels.every((e, i) => i === 0 || e.bytes > levels[i - 1].bytes), "levels arrive one by one, bytes growing");
  // What the viewer counts is what went over the wire: every byte but the
  // padding between sections.
  const fetched = rangesOf(server.requests(), "/spot.svdag").reduce((n, [a, b]) => n + b - a, 0);
  assert.equal(full.bytes, fetched);
  assert.ok(fileSize - fetched < 64 * 13, `${fileSize - fetched} bytes not fetched`);
  const status = await page.$eval("#status", (e) => e.textContent);
  assert.match(status, /level 9 of 9 \(8\/8 level sections\)/);

  const firstUrl = await page.evaluate(() => window.svdagViewer.firstFrame);
  writeFileSync(join(shots, "viewer-spot-first-frame.png"), Buffer.from(firstUrl.split(",")[1], "base64"));
  const first = pngFromDataUrl(firstUrl);
  console.log(`first frame: grid level ${coarse.level} after ${coarse.bytes} bytes, ${coarse.ms} ms`);
  assert.ok(coverage(first) > 0.01, "the first coarse frame shows something");

  const shot = await canvasShot(page, "viewer-spot-full.png");
  const ref = reference("spot.svdag", "render-spot-full.png");
  const full_psnr = psnr(shot, ref);
  console.log(`full detail: PSNR ${full_psnr.toFixed(2)} dB against svdag render`);
  assert.ok(full_psnr >= PSNR_MIN, `full detail: PSNR ${full_psnr.toFixed(2)} dB < ${PSNR_MIN}`);

  // The first coarse level, and a middle one, through the LOD choice.
  for (const level of [coarse.level, 5]) {
    await page.evaluate((l) => window.svdagViewer.setLod(l), level);
    const lodShot = await canvasShot(page, `viewer-spot-level${level}.png`);
    const lodRef = reference("spot.svdag", `render-spot-level${level}.png`, "--level", String(level));
    const p = psnr(lodShot, lodRef);
    console.log(`level ${level}: PSNR ${p.toFixed(2)} dB against svdag render --level ${level}`);
    assert.ok(p >= PSNR_MIN, `level ${level}: PSNR ${p.toFixed(2)} dB < ${PSNR_MIN}`);
    assert.ok(psnr(lodShot, shot) < 35, `level ${level} differs from full detail`);
  }
  await page.screenshot({ path: join(shots, "viewer-page.png") });
  publish("viewer-spot-full.png", "viewer-spot-full.png");
  publish("viewer-spot-level5.png", "viewer-spot-level5.png");
  publish("viewer-page.png", "viewer-page.png");
  publish("viewer-spot-first-frame.png", "viewer-spot-first-frame.png");

  // Range requests only, each byte fetched once.
  const ranges = rangesOf(server.requests(), "/spot.svdag");
  assert.deepEqual(ranges[0], [0, 64], "the header first");
  assert.deepEqual(errors, []);
  await page.close();
});

test("a chunked colour stream is fetched chunk by chunk, only the chunks in view", { skip }, async () => {
  server.clearLog();
  const info = svdag("info", join(root, "spot-native.svdag"));
  const chunkCount = Number(/(\d+) chunks/.exec(info)[1]);
  assert.ok(chunkCount >= 8);
  const { page, errors } = await openViewer("url=spot-native.svdag&azimuth=45&elevation=35.26438968275466&zoom=5");
  await waitFor(page, "full");
  const shot = await canvasShot(page, "viewer-spot-native-zoom5.png");
  const ref = reference("spot-native.svdag", "render-spot-native-zoom5.png", "--zoom", "5");
  const p = psnr(shot, ref);
  console.log(`chunked, zoom 5: PSNR ${p.toFixed(2)} dB against svdag render --zoom 5`);
  assert.ok(p >= PSNR_MIN, `PSNR ${p.toFixed(2)} dB < ${PSNR_MIN}`);
  const requests = server.requests();
  const ranges = rangesOf(requests, "/spot-native.svdag");
  const loaded = await page.evaluate(() => Number(/colour chunks (\d+)\//.exec(document.getElementById("status").textContent)[1]));
  console.log(`chunks fetched for the zoomed view: ${loaded} of ${chunkCount}`);
  assert.ok(loaded > 0 && loaded < chunkCount, `${loaded} of ${chunkCount} chunks`);
  // header, directory, the sections to level 0, 7 more levels, the chunk
  // index with the stream header, and one request per chunk.
  assert.equal(ranges.length, 3 + 7 + 1 + loaded);
  publish("viewer-spot-native-zoom5.png", "viewer-spot-native-zoom5.png");
  assert.deepEqual(errors, []);
  await page.close();
});

test("stored normals light the voxels as svdag render lights them", { skip }, async () => {
  const { page, errors } = await openViewer("url=spot-normals.svdag");
  await waitFor(page, "full");
  assert.equal(await page.$eval("#shading", (e) => e.value), "2", "lambert with the stored normals is the default when the file has them");
  const shot = await canvasShot(page, "viewer-spot-normals.png");
  const p = psnr(shot, reference("spot-normals.svdag", "render-spot-normals.png"));
  console.log(`stored normals: PSNR ${p.toFixed(2)} dB against svdag render`);
  assert.ok(p >= PSNR_MIN, `PSNR ${p.toFixed(2)} dB < ${PSNR_MIN}`);
  // The normal channels shown as colours differ from the colours.
  await page.select("#stream", "0:3");
  await page.evaluate(() => window.svdagViewer.whenIdle());
  const normals = await canvasShot(page, "viewer-spot-normals-as-colour.png");
  assert.ok(psnr(normals, shot) < 30);
  assert.deepEqual(errors, []);
  await page.close();
});

test("a malformed file shows its error in the page", { skip }, async () => {
  const { page } = await openViewer("url=bad.svdag");
  await page.waitForFunction(() => window.svdagViewer.state === "error", { timeout: 60000 });
  const message = await page.$eval("#error", (e) => (e.hidden ? "" : e.textContent));
  assert.match(message, /checksum \[DIR-005\]/);
  await page.screenshot({ path: join(shots, "viewer-error.png") });
  publish("viewer-error.png", "viewer-error.png");
  await page.close();
});

test("a missing file shows an error rather than a blank canvas", { skip }, async () => {
  const { page } = await openViewer("url=missing.svdag");
  await page.waitForFunction(() => window.svdagViewer.state === "error", { timeout: 60000 });
  assert.match(await page.$eval("#error", (e) => e.textContent), /404/);
  await page.close();
});
