/* On-disk constants of spec/svdag-format.md, version 1.0-draft. Offsets are
 * from the start of the record they belong to. The spec is normative; this
 * file mirrors it (tests/spec/check_format_constants.py checks them against the spec tables). */
#ifndef SVDAG_FORMAT_H
#define SVDAG_FORMAT_H

#include <stdint.h>

#define SVDAG_IDENTIFIER "\x89SVDAG\r\n\x1a\n"
#define SVDAG_IDENTIFIER_SIZE 10

/* Header, 64 bytes (spec section 3). */
#define SVDAG_HEADER_SIZE 64
#define SVDAG_HDR_VERSION_MAJOR 10
#define SVDAG_HDR_VERSION_MINOR 12
#define SVDAG_HDR_HEADER_SIZE 14
#define SVDAG_HDR_FILE_SIZE 16
#define SVDAG_HDR_DIRECTORY_OFFSET 24
#define SVDAG_HDR_SECTION_COUNT 32
#define SVDAG_HDR_ENTRY_SIZE 36
#define SVDAG_HDR_REQUIRED_FEATURES 40
#define SVDAG_HDR_DIRECTORY_CHECKSUM 48
#define SVDAG_HDR_HEADER_CHECKSUM 56

/* Required feature bits (spec 3.2). */
#define SVDAG_FEATURE_GEOMETRY (1ull << 0)
#define SVDAG_FEATURE_PER_POINTER_COUNTERS (1ull << 1)
#define SVDAG_FEATURE_LOD_ATTRIBUTES (1ull << 2)
#define SVDAG_FEATURE_ZSTD (1ull << 3)
#define SVDAG_FEATURE_PARTS (1ull << 4)
#define SVDAG_FEATURES_KNOWN 0x1Full

/* Directory entry, 48 bytes (spec section 4). */
#define SVDAG_DIR_ENTRY_SIZE 48
#define SVDAG_DIR_TYPE 0
#define SVDAG_DIR_FLAGS 4
#define SVDAG_DIR_OFFSET 8
#define SVDAG_DIR_STORED_LENGTH 16
#define SVDAG_DIR_DECODED_LENGTH 24
#define SVDAG_DIR_CODEC 32
#define SVDAG_DIR_PARAM 36
#define SVDAG_DIR_CHECKSUM 40
#define SVDAG_SECTION_FLAG_REQUIRED 1u
#define SVDAG_SECTION_ALIGNMENT 64

/* Section types (spec 4.1). */
#define SVDAG_SECTION_METADATA 0x0001u
#define SVDAG_SECTION_GEOMETRY_INFO 0x0010u
#define SVDAG_SECTION_GEOMETRY_LEVEL 0x0011u
#define SVDAG_SECTION_PART_TABLE 0x0012u
#define SVDAG_SECTION_ATTRIBUTE_RAW 0x0020u
#define SVDAG_SECTION_COLOR_LEGACY_IB 0x0030u
#define SVDAG_SECTION_COLOR_FIXED_IA 0x0031u
#define SVDAG_SECTION_COLOR_NATIVE 0x0032u
#define SVDAG_SECTION_CHUNK_INDEX 0x0038u

/* Geometry-info section, 64 bytes (spec 6). */
#define SVDAG_GEOMETRY_INFO_SIZE 64
#define SVDAG_GI_DEPTH 0
#define SVDAG_GI_LEVEL_COUNT 4
#define SVDAG_GI_COUNTER_MODE 8
#define SVDAG_GI_ATTRIBUTE_MODE 12
#define SVDAG_GI_VOXEL_COUNT 16
#define SVDAG_GI_ATTRIBUTE_COUNT 24
#define SVDAG_GI_ORIGIN 32
#define SVDAG_GI_PART_COUNT 44
#define SVDAG_GI_RESERVED 48
#define SVDAG_MIN_DEPTH 2
#define SVDAG_MAX_DEPTH 21

/* Geometry-level section (spec 7). */
#define SVDAG_LEVEL_HEADER_SIZE 16
#define SVDAG_OVERFLOW_ENTRY_SIZE 16
#define SVDAG_NODE_COUNTER_ESCAPE 0xFFFFFFu
#define SVDAG_POINTER_COUNTER_ESCAPE 0xFFFFFFFFu

/* Part table (spec 8). */
#define SVDAG_PART_TABLE_HEADER_SIZE 8
#define SVDAG_PART_ENTRY_SIZE 40
#define SVDAG_PART_ROOT_LEVEL 0
#define SVDAG_PART_ROOT 4
#define SVDAG_PART_VOXEL_COUNT 8
#define SVDAG_PART_ATTRIBUTE_BASE 16
#define SVDAG_PART_ATTRIBUTE_COUNT 24
#define SVDAG_PART_FLAGS 32
#define SVDAG_PART_EMPTY_ROOT 0xFFFFFFFFu

/* Raw attribute stream (spec 9). */
#define SVDAG_RAW_HEADER_SIZE 32
#define SVDAG_RAW_MAX_CHANNELS 16

/* Coded attribute stream header, 32 bytes (spec 9.2). */
#define SVDAG_CSTR_HEADER_SIZE 32
#define SVDAG_CSTR_CHANNEL_COUNT 0
#define SVDAG_CSTR_CHANNEL_TYPE 4
#define SVDAG_CSTR_SEMANTIC 8
#define SVDAG_CSTR_CHUNK_COUNT 12
#define SVDAG_CSTR_ELEMENT_COUNT 16
#define SVDAG_CSTR_RESERVED 24

/* Chunk index (spec 9.3): 16-byte header, 56-byte entries. */
#define SVDAG_CHUNK_INDEX_HEADER_SIZE 16
#define SVDAG_CHUNK_ENTRY_SIZE 56
#define SVDAG_CHUNK_FIRST_ELEMENT 0
#define SVDAG_CHUNK_ELEMENT_COUNT 8
#define SVDAG_CHUNK_OFFSET 16
#define SVDAG_CHUNK_STORED_LENGTH 24
#define SVDAG_CHUNK_DECODED_LENGTH 32
#define SVDAG_CHUNK_CODEC 40
#define SVDAG_CHUNK_CHECKSUM 48

/* legacy-ib chunk payload (spec 9.4). */
#define SVDAG_LEGACY_PAYLOAD_HEADER_SIZE 24
#define SVDAG_LEGACY_MACRO_ENTRY_SIZE 16
#define SVDAG_LEGACY_MACRO_SIZE 16384u
#define SVDAG_LEGACY_BPW0_SENTINEL 0xFFFFu

/* fixed-ia chunk payload (spec 9.5). */
#define SVDAG_FIXED_PAYLOAD_HEADER_SIZE 16
#define SVDAG_FIXED_MAX_BPW 8u

/* Metadata (spec 5). */
#define SVDAG_META_HEADER_SIZE 8
#define SVDAG_META_MAX_KEY 1024u
#define SVDAG_META_MAX_VALUE (1u << 24)

#endif
