// Geometry-info (spec 6), the part table (spec 8) and the geometry levels
// (spec 7): parsing and the structural rules of each section on its own.

import { check, SvdagError } from "./errors.js";
import { CounterMode, EMPTY_ROOT, MAX_DEPTH, MIN_DEPTH, NODE_ESCAPE, POINTER_ESCAPE } from "./format.js";
import { align8, allZero, i32, popcount32, u32, u64 } from "./le.js";

export interface GeometryInfo {
  depth: number;
  levelCount: number;
  counterMode: number;
  attributeMode: number;
  voxelCount: number;
  attributeCount: number;
  origin: [number, number, number];
  partCount: number;
}

export interface PartEntry {
  rootLevel: number;
  root: number;
  voxelCount: number;
  attributeBase: number;
  attributeCount: number;
  /** The part's grid is 2^depth voxels per axis: depth - rootLevel. */
  depth: number;
  empty: boolean;
}

export function parseGeometryInfo(d: Uint8Array, base: number, maxDepth: number, maxParts: number): GeometryInfo {
  check(d.length === 64, "malformed", "GEOM-001", "geometry-info must be 64 bytes", base);
  const depth = u32(d, 0);
  check(depth >= MIN_DEPTH && depth <= MAX_DEPTH, "malformed", "GEOM-001", `depth ${depth} is outside 2..21`, base);
  check(depth <= maxDepth, "limit_exceeded", "LIM-001", `depth ${depth} is above the limit ${maxDepth}`, base);
  const levelCount = u32(d, 4);
  check(levelCount === depth - 1, "malformed", "GEOM-001", "level_count must be depth - 1", base + 4);
  const counterMode = u32(d, 8);
  const attributeMode = u32(d, 12);
  check(counterMode <= 2, "malformed", "GEOM-002", `counter_mode ${counterMode} is not 0, 1 or 2`, base + 8);
  check(attributeMode <= 1, "malformed", "GEOM-002", `attribute_mode ${attributeMode} is not 0 or 1`, base + 12);
  check(!(counterMode === CounterMode.none && attributeMode !== 0), "malformed", "GEOM-002", "attribute_mode must be 0 without counters", base + 12);
  check(allZero(d, 48, 64) < 0, "malformed", "GEOM-003", "reserved bytes are not zero", base + 48);
  const origin: [number, number, number] = [i32(d, 32), i32(d, 36), i32(d, 40)];
  const span = 2 ** depth - 1;
  for (let a = 0; a < 3; a++) {
    check(origin[a] + span <= 0x7fffffff, "malformed", "GEOM-005", "origin + 2^depth - 1 overflows i32", base + 32 + 4 * a);
  }
  const partCount = u32(d, 44);
  check(partCount <= maxParts, "limit_exceeded", "LIM-001", `part_count ${partCount} is above the limit ${maxParts}`, base + 44);
  return { depth, levelCount, counterMode, attributeMode, voxelCount: u64(d, 16), attributeCount: u64(d, 24), origin, partCount };
}

export function parsePartTable(d: Uint8Array, base: number, info: GeometryInfo, maxParts: number): PartEntry[] {
  check(d.length >= 8, "malformed", "PART-001", "the part table is shorter than its header", base);
  const count = u32(d, 0);
  check(count <= maxParts, "limit_exceeded", "LIM-001", `part_count ${count} is above the limit ${maxParts}`, base);
  check(count >= 1, "malformed", "PART-001", "part_count must be at least 1", base);
  check(count === info.partCount, "malformed", "PART-001", "part_count differs from geometry-info's", base);
  check(d.length === 8 + 40 * count, "malformed", "PART-001", "decoded_length must be 8 + 40 * part_count", base);
  check(u32(d, 4) === 0, "malformed", "PART-001", "the reserved field is not zero", base + 4);
  const parts: PartEntry[] = [];
  let nextBase = 0;
  for (let p = 0; p < count; p++) {
    const at = 8 + 40 * p;
    const rootLevel = u32(d, at);
    const root = u32(d, at + 4);
    const part: PartEntry = {
      rootLevel, root, voxelCount: u64(d, at + 8), attributeBase: u64(d, at + 16), attributeCount: u64(d, at + 24),
      depth: info.depth - rootLevel, empty: root === EMPTY_ROOT,
    };
    check(u32(d, at + 32) === 0 && u32(d, at + 36) === 0, "malformed", "PART-005", "part flags or reserved field not zero", base + at + 32);
    check(rootLevel <= info.depth - 2, "malformed", "PART-006", `root_level ${rootLevel} is below the leaf level`, base + at);
    if (part.empty) {
      check(part.voxelCount === 0 && part.attributeCount === 0, "malformed", "PART-006", "an empty part has voxels or attributes", base + at + 8);
    }
    check(part.attributeBase === nextBase, "malformed", "PART-003", "part attribute ranges are not contiguous from 0 in part order", base + at + 16);
    nextBase = part.attributeBase + part.attributeCount;
    parts.push(part);
  }
  return parts;
}

