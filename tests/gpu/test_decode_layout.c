/* The record offsets and constants that shaders/svdag_decode.h uses are
 * those of libsvdag/src/format.h (which tests/spec checks against the
 * spec's tables), so the GLSL decoders read the same layout as the C
 * reference. */
#include "format.h"
#include "svdag_decode.h"
#include "svdag_testing.h"

#define SAME(dec, c)                                                                               \
    do {                                                                                           \
        if ((unsigned long long)(dec) != (unsigned long long)(c)) {                                \
            fprintf(stderr, "%s = %llu but format.h %s = %llu\n", #dec, (unsigned long long)(dec), \
                    #c, (unsigned long long)(c));                                                  \
            test_failures++;                                                                       \
        }                                                                                          \
        checked++;                                                                                 \
    } while (0)

static int checked;

static void decode_header_offsets_match_format_h(void) {
    uint32_t word0 = (uint32_t)(unsigned char)SVDAG_IDENTIFIER[0] |
                     (uint32_t)(unsigned char)SVDAG_IDENTIFIER[1] << 8 |
                     (uint32_t)(unsigned char)SVDAG_IDENTIFIER[2] << 16 |
                     (uint32_t)(unsigned char)SVDAG_IDENTIFIER[3] << 24;
    SAME(SVDAG_DEC_IDENTIFIER_WORD0, word0);
    SAME(SVDAG_DEC_HDR_VERSION_MAJOR, SVDAG_HDR_VERSION_MAJOR);
    SAME(SVDAG_DEC_HDR_SECTION_COUNT, SVDAG_HDR_SECTION_COUNT);
    SAME(SVDAG_DEC_HDR_DIRECTORY_OFFSET, SVDAG_HDR_DIRECTORY_OFFSET);
    SAME(SVDAG_DEC_DIR_ENTRY_SIZE, SVDAG_DIR_ENTRY_SIZE);
    SAME(SVDAG_DEC_DIR_TYPE, SVDAG_DIR_TYPE);
    SAME(SVDAG_DEC_DIR_OFFSET, SVDAG_DIR_OFFSET);
    SAME(SVDAG_DEC_DIR_DECODED_LENGTH, SVDAG_DIR_DECODED_LENGTH);
    SAME(SVDAG_DEC_DIR_CODEC, SVDAG_DIR_CODEC);
    SAME(SVDAG_DEC_DIR_PARAM, SVDAG_DIR_PARAM);
    SAME(SVDAG_DEC_SECTION_GEOMETRY_INFO, SVDAG_SECTION_GEOMETRY_INFO);
    SAME(SVDAG_DEC_SECTION_GEOMETRY_LEVEL, SVDAG_SECTION_GEOMETRY_LEVEL);
    SAME(SVDAG_DEC_SECTION_PART_TABLE, SVDAG_SECTION_PART_TABLE);
    SAME(SVDAG_DEC_SECTION_ATTRIBUTE_RAW, SVDAG_SECTION_ATTRIBUTE_RAW);
    SAME(SVDAG_DEC_GI_DEPTH, SVDAG_GI_DEPTH);
    SAME(SVDAG_DEC_GI_LEVEL_COUNT, SVDAG_GI_LEVEL_COUNT);
    SAME(SVDAG_DEC_GI_COUNTER_MODE, SVDAG_GI_COUNTER_MODE);
    SAME(SVDAG_DEC_GI_ATTRIBUTE_MODE, SVDAG_GI_ATTRIBUTE_MODE);
    SAME(SVDAG_DEC_GI_PART_COUNT, SVDAG_GI_PART_COUNT);
    SAME(SVDAG_DEC_LEVEL_HEADER_SIZE, SVDAG_LEVEL_HEADER_SIZE);
    SAME(SVDAG_DEC_OVERFLOW_ENTRY_SIZE, SVDAG_OVERFLOW_ENTRY_SIZE);
    SAME(SVDAG_DEC_NODE_COUNTER_ESCAPE, SVDAG_NODE_COUNTER_ESCAPE);
    SAME(SVDAG_DEC_POINTER_COUNTER_ESCAPE, SVDAG_POINTER_COUNTER_ESCAPE);
    SAME(SVDAG_DEC_PART_TABLE_HEADER_SIZE, SVDAG_PART_TABLE_HEADER_SIZE);
    SAME(SVDAG_DEC_PART_ENTRY_SIZE, SVDAG_PART_ENTRY_SIZE);
    SAME(SVDAG_DEC_PART_ROOT_LEVEL, SVDAG_PART_ROOT_LEVEL);
    SAME(SVDAG_DEC_PART_ROOT, SVDAG_PART_ROOT);
    SAME(SVDAG_DEC_PART_VOXEL_COUNT, SVDAG_PART_VOXEL_COUNT);
    SAME(SVDAG_DEC_PART_ATTRIBUTE_BASE, SVDAG_PART_ATTRIBUTE_BASE);
    SAME(SVDAG_DEC_PART_ATTRIBUTE_COUNT, SVDAG_PART_ATTRIBUTE_COUNT);
    SAME(SVDAG_DEC_PART_EMPTY_ROOT, SVDAG_PART_EMPTY_ROOT);
    SAME(SVDAG_DEC_RAW_HEADER_SIZE, SVDAG_RAW_HEADER_SIZE);
    SAME(SVDAG_DEC_MAX_DEPTH, SVDAG_MAX_DEPTH);
    SAME(SVDAG_DEC_MAX_LEVELS, SVDAG_MAX_DEPTH - 1);
    SAME(SVDAG_DEC_COUNTERS_PER_NODE, SVDAG_COUNTERS_PER_NODE);
    SAME(SVDAG_DEC_COUNTERS_PER_POINTER, SVDAG_COUNTERS_PER_POINTER);
    SAME(SVDAG_DEC_COUNTERS_NONE, SVDAG_COUNTERS_NONE);
    SAME(SVDAG_DEC_ATTRIBUTES_LEAF, SVDAG_ATTRIBUTES_LEAF);
    SAME(SVDAG_DEC_ATTRIBUTES_LOD, SVDAG_ATTRIBUTES_LOD);
    SAME(SVDAG_DEC_SECTION_COLOR_LEGACY_IB, SVDAG_SECTION_COLOR_LEGACY_IB);
    SAME(SVDAG_DEC_SECTION_COLOR_FIXED_IA, SVDAG_SECTION_COLOR_FIXED_IA);
    SAME(SVDAG_DEC_SECTION_COLOR_NATIVE, SVDAG_SECTION_COLOR_NATIVE);
    SAME(SVDAG_DEC_SECTION_CHUNK_INDEX, SVDAG_SECTION_CHUNK_INDEX);
    SAME(SVDAG_DEC_CSTR_HEADER_SIZE, SVDAG_CSTR_HEADER_SIZE);
    SAME(SVDAG_DEC_CSTR_CHANNEL_COUNT, SVDAG_CSTR_CHANNEL_COUNT);
    SAME(SVDAG_DEC_CSTR_CHUNK_COUNT, SVDAG_CSTR_CHUNK_COUNT);
    SAME(SVDAG_DEC_CSTR_ELEMENT_COUNT, SVDAG_CSTR_ELEMENT_COUNT);
    SAME(SVDAG_DEC_CHUNK_INDEX_HEADER_SIZE, SVDAG_CHUNK_INDEX_HEADER_SIZE);
    SAME(SVDAG_DEC_CHUNK_ENTRY_SIZE, SVDAG_CHUNK_ENTRY_SIZE);
    SAME(SVDAG_DEC_CHUNK_FIRST_ELEMENT, SVDAG_CHUNK_FIRST_ELEMENT);
    SAME(SVDAG_DEC_CHUNK_ELEMENT_COUNT, SVDAG_CHUNK_ELEMENT_COUNT);
    SAME(SVDAG_DEC_CHUNK_OFFSET, SVDAG_CHUNK_OFFSET);
    SAME(SVDAG_DEC_CHUNK_CODEC, SVDAG_CHUNK_CODEC);
    SAME(SVDAG_DEC_LEGACY_PAYLOAD_HEADER_SIZE, SVDAG_LEGACY_PAYLOAD_HEADER_SIZE);
    SAME(SVDAG_DEC_LEGACY_MACRO_ENTRY_SIZE, SVDAG_LEGACY_MACRO_ENTRY_SIZE);
    SAME(SVDAG_DEC_LEGACY_MACRO_SIZE, SVDAG_LEGACY_MACRO_SIZE);
    SAME(SVDAG_DEC_LEGACY_BPW0_SENTINEL, SVDAG_LEGACY_BPW0_SENTINEL);
    SAME(SVDAG_DEC_FIXED_PAYLOAD_HEADER_SIZE, SVDAG_FIXED_PAYLOAD_HEADER_SIZE);
    /* The native payload's are in the spec's tables (9.6) only. */
    SAME(SVDAG_DEC_NATIVE_PAYLOAD_HEADER_SIZE, 32);
    SAME(SVDAG_DEC_NATIVE_PAGE_ENTRY_SIZE, 16);
    /* Raw header fields are not in format.h: they follow spec section 9's
     * table, field by field (channel_count, channel_type, semantic, reserved,
     * element_count). */
    SAME(SVDAG_DEC_RAW_CHANNEL_COUNT, 0);
    SAME(SVDAG_DEC_RAW_CHANNEL_TYPE, 4);
    SAME(SVDAG_DEC_RAW_SEMANTIC, 8);
    SAME(SVDAG_DEC_RAW_ELEMENT_COUNT, 16);
    printf("     %d constants agree\n", checked);
}

int main(int argc, char **argv) {
    static const test_case tests[] = {
        {"decode_header_offsets_match_format_h", decode_header_offsets_match_format_h},
    };
    return test_main(argc, argv, tests, sizeof tests / sizeof *tests);
}
