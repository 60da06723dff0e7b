// The reader: a complete file in memory (SvdagReader.open) or a file fed
// piece by piece from its start (SvdagReader.streaming + append). Both go
// through the same parser, which verifies each section as soon as its last
// byte is there (spec 11), so a complete open and a stream that reaches the
// end check the same rules.

import { check, ErrorClass, NotAvailableError, SvdagError } from "./errors.js";
import { checkFeatureBits, checkIdentifier, checkSectionCount, DirectoryEntry, directoryEnd, Header, parseDirectory, parseHeader } from "./container.js";
import { Codec, CounterMode, Feature, HEADER_SIZE, SectionType, isCodedStreamType } from "./format.js";
import { checkPointers, checkRoots, GeometryInfo, Level, parseGeometryInfo, parseLevel, parsePartTable, PartEntry } from "./geometry.js";
import { ReadLimits, ResolvedLimits, resolveLimits } from "./limits.js";
import { MetadataEntry, parseMetadata } from "./metadata.js";
import { AttributeStream, CodedStream, RawStream, parseChunkIndex, parseCodedHeader, parseRawStream, singlePayload, streamCodecOf } from "./streams.js";
import { attributeIndex, contains, forEachVoxel, Geometry, nodeAt, NodeRef } from "./traversal.js";
import { allZero } from "./le.js";
import { checksumMatches } from "./xxh64.js";
import { decodeZstdFrame } from "./zstd.js";
import { verifyCounts } from "./counts.js";
import { CODED_BYTES_PER_NODE, CodedTree, codedLevelFields } from "./coded_geometry.js";

const SVDAG_ASCII = [0x53, 0x56, 0x44, 0x41, 0x47];

/** Whether a streaming reader holding `n` bytes can tell a damaged
 * identifier from a foreign file ([CONT-014]): it tells transfer damage by
 * bytes 1..5, so with fewer than 6 bytes it waits unless those it holds
 * already differ from "SVDAG". */
function identifierDecidable(b: Uint8Array, n: number): boolean {
  if (n >= 6) return true;
  for (let i = 1; i < n; i++) if (b[i] !== SVDAG_ASCII[i - 1]) return true;
  return false;
}

export interface OpenOptions {
  limits?: ReadLimits;
  /** Decode and validate every chunk of every coded stream at open (the
   * default for a complete file), rather than when it is first read. */
  eagerStreams?: boolean;
}

/** The parts of the file a reader has verified so far. */
export class SvdagReader {
  private readonly limits: ResolvedLimits;
  private readonly eagerStreams: boolean;
  private bytes: Uint8Array = new Uint8Array(0);
  private available = 0;
  private failed: SvdagError | null = null;
  private done = false;
  private next = 0; // the directory entry to verify next
  private memory = 0;
  private pendingChunkIndex: DirectoryEntry | null = null;

  header: Header | null = null;
  directory: DirectoryEntry[] | null = null;
  info: GeometryInfo | null = null;
  parts: PartEntry[] | null = null;
  readonly levels: Level[] = [];
  metadata: MetadataEntry[] | null = null;
  /** Attribute streams by stream index (those this reader decodes). */
  readonly streams = new Map<number, AttributeStream>();
  private infoEntry: DirectoryEntry | null = null;
  private partEntry: DirectoryEntry | null = null;

  private constructor(options: OpenOptions | undefined, eager: boolean) {
    this.limits = resolveLimits(options?.limits);
    this.eagerStreams = options?.eagerStreams ?? eager;
  }

  /** Reads and validates a complete file; throws SvdagError on a file that
   * breaks a rule. */
  static open(data: Uint8Array | ArrayBuffer, options?: OpenOptions): SvdagReader {
    const r = new SvdagReader(options, true);
    const bytes = data instanceof Uint8Array ? data : new Uint8Array(data);
    r.bytes = bytes;
    r.available = bytes.length;
    r.advance(true);
    return r;
  }

  /** A reader fed the file from its start with append(). */
  static streaming(options?: OpenOptions): SvdagReader {
    return new SvdagReader(options, true);
  }

