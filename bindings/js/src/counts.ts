// Counts (spec 7.3): what a node's counter must hold, how to read a stored
// counter or prefix, and the bottom-up verification of a complete file
// ([CNT-003], [PART-004], [GEOM-004]).

import { check, SvdagError } from "./errors.js";
import { AttributeMode, CounterMode, NODE_ESCAPE, POINTER_ESCAPE } from "./format.js";
import { GeometryInfo, Level, PartEntry } from "./geometry.js";
import { popcount32 } from "./le.js";

/** Voxels of a leaf mask (lo, hi). */
export function leafVoxels(lo: number, hi: number): number {
  return popcount32(lo) + popcount32(hi);
}

/** The 8-bit mask of the non-empty 2x2x2 cells of a leaf. */
export function leafCells(lo: number, hi: number): number {
  let cells = 0;
  for (let c = 0; c < 4; c++) {
    if ((lo >>> (8 * c)) & 255) cells |= 1 << c;
    if ((hi >>> (8 * c)) & 255) cells |= 16 << c;
  }
  return cells;
}

/** The 8 voxel bits of cell c of a leaf. */
export function cellBits(lo: number, hi: number, c: number): number {
  return c < 4 ? (lo >>> (8 * c)) & 255 : (hi >>> (8 * (c - 4))) & 255;
}

/** A leaf's count: its voxels (leaf mode) or 1 + its non-empty cells + its
 * voxels (LOD). */
export function leafCount(lo: number, hi: number, lod: boolean): number {
  const v = leafVoxels(lo, hi);
  return lod ? 1 + popcount32(leafCells(lo, hi)) + v : v;
}

/** The per-node counter of the node at word w (counter_mode 0). */
export function storedNodeCount(level: Level, w: number): number {
  const c = level.words[w] >>> 8;
  return c === NODE_ESCAPE ? level.overflow.get(w)! : c;
}

/** Prefix word at w (counter_mode 1). */
export function storedPrefix(level: Level, w: number): number {
  const v = level.words[w];
  return v === POINTER_ESCAPE ? level.overflow.get(w)! : v;
}

/** Verifies every counter against the counts computed bottom-up from the
 * leaves ([CNT-003]), then each part's counts ([PART-004]) and the totals
 * of geometry-info ([GEOM-004]). */
export function verifyCounts(info: GeometryInfo, parts: PartEntry[], levels: Level[], partTableBase: number, infoBase: number): void {
  const lod = info.attributeMode === AttributeMode.lod;
  const mode = info.counterMode;
  const leafLevel = levels[info.depth - 2];
  const leaves = leafLevel.leaves;
  const rootVoxels = new Float64Array(parts.length);
  const rootCounts = new Float64Array(parts.length);
  const rootsOn = (L: number, voxels: (w: number) => number, counts: (w: number) => number): void => {
    parts.forEach((part, p) => {
      if (part.empty || part.rootLevel !== L) return;
      rootVoxels[p] = voxels(part.root);
      rootCounts[p] = counts(part.root);
    });
  };
  rootsOn(leafLevel.index, (w) => leafVoxels(leaves[2 * w], leaves[2 * w + 1]), (w) => leafCount(leaves[2 * w], leaves[2 * w + 1], lod));
  // Counts of the level below the one being verified, by word offset.
  let childVoxels: Float64Array | null = null;
  let childCounts: Float64Array | null = null;
  for (let L = info.depth - 3; L >= 0; L--) {
    const level = levels[L];
    const words = level.words;
    const voxels = new Float64Array(level.itemCount);
    const counts = lod ? new Float64Array(level.itemCount) : voxels;
    const childIsLeaf = L + 1 === info.depth - 2;
    let p = 0;
    while (p < level.itemCount) {
      const n = popcount32(words[p] & 0xff);
      let sumVoxels = 0;
      let sumCounts = 0;
      for (let k = 0; k < n; k++) {
        const target = words[p + 1 + k];
        let v: number, c: number;
        if (childIsLeaf) {
          v = leafVoxels(leaves[2 * target], leaves[2 * target + 1]);
          c = lod ? leafCount(leaves[2 * target], leaves[2 * target + 1], true) : v;
        } else {
          v = childVoxels![target];
          c = childCounts![target];
        }
        if (mode === CounterMode.perPointer) {
          const w = p + 1 + n + k;
          if (storedPrefix(level, w) !== sumCounts) {
            throw new SvdagError("counter_mismatch", "CNT-003", `prefix ${k} is ${storedPrefix(level, w)}, the subtrees before it hold ${sumCounts}`, level.base + 16 + 4 * w);
          }
        }
        sumVoxels += v;
        sumCounts += c;
      }
      const count = lod ? 1 + sumCounts : sumCounts;
      if (mode === CounterMode.perNode) {
        const stored = storedNodeCount(level, p);
        if (stored !== count) throw new SvdagError("counter_mismatch", "CNT-003", `the node's counter is ${stored}, its subtree holds ${count}`, level.base + 16 + 4 * p);
      }
      voxels[p] = sumVoxels;
      if (lod) counts[p] = count;
      p += mode === CounterMode.perPointer ? 1 + 2 * n : 1 + n;
    }
    rootsOn(L, (w) => voxels[w], (w) => counts[w]);
    childVoxels = voxels;
    childCounts = counts;
  }
  let totalVoxels = 0;
  let totalAttributes = 0;
  parts.forEach((part, p) => {
    const at = partTableBase + 8 + 40 * p;
    check(part.voxelCount === rootVoxels[p], "counter_mismatch", "PART-004", `part ${p} says ${part.voxelCount} voxels, its root holds ${rootVoxels[p]}`, at + 8);
    const expected = mode === CounterMode.none ? 0 : rootCounts[p];
    check(part.attributeCount === expected, "counter_mismatch", "PART-004", `part ${p} says ${part.attributeCount} attributes, its root's count is ${expected}`, at + 24);
    totalVoxels += part.voxelCount;
    totalAttributes += part.attributeCount;
  });
  check(info.voxelCount === totalVoxels, "counter_mismatch", "GEOM-004", "voxel_count is not the sum of the parts' voxel counts", infoBase + 16);
  check(info.attributeCount === totalAttributes, "counter_mismatch", "GEOM-004", "attribute_count is not the sum of the parts' attribute counts", infoBase + 24);
  check(totalVoxels <= Number.MAX_SAFE_INTEGER && totalAttributes <= Number.MAX_SAFE_INTEGER, "limit_exceeded", "LIM-001", "more than 2^53 - 1 voxels or attributes: beyond this reader's exact integer range");
}
