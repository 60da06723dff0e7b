// Fixed values of the format (spec sections 3, 4.1, 7 and appendix A).

export const IDENTIFIER = [0x89, 0x53, 0x56, 0x44, 0x41, 0x47, 0x0d, 0x0a, 0x1a, 0x0a];
export const HEADER_SIZE = 64;
export const DIRECTORY_OFFSET = 64;
export const DIRECTORY_ENTRY_SIZE = 48;
export const SECTION_ALIGNMENT = 64;
export const VERSION_MAJOR = 1;
export const VERSION_MINOR = 0;

export const SectionType = {
  metadata: 0x0001,
  geometryInfo: 0x0010,
  geometryLevel: 0x0011,
  partTable: 0x0012,
  attributeRaw: 0x0020,
  colorLegacyIb: 0x0030,
  colorFixedIa: 0x0031,
  colorNative: 0x0032,
  chunkIndex: 0x0038,
  geometryCoded: 0x0050,
} as const;

export const FLAG_REQUIRED = 1;

export const Codec = { none: 0, zstd: 1 } as const;

export const Feature = {
  geometry: 1,
  perPointer: 2,
  lod: 4,
  zstd: 8,
  parts: 16,
  codedGeometry: 32,
} as const;
/** Feature bits this reader implements (all of version 1.0). */
export const KNOWN_FEATURES = 0x3f;

export const CounterMode = { perNode: 0, perPointer: 1, none: 2 } as const;
export const AttributeMode = { leaf: 0, lod: 1 } as const;

export const MIN_DEPTH = 2;
export const MAX_DEPTH = 21;
export const NODE_ESCAPE = 0xffffff;
export const POINTER_ESCAPE = 0xffffffff;
export const EMPTY_ROOT = 0xffffffff;

export const MAX_KEY_LENGTH = 1024;
export const MAX_VALUE_LENGTH = 1 << 24;
export const MAX_CHANNELS = 16;

/** The stream section types and their codec names (PROTOCOL.md 3). */
export const STREAM_CODECS: Record<number, StreamCodec> = {
  [SectionType.attributeRaw]: "raw",
  [SectionType.colorLegacyIb]: "legacy-ib",
  [SectionType.colorFixedIa]: "fixed-ia",
  [SectionType.colorNative]: "native",
};
export type StreamCodec = "raw" | "legacy-ib" | "fixed-ia" | "native";

export function isStreamType(type: number): boolean {
  return type in STREAM_CODECS;
}

export function isCodedStreamType(type: number): boolean {
  return type === SectionType.colorLegacyIb || type === SectionType.colorFixedIa || type === SectionType.colorNative;
}

/** Section types this version defines, with whether their `required` flag
 * is set ([DIR-007]). */
export const KNOWN_TYPES: Record<number, boolean> = {
  [SectionType.metadata]: false,
  [SectionType.geometryInfo]: true,
  [SectionType.geometryLevel]: true,
  [SectionType.partTable]: true,
  [SectionType.attributeRaw]: false,
  [SectionType.colorLegacyIb]: false,
  [SectionType.colorFixedIa]: false,
  [SectionType.colorNative]: false,
  [SectionType.chunkIndex]: false,
  [SectionType.geometryCoded]: true,
};
