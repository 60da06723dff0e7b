/* Colour codecs end to end through the public API: round trips with the
 * error bound checked for every colour, the three decode paths agreeing,
 * chunked streams, determinism across thread counts, LOD node colours,
 * re-encoding, the shared .vox files, and allocation failures. */
#define SVDAG_EXPERIMENTAL /* re-encoding, traversal */
#include "testing_file.h"

#include <math.h>

#ifdef SVDAG_TESTING_HAVE_VOX
#include "testing_vox.h"
#endif

typedef struct codec_case {
    svdag_color_codec codec;
    const char *name;
} codec_case;

static const codec_case codecs[] = {
    {SVDAG_COLOR_LEGACY_IB, "legacy-ib"},
    {SVDAG_COLOR_FIXED_IA, "fixed-ia"},
    {SVDAG_COLOR_NATIVE, "native"},
};
#define CODEC_COUNT (sizeof codecs / sizeof *codecs)

/* SVDAG_TEST_CODECS=legacy-ib,fixed-ia restricts the runs to those codecs
 * (to look at one codec under a sanitizer); unset: all of them. */
static int codec_enabled(size_t c) {
    const char *only = getenv("SVDAG_TEST_CODECS");
    return !only || strstr(only, codecs[c].name) != NULL;
}

/* n voxels at Morton codes spread over a depth-7 grid, so attribute order
 * is the order of the colours given. */
static uint32_t *spread_voxels(size_t n, uint32_t depth) {
    uint32_t *xyz = malloc(n * 12);
    uint64_t cells = 1ull << (3 * depth);
    for (size_t i = 0; i < n; i++) {
        uint64_t code = (uint64_t)i * (cells / n);
        svdag_morton_decode(code, &xyz[3 * i], &xyz[3 * i + 1], &xyz[3 * i + 2]);
    }
    return xyz;
}

/* Builds with the given colour options; NULL when the codec is missing
 * (native before it lands), with *out_result saying why. */
static void *build(const uint32_t *xyz, const uint8_t *rgb, size_t n, uint32_t depth,
                   svdag_attribute_mode mode, const svdag_color_encode_options *color,
                   uint32_t threads, size_t *out_size, svdag_result *out_result) {
    svdag_builder_options o = {.struct_size = sizeof o};
    svdag_color_encode_options o_color = {.struct_size = sizeof o_color};
    o.color = &o_color;
    o.depth = depth;
    o.attribute_mode = mode;
    o.attribute = (svdag_attribute_format){3, SVDAG_CHANNEL_U8, SVDAG_SEMANTIC_COLOR_SRGB};
    o.thread_count = threads;
    if (color) o.color = color;
    svdag_builder *b = NULL;
    svdag_result r = svdag_builder_create(&o, &b);
    void *data = NULL;
    if (!r) r = svdag_builder_add_voxels(b, 0, xyz, rgb, n);
    if (!r) r = svdag_builder_write_memory(b, NULL, &data, out_size, NULL);
    svdag_builder_destroy(b);
    if (out_result) *out_result = r;
    return r ? NULL : data;
}

/* Checks a coded file against the raw colours: every element within the
 * bound, except those the encoder's report counts (rep: what the encoder
 * said; NULL: nothing may miss), the report's errors equal to what the
 * decoded colours show; single, batch and range decodes equal. */
static void check_bound(const svdag_reader *r, const uint8_t *want, uint64_t n,
                        svdag_color_codec codec, svdag_color_metric metric, double max_error,
                        const svdag_color_report *rep) {
    uint8_t *all = malloc(3 * n + 3);
    CHECK_RESULT(svdag_reader_attribute_range(r, 0, 0, n, all, 3 * n), SVDAG_OK);
    double limit2 = max_error * 255.0 * max_error * 255.0 + 1e-6;
    test_color_errors m = test_measure_colors(want, all, n, limit2);
    uint64_t over = metric == SVDAG_METRIC_MAX_RGB ? m.over : 0;
    uint32_t worst = m.worst2;
    double sum2 = m.sum2;
    uint64_t allowed = rep ? rep->over_bound : 0;
    if (rep) {
        CHECK(rep->encoded);
        CHECK(rep->codec == codec);
        CHECK_EQ_U64(rep->element_count, n);
        CHECK(fabs(rep->max_error - sqrt((double)worst) / 255.0) < 1e-9);
        CHECK(n == 0 || fabs(rep->rms_error - sqrt(sum2 / (double)n) / 255.0) < 1e-9);
        /* native meets every bound (literal blocks) */
        if (codec == SVDAG_COLOR_NATIVE) CHECK_EQ_U64(rep->over_bound, 0);
    }
    if (metric == SVDAG_METRIC_MAX_RGB) CHECK_EQ_U64(over, allowed);
    if (metric == SVDAG_METRIC_RMS_RGB && n && allowed == 0) CHECK(sum2 / (double)n <= limit2);
    /* single and batch decodes agree with the range decode */
    uint64_t seed = n;
    for (int k = 0; k < 200 && n; k++) {
        uint64_t i = test_rand(&seed) % n;
        uint8_t c[3];
        CHECK_RESULT(svdag_reader_attribute(r, 0, i, c, 3), SVDAG_OK);
        CHECK(memcmp(c, all + 3 * i, 3) == 0);
    }
    size_t q = n < 5000 ? (size_t)n : 5000;
    uint64_t *idx = malloc(8 * (q + 1));
    uint8_t *got = malloc(3 * (q + 1));
    for (size_t k = 0; k < q; k++) idx[k] = (uint64_t)k * n / q + (test_rand(&seed) % 3 == 0);
    for (size_t k = 0; k < q; k++)
        if (idx[k] >= n) idx[k] = n - 1;
    CHECK_RESULT(svdag_reader_attribute_batch(r, 0, idx, q, got, 3 * q), SVDAG_OK);
    for (size_t k = 0; k < q; k++) CHECK(memcmp(got + 3 * k, all + 3 * idx[k], 3) == 0);
    for (size_t k = 0; k < q; k++) idx[k] = test_rand(&seed) % n; /* unsorted */
    CHECK_RESULT(svdag_reader_attribute_batch(r, 0, idx, q, got, 3 * q), SVDAG_OK);
    for (size_t k = 0; k < q; k++) CHECK(memcmp(got + 3 * k, all + 3 * idx[k], 3) == 0);
    idx[0] = n;
    CHECK_RESULT(svdag_reader_attribute_batch(r, 0, idx, 1, got, 3), SVDAG_ERR_OUT_OF_BOUNDS);
    free(idx);
    free(got);
    free(all);
}

