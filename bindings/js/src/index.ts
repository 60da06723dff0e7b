// svdag: reader, validator and streaming decoder of .svdag files.

export { SvdagReader } from "./reader.js";
export type { OpenOptions } from "./reader.js";
export { SvdagError, NotAvailableError } from "./errors.js";
export type { ErrorClass } from "./errors.js";
export type { ReadLimits } from "./limits.js";
export { DEFAULT_LIMITS } from "./limits.js";
export type { GeometryInfo, PartEntry, Level } from "./geometry.js";
export type { DirectoryEntry, Header } from "./container.js";
export type { MetadataEntry } from "./metadata.js";
export type { NodeRef } from "./traversal.js";
export { RawStream, CodedStream } from "./streams.js";
export type { AttributeStream, StreamInfo, ChunkEntry, ChannelType, Semantic } from "./streams.js";
export type { StreamCodec } from "./format.js";
export { SectionType, CounterMode, AttributeMode } from "./format.js";
export { xxh64 } from "./xxh64.js";
export { RangeReader } from "./range.js";
export type { RangeProgress } from "./range.js";
export { MemorySource, FetchRangeSource } from "./source.js";
export type { ByteSource, RangeRequest, FetchSourceOptions } from "./source.js";