  /** Feeds the next bytes of the file (copied). Throws the first
   * violation, as open() would; afterwards every append throws it again. */
  append(chunk: Uint8Array): void {
    if (this.failed) throw this.failed;
    const need = this.available + chunk.length;
    if (need > this.bytes.length) {
      let capacity = Math.max(64, this.bytes.length * 2, need);
      if (this.header) capacity = Math.max(need, Math.min(capacity, this.header.fileSize));
      const grown = new Uint8Array(capacity);
      grown.set(this.bytes.subarray(0, this.available));
      this.bytes = grown;
    }
    this.bytes.set(chunk, this.available);
    this.available = need;
    this.advance(false);
  }

  /** The input has ended: throws unless the file is complete. */
  finish(): void {
    if (this.failed) throw this.failed;
    if (!this.done) throw new SvdagError("truncated", "STRM-003", `the input ended after ${this.available} bytes, before the end of the file`, this.available);
  }

  /** Geometry level sections verified so far. */
  get availableLevels(): number {
    return this.levels.length;
  }

  /** True once the whole file has arrived and passed every check. */
  get isComplete(): boolean {
    return this.done;
  }

  get bytesReceived(): number {
    return this.available;
  }

  // ---- parsing ----------------------------------------------------------

  private advance(complete: boolean): void {
    try {
      this.step(complete);
    } catch (e) {
      if (e instanceof SvdagError) this.failed = e;
      throw e;
    }
  }

  private fail(errorClass: ErrorClass, rule: string, message: string, offset = -1): never {
    throw new SvdagError(errorClass, rule, message, offset);
  }

  private step(complete: boolean): void {
    const b = this.bytes;
    if (!this.header) {
      if (this.available < HEADER_SIZE) {
        // Spec 12.3: an input shorter than the header is truncated while it
        // could still become the identifier or a transfer-damaged one.
        if (identifierDecidable(b, this.available)) checkIdentifier(b, this.available);
        if (complete) this.fail("truncated", "CONT-007", `the file is ${this.available} bytes, shorter than its 64-byte header`, this.available);
        return;
      }
      const h = parseHeader(b, this.limits);
      if (complete) {
        check(this.available >= h.fileSize, "truncated", "CONT-007", `the file is ${this.available} bytes, file_size says ${h.fileSize}`, 16);
        check(this.available <= h.fileSize, "malformed", "CONT-015", `the file is ${this.available} bytes, longer than file_size ${h.fileSize}`, 16);
      }
      checkSectionCount(h, this.limits);
      checkFeatureBits(h);
      this.header = h;
    }
    const h = this.header;
    if (this.available > h.fileSize) this.fail("malformed", "CONT-015", `more bytes than file_size ${h.fileSize}`, h.fileSize);
    if (!this.directory) {
      if (this.available < directoryEnd(h)) return;
      this.directory = parseDirectory(b, h, this.limits);
    }
    const entries = this.directory;
    while (this.next < entries.length) {
      const e = entries[this.next];
      if (this.available < e.offset + e.storedLength) return;
      this.section(e);
      this.next++;
    }
    if (this.available === h.fileSize && !this.done) {
      this.finalChecks();
      this.done = true;
    }
  }

  private holdMemory(bytes: number, at: number): void {
    this.memory += bytes;
    check(this.memory <= this.limits.maxTotalMemory, "limit_exceeded", "LIM-001", `more than max_total_memory (${this.limits.maxTotalMemory}) decoded bytes`, at);
  }

