import { test } from "node:test";
import assert from "node:assert/strict";
import { execFileSync } from "node:child_process";
import { existsSync, mkdtempSync, readFileSync, rmSync, writeFileSync } from "node:fs";
import { tmpdir } from "node:os";
import { join } from "node:path";
import { MemorySource, RangeReader, SvdagError, SvdagReader } from "../dist/index.js";
import { CodedTree } from "../dist/coded_geometry.js";
import { REPO, SPEC } from "./spec_dumps.mjs";

/** The table of worked bytes of spec 7.5: [level, masks, section bytes]. */
function workedBytes() {
  const block = SPEC.slice(SPEC.indexOf("**Worked bytes.**"));
  const rows = [];
  for (const line of block.split("\n").slice(1)) {
    if (!line.startsWith("|")) { if (rows.length) break; continue; }
    const cells = line.split("|").slice(1, -1).map((c) => c.trim());
    if (!/^\d+$/.test(cells[0])) continue;
    const masks = [...cells[1].matchAll(/`([0-9a-f ]+)`/g)].flatMap((m) => m[1].split(" ").map((h) => parseInt(h, 16)));
    const bytes = Uint8Array.from(cells[2].replace(/`/g, "").trim().split(/\s+/).map((h) => parseInt(h, 16)));
    rows.push([Number(cells[0]), masks, bytes]);
  }
  return rows;
}

test("the worked bytes of spec 7.5 decode to the masks the spec gives", () => {
  const rows = workedBytes();
  assert.equal(rows.length, 3);
  const tree = new CodedTree(3, [{ rootLevel: 0, nonEmpty: true }]);
  for (const [level, masks, bytes] of rows) {
    const view = new DataView(bytes.buffer);
    assert.equal(tree.nextCount(), Number(view.getBigUint64(0, true)), `node_count of level ${level}`);
    assert.equal(Number(view.getBigUint64(8, true)), bytes.length - 16);
    assert.ok(tree.decodeNext(bytes.subarray(16)), `level ${level} decodes`);
    assert.deepEqual([...tree.levelMasks(level)], masks, `masks of level ${level}`);
  }
  assert.equal(tree.partVoxels(0), 7);
});

test("a coded stream cut short or not starting with 0 does not decode", () => {
  const [, , bytes] = workedBytes()[2];
  for (const coded of [bytes.subarray(16, 20), Uint8Array.from([1, ...bytes.subarray(17)])]) {
    const tree = new CodedTree(3, [{ rootLevel: 0, nonEmpty: true }]);
    for (const [, , b] of workedBytes().slice(0, 2)) {
      tree.nextCount();
      assert.ok(tree.decodeNext(b.subarray(16)));
    }
    tree.nextCount();
    assert.equal(tree.decodeNext(coded), false);
  }
});

// The same voxels through the svdag tool of the Release build in both forms
// of the geometry: every answer of the coded file equals the DAG file's.
const tool = join(REPO, "build", "tools", "svdag");

function blobs(seed, count, size) {
  let s = seed;
  const next = () => (s = (s * 1103515245 + 12345) >>> 0) >>> 8;
  const voxels = new Map();
  while (voxels.size < count) {
    const cx = next() % size, cy = next() % size, cz = next() % size;
    for (let k = 0; k < 60 && voxels.size < count; k++) {
      const v = [(cx + next() % 9) % size, (cy + next() % 9) % size, (cz + next() % 9) % size];
      voxels.set(v.join(" "), [...v, next() % 256, next() % 256, next() % 256]);
    }
  }
  return [...voxels.values()];
}

test("coded geometry opens, streams and range-reads to the same answers as the DAG form", { skip: !existsSync(tool) && "no build/tools/svdag" }, async () => {
  const dir = mkdtempSync(join(tmpdir(), "svdag-js-coded-"));
  try {
    const points = blobs(7, 6000, 700);
    points.push([0, 0, 0, 1, 2, 3], [699, 699, 699, 4, 5, 6]);
    writeFileSync(join(dir, "p.xyz"), points.map((p) => p.join(" ")).join("\n") + "\n");
    for (const mode of [[], ["--counters", "per-pointer", "--lod"], ["--counters", "none"]]) {
      execFileSync(tool, ["build", join(dir, "p.xyz"), join(dir, "dag.svdag"), ...mode], { stdio: "pipe" });
      execFileSync(tool, ["build", join(dir, "p.xyz"), join(dir, "coded.svdag"), "--transport", ...mode], { stdio: "pipe" });
      const dag = SvdagReader.open(readFileSync(join(dir, "dag.svdag")));
      const bytes = new Uint8Array(readFileSync(join(dir, "coded.svdag")));
      const coded = SvdagReader.open(bytes);
      assert.equal(coded.header.requiredFeatures & 32, 32, "feature bit 5");
      assert.equal(coded.availableLevels, dag.availableLevels);
      const list = (r) => { const out = []; r.forEachVoxel(0, (x, y, z, i) => out.push([x, y, z, i])); return out; };
      const voxels = list(dag);
      assert.equal(voxels.length, points.length);
      assert.deepEqual(list(coded), voxels, `voxels and indices (${mode.join(" ") || "per-node"})`);
      const depth = dag.info.depth;
      for (let k = 0; k < voxels.length; k += 97) {
        const [x, y, z] = voxels[k];
        for (let level = 0; level <= depth; level++) {
          const a = dag.nodeAt(0, x, y, z, level), b = coded.nodeAt(0, x, y, z, level);
          assert.deepEqual({ ...b, offset: 0 }, { ...a, offset: 0 }, `node of (${x},${y},${z}) at level ${level}`);
        }
        assert.equal(coded.contains(0, x + 1, y, z), dag.contains(0, x + 1, y, z));
      }
      if (dag.stream(0)) for (let i = 0; i < voxels.length; i += 31) assert.deepEqual(coded.element(0, i), dag.element(0, i));
      // A stream gets no levels until the last coded level has arrived.
      const s = SvdagReader.streaming();
      const coded0 = coded.directory.find((e) => e.type === 0x0050 && e.param === depth - 1);
      s.append(bytes.subarray(0, coded0.offset + coded0.storedLength - 1));
      assert.equal(s.availableLevels, 0);
      assert.equal(s.codedLevels, depth - 1);
      s.append(bytes.subarray(coded0.offset + coded0.storedLength - 1));
      s.finish();
      assert.equal(s.availableLevels, depth - 1);
      assert.deepEqual(list(s), voxels);
      // A range reader fetches the coded levels one by one.
      const rr = await RangeReader.open(new MemorySource(bytes));
      let steps = 0;
      await rr.loadGeometry(() => { steps++; });
      assert.equal(steps, depth);
      assert.ok(rr.reader.geometryComplete);
      assert.deepEqual(list(rr.reader), voxels);
    }
  } finally {
    rmSync(dir, { recursive: true, force: true });
  }
});

test("a coded level needing more than the limits allow is refused before it is decoded", { skip: !existsSync(tool) && "no build/tools/svdag" }, () => {
  const dir = mkdtempSync(join(tmpdir(), "svdag-js-coded-"));
  try {
    writeFileSync(join(dir, "p.xyz"), blobs(3, 3000, 200).map((p) => p.join(" ")).join("\n") + "\n");
    execFileSync(tool, ["build", join(dir, "p.xyz"), join(dir, "coded.svdag"), "--transport"], { stdio: "pipe" });
    const bytes = readFileSync(join(dir, "coded.svdag"));
    assert.throws(() => SvdagReader.open(bytes, { limits: { maxTotalMemory: 20000 } }),
      (e) => e instanceof SvdagError && e.errorClass === "limit_exceeded" && e.rule === "OCC-014");
  } finally {
    rmSync(dir, { recursive: true, force: true });
  }
});
