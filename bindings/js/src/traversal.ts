// Queries through the DAG (spec 7.4): whether a voxel is set, its attribute
// index, and the node at any level containing a voxel.

import { NotAvailableError } from "./errors.js";
import { AttributeMode, CounterMode } from "./format.js";
import { GeometryInfo, Level, PartEntry } from "./geometry.js";
import { cellBits, leafCells, leafCount, storedNodeCount, storedPrefix } from "./counts.js";
import { popcount32 } from "./le.js";

export interface NodeRef {
  /** The level section (param) holding the node. */
  fileLevel: number;
  /** Word offset (node levels) or leaf index (the leaf level: for the
   * brick, its cells and its voxels alike). */
  offset: number;
  /** Child mask: a node's header mask, a brick's non-empty cells, a cell's
   * 8 voxel bits, 1 for a voxel. */
  mask: number;
  /** LOD mode: the node's own attribute index; leaf mode: the index of the
   * first voxel of its subtree. null without counters. */
  index: number | null;
  /** LOD mode: the attributes of its subtree, itself included; leaf mode:
   * its voxels. null without counters. */
  count: number | null;
}

export interface Geometry {
  info: GeometryInfo;
  parts: PartEntry[];
  /** The levels verified so far (all of them in a complete file). */
  levels: Level[];
}

function countOfChild(childLevel: Level, target: number, lod: boolean): number {
  if (childLevel.leaf) return leafCount(childLevel.leaves[2 * target], childLevel.leaves[2 * target + 1], lod);
  return storedNodeCount(childLevel, target);
}

/** The node at part level `level` (0 = the part's root, part depth = the
 * voxel) containing grid voxel (x, y, z) of part p, or null when there is
 * none. Throws NotAvailableError when a streaming reader lacks a level. */
export function nodeAt(g: Geometry, p: number, x: number, y: number, z: number, level: number): NodeRef | null {
  const { info, parts, levels } = g;
  const part = parts[p];
  const pd = part.depth;
  if (level < 0 || level > pd) return null;
  const size = 2 ** pd;
  if (!(x >= 0 && y >= 0 && z >= 0 && x < size && y < size && z < size)) return null;
  if (part.empty) return null;
  const fileTarget = Math.min(part.rootLevel + level, info.depth - 2);
  if (fileTarget >= levels.length) throw new NotAvailableError(`level ${fileTarget} has not arrived`);
  const counters = info.counterMode !== CounterMode.none;
  const perPointer = info.counterMode === CounterMode.perPointer;
  const lod = info.attributeMode === AttributeMode.lod;
  let fileLevel = part.rootLevel;
  let w = part.root;
  let index = part.attributeBase;
  let count = part.attributeCount;
  if (!perPointer && counters) {
    count = levels[fileLevel].leaf ? leafCount(levels[fileLevel].leaves[2 * w], levels[fileLevel].leaves[2 * w + 1], lod) : storedNodeCount(levels[fileLevel], w);
  }
  const result = (offset: number, mask: number, i: number, c: number): NodeRef => ({
    fileLevel, offset, mask, index: counters ? i : null, count: counters ? c : null,
  });
  let l = 0;
  // Node levels.
  while (!levels[fileLevel].leaf) {
    const L = levels[fileLevel];
    const header = L.words[w];
    const mask = header & 0xff;
    if (l === level) return result(w, mask, index, count);
    const shift = pd - l - 1;
    const c = ((x >>> shift) & 1) | (((y >>> shift) & 1) << 1) | (((z >>> shift) & 1) << 2);
    if (!(mask & (1 << c))) return null;
    const n = popcount32(mask);
    const k = popcount32(mask & ((1 << c) - 1));
    const target = L.words[w + 1 + k];
    const child = levels[fileLevel + 1];
    let before = 0;
    let childCount = 0;
    if (perPointer) {
      before = storedPrefix(L, w + 1 + n + k);
      childCount = k + 1 < n ? storedPrefix(L, w + 2 + n + k) - before : count - before - (lod ? 1 : 0);
    } else if (counters) {
      for (let j = 0; j < k; j++) before += countOfChild(child, L.words[w + 1 + j], lod);
      childCount = countOfChild(child, target, lod);
    }
    index = lod ? index + 1 + before : index + before;
    count = childCount;
    w = target;
    fileLevel++;
    l++;
  }
  // The leaf level: brick, cell, voxel.
  const leaves = levels[fileLevel].leaves;
  const lo = leaves[2 * w];
  const hi = leaves[2 * w + 1];
  const cells = leafCells(lo, hi);
  if (l === level) return result(w, cells, index, count);
  const c = ((x >>> 1) & 1) | (((y >>> 1) & 1) << 1) | (((z >>> 1) & 1) << 2);
  const bits = cellBits(lo, hi, c);
  if (bits === 0) return null;
  let cellIndex: number;
  if (lod) {
    cellIndex = index + 1;
    for (let j = 0; j < c; j++) {
      const b = cellBits(lo, hi, j);
      if (b) cellIndex += 1 + popcount32(b);
    }
  } else {
    cellIndex = index;
    for (let j = 0; j < c; j++) cellIndex += popcount32(cellBits(lo, hi, j));
  }
  if (l + 1 === level) return result(w, bits, cellIndex, lod ? 1 + popcount32(bits) : popcount32(bits));
  const v = (x & 1) | ((y & 1) << 1) | ((z & 1) << 2);
  if (!(bits & (1 << v))) return null;
  const below = popcount32(bits & ((1 << v) - 1));
  return result(w, 1, lod ? cellIndex + 1 + below : cellIndex + below, 1);
}

