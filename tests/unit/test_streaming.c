/* The prefix reader: a file fed in pieces answers node queries down to the
 * levels that have arrived, grows as bytes arrive, and ends equivalent to a
 * reader of the whole file. */
#include "svdag_testing.h"

static void *build(uint32_t depth, size_t n, uint64_t seed, svdag_codec codec, size_t *out_size,
                   uint32_t **out_xyz) {
    uint32_t *xyz = malloc(n * 12);
    uint8_t *rgb = malloc(n * 3);
    uint32_t size = 1u << depth;
    for (size_t i = 0; i < n; i++) {
        /* points on a sphere shell, so every level is populated */
        double u = (double)(test_rand(&seed) % 100000) / 100000.0 * 6.283185307;
        double v = (double)(test_rand(&seed) % 100000) / 100000.0 * 3.141592653;
        double r = size * 0.45;
        xyz[3 * i] = (uint32_t)(size / 2 + r * __builtin_cos(u) * __builtin_sin(v));
        xyz[3 * i + 1] = (uint32_t)(size / 2 + r * __builtin_sin(u) * __builtin_sin(v));
        xyz[3 * i + 2] = (uint32_t)(size / 2 + r * __builtin_cos(v));
        rgb[3 * i] = (uint8_t)i;
        rgb[3 * i + 1] = (uint8_t)(i >> 3);
        rgb[3 * i + 2] = 7;
    }
    svdag_builder_options o = {.struct_size = sizeof o};
    o.depth = depth;
    o.attribute.channel_count = 3;
    o.attribute.semantic = SVDAG_SEMANTIC_COLOR_SRGB;
    svdag_builder *b;
    void *data = NULL;
    svdag_builder_create(&o, &b);
    svdag_builder_add_voxels(b, 0, xyz, rgb, n);
    svdag_builder_set_metadata(b, "svdag.generator", "test_streaming");
    svdag_write_options w = {.struct_size = sizeof w, .codec = codec, .zstd_level = 3};
    svdag_builder_write_memory(b, &w, &data, out_size, NULL);
    svdag_builder_destroy(b);
    free(rgb);
    *out_xyz = xyz;
    return data;
}

static void feed_in_pieces(svdag_codec codec) {
    size_t size;
    uint32_t *xyz;
    const size_t n = 5000;
    uint8_t *file = build(9, n, 42, codec, &size, &xyz);
    CHECK(file != NULL);
    svdag_reader *whole = NULL;
    CHECK_RESULT(svdag_reader_open_memory(file, size, NULL, &whole, NULL), SVDAG_OK);
    svdag_info info = {.struct_size = sizeof info};
    svdag_reader_info(whole, &info);

    uint64_t seed = 7;
    svdag_reader *r = NULL;
    CHECK_RESULT(svdag_reader_open_prefix(NULL, &r), SVDAG_OK);
    size_t pos = 0;
    uint32_t last_levels = 0;
    int saw_partial = 0;
    while (pos < size) {
        size_t piece = 1 + (size_t)(test_rand(&seed) % 700);
        if (piece > size - pos) piece = size - pos;
        svdag_error err;
        svdag_result res = svdag_reader_append(r, file + pos, piece, &err);
        if (res)
            fprintf(stderr, "append: %s [%s] %s\n", svdag_result_string(res), err.rule,
                    err.message);
        CHECK_RESULT(res, SVDAG_OK);
        pos += piece;
        uint32_t levels = svdag_reader_available_levels(r);
        CHECK(levels >= last_levels);
        last_levels = levels;
        if (pos < size) CHECK(!svdag_reader_is_complete(r));
        if (levels > 0 && levels < info.level_count) {
            saw_partial = 1;
            /* Node queries down to the available level agree with the full
             * reader; deeper ones report "not available". */
            for (int k = 0; k < 20; k++) {
                size_t i = (size_t)(test_rand(&seed) % n);
                svdag_node_ref a, b;
                CHECK_RESULT(svdag_reader_node_at(r, 0, xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2],
                                                  levels - 1, &a),
                             SVDAG_OK);
                CHECK_RESULT(svdag_reader_node_at(whole, 0, xyz[3 * i], xyz[3 * i + 1],
                                                  xyz[3 * i + 2], levels - 1, &b),
                             SVDAG_OK);
                CHECK_EQ_U64(a.offset, b.offset);
                CHECK_EQ_U64(a.child_mask, b.child_mask);
                CHECK_EQ_U64(a.attribute_index, b.attribute_index);
                uint8_t found;
                CHECK_RESULT(
                    svdag_reader_contains(r, 0, xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2], &found),
                    SVDAG_ERR_NOT_AVAILABLE);
            }
        }
    }
    CHECK(saw_partial);
    CHECK(svdag_reader_is_complete(r));
    CHECK_RESULT(svdag_reader_end_of_input(r, NULL), SVDAG_OK);
    CHECK_EQ_U64(svdag_reader_available_levels(r), info.level_count);
    for (size_t i = 0; i < n; i += 13) {
        uint64_t a = 1, b = 2;
        CHECK_RESULT(
            svdag_reader_attribute_index(r, 0, xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2], &a),
            SVDAG_OK);
        svdag_reader_attribute_index(whole, 0, xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2], &b);
        CHECK_EQ_U64(a, b);
        uint8_t ca[3], cb[3];
        CHECK_RESULT(svdag_reader_attribute(r, 0, a, ca, 3), SVDAG_OK);
        svdag_reader_attribute(whole, 0, b, cb, 3);
        CHECK(memcmp(ca, cb, 3) == 0);
    }
    const char *v;
    size_t vl;
    CHECK_RESULT(svdag_reader_metadata_get(r, "svdag.generator", &v, &vl), SVDAG_OK);
    CHECK(vl == 14 && memcmp(v, "test_streaming", 14) == 0);
    /* One byte more than the file declares is an error. */
    uint8_t extra = 0;
    CHECK_RESULT(svdag_reader_append(r, &extra, 1, NULL), SVDAG_ERR_MALFORMED);
    svdag_reader_close(r);
    svdag_reader_close(whole);
    free(file);
    free(xyz);
}