  /** Verifies one section whose bytes have all arrived. */
  private section(e: DirectoryEntry): void {
    const b = this.bytes;
    const entries = this.directory!;
    const previousEnd = e.index === 0 ? directoryEnd(this.header!) : entries[e.index - 1].offset + entries[e.index - 1].storedLength;
    const bad = allZero(b, previousEnd, e.offset);
    check(bad < 0, "malformed", "CONT-006", "a padding byte is not zero", bad);
    check(checksumMatches(b, e.offset, e.offset + e.storedLength, b, e.entryOffset + 40), "checksum", "DIR-005", "the section checksum does not match its stored bytes", e.entryOffset + 40);
    if (!e.understood) {
      // [DIR-004], [DIR-006]: skipped, and with it its chunk index
      // [CHK-001]; a chunk index skipped leaves its stream unreadable.
      this.pendingChunkIndex = null;
      this.skippedChunkIndex = e.type === SectionType.chunkIndex ? e : null;
      return;
    }
    const skippedIndex = this.skippedChunkIndex;
    this.skippedChunkIndex = null;
    if (e.type === SectionType.chunkIndex) {
      const next = entries[e.index + 1];
      if (next !== undefined && !next.understood) return; // skipped with its section
    }
    if (skippedIndex !== null && isCodedStreamType(e.type) && skippedIndex.param === e.param) return;
    const stored = b.subarray(e.offset, e.offset + e.storedLength);
    let d = stored;
    if (e.codec === Codec.zstd) {
      this.holdMemory(e.decodedLength, e.entryOffset + 24);
      d = decodeZstdFrame(stored, e.decodedLength, "DIR-003", e.offset);
    }
    const base = e.offset;
    switch (e.type) {
      case SectionType.metadata:
        this.metadata = parseMetadata(d, base, this.limits.maxMetadataEntries);
        break;
      case SectionType.geometryInfo: {
        const info = parseGeometryInfo(d, base, this.limits.maxDepth, this.limits.maxParts);
        const f = this.header!.requiredFeatures;
        check(((f & Feature.perPointer) !== 0) === (info.counterMode === CounterMode.perPointer), "malformed", "CONT-030", "required_features bit 1 disagrees with counter_mode", 40);
        check(((f & Feature.lod) !== 0) === (info.attributeMode === 1), "malformed", "CONT-030", "required_features bit 2 disagrees with attribute_mode", 40);
        if (this.codedGeometry) {
          const codedSections = entries.filter((x) => x.type === SectionType.geometryCoded).length;
          check(codedSections === info.depth, "malformed", "OCC-001", `the file holds ${codedSections} geometry-coded sections, depth is ${info.depth}`, e.entryOffset);
        } else {
          const levelSections = entries.filter((x) => x.type === SectionType.geometryLevel).length;
          check(levelSections === info.levelCount, "malformed", "GEOM-001", `the file holds ${levelSections} level sections, level_count is ${info.levelCount}`, e.entryOffset);
        }
        this.info = info;
        this.infoEntry = e;
        break;
      }
      case SectionType.partTable: {
        const info = this.info!;
        const parts = parsePartTable(d, base, info, this.limits.maxParts);
        const needsBit = parts.length > 1 || parts.some((p) => p.rootLevel !== 0);
        check(needsBit === ((this.header!.requiredFeatures & Feature.parts) !== 0), "malformed", "CONT-030", "required_features bit 4 disagrees with the part table", 40);
        if (this.codedGeometry) {
          // [OCC-004]: the roots come from the tree; the table says only
          // which parts are empty.
          parts.forEach((part, p) => check(part.root === 0 || part.empty, "malformed", "OCC-004", `part ${p}: root ${part.root} in a file with coded geometry (must be 0 or 0xFFFFFFFF)`, base + 8 + 40 * p + 4));
        }
        this.parts = parts;
        this.partEntry = e;
        break;
      }
      case SectionType.geometryLevel: {
        const info = this.info!;
        const level = parseLevel(d, base, e.param, info);
        if (e.param > 0) checkPointers(this.levels[e.param - 1], level, info.counterMode === CounterMode.perPointer);
        checkRoots(this.parts!, level, this.partEntry!.offset);
        this.levels.push(level);
        // The counts need every level and nothing else: verify them as soon
        // as the last level is in ([STRM-002] asks no later than the end).
        if (this.levels.length === info.levelCount) this.verifyGeometry();
        break;
      }
      case SectionType.geometryCoded:
        this.codedLevel(e, d);
        break;
      case SectionType.attributeRaw:
        check(this.info!.counterMode !== CounterMode.none, "malformed", "RAW-003", "an attribute stream in a file without counters", e.entryOffset);
        this.streams.set(e.param, parseRawStream(d, base, e.param, this.info!.attributeCount));
        break;
      case SectionType.chunkIndex:
        this.pendingChunkIndex = e;
        this.chunkIndexBytes = d;
        break;
      default:
        if (isCodedStreamType(e.type)) this.codedStream(e, d);
    }
  }

