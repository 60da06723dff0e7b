#!/usr/bin/env node
// The TypeScript package (bindings/js, built to bindings/js/dist) speaking
// the conformance protocol (conformance/PROTOCOL.md).
//
//     node js_decoder.mjs --profiles
//     node js_decoder.mjs FILE QUERIES OUT
//
// It uses the package's public API only and claims every profile. When the
// package has not been built (no dist/), --profiles exits 77, which the
// harness reports as "decoder unavailable".

import { readFileSync, writeFileSync } from "node:fs";
import { dirname, join } from "node:path";
import { fileURLToPath, pathToFileURL } from "node:url";

const SKIP = 77;
const PROFILES = ["geometry", "counters-per-node", "counters-per-pointer", "lod", "parts", "zstd",
  "streaming", "validation", "limits", "nodes", "metadata", "raw", "legacy-ib", "fixed-ia", "native",
  "coded-geometry"];
const LIMIT_NAMES = {
  max_file_size: "maxFileSize", max_decoded_section: "maxDecodedSection", max_total_memory: "maxTotalMemory",
  max_depth: "maxDepth", max_sections: "maxSections", max_parts: "maxParts", max_metadata_entries: "maxMetadataEntries",
};
const COUNTERS = ["per-node", "per-pointer", "none"];
const CODEC_OF_TOKEN = new Set(["raw", "legacy-ib", "fixed-ia", "native"]);

const here = dirname(fileURLToPath(import.meta.url));
const packageEntry = join(here, "..", "..", "bindings", "js", "dist", "index.js");

let svdag;
try {
  svdag = await import(pathToFileURL(packageEntry).href);
} catch (e) {
  svdag = null;
  var importError = e.message;
}

class QueryError extends Error {}

/** Piece sizes 1, 4, 13, 40, ... so that sections complete both inside a
 * piece and at its end. */
function* pieces(n) {
  let at = 0;
  let piece = 1;
  while (at < n) {
    const take = Math.min(piece, n - at);
    yield [at, take];
    at += take;
    piece = piece * 3 + 1;
  }
}

function errorLine(e) {
  if (e instanceof svdag.SvdagError) return `error ${e.errorClass} ${e.rule || "-"}`;
  throw e;
}

/** A float32 as the shortest decimal that reads back to it. */
function formatFloat(v) {
  if (Number.isNaN(v)) return "nan";
  if (v === Infinity) return "inf";
  if (v === -Infinity) return "-inf";
  for (let p = 1; p <= 9; p++) {
    const s = v.toPrecision(p);
    if (Math.fround(Number(s)) === v) return s;
  }
  return v.toPrecision(9);
}

class Session {
  constructor(data) {
    this.data = data;
    this.limits = {};
    this.reader = null;
    this.failed = false;
  }

  limit(name, value) {
    const key = LIMIT_NAMES[name];
    if (!key) throw new QueryError(`unknown limit ${name}`);
    this.limits[key] = value;
    return "ok";
  }

  open() {
    this.reader = null;
    try {
      this.reader = svdag.SvdagReader.open(this.data, { limits: this.limits });
      this.failed = false;
      return "ok";
    } catch (e) {
      this.failed = true;
      return errorLine(e);
    }
  }

  prefix(n) {
    const reader = svdag.SvdagReader.streaming({ limits: this.limits });
    this.reader = reader; // a failed streaming reader stays current for `finish`
    this.failed = false;
    const view = this.data.subarray(0, Math.min(n, this.data.length));
    try {
      for (const [at, take] of pieces(view.length)) reader.append(view.subarray(at, at + take));
    } catch (e) {
      this.failed = true;
      return errorLine(e);
    }
    return `prefix levels ${reader.availableLevels} complete ${reader.isComplete ? 1 : 0}`;
  }

  finish() {
    if (!this.reader) return "no_reader";
    try {
      this.reader.finish();
      return "ok";
    } catch (e) {
      return errorLine(e);
    }
  }

  info() {
    const i = this.reader.info;
    if (!i) return "not_available";
    const parts = this.reader.parts ? this.reader.parts.length : 0;
    return `info depth ${i.depth} level_count ${i.levelCount} counters ${COUNTERS[i.counterMode]} attribute_mode ${i.attributeMode ? "lod" : "leaf"} ` +
      `voxels ${i.voxelCount} attributes ${i.attributeCount} parts ${parts} origin ${i.origin.join(" ")}`;
  }

  part(p) {
    const parts = this.reader.parts;
    if (!parts) return "not_available";
    if (p >= parts.length) return "none";
    const e = parts[p];
    return `part root_level ${e.rootLevel} depth ${e.depth} root ${e.root} voxels ${e.voxelCount} attribute_base ${e.attributeBase} attribute_count ${e.attributeCount}`;
  }

  hasPart(p) {
    return this.reader.parts && p < this.reader.parts.length;
  }

  contains(p, x, y, z) {
    if (!this.reader.parts) return "not_available";
    if (!this.hasPart(p)) return "none";
    return this.reader.contains(p, x, y, z) ? "1" : "0";
  }

  /** The answer-or-index of PROTOCOL 4.2's order: `none` for a part past
   * the count, then `no_attributes` without counters, then `none` for an
   * empty voxel; otherwise the index (a number). */
  voxelIndex(p, x, y, z) {
    if (!this.reader.info || !this.reader.parts) throw new svdag.NotAvailableError("no part table");
    if (!this.hasPart(p)) return "none";
    if (this.reader.info.counterMode === 2) return "no_attributes";
    const i = this.reader.attributeIndex(p, x, y, z);
    return i === null ? "none" : i;
  }