static void round_trips_meet_the_bound_for_every_color(void) {
    size_t n = 60000; /* 4 macro blocks, the last one partial */
    uint8_t *rgb = malloc(3 * n);
    test_colors(rgb, n, 7);
    uint32_t *xyz = spread_voxels(n, 7);
    static const double bounds[] = {0.0, 0.02, 0.05, 0.15};
    for (size_t c = 0; c < CODEC_COUNT; c++) {
        if (!codec_enabled(c)) continue;
        for (size_t b = 0; b < sizeof bounds / sizeof *bounds; b++) {
            for (int metric = 0; metric < 2; metric++) {
                svdag_color_encode_options co = {.struct_size = sizeof co};
                co.codec = codecs[c].codec;
                co.max_error = bounds[b];
                co.metric = (svdag_color_metric)metric;
                svdag_color_report rep = {.struct_size = sizeof rep};
                co.report = &rep;
                co.report_count = 1;
                size_t size;
                svdag_result res;
                void *file = build(xyz, rgb, n, 7, SVDAG_ATTRIBUTES_LEAF, &co, 2, &size, &res);
                if (!file && codecs[c].codec == SVDAG_COLOR_NATIVE &&
                    res == SVDAG_ERR_UNSUPPORTED_CODEC)
                    continue; /* not in this build yet */
                CHECK(file != NULL);
                if (!file) continue;
                svdag_error e;
                svdag_reader *r = test_open(file, size, &e);
                CHECK(r != NULL);
                if (!r) fprintf(stderr, "%s: %s [%s]\n", codecs[c].name, e.message, e.rule);
                if (r) {
                    svdag_attribute_stream_info si = {.struct_size = sizeof si};
                    CHECK_RESULT(svdag_reader_attribute_stream(r, 0, &si), SVDAG_OK);
                    CHECK(si.color_codec == codecs[c].codec);
                    check_bound(r, rgb, n, codecs[c].codec, co.metric, bounds[b], &rep);
                    if (bounds[b] == 0.05 && metric == 0)
                        printf("  %s at 0.05: %.2f bits per colour\n", codecs[c].name,
                               8.0 * (double)si.stored_bytes / (double)n);
                }
                svdag_reader_close(r);
                free(file);
            }
        }
    }
    free(xyz);
    free(rgb);
}

/* legacy-ib at bound 0 is lossless (bpw-0 blocks round-trip 8 bits) where
 * that fits in the raw colours' size: colours in runs of 3 (64 bits a run,
 * 21 a colour). Noise would need 64 bits a colour: the encoder keeps the
 * raw size [CSTR-006] and reports every colour it could not keep. */
static void legacy_ib_at_bound_zero_is_lossless_within_the_raw_size(void) {
    size_t n = 20000;
    uint8_t *rgb = malloc(3 * n), *noise = malloc(3 * n);
    test_colors(noise, n, 99);
    for (size_t i = 0; i < n; i++) memcpy(rgb + 3 * i, noise + 3 * (i / 3), 3);
    uint32_t *xyz = spread_voxels(n, 7);
    for (int kind = 0; kind < 2; kind++) {
        const uint8_t *colours = kind ? noise : rgb;
        svdag_color_encode_options co = {.struct_size = sizeof co};
        co.codec = SVDAG_COLOR_LEGACY_IB;
        svdag_color_report rep = {.struct_size = sizeof rep};
        co.report = &rep;
        co.report_count = 1;
        size_t size;
        void *file = build(xyz, colours, n, 7, SVDAG_ATTRIBUTES_LEAF, &co, 1, &size, NULL);
        svdag_reader *r = file ? test_open(file, size, NULL) : NULL;
        CHECK(r != NULL);
        uint8_t *all = malloc(3 * n);
        if (r) {
            CHECK_RESULT(svdag_reader_attribute_range(r, 0, 0, n, all, 3 * n), SVDAG_OK);
            uint64_t differ = 0;
            for (size_t i = 0; i < n; i++) differ += memcmp(all + 3 * i, colours + 3 * i, 3) != 0;
            CHECK_EQ_U64(differ, rep.over_bound);
            if (!kind)
                CHECK_EQ_U64(differ, 0);
            else
                CHECK(differ > 0);
            CHECK(rep.stored_bytes <= rep.raw_bytes + 64);
            printf("  %s: %.2f bits per colour, %llu colours not kept\n",
                   kind ? "noise" : "runs of 3", 8.0 * (double)rep.stored_bytes / (double)n,
                   (unsigned long long)differ);
        }
        svdag_reader_close(r);
        free(all);
        free(file);
    }
    free(xyz);
    free(rgb);
    free(noise);
}