/** One geometry level section, decoded. */
export interface Level {
  index: number;
  leaf: boolean;
  itemCount: number;
  /** Node levels: the words. */
  words: Uint32Array;
  /** Leaf level: the masks as (lo, hi) pairs. */
  leaves: Uint32Array;
  /** Node levels: bit w set when word w starts a node. */
  starts: Uint8Array;
  nodeCount: number;
  /** Overflow values by word offset. */
  overflow: Map<number, number>;
  base: number; // file offset of the decoded section (for error offsets)
}

const LITTLE_ENDIAN_HOST = new Uint8Array(new Uint32Array([1]).buffer)[0] === 1;

/** Little-endian u32 words of d[start, start + 4n) as a Uint32Array: a view
 * where the host is little-endian and the bytes are aligned, a copy
 * otherwise. */
export function wordsOf(d: Uint8Array, start: number, n: number): Uint32Array {
  const byteOffset = d.byteOffset + start;
  if (LITTLE_ENDIAN_HOST && byteOffset % 4 === 0) return new Uint32Array(d.buffer, byteOffset, n);
  const out = new Uint32Array(n);
  for (let i = 0; i < n; i++) out[i] = u32(d, start + 4 * i);
  return out;
}

export function isStart(level: Level, w: number): boolean {
  return (level.starts[w >>> 3] & (1 << (w & 7))) !== 0;
}

/** Parses level `index` and checks [GEOM-010, 011, 020, 021, 023, 024],
 * [CNT-001, 002, 004]. */
