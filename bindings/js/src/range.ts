// A reader of a file it fetches by byte ranges (spec 9.3, 11): the header
// and directory first, then the sections up to geometry level 0, then one
// level at a time, and attribute data only when asked for: a whole raw or
// unchunked stream, or, for a chunked stream, its chunk index and then the
// chunks that are needed. Every byte is fetched at most once.

import { DirectoryEntry, directoryEnd } from "./container.js";
import { DIRECTORY_OFFSET, HEADER_SIZE, SectionType, isCodedStreamType, isStreamType } from "./format.js";
import { OpenOptions, SvdagReader } from "./reader.js";
import { AttributeStream, CodedStream } from "./streams.js";
import { ByteSource } from "./source.js";

export interface RangeProgress {
  /** Geometry levels verified so far. */
  levels: number;
  levelCount: number;
  /** Bytes fetched so far. */
  bytes: number;
  fileSize: number;
}

export class RangeReader {
  readonly reader: SvdagReader;
  private bytesFetched = 0;
  private prefixEnd = 0;
  private readonly chunkLoads = new Map<string, Promise<void>>();
  private readonly streamLoads = new Map<number, Promise<AttributeStream>>();

  private constructor(private readonly source: ByteSource, options?: OpenOptions) {
    this.reader = SvdagReader.streaming({ ...options, eagerStreams: false });
  }

  /** Fetches and verifies the header and the directory. */
  static async open(source: ByteSource, options?: OpenOptions): Promise<RangeReader> {
    const r = new RangeReader(source, options);
    await r.feedTo(HEADER_SIZE);
    const h = r.reader.header!;
    await r.feedTo(Math.max(directoryEnd(h), DIRECTORY_OFFSET));
    return r;
  }

  get fileSize(): number {
    return this.reader.header!.fileSize;
  }

  get directory(): DirectoryEntry[] {
    return this.reader.directory!;
  }

  get bytesLoaded(): number {
    return this.bytesFetched;
  }

  progress(): RangeProgress {
    const info = this.reader.info;
    return { levels: this.reader.availableLevels, levelCount: info ? info.levelCount : 0, bytes: this.bytesFetched, fileSize: this.fileSize };
  }

  private async feedTo(end: number): Promise<void> {
    if (end <= this.prefixEnd) return;
    const bytes = await this.source.read(this.prefixEnd, end - this.prefixEnd);
    this.bytesFetched += bytes.length;
    this.prefixEnd = end;
    this.reader.append(bytes);
  }

  private levelEntries(): DirectoryEntry[] {
    return this.directory.filter((e) => e.type === SectionType.geometryLevel);
  }

  /** Fetches the next geometry level (the first call also fetches what
   * comes before level 0: metadata, geometry-info, part table). Returns
   * false when every level is in. With coded geometry (spec 7.5) it
   * fetches the next coded level; the levels come with the last one. */
  async nextLevel(): Promise<boolean> {
    const coded = this.directory.filter((e) => e.type === SectionType.geometryCoded);
    if (coded.length) {
      const k = this.reader.codedLevels;
      if (k >= coded.length) return false;
      await this.feedTo(coded[k].offset + coded[k].storedLength);
      return true;
    }
    const levels = this.levelEntries();
    const k = this.reader.availableLevels;
    if (k >= levels.length) return false;
    const e = levels[k];
    await this.feedTo(e.offset + e.storedLength);
    return true;
  }

  /** Fetches every level, calling onLevel after each. */
  async loadGeometry(onLevel?: (p: RangeProgress) => void | Promise<void>): Promise<void> {
    while (await this.nextLevel()) if (onLevel) await onLevel(this.progress());
  }

  /** The attribute stream sections, by stream index. */
  streamEntries(): DirectoryEntry[] {
    return this.directory.filter((e) => isStreamType(e.type) && e.understood);
  }

  /** Opens stream `index`: a raw or unchunked stream is fetched whole; a
   * chunked one fetches its chunk index and header only. */
  openStream(index: number): Promise<AttributeStream> {
    let load = this.streamLoads.get(index);
    if (!load) {
      load = this.fetchStream(index);
      this.streamLoads.set(index, load);
    }
    return load;
  }

  private async fetchStream(index: number): Promise<AttributeStream> {
    if (!this.reader.geometryComplete) await this.loadGeometry();
    const entries = this.directory;
    const e = entries.find((x) => isStreamType(x.type) && x.param === index && x.understood);
    if (!e) throw new RangeError(`the file has no stream ${index} this reader decodes`);
    const before = entries[e.index - 1];
    if (isCodedStreamType(e.type) && before && before.type === SectionType.chunkIndex && before.param === e.param) {
      // The chunk index, the padding after it and the stream header, in one range.
      const start = before.offset;
      const bytes = await this.source.read(start, e.offset + 32 - start);
      this.bytesFetched += bytes.length;
      return this.reader.attachChunkedStream(before, bytes.subarray(0, before.storedLength), e, bytes.subarray(e.offset - start));
    }
    const bytes = await this.source.read(e.offset, e.storedLength);
    this.bytesFetched += bytes.length;
    return this.reader.attachWholeStream(e, bytes);
  }

  /** Fetches, verifies and decodes chunk k of a chunked stream (once). */
  loadChunk(stream: CodedStream, k: number): Promise<void> {
    const key = `${stream.index}:${k}`;
    let load = this.chunkLoads.get(key);
    if (!load) {
      const c = stream.chunks[k];
      load = this.source.read(stream.sectionOffset + c.offset, c.storedLength).then((bytes) => {
        this.bytesFetched += bytes.length;
        stream.loadChunk(k, bytes);
      });
      this.chunkLoads.set(key, load);
    }
    return load;
  }
}
