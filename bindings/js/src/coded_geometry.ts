// Coded geometry (spec 7.5, section type 0x0050, required-feature bit 5):
// the octree of every part coded level by level with a context-adaptive
// binary range coder. The reader decodes the tree one section at a time,
// then builds a DAG from it: level sections of the same layout as stored
// ones (spec 7), so every query and check of the DAG form applies as it is.
//
// The tree is held as typed arrays per level: the child masks in level
// order, each part's range, each node's first child one level down, and the
// face neighbours of the level being decoded. Neighbours are carried down:
// a node's neighbour across a face is a sibling, or a child of its parent's
// neighbour on that side, so no coordinates are ever looked up.

import { check } from "./errors.js";
import { AttributeMode, CounterMode, EMPTY_ROOT, NODE_ESCAPE, POINTER_ESCAPE } from "./format.js";
import { GeometryInfo, Level, PartEntry } from "./geometry.js";
import { popcount32, u64 } from "./le.js";

/** node_count and coded_length before the coded stream. */
export const CODED_HEADER_SIZE = 16;
/** What a node of a coded level counts as against the limits ([OCC-014]). */
export const CODED_BYTES_PER_NODE = 64;
const NONE = -1;
const CONTEXTS = 8192;

/** The bits of m below bit c. */
function below(m: number, c: number): number {
  return popcount32(m & ((1 << c) - 1));
}

/** LZMA's binary range decoder with 12-bit probabilities (spec 7.5). */
class RangeDecoder {
  private at = 5;
  private range = 0xffffffff;
  private code: number;
  overrun = false;

  constructor(private readonly s: Uint8Array) {
    this.code = ((s[1] << 24) | (s[2] << 16) | (s[3] << 8) | s[4]) >>> 0;
  }

  decode(prob: Uint16Array, k: number): number {
    const p = prob[k];
    const bound = (this.range >>> 12) * p;
    let bit: number;
    if (this.code < bound) {
      this.range = bound;
      prob[k] = p + ((4096 - p) >>> 4);
      bit = 0;
    } else {
      this.code -= bound;
      this.range -= bound;
      prob[k] = p - (p >>> 4);
      bit = 1;
    }
    while (this.range < 0x1000000) {
      // [OCC-012]: every byte read must be there.
      if (this.at >= this.s.length) {
        this.overrun = true;
        return bit;
      }
      this.range = (this.range * 256) >>> 0;
      this.code = ((this.code * 256) + this.s[this.at++]) >>> 0;
    }
    return bit;
  }
}

/** The parts as the tree sees them. */
export interface CodedPart {
  rootLevel: number;
  nonEmpty: boolean;
}

/** The tree of a file with coded geometry, decoded level by level. */
export class CodedTree {
  /** Levels decoded so far. */
  decoded = 0;
  private readonly masks: Uint8Array[] = [];
  private readonly partFirst: Float64Array[] = [];
  private readonly partNodes: Float64Array[] = [];
  /** Per level: each node's first child on the next level (set by layout). */
  private readonly firstChild: Uint32Array[] = [];
  /** Face neighbours of the level laid out last: 6 per node, -x +x -y +y -z +z. */
  private neighbours = new Int32Array(0);
  private pendingCount = -1;

  constructor(private readonly depth: number, private readonly parts: CodedPart[]) {}

  /** The number of nodes of the next level ([OCC-005]), from the masks of
   * the level above; nothing is allocated for the level yet. */
  nextCount(): number {
    const L = this.decoded;
    let n = 0;
    for (let p = 0; p < this.parts.length; p++) {
      const { rootLevel, nonEmpty } = this.parts[p];
      if (!nonEmpty || rootLevel > L) continue;
      if (rootLevel === L) {
        n++;
        continue;
      }
      const masks = this.masks[L - 1];
      const first = this.partFirst[L - 1][p];
      const end = first + this.partNodes[L - 1][p];
      for (let i = first; i < end; i++) n += popcount32(masks[i]);
    }
    this.pendingCount = n;
    return n;
  }

