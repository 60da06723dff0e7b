/* Ties spec/svdag-format.md to the reference: the worked example of section
 * 13 is rebuilt through the public API and compared byte for byte with the
 * dump in the spec, re-derived field by field from the spec's own rules
 * (with an independent XXH64), read back and streamed; the attribute-index
 * example of section 7.4 is rebuilt in every counter and attribute mode. */
#include "spec_text.h"
#include "svdag_testing.h"
#include "worked_example.h"

#define XXH_INLINE_ALL
#include <xxhash.h>

#ifndef SVDAG_SPEC_PATH
#error "SVDAG_SPEC_PATH must name spec/svdag-format.md"
#endif

static char *spec_text;

static const char *spec(void) {
    if (!spec_text) spec_text = spec_read_text(SVDAG_SPEC_PATH, NULL);
    if (!spec_text) {
        fprintf(stderr, "cannot read %s\n", SVDAG_SPEC_PATH);
        exit(1);
    }
    return spec_text;
}

static uint8_t *spec_example(size_t *out_size) {
    char error[256];
    uint8_t *bytes = spec_parse_hex_block(spec(), out_size, error, sizeof error);
    if (!bytes) fprintf(stderr, "%s: %s\n", SVDAG_SPEC_PATH, error);
    return bytes;
}

static uint16_t le16(const uint8_t *p) { return (uint16_t)(p[0] | p[1] << 8); }
static uint32_t le32(const uint8_t *p) { return (uint32_t)le16(p) | (uint32_t)le16(p + 2) << 16; }
static uint64_t le64(const uint8_t *p) { return (uint64_t)le32(p) | (uint64_t)le32(p + 4) << 32; }

static void worked_example_matches_spec_bytes(void) {
    size_t spec_size = 0, built_size = 0;
    uint8_t *expected = spec_example(&spec_size);
    void *built = NULL;
    CHECK(expected != NULL);
    CHECK_RESULT(worked_example_build(&built, &built_size), SVDAG_OK);
    if (!expected || !built) goto done;
    CHECK_EQ_U64(built_size, spec_size);
    const uint8_t *b = built;
    size_t n = built_size < spec_size ? built_size : spec_size;
    for (size_t i = 0; i < n; i++) {
        if (b[i] != expected[i]) {
            fprintf(stderr, "first difference at offset 0x%04zx: writer 0x%02x, spec 0x%02x\n", i,
                    b[i], expected[i]);
            test_failures++;
            break;
        }
    }
done:
    svdag_buffer_free(NULL, built, built_size);
    free(expected);
}

/* Checks the container rules of sections 2-4 on the spec's bytes with an
 * XXH64 that is not the library's, so a library that agreed with itself on
 * a wrong seed or range would still fail here. */
static void worked_example_satisfies_container_rules(void) {
    size_t size = 0;
    uint8_t *f = spec_example(&size);
    CHECK(f != NULL);
    if (!f || size < 64) {
        free(f);
        return;
    }
    CHECK(memcmp(f, "\x89SVDAG\r\n\x1a\n", 10) == 0);
    CHECK_EQ_U64(le16(f + 10), 1);
    CHECK_EQ_U64(le16(f + 14), 64);
    CHECK_EQ_U64(le64(f + 16), size);
    CHECK_EQ_U64(le64(f + 24), 64);
    CHECK_EQ_U64(le32(f + 36), 48);
    CHECK_EQ_U64(le64(f + 56), XXH64(f, 56, 0));
    uint32_t count = le32(f + 32);
    uint64_t end = 64 + 48ull * count;
    CHECK(end <= size);
    if (end > size) {
        free(f);
        return;
    }
    CHECK_EQ_U64(le64(f + 48), XXH64(f + 64, 48ull * count, 0));
    for (uint32_t i = 0; i < count; i++) {
        const uint8_t *e = f + 64 + 48 * i;
        uint64_t offset = le64(e + 8), stored = le64(e + 16);
        CHECK(offset % 64 == 0);
        /* [CONT-009]: canonical placement, which the dump follows. */
        CHECK_EQ_U64(offset, (end + 63) / 64 * 64);
        CHECK(offset + stored <= size);
        if (offset + stored > size) break;
        for (uint64_t k = end; k < offset; k++) CHECK(f[k] == 0);
        CHECK_EQ_U64(le64(e + 24), stored);
        CHECK_EQ_U64(le64(e + 40), XXH64(f + offset, stored, 0));
        end = offset + stored;
    }
    CHECK_EQ_U64(end, size); /* [CONT-008] */
    free(f);
}

