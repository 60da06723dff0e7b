// XXH64 in WebAssembly, which has 64-bit integers: about ten times the
// speed of the JavaScript version on 32-bit halves (xxh64.ts), which stays
// the fallback where WebAssembly is missing. The module is assembled here,
// at load, from the instruction list below (no build step, no binary in the
// repository); it keeps the four accumulators in globals, so that input of
// any size is hashed through a fixed window of its memory.

const P1 = 0x9e3779b185ebca87n, P2 = 0xc2b2ae3d27d4eb4fn, P3 = 0x165667b19e3779f9n, P4 = 0x85ebca77c2b2ae63n, P5 = 0x27d4eb2f165667c5n;

/** The window copied in per call: a multiple of the 32-byte stripe. */
export const WINDOW = 1 << 20;

function uleb(n: number): number[] {
  const out: number[] = [];
  do {
    let b = n & 0x7f;
    n >>>= 7;
    if (n !== 0) b |= 0x80;
    out.push(b);
  } while (n !== 0);
  return out;
}

function sleb64(v: bigint): number[] {
  v = BigInt.asIntN(64, v);
  const out: number[] = [];
  for (;;) {
    const b = Number(v & 0x7fn);
    v >>= 7n;
    const done = (v === 0n && (b & 0x40) === 0) || (v === -1n && (b & 0x40) !== 0);
    out.push(done ? b : b | 0x80);
    if (done) return out;
  }
}

// Opcodes used.
const LOCAL_GET = 0x20, LOCAL_SET = 0x21, LOCAL_TEE = 0x22, GLOBAL_GET = 0x23, GLOBAL_SET = 0x24;
const I64_LOAD = 0x29, I64_LOAD8_U = 0x31, I64_LOAD32_U = 0x35;
const I32_CONST = 0x41, I64_CONST = 0x42;
const I32_EQZ = 0x45, I32_LT_U = 0x49, I32_GE_U = 0x4f, I64_GE_U = 0x5a;
const I32_ADD = 0x6a, I32_SUB = 0x6b, I64_ADD = 0x7c, I64_SUB = 0x7d, I64_MUL = 0x7e, I64_XOR = 0x85, I64_SHR_U = 0x88, I64_ROTL = 0x89;
const BLOCK = 0x02, LOOP = 0x03, IF = 0x04, ELSE = 0x05, BR = 0x0c, BR_IF = 0x0d, END = 0x0b, VOID = 0x40;

const c64 = (v: bigint): number[] => [I64_CONST, ...sleb64(v)];
const c32 = (v: number): number[] => [I32_CONST, ...sleb64(BigInt(v))];
/** acc (on the stack) + input (pushed by `input`) * P2, rotl 31, * P1. */
const round = (input: number[]): number[] => [...input, ...c64(P2), I64_MUL, I64_ADD, ...c64(31n), I64_ROTL, ...c64(P1), I64_MUL];

// stripes(ptr, end): every 32-byte stripe of [ptr, end) into v0..v3.
const stripes: number[] = [
  BLOCK, VOID, LOOP, VOID,
  LOCAL_GET, 0, LOCAL_GET, 1, I32_GE_U, BR_IF, 1,
  ...[0, 1, 2, 3].flatMap((g) => [GLOBAL_GET, g, ...round([LOCAL_GET, 0, I64_LOAD, 3, ...uleb(8 * g)]), GLOBAL_SET, g]),
  LOCAL_GET, 0, ...c32(32), I32_ADD, LOCAL_SET, 0,
  BR, 0, END, END, END,
];

// init(): the accumulators for seed 0.
const init: number[] = [
  ...c64(P1), ...c64(P2), I64_ADD, GLOBAL_SET, 0,
  ...c64(P2), GLOBAL_SET, 1,
  ...c64(0n), GLOBAL_SET, 2,
  ...c64(0n), ...c64(P1), I64_SUB, GLOBAL_SET, 3,
  END,
];

