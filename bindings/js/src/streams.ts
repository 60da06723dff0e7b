// Attribute streams (spec 9): raw streams (9.1), the header of coded colour
// streams (9.2) and their chunk index (9.3). A coded stream decodes chunk
// by chunk, so a range reader can fetch only the chunks it needs.

import { check, SvdagError } from "./errors.js";
import { ChunkDecoder } from "./codecs/common.js";
import { parseFixedIa } from "./codecs/fixed_ia.js";
import { parseLegacyIb } from "./codecs/legacy_ib.js";
import { parseNative } from "./codecs/native.js";
import { Codec, MAX_CHANNELS, SectionType, STREAM_CODECS, StreamCodec } from "./format.js";
import { align8, allZero, u32, u64 } from "./le.js";
import { checksumMatches } from "./xxh64.js";
import { decodeZstdFrame, ZSTD_MAX_EXPANSION } from "./zstd.js";

export type ChannelType = "u8" | "u16" | "f32";
const CHANNEL_TYPES: ChannelType[] = ["u8", "u16", "f32"];
const CHANNEL_SIZES = [1, 2, 4];

export const SEMANTICS = ["generic", "color-srgb", "color-linear", "normal", "scalar"] as const;
export type Semantic = (typeof SEMANTICS)[number];

/** [RAW-005]: an unknown semantic reads as generic. */
function semanticOf(v: number): Semantic {
  return v < SEMANTICS.length ? SEMANTICS[v] : "generic";
}

export interface StreamInfo {
  /** The stream index (the section's param). */
  index: number;
  codec: StreamCodec;
  channelCount: number;
  channelType: ChannelType;
  semantic: Semantic;
  elementCount: number;
  /** Coded streams: the number of chunks (0: one unchunked payload). */
  chunkCount: number;
}

export interface AttributeStream extends StreamInfo {
  /** Element i's channels, or null when i is not below elementCount
   * ([ATTR-001]). Coded streams decode the chunk holding i if it is
   * loaded; see CodedStream.chunkOf and loadChunk. */
  element(i: number): number[] | null;
}

export class RawStream implements AttributeStream {
  readonly codec = "raw" as const;
  readonly chunkCount = 0;
  private readonly view: DataView;

  constructor(
    readonly index: number,
    readonly channelCount: number,
    readonly channelType: ChannelType,
    readonly semantic: Semantic,
    readonly elementCount: number,
    /** The packed elements. */
    readonly data: Uint8Array,
  ) {
    this.view = new DataView(data.buffer, data.byteOffset, data.byteLength);
  }

  element(i: number): number[] | null {
    if (!(i >= 0 && i < this.elementCount)) return null;
    const size = CHANNEL_SIZES[CHANNEL_TYPES.indexOf(this.channelType)];
    const at = i * this.channelCount * size;
    const out: number[] = [];
    for (let c = 0; c < this.channelCount; c++) {
      const o = at + c * size;
      out.push(this.channelType === "u8" ? this.data[o] : this.channelType === "u16" ? this.view.getUint16(o, true) : this.view.getFloat32(o, true));
    }
    return out;
  }
}

export function parseRawStream(d: Uint8Array, base: number, index: number, attributeCount: number): RawStream {
  check(d.length >= 32, "malformed", "RAW-001", "the raw stream is shorter than its 32-byte header", base);
  const channelCount = u32(d, 0);
  const channelType = u32(d, 4);
  check(channelCount >= 1 && channelCount <= MAX_CHANNELS, "malformed", "RAW-001", `channel_count ${channelCount} is outside 1..16`, base);
  check(channelType <= 2, "malformed", "RAW-001", `channel_type ${channelType} is not 0, 1 or 2`, base + 4);
  check(u32(d, 12) === 0 && u64(d, 24) === 0, "malformed", "RAW-001", "reserved fields are not zero", base + 12);
  const elementCount = u64(d, 16);
  const elementSize = channelCount * CHANNEL_SIZES[channelType];
  check(elementCount <= (d.length - 32) / elementSize && d.length === 32 + elementCount * elementSize, "malformed", "RAW-001", "decoded_length is not 32 + element_count * channel_count * size", base + 16);
  check(elementCount === attributeCount, "malformed", "RAW-002", `element_count ${elementCount} differs from attribute_count ${attributeCount}`, base + 16);
  return new RawStream(index, channelCount, CHANNEL_TYPES[channelType], semanticOf(u32(d, 8)), elementCount, d.subarray(32));
}