/* Decodes the input column of the xxh64-vectors table: "(empty)",
 * "ASCII `text`", or hexadecimal bytes between backticks. */
static size_t vector_input(const char *cell, uint8_t *out, size_t max) {
    if (strcmp(cell, "(empty)") == 0) return 0;
    const char *open = strchr(cell, '`'), *close = open ? strchr(open + 1, '`') : NULL;
    if (!close) return (size_t)-1;
    size_t n = 0;
    if (strncmp(cell, "ASCII", 5) == 0) {
        for (const char *p = open + 1; p < close && n < max; p++) out[n++] = (uint8_t)*p;
        return n;
    }
    for (const char *p = open + 1; p < close && n < max;) {
        unsigned value;
        int used;
        if (sscanf(p, "%2x%n", &value, &used) != 1) return (size_t)-1;
        out[n++] = (uint8_t)value;
        p += used;
        while (p < close && *p == ' ') p++;
    }
    return n;
}

static void checksum_test_vectors_hold(void) {
    spec_table t;
    CHECK(spec_find_table(spec(), "xxh64-vectors", &t) == 0);
    CHECK(t.row_count >= 3);
    for (size_t r = 0; r < t.row_count; r++) {
        char **row = t.cells[r];
        uint8_t input[64];
        size_t n = row[0] ? vector_input(row[0], input, sizeof input) : (size_t)-1;
        CHECK(n != (size_t)-1);
        if (n == (size_t)-1 || !row[1] || !row[2]) continue;
        CHECK_EQ_U64(strtoull(row[1], NULL, 10), n);
        const char *hex = strstr(row[2], "0x");
        CHECK(hex != NULL);
        if (hex) CHECK_EQ_U64(XXH64(input, n, 0), strtoull(hex, NULL, 16));
    }
    spec_table_free(&t);
}

