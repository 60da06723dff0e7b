// Caller limits ([LIM-001], [LIM-003]); defaults are the reference's.

export interface ReadLimits {
  /** Largest file_size accepted (default 1 TiB). */
  maxFileSize?: number;
  /** Largest decoded_length of one section or chunk (default 16 GiB). */
  maxDecodedSection?: number;
  /** Most decoded bytes held at once: decompressed sections and chunks and
   * the streaming reader's copy of the input (default 64 GiB). */
  maxTotalMemory?: number;
  /** Deepest grid accepted (default 21, the format's maximum). */
  maxDepth?: number;
  /** Most directory entries (default 4096). */
  maxSections?: number;
  /** Most parts (default 65536). */
  maxParts?: number;
  /** Most metadata entries (default 65536). */
  maxMetadataEntries?: number;
}

export type ResolvedLimits = Required<ReadLimits>;

export const DEFAULT_LIMITS: ResolvedLimits = {
  maxFileSize: 2 ** 40,
  maxDecodedSection: 16 * 2 ** 30,
  maxTotalMemory: 64 * 2 ** 30,
  maxDepth: 21,
  maxSections: 4096,
  maxParts: 65536,
  maxMetadataEntries: 65536,
};

export function resolveLimits(limits: ReadLimits | undefined): ResolvedLimits {
  const out = { ...DEFAULT_LIMITS };
  if (limits) {
    for (const key of Object.keys(DEFAULT_LIMITS) as (keyof ResolvedLimits)[]) {
      const value = limits[key];
      if (value !== undefined) out[key] = value;
    }
  }
  return out;
}
