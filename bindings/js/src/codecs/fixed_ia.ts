// Colour stream `fixed-ia` (spec 9.5): paper IA's one bits-per-weight per
// chunk, fixed-size block headers found by binary search over their starts.

import { check } from "../errors.js";
import { align8, allZero, u32, u64 } from "../le.js";
import { wordsOf } from "../geometry.js";
import { ChunkDecoder, expand565, interpolate, put, readMsbFirst } from "./common.js";

class FixedIa implements ChunkDecoder {
  private readonly d: number;
  constructor(
    readonly count: number,
    private readonly bpw: number,
    private readonly starts: Uint32Array,
    private readonly endpoints: Uint32Array,
    private readonly weights: Uint32Array,
  ) {
    this.d = (1 << bpw) - 1;
  }

  private block(i: number): number {
    let lo = 0;
    let hi = this.starts.length - 1;
    while (lo < hi) {
      const mid = (lo + hi + 1) >>> 1;
      if (this.starts[mid] <= i) lo = mid;
      else hi = mid - 1;
    }
    return lo;
  }

  private color(k: number, i: number): number {
    const e = this.endpoints[k];
    const w = readMsbFirst(this.weights, i * this.bpw, this.bpw);
    return interpolate(expand565(e & 0xffff), expand565(e >>> 16), w, this.d);
  }

  decode(i: number, out: Uint8Array, at: number): void {
    put(out, at, this.color(this.block(i), i));
  }

  decodeAll(out: Uint8Array, at: number): void {
    const blocks = this.starts.length;
    const palette = new Uint32Array(this.d + 1);
    for (let k = 0; k < blocks; k++) {
      const stop = k + 1 < blocks ? this.starts[k + 1] : this.count;
      const e = this.endpoints[k];
      const e0 = expand565(e & 0xffff), e1 = expand565(e >>> 16);
      for (let w = 0; w <= this.d; w++) palette[w] = interpolate(e0, e1, w, this.d);
      for (let i = this.starts[k]; i < stop; i++) put(out, at + 3 * i, palette[readMsbFirst(this.weights, i * this.bpw, this.bpw)]);
    }
  }
}

export function parseFixedIa(p: Uint8Array, n: number, base: number): ChunkDecoder {
  check(p.length >= 16, "malformed", "FIA-002", "the payload is shorter than 16 bytes", base);
  const bpw = u32(p, 0);
  check(bpw >= 1 && bpw <= 8, "malformed", "FIA-001", `bits_per_weight ${bpw} is outside 1..8`, base);
  check(u32(p, 4) === 0, "malformed", "FIA-001", "the reserved field is not zero", base + 4);
  check(n <= 2 ** 32, "malformed", "FIA-001", "a chunk holds more than 2^32 colours", base);
  const blockCount = u64(p, 8);
  check(blockCount <= (p.length - 16) / 8, "malformed", "FIA-002", "block_count does not fit the payload", base + 8);
  const weightWords = Math.ceil((n * bpw) / 32);
  const used = 16 + 8 * blockCount + 4 * weightWords;
  check(p.length === align8(used), "malformed", "FIA-002", "the payload length is not align8(16 + 8 * block_count + 4 * ceil(n * bpw / 32))", base);
  check(allZero(p, used, p.length) < 0, "malformed", "FIA-002", "padding is not zero", base + used);
  check((blockCount === 0) === (n === 0), "malformed", "FIA-003", "block_count must be 0 exactly when the chunk is empty", base + 8);
  const starts = wordsOf(p, 16, blockCount);
  const endpoints = wordsOf(p, 16 + 4 * blockCount, blockCount);
  const weights = wordsOf(p, 16 + 8 * blockCount, weightWords);
  for (let k = 0; k < blockCount; k++) {
    const at = base + 16 + 4 * k;
    if (k === 0) check(starts[0] === 0, "malformed", "FIA-003", "start 0 is not 0", at);
    else check(starts[k] > starts[k - 1], "malformed", "FIA-003", "starts are not strictly increasing", at);
    check(starts[k] < n, "malformed", "FIA-003", "a start is past the chunk", at);
  }
  return new FixedIa(n, bpw, starts, endpoints, weights);
}
