// Header (spec 3) and section directory (spec 2, 4): everything a reader
// checks before it looks inside a section.

import { check, SvdagError } from "./errors.js";
import {
  Codec, DIRECTORY_ENTRY_SIZE, DIRECTORY_OFFSET, Feature, FLAG_REQUIRED, HEADER_SIZE, IDENTIFIER, KNOWN_FEATURES,
  KNOWN_TYPES, SECTION_ALIGNMENT, SectionType, VERSION_MAJOR, isCodedStreamType, isStreamType,
} from "./format.js";
import { ResolvedLimits } from "./limits.js";
import { checksumMatches } from "./xxh64.js";
import { u16, u32, u64 } from "./le.js";
import { ZSTD_MAX_EXPANSION } from "./zstd.js";

export interface Header {
  versionMajor: number;
  versionMinor: number;
  fileSize: number;
  sectionCount: number;
  requiredFeatures: number; // bits 0..31; bits 32..63 are kept apart
  requiredFeaturesHigh: number;
}

export interface DirectoryEntry {
  index: number;
  type: number;
  flags: number;
  offset: number;
  storedLength: number;
  decodedLength: number;
  codec: number;
  param: number;
  /** File offset of the entry itself (for error offsets and its checksum). */
  entryOffset: number;
  required: boolean;
  /** False for sections this reader skips: unknown optional types and
   * optional sections with an unknown codec ([DIR-004], [DIR-006]). */
  understood: boolean;
}

/** [CONT-010]: the identifier, from as many bytes as are there. Returns
 * false when fewer than 10 bytes are there and they match so far. */
export function checkIdentifier(b: Uint8Array, available: number): boolean {
  const n = Math.min(available, IDENTIFIER.length);
  for (let i = 0; i < n; i++) {
    if (b[i] !== IDENTIFIER[i]) {
      // CR/LF translation or 7-bit transfer keep "SVDAG" at 1..5.
      const svdag = available >= 6 && b[1] === 0x53 && b[2] === 0x56 && b[3] === 0x44 && b[4] === 0x41 && b[5] === 0x47;
      if (svdag) throw new SvdagError("transfer_damage", "CONT-014", "the identifier was damaged in transfer (CR/LF translation or 7-bit transfer)", i);
      throw new SvdagError("not_svdag", "CONT-010", "not an svdag file", i);
    }
  }
  return n === IDENTIFIER.length;
}

/** Reads and checks the 64-byte header. `b` holds at least 64 bytes. */
export function parseHeader(b: Uint8Array, limits: ResolvedLimits): Header {
  checkIdentifier(b, HEADER_SIZE);
  const versionMajor = u16(b, 10);
  // [CONT-020]: before anything after byte 14, the checksum included.
  check(versionMajor === VERSION_MAJOR, "unsupported_version", "CONT-020", `version_major ${versionMajor} is not implemented (this reader implements 1)`, 10);
  check(checksumMatches(b, 0, 56, b, 56), "checksum", "CONT-011", "header_checksum does not match bytes 0..55", 56);
  check(u16(b, 14) === HEADER_SIZE, "malformed", "CONT-012", "header_size must be 64", 14);
  check(u32(b, 36) === DIRECTORY_ENTRY_SIZE, "malformed", "CONT-012", "directory_entry_size must be 48", 36);
  check(u64(b, 24) === DIRECTORY_OFFSET, "malformed", "CONT-003", "directory_offset must be 64", 24);
  const fileSize = u64(b, 16);
  check(fileSize <= limits.maxFileSize, "limit_exceeded", "LIM-001", `file_size ${fileSize} is above the limit ${limits.maxFileSize}`, 16);
  const sectionCount = u32(b, 32);
  const requiredFeatures = u32(b, 40);
  const requiredFeaturesHigh = u32(b, 44);
  return { versionMajor, versionMinor: u16(b, 12), fileSize, sectionCount, requiredFeatures, requiredFeaturesHigh };
}

/** Checks that need the header only and must come before the directory:
 * section_count against the limit and the file ([LIM-001], [CONT-016]). */
export function checkSectionCount(h: Header, limits: ResolvedLimits): void {
  check(h.sectionCount <= limits.maxSections, "limit_exceeded", "LIM-001", `section_count ${h.sectionCount} is above the limit ${limits.maxSections}`, 32);
  check(DIRECTORY_OFFSET + DIRECTORY_ENTRY_SIZE * h.sectionCount <= h.fileSize, "out_of_bounds", "CONT-016", "the directory does not fit in file_size", 32);
}