// finish(ptr, n, total) -> hash: the accumulators merged (or P5 for input
// under 32 bytes), the n < 32 tail bytes at ptr, the avalanche. Local 3: h.
const finish: number[] = [
  LOCAL_GET, 2, ...c64(32n), I64_GE_U, IF, VOID,
  GLOBAL_GET, 0, ...c64(1n), I64_ROTL, GLOBAL_GET, 1, ...c64(7n), I64_ROTL, I64_ADD,
  GLOBAL_GET, 2, ...c64(12n), I64_ROTL, I64_ADD, GLOBAL_GET, 3, ...c64(18n), I64_ROTL, I64_ADD, LOCAL_SET, 3,
  ...[0, 1, 2, 3].flatMap((g) => [LOCAL_GET, 3, ...c64(0n), ...round([GLOBAL_GET, g]), I64_XOR, ...c64(P1), I64_MUL, ...c64(P4), I64_ADD, LOCAL_SET, 3]),
  ELSE, ...c64(P5), LOCAL_SET, 3, END,
  LOCAL_GET, 3, LOCAL_GET, 2, I64_ADD, LOCAL_SET, 3,
  BLOCK, VOID, LOOP, VOID,
  LOCAL_GET, 1, ...c32(8), I32_LT_U, BR_IF, 1,
  LOCAL_GET, 3, ...c64(0n), ...round([LOCAL_GET, 0, I64_LOAD, 3, 0]), I64_XOR, ...c64(27n), I64_ROTL, ...c64(P1), I64_MUL, ...c64(P4), I64_ADD, LOCAL_SET, 3,
  LOCAL_GET, 0, ...c32(8), I32_ADD, LOCAL_SET, 0, LOCAL_GET, 1, ...c32(8), I32_SUB, LOCAL_SET, 1,
  BR, 0, END, END,
  LOCAL_GET, 1, ...c32(4), I32_GE_U, IF, VOID,
  LOCAL_GET, 3, LOCAL_GET, 0, I64_LOAD32_U, 2, 0, ...c64(P1), I64_MUL, I64_XOR, ...c64(23n), I64_ROTL, ...c64(P2), I64_MUL, ...c64(P3), I64_ADD, LOCAL_SET, 3,
  LOCAL_GET, 0, ...c32(4), I32_ADD, LOCAL_SET, 0, LOCAL_GET, 1, ...c32(4), I32_SUB, LOCAL_SET, 1,
  END,
  BLOCK, VOID, LOOP, VOID,
  LOCAL_GET, 1, I32_EQZ, BR_IF, 1,
  LOCAL_GET, 3, LOCAL_GET, 0, I64_LOAD8_U, 0, 0, ...c64(P5), I64_MUL, I64_XOR, ...c64(11n), I64_ROTL, ...c64(P1), I64_MUL, LOCAL_SET, 3,
  LOCAL_GET, 0, ...c32(1), I32_ADD, LOCAL_SET, 0, LOCAL_GET, 1, ...c32(1), I32_SUB, LOCAL_SET, 1,
  BR, 0, END, END,
  LOCAL_GET, 3, LOCAL_GET, 3, ...c64(33n), I64_SHR_U, I64_XOR, ...c64(P2), I64_MUL, LOCAL_TEE, 3,
  LOCAL_GET, 3, ...c64(29n), I64_SHR_U, I64_XOR, ...c64(P3), I64_MUL, LOCAL_TEE, 3,
  LOCAL_GET, 3, ...c64(32n), I64_SHR_U, I64_XOR,
  END,
];

function section(id: number, content: number[]): number[] {
  return [id, ...uleb(content.length), ...content];
}

function name(s: string): number[] {
  return [...uleb(s.length), ...[...s].map((c) => c.charCodeAt(0))];
}

function body(locals: number[], code: number[]): number[] {
  const b = [...locals, ...code];
  return [...uleb(b.length), ...b];
}

function moduleBytes() {
  const pages = WINDOW / 65536 + 1;
  return new Uint8Array([
    0x00, 0x61, 0x73, 0x6d, 0x01, 0x00, 0x00, 0x00,
    ...section(1, [3, 0x60, 2, 0x7f, 0x7f, 0, 0x60, 0, 0, 0x60, 3, 0x7f, 0x7f, 0x7e, 1, 0x7e]),
    ...section(3, [3, 0, 1, 2]),
    ...section(5, [1, 0x00, ...uleb(pages)]),
    ...section(6, [4, ...[0, 1, 2, 3].flatMap(() => [0x7e, 0x01, I64_CONST, 0, END])]),
    ...section(7, [4, ...name("memory"), 0x02, 0, ...name("stripes"), 0x00, 0, ...name("init"), 0x00, 1, ...name("finish"), 0x00, 2]),
    ...section(10, [3, ...body([0], stripes), ...body([0], init), ...body([1, 1, 0x7e], finish)]),
  ]);
}

interface Exports {
  memory: WebAssembly.Memory;
  stripes(ptr: number, end: number): void;
  init(): void;
  finish(ptr: number, n: number, total: bigint): bigint;
}

let instance: Exports | null | undefined;

function load(): Exports | null {
  if (instance !== undefined) return instance;
  try {
    instance = new WebAssembly.Instance(new WebAssembly.Module(moduleBytes())).exports as unknown as Exports;
  } catch {
    instance = null; // no WebAssembly (or a policy forbids it): the JavaScript version
  }
  return instance;
}

/** xxh64 of b[start, end) with seed 0 as [hi, lo], or null without WebAssembly. */
export function xxh64Wasm(b: Uint8Array, start: number, end: number): [number, number] | null {
  const w = load();
  if (!w) return null;
  const memory = new Uint8Array(w.memory.buffer);
  const len = end - start;
  w.init();
  let p = start;
  while (end - p >= 32) {
    const n = Math.min(WINDOW, (end - p) & ~31);
    memory.set(b.subarray(p, p + n), 0);
    w.stripes(0, n);
    p += n;
  }
  memory.set(b.subarray(p, end), 0);
  const h = BigInt.asUintN(64, w.finish(0, end - p, BigInt(len)));
  return [Number(h >> 32n), Number(h & 0xffffffffn)];
}
