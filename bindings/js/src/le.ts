// Little-endian loads from byte arrays ([CONT-001]): every field is read
// through these, never through a typed array laid over file bytes, so the
// host's byte order and the alignment of the input do not matter.

export const TWO_32 = 4294967296;

export function u8(b: Uint8Array, o: number): number {
  return b[o];
}

export function u16(b: Uint8Array, o: number): number {
  return b[o] | (b[o + 1] << 8);
}

export function u32(b: Uint8Array, o: number): number {
  return (b[o] | (b[o + 1] << 8) | (b[o + 2] << 16) | (b[o + 3] << 24)) >>> 0;
}

export function i32(b: Uint8Array, o: number): number {
  return b[o] | (b[o + 1] << 8) | (b[o + 2] << 16) | (b[o + 3] << 24);
}

/** A u64 as a double: exact below 2^53, and above it a value that is still
 * at least 2^53, so that every bound check against a file size (at most
 * 2^53 in practice) stays correct. Use u64Big where all 64 bits matter. */
export function u64(b: Uint8Array, o: number): number {
  return u32(b, o) + u32(b, o + 4) * TWO_32;
}

export function u64Big(b: Uint8Array, o: number): bigint {
  return BigInt(u32(b, o)) | (BigInt(u32(b, o + 4)) << 32n);
}

export function align8(n: number): number {
  return Math.ceil(n / 8) * 8;
}

export function align64(n: number): number {
  return Math.ceil(n / 64) * 64;
}

export function popcount32(v: number): number {
  v = v - ((v >>> 1) & 0x55555555);
  v = (v & 0x33333333) + ((v >>> 2) & 0x33333333);
  return (((v + (v >>> 4)) & 0x0f0f0f0f) * 0x01010101) >>> 24;
}

export function allZero(b: Uint8Array, start: number, end: number): number {
  // The offset of the first non-zero byte, or -1.
  for (let i = start; i < end; i++) if (b[i] !== 0) return i;
  return -1;
}