/** [CONT-030], [CONT-031] on the header's feature bits alone. */
export function checkFeatureBits(h: Header): void {
  check((h.requiredFeatures & Feature.geometry) !== 0, "malformed", "CONT-030", "required_features bit 0 (geometry) is clear", 40);
  const unknown = (h.requiredFeatures & ~KNOWN_FEATURES) >>> 0 || h.requiredFeaturesHigh;
  check(unknown === 0, "unsupported_feature", "CONT-031", "the file requires a feature this reader does not implement", 40);
}

export function directoryEnd(h: Header): number {
  return DIRECTORY_OFFSET + DIRECTORY_ENTRY_SIZE * h.sectionCount;
}

/** Reads and checks the directory; `b` holds at least directoryEnd bytes. */
export function parseDirectory(b: Uint8Array, h: Header, limits: ResolvedLimits): DirectoryEntry[] {
  const end = directoryEnd(h);
  check(checksumMatches(b, DIRECTORY_OFFSET, end, b, 48), "checksum", "CONT-013", "directory_checksum does not match the directory", 48);
  const entries: DirectoryEntry[] = [];
  for (let i = 0; i < h.sectionCount; i++) {
    const at = DIRECTORY_OFFSET + DIRECTORY_ENTRY_SIZE * i;
    const type = u32(b, at);
    const flags = u32(b, at + 4);
    const codec = u32(b, at + 32);
    const required = (flags & FLAG_REQUIRED) !== 0;
    const known = type in KNOWN_TYPES;
    entries.push({
      index: i, type, flags, offset: u64(b, at + 8), storedLength: u64(b, at + 16), decodedLength: u64(b, at + 24),
      codec, param: u32(b, at + 36), entryOffset: at, required,
      understood: known && (codec === Codec.none || codec === Codec.zstd),
    });
  }
  checkEntries(entries, h, end, limits);
  return entries;
}

function checkEntries(entries: DirectoryEntry[], h: Header, directoryEnd: number, limits: ResolvedLimits): void {
  let previousEnd = directoryEnd;
  for (const e of entries) {
    const at = e.entryOffset;
    check((e.flags & ~FLAG_REQUIRED) === 0, "malformed", "DIR-001", "reserved section flag bits are set", at + 4);
    check(e.offset % SECTION_ALIGNMENT === 0, "malformed", "CONT-004", "a section does not start on a multiple of 64", at + 8);
    check(e.offset + e.storedLength <= h.fileSize, "out_of_bounds", "CONT-016", "a section lies outside the file", at + 8);
    // A first section inside the directory breaks this rule too.
    check(e.offset >= previousEnd, "malformed", "CONT-005", "sections overlap, are out of directory order or start inside the directory", at + 8);
    previousEnd = e.offset + e.storedLength;
    // [OCC-002]: coded geometry is entropy-coded already.
    if (e.type === SectionType.geometryCoded) check(e.codec === Codec.none, "malformed", "OCC-002", "a geometry-coded section has a section codec", at + 32);
    if (e.codec === Codec.none) {
      check(e.decodedLength === e.storedLength, "malformed", "DIR-002", "decoded_length differs from stored_length in an uncompressed section", at + 24);
    } else if (e.codec !== Codec.zstd) {
      check(!e.required, "unsupported_codec", "DIR-004", `unknown codec ${e.codec} in a required section`, at + 32);
    }
    const known = e.type in KNOWN_TYPES;
    check(known || !e.required, "unknown_required_section", "DIR-006", `unknown section type 0x${e.type.toString(16)} is required`, at);
    if (known) check(e.required === KNOWN_TYPES[e.type], "malformed", "DIR-007", "a section of a required type has its required flag clear", at + 4);
    if (e.understood) {
      check(e.decodedLength <= limits.maxDecodedSection, "limit_exceeded", "LIM-001", `decoded_length ${e.decodedLength} is above the limit ${limits.maxDecodedSection}`, at + 24);
      if (e.codec === Codec.zstd) {
        check(e.decodedLength <= ZSTD_MAX_EXPANSION * e.storedLength, "codec", "DIR-003", "decoded_length is more than 32768 times stored_length, which no zstd frame can produce", at + 24);
      }
    }
  }
  if (entries.length > 0) {
    const last = entries[entries.length - 1];
    check(last.offset + last.storedLength === h.fileSize, "malformed", "CONT-008", "file_size is not the end of the last section", last.entryOffset + 8);
  }
  checkOrder(entries);
  let zstdRequired = false;
  for (const e of entries) if (e.required && e.codec === Codec.zstd) zstdRequired = true;
  check(zstdRequired === ((h.requiredFeatures & Feature.zstd) !== 0), "malformed", "CONT-030", "required_features bit 3 disagrees with the codecs of the required sections", 40);
  const coded = entries.some((e) => e.type === SectionType.geometryCoded);
  check(coded === ((h.requiredFeatures & Feature.codedGeometry) !== 0), "malformed", "CONT-030", "required_features bit 5 disagrees with the presence of geometry-coded sections", 40);
}

