// Colour stream `native` (spec 9.6): blocks described by 1- to 3-byte
// descriptors, located through a page table, endpoints and weights in one
// LSB-first bit stream, BC7-like interpolation factors ([NAT-020..022]),
// and literal blocks whose colours are stored as they are ([NAT-012]).

// The descriptor's bpw field of a literal block, and its bits a colour.
const LITERAL = 7;
const LITERAL_BITS = 24;

import { check, SvdagError } from "../errors.js";
import { align8, allZero, u32, u64 } from "../le.js";
import { ChunkDecoder, put } from "./common.js";

function expand(v: number, k: number): number {
  return k === 8 ? v : (v << (8 - k)) | (v >>> (2 * k - 8));
}

class Native implements ChunkDecoder {
  private readonly factors: Uint8Array[];
  private readonly br: number;
  private readonly bg: number;
  private readonly bb: number;
  private readonly s: number;
  constructor(
    readonly count: number,
    private readonly bits: [number, number, number],
    private readonly stream: Uint8Array, // the bit stream with its padding and slack
    private readonly pageShift: number,
    private readonly pageBlock: Uint32Array,
    private readonly blockFirst: Float64Array,
    private readonly blockBit: Float64Array,
    private readonly blockBpw: Uint8Array,
  ) {
    this.br = bits[0];
    this.bg = bits[1];
    this.bb = bits[2];
    this.s = bits[0] + bits[1] + bits[2];
    // f = (128 w + D) / (2 D) for each bpw b (D = 2^b - 1), [NAT-022].
    this.factors = [new Uint8Array(1)];
    for (let b = 1; b <= 5; b++) {
      const d = (1 << b) - 1;
      const f = new Uint8Array(d + 1);
      for (let w = 0; w <= d; w++) f[w] = ((128 * w + d) / (2 * d)) | 0;
      this.factors.push(f);
    }
  }

  private read(q: number, k: number): number {
    const i = Math.floor(q / 8);
    const s = q % 8;
    return ((this.stream[i] | (this.stream[i + 1] << 8)) >>> s) & ((1 << k) - 1);
  }

  private endpoint(q: number): number {
    const br = this.br, bg = this.bg, bb = this.bb;
    const r = expand(this.read(q, br), br);
    const g = expand(this.read(q + br, bg), bg);
    const b = expand(this.read(q + br + bg, bb), bb);
    return r | (g << 8) | (b << 16);
  }

  private blockOf(i: number): number {
    let k = this.pageBlock[Math.floor(i / 2 ** this.pageShift)];
    const last = this.blockFirst.length - 1;
    while (k < last && this.blockFirst[k + 1] <= i) k++;
    return k;
  }

  // [NAT-023] colour i of a literal block: R, G, B of 8 bits.
  private literal(q: number): number {
    return this.read(q, 8) | (this.read(q + 8, 8) << 8) | (this.read(q + 16, 8) << 16);
  }

  private color(k: number, i: number): number {
    const q = this.blockBit[k];
    const bpw = this.blockBpw[k];
    if (bpw === LITERAL) return this.literal(q + (i - this.blockFirst[k]) * LITERAL_BITS);
    const e0 = this.endpoint(q);
    if (bpw === 0) return e0; // [NAT-021]
    const s = this.s;
    const e1 = this.endpoint(q + s);
    const w = this.read(q + 2 * s + (i - this.blockFirst[k]) * bpw, bpw);
    const f = this.factors[bpw][w];
    const r = ((64 - f) * (e0 & 255) + f * (e1 & 255) + 32) >>> 6;
    const g = ((64 - f) * ((e0 >>> 8) & 255) + f * ((e1 >>> 8) & 255) + 32) >>> 6;
    const b = ((64 - f) * ((e0 >>> 16) & 255) + f * ((e1 >>> 16) & 255) + 32) >>> 6;
    return r | (g << 8) | (b << 16);
  }

  decode(i: number, out: Uint8Array, at: number): void {
    put(out, at, this.color(this.blockOf(i), i));
  }

  decodeAll(out: Uint8Array, at: number): void {
    // Each block's 2^bpw colours once, then one palette lookup per colour.
    const blocks = this.blockFirst.length;
    const palette = new Uint32Array(32);
    const s = this.bits[0] + this.bits[1] + this.bits[2];
    for (let k = 0; k < blocks; k++) {
      const first = this.blockFirst[k];
      const stop = k + 1 < blocks ? this.blockFirst[k + 1] : this.count;
      const bpw = this.blockBpw[k];
      const q = this.blockBit[k];
      if (bpw === LITERAL) {
        for (let i = first; i < stop; i++) put(out, at + 3 * i, this.literal(q + (i - first) * LITERAL_BITS));
        continue;
      }
      const e0 = this.endpoint(q);
      if (bpw === 0) {
        for (let i = first; i < stop; i++) put(out, at + 3 * i, e0);
        continue;
      }
      const e1 = this.endpoint(q + s);
      const f = this.factors[bpw];
      for (let w = 0; w < f.length; w++) {
        const g = f[w];
        palette[w] = (((64 - g) * (e0 & 255) + g * (e1 & 255) + 32) >>> 6) |
          ((((64 - g) * ((e0 >>> 8) & 255) + g * ((e1 >>> 8) & 255) + 32) >>> 6) << 8) |
          ((((64 - g) * ((e0 >>> 16) & 255) + g * ((e1 >>> 16) & 255) + 32) >>> 6) << 16);
      }
      let wq = q + 2 * s;
      for (let i = first; i < stop; i++, wq += bpw) put(out, at + 3 * i, palette[this.read(wq, bpw)]);
    }
  }
}