static void worked_example_reads_back_as_annotated(void) {
    size_t size = 0;
    uint8_t *f = spec_example(&size);
    svdag_reader *r = NULL;
    svdag_error e;
    CHECK(f != NULL);
    if (!f) return;
    CHECK_RESULT(svdag_reader_open_memory(f, size, NULL, &r, &e), SVDAG_OK);
    if (!r) {
        fprintf(stderr, "open: [%s] %s\n", e.rule, e.message);
        free(f);
        return;
    }
    svdag_info info = {.struct_size = sizeof info};
    CHECK_RESULT(svdag_reader_info(r, &info), SVDAG_OK);
    CHECK_EQ_U64(info.file_size, 745);
    CHECK_EQ_U64(info.depth, WORKED_EXAMPLE_DEPTH);
    CHECK_EQ_U64(info.level_count, 2);
    CHECK_EQ_U64(info.counters, SVDAG_COUNTERS_PER_NODE);
    CHECK_EQ_U64(info.attribute_mode, SVDAG_ATTRIBUTES_LEAF);
    CHECK_EQ_U64(info.voxel_count, WORKED_EXAMPLE_VOXELS);
    CHECK_EQ_U64(info.attribute_count, WORKED_EXAMPLE_VOXELS);
    CHECK_EQ_U64(info.part_count, 1);
    CHECK_EQ_U64(info.section_count, 6);
    CHECK_EQ_U64(info.attribute_stream_count, 1);
    CHECK_EQ_U64(info.required_features, 1);

    const char *value = NULL;
    size_t length = 0;
    CHECK_RESULT(svdag_reader_metadata_get(r, "svdag.generator", &value, &length), SVDAG_OK);
    CHECK(value && length == 12 && memcmp(value, "spec example", 12) == 0);

    svdag_level_info level = {.struct_size = sizeof level};
    CHECK_RESULT(svdag_reader_level(r, 0, &level), SVDAG_OK);
    CHECK_EQ_U64(level.node_count, 1);
    CHECK_EQ_U64(level.word_count, 4);
    CHECK_RESULT(svdag_reader_level(r, 1, &level), SVDAG_OK);
    CHECK_EQ_U64(level.node_count, 2); /* bricks 0 and 1 share leaf 0 */

    svdag_node_ref root;
    CHECK_RESULT(svdag_reader_node_at(r, 0, 5, 6, 7, 0, &root), SVDAG_OK);
    CHECK_EQ_U64(root.child_mask, 0x83);
    CHECK_EQ_U64(root.attribute_count, 3);
    svdag_node_ref brick;
    CHECK_RESULT(svdag_reader_node_at(r, 0, 5, 6, 7, 1, &brick), SVDAG_OK);
    CHECK_EQ_U64(brick.file_level, 1);
    CHECK_EQ_U64(brick.offset, 1);
    CHECK_EQ_U64(brick.attribute_index, 2);
    CHECK_EQ_U64(brick.attribute_count, 1);
    CHECK_RESULT(svdag_reader_node_at(r, 0, 4, 0, 0, 1, &brick), SVDAG_OK);
    CHECK_EQ_U64(brick.offset, 0);
    CHECK_EQ_U64(brick.attribute_index, 1);

    for (uint64_t i = 0; i < WORKED_EXAMPLE_VOXELS; i++) {
        const uint32_t *p = worked_example_xyz[i];
        uint64_t index = UINT64_MAX;
        CHECK_RESULT(svdag_reader_attribute_index(r, 0, p[0], p[1], p[2], &index), SVDAG_OK);
        CHECK_EQ_U64(index, i);
        uint8_t rgb[3] = {0};
        CHECK_RESULT(svdag_reader_attribute(r, 0, index, rgb, sizeof rgb), SVDAG_OK);
        CHECK(memcmp(rgb, worked_example_rgb[i], 3) == 0);
    }
    uint8_t found = 1;
    CHECK_RESULT(svdag_reader_contains(r, 0, 1, 0, 0, &found), SVDAG_OK);
    CHECK(found == 0);
    uint8_t rgb[3];
    CHECK_RESULT(svdag_reader_attribute(r, 0, 3, rgb, sizeof rgb), SVDAG_ERR_OUT_OF_BOUNDS);
    svdag_reader_close(r);
    free(f);
}

/* Section 2 claims every byte is covered by a checksum, a zero-padding check
 * or the file size, so no single changed byte can pass unnoticed. */
static void every_single_byte_corruption_is_detected(void) {
    size_t size = 0;
    uint8_t *f = spec_example(&size);
    CHECK(f != NULL);
    if (!f) return;
    size_t undetected = 0;
    for (size_t i = 0; i < size; i++) {
        static const uint8_t flips[] = {0x01, 0x80, 0xFF};
        for (size_t k = 0; k < sizeof flips; k++) {
            f[i] ^= flips[k];
            svdag_reader *r = NULL;
            if (svdag_reader_open_memory(f, size, NULL, &r, NULL) == SVDAG_OK) {
                if (undetected++ < 8)
                    fprintf(stderr, "byte 0x%04zx ^ 0x%02x went unnoticed\n", i, flips[k]);
                svdag_reader_close(r);
            }
            f[i] ^= flips[k];
        }
    }
    CHECK_EQ_U64(undetected, 0);
    /* Every proper prefix is a truncated file [CONT-007], [STRM-003]. */
    for (size_t n = 0; n < size; n++) {
        svdag_reader *r = NULL;
        svdag_result res = svdag_reader_open_memory(f, n, NULL, &r, NULL);
        if (res != SVDAG_ERR_TRUNCATED) {
            fprintf(stderr, "prefix of %zu bytes: %s\n", n, svdag_result_string(res));
            test_failures++;
            svdag_reader_close(r);
            break;
        }
    }
    free(f);
}

/* The offsets in the streaming paragraph of section 13: the first byte
 * count at which each part of the reader becomes available. */