export interface ChunkEntry {
  firstElement: number;
  elementCount: number;
  /** From the start of the stream section's bytes. */
  offset: number;
  storedLength: number;
  decodedLength: number;
  codec: number;
  /** File offset of the entry (0 for the single payload of an unchunked stream). */
  entryOffset: number;
  /** The checksum's bytes (chunked streams). */
  checksum: Uint8Array | null;
}

const PARSERS: Record<string, (p: Uint8Array, n: number, base: number) => ChunkDecoder> = {
  "legacy-ib": parseLegacyIb,
  "fixed-ia": parseFixedIa,
  native: parseNative,
};

export interface CodedHeader {
  channelCount: number;
  semantic: Semantic;
  chunkCount: number;
  elementCount: number;
}

/** The 32-byte header of a coded stream ([CSTR-001..003]); `length` is the
 * section's decoded_length. */
export function parseCodedHeader(h: Uint8Array, base: number, length: number, codec: StreamCodec, attributeCount: number): CodedHeader {
  check(length >= 32 && h.length >= 32, "malformed", "CSTR-001", "the coded stream is shorter than its 32-byte header", base);
  const channelCount = u32(h, 0);
  check(channelCount >= 1 && channelCount <= MAX_CHANNELS, "malformed", "CSTR-001", `channel_count ${channelCount} is outside 1..16`, base);
  check(u32(h, 4) === 0, "malformed", "CSTR-001", "channel_type must be 0 (u8)", base + 4);
  check(u64(h, 24) === 0, "malformed", "CSTR-001", "the reserved field is not zero", base + 24);
  check(channelCount === 3, "malformed", "CSTR-003", `${codec} defines 3 channels, not ${channelCount}`, base);
  const elementCount = u64(h, 16);
  check(elementCount === attributeCount, "malformed", "CSTR-002", `element_count ${elementCount} differs from attribute_count ${attributeCount}`, base + 16);
  return { channelCount, semantic: semanticOf(u32(h, 8)), chunkCount: u32(h, 12), elementCount };
}

/** The chunk index section ([CHK-002..004]); `streamLength` is the coded
 * stream section's decoded_length. */
export function parseChunkIndex(d: Uint8Array, base: number, header: CodedHeader, streamLength: number, maxDecoded: number): ChunkEntry[] {
  check(d.length >= 16, "malformed", "CHK-002", "the chunk index is shorter than its header", base);
  const count = u32(d, 0);
  check(d.length === 16 + 56 * count, "malformed", "CHK-002", "decoded_length is not 16 + 56 * chunk_count", base);
  check(u32(d, 4) === 0, "malformed", "CHK-002", "the reserved field is not zero", base + 4);
  check(count === header.chunkCount && u64(d, 8) === header.elementCount, "malformed", "CHK-002", "chunk_count or element_count differ from the stream header's", base);
  const chunks: ChunkEntry[] = [];
  let nextElement = 0;
  let nextOffset = 32;
  for (let k = 0; k < count; k++) {
    const at = 16 + 56 * k;
    const e: ChunkEntry = {
      firstElement: u64(d, at), elementCount: u64(d, at + 8), offset: u64(d, at + 16), storedLength: u64(d, at + 24),
      decodedLength: u64(d, at + 32), codec: u32(d, at + 40), entryOffset: base + at, checksum: d.subarray(at + 48, at + 56),
    };
    check(e.firstElement === nextElement && e.elementCount >= 1, "malformed", "CHK-003", "chunks do not cover the elements contiguously", base + at);
    check(e.offset === nextOffset && e.offset + e.storedLength <= streamLength, "malformed", "CHK-003", "chunks are not stored contiguously", base + at + 16);
    check(e.codec <= 1 && u32(d, at + 44) === 0, "malformed", "CHK-004", "chunk codec is not 0 or 1, or the reserved field is not zero", base + at + 40);
    if (e.codec === Codec.none) check(e.decodedLength === e.storedLength, "malformed", "CHK-004", "decoded_length differs from stored_length in an uncompressed chunk", base + at + 32);
    else check(e.decodedLength <= ZSTD_MAX_EXPANSION * e.storedLength, "codec", "CHK-008", "decoded_length is more than 32768 times stored_length", base + at + 32);
    check(e.decodedLength <= maxDecoded, "limit_exceeded", "LIM-001", `chunk decoded_length ${e.decodedLength} is above the limit ${maxDecoded}`, base + at + 32);
    nextElement = e.firstElement + e.elementCount;
    nextOffset = align8(e.offset + e.storedLength);
    chunks.push(e);
  }
  check(nextElement === header.elementCount, "malformed", "CHK-003", "the chunks do not end at the stream's element_count", base);
  if (count > 0) {
    const last = chunks[count - 1];
    check(last.offset + last.storedLength === streamLength, "malformed", "CHK-003", "the last chunk does not end at the stream section's end", last.entryOffset + 16);
  }
  return chunks;
}