  private chunkIndexBytes: Uint8Array | null = null;
  /** The chunk index just before, when it was skipped ([DIR-004]). */
  private skippedChunkIndex: DirectoryEntry | null = null;

  /** Whether the file stores its geometry coded (spec 7.5, feature bit 5). */
  get codedGeometry(): boolean {
    return ((this.header?.requiredFeatures ?? 0) & Feature.codedGeometry) !== 0;
  }

  private codedTree: CodedTree | null = null;
  private codedDecoded = 0;

  /** Coded geometry levels decoded so far (the DAG levels come when the
   * last one is in). */
  get codedLevels(): number {
    return this.codedDecoded;
  }

  /** One tree level of coded geometry ([OCC-003] to [OCC-014]); the last
   * one rebuilds the DAG, which then passes the checks of stored levels. */
  private codedLevel(e: DirectoryEntry, d: Uint8Array): void {
    const info = this.info!;
    const parts = this.parts!;
    if (!this.codedTree) this.codedTree = new CodedTree(info.depth, parts.map((p) => ({ rootLevel: p.rootLevel, nonEmpty: !p.empty })));
    const tree = this.codedTree;
    const L = e.param;
    const { nodeCount, coded } = codedLevelFields(d, e.offset, L);
    const expected = tree.nextCount();
    check(nodeCount === expected, "malformed", "OCC-005", `coded level ${L}: node_count ${nodeCount}, the level above gives ${expected}`, e.offset);
    check(nodeCount <= 256 * (coded.length + 8), "codec", "OCC-013", `coded level ${L}: ${coded.length} bytes cannot code ${nodeCount} nodes`, e.offset);
    // Before anything is allocated for the level.
    const cost = CODED_BYTES_PER_NODE * nodeCount;
    check(cost <= this.limits.maxDecodedSection && this.memory + cost <= this.limits.maxTotalMemory, "limit_exceeded", "OCC-014", `coded level ${L}: ${nodeCount} nodes count as ${cost} bytes, above the limits`, e.offset);
    this.memory += cost;
    check(tree.decodeNext(coded), "codec", "OCC-012", `coded level ${L}: the range-coded stream is invalid or ends early`, e.offset + 16);
    this.codedDecoded = tree.decoded;
    if (tree.decoded < info.depth) return;
    const partBase = this.partEntry!.offset;
    parts.forEach((part, p) => {
      const voxels = tree.partVoxels(p);
      check(voxels === part.voxelCount, "counter_mismatch", "OCC-006", `part ${p}: the coded tree holds ${voxels} voxels, the part table ${part.voxelCount}`, partBase + 8 + 40 * p + 8);
    });
    const { levels, roots } = tree.buildDag(info, parts, e.offset);
    parts.forEach((part, p) => { part.root = roots[p]; });
    this.codedTree = null;
    this.levels.push(...levels);
    this.verifyGeometry();
  }

