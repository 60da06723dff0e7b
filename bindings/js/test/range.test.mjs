import { test } from "node:test";
import assert from "node:assert/strict";
import { createServer } from "node:http";
import { existsSync, readFileSync } from "node:fs";
import { join } from "node:path";
import { FetchRangeSource, RangeReader, SvdagReader } from "../dist/index.js";
import { REPO, specDump } from "./spec_dumps.mjs";

/** A byte-range server on 127.0.0.1 for `files` (name -> bytes), logging
 * each request's Range header. */
async function rangeServer(files) {
  const log = [];
  const server = createServer((req, res) => {
    const body = files[req.url.slice(1)];
    const range = req.headers.range;
    log.push(range ?? "(none)");
    if (!body) { res.writeHead(404).end(); return; }
    const m = /^bytes=(\d+)-(\d+)$/.exec(range ?? "");
    if (!m) { res.writeHead(200, { "Content-Length": body.length }).end(Buffer.from(body)); return; }
    const a = Number(m[1]), b = Math.min(Number(m[2]), body.length - 1);
    res.writeHead(206, { "Content-Range": `bytes ${a}-${b}/${body.length}`, "Content-Length": b - a + 1 });
    res.end(Buffer.from(body.subarray(a, b + 1)));
  });
  await new Promise((resolve) => server.listen(0, "127.0.0.1", resolve));
  return { url: `http://127.0.0.1:${server.address().port}`, log, close: () => new Promise((r) => server.close(r)) };
}

/** The ranges of a log as [start, end) pairs; asserts none overlaps another. */
function assertDisjoint(log) {
  const ranges = log.map((r) => { const m = /^bytes=(\d+)-(\d+)$/.exec(r); assert.ok(m, `a range request: ${r}`); return [Number(m[1]), Number(m[2]) + 1]; });
  const sorted = [...ranges].sort((a, b) => a[0] - b[0]);
  for (let i = 1; i < sorted.length; i++) assert.ok(sorted[i][0] >= sorted[i - 1][1], `ranges ${sorted[i - 1]} and ${sorted[i]} overlap`);
  return ranges;
}

test("a range reader fetches the worked example header first, then level by level, then the stream", async () => {
  const example = specDump("svdag-hex");
  const server = await rangeServer({ "example.svdag": example });
  try {
    const source = new FetchRangeSource(`${server.url}/example.svdag`);
    const r = await RangeReader.open(source);
    assert.equal(r.fileSize, 745);
    assert.equal(r.reader.info, null);
    const progress = [];
    await r.loadGeometry((p) => progress.push([p.levels, p.bytes]));
    assert.deepEqual(progress, [[1, 0x260], [2, 0x2a0]]);
    assert.ok(r.reader.contains(0, 5, 6, 7));
    const stream = await r.openStream(0);
    assert.deepEqual(r.reader.element(0, r.reader.attributeIndex(0, 5, 6, 7)), [0, 0, 255]);
    assert.equal(stream.elementCount, 3);
    const ranges = assertDisjoint(server.log);
    assert.deepEqual(ranges[0], [0, 64]);
    assert.equal(r.bytesLoaded, 745 - (0x2c0 - 0x2a0)); // all but the padding before the stream
  } finally {
    await server.close();
  }
});

test("a server that ignores Range is refused rather than downloaded whole", async () => {
  const server = await rangeServer({});
  try {
    const source = new FetchRangeSource(`${server.url}/missing.svdag`);
    await assert.rejects(RangeReader.open(source), /not 206/);
  } finally {
    await server.close();
  }
});

const VECTORS = join(REPO, "build", "conformance", "vectors");
const chunked = join(VECTORS, "native-colors-32768-chunked-zstd", "file.svdag");

test("a chunked stream is read chunk by chunk, each chunk fetched once", { skip: !existsSync(chunked) && "no generated conformance vectors in build/ (make test-release makes them)" }, async () => {
  const bytes = new Uint8Array(readFileSync(chunked));
  const whole = SvdagReader.open(bytes);
  const server = await rangeServer({ "c.svdag": bytes });
  try {
    const r = await RangeReader.open(new FetchRangeSource(`${server.url}/c.svdag`));
    await r.loadGeometry();
    const index = r.streamEntries()[0].param;
    const stream = await r.openStream(index);
    assert.ok(stream.chunkCount > 1);
    const before = server.log.length;
    const last = stream.elementCount - 1;
    const k = stream.chunkOf(last);
    await Promise.all([r.loadChunk(stream, k), r.loadChunk(stream, k)]);
    assert.equal(server.log.length, before + 1, "one request for the chunk, however often it is asked for");
    assert.deepEqual(stream.element(last), whole.element(index, last));
    assert.throws(() => stream.element(0), /not loaded/);
    for (let c = 0; c < stream.chunkCount; c++) await r.loadChunk(stream, c);
    for (let i = 0; i < stream.elementCount; i += 97) assert.deepEqual(stream.element(i), whole.element(index, i));
    assertDisjoint(server.log);
    assert.ok(r.bytesLoaded <= bytes.length);
  } finally {
    await server.close();
  }
});

test("forEachVoxel agrees with attributeIndex on every voxel of real files, in every mode", { skip: !existsSync(VECTORS) && "no generated conformance vectors in build/" }, () => {
  for (const name of ["vox-chr_mayor-per-node-leaf", "vox-chr_mayor-per-pointer-lod", "parts-lod-per-pointer", "blobs-per-node-lod"]) {
    const path = join(VECTORS, name, "file.svdag");
    if (!existsSync(path)) continue;
    const r = SvdagReader.open(new Uint8Array(readFileSync(path)));
    let count = 0;
    r.parts.forEach((part, p) => {
      let previous = -1;
      r.forEachVoxel(p, (x, y, z, i) => {
        assert.equal(i, r.attributeIndex(p, x, y, z), `${name} part ${p} (${x}, ${y}, ${z})`);
        assert.ok(i > previous, "increasing");
        previous = i;
        count++;
      });
    });
    assert.equal(count, r.info.voxelCount, name);
  }
});