  /** Lays out the next level (nextCount first) and decodes its masks from
   * `coded`, the section's bytes after its header. False when the stream
   * is not valid ([OCC-012]). */
  decodeNext(coded: Uint8Array): boolean {
    const L = this.decoded;
    const n = this.pendingCount;
    this.layout(L, n);
    if (coded.length < 5 || coded[0] !== 0) return false;
    const rc = new RangeDecoder(coded);
    const prob = new Uint16Array(CONTEXTS).fill(2048);
    const masks = this.masks[L];
    const nb = this.neighbours;
    const lc = Math.min(3, this.depth - 1 - L);
    for (let i = 0; i < n; i++) {
      // The parts of the context that do not depend on this node's own bits.
      let minusX = 0, minusY = 0, minusZ = 0;
      if (nb[6 * i] !== NONE) minusX = masks[nb[6 * i]];
      if (nb[6 * i + 2] !== NONE) minusY = masks[nb[6 * i + 2]];
      if (nb[6 * i + 4] !== NONE) minusZ = masks[nb[6 * i + 4]];
      const plus = (nb[6 * i + 1] !== NONE ? 1 : 0) | (nb[6 * i + 3] !== NONE ? 2 : 0) | (nb[6 * i + 5] !== NONE ? 4 : 0);
      let m = 0;
      for (let c = 0; c < 8; c++) {
        if (c === 7 && m === 0) {
          m = 0x80; // a mask is never 0: bit 7 is not coded
          break;
        }
        let a = 0, b = 0;
        // Axis x (bit 0), y (bit 1), z (bit 2): the position one step down
        // is in this node when c has the axis bit set, else in the node
        // before; one step up it is in this node when the bit is clear.
        if (c & 1) { a |= (m >>> (c ^ 1)) & 1; b |= plus & 1; } else { a |= (minusX >>> (c | 1)) & 1; b |= 1; }
        if (c & 2) { a |= ((m >>> (c ^ 2)) & 1) << 1; b |= plus & 2; } else { a |= ((minusY >>> (c | 2)) & 1) << 1; b |= 2; }
        if (c & 4) { a |= ((m >>> (c ^ 4)) & 1) << 2; b |= plus & 4; } else { a |= ((minusZ >>> (c | 4)) & 1) << 2; b |= 4; }
        const set = Math.min(3, popcount32(m));
        if (rc.decode(prob, (lc << 11) | (c << 8) | (a << 5) | (b << 2) | set)) m |= 1 << c;
      }
      masks[i] = m;
      if (rc.overrun) return false;
    }
    this.decoded++;
    return true;
  }

  private layout(L: number, n: number): void {
    const first = new Float64Array(this.parts.length);
    const nodes = new Float64Array(this.parts.length);
    const masks = new Uint8Array(n);
    const nb = new Int32Array(6 * n).fill(NONE);
    const up = L > 0 ? this.masks[L - 1] : null;
    const fc = L > 0 ? new Uint32Array(this.masks[L - 1].length) : null;
    const old = this.neighbours;
    let at = 0;
    for (let p = 0; p < this.parts.length; p++) {
      first[p] = at;
      const { rootLevel, nonEmpty } = this.parts[p];
      if (nonEmpty && rootLevel === L) {
        at++; // a root has no neighbours: each part is its own grid
      } else if (nonEmpty && rootLevel < L) {
        const begin = this.partFirst[L - 1][p];
        const end = begin + this.partNodes[L - 1][p];
        for (let i = begin; i < end; i++) {
          fc![i] = at;
          at += popcount32(up![i]);
        }
        for (let i = begin; i < end; i++) {
          const m = up![i];
          let k = fc![i];
          for (let c = 0; c < 8; c++) {
            if (!((m >>> c) & 1)) continue;
            for (let axis = 0; axis < 3; axis++) {
              const bit = 1 << axis;
              const other = c ^ bit;
              const sibling = (m >>> other) & 1 ? fc![i] + below(m, other) : NONE;
              // Across the parent's face on the side of c's axis bit.
              const M = old[6 * i + 2 * axis + ((c & bit) ? 1 : 0)];
              const across = M !== NONE && (up![M] >>> other) & 1 ? fc![M] + below(up![M], other) : NONE;
              nb[6 * k + 2 * axis] = c & bit ? sibling : across;
              nb[6 * k + 2 * axis + 1] = c & bit ? across : sibling;
            }
            k++;
          }
        }
      }
      nodes[p] = at - first[p];
    }
    this.partFirst[L] = first;
    this.partNodes[L] = nodes;
    this.masks[L] = masks;
    if (fc) this.firstChild[L - 1] = fc;
    this.neighbours = nb;
  }

  /** The child masks of a decoded level, in level order. */
  levelMasks(level: number): Uint8Array {
    return this.masks[level];
  }

  /** The voxels of part p: the set bits of its last level ([OCC-006]). */
  partVoxels(p: number): number {
    const L = this.depth - 1;
    const masks = this.masks[L];
    let v = 0;
    for (let i = this.partFirst[L][p], end = i + this.partNodes[L][p]; i < end; i++) v += popcount32(masks[i]);
    return v;
  }