export function parseNative(p: Uint8Array, n: number, base: number): ChunkDecoder {
  check(p.length >= 32, "malformed", "NAT-005", "the payload is shorter than its 32-byte header", base);
  const bits: [number, number, number] = [p[0], p[1], p[2]];
  for (let c = 0; c < 3; c++) check(bits[c] >= 4 && bits[c] <= 8, "malformed", "NAT-002", `endpoint bits ${bits[c]} outside 4..8`, base + c);
  const pageShift = p[3];
  check(pageShift >= 6 && pageShift <= 24, "malformed", "NAT-003", `page_shift ${pageShift} outside 6..24`, base + 3);
  check(u32(p, 4) === 0, "malformed", "NAT-004", "the reserved field is not zero", base + 4);
  const blockCount = u64(p, 8);
  const descriptorBytes = u64(p, 16);
  const bitCount = u64(p, 24);
  const pageSize = 2 ** pageShift;
  const pageCount = Math.ceil(n / pageSize);
  // Bound the counts by the payload before adding them ([NAT-005], [LIM-001]).
  const room = p.length - 32;
  check(pageCount <= room / 16 && descriptorBytes <= room && bitCount / 8 <= room, "malformed", "NAT-005", "the counts do not fit the payload", base + 16);
  const descriptorsAt = 32 + 16 * pageCount;
  const streamAt = descriptorsAt + align8(descriptorBytes);
  const streamBytes = Math.ceil(bitCount / 8);
  check(p.length === streamAt + align8(streamBytes) + 8, "malformed", "NAT-005", "the payload length is not 32 + 16 * page_count + align8(descriptor_bytes) + align8(ceil(bit_count / 8)) + 8", base);
  check(descriptorBytes < 2 ** 32, "malformed", "NAT-008", "descriptor_bytes is not below 2^32", base + 16);
  check(blockCount <= descriptorBytes, "malformed", "NAT-009", "block_count is more than the descriptors can hold", base + 8);
  const s = bits[0] + bits[1] + bits[2];
  // Walk the descriptors: [NAT-006], [NAT-007], [NAT-009].
  const blockFirst = new Float64Array(blockCount);
  const blockBit = new Float64Array(blockCount);
  const blockBpw = new Uint8Array(blockCount);
  const blockDescriptor = new Float64Array(blockCount);
  let d = 0;
  let first = 0;
  let bit = 0;
  let k = 0;
  while (d < descriptorBytes) {
    const at = base + descriptorsAt + d;
    const d0 = p[descriptorsAt + d];
    const bpw = d0 & 7;
    const code = d0 >>> 3;
    let length: number;
    let size: number;
    if (code <= 29) { length = code + 1; size = 1; }
    else if (code === 30) { size = 2; length = 30 + (d + 1 < descriptorBytes ? p[descriptorsAt + d + 1] : 0); }
    else { size = 3; length = 286 + (d + 2 < descriptorBytes ? p[descriptorsAt + d + 1] + 256 * p[descriptorsAt + d + 2] : 0); }
    check(d + size <= descriptorBytes, "malformed", "NAT-006", "a descriptor runs past descriptor_bytes", at);
    check(bpw <= 5 || bpw === LITERAL, "malformed", "NAT-007", `bpw field ${bpw} (0..5, or 7 for a literal block)`, at);
    check(k < blockCount, "malformed", "NAT-009", "the descriptors hold more than block_count blocks", at);
    blockFirst[k] = first;
    blockBit[k] = bit;
    blockBpw[k] = bpw;
    blockDescriptor[k] = d;
    first += length;
    bit += bpw === LITERAL ? length * LITERAL_BITS : bpw === 0 ? s : 2 * s + length * bpw; // [NAT-009]
    d += size;
    k++;
  }
  check(k === blockCount, "malformed", "NAT-009", `the descriptors hold ${k} blocks, block_count says ${blockCount}`, base + 8);
  check(first === n, "malformed", "NAT-009", `the blocks hold ${first} colours, the chunk ${n}`, base + descriptorsAt);
  check(bit === bitCount, "malformed", "NAT-009", `the records fill ${bit} bits, bit_count says ${bitCount}`, base + 24);
  // [NAT-010]: the page table names the block of each page's first colour.
  const pageBlock = new Uint32Array(pageCount);
  let block = 0;
  for (let page = 0; page < pageCount; page++) {
    const colour = page * pageSize;
    while (block + 1 < blockCount && blockFirst[block + 1] <= colour) block++;
    const at = 32 + 16 * page;
    const ok = u64(p, at) === blockBit[block] && u32(p, at + 8) === blockDescriptor[block] && u32(p, at + 12) === colour - blockFirst[block];
    if (!ok) throw new SvdagError("malformed", "NAT-010", `page entry ${page} does not name the block of colour ${colour}`, base + at);
    pageBlock[page] = block;
  }
  // [NAT-011]: padding, the unused bits of the last byte, the slack.
  let bad = allZero(p, descriptorsAt + descriptorBytes, streamAt);
  if (bad < 0 && bitCount % 8 !== 0 && p[streamAt + streamBytes - 1] >>> (bitCount % 8) !== 0) bad = streamAt + streamBytes - 1;
  if (bad < 0) bad = allZero(p, streamAt + streamBytes, p.length);
  check(bad < 0, "malformed", "NAT-011", "padding, unused stream bits or slack are not zero", base + bad);
  return new Native(n, bits, p.subarray(streamAt), pageShift, pageBlock, blockFirst, blockBit, blockBpw);
}
