// Metadata section (spec 5): sorted UTF-8 key/value entries.

import { check } from "./errors.js";
import { MAX_KEY_LENGTH, MAX_VALUE_LENGTH } from "./format.js";
import { u32 } from "./le.js";

export interface MetadataEntry {
  key: string;
  /** The value's bytes (valid UTF-8). */
  value: Uint8Array;
  keyBytes: Uint8Array;
}

/** The first invalid byte of b[start, end) as UTF-8 (RFC 3629), or -1. */
export function invalidUtf8(b: Uint8Array, start: number, end: number): number {
  let i = start;
  while (i < end) {
    const c = b[i];
    if (c < 0x80) { i++; continue; }
    let n: number, min: number, cp: number;
    if (c >= 0xc2 && c <= 0xdf) { n = 1; min = 0x80; cp = c & 0x1f; }
    else if (c >= 0xe0 && c <= 0xef) { n = 2; min = 0x800; cp = c & 0x0f; }
    else if (c >= 0xf0 && c <= 0xf4) { n = 3; min = 0x10000; cp = c & 0x07; }
    else return i;
    if (i + n >= end) return i; // the sequence runs past the string
    for (let k = 1; k <= n; k++) {
      const d = b[i + k];
      if ((d & 0xc0) !== 0x80) return i;
      cp = (cp << 6) | (d & 0x3f);
    }
    if (cp < min || cp > 0x10ffff || (cp >= 0xd800 && cp <= 0xdfff)) return i;
    i += n + 1;
  }
  return -1;
}

function compareBytes(a: Uint8Array, b: Uint8Array): number {
  const n = Math.min(a.length, b.length);
  for (let i = 0; i < n; i++) if (a[i] !== b[i]) return a[i] - b[i];
  return a.length - b.length;
}

const decoder = new TextDecoder("utf-8");

/** Parses the decoded metadata section; `base` is its file offset. */
export function parseMetadata(d: Uint8Array, base: number, maxEntries: number): MetadataEntry[] {
  check(d.length >= 8, "metadata", "META-001", "the metadata section is shorter than its 8-byte header", base);
  const count = u32(d, 0);
  check(count <= maxEntries, "limit_exceeded", "LIM-001", `metadata entry_count ${count} is above the limit ${maxEntries}`, base);
  // Every entry takes at least 9 bytes (8 of lengths, a non-empty key).
  check(count * 9 <= d.length - 8, "metadata", "META-001", `entry_count ${count} does not fit the section`, base);
  check(u32(d, 4) === 0, "metadata", "META-006", "the reserved field is not zero", base + 4);
  const entries: MetadataEntry[] = [];
  let p = 8;
  let previous: Uint8Array | null = null;
  for (let i = 0; i < count; i++) {
    check(p + 8 <= d.length, "metadata", "META-001", "an entry runs past the section", base + p);
    const keyLength = u32(d, p);
    const valueLength = u32(d, p + 4);
    check(p + 8 + keyLength + valueLength <= d.length, "metadata", "META-001", "an entry runs past the section", base + p);
    const keyStart = p + 8;
    const valueStart = keyStart + keyLength;
    check(keyLength >= 1 && keyLength <= MAX_KEY_LENGTH, "metadata", "META-002", "a key is empty or longer than 1024 bytes", base + p);
    check(valueLength <= MAX_VALUE_LENGTH, "metadata", "META-002", "a value is longer than 2^24 bytes", base + p + 4);
    const keyBytes = d.subarray(keyStart, valueStart);
    check(keyBytes.indexOf(0) < 0, "metadata", "META-002", "a key contains NUL", base + keyStart);
    const badKey = invalidUtf8(d, keyStart, valueStart);
    check(badKey < 0, "metadata", "META-002", "a key is not valid UTF-8", base + badKey);
    const badValue = invalidUtf8(d, valueStart, valueStart + valueLength);
    check(badValue < 0, "metadata", "META-002", "a value is not valid UTF-8", base + badValue);
    if (previous) check(compareBytes(previous, keyBytes) < 0, "metadata", "META-003", "keys are not in strictly increasing bytewise order", base + keyStart);
    previous = keyBytes;
    entries.push({ key: decoder.decode(keyBytes), keyBytes, value: d.subarray(valueStart, valueStart + valueLength) });
    p = valueStart + valueLength;
  }
  check(p === d.length, "metadata", "META-001", "bytes after the last entry", base + p);
  return entries;
}