static void worked_example_streams_as_annotated(void) {
    size_t size = 0;
    uint8_t *f = spec_example(&size);
    svdag_reader *r = NULL;
    CHECK(f != NULL);
    if (!f) return;
    CHECK_RESULT(svdag_reader_open_prefix(NULL, &r), SVDAG_OK);
    if (!r) {
        free(f);
        return;
    }
    size_t metadata_at = 0, info_at = 0, part_at = 0, level1_at = 0, level2_at = 0, stream_at = 0,
           complete_at = 0;
    for (size_t i = 0; i < size; i++) {
        svdag_error e;
        svdag_result res = svdag_reader_append(r, f + i, 1, &e);
        if (res) {
            fprintf(stderr, "append byte 0x%zx: [%s] %s\n", i, e.rule, e.message);
            test_failures++;
            break;
        }
        size_t received = i + 1;
        svdag_info info = {.struct_size = sizeof info};
        svdag_part_info part = {.struct_size = sizeof part};
        svdag_attribute_stream_info stream = {.struct_size = sizeof stream};
        uint32_t metadata_count = 0;
        if (!metadata_at && svdag_reader_metadata_count(r, &metadata_count) == SVDAG_OK &&
            metadata_count > 0)
            metadata_at = received;
        if (!info_at && svdag_reader_info(r, &info) == SVDAG_OK) info_at = received;
        if (!part_at && svdag_reader_part(r, 0, &part) == SVDAG_OK) part_at = received;
        if (!level1_at && svdag_reader_available_levels(r) >= 1) {
            level1_at = received;
            /* Level 0 alone: node queries there, nothing deeper. */
            svdag_node_ref node;
            uint64_t index;
            CHECK_RESULT(svdag_reader_node_at(r, 0, 5, 6, 7, 0, &node), SVDAG_OK);
            CHECK_EQ_U64(node.child_mask, 0x83);
            CHECK_EQ_U64(node.attribute_count, 3);
            CHECK_RESULT(svdag_reader_node_at(r, 0, 5, 6, 7, 1, &node), SVDAG_ERR_NOT_AVAILABLE);
            CHECK_RESULT(svdag_reader_attribute_index(r, 0, 5, 6, 7, &index),
                         SVDAG_ERR_NOT_AVAILABLE);
        }
        if (!level2_at && svdag_reader_available_levels(r) >= 2) level2_at = received;
        if (!stream_at && svdag_reader_attribute_stream(r, 0, &stream) == SVDAG_OK)
            stream_at = received;
        if (!complete_at && svdag_reader_is_complete(r)) complete_at = received;
    }
    CHECK_EQ_U64(metadata_at, 0x1AA + 1);
    CHECK_EQ_U64(info_at, 0x1FF + 1);
    CHECK_EQ_U64(part_at, 0x22F + 1);
    CHECK_EQ_U64(level1_at, 0x25F + 1);
    CHECK_EQ_U64(level2_at, 0x29F + 1);
    CHECK_EQ_U64(stream_at, 0x2E8 + 1);
    CHECK_EQ_U64(complete_at, 0x2E8 + 1);
    uint64_t index = 0;
    CHECK_RESULT(svdag_reader_attribute_index(r, 0, 5, 6, 7, &index), SVDAG_OK);
    CHECK_EQ_U64(index, 2);
    svdag_reader_close(r);
    free(f);
}

/* ---- the attribute-index example of section 7.4 ------------------------ */

#define EXAMPLE_VOXELS 7

/* In leaf-mode index order, with the LOD index of each. */
static const uint32_t example_xyz[EXAMPLE_VOXELS][3] = {
    {0, 0, 0}, {1, 0, 0}, {7, 7, 3}, {4, 4, 4}, {5, 4, 4}, {6, 5, 4}, {5, 6, 7},
};
static const uint64_t example_lod_index[EXAMPLE_VOXELS] = {3, 4, 7, 10, 11, 13, 15};

typedef struct enumeration {
    size_t n;
    int in_order;
    svdag_attribute_mode mode;
} enumeration;

static int check_enumeration(void *user, const uint32_t *xyz, const uint64_t *index, size_t count) {
    enumeration *en = user;
    for (size_t i = 0; i < count; i++, en->n++) {
        if (en->n >= EXAMPLE_VOXELS || !index ||
            memcmp(xyz + 3 * i, example_xyz[en->n], sizeof example_xyz[0]) != 0 ||
            index[i] != (en->mode == SVDAG_ATTRIBUTES_LOD ? example_lod_index[en->n] : en->n))
            en->in_order = 0;
    }
    return 0;
}

