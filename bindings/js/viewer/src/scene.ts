// From the reader's verified levels and streams to what the GPU needs: the
// words of each level with, per pointer, the attributes of the siblings
// before it; the bounding box `svdag render` frames; colours as RGBA8.

import type { AttributeStream, CodedStream, Level, RawStream, SvdagReader } from "../../src/index.js";
import { Vec3 } from "./camera.js";

const popcount = (v: number): number => {
  v = v - ((v >>> 1) & 0x55555555);
  v = (v & 0x33333333) + ((v >>> 2) & 0x33333333);
  return (((v + (v >>> 4)) & 0x0f0f0f0f) * 0x01010101) >>> 24;
};

function leafCount(lo: number, hi: number, lod: boolean): number {
  const v = popcount(lo) + popcount(hi);
  if (!lod) return v;
  let cells = 0;
  for (let c = 0; c < 4; c++) {
    if ((lo >>> (8 * c)) & 255) cells++;
    if ((hi >>> (8 * c)) & 255) cells++;
  }
  return 1 + cells + v;
}

function nodeCount(level: Level, w: number): number {
  const c = level.words[w] >>> 8;
  return c === 0xffffff ? level.overflow.get(w)! : c;
}

/** Level L's prefixes (the attributes of the siblings before each pointer,
 * at the pointer's word), from level L + 1's counts. */
export function levelPrefixes(reader: SvdagReader, L: number): Uint32Array {
  const info = reader.info!;
  const level = reader.levels[L];
  const child = reader.levels[L + 1];
  const out = new Uint32Array(level.itemCount);
  const lod = info.attributeMode === 1;
  const perPointer = info.counterMode === 1;
  if (info.counterMode === 2) return out;
  const words = level.words;
  let p = 0;
  while (p < level.itemCount) {
    const n = popcount(words[p] & 0xff);
    let sum = 0;
    for (let k = 0; k < n; k++) {
      if (perPointer) {
        const v = words[p + 1 + n + k];
        out[p + 1 + k] = v === 0xffffffff ? Math.min(level.overflow.get(p + 1 + n + k)!, 0xffffffff) : v;
      } else {
        out[p + 1 + k] = Math.min(sum, 0xffffffff);
        const t = words[p + 1 + k];
        sum += child.leaf ? leafCount(child.leaves[2 * t], child.leaves[2 * t + 1], lod) : nodeCount(child, t);
      }
    }
    p += perPointer ? 1 + 2 * n : 1 + n;
  }
  return out;
}

/** The box of the voxels as `svdag render` computes it: the tree walked
 * down to part level min(brick level, 8) (exact voxel bounds at the brick
 * level), over the levels available. In file voxels. */
export function voxelBox(reader: SvdagReader): { min: Vec3; max: Vec3; any: boolean } {
  const parts = reader.parts!;
  const levels = reader.levels;
  const lo: Vec3 = [Infinity, Infinity, Infinity], hi: Vec3 = [-Infinity, -Infinity, -Infinity];
  let any = false;
  const grow = (l: Vec3, h: Vec3, scale: number): void => {
    for (let a = 0; a < 3; a++) {
      lo[a] = Math.min(lo[a], l[a] * scale);
      hi[a] = Math.max(hi[a], h[a] * scale);
    }
    any = true;
  };
  parts.forEach((part) => {
    if (part.empty || part.voxelCount === 0 && reader.isComplete) return;
    if (part.rootLevel >= levels.length) return;
    const pd = part.depth;
    const brick = pd - 2;
    const stop = Math.min(brick, 8, levels.length - 1 - part.rootLevel);
    const scale = 2 ** part.rootLevel;
    const stack: [number, number, number, number, number][] = [[0, part.root, 0, 0, 0]];
    while (stack.length) {
      const [l, w, x, y, z] = stack.pop()!;
      const size = 2 ** (pd - l);
      const fileLevel = part.rootLevel + l;
      if (l === brick) {
        const L = levels[fileLevel];
        const mlo = L.leaves[2 * w], mhi = L.leaves[2 * w + 1];
        const bl: Vec3 = [4, 4, 4], bh: Vec3 = [-1, -1, -1];
        for (let b = 0; b < 64; b++) {
          if (!((b < 32 ? mlo >>> b : mhi >>> (b - 32)) & 1)) continue;
          // b = morton(x, y, z) of the local coordinates.
          const c = [(b & 1) | ((b >> 2) & 2), ((b >> 1) & 1) | ((b >> 3) & 2), ((b >> 2) & 1) | ((b >> 4) & 2)];
          for (let a = 0; a < 3; a++) { bl[a] = Math.min(bl[a], c[a]); bh[a] = Math.max(bh[a], c[a]); }
        }
        grow([x * size + bl[0], y * size + bl[1], z * size + bl[2]], [x * size + bh[0] + 1, y * size + bh[1] + 1, z * size + bh[2] + 1], scale);
        continue;
      }
      if (l === stop) {
        grow([x * size, y * size, z * size], [(x + 1) * size, (y + 1) * size, (z + 1) * size], scale);
        continue;
      }
      const L = levels[fileLevel];
      const mask = L.words[w] & 0xff;
      let k = 0;
      for (let c = 0; c < 8; c++) {
        if (!(mask & (1 << c))) continue;
        stack.push([l + 1, L.words[w + 1 + k], 2 * x + (c & 1), 2 * y + ((c >> 1) & 1), 2 * z + ((c >> 2) & 1)]);
        k++;
      }
    }
  });
  if (!any) return { min: [0, 0, 0], max: [1, 1, 1], any };
  return { min: lo, max: hi, any };
}