static void encoders_are_deterministic_across_thread_counts(void) {
    size_t n = 70000;
    uint8_t *rgb = malloc(3 * n);
    test_colors(rgb, n, 3);
    uint32_t *xyz = spread_voxels(n, 7);
    static const uint32_t threads[] = {1, 2, 3, 7};
    for (size_t c = 0; c < CODEC_COUNT; c++) {
        if (!codec_enabled(c)) continue;
        svdag_color_encode_options co = {.struct_size = sizeof co};
        co.codec = codecs[c].codec;
        co.max_error = 0.04;
        void *first = NULL;
        size_t first_size = 0;
        for (size_t t = 0; t < 4; t++) {
            size_t size;
            svdag_result res;
            void *file = build(xyz, rgb, n, 7, SVDAG_ATTRIBUTES_LEAF, &co, threads[t], &size, &res);
            if (!file) {
                CHECK(codecs[c].codec == SVDAG_COLOR_NATIVE && res == SVDAG_ERR_UNSUPPORTED_CODEC);
                break;
            }
            if (!first) {
                first = file;
                first_size = size;
                continue;
            }
            CHECK(size == first_size && memcmp(file, first, size) == 0);
            free(file);
        }
        free(first);
    }
    free(xyz);
    free(rgb);
}

/* Chunks of whole macro blocks, zstd per chunk: the same colours as one
 * chunk, and a damaged chunk is caught by its checksum or rules. */
/* Assembles f and checks that opening it fails, with rule when rule is not
 * empty; what names the case in the message. */
static void check_assembled_file_is_refused(const test_file *f, const char *rule,
                                            const char *what) {
    size_t size;
    uint8_t *bad = test_file_assemble(f, &size);
    svdag_error be;
    memset(&be, 0, sizeof be);
    svdag_reader *br = test_open(bad, size, &be);
    CHECK(br == NULL);
    if (br == NULL && rule[0] && strcmp(be.rule, rule) != 0) {
        fprintf(stderr, "%s: expected [%s], got [%s] %s\n", what, rule, be.rule, be.message);
        CHECK(0);
    }
    svdag_reader_close(br);
    free(bad);
}

static void chunked_streams_decode_like_unchunked_ones(void) {
    size_t n = 50000;
    uint8_t *rgb = malloc(3 * n);
    test_colors(rgb, n, 11);
    uint32_t *xyz = spread_voxels(n, 7);
    size_t unaligned_ends_seen = 0;
    for (size_t c = 0; c < CODEC_COUNT; c++) {
        if (!codec_enabled(c)) continue;
        svdag_color_encode_options co = {.struct_size = sizeof co};
        co.codec = codecs[c].codec;
        co.max_error = 0.05;
        size_t s1, s2;
        svdag_result res;
        void *one = build(xyz, rgb, n, 7, SVDAG_ATTRIBUTES_LEAF, &co, 2, &s1, &res);
        if (!one) continue;
        co.chunk_elements = 20000; /* rounded up to 32768 */
        co.chunk_zstd_level = 3;
        void *chunked = build(xyz, rgb, n, 7, SVDAG_ATTRIBUTES_LEAF, &co, 2, &s2, &res);
        CHECK(chunked != NULL);
        svdag_error e;
        svdag_reader *a = test_open(one, s1, &e), *b = chunked ? test_open(chunked, s2, &e) : NULL;
        CHECK(a && b);
        if (!b) fprintf(stderr, "%s chunked: %s [%s]\n", codecs[c].name, e.message, e.rule);
        if (a && b) {
            svdag_attribute_stream_info si = {.struct_size = sizeof si};
            CHECK_RESULT(svdag_reader_attribute_stream(b, 0, &si), SVDAG_OK);
            CHECK_EQ_U64(si.chunk_count, 2);
            uint8_t *x = malloc(3 * n), *y = malloc(3 * n);
            CHECK_RESULT(svdag_reader_attribute_range(a, 0, 0, n, x, 3 * n), SVDAG_OK);
            CHECK_RESULT(svdag_reader_attribute_range(b, 0, 0, n, y, 3 * n), SVDAG_OK);
            CHECK(memcmp(x, y, 3 * n) == 0);
            check_bound(b, rgb, n, codecs[c].codec, SVDAG_METRIC_MAX_RGB, 0.05, NULL);
            free(x);
            free(y);
        }
        svdag_reader_close(a);
        svdag_reader_close(b);
        /* Corrupt the chunk index and the stream (checksums recomputed by
         * the test's own assembler, so the chunk rules must catch it). */
        test_file f;
        if (chunked && test_file_parse(chunked, s2, &f)) {
            size_t ci = 0;
            for (size_t i = 0; i < f.n; i++)
                if (f.s[i].type == 0x38) ci = i;
            CHECK(ci > 0 && ci + 1 < f.n);
            struct {
                size_t at;
                uint8_t value;
                const char *rule;
                int in_stream;
            } patches[] = {
                {16 + 16, 40, "CHK-003", 0},    /* chunk 0 offset 40, not 32 */
                {16 + 56 + 0, 1, "CHK-003", 0}, /* chunk 1 first element off by one */
                {16 + 40, 7, "CHK-004", 0},     /* chunk 0 codec 7 */
                {16 + 48, 0x5A, "CHK-006", 0},  /* chunk 0 checksum */
                {0, 3, "CHK-002", 0},           /* chunk_count 3 */
                {40, 0x77, "", 1},              /* a payload byte: checksum or codec rule */
            };
            for (size_t k = 0; k < sizeof patches / sizeof *patches; k++) {
                test_section *sec = &f.s[patches[k].in_stream ? ci + 1 : ci];
                uint8_t old = sec->data.data[patches[k].at];
                sec->data.data[patches[k].at] ^= patches[k].value;
                char what[64];
                snprintf(what, sizeof what, "%s patch %zu", codecs[c].name, k);
                check_assembled_file_is_refused(&f, patches[k].rule, what);
                sec->data.data[patches[k].at] = old;
            }
            /* The stream cut right after chunk 0, which ends off an 8-byte
             * boundary: chunk 1's aligned offset lies past the section.
             * The bound check once wrapped around there and the reader
             * read the padding and chunk 1 past the section [CHK-003]. */
            const uint8_t *entry0 = f.s[ci].data.data + 16;
            uint64_t end0 = 0, stored0 = 0;
            for (int k = 7; k >= 0; k--) end0 = end0 << 8 | entry0[16 + k];
            for (int k = 7; k >= 0; k--) stored0 = stored0 << 8 | entry0[24 + k];
            end0 += stored0;
            if (end0 % 8 != 0 && end0 < f.s[ci + 1].data.size) {
                unaligned_ends_seen++;
                size_t full = f.s[ci + 1].data.size;
                f.s[ci + 1].data.size = (size_t)end0;
                char what[64];
                snprintf(what, sizeof what, "%s stream cut after chunk 0", codecs[c].name);
                check_assembled_file_is_refused(&f, "CHK-003", what);
                f.s[ci + 1].data.size = full;
            }
            test_file_free(&f);
        }
        free(one);
        free(chunked);
    }
    /* The cut above needs a chunk 0 that ends off an 8-byte boundary: the
     * zstd chunks of at least one codec do. */
    CHECK(unaligned_ends_seen > 0);
    free(xyz);
    free(rgb);
}