function requireAllLevels(g: Geometry): void {
  if (g.levels.length < g.info.levelCount) throw new NotAvailableError("voxel queries need every level");
}

export function contains(g: Geometry, p: number, x: number, y: number, z: number): boolean {
  requireAllLevels(g);
  return voxelIndex(g, p, x, y, z) !== -2;
}

/** The attribute index of voxel (x, y, z) of part p ([ATTR-002],
 * [ATTR-003]), or null when it is empty. */
export function attributeIndex(g: Geometry, p: number, x: number, y: number, z: number): number | null {
  requireAllLevels(g);
  const i = voxelIndex(g, p, x, y, z);
  return i < 0 ? null : i;
}

/** The bits below bit b (0..31) of a u32. */
function below(b: number): number {
  return b === 0 ? 0 : 0xffffffff >>> (32 - b);
}

/** The descent of nodeAt to the voxel, without allocations: the voxel's
 * attribute index, -1 for a set voxel of a file without counters, -2 for
 * an empty (or outside) voxel. The path of point queries. */
function voxelIndex(g: Geometry, p: number, x: number, y: number, z: number): number {
  const { info, parts, levels } = g;
  const part = parts[p];
  const pd = part.depth;
  const size = 2 ** pd;
  if (part.empty || !(x >= 0 && y >= 0 && z >= 0 && x < size && y < size && z < size)) return -2;
  const mode = info.counterMode;
  const lod = info.attributeMode === AttributeMode.lod;
  let fileLevel = part.rootLevel;
  let w = part.root;
  let index = part.attributeBase;
  let count = part.attributeCount;
  let shift = pd - 1;
  let L = levels[fileLevel];
  if (mode === CounterMode.perPointer && !L.leaf) count = part.attributeCount;
  while (!L.leaf) {
    const words = L.words;
    const mask = words[w] & 0xff;
    const c = ((x >>> shift) & 1) | (((y >>> shift) & 1) << 1) | (((z >>> shift) & 1) << 2);
    if (!(mask & (1 << c))) return -2;
    const k = popcount32(mask & ((1 << c) - 1));
    const target = words[w + 1 + k];
    const child = levels[fileLevel + 1];
    if (mode === CounterMode.perPointer) {
      const n = popcount32(mask);
      const before = storedPrefix(L, w + 1 + n + k);
      count = k + 1 < n ? storedPrefix(L, w + 2 + n + k) - before : count - before - (lod ? 1 : 0);
      index += lod ? 1 + before : before;
    } else if (mode === CounterMode.perNode) {
      let before = 0;
      if (child.leaf) {
        const leaves = child.leaves;
        for (let j = 0; j < k; j++) {
          const t = words[w + 1 + j];
          before += leafCount(leaves[2 * t], leaves[2 * t + 1], lod);
        }
      } else {
        const cw = child.words;
        for (let j = 0; j < k; j++) {
          const cc = cw[words[w + 1 + j]] >>> 8;
          before += cc === 0xffffff ? child.overflow.get(words[w + 1 + j])! : cc;
        }
      }
      index += lod ? 1 + before : before;
    }
    w = target;
    L = child;
    fileLevel++;
    shift--;
  }
  const lo = L.leaves[2 * w];
  const hi = L.leaves[2 * w + 1];
  const c = ((x >>> 1) & 1) | (((y >>> 1) & 1) << 1) | (((z >>> 1) & 1) << 2);
  const v = (x & 1) | ((y & 1) << 1) | ((z & 1) << 2);
  const b = 8 * c + v;
  const bit = b < 32 ? (lo >>> b) & 1 : (hi >>> (b - 32)) & 1;
  if (!bit) return -2;
  if (mode === CounterMode.none) return -1;
  if (!lod) {
    // popcount of the mask below bit b
    return index + (b < 32 ? popcount32(lo & below(b)) : popcount32(lo) + popcount32(hi & below(b - 32)));
  }
  let i = index + 1;
  for (let j = 0; j < c; j++) {
    const bits = cellBits(lo, hi, j);
    if (bits) i += 1 + popcount32(bits);
  }
  return i + 1 + popcount32(cellBits(lo, hi, c) & ((1 << v) - 1));
}