const srgbOfLinear = (v: number): number => {
  if (!(v > 0)) return 0;
  if (v >= 1) return 255;
  return Math.round((v <= 0.0031308 ? v * 12.92 : 1.055 * v ** (1 / 2.4) - 0.055) * 255);
};

/** How a stream's elements become displayed sRGB8 colours. */
export interface ColorMapping {
  /** First channel shown. */
  channel: number;
  kind: "srgb8" | "linear" | "normal";
}

export function colorMapping(s: AttributeStream, colorSpace: string | undefined, channel = 0): ColorMapping | null {
  if (channel === 3) {
    // channels 3..5 of a generic 6-channel stream: the normal of `svdag voxelize --normals`
    return s.semantic === "generic" && s.channelCount === 6 && colorSpace ? { channel: 3, kind: "normal" } : null;
  }
  if ((s.semantic === "color-srgb" || s.semantic === "color-linear") && s.channelCount >= 3) {
    return { channel: 0, kind: s.semantic === "color-srgb" && s.channelType === "u8" ? "srgb8" : s.semantic === "color-srgb" ? "srgb8" : "linear" };
  }
  if (s.semantic === "normal" && s.channelCount === 3) return { channel: 0, kind: "normal" };
  if (s.semantic === "generic" && (s.channelCount === 3 || s.channelCount === 6) && colorSpace) {
    return { channel: 0, kind: colorSpace === "linear" ? "linear" : "srgb8" };
  }
  return null;
}

/** RGBA8 of elements [first, first + count) of a raw stream. */
export function rawColors(s: RawStream, m: ColorMapping, first: number, count: number): Uint8Array {
  const out = new Uint8Array(4 * count);
  const fast = s.channelType === "u8" && m.kind === "srgb8";
  const stride = s.channelCount;
  for (let i = 0; i < count; i++) {
    if (fast) {
      const at = (first + i) * stride + m.channel;
      out[4 * i] = s.data[at];
      out[4 * i + 1] = s.data[at + 1];
      out[4 * i + 2] = s.data[at + 2];
    } else {
      const e = s.element(first + i)!;
      const scale = s.channelType === "u8" ? 1 / 255 : s.channelType === "u16" ? 1 / 65535 : 1;
      for (let c = 0; c < 3; c++) {
        let v = e[m.channel + c] * scale;
        if (m.kind === "normal") v = s.channelType === "f32" ? (v + 1) / 2 : v;
        out[4 * i + c] = m.kind === "linear" ? srgbOfLinear(v) : Math.max(0, Math.min(255, Math.round(v * 255)));
      }
    }
    out[4 * i + 3] = 255;
  }
  return out;
}

/** RGBA8 of decoded chunk k of a coded colour stream. */
export function chunkColors(s: CodedStream, k: number, m: ColorMapping): Uint8Array {
  const rgb = s.decodeChunk(k);
  const n = rgb.length / 3;
  const out = new Uint8Array(4 * n);
  for (let i = 0; i < n; i++) {
    for (let c = 0; c < 3; c++) {
      const v = rgb[3 * i + c];
      out[4 * i + c] = m.kind === "linear" ? srgbOfLinear(v / 255) : v;
    }
    out[4 * i + 3] = 255;
  }
  return out;
}
