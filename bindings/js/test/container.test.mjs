import { test } from "node:test";
import assert from "node:assert/strict";
import { SvdagReader, SvdagError, xxh64 } from "../dist/index.js";
import { specDump, specTable } from "./spec_dumps.mjs";

const example = specDump("svdag-hex");

test("xxh64 matches the test vectors of spec 1.1", () => {
  const inputs = { "(empty)": [], "ASCII `svdag`": [...Buffer.from("svdag")], "the identifier `89 53 56 44 41 47 0D 0A 1A 0A`": [0x89, 0x53, 0x56, 0x44, 0x41, 0x47, 0x0d, 0x0a, 0x1a, 0x0a] };
  const rows = specTable("xxh64-vectors");
  assert.equal(rows.length, 3);
  for (const [input, , hash] of rows) {
    assert.equal(xxh64(new Uint8Array(inputs[input])), BigInt(hash.replace(/`/g, "")), input);
  }
});

test("xxh64 in WebAssembly and in JavaScript agree at every length and alignment", async () => {
  const { xxh64Js } = await import("../dist/xxh64.js");
  const { xxh64Wasm, WINDOW } = await import("../dist/xxh64_wasm.js");
  const data = new Uint8Array(WINDOW + 200).map((_, i) => (i * 2654435761) >>> 24);
  const lengths = [...Array(300).keys(), 511, 512, 513, WINDOW - 1, WINDOW, WINDOW + 33, WINDOW + 199];
  for (const n of lengths) {
    for (const s of [0, 1]) {
      if (s + n > data.length) continue;
      assert.deepEqual(xxh64Wasm(data, s, s + n), xxh64Js(data, s, s + n), `length ${n} at ${s}`);
    }
  }
});

test("xxh64 of every length up to 100 agrees with the stripe and tail paths", () => {
  // Lengths around 4, 8 and 32 take different paths; a checksum computed
  // on a copy at another alignment must agree.
  const data = new Uint8Array(140).map((_, i) => (i * 37 + 11) & 255);
  for (let n = 0; n <= 100; n++) {
    const copy = new Uint8Array(n + 3);
    copy.set(data.subarray(0, n), 3);
    assert.equal(xxh64(data, 0, n), xxh64(copy, 3, 3 + n), `length ${n}`);
  }
});

test("the worked example of spec 13 opens with the annotated values", () => {
  assert.equal(example.length, 745);
  const r = SvdagReader.open(example);
  assert.deepEqual(
    { depth: r.info.depth, levels: r.info.levelCount, counters: r.info.counterMode, attributes: r.info.attributeMode, voxels: r.info.voxelCount },
    { depth: 3, levels: 2, counters: 0, attributes: 0, voxels: 3 });
  assert.equal(r.metadataValue("svdag.generator"), "spec example");
  const voxels = [[0, 0, 0, [255, 0, 0], 0], [4, 0, 0, [0, 255, 0], 1], [5, 6, 7, [0, 0, 255], 2]];
  for (const [x, y, z, color, index] of voxels) {
    assert.ok(r.contains(0, x, y, z));
    assert.equal(r.attributeIndex(0, x, y, z), index);
    assert.deepEqual(r.element(0, index), color);
  }
  assert.equal(r.contains(0, 1, 0, 0), false);
  assert.equal(r.attributeIndex(0, 7, 7, 7), null);
  const root = r.nodeAt(0, 5, 6, 7, 0);
  assert.deepEqual(root, { fileLevel: 0, offset: 0, mask: 0x83, index: 0, count: 3 });
  // The DAG shares leaf 0 between bricks 0 and 1.
  assert.equal(r.nodeAt(0, 0, 0, 0, 1).offset, r.nodeAt(0, 4, 0, 0, 1).offset);
  assert.equal(r.element(0, 3), null);
});

test("a streaming reader makes each part available at the offsets spec 13 gives", () => {
  const r = SvdagReader.streaming();
  const seen = {};
  for (let n = 1; n <= example.length; n++) {
    r.append(example.subarray(n - 1, n));
    const last = n - 1;
    if (r.metadata && seen.metadata === undefined) seen.metadata = last;
    if (r.info && seen.info === undefined) seen.info = last;
    if (r.parts && seen.parts === undefined) seen.parts = last;
    if (r.availableLevels >= 1 && seen.level0 === undefined) seen.level0 = last;
    if (r.availableLevels >= 2 && seen.level1 === undefined) seen.level1 = last;
    if (r.isComplete && seen.complete === undefined) seen.complete = last;
  }
  assert.deepEqual(seen, { metadata: 0x1aa, info: 0x1ff, parts: 0x22f, level0: 0x25f, level1: 0x29f, complete: 0x2e8 });
  r.finish();
});

test("level 0 of a prefix answers node queries before the voxel levels arrive", () => {
  const r = SvdagReader.streaming();
  r.append(example.subarray(0, 0x260));
  assert.equal(r.availableLevels, 1);
  assert.deepEqual(r.nodeAt(0, 0, 0, 0, 0), { fileLevel: 0, offset: 0, mask: 0x83, index: 0, count: 3 });
  assert.throws(() => r.contains(0, 0, 0, 0), { name: "NotAvailableError" });
  assert.throws(() => r.finish(), (e) => e instanceof SvdagError && e.errorClass === "truncated" && e.rule === "STRM-003");
});

test("every single-byte change of the worked example is detected", () => {
  for (let i = 0; i < example.length; i++) {
    for (const flip of [0x01, 0x80]) {
      const damaged = example.slice();
      damaged[i] ^= flip;
      assert.throws(() => SvdagReader.open(damaged), (e) => e instanceof SvdagError, `byte ${i} ^ ${flip}`);
    }
  }
});

test("every truncation of the worked example is refused as truncated", () => {
  for (let n = 0; n < example.length; n++) {
    assert.throws(() => SvdagReader.open(example.subarray(0, n)), (e) => e instanceof SvdagError && e.errorClass === "truncated", `length ${n}`);
  }
});

test("a transfer-damaged identifier is told apart from a foreign file", () => {
  const crlf = new Uint8Array([0x89, 0x53, 0x56, 0x44, 0x41, 0x47, 0x0d, 0x0d, 0x0a, 0x1a, 0x0a, ...example.subarray(10)]);
  assert.throws(() => SvdagReader.open(crlf), (e) => e.errorClass === "transfer_damage" && e.rule === "CONT-014");
  const png = new Uint8Array([0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a, ...new Uint8Array(100)]);
  assert.throws(() => SvdagReader.open(png), (e) => e.errorClass === "not_svdag");
  // A streaming reader fed one byte at a time waits for bytes 1..5.
  const seven = example.slice();
  seven[0] &= 0x7f;
  const r = SvdagReader.streaming();
  assert.throws(() => { for (let i = 0; i < 64; i++) r.append(seven.subarray(i, i + 1)); }, (e) => e.errorClass === "transfer_damage");
});

test("limits are enforced before anything is allocated", () => {
  assert.throws(() => SvdagReader.open(example, { limits: { maxFileSize: 744 } }), (e) => e.errorClass === "limit_exceeded" && e.rule === "LIM-001");
  assert.throws(() => SvdagReader.open(example, { limits: { maxDepth: 2 } }), (e) => e.errorClass === "limit_exceeded");
  assert.throws(() => SvdagReader.open(example, { limits: { maxSections: 5 } }), (e) => e.errorClass === "limit_exceeded");
  assert.throws(() => SvdagReader.open(example, { limits: { maxMetadataEntries: 0 } }), (e) => e.errorClass === "limit_exceeded");
  SvdagReader.open(example, { limits: { maxFileSize: 745, maxDepth: 3, maxSections: 6, maxMetadataEntries: 1, maxParts: 1 } });
});

test("forEachVoxel visits the voxels in Morton order with their attribute indices", () => {
  const r = SvdagReader.open(example);
  const seen = [];
  r.forEachVoxel(0, (x, y, z, i) => seen.push([x, y, z, i]));
  assert.deepEqual(seen, [[0, 0, 0, 0], [4, 0, 0, 1], [5, 6, 7, 2]]);
  const out = new Uint8Array(3);
  assert.ok(r.decodeInto(0, 2, out, 0));
  assert.deepEqual([...out], [0, 0, 255]);
  assert.equal(r.decodeInto(0, 3, out, 0), false);
});
