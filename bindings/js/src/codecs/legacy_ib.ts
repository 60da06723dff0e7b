// Colour stream `legacy-ib` (spec 9.4): paper IB's variable bits per
// weight in macro blocks of 16384 colours, bit-exact with the published
// arrays, reconstructed with the integer rules [LEG-020..022].

import { check } from "../errors.js";
import { align8, allZero, u64 } from "../le.js";
import { wordsOf } from "../geometry.js";
import { ChunkDecoder, expand565, interpolate, put, readMsbFirst } from "./common.js";

const MACRO = 16384;
const SENTINEL = 0xffff;

function expand101210(c: number): number {
  const r10 = c & 1023, g12 = (c >>> 10) & 4095, b10 = (c >>> 22) & 1023;
  const r = ((r10 * 255 + 511) / 1023) | 0;
  const g = ((g12 * 255 + 2047) / 4095) | 0;
  const b = ((b10 * 255 + 511) / 1023) | 0;
  return r | (g << 8) | (b << 16);
}

class LegacyIb implements ChunkDecoder {
  constructor(
    readonly count: number,
    private readonly firstHeader: Float64Array,
    private readonly firstWeightBit: Float64Array,
    private readonly headers: Uint32Array,
    private readonly colors: Uint32Array,
    private readonly weights: Uint32Array,
  ) {}

  /** The block of local colour l of macro block m. */
  private block(m: number, l: number): number {
    let lo = this.firstHeader[m];
    let hi = (m + 1 < this.firstHeader.length ? this.firstHeader[m + 1] : this.headers.length) - 1;
    while (lo < hi) {
      const mid = (lo + hi + 1) >>> 1;
      if ((this.headers[mid] & 0x3fff) <= l) lo = mid;
      else hi = mid - 1;
    }
    return lo;
  }

  private color(m: number, k: number, l: number): number {
    const h = this.headers[k];
    const offset = h >>> 16;
    if (offset === SENTINEL) return expand101210(this.colors[k]); // [LEG-012]: bits 14-15 ignored
    const bpw = ((h >>> 14) & 3) + 1;
    const e = this.colors[k];
    const q = this.firstWeightBit[m] + offset + (l - (h & 0x3fff)) * bpw;
    const w = readMsbFirst(this.weights, q, bpw);
    return interpolate(expand565(e & 0xffff), expand565(e >>> 16), w, (1 << bpw) - 1);
  }

  decode(i: number, out: Uint8Array, at: number): void {
    const m = Math.floor(i / MACRO);
    const l = i % MACRO;
    put(out, at, this.color(m, this.block(m, l), l));
  }

  decodeAll(out: Uint8Array, at: number): void {
    const palette = new Uint32Array(16);
    const macros = this.firstHeader.length;
    for (let m = 0; m < macros; m++) {
      const colorsInMacro = Math.min(MACRO, this.count - m * MACRO);
      const first = this.firstHeader[m];
      const end = m + 1 < macros ? this.firstHeader[m + 1] : this.headers.length;
      for (let k = first; k < end; k++) {
        const h = this.headers[k];
        const start = h & 0x3fff;
        const stop = k + 1 < end ? this.headers[k + 1] & 0x3fff : colorsInMacro;
        const o = at + 3 * m * MACRO;
        if (h >>> 16 === SENTINEL) {
          const c = expand101210(this.colors[k]);
          for (let l = start; l < stop; l++) put(out, o + 3 * l, c);
          continue;
        }
        // The block's 2^bpw colours once, then one lookup per colour.
        const bpw = ((h >>> 14) & 3) + 1;
        const d = (1 << bpw) - 1;
        const e = this.colors[k];
        const e0 = expand565(e & 0xffff), e1 = expand565(e >>> 16);
        for (let w = 0; w <= d; w++) palette[w] = interpolate(e0, e1, w, d);
        let q = this.firstWeightBit[m] + (h >>> 16);
        for (let l = start; l < stop; l++, q += bpw) put(out, o + 3 * l, palette[readMsbFirst(this.weights, q, bpw)]);
      }
    }
  }
}