/* LOD: every node's colour at every level through a coded stream, within
 * the bound of the raw LOD file's colour. */
static void lod_node_colors_decode_at_every_level(void) {
    size_t n = 6000;
    uint32_t depth = 6;
    uint32_t *xyz = malloc(n * 12);
    uint8_t *rgb = malloc(3 * n);
    uint64_t seed = 5;
    for (size_t i = 0; i < n; i++) {
        /* a noisy surface so internal nodes have children of many colours */
        uint32_t x = (uint32_t)(test_rand(&seed) % 64), y = (uint32_t)(test_rand(&seed) % 64);
        xyz[3 * i] = x;
        xyz[3 * i + 1] = y;
        xyz[3 * i + 2] = (x * 3 + y * 5) % 64 / 4;
        rgb[3 * i] = (uint8_t)(x * 4);
        rgb[3 * i + 1] = (uint8_t)(y * 4);
        rgb[3 * i + 2] = (uint8_t)(test_rand(&seed) % 64 + 100);
    }
    size_t rs;
    void *raw = build(xyz, rgb, n, depth, SVDAG_ATTRIBUTES_LOD, NULL, 1, &rs, NULL);
    svdag_reader *rr = raw ? test_open(raw, rs, NULL) : NULL;
    CHECK(rr != NULL);
    for (size_t c = 0; c < CODEC_COUNT && rr; c++) {
        if (!codec_enabled(c)) continue;
        svdag_color_encode_options co = {.struct_size = sizeof co};
        co.codec = codecs[c].codec;
        co.max_error = 0.05;
        size_t size;
        void *file = build(xyz, rgb, n, depth, SVDAG_ATTRIBUTES_LOD, &co, 2, &size, NULL);
        if (!file) continue;
        svdag_reader *r = test_open(file, size, NULL);
        CHECK(r != NULL);
        uint64_t checked = 0, over = 0;
        for (size_t i = 0; r && i < n; i += 7) {
            for (uint32_t level = 0; level <= depth; level++) {
                svdag_node_ref node;
                CHECK_RESULT(svdag_reader_node_at(r, 0, xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2],
                                                  level, &node),
                             SVDAG_OK);
                uint8_t want[3], got[3];
                CHECK_RESULT(svdag_reader_attribute(rr, 0, node.attribute_index, want, 3),
                             SVDAG_OK);
                CHECK_RESULT(svdag_reader_attribute(r, 0, node.attribute_index, got, 3), SVDAG_OK);
                uint32_t e2 = test_error2(want, got);
                double bound = 0.05 * 255 * 0.05 * 255 + 1e-6;
                if (codecs[c].codec == SVDAG_COLOR_FIXED_IA && test_rgb565_error2(want) > bound)
                    bound = test_rgb565_error2(want);
                over += e2 > bound;
                checked++;
            }
        }
        CHECK(checked > 0);
        CHECK_EQ_U64(over, 0);
        svdag_reader_close(r);
        free(file);
    }
    svdag_reader_close(rr);
    free(raw);
    free(xyz);
    free(rgb);
}

/* Re-encoding keeps every other section byte for byte, goes back to raw,
 * and takes a target rate. */