  private codedStream(e: DirectoryEntry, d: Uint8Array): void {
    check(this.info!.counterMode !== CounterMode.none, "malformed", "RAW-003", "an attribute stream in a file without counters", e.entryOffset);
    const codec = streamCodecOf(e.type)!;
    const header = parseCodedHeader(d, e.offset, d.length, codec, this.info!.attributeCount);
    const index = this.pendingChunkIndex;
    this.pendingChunkIndex = null;
    let chunks;
    if (header.chunkCount === 0) {
      check(index === null, "malformed", "CHK-001", "a stream with chunk_count 0 has a chunk index", index?.entryOffset ?? e.entryOffset);
      chunks = singlePayload(header, d.length);
    } else {
      check(index !== null, "malformed", "CHK-001", "a chunked stream has no chunk index", e.entryOffset);
      check(e.codec === Codec.none, "malformed", "CHK-005", "a chunked stream has a section codec", e.entryOffset + 32);
      chunks = parseChunkIndex(this.chunkIndexBytes!, index.offset, header, d.length, this.limits.maxDecodedSection);
    }
    const stream = new CodedStream(e.param, codec, header, chunks, e.offset);
    for (let k = 0; k < chunks.length; k++) {
      const c = chunks[k];
      if (k + 1 < chunks.length) {
        const bad = allZero(d, c.offset + c.storedLength, chunks[k + 1].offset);
        check(bad < 0, "malformed", "CHK-003", "padding between chunks is not zero", e.offset + bad);
      }
      if (this.eagerStreams) {
        if (c.codec === Codec.zstd) this.holdMemory(c.decodedLength, c.entryOffset + 32);
        stream.loadChunk(k, d.subarray(c.offset, c.offset + c.storedLength));
      }
    }
    this.streams.set(e.param, stream);
    this.streamBytes.set(e.param, d);
  }

  private readonly streamBytes = new Map<number, Uint8Array>();

  private geometryVerified = false;

  private verifyGeometry(): void {
    verifyCounts(this.info!, this.parts!, this.levels, this.partEntry!.offset, this.infoEntry!.offset);
    this.geometryVerified = true;
  }

  private finalChecks(): void {
    if (!this.geometryVerified) this.verifyGeometry();
  }

  /** True once every level has arrived and the counts are verified. */
  get geometryComplete(): boolean {
    return this.geometryVerified;
  }

  // ---- streams read by byte ranges (RangeReader) -----------------------------

  /** A raw or unchunked coded stream from its whole stored section. */
  attachWholeStream(e: DirectoryEntry, stored: Uint8Array): AttributeStream {
    check(checksumMatches(stored, 0, stored.length, this.bytes, e.entryOffset + 40), "checksum", "DIR-005", "the section checksum does not match its stored bytes", e.entryOffset + 40);
    let d = stored;
    if (e.codec === Codec.zstd) {
      this.holdMemory(e.decodedLength, e.entryOffset + 24);
      d = decodeZstdFrame(stored, e.decodedLength, "DIR-003", e.offset);
    }
    if (e.type === SectionType.attributeRaw) {
      check(this.info!.counterMode !== CounterMode.none, "malformed", "RAW-003", "an attribute stream in a file without counters", e.entryOffset);
      this.streams.set(e.param, parseRawStream(d, e.offset, e.param, this.info!.attributeCount));
    } else {
      this.pendingChunkIndex = null;
      this.codedStream(e, d);
    }
    return this.streams.get(e.param)!;
  }

  /** A chunked coded stream from its chunk-index section (stored bytes)
   * and the first 32 bytes of its own section; no chunk is loaded. The
   * stream header is covered only by the section checksum, which a range
   * reader does not fetch: it is cross-checked against the chunk index
   * ([CHK-002]) and geometry-info ([CSTR-002]) instead. */
  attachChunkedStream(indexEntry: DirectoryEntry, indexStored: Uint8Array, e: DirectoryEntry, header: Uint8Array): CodedStream {
    check(checksumMatches(indexStored, 0, indexStored.length, this.bytes, indexEntry.entryOffset + 40), "checksum", "DIR-005", "the chunk index's checksum does not match its stored bytes", indexEntry.entryOffset + 40);
    let index = indexStored;
    if (indexEntry.codec === Codec.zstd) index = decodeZstdFrame(indexStored, indexEntry.decodedLength, "DIR-003", indexEntry.offset);
    check(this.info!.counterMode !== CounterMode.none, "malformed", "RAW-003", "an attribute stream in a file without counters", e.entryOffset);
    const codec = streamCodecOf(e.type)!;
    const h = parseCodedHeader(header, e.offset, e.decodedLength, codec, this.info!.attributeCount);
    check(h.chunkCount > 0, "malformed", "CHK-001", "a stream with chunk_count 0 has a chunk index", indexEntry.entryOffset);
    check(e.codec === Codec.none, "malformed", "CHK-005", "a chunked stream has a section codec", e.entryOffset + 32);
    const chunks = parseChunkIndex(index, indexEntry.offset, h, e.decodedLength, this.limits.maxDecodedSection);
    const stream = new CodedStream(e.param, codec, h, chunks, e.offset);
    this.streams.set(e.param, stream);
    return stream;
  }

