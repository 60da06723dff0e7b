// XXH64 with seed 0 (spec 1.1), computed on 32-bit halves: JavaScript has no
// 64-bit integer arithmetic except BigInt, which is far too slow for
// checksumming whole sections. Each 64-bit value is a (hi, lo) pair of
// unsigned 32-bit numbers; the helpers leave their result in RH, RL.

import { xxh64Wasm } from "./xxh64_wasm.js";

let RH = 0;
let RL = 0;

// The five primes, as (hi, lo).
const P1H = 0x9e3779b1, P1L = 0x85ebca87;
const P2H = 0xc2b2ae3d, P2L = 0x27d4eb4f;
const P3H = 0x165667b1, P3L = 0x9e3779f9;
const P4H = 0x85ebca77, P4L = 0xc2b2ae63;
const P5H = 0x27d4eb2f, P5L = 0x165667c5;

/** (ah, al) * (bh, bl) mod 2^64. */
function mul(ah: number, al: number, bh: number, bl: number): void {
  const a0 = al & 0xffff, a1 = al >>> 16, b0 = bl & 0xffff, b1 = bl >>> 16;
  const lo = a0 * b0;
  const m1 = a1 * b0;
  const m2 = a0 * b1;
  const t = (lo >>> 16) + (m1 & 0xffff) + (m2 & 0xffff);
  RL = (((t & 0xffff) << 16) | (lo & 0xffff)) >>> 0;
  const hi = a1 * b1 + (m1 >>> 16) + (m2 >>> 16) + (t >>> 16);
  RH = (hi + Math.imul(ah, bl) + Math.imul(al, bh)) >>> 0;
}

function add(ah: number, al: number, bh: number, bl: number): void {
  const lo = al + bl;
  RL = lo >>> 0;
  RH = (ah + bh + (lo > 0xffffffff ? 1 : 0)) >>> 0;
}

function rotl(h: number, l: number, r: number): void {
  if (r >= 32) {
    const t = h;
    h = l;
    l = t;
    r -= 32;
  }
  if (r === 0) {
    RH = h >>> 0;
    RL = l >>> 0;
    return;
  }
  RH = ((h << r) | (l >>> (32 - r))) >>> 0;
  RL = ((l << r) | (h >>> (32 - r))) >>> 0;
}

function load32(b: Uint8Array, o: number): number {
  return (b[o] | (b[o + 1] << 8) | (b[o + 2] << 16) | (b[o + 3] << 24)) >>> 0;
}

/** round(acc, input) = rotl(acc + input * P2, 31) * P1, on (RH, RL). */
function round(acch: number, accl: number, inh: number, inl: number): void {
  mul(inh, inl, P2H, P2L);
  add(acch, accl, RH, RL);
  rotl(RH, RL, 31);
  mul(RH, RL, P1H, P1L);
}


const LANES = new Uint32Array(8);

/** One stripe lane: acc = rotl(acc + input * P2, 31) * P1, with acc in
 * lanes[i] (hi), lanes[i + 1] (lo) and the input the u64 at b[p]. Written
 * out (no helper calls) because it is the inner loop. */
function lane(s: Uint32Array, i: number, b: Uint8Array, p: number): void {
  const il = (b[p] | (b[p + 1] << 8) | (b[p + 2] << 16) | (b[p + 3] << 24)) >>> 0;
  const ih = (b[p + 4] | (b[p + 5] << 8) | (b[p + 6] << 16) | (b[p + 7] << 24)) >>> 0;
  let a0 = il & 0xffff, a1 = il >>> 16;
  let mid = a1 * 0xeb4f + a0 * 0x27d4 + ((a0 * 0xeb4f) >>> 16);
  const ml = Math.imul(il, P2L) >>> 0;
  const mh = (a1 * 0x27d4 + ((mid / 65536) >>> 0) + Math.imul(ih, P2L) + Math.imul(il, P2H)) >>> 0;
  let al = s[i + 1] + ml;
  const ah = (s[i] + mh + (al > 0xffffffff ? 1 : 0)) >>> 0;
  al = al >>> 0;
  const rh = ((ah << 31) | (al >>> 1)) >>> 0;
  const rl = ((al << 31) | (ah >>> 1)) >>> 0;
  a0 = rl & 0xffff;
  a1 = rl >>> 16;
  mid = a1 * 0xca87 + a0 * 0x85eb + ((a0 * 0xca87) >>> 16);
  s[i + 1] = Math.imul(rl, P1L);
  s[i] = a1 * 0x85eb + ((mid / 65536) >>> 0) + Math.imul(rh, P1L) + Math.imul(rl, P1H);
}

/** xxh64(bytes[start, end)) with seed 0, as a bigint. */
export function xxh64(bytes: Uint8Array, start = 0, end = bytes.length): bigint {
  const [h, l] = xxh64Pair(bytes, start, end);
  return (BigInt(h) << 32n) | BigInt(l);
}