static void reencode_round_trips_and_keeps_other_sections(void) {
    size_t n = 30000;
    uint8_t *rgb = malloc(3 * n);
    test_colors(rgb, n, 21);
    uint32_t *xyz = spread_voxels(n, 7);
    size_t rs;
    void *raw = build(xyz, rgb, n, 7, SVDAG_ATTRIBUTES_LEAF, NULL, 1, &rs, NULL);
    svdag_reader *r = raw ? test_open(raw, rs, NULL) : NULL;
    CHECK(r != NULL);
    svdag_reencode_options o = {.struct_size = sizeof o};
    svdag_color_encode_options o_color = {.struct_size = sizeof o_color};
    o.color = &o_color;
    o_color.codec = SVDAG_COLOR_LEGACY_IB;
    o_color.max_error = 0.05;
    void *coded = NULL;
    size_t cs = 0;
    svdag_error e;
    CHECK_RESULT(svdag_reencode_memory(r, &o, &coded, &cs, &e), SVDAG_OK);
    svdag_reader *cr = coded ? test_open(coded, cs, &e) : NULL;
    CHECK(cr != NULL);
    if (cr) check_bound(cr, rgb, n, SVDAG_COLOR_LEGACY_IB, SVDAG_METRIC_MAX_RGB, 0.05, NULL);
    test_file a, b;
    CHECK(test_file_parse(raw, rs, &a) && coded && test_file_parse(coded, cs, &b));
    CHECK_EQ_U64(a.n, b.n);
    for (size_t i = 0; i < a.n && i < b.n; i++) {
        if (a.s[i].type == 0x20) {
            CHECK(b.s[i].type == 0x30);
            continue;
        }
        CHECK(a.s[i].type == b.s[i].type && a.s[i].data.size == b.s[i].data.size &&
              memcmp(a.s[i].data.data, b.s[i].data.data, a.s[i].data.size) == 0);
    }
    test_file_free(&a);
    test_file_free(&b);
    /* back to raw: exactly the decoded colours */
    svdag_reencode_options back = {.struct_size = sizeof back};
    void *raw2 = NULL;
    size_t rs2 = 0;
    if (cr) CHECK_RESULT(svdag_reencode_memory(cr, &back, &raw2, &rs2, &e), SVDAG_OK);
    svdag_reader *r2 = raw2 ? test_open(raw2, rs2, NULL) : NULL;
    CHECK(r2 != NULL);
    if (r2 && cr) {
        uint8_t *x = malloc(3 * n), *y = malloc(3 * n);
        svdag_attribute_stream_info si = {.struct_size = sizeof si};
        CHECK_RESULT(svdag_reader_attribute_stream(r2, 0, &si), SVDAG_OK);
        CHECK(si.color_codec == SVDAG_COLOR_RAW && si.data != NULL);
        CHECK_RESULT(svdag_reader_attribute_range(cr, 0, 0, n, x, 3 * n), SVDAG_OK);
        CHECK_RESULT(svdag_reader_attribute_range(r2, 0, 0, n, y, 3 * n), SVDAG_OK);
        CHECK(memcmp(x, y, 3 * n) == 0);
        free(x);
        free(y);
    }
    /* a target rate: at or below it */
    o_color.target_bits_per_element = 6.0;
    void *rated = NULL;
    size_t rts = 0;
    CHECK_RESULT(svdag_reencode_memory(r, &o, &rated, &rts, &e), SVDAG_OK);
    svdag_reader *rr = rated ? test_open(rated, rts, NULL) : NULL;
    CHECK(rr != NULL);
    if (rr) {
        svdag_attribute_stream_info si = {.struct_size = sizeof si};
        CHECK_RESULT(svdag_reader_attribute_stream(rr, 0, &si), SVDAG_OK);
        CHECK(8.0 * (double)si.stored_bytes / (double)n <= 6.0);
        printf("  target 6 bits: %.2f bits per colour\n",
               8.0 * (double)si.stored_bytes / (double)n);
    }
    /* native: unsupported until the codec exists, otherwise fine */
    o_color.codec = SVDAG_COLOR_NATIVE;
    o_color.target_bits_per_element = 0;
    void *nat = NULL;
    size_t ns = 0;
    svdag_result nr = codec_enabled(2) ? svdag_reencode_memory(r, &o, &nat, &ns, &e) : SVDAG_OK;
    CHECK(nr == SVDAG_OK || nr == SVDAG_ERR_UNSUPPORTED_CODEC);
    svdag_buffer_free(NULL, nat, ns);
    svdag_reader_close(rr);
    svdag_reader_close(r2);
    svdag_reader_close(cr);
    svdag_reader_close(r);
    svdag_buffer_free(NULL, rated, rts);
    svdag_buffer_free(NULL, raw2, rs2);
    svdag_buffer_free(NULL, coded, cs);
    free(raw);
    free(xyz);
    free(rgb);
}

/* Every allocation of encoding and of opening a chunked, zstd coded file
 * may fail: the call reports it cleanly and frees everything. */