static void check_example_mode(svdag_counter_mode counters, svdag_attribute_mode mode) {
    svdag_builder_options o = {.struct_size = sizeof o};
    o.depth = 3;
    o.counters = counters;
    o.attribute_mode = mode;
    size_t size = 0;
    uint8_t *file = test_build_file(&o, &example_xyz[0][0], NULL, EXAMPLE_VOXELS, &size);
    CHECK(file != NULL);
    if (!file) return;
    svdag_reader *r = NULL;
    CHECK_RESULT(svdag_reader_open_memory(file, size, NULL, &r, NULL), SVDAG_OK);
    if (!r) {
        free(file);
        return;
    }
    int lod = mode == SVDAG_ATTRIBUTES_LOD;
    for (int i = 0; i < EXAMPLE_VOXELS; i++) {
        const uint32_t *p = example_xyz[i];
        uint64_t index = UINT64_MAX;
        CHECK_RESULT(svdag_reader_attribute_index(r, 0, p[0], p[1], p[2], &index), SVDAG_OK);
        CHECK_EQ_U64(index, lod ? example_lod_index[i] : (uint64_t)i);
    }
    svdag_node_ref node;
    CHECK_RESULT(svdag_reader_node_at(r, 0, 4, 4, 4, 0, &node), SVDAG_OK);
    CHECK_EQ_U64(node.child_mask, 0x89);
    CHECK_EQ_U64(node.attribute_count, lod ? 16 : 7);
    CHECK_RESULT(svdag_reader_node_at(r, 0, 4, 4, 4, 1, &node), SVDAG_OK); /* brick C */
    CHECK_EQ_U64(node.offset, 2);
    CHECK_EQ_U64(node.attribute_index, lod ? 8 : 3);
    CHECK_EQ_U64(node.attribute_count, lod ? 8 : 4);
    CHECK_RESULT(svdag_reader_node_at(r, 0, 6, 5, 4, 2, &node), SVDAG_OK); /* its cell 1 */
    CHECK_EQ_U64(node.attribute_index, lod ? 12 : 5);
    CHECK_EQ_U64(node.attribute_count, lod ? 2 : 1);

    /* The root's words as the example states them. */
    svdag_section_info s = {.struct_size = sizeof s};
    int found_level = 0;
    for (uint32_t i = 0; svdag_reader_section(r, i, &s) == SVDAG_OK; i++) {
        if (s.type != 0x0011 || s.param != 0) continue;
        found_level = 1;
        const uint8_t *w = file + s.offset + 16;
        uint32_t count = lod ? 16 : 7;
        if (counters == SVDAG_COUNTERS_PER_NODE) {
            CHECK_EQ_U64(le32(w), 0x89u | count << 8);
        } else {
            CHECK_EQ_U64(le32(w), 0x89);
            CHECK_EQ_U64(le32(w + 16), 0);
            CHECK_EQ_U64(le32(w + 20), lod ? 4 : 2);
            CHECK_EQ_U64(le32(w + 24), lod ? 7 : 3);
        }
        for (uint32_t k = 0; k < 3; k++) CHECK_EQ_U64(le32(w + 4 + 4 * k), k);
    }
    CHECK(found_level);

    enumeration en = {0, 1, mode};
    CHECK_RESULT(svdag_reader_foreach_voxel(r, 0, check_enumeration, &en), SVDAG_OK);
    CHECK(en.in_order);
    CHECK_EQ_U64(en.n, EXAMPLE_VOXELS);
    svdag_reader_close(r);
    free(file);
}

static void attribute_index_example_in_every_mode(void) {
    check_example_mode(SVDAG_COUNTERS_PER_NODE, SVDAG_ATTRIBUTES_LEAF);
    check_example_mode(SVDAG_COUNTERS_PER_POINTER, SVDAG_ATTRIBUTES_LEAF);
    check_example_mode(SVDAG_COUNTERS_PER_NODE, SVDAG_ATTRIBUTES_LOD);
    check_example_mode(SVDAG_COUNTERS_PER_POINTER, SVDAG_ATTRIBUTES_LOD);
}