  /** Builds the DAG of the decoded tree: every distinct subtree once, the
   * level sections of spec 7 with the file's counter mode, and each part's
   * root. The levels carry `base` for error offsets. */
  buildDag(info: GeometryInfo, parts: PartEntry[], base: number): { levels: Level[]; roots: number[] } {
    const d = this.depth;
    const lod = info.attributeMode === AttributeMode.lod;
    const mode = info.counterMode;
    const leafLevel = d - 2;
    // Bricks (tree level d - 2) become leaves of 64 bits made of their cells.
    const bricks = this.masks[leafLevel];
    const cells = this.masks[d - 1];
    const cellFirst = this.firstChild[leafLevel];
    const leafIndex = new Map<string, number>();
    const lo: number[] = [];
    const hi: number[] = [];
    let refs = new Uint32Array(bricks.length);
    let counts = new Float64Array(bricks.length);
    for (let i = 0; i < bricks.length; i++) {
      const m = bricks[i];
      let l = 0, h = 0, k = cellFirst[i], voxels = 0, nonEmpty = 0;
      for (let c = 0; c < 8; c++) {
        if (!((m >>> c) & 1)) continue;
        const cell = cells[k++];
        voxels += popcount32(cell);
        nonEmpty++;
        if (c < 4) l |= cell << (8 * c);
        else h |= cell << (8 * (c - 4));
      }
      l >>>= 0;
      h >>>= 0;
      const key = `${l},${h}`;
      let ref = leafIndex.get(key);
      if (ref === undefined) {
        ref = lo.length;
        leafIndex.set(key, ref);
        lo.push(l);
        hi.push(h);
      }
      refs[i] = ref;
      counts[i] = lod ? 1 + nonEmpty + voxels : voxels;
    }
    const leaves = new Uint32Array(2 * lo.length);
    for (let i = 0; i < lo.length; i++) {
      leaves[2 * i] = lo[i];
      leaves[2 * i + 1] = hi[i];
    }
    const levels: Level[] = new Array(d - 1);
    levels[leafLevel] = {
      index: leafLevel, leaf: true, itemCount: lo.length, words: new Uint32Array(0), leaves,
      starts: new Uint8Array(0), nodeCount: lo.length, overflow: new Map(), base,
    };
    const roots = parts.map(() => EMPTY_ROOT);
    const takeRoots = (L: number): void => {
      parts.forEach((part, p) => {
        if (!part.empty && part.rootLevel === L) roots[p] = refs[this.partFirst[L][p]];
      });
    };
    takeRoots(leafLevel);
    for (let L = leafLevel - 1; L >= 0; L--) {
      const masks = this.masks[L];
      const fc = this.firstChild[L];
      const nodeIndex = new Map<string, number>();
      const words: number[] = [];
      const overflow = new Map<number, number>();
      const hereRefs = new Uint32Array(masks.length);
      const hereCounts = new Float64Array(masks.length);
      for (let i = 0; i < masks.length; i++) {
        const m = masks[i];
        const n = popcount32(m);
        let key = `${m}`;
        let sum = 0;
        for (let k = 0; k < n; k++) {
          key += `,${refs[fc[i] + k]}`;
          sum += counts[fc[i] + k];
        }
        const count = lod ? 1 + sum : sum;
        let ref = nodeIndex.get(key);
        if (ref === undefined) {
          ref = words.length;
          nodeIndex.set(key, ref);
          let header = m;
          if (mode === CounterMode.perNode) {
            // Counts that do not fit 24 bits go to the overflow table (spec 7.3).
            if (count >= NODE_ESCAPE) overflow.set(ref, count);
            header = (m | (Math.min(count, NODE_ESCAPE) << 8)) >>> 0;
          }
          words.push(header);
          for (let k = 0; k < n; k++) words.push(refs[fc[i] + k]);
          if (mode === CounterMode.perPointer) {
            let prefix = 0;
            for (let k = 0; k < n; k++) {
              if (prefix >= POINTER_ESCAPE) overflow.set(words.length, prefix);
              words.push(Math.min(prefix, POINTER_ESCAPE));
              prefix += counts[fc[i] + k];
            }
          }
        }
        hereRefs[i] = ref;
        hereCounts[i] = count;
      }
      const w = Uint32Array.from(words);
      const starts = new Uint8Array(Math.ceil(w.length / 8));
      for (const start of nodeIndex.values()) starts[start >>> 3] |= 1 << (start & 7);
      levels[L] = {
        index: L, leaf: false, itemCount: w.length, words: w, leaves: new Uint32Array(0), starts,
        nodeCount: nodeIndex.size, overflow: new Map([...overflow.entries()].sort((x, y) => x[0] - y[0])), base,
      };
      refs = hereRefs;
      counts = hereCounts;
      takeRoots(L);
    }
    return { levels, roots };
  }
}

/** node_count and the coded bytes of a geometry-coded section, after
 * [OCC-003]: decoded_length is 16 + coded_length. */
export function codedLevelFields(d: Uint8Array, base: number, level: number): { nodeCount: number; coded: Uint8Array } {
  check(d.length >= CODED_HEADER_SIZE && u64(d, 8) === d.length - CODED_HEADER_SIZE, "malformed", "OCC-003",
    `coded level ${level}: coded_length disagrees with the section's length`, base + 8);
  return { nodeCount: u64(d, 0), coded: d.subarray(CODED_HEADER_SIZE) };
}