export function parseLevel(d: Uint8Array, base: number, index: number, info: GeometryInfo): Level {
  const leaf = index === info.depth - 2;
  check(d.length >= 16, "malformed", "GEOM-010", "a level section is shorter than its 16-byte header", base);
  const itemCount = u64(d, 0);
  const overflowCount = u64(d, 8);
  const itemBytes = leaf ? 8 : 4;
  // Bound both counts by the section before multiplying ([LIM-001]).
  check(itemCount <= (d.length - 16) / itemBytes, "malformed", "GEOM-010", `item_count ${itemCount} does not fit the section`, base);
  check(overflowCount <= (d.length - 16) / 16, "malformed", "GEOM-010", `overflow_count ${overflowCount} does not fit the section`, base + 8);
  const payload = leaf ? 8 * itemCount : align8(4 * itemCount);
  check(d.length === 16 + payload + 16 * overflowCount, "malformed", "GEOM-010", "decoded_length is not 16 + payload + 16 * overflow_count", base);
  if (!leaf && itemCount % 2 === 1) {
    check(allZero(d, 16 + 4 * itemCount, 16 + payload) < 0, "malformed", "GEOM-010", "level padding is not zero", base + 16 + 4 * itemCount);
  }
  if (leaf) check(overflowCount === 0, "malformed", "GEOM-011", "the leaf level has overflow entries", base + 8);
  const level: Level = {
    index, leaf, itemCount, words: new Uint32Array(0), leaves: new Uint32Array(0), starts: new Uint8Array(0),
    nodeCount: 0, overflow: new Map(), base,
  };
  if (leaf) {
    level.leaves = wordsOf(d, 16, 2 * itemCount);
    const m = level.leaves;
    for (let i = 0; i < itemCount; i++) {
      check((m[2 * i] | m[2 * i + 1]) !== 0, "empty_node", "GEOM-024", "a leaf mask is zero", base + 16 + 8 * i);
    }
    level.nodeCount = itemCount;
    return level;
  }
  const words = wordsOf(d, 16, itemCount);
  level.words = words;
  // The overflow table: sorted, inside the level, each value at least the escape.
  const tableAt = 16 + payload;
  const escape = info.counterMode === CounterMode.perNode ? NODE_ESCAPE : POINTER_ESCAPE;
  check(info.counterMode !== CounterMode.none || overflowCount === 0, "malformed", "CNT-001", "overflow entries without counters", base + 8);
  const offsets: number[] = [];
  let previous = -1;
  for (let k = 0; k < overflowCount; k++) {
    const at = tableAt + 16 * k;
    const w = u64(d, at);
    const value = u64(d, at + 8);
    check(w > previous, "malformed", "CNT-001", "the overflow table is not sorted by strictly increasing word_offset", base + at);
    check(w < itemCount, "malformed", "CNT-001", "an overflow entry lies past its level", base + at);
    check(value >= escape, "malformed", "CNT-002", "an overflow value is small enough to be stored inline", base + at + 8);
    offsets.push(w);
    level.overflow.set(w, value);
    previous = w;
  }
  // Walk the nodes.
  const starts = new Uint8Array(Math.ceil(itemCount / 8));
  level.starts = starts;
  const perPointer = info.counterMode === CounterMode.perPointer;
  const perNode = info.counterMode === CounterMode.perNode;
  let nextOverflow = 0;
  const escapeAt = (w: number): void => {
    check(nextOverflow < offsets.length && offsets[nextOverflow] === w, "malformed", "CNT-001", "an escape value has no overflow entry", base + 16 + 4 * w);
    nextOverflow++;
  };
  let p = 0;
  let nodes = 0;
  while (p < itemCount) {
    const header = words[p];
    const mask = header & 0xff;
    check(mask !== 0, "empty_node", "GEOM-020", "a child mask is zero", base + 16 + 4 * p);
    const n = popcount32(mask);
    const size = perPointer ? 1 + 2 * n : 1 + n;
    check(p + size <= itemCount, "malformed", "GEOM-021", "a node runs past the end of its level", base + 16 + 4 * p);
    const counter = header >>> 8;
    if (!perNode) check(counter === 0, "malformed", "GEOM-023", "header counter bits are set without per-node counters", base + 16 + 4 * p);
    else if (counter === NODE_ESCAPE) escapeAt(p);
    if (perPointer) {
      let last = -1;
      for (let k = 0; k < n; k++) {
        const w = p + 1 + n + k;
        let prefix = words[w];
        if (prefix === POINTER_ESCAPE) {
          escapeAt(w);
          prefix = level.overflow.get(w)!;
        }
        if (k === 0) check(prefix === 0, "counter_mismatch", "CNT-004", "prefix 0 is not 0", base + 16 + 4 * w);
        else check(prefix >= last, "counter_mismatch", "CNT-004", "per-pointer prefixes decrease", base + 16 + 4 * w);
        last = prefix;
      }
    }
    starts[p >>> 3] |= 1 << (p & 7);
    nodes++;
    p += size;
  }
  check(nextOverflow === offsets.length, "malformed", "CNT-001", "an overflow entry does not correspond to an escape value", base + tableAt + 16 * nextOverflow);
  level.nodeCount = nodes;
  return level;
}

/** [GEOM-022]: every pointer of node level `parent` refers to an item of
 * `child` (a node start, or a leaf index). */
export function checkPointers(parent: Level, child: Level, perPointer: boolean): void {
  const words = parent.words;
  let p = 0;
  while (p < parent.itemCount) {
    const n = popcount32(words[p] & 0xff);
    for (let k = 0; k < n; k++) {
      const target = words[p + 1 + k];
      const at = parent.base + 16 + 4 * (p + 1 + k);
      if (target >= child.itemCount) throw new SvdagError("bad_pointer", "GEOM-022", "a pointer lies past the child level", at);
      if (!child.leaf && !isStart(child, target)) throw new SvdagError("bad_pointer", "GEOM-022", "a pointer does not point to a node start", at);
    }
    p += perPointer ? 1 + 2 * n : 1 + n;
  }
}

/** [PART-002]: the roots on `level`. */
export function checkRoots(parts: PartEntry[], level: Level, partTableBase: number): void {
  parts.forEach((part, p) => {
    if (part.empty || part.rootLevel !== level.index) return;
    const at = partTableBase + 8 + 40 * p + 4;
    if (part.root >= level.itemCount) throw new SvdagError("bad_pointer", "PART-002", "a part root lies past its level", at);
    if (!level.leaf && !isStart(level, part.root)) throw new SvdagError("bad_pointer", "PART-002", "a part root is not a node start", at);
  });
}