/* ---- the coded-geometry example of section 7.5 ------------------------ */

/* The bytes of row L of the worked-bytes table of section 7.5 (the last
 * backquoted field of the row that starts with "| L |"). */
static size_t coded_row(int level, uint8_t *out, size_t max) {
    const char *at = strstr(spec(), "**Worked bytes.** The seven voxels");
    char start[16];
    snprintf(start, sizeof start, "\n| %d |", level);
    const char *row = at ? strstr(at, start) : NULL;
    const char *end = row ? strchr(row + 1, '\n') : NULL;
    if (!row || !end) return 0;
    const char *field = NULL;
    for (const char *q = row; q < end; q++)
        if (*q == '`' && q + 1 < end && strchr(q + 1, '`') < end) {
            field = q + 1;
            q = strchr(q + 1, '`');
        }
    size_t n = 0;
    for (const char *q = field; q && *q != '`' && n < max;) {
        if (*q == ' ') {
            q++;
            continue;
        }
        unsigned v;
        if (sscanf(q, "%2x", &v) != 1) return 0;
        out[n++] = (uint8_t)v;
        q += 2;
    }
    return n;
}

static void coded_geometry_example_matches_spec_bytes(void) {
    svdag_builder_options o = {.struct_size = sizeof o};
    o.depth = 3;
    svdag_builder *b = NULL;
    CHECK_RESULT(svdag_builder_create(&o, &b), SVDAG_OK);
    CHECK_RESULT(svdag_builder_add_voxels(b, 0, &example_xyz[0][0], NULL, EXAMPLE_VOXELS),
                 SVDAG_OK);
    svdag_write_options w = {.struct_size = sizeof w};
    w.geometry = SVDAG_GEOMETRY_TRANSPORT;
    void *data = NULL;
    size_t size = 0;
    CHECK_RESULT(svdag_builder_write_memory(b, &w, &data, &size, NULL), SVDAG_OK);
    svdag_builder_destroy(b);
    if (!data) return;
    const uint8_t *f = data;
    CHECK_EQ_U64(le64(f + 40), 0x21);
    uint32_t sections = le32(f + 32), found = 0;
    for (uint32_t i = 0; i < sections; i++) {
        const uint8_t *e = f + 64 + 48 * i;
        if (le32(e) == 0x0012) CHECK_EQ_U64(le32(f + le64(e + 8) + 8 + 4), 0); /* root 0 */
        if (le32(e) != 0x0050) continue;
        uint8_t want[64];
        size_t n = coded_row((int)le32(e + 36), want, sizeof want);
        CHECK(n > 0);
        CHECK_EQ_U64(le64(e + 16), n);
        CHECK(n == le64(e + 16) && memcmp(f + le64(e + 8), want, n) == 0);
        found++;
    }
    CHECK_EQ_U64(found, 3);
    svdag_reader *r = NULL;
    CHECK_RESULT(svdag_reader_open_memory(data, size, NULL, &r, NULL), SVDAG_OK);
    uint64_t index = 0;
    CHECK_RESULT(svdag_reader_attribute_index(r, 0, 6, 5, 4, &index), SVDAG_OK);
    CHECK_EQ_U64(index, 5);
    svdag_reader_close(r);
    svdag_buffer_free(NULL, data, size);
}

int main(int argc, char **argv) {
    static const test_case tests[] = {
        {"worked_example_matches_spec_bytes", worked_example_matches_spec_bytes},
        {"worked_example_satisfies_container_rules", worked_example_satisfies_container_rules},
        {"checksum_test_vectors_hold", checksum_test_vectors_hold},
        {"worked_example_reads_back_as_annotated", worked_example_reads_back_as_annotated},
        {"worked_example_streams_as_annotated", worked_example_streams_as_annotated},
        {"every_single_byte_corruption_is_detected", every_single_byte_corruption_is_detected},
        {"attribute_index_example_in_every_mode", attribute_index_example_in_every_mode},
        {"coded_geometry_example_matches_spec_bytes", coded_geometry_example_matches_spec_bytes},
    };
    int status = test_main(argc, argv, tests, sizeof tests / sizeof tests[0]);
    free(spec_text);
    return status;
}
