// The JavaScript decoder (bindings/js) against the C reference on the same
// files and inputs, interleaved round by round so that both see the same
// load: full open (validation and checksums), point queries one at a time,
// whole-stream colour decodes and random single decodes, per codec; and
// the zstd decoder the package uses (fzstd) against libzstd in WASM
// (zstddec), on the largest zstd section of a file.
//
//   node bench/js/decoder.mjs --svdag build/tools/svdag --peer build/bench/bench_js_peer
//        [--resolution 1024] [--rounds 3] [--queries 1000000]
//
// Prints one line per figure: js_decoder codec=.. key=value ...

import { execFileSync } from "node:child_process";
import { mkdtempSync, readFileSync, rmSync, writeFileSync } from "node:fs";
import { tmpdir } from "node:os";
import { dirname, join, resolve } from "node:path";
import { fileURLToPath, pathToFileURL } from "node:url";

const here = dirname(fileURLToPath(import.meta.url));
const root = resolve(here, "..", "..");
const pkg = join(root, "bindings", "js");
const { SvdagReader, CodedStream, RawStream } = await import(pathToFileURL(join(pkg, "dist", "index.js")).href);
const { decompress } = await import(pathToFileURL(join(pkg, "node_modules", "fzstd", "esm", "index.mjs")).href);
const { ZSTDDecoder } = await import(pathToFileURL(join(pkg, "node_modules", "zstddec", "dist", "zstddec.mjs")).href);

const args = Object.fromEntries(process.argv.slice(2).reduce((a, v, i, all) => (v.startsWith("--") ? [...a, [v.slice(2), all[i + 1]]] : a), []));
const svdag = args.svdag ?? join(root, "build", "tools", "svdag");
const peer = args.peer ?? join(root, "build", "bench", "bench_js_peer");
const resolution = Number(args.resolution ?? 1024);
const rounds = Number(args.rounds ?? 3);
const queryCount = Number(args.queries ?? 1000000);
const spot = join(root, "..", "shared", "data", "mesh_textured", "spot");
const work = mkdtempSync(join(tmpdir(), "svdag-js-bench-"));

const now = () => performance.now() / 1000;
function best(f) {
  const t0 = now();
  const r = f();
  return [now() - t0, r];
}

// Files: the textured mesh voxelized, its colours re-encoded with each codec.
execFileSync(svdag, ["voxelize", join(spot, "spot_triangulated.obj"), join(work, "raw.svdag"), "--resolution", String(resolution), "--texture", join(spot, "spot_texture.png"), "--threads", "2", "--quiet"]);
execFileSync(svdag, ["voxelize", join(spot, "spot_triangulated.obj"), join(work, "zstd.svdag"), "--resolution", String(resolution), "--texture", join(spot, "spot_texture.png"), "--threads", "2", "--zstd", "19", "--quiet"]);
const codecs = ["raw", "legacy-ib", "fixed-ia", "native"];
for (const codec of codecs.slice(1)) {
  execFileSync(svdag, ["encode", join(work, "raw.svdag"), join(work, `${codec}.svdag`), "--codec", codec, "--error", "0.03", "--quiet"]);
}

// Inputs shared with the peer: points (half set voxels, half anywhere) and
// random attribute indices, from a fixed seed.
let seed = 12345;
const random = () => ((seed = (Math.imul(seed, 1664525) + 1013904223) >>> 0) / 4294967296);
const base = SvdagReader.open(new Uint8Array(readFileSync(join(work, "raw.svdag"))));
const voxels = [];
base.forEachVoxel(0, (x, y, z) => voxels.push(x, y, z));
const points = new Uint32Array(3 * queryCount);
const n = 2 ** base.info.depth;
for (let i = 0; i < queryCount; i++) {
  if (i % 2 === 0) {
    const v = Math.floor(random() * (voxels.length / 3));
    points.set(voxels.slice(3 * v, 3 * v + 3), 3 * i);
  } else {
    for (let a = 0; a < 3; a++) points[3 * i + a] = Math.floor(random() * n);
  }
}
const indices = new BigUint64Array(queryCount);
const indicesNumber = new Float64Array(queryCount);
for (let i = 0; i < queryCount; i++) {
  indicesNumber[i] = Math.floor(random() * base.info.attributeCount);
  indices[i] = BigInt(indicesNumber[i]);
}
writeFileSync(join(work, "points.bin"), new Uint8Array(points.buffer));
writeFileSync(join(work, "indices.bin"), new Uint8Array(indices.buffer));

function jsRound(bytes) {
  const [open, reader] = best(() => SvdagReader.open(bytes));
  const [query, found] = best(() => {
    let f = 0;
    for (let i = 0; i < queryCount; i++) {
      const index = reader.attributeIndex(0, points[3 * i], points[3 * i + 1], points[3 * i + 2]);
      if (index !== null) f += 1 + (index & 1);
    }
    return f;
  });
  const s = reader.stream(0);
  const [all, out] = best(() => {
    if (!(s instanceof CodedStream)) return s.data.slice();
    const out = new Uint8Array(3 * s.elementCount);
    for (let k = 0; k < s.chunks.length; k++) s.decodeChunk(k, out.subarray(3 * s.chunks[k].firstElement));
    return out;
  });
  let sum = 0;
  for (let i = 0; i < out.length; i++) sum += out[i];
  const element = new Uint8Array(3);
  const [single, randomSum] = best(() => {
    let total = 0;
    for (let i = 0; i < queryCount; i++) {
      reader.decodeInto(0, indicesNumber[i], element, 0);
      total += element[0] + element[1] + element[2];
    }
    return total;
  });
  return { open, query, found, all, single, sum: sum + randomSum, elements: s.elementCount };
}