static void every_allocation_failure_is_reported_cleanly(void) {
    size_t n = 20000;
    uint8_t *rgb = malloc(3 * n);
    test_colors(rgb, n, 13);
    uint32_t *xyz = spread_voxels(n, 6);
    for (size_t c = 0; c < 2; c++) {
        svdag_color_encode_options co = {.struct_size = sizeof co};
        co.codec = codecs[c].codec;
        co.max_error = 0.05;
        co.chunk_elements = 16384;
        co.chunk_zstd_level = 1;
        size_t good_size = 0;
        void *good = build(xyz, rgb, n, 6, SVDAG_ATTRIBUTES_LEAF, &co, 2, &good_size, NULL);
        CHECK(good != NULL);
        for (size_t k = 0;; k++) {
            failing_allocator fa = {0, k, 0};
            svdag_builder_options o = {.struct_size = sizeof o};
            o.allocator = failing_allocator_make(&fa);
            o.depth = 6;
            o.attribute = (svdag_attribute_format){3, SVDAG_CHANNEL_U8, SVDAG_SEMANTIC_COLOR_SRGB};
            o.thread_count = 2;
            o.color = &co;
            svdag_builder *b = NULL;
            svdag_result r = svdag_builder_create(&o, &b);
            void *data = NULL;
            size_t size = 0;
            if (!r) r = svdag_builder_add_voxels(b, 0, xyz, rgb, n);
            if (!r) r = svdag_builder_write_memory(b, NULL, &data, &size, NULL);
            CHECK(r == SVDAG_OK || r == SVDAG_ERR_OUT_OF_MEMORY);
            if (!r) {
                CHECK(size == good_size && memcmp(data, good, size) == 0);
                svdag_buffer_free(&o.allocator, data, size);
            }
            svdag_builder_destroy(b);
            CHECK_EQ_U64(fa.live, 0);
            if (!r) break;
        }
        for (size_t k = 0;; k++) {
            failing_allocator fa = {0, k, 0};
            svdag_read_options ro = {.struct_size = sizeof ro};
            ro.allocator = failing_allocator_make(&fa);
            svdag_reader *r = NULL;
            svdag_result res = svdag_reader_open_memory(good, good_size, &ro, &r, NULL);
            CHECK(res == SVDAG_OK || res == SVDAG_ERR_OUT_OF_MEMORY);
            /* The stream is decoded on its first use, with the same
             * allocator: that may fail too, and then works when tried
             * again (the failed decode left nothing behind). */
            svdag_result first_use = SVDAG_ERR_OUT_OF_MEMORY;
            if (!res) {
                uint8_t cbuf[3];
                first_use = svdag_reader_attribute(r, 0, n - 1, cbuf, 3);
                CHECK(first_use == SVDAG_OK || first_use == SVDAG_ERR_OUT_OF_MEMORY);
                if (first_use) CHECK_RESULT(svdag_reader_attribute(r, 0, n - 1, cbuf, 3), SVDAG_OK);
                /* re-encoding through the same failing allocator */
                for (size_t j = 0;; j++) {
                    failing_allocator fb = {0, j, 0};
                    svdag_reencode_options eo = {.struct_size = sizeof eo};
                    svdag_color_encode_options eo_color = {.struct_size = sizeof eo_color};
                    eo.color = &eo_color;
                    eo.allocator = failing_allocator_make(&fb);
                    eo_color.codec = codecs[1 - c].codec;
                    eo_color.max_error = 0.05;
                    void *out = NULL;
                    size_t os = 0;
                    svdag_result er = svdag_reencode_memory(r, &eo, &out, &os, NULL);
                    CHECK(er == SVDAG_OK || er == SVDAG_ERR_OUT_OF_MEMORY);
                    if (!er) svdag_buffer_free(&eo.allocator, out, os);
                    CHECK_EQ_U64(fb.live, 0);
                    if (!er) break;
                }
            }
            svdag_reader_close(r);
            CHECK_EQ_U64(fa.live, 0);
            if (!res && !first_use) break;
        }
        free(good);
    }
    free(xyz);
    free(rgb);
}

#ifdef SVDAG_TESTING_HAVE_VOX
/* Every shared .vox model through every codec, the bound checked for
 * every colour (skipped when the data is absent). */
static int vox_files_status = 0;
static int vox_files = 0;
static void round_trip_vox_file(void *user, const char *path, const char *name) {
    (void)user;
    uint32_t *xyz = NULL, depth = 0;
    uint8_t *rgb = NULL;
    size_t n = 0;
    if (!test_vox_voxels(path, &xyz, &rgb, &n, &depth)) return;
    size_t rs;
    void *raw = build(xyz, rgb, n, depth, SVDAG_ATTRIBUTES_LEAF, NULL, 2, &rs, NULL);
    svdag_reader *rr = raw ? test_open(raw, rs, NULL) : NULL;
    CHECK(rr != NULL);
    uint64_t count = 0;
    uint8_t *want = NULL;
    if (rr) {
        svdag_info info = {.struct_size = sizeof info};
        svdag_reader_info(rr, &info);
        count = info.attribute_count;
        want = malloc(3 * count + 3);
        CHECK_RESULT(svdag_reader_attribute_range(rr, 0, 0, count, want, 3 * count), SVDAG_OK);
    }
    for (size_t c = 0; c < CODEC_COUNT && rr; c++) {
        if (!codec_enabled(c)) continue;
        svdag_reencode_options o = {.struct_size = sizeof o};
        svdag_color_encode_options o_color = {.struct_size = sizeof o_color};
        o.color = &o_color;
        o_color.codec = codecs[c].codec;
        o_color.max_error = 0.05;
        o_color.thread_count = 2;
        svdag_color_report rep = {.struct_size = sizeof rep};
        o_color.report = &rep;
        o_color.report_count = 1;
        void *coded = NULL;
        size_t cs = 0;
        svdag_result res = svdag_reencode_memory(rr, &o, &coded, &cs, NULL);
        if (res == SVDAG_ERR_UNSUPPORTED_CODEC && codecs[c].codec == SVDAG_COLOR_NATIVE) continue;
        CHECK_RESULT(res, SVDAG_OK);
        svdag_reader *cr = coded ? test_open(coded, cs, NULL) : NULL;
        CHECK(cr != NULL);
        if (cr) {
            svdag_attribute_stream_info si = {.struct_size = sizeof si};
            svdag_reader_attribute_stream(cr, 0, &si);
            printf("  %-28s %-9s %8llu colours %6.2f bits/colour\n", name, codecs[c].name,
                   (unsigned long long)count, 8.0 * (double)si.stored_bytes / (double)count);
            check_bound(cr, want, count, codecs[c].codec, SVDAG_METRIC_MAX_RGB, 0.05, &rep);
        }
        svdag_reader_close(cr);
        svdag_buffer_free(NULL, coded, cs);
    }
    vox_files++;
    free(want);
    svdag_reader_close(rr);
    free(raw);
    free(xyz);
    free(rgb);
}

