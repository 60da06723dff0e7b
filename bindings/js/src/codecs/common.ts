// What the block colour codecs share: the decoder interface of one chunk
// payload, RGB565 endpoints and the integer interpolation of [LEG-021].

export interface ChunkDecoder {
  /** Colours in the chunk. */
  readonly count: number;
  /** Writes the RGB of local colour i to out[at..at + 2]. */
  decode(i: number, out: Uint8Array, at: number): void;
  /** Writes all colours, RGB packed, from out[at]. */
  decodeAll(out: Uint8Array, at: number): void;
}

/** [LEG-020]: an RGB565 endpoint (R in bits 0-4, G 5-10, B 11-15) to 8 bits
 * per channel, packed as R | G << 8 | B << 16. */
export function expand565(e: number): number {
  const r5 = e & 31, g6 = (e >>> 5) & 63, b5 = (e >>> 11) & 31;
  return ((r5 << 3) | (r5 >>> 2)) | (((g6 << 2) | (g6 >>> 4)) << 8) | (((b5 << 3) | (b5 >>> 2)) << 16);
}

/** [LEG-021]: the colour with weight w between expanded endpoints e0, e1
 * (packed as expand565 gives them), D = 2^bpw - 1. */
export function interpolate(e0: number, e1: number, w: number, d: number): number {
  const half = d >>> 1;
  const r = ((e0 & 255) * (d - w) + (e1 & 255) * w + half) / d | 0;
  const g = (((e0 >>> 8) & 255) * (d - w) + ((e1 >>> 8) & 255) * w + half) / d | 0;
  const b = (((e0 >>> 16) & 255) * (d - w) + ((e1 >>> 16) & 255) * w + half) / d | 0;
  return r | (g << 8) | (b << 16);
}

export function put(out: Uint8Array, at: number, rgb: number): void {
  out[at] = rgb & 255;
  out[at + 1] = (rgb >>> 8) & 255;
  out[at + 2] = (rgb >>> 16) & 255;
}

/** The `bits` bits at MSB-first stream bit q of big-endian-ordered u32
 * words ([LEG-013]): stream bit q is bit 31 - (q mod 32) of word q / 32. */
export function readMsbFirst(words: Uint32Array, q: number, bits: number): number {
  const w = Math.floor(q / 32);
  const s = q % 32;
  if (s + bits <= 32) return (words[w] >>> (32 - s - bits)) & ((1 << bits) - 1);
  const firstBits = 32 - s;
  const restBits = bits - firstBits;
  const high = words[w] & ((1 << firstBits) - 1);
  return (high << restBits) | (words[w + 1] >>> (32 - restBits));
}