  index(p, x, y, z) {
    return String(this.voxelIndex(p, x, y, z));
  }

  nodeRef(p, x, y, z, level) {
    if (!this.reader.parts) throw new svdag.NotAvailableError("no part table");
    if (!this.hasPart(p)) return null;
    return this.reader.nodeAt(p, x, y, z, level);
  }

  node(p, x, y, z, level) {
    const n = this.nodeRef(p, x, y, z, level);
    if (!n) return "none";
    const counts = n.index === null ? "index - count -" : `index ${n.index} count ${n.count}`;
    return `node file_level ${n.fileLevel} offset ${n.offset} mask ${n.mask} ${counts}`;
  }

  streamOf(token) {
    const [name, param] = token.split(":");
    if (!CODEC_OF_TOKEN.has(name) || !/^\d+$/.test(param ?? "")) throw new QueryError(`bad stream ${token}`);
    const s = this.reader.stream(Number(param));
    if (!s || s.codec !== name) {
      if (!this.reader.isComplete) throw new svdag.NotAvailableError("the stream has not arrived");
      return null;
    }
    return s;
  }

  element(token, i) {
    const s = this.streamOf(token);
    if (!s) return "no_stream";
    const v = this.reader.element(s.index, i);
    if (!v) return "none";
    return s.channelType === "f32" ? v.map(formatFloat).join(" ") : v.join(" ");
  }

  voxelAttr(token, p, x, y, z) {
    const i = this.voxelIndex(p, x, y, z);
    if (typeof i === "string") return i;
    return this.element(token, i);
  }

  nodeAttr(token, p, x, y, z, level) {
    if (!this.reader.info || !this.reader.parts) throw new svdag.NotAvailableError("no part table");
    if (!this.hasPart(p)) return "none";
    if (this.reader.info.counterMode === 2) return "no_attributes";
    const n = this.nodeRef(p, x, y, z, level);
    if (!n) return "none";
    return this.element(token, n.index);
  }

  meta(key) {
    const m = this.reader.metadata;
    if (!m) return this.reader.isComplete ? "none" : "not_available";
    const e = m.find((x) => x.key === key);
    if (!e) return "none";
    return `value ${e.value.length} ${e.value.length ? Buffer.from(e.value).toString("hex") : "-"}`;
  }

  metaCount() {
    const m = this.reader.metadata;
    if (!m) return this.reader.isComplete ? "0" : "not_available";
    return String(m.length);
  }

  answer(words) {
    const [command, ...args] = words;
    const num = (a) => {
      if (!/^\d+$/.test(a)) throw new QueryError(`bad number ${a}`);
      return Number(BigInt(a));
    };
    const nums = (count) => {
      if (args.length !== count) throw new QueryError(`bad arguments to ${command}`);
      return args.map(num);
    };
    const streamNums = (count) => {
      if (args.length !== count + 1) throw new QueryError(`bad arguments to ${command}`);
      return [args[0], ...args.slice(1).map(num)];
    };
    if (command === "limit") {
      if (args.length !== 2) throw new QueryError("bad limit");
      return this.limit(args[0], num(args[1]));
    }
    if (command === "open") return this.open();
    if (command === "prefix") return this.prefix(...nums(1));
    if (command === "finish") return this.finish();
    if (!this.reader || this.failed) return "no_reader";
    try {
      switch (command) {
        case "info": return this.info();
        case "part": return this.part(...nums(1));
        case "contains": return this.contains(...nums(4));
        case "index": return this.index(...nums(4));
        case "node": return this.node(...nums(5));
        case "attr": return this.element(...streamNums(1));
        case "voxel_attr": return this.voxelAttr(...streamNums(4));
        case "node_attr": return this.nodeAttr(...streamNums(5));
        case "meta": return this.meta(args.join(" "));
        case "meta_count": return this.metaCount();
      }
    } catch (e) {
      if (e instanceof svdag.NotAvailableError) return "not_available";
      return errorLine(e);
    }
    throw new QueryError(`unknown query ${command}`);
  }
}

function main(argv) {
  if (argv.length === 1 && argv[0] === "--profiles") {
    if (!svdag) {
      console.error(`js_decoder: the package is not built (${importError}); run npm run build in bindings/js`);
      return SKIP;
    }
    console.log(PROFILES.join("\n"));
    return 0;
  }
  if (argv.length !== 3) {
    console.error("usage: js_decoder.mjs --profiles | FILE QUERIES OUT");
    return 1;
  }
  if (!svdag) {
    console.error(`js_decoder: the package is not built (${importError})`);
    return 5;
  }
  const [filePath, queriesPath, outPath] = argv;
  const session = new Session(new Uint8Array(readFileSync(filePath)));
  const lines = readFileSync(queriesPath, "utf8").split("\n");
  if (lines[0] !== "svdag-conformance-queries 1") {
    console.error("js_decoder: not a version 1 query file");
    return 1;
  }
  const answers = ["svdag-conformance-results 1"];
  for (const line of lines.slice(1)) {
    if (!line.trim() || line.startsWith("#")) continue;
    try {
      answers.push(session.answer(line.split(" ")));
    } catch (e) {
      if (e instanceof QueryError) {
        console.error(`js_decoder: ${line}: ${e.message}`);
        return 1;
      }
      throw e;
    }
  }
  writeFileSync(outPath, answers.join("\n") + "\n");
  return 0;
}

process.exitCode = main(process.argv.slice(2));