static void every_shared_vox_file_round_trips_within_the_bound(void) {
    vox_files = 0;
    if (test_for_each_file(SVDAG_SHARED_DATA "/vox", ".vox", round_trip_vox_file, NULL) < 0 ||
        !vox_files)
        vox_files_status = 77;
}
#endif

/* A report array is read by the caller's struct_size (svdag.h, growable
 * structs): one without it, or with elements of different sizes, is
 * refused, not written past; a sized one is filled and, for a build
 * without colour coding, zeroed with its struct_size kept. */
static void color_reports_need_their_struct_size(void) {
    size_t n = 1000;
    uint8_t *rgb = malloc(3 * n);
    test_colors(rgb, n, 11);
    uint32_t *xyz = spread_voxels(n, 5);
    svdag_color_encode_options co = {.struct_size = sizeof co};
    co.codec = SVDAG_COLOR_LEGACY_IB;
    co.max_error = 0.05;
    svdag_color_report rep[2] = {{0}, {0}};
    co.report = rep;
    co.report_count = 2;
    size_t size;
    svdag_result res = SVDAG_OK;
    void *file = build(xyz, rgb, n, 5, SVDAG_ATTRIBUTES_LEAF, &co, 1, &size, &res);
    CHECK(file == NULL);
    CHECK_RESULT(res, SVDAG_ERR_INVALID_ARGUMENT);
    rep[0].struct_size = sizeof rep[0];
    file = build(xyz, rgb, n, 5, SVDAG_ATTRIBUTES_LEAF, &co, 1, &size, &res);
    CHECK(file == NULL); /* rep[1] still unsized */
    CHECK_RESULT(res, SVDAG_ERR_INVALID_ARGUMENT);
    rep[1].struct_size = sizeof rep[1];
    file = build(xyz, rgb, n, 5, SVDAG_ATTRIBUTES_LEAF, &co, 1, &size, &res);
    CHECK(file != NULL);
    CHECK(rep[0].encoded && rep[0].codec == SVDAG_COLOR_LEGACY_IB);
    CHECK_EQ_U64(rep[0].element_count, n);
    CHECK_EQ_U64(rep[0].struct_size, sizeof rep[0]);
    CHECK(!rep[1].encoded);
    CHECK_EQ_U64(rep[1].struct_size, sizeof rep[1]);
    free(file);
    free(xyz);
    free(rgb);
}

/* An optional stream section with a section codec this build does not know
 * is skipped ([DIR-004]): the file opens, the stream is listed as not
 * decodable, and asking for its elements says so (the Python fuzz target
 * found the reader answering "not available yet" for such a complete
 * file, which made svdag.Reader.attribute_streams and `svdag info` fail). */
static void stream_with_an_unknown_section_codec_is_listed_not_decodable(void) {
    size_t n = 100;
    uint8_t *rgb = malloc(3 * n);
    test_colors(rgb, n, 5);
    test_file f;
    CHECK(test_geometry_file(n, rgb, SVDAG_ATTRIBUTES_LEAF, &f));
    for (size_t i = 0; i < f.n; i++)
        if (f.s[i].type == 0x0020) {
            f.s[i].codec = 7; /* a section codec of a later version */
            f.s[i].decoded_length = f.s[i].data.size;
            CHECK((f.s[i].flags & 1) == 0); /* optional */
        }
    size_t size;
    uint8_t *file = test_file_assemble(&f, &size);
    svdag_error e;
    svdag_reader *r = test_open(file, size, &e);
    CHECK(r != NULL);
    if (r) {
        svdag_info info = {.struct_size = sizeof info};
        svdag_reader_info(r, &info);
        CHECK_EQ_U64(info.attribute_stream_count, 1);
        svdag_attribute_stream_info si = {.struct_size = sizeof si};
        CHECK_RESULT(svdag_reader_attribute_stream(r, 0, &si), SVDAG_OK);
        CHECK(!si.decodable && si.element_size == 0 && si.element_count == n);
        CHECK(si.color_codec == SVDAG_COLOR_RAW && si.stored_bytes > 0);
        uint8_t c[3];
        uint64_t idx = 0;
        CHECK_RESULT(svdag_reader_attribute(r, 0, 0, c, 3), SVDAG_ERR_UNSUPPORTED_CODEC);
        CHECK_RESULT(svdag_reader_attribute_batch(r, 0, &idx, 1, c, 3),
                     SVDAG_ERR_UNSUPPORTED_CODEC);
        CHECK_RESULT(svdag_reader_attribute_range(r, 0, 0, 1, c, 3), SVDAG_ERR_UNSUPPORTED_CODEC);
        svdag_error why;
        CHECK_RESULT(svdag_reader_check_stream(r, 0, &why), SVDAG_ERR_UNSUPPORTED_CODEC);
        svdag_reader_close(r);
    } else {
        fprintf(stderr, "  open failed: %s [%s]\n", e.message, e.rule);
    }
    free(file);
    test_file_free(&f);
    free(rgb);
}

/* A coded, chunked file fed to a streaming reader in pieces decodes like
 * the whole file, and not before its stream has arrived. */
