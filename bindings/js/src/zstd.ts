// zstd frames of sections ([DIR-003]) and chunks ([CHK-008]). The frame is
// walked here (RFC 8878 section 3.1) before anything is decoded, so that a
// frame that is not exactly one frame, that needs a dictionary, that
// declares another content size or that cannot produce decoded_length
// bytes is refused before any allocation; fzstd then decodes it into a
// buffer of exactly decoded_length bytes, which bounds the memory whatever
// the frame's window says.

import { decompress } from "fzstd";
import { SvdagError } from "./errors.js";
import { u32 } from "./le.js";
import { xxh64Pair } from "./xxh64.js";

const MAGIC = 0xfd2fb528;
const BLOCK_MAXIMUM = 128 * 1024;
/** No zstd frame expands more than this ([DIR-003]). */
export const ZSTD_MAX_EXPANSION = 32768;

interface FrameLayout {
  contentSize: number; // -1 when the header does not say
  checksumAt: number; // offset of the 4-byte content checksum, or -1
  maxDecoded: number; // an upper bound of what the blocks can produce
}

function codecError(rule: string, message: string, offset: number): SvdagError {
  return new SvdagError("codec", rule, message, offset);
}

function walkFrame(frame: Uint8Array, rule: string, fileOffset: number): FrameLayout {
  const n = frame.length;
  if (n < 6 || u32(frame, 0) !== MAGIC) throw codecError(rule, "not a zstd frame", fileOffset);
  const descriptor = frame[4];
  const fcsFlag = descriptor >>> 6;
  const singleSegment = (descriptor >>> 5) & 1;
  const hasChecksum = (descriptor >>> 2) & 1;
  const dictFlag = descriptor & 3;
  if (descriptor & 0x08) throw codecError(rule, "zstd frame header sets its reserved bit", fileOffset + 4);
  let p = 5 + (singleSegment ? 0 : 1);
  const dictBytes = [0, 1, 2, 4][dictFlag];
  let dictId = 0;
  for (let i = 0; i < dictBytes; i++) dictId += frame[p + i] * 2 ** (8 * i);
  p += dictBytes;
  const fcsBytes = fcsFlag === 0 ? (singleSegment ? 1 : 0) : 1 << fcsFlag;
  if (p + fcsBytes > n) throw codecError(rule, "zstd frame header runs past the stored bytes", fileOffset);
  let contentSize = -1;
  if (fcsBytes > 0) {
    contentSize = 0;
    for (let i = 0; i < fcsBytes; i++) contentSize += frame[p + i] * 2 ** (8 * i);
    if (fcsBytes === 2) contentSize += 256;
  }
  p += fcsBytes;
  if (dictId !== 0) throw codecError(rule, "zstd frame needs a dictionary", fileOffset);
  let maxDecoded = 0;
  for (;;) {
    if (p + 3 > n) throw codecError(rule, "zstd block header runs past the stored bytes", fileOffset + p);
    const header = frame[p] | (frame[p + 1] << 8) | (frame[p + 2] << 16);
    const last = header & 1;
    const type = (header >>> 1) & 3;
    const size = header >>> 3;
    p += 3;
    if (type === 3) throw codecError(rule, "zstd block of reserved type", fileOffset + p - 3);
    if (type === 1) {
      maxDecoded += size;
      p += 1;
    } else {
      if (size > BLOCK_MAXIMUM) throw codecError(rule, "zstd block larger than 128 KiB", fileOffset + p - 3);
      maxDecoded += type === 0 ? size : BLOCK_MAXIMUM;
      p += size;
    }
    if (p > n) throw codecError(rule, "zstd block runs past the stored bytes", fileOffset + p);
    if (last) break;
  }
  let checksumAt = -1;
  if (hasChecksum) {
    checksumAt = p;
    p += 4;
  }
  if (p !== n) {
    throw codecError(rule, p > n ? "zstd frame runs past the stored bytes" : "bytes after the zstd frame (the stored bytes must be exactly one frame)", fileOffset + Math.min(p, n));
  }
  return { contentSize, checksumAt, maxDecoded };
}

/** Decodes one zstd frame that must decode to exactly decodedLength bytes;
 * `rule` is the rule reported ([DIR-003] or [CHK-008]). */
export function decodeZstdFrame(frame: Uint8Array, decodedLength: number, rule: string, fileOffset: number): Uint8Array {
  const layout = walkFrame(frame, rule, fileOffset);
  if (layout.contentSize >= 0 && layout.contentSize !== decodedLength) {
    throw codecError(rule, `zstd frame declares ${layout.contentSize} bytes, the directory ${decodedLength}`, fileOffset);
  }
  if (layout.maxDecoded < decodedLength) {
    throw codecError(rule, `zstd frame cannot produce ${decodedLength} bytes`, fileOffset);
  }
  let result: Uint8Array;
  try {
    // With the content size in the header fzstd allocates exactly that
    // (checked above to be decoded_length) and takes its fast path; without
    // it, it would allocate the frame's window, so it gets a buffer of
    // decoded_length to decode into (about 10 times slower, and rare: the
    // reference writes the content size).
    result = layout.contentSize >= 0 ? decompress(frame) : decompress(frame, new Uint8Array(decodedLength));
  } catch (e) {
    throw codecError(rule, `zstd frame does not decode: ${(e as Error).message}`, fileOffset);
  }
  if (result.length !== decodedLength) throw codecError(rule, "zstd frame decodes to another size", fileOffset);
  if (layout.checksumAt >= 0) {
    // The content checksum is the low 32 bits of XXH64 of the content.
    const [, lo] = xxh64Pair(result, 0, result.length);
    if (lo !== u32(frame, layout.checksumAt)) throw codecError(rule, "zstd content checksum mismatch", fileOffset + layout.checksumAt);
  }
  return result;
}