  // ---- queries ------------------------------------------------------------

  private cachedGeometry: Geometry | null = null;

  private geometry(): Geometry {
    if (this.cachedGeometry) return this.cachedGeometry;
    if (!this.info || !this.parts) throw new NotAvailableError("geometry-info and the part table have not arrived");
    // levels is the reader's own array, which grows in place as levels arrive.
    this.cachedGeometry = { info: this.info, parts: this.parts, levels: this.levels };
    return this.cachedGeometry;
  }

  private checkPart(p: number): void {
    const g = this.geometry();
    if (!(p >= 0 && p < g.parts.length)) throw new RangeError(`no part ${p} (the file has ${g.parts.length})`);
  }

  /** Is voxel (x, y, z) of part p set? */
  contains(p: number, x: number, y: number, z: number): boolean {
    this.checkPart(p);
    return contains(this.geometry(), p, x, y, z);
  }

  /** The attribute index of voxel (x, y, z) of part p, or null when empty. */
  attributeIndex(p: number, x: number, y: number, z: number): number | null {
    this.checkPart(p);
    if (this.info!.counterMode === CounterMode.none) throw new RangeError("the file has no counters, hence no attribute indices");
    return attributeIndex(this.geometry(), p, x, y, z);
  }

  /** The node at part level `level` (0 = root) containing the voxel. */
  nodeAt(p: number, x: number, y: number, z: number, level: number): NodeRef | null {
    this.checkPart(p);
    return nodeAt(this.geometry(), p, x, y, z, level);
  }

  /** Calls visit(x, y, z, index) for every voxel of part p, in Morton
   * order (index null without counters). */
  forEachVoxel(p: number, visit: (x: number, y: number, z: number, index: number | null) => void): void {
    this.checkPart(p);
    forEachVoxel(this.geometry(), p, visit);
  }

  /** Attribute stream `index`, or undefined when the file has none (or it
   * has not arrived, or its codec is not one of this version). */
  stream(index: number): AttributeStream | undefined {
    return this.streams.get(index);
  }

  /** Element i of a stream, loading its chunk from the file bytes if it is
   * not loaded yet (lazy streams). */
  element(stream: number, i: number): number[] | null {
    const s = this.streams.get(stream);
    if (!s) return null;
    if (s instanceof CodedStream && i >= 0 && i < s.elementCount) {
      const k = s.chunkOf(i);
      if (!s.isLoaded(k)) {
        const c = s.chunks[k];
        const d = this.streamBytes.get(stream)!;
        s.loadChunk(k, d.subarray(c.offset, c.offset + c.storedLength));
      }
    }
    return s.element(i);
  }

  /** Writes element i of a stream of u8 channels (raw u8, or any colour
   * codec) to out[at..], loading its chunk if needed; false when i is not
   * below the element count. The allocation-free form of element(). */
  decodeInto(stream: number, i: number, out: Uint8Array, at: number): boolean {
    const s = this.streams.get(stream);
    if (!s || !(i >= 0 && i < s.elementCount)) return false;
    if (s instanceof CodedStream) {
      if (!s.isLoaded(s.chunkOf(i))) this.element(stream, i);
      return s.decodeInto(i, out, at);
    }
    const raw = s as RawStream;
    if (raw.channelType !== "u8") throw new RangeError("decodeInto reads u8 streams; use element()");
    const n = raw.channelCount;
    const data = raw.data;
    for (let c = 0, from = i * n; c < n; c++) out[at + c] = data[from + c];
    return true;
  }

  /** The metadata value of `key` as a string, or undefined. */
  metadataValue(key: string): string | undefined {
    const e = this.metadata?.find((m) => m.key === key);
    return e ? new TextDecoder().decode(e.value) : undefined;
  }
}