/** Below this many bytes the JavaScript version is faster than copying
 * into WebAssembly memory. */
const WASM_FROM = 512;

/** The same as [hi, lo] unsigned 32-bit halves (no BigInt): through
 * WebAssembly where it is available and the input is not tiny. */
export function xxh64Pair(b: Uint8Array, start = 0, end = b.length): [number, number] {
  if (end - start >= WASM_FROM) {
    const h = xxh64Wasm(b, start, end);
    if (h) return h;
  }
  return xxh64Js(b, start, end);
}

/** The JavaScript version, on 32-bit halves. */
export function xxh64Js(b: Uint8Array, start = 0, end = b.length): [number, number] {
  const len = end - start;
  let p = start;
  let hh: number, hl: number;
  if (len >= 32) {
    // v1 = P1 + P2, v2 = P2, v3 = 0, v4 = -P1 (seed 0)
    add(P1H, P1L, P2H, P2L);
    const v = LANES;
    v[0] = RH; v[1] = RL;
    v[2] = P2H; v[3] = P2L;
    v[4] = 0; v[5] = 0;
    v[6] = ~P1H; v[7] = -P1L; // -P1 mod 2^64 (P1L is not 0: no carry)
    const limit = end - 32;
    while (p <= limit) {
      lane(v, 0, b, p);
      lane(v, 2, b, p + 8);
      lane(v, 4, b, p + 16);
      lane(v, 6, b, p + 24);
      p += 32;
    }
    const v1h = v[0], v1l = v[1], v2h = v[2], v2l = v[3], v3h = v[4], v3l = v[5], v4h = v[6], v4l = v[7];
    rotl(v1h, v1l, 1); let ah = RH, al = RL;
    rotl(v2h, v2l, 7); add(ah, al, RH, RL); ah = RH; al = RL;
    rotl(v3h, v3l, 12); add(ah, al, RH, RL); ah = RH; al = RL;
    rotl(v4h, v4l, 18); add(ah, al, RH, RL); hh = RH; hl = RL;
    const vs = [v1h, v1l, v2h, v2l, v3h, v3l, v4h, v4l];
    for (let i = 0; i < 8; i += 2) {
      round(0, 0, vs[i], vs[i + 1]);
      hh = (hh ^ RH) >>> 0;
      hl = (hl ^ RL) >>> 0;
      mul(hh, hl, P1H, P1L);
      add(RH, RL, P4H, P4L);
      hh = RH; hl = RL;
    }
  } else {
    hh = P5H;
    hl = P5L;
  }
  // h += len (len < 2^53)
  add(hh, hl, Math.floor(len / 4294967296) >>> 0, len >>> 0);
  hh = RH; hl = RL;
  while (p + 8 <= end) {
    round(0, 0, load32(b, p + 4), load32(b, p));
    hh = (hh ^ RH) >>> 0;
    hl = (hl ^ RL) >>> 0;
    rotl(hh, hl, 27);
    mul(RH, RL, P1H, P1L);
    add(RH, RL, P4H, P4L);
    hh = RH; hl = RL;
    p += 8;
  }
  if (p + 4 <= end) {
    mul(0, load32(b, p), P1H, P1L);
    hh = (hh ^ RH) >>> 0;
    hl = (hl ^ RL) >>> 0;
    rotl(hh, hl, 23);
    mul(RH, RL, P2H, P2L);
    add(RH, RL, P3H, P3L);
    hh = RH; hl = RL;
    p += 4;
  }
  while (p < end) {
    mul(0, b[p], P5H, P5L);
    hh = (hh ^ RH) >>> 0;
    hl = (hl ^ RL) >>> 0;
    rotl(hh, hl, 11);
    mul(RH, RL, P1H, P1L);
    hh = RH; hl = RL;
    p++;
  }
  // avalanche
  hl = (hl ^ (hh >>> 1)) >>> 0; // h ^= h >> 33
  mul(hh, hl, P2H, P2L);
  hh = RH; hl = RL;
  hl = (hl ^ ((hl >>> 29) | (hh << 3))) >>> 0; // h ^= h >> 29
  hh = (hh ^ (hh >>> 29)) >>> 0;
  mul(hh, hl, P3H, P3L);
  hh = RH; hl = RL;
  hl = (hl ^ hh) >>> 0; // h ^= h >> 32
  return [hh, hl];
}

/** Does the 8-byte little-endian checksum at bytes[at] equal xxh64 of
 * bytes[start, end) (of `data`)? */
export function checksumMatches(data: Uint8Array, start: number, end: number, stored: Uint8Array, at: number): boolean {
  const [h, l] = xxh64Pair(data, start, end);
  return load32(stored, at) === l && load32(stored, at + 4) === h;
}
