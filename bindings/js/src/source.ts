// Byte sources for the range reader: an ArrayBuffer in memory, or a URL read
// with HTTP Range requests through fetch().

export interface ByteSource {
  /** Bytes [offset, offset + length) of the file. */
  read(offset: number, length: number): Promise<Uint8Array>;
}

/** A file already in memory. */
export class MemorySource implements ByteSource {
  private readonly bytes: Uint8Array;
  constructor(data: ArrayBuffer | Uint8Array) {
    this.bytes = data instanceof Uint8Array ? data : new Uint8Array(data);
  }
  async read(offset: number, length: number): Promise<Uint8Array> {
    if (offset + length > this.bytes.length) throw new RangeError(`bytes ${offset}..${offset + length} are past the end (${this.bytes.length})`);
    return this.bytes.subarray(offset, offset + length);
  }
}

export interface RangeRequest {
  offset: number;
  length: number;
  /** Milliseconds from the request to its last byte. */
  milliseconds: number;
}

export interface FetchSourceOptions {
  /** The fetch to use (default: globalThis.fetch). */
  fetch?: typeof fetch;
  /** Extra request headers. */
  headers?: Record<string, string>;
  signal?: AbortSignal;
}

/** A file on an HTTP server that serves byte ranges (RFC 9110 section 14):
 * every read is one `Range: bytes=a-b` request, answered 206 with exactly
 * those bytes. A server that ignores the range (200 with the whole file) is
 * an error rather than a silent full download. */
export class FetchRangeSource implements ByteSource {
  /** Every request made, in order. */
  readonly requests: RangeRequest[] = [];
  bytesFetched = 0;
  private readonly fetchFn: typeof fetch;

  constructor(readonly url: string, private readonly options: FetchSourceOptions = {}) {
    this.fetchFn = options.fetch ?? globalThis.fetch.bind(globalThis);
  }

  async read(offset: number, length: number): Promise<Uint8Array> {
    if (length === 0) return new Uint8Array(0);
    const started = Date.now();
    const response = await this.fetchFn(this.url, {
      headers: { ...this.options.headers, Range: `bytes=${offset}-${offset + length - 1}` },
      signal: this.options.signal,
    });
    if (response.status !== 206) {
      await response.body?.cancel();
      throw new Error(`${this.url}: the server answered ${response.status} to a range request, not 206 (it must serve byte ranges)`);
    }
    const body = new Uint8Array(await response.arrayBuffer());
    if (body.length !== length) throw new Error(`${this.url}: asked for ${length} bytes at ${offset}, got ${body.length}`);
    this.requests.push({ offset, length, milliseconds: Date.now() - started });
    this.bytesFetched += length;
    return body;
  }
}
