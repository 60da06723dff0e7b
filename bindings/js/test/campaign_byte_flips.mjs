// A campaign outside CI (bindings/js/README.md): random bit flips in the
// positive conformance vectors, with the checksums recomputed 9 times in 10
// so that the structural checks run, then an open and random queries. Every
// failure must be an SvdagError: anything else (a TypeError, a RangeError)
// is a decoder bug.
//
//   node test/campaign_byte_flips.mjs [SEED] [SECONDS]   (vectors from make test-release)

import { SvdagReader, SvdagError, xxh64 } from "../dist/index.js";
import { readFileSync, readdirSync, existsSync } from "node:fs";
import { dirname, join } from "node:path";
import { fileURLToPath } from "node:url";
const V = join(dirname(fileURLToPath(import.meta.url)), "..", "..", "..", "build", "conformance", "vectors");
let seed = Number(process.argv[2] ?? 1);
const rnd = () => ((seed = (Math.imul(seed, 1664525) + 1013904223) >>> 0) / 4294967296);
const files = readdirSync(V).filter((d) => existsSync(`${V}/${d}/file.svdag`) && !d.startsWith("malformed")).map((d) => [d, new Uint8Array(readFileSync(`${V}/${d}/file.svdag`))]).filter(([, b]) => b.length < 300000);
let runs = 0, bad = 0; const t0 = Date.now();
const kinds = {};
while (Date.now() - t0 < Number(process.argv[3] ?? 60) * 1000) {
  const [name, orig] = files[Math.floor(rnd() * files.length)];
  const b = orig.slice();
  const flips = 1 + Math.floor(rnd() * 3);
  for (let k = 0; k < flips; k++) b[Math.floor(rnd() * b.length)] ^= 1 << Math.floor(rnd() * 8);
  // Recompute the checksums the flips broke, so that the structural checks run.
  if (rnd() < 0.9 && b.length >= 64) {
    const v = new DataView(b.buffer);
    const count = v.getUint32(32, true);
    if (64 + 48 * count <= b.length && count < 4096) {
      for (let i = 0; i < count; i++) {
        const at = 64 + 48 * i;
        const off = Number(v.getBigUint64(at + 8, true)), len = Number(v.getBigUint64(at + 16, true));
        if (off + len <= b.length) v.setBigUint64(at + 40, xxh64(b, off, off + len), true);
      }
      v.setBigUint64(48, xxh64(b, 64, 64 + 48 * count), true);
    }
    v.setBigUint64(56, xxh64(b, 0, 56), true);
  }
  {
    try {
      const r = SvdagReader.open(b, { eagerStreams: true });
      // Exercise queries.
      const p = r.parts[0];
      for (let q = 0; q < 50; q++) {
        const n = 2 ** p.depth; const x = Math.floor(rnd() * n), y = Math.floor(rnd() * n), z = Math.floor(rnd() * n);
        r.contains(0, x, y, z);
        if (r.info.counterMode !== 2) { r.attributeIndex(0, x, y, z); for (const [i] of r.streams) r.element(i, Math.floor(rnd() * r.info.attributeCount)); }
        r.nodeAt(0, x, y, z, Math.floor(rnd() * (p.depth + 1)));
      }
    } catch (e) {
      if (!(e instanceof SvdagError)) { bad++; if (bad < 10) console.log(name, e.stack.split("\n").slice(0, 3).join(" | ")); }
      else kinds[e.rule] = (kinds[e.rule] ?? 0) + 1;
    }
  }
  runs++;
}
console.log("runs", runs, "non-SvdagError", bad, "rejections by rule", JSON.stringify(kinds));
process.exitCode = bad ? 1 : 0;