/** Calls visit(x, y, z, index) for every voxel of part p in Morton order
 * (index null without counters). Walks the tree, not the DAG: a shared
 * subtree is visited at every place it is used. */
export function forEachVoxel(g: Geometry, p: number, visit: (x: number, y: number, z: number, index: number | null) => void): void {
  requireAllLevels(g);
  const { info, parts, levels } = g;
  const part = parts[p];
  if (part.empty) return;
  const counters = info.counterMode !== CounterMode.none;
  const perPointer = info.counterMode === CounterMode.perPointer;
  const lod = info.attributeMode === AttributeMode.lod;
  const walk = (fileLevel: number, w: number, x: number, y: number, z: number, index: number, count: number): void => {
    const L = levels[fileLevel];
    if (L.leaf) {
      const lo = L.leaves[2 * w], hi = L.leaves[2 * w + 1];
      let i = lod ? index + 1 : index;
      for (let c = 0; c < 8; c++) {
        const bits = cellBits(lo, hi, c);
        if (!bits) continue;
        if (lod) i++;
        for (let v = 0; v < 8; v++) {
          if (!(bits & (1 << v))) continue;
          const b = 8 * c + v;
          const lx = (b & 1) | ((b >> 2) & 2), ly = ((b >> 1) & 1) | ((b >> 3) & 2), lz = ((b >> 2) & 1) | ((b >> 4) & 2);
          visit(4 * x + lx, 4 * y + ly, 4 * z + lz, counters ? i : null);
          i++;
        }
      }
      return;
    }
    const mask = L.words[w] & 0xff;
    const n = popcount32(mask);
    const child = levels[fileLevel + 1];
    let k = 0;
    let before = 0;
    for (let c = 0; c < 8; c++) {
      if (!(mask & (1 << c))) continue;
      const target = L.words[w + 1 + k];
      let childCount = 0;
      if (perPointer) {
        before = storedPrefix(L, w + 1 + n + k);
        childCount = k + 1 < n ? storedPrefix(L, w + 2 + n + k) - before : count - before - (lod ? 1 : 0);
      } else if (counters) {
        childCount = countOfChild(child, target, lod);
      }
      walk(fileLevel + 1, target, 2 * x + (c & 1), 2 * y + ((c >> 1) & 1), 2 * z + ((c >> 2) & 1), lod ? index + 1 + before : index + before, childCount);
      if (!perPointer) before += childCount;
      k++;
    }
  };
  const root = levels[part.rootLevel];
  const rootCount = perPointer ? part.attributeCount : counters ? (root.leaf ? leafCount(root.leaves[2 * part.root], root.leaves[2 * part.root + 1], lod) : storedNodeCount(root, part.root)) : 0;
  walk(part.rootLevel, part.root, 0, 0, 0, part.attributeBase, rootCount);
}