function peerRound(file) {
  const line = execFileSync(peer, [file, join(work, "points.bin"), join(work, "indices.bin"), "1"], { encoding: "utf8" });
  return Object.fromEntries(line.trim().split(" ").slice(1).map((kv) => kv.split("=")).map(([k, v]) => [k, Number(v)]));
}

for (const codec of codecs) {
  const file = join(work, `${codec}.svdag`);
  const bytes = new Uint8Array(readFileSync(file));
  const js = { open: Infinity, query: Infinity, all: Infinity, single: Infinity };
  const c = { open_ms: Infinity, query_mps: 0, decode_all_mps: 0, decode_random_mps: 0 };
  let check = null;
  for (let r = 0; r < rounds; r++) {
    const j = jsRound(bytes);
    for (const k of ["open", "query", "all", "single"]) js[k] = Math.min(js[k], j[k]);
    const p = peerRound(file);
    c.open_ms = Math.min(c.open_ms, p.open_ms);
    c.query_mps = Math.max(c.query_mps, p.query_mps);
    c.decode_all_mps = Math.max(c.decode_all_mps, p.decode_all_mps);
    c.decode_random_mps = Math.max(c.decode_random_mps, p.decode_random_mps);
    check = { jsFound: j.found, cFound: p.found, jsSum: j.sum, cSum: p.sum, elements: j.elements };
  }
  if (check.jsFound !== check.cFound || check.jsSum !== check.cSum) {
    console.error(`js_decoder: ${codec}: the answers differ from the C reference (found ${check.jsFound} / ${check.cFound}, sum ${check.jsSum} / ${check.cSum})`);
    process.exitCode = 1;
  }
  const jsQuery = queryCount / js.query / 1e6, jsAll = check.elements / js.all / 1e6, jsSingle = queryCount / js.single / 1e6;
  console.log(`js_decoder codec=${codec} file_bytes=${bytes.length} elements=${check.elements} ` +
    `open_ms_js=${(js.open * 1e3).toFixed(2)} open_ms_c=${c.open_ms.toFixed(2)} open_ratio=${(c.open_ms / (js.open * 1e3)).toFixed(3)} ` +
    `query_mps_js=${jsQuery.toFixed(3)} query_mps_c=${c.query_mps.toFixed(3)} query_ratio=${(jsQuery / c.query_mps).toFixed(3)} ` +
    `decode_all_mps_js=${jsAll.toFixed(2)} decode_all_mps_c=${c.decode_all_mps.toFixed(2)} decode_all_ratio=${(jsAll / c.decode_all_mps).toFixed(3)} ` +
    `decode_random_mps_js=${jsSingle.toFixed(3)} decode_random_mps_c=${c.decode_random_mps.toFixed(3)} decode_random_ratio=${(jsSingle / c.decode_random_mps).toFixed(3)} ` +
    `same_answers=${check.jsFound === check.cFound && check.jsSum === check.cSum ? 1 : 0}`);
}

// zstd: the largest zstd section of the --zstd file, fzstd against zstddec.
{
  const bytes = new Uint8Array(readFileSync(join(work, "zstd.svdag")));
  const r = SvdagReader.streaming();
  r.append(bytes.subarray(0, 64 + 48 * new DataView(bytes.buffer).getUint32(32, true)));
  const entry = r.directory.filter((e) => e.codec === 1).sort((a, b) => b.decodedLength - a.decodedLength)[0];
  const frame = bytes.subarray(entry.offset, entry.offset + entry.storedLength);
  const zd = new ZSTDDecoder();
  await zd.init();
  let fz = Infinity, wz = Infinity;
  for (let k = 0; k < 5; k++) {
    fz = Math.min(fz, best(() => decompress(frame))[0]); // the path the package takes for a frame with its content size
    wz = Math.min(wz, best(() => zd.decode(frame, entry.decodedLength))[0]);
  }
  const mb = entry.decodedLength / 1e6;
  console.log(`js_zstd section_type=0x${entry.type.toString(16)} stored_bytes=${entry.storedLength} decoded_bytes=${entry.decodedLength} ` +
    `fzstd_mbps=${(mb / fz).toFixed(1)} zstddec_mbps=${(mb / wz).toFixed(1)} fzstd_ratio=${(wz / fz).toFixed(3)}`);
}

// xxh64 (every section's checksum at open) in JavaScript.
{
  const { xxh64 } = await import(pathToFileURL(join(pkg, "dist", "index.js")).href);
  const data = new Uint8Array(64 << 20).map((_, i) => (i * 2654435761) >>> 24);
  let t = Infinity;
  for (let k = 0; k < 3; k++) t = Math.min(t, best(() => xxh64(data))[0]);
  console.log(`js_xxh64 mbps=${(data.length / 1e6 / t).toFixed(1)}`);
}
rmSync(work, { recursive: true, force: true });