/** [DIR-008], [DIR-010], [RAW-004], [CHK-001], [OCC-001]: counts, params
 * and order of the section types of this version. */
function checkOrder(entries: DirectoryEntry[]): void {
  // The rank of each known type in the order of [DIR-010].
  const rank = (t: number): number => {
    switch (t) {
      case SectionType.metadata: return 0;
      case SectionType.geometryInfo: return 1;
      case SectionType.partTable: return 2;
      case SectionType.geometryLevel: return 3;
      case SectionType.geometryCoded: return 3; // in the place of the levels
      default: return 4; // attribute sections and chunk indexes
    }
  };
  let lastRank = -1;
  let lastLevel = -1;
  let lastCoded = -1;
  let nextStream = 0;
  const seen = new Set<string>();
  let pendingChunkIndex: DirectoryEntry | null = null;
  for (const e of entries) {
    if (!(e.type in KNOWN_TYPES)) {
      // [CHK-001] the chunk index of a section of an unknown type (a stream
      // of a later version) is skipped with it.
      pendingChunkIndex = null;
      continue;
    }
    const at = e.entryOffset;
    const key = `${e.type}:${e.param}`;
    check(!seen.has(key), "malformed", "DIR-008", `two sections of type 0x${e.type.toString(16)} with param ${e.param}`, at);
    seen.add(key);
    const paramIsZero = e.type === SectionType.metadata || e.type === SectionType.geometryInfo || e.type === SectionType.partTable;
    if (paramIsZero) check(e.param === 0, "malformed", "DIR-008", "param must be 0 for this section type", at + 36);
    const r = rank(e.type);
    check(r >= lastRank, "malformed", "DIR-010", "sections are not in the order of [DIR-010]", at);
    lastRank = r;
    if (e.type === SectionType.geometryLevel) {
      check(lastCoded < 0, "malformed", "OCC-001", "a geometry-level section in a file with coded geometry", at);
      check(e.param === lastLevel + 1, "malformed", "DIR-010", "geometry levels are not in order 0, 1, 2, ...", at + 36);
      lastLevel = e.param;
    }
    if (e.type === SectionType.geometryCoded) {
      check(lastLevel < 0, "malformed", "OCC-001", "a geometry-coded section in a file with geometry-level sections", at);
      check(e.param === lastCoded + 1, "malformed", "OCC-001", "geometry-coded sections are not in order 0, 1, 2, ...", at + 36);
      lastCoded = e.param;
    }
    if (pendingChunkIndex) {
      check(isCodedStreamType(e.type) && e.param === pendingChunkIndex.param, "malformed", "CHK-001", "a chunk index is not followed by the coded stream it indexes", pendingChunkIndex.entryOffset);
      pendingChunkIndex = null;
    }
    if (e.type === SectionType.chunkIndex) pendingChunkIndex = e;
    if (isStreamType(e.type)) {
      check(e.param === nextStream, "malformed", "RAW-004", `attribute stream params must be 0, 1, 2, ... in directory order (expected ${nextStream})`, at + 36);
      nextStream++;
    }
  }
  if (pendingChunkIndex) throw new SvdagError("malformed", "CHK-001", "a chunk index is not followed by the coded stream it indexes", pendingChunkIndex.entryOffset);
  check(seen.has(`${SectionType.geometryInfo}:0`), "malformed", "DIR-010", "the file has no geometry-info section", 64);
  check(seen.has(`${SectionType.partTable}:0`), "malformed", "DIR-010", "the file has no part-table section", 64);
}