/** Parses and fully validates a legacy-ib payload of n colours; `base` is
 * its file offset (for error offsets). */
export function parseLegacyIb(p: Uint8Array, n: number, base: number): ChunkDecoder {
  check(p.length >= 24, "malformed", "LEG-001", "the payload is shorter than 24 bytes", base);
  const macroCount = u64(p, 0);
  const blockCount = u64(p, 8);
  const weightWords = u64(p, 16);
  check(macroCount === Math.ceil(n / MACRO), "malformed", "LEG-001", `macro_count ${macroCount} is not ceil(${n} / 16384)`, base);
  // Bound each count by the payload before multiplying ([LIM-001]).
  const room = p.length - 24;
  check(blockCount <= room / 8 && weightWords <= room / 4, "malformed", "LEG-002", "the counts do not fit the payload", base + 8);
  const used = 24 + 16 * macroCount + 8 * blockCount + 4 * weightWords;
  check(p.length === align8(used), "malformed", "LEG-002", "the payload length is not align8(24 + 16 * macro_count + 8 * block_count + 4 * weight_word_count)", base);
  check(allZero(p, used, p.length) < 0, "malformed", "LEG-002", "padding is not zero", base + used);
  const firstHeader = new Float64Array(macroCount);
  const firstWeightBit = new Float64Array(macroCount);
  for (let m = 0; m < macroCount; m++) {
    firstHeader[m] = u64(p, 24 + 16 * m);
    firstWeightBit[m] = u64(p, 32 + 16 * m);
  }
  const headersAt = 24 + 16 * macroCount;
  const headers = wordsOf(p, headersAt, blockCount);
  const colors = wordsOf(p, headersAt + 4 * blockCount, blockCount);
  const weights = wordsOf(p, headersAt + 8 * blockCount, weightWords);
  const weightBits = 32 * weightWords;
  // [LEG-003], [LEG-004]
  if (macroCount === 0) check(blockCount === 0, "malformed", "LEG-003", "headers without macro blocks", base + 8);
  for (let m = 0; m < macroCount; m++) {
    const at = base + 24 + 16 * m;
    if (m === 0) check(firstHeader[0] === 0, "malformed", "LEG-003", "first_header of macro block 0 is not 0", at);
    else check(firstHeader[m] > firstHeader[m - 1], "malformed", "LEG-003", "first_header is not strictly increasing", at);
    check(firstHeader[m] < blockCount, "malformed", "LEG-003", "first_header is past the last header", at);
    check(firstWeightBit[m] <= weightBits, "malformed", "LEG-004", "first_weight_bit is past the weight stream", at + 8);
  }
  // [LEG-010], [LEG-011]
  for (let m = 0; m < macroCount; m++) {
    const colorsInMacro = Math.min(MACRO, n - m * MACRO);
    const first = firstHeader[m];
    const end = m + 1 < macroCount ? firstHeader[m + 1] : blockCount;
    let previousStart = -1;
    for (let k = first; k < end; k++) {
      const at = base + headersAt + 4 * k;
      const h = headers[k];
      const start = h & 0x3fff;
      if (k === first) check(start === 0, "malformed", "LEG-010", "the first block of a macro block does not start at 0", at);
      else check(start > previousStart, "malformed", "LEG-010", "block starts are not strictly increasing", at);
      check(start < colorsInMacro, "malformed", "LEG-010", "a block starts past its macro block", at);
      previousStart = start;
    }
    for (let k = first; k < end; k++) {
      const h = headers[k];
      if (h >>> 16 === SENTINEL) continue;
      const start = h & 0x3fff;
      const stop = k + 1 < end ? headers[k + 1] & 0x3fff : colorsInMacro;
      const bpw = ((h >>> 14) & 3) + 1;
      check(firstWeightBit[m] + (h >>> 16) + (stop - start) * bpw <= weightBits, "malformed", "LEG-011", "a block's weights run past the weight stream", base + headersAt + 4 * k);
    }
  }
  return new LegacyIb(n, firstHeader, firstWeightBit, headers, colors, weights);
}