export class CodedStream implements AttributeStream {
  readonly channelType = "u8" as const;
  private readonly decoders: (ChunkDecoder | undefined)[];
  private readonly scratch = new Uint8Array(3);

  constructor(
    readonly index: number,
    readonly codec: StreamCodec,
    readonly header: CodedHeader,
    readonly chunks: ChunkEntry[],
    /** File offset of the stream section. */
    readonly sectionOffset: number,
  ) {
    this.decoders = new Array(chunks.length);
  }

  get channelCount(): number { return this.header.channelCount; }
  get semantic(): Semantic { return this.header.semantic; }
  get elementCount(): number { return this.header.elementCount; }
  get chunkCount(): number { return this.header.chunkCount; }

  /** The chunk holding element i (i below elementCount). */
  chunkOf(i: number): number {
    if (this.chunks.length === 1) return 0;
    let lo = 0;
    let hi = this.chunks.length - 1;
    while (lo < hi) {
      const mid = (lo + hi + 1) >>> 1;
      if (this.chunks[mid].firstElement <= i) lo = mid;
      else hi = mid - 1;
    }
    return lo;
  }

  isLoaded(k: number): boolean {
    return this.decoders[k] !== undefined;
  }

  /** Verifies ([CHK-006]), decodes ([CHK-008]) and validates chunk k from
   * its stored bytes; afterwards its elements can be read. */
  loadChunk(k: number, stored: Uint8Array): ChunkDecoder {
    const c = this.chunks[k];
    const at = this.sectionOffset + c.offset;
    if (c.checksum) check(checksumMatches(stored, 0, stored.length, c.checksum, 0), "checksum", "CHK-006", `chunk ${k}'s checksum does not match its stored bytes`, c.entryOffset + 48);
    const payload = c.codec === Codec.zstd ? decodeZstdFrame(stored, c.decodedLength, "CHK-008", at) : stored;
    const decoder = PARSERS[this.codec](payload, c.elementCount, at);
    this.decoders[k] = decoder;
    return decoder;
  }

  /** Forgets a loaded chunk (a range reader's cache eviction). */
  unloadChunk(k: number): void {
    this.decoders[k] = undefined;
  }

  element(i: number): number[] | null {
    if (!(i >= 0 && i < this.elementCount)) return null;
    const k = this.chunkOf(i);
    const decoder = this.decoders[k];
    if (!decoder) throw new SvdagError("truncated", "CHK-006", `chunk ${k} of stream ${this.index} is not loaded`);
    decoder.decode(i - this.chunks[k].firstElement, this.scratch, 0);
    return [this.scratch[0], this.scratch[1], this.scratch[2]];
  }

  /** Writes element i (RGB) to out[at..at + 2]; its chunk must be loaded. */
  decodeInto(i: number, out: Uint8Array, at: number): boolean {
    if (!(i >= 0 && i < this.elementCount)) return false;
    const k = this.chunkOf(i);
    const decoder = this.decoders[k];
    if (!decoder) throw new SvdagError("truncated", "CHK-006", `chunk ${k} of stream ${this.index} is not loaded`);
    decoder.decode(i - this.chunks[k].firstElement, out, at);
    return true;
  }

  /** Decodes all elements of loaded chunk k, RGB packed. */
  decodeChunk(k: number, out?: Uint8Array): Uint8Array {
    const decoder = this.decoders[k];
    if (!decoder) throw new Error(`chunk ${k} is not loaded`);
    const target = out ?? new Uint8Array(3 * decoder.count);
    decoder.decodeAll(target, 0);
    return target;
  }
}

/** The chunk list of an unchunked coded stream: one payload at 32 ([CSTR-004]). */
export function singlePayload(header: CodedHeader, decodedLength: number): ChunkEntry[] {
  return [{
    firstElement: 0, elementCount: header.elementCount, offset: 32, storedLength: decodedLength - 32,
    decodedLength: decodedLength - 32, codec: Codec.none, entryOffset: 0, checksum: null,
  }];
}

export function streamCodecOf(type: number): StreamCodec | undefined {
  return STREAM_CODECS[type];
}

export function isChunkIndex(type: number): boolean {
  return type === SectionType.chunkIndex;
}

export { allZero };