static void streamed_coded_files_decode_once_complete(void) {
    size_t n = 40000;
    uint8_t *rgb = malloc(3 * n);
    test_colors(rgb, n, 17);
    uint32_t *xyz = spread_voxels(n, 7);
    svdag_color_encode_options co = {.struct_size = sizeof co};
    co.codec = SVDAG_COLOR_LEGACY_IB;
    co.max_error = 0.05;
    co.chunk_elements = 16384;
    co.chunk_zstd_level = 1;
    size_t size;
    uint8_t *file = build(xyz, rgb, n, 7, SVDAG_ATTRIBUTES_LEAF, &co, 2, &size, NULL);
    CHECK(file != NULL);
    svdag_reader *whole = file ? test_open(file, size, NULL) : NULL, *r = NULL;
    CHECK_RESULT(svdag_reader_open_prefix(NULL, &r), SVDAG_OK);
    uint8_t c[3];
    for (size_t at = 0; file && at < size; at += 777) {
        size_t piece = size - at < 777 ? size - at : 777;
        CHECK_RESULT(svdag_reader_append(r, file + at, piece, NULL), SVDAG_OK);
        if (at + piece < size)
            CHECK(svdag_reader_attribute(r, 0, 0, c, 3) == SVDAG_ERR_NOT_AVAILABLE ||
                  svdag_reader_attribute(r, 0, 0, c, 3) == SVDAG_ERR_NOT_FOUND);
    }
    CHECK(svdag_reader_is_complete(r));
    uint8_t *x = malloc(3 * n), *y = malloc(3 * n);
    CHECK_RESULT(svdag_reader_attribute_range(r, 0, 0, n, x, 3 * n), SVDAG_OK);
    if (whole) CHECK_RESULT(svdag_reader_attribute_range(whole, 0, 0, n, y, 3 * n), SVDAG_OK);
    CHECK(memcmp(x, y, 3 * n) == 0);
    /* a streaming reader's file re-encodes too (from decoded sections) */
    svdag_reencode_options o = {.struct_size = sizeof o};
    svdag_color_encode_options o_color = {.struct_size = sizeof o_color};
    o.color = &o_color;
    o_color.codec = SVDAG_COLOR_FIXED_IA;
    o_color.max_error = 0.05;
    void *out = NULL;
    size_t os = 0;
    CHECK_RESULT(svdag_reencode_memory(r, &o, &out, &os, NULL), SVDAG_OK);
    svdag_reader *rr = out ? test_open(out, os, NULL) : NULL;
    CHECK(rr != NULL);
    svdag_reader_close(rr);
    svdag_buffer_free(NULL, out, os);
    free(x);
    free(y);
    svdag_reader_close(r);
    svdag_reader_close(whole);
    free(file);
    free(xyz);
    free(rgb);
}

/* A file with no voxels still gets a valid (empty) coded stream, chunked
 * or not. */
static void empty_streams_encode_and_open(void) {
    for (size_t c = 0; c < CODEC_COUNT; c++) {
        if (!codec_enabled(c)) continue;
        for (int chunked = 0; chunked < 2; chunked++) {
            svdag_color_encode_options co = {.struct_size = sizeof co};
            co.codec = codecs[c].codec;
            co.max_error = 0.05;
            co.chunk_elements = chunked ? 100 : 0;
            size_t size;
            svdag_result res;
            uint32_t xyz[3] = {0, 0, 0};
            void *file = build(xyz, NULL, 0, 4, SVDAG_ATTRIBUTES_LEAF, &co, 1, &size, &res);
            CHECK(file != NULL);
            svdag_error e;
            svdag_reader *r = file ? test_open(file, size, &e) : NULL;
            CHECK(r != NULL);
            if (file && !r) fprintf(stderr, "%s: %s [%s]\n", codecs[c].name, e.message, e.rule);
            svdag_attribute_stream_info si = {.struct_size = sizeof si};
            if (r) {
                CHECK_RESULT(svdag_reader_attribute_stream(r, 0, &si), SVDAG_OK);
                CHECK(si.element_count == 0 && si.color_codec == codecs[c].codec);
                uint8_t out[3];
                CHECK_RESULT(svdag_reader_attribute(r, 0, 0, out, 3), SVDAG_ERR_OUT_OF_BOUNDS);
                CHECK_RESULT(svdag_reader_attribute_range(r, 0, 0, 0, out, 3), SVDAG_OK);
            }
            svdag_reader_close(r);
            free(file);
        }
    }
}

static const test_case tests[] = {
    {"empty_streams_encode_and_open", empty_streams_encode_and_open},
    {"stream_with_an_unknown_section_codec_is_listed_not_decodable",
     stream_with_an_unknown_section_codec_is_listed_not_decodable},
    {"color_reports_need_their_struct_size", color_reports_need_their_struct_size},
    {"streamed_coded_files_decode_once_complete", streamed_coded_files_decode_once_complete},
    {"round_trips_meet_the_bound_for_every_color", round_trips_meet_the_bound_for_every_color},
    {"legacy_ib_at_bound_zero_is_lossless_within_the_raw_size",
     legacy_ib_at_bound_zero_is_lossless_within_the_raw_size},
    {"encoders_are_deterministic_across_thread_counts",
     encoders_are_deterministic_across_thread_counts},
    {"chunked_streams_decode_like_unchunked_ones", chunked_streams_decode_like_unchunked_ones},
    {"lod_node_colors_decode_at_every_level", lod_node_colors_decode_at_every_level},
    {"reencode_round_trips_and_keeps_other_sections",
     reencode_round_trips_and_keeps_other_sections},
    {"every_allocation_failure_is_reported_cleanly", every_allocation_failure_is_reported_cleanly},
#ifdef SVDAG_TESTING_HAVE_VOX
    {"every_shared_vox_file_round_trips_within_the_bound",
     every_shared_vox_file_round_trips_within_the_bound},
#endif
};

int main(int argc, char **argv) {
    int r = test_main(argc, argv, tests, sizeof tests / sizeof *tests);
#ifdef SVDAG_TESTING_HAVE_VOX
    if (r == 0 && vox_files_status == 77) return 77;
#endif
    return r;
}