static void prefix_reader_grows_level_by_level(void) { feed_in_pieces(SVDAG_CODEC_NONE); }
static void prefix_reader_handles_zstd_sections(void) { feed_in_pieces(SVDAG_CODEC_ZSTD); }

/* A prefix that holds exactly the first k level sections opens with
 * svdag_reader_append in one call and reports k levels. */
static void prefix_of_first_levels_reports_their_depth(void) {
    size_t size;
    uint32_t *xyz;
    uint8_t *file = build(8, 3000, 9, SVDAG_CODEC_NONE, &size, &xyz);
    svdag_reader *whole = NULL;
    CHECK_RESULT(svdag_reader_open_memory(file, size, NULL, &whole, NULL), SVDAG_OK);
    svdag_info info = {.struct_size = sizeof info};
    svdag_reader_info(whole, &info);
    for (uint32_t i = 0; i < info.section_count; i++) {
        svdag_section_info s = {.struct_size = sizeof s};
        svdag_reader_section(whole, i, &s);
        if (s.type != 0x0011) continue;
        svdag_reader *r = NULL;
        svdag_reader_open_prefix(NULL, &r);
        CHECK_RESULT(svdag_reader_append(r, file, (size_t)(s.offset + s.stored_length), NULL),
                     SVDAG_OK);
        CHECK_EQ_U64(svdag_reader_available_levels(r), s.param + 1);
        /* The input ending here is a truncated file [STRM-003]. */
        svdag_error err;
        CHECK_RESULT(svdag_reader_end_of_input(r, &err), SVDAG_ERR_TRUNCATED);
        CHECK(strcmp(err.rule, "STRM-003") == 0);
        /* The complete-file open of the same prefix must say truncated. */
        svdag_reader *t = NULL;
        CHECK_RESULT(
            svdag_reader_open_memory(file, (size_t)(s.offset + s.stored_length), NULL, &t, NULL),
            SVDAG_ERR_TRUNCATED);
        CHECK(t == NULL);
        svdag_reader_close(r);
    }
    svdag_reader_close(whole);
    free(file);
    free(xyz);
}

int main(int argc, char **argv) {
    static const test_case tests[] = {
        {"prefix_reader_grows_level_by_level", prefix_reader_grows_level_by_level},
        {"prefix_reader_handles_zstd_sections", prefix_reader_handles_zstd_sections},
        {"prefix_of_first_levels_reports_their_depth", prefix_of_first_levels_reports_their_depth},
    };
    return test_main(argc, argv, tests, sizeof tests / sizeof *tests);
}
