/* The native colour codec (spec 9.6): the worked byte example of the spec
 * decoded from hand-written bytes, round trips with the error bound
 * checked for every colour, determinism across thread counts, the sorted
 * and single decoders against the whole-stream one, and corrupt or
 * truncated payloads rejected with the rule they break. */
#define SVDAG_EXPERIMENTAL /* re-encoding, traversal */
#include "testing_file.h"

#include <math.h>
#include <stdbool.h>

#define COLOR_SRGB 1
#define TYPE_NATIVE 0x0032u

/* A file of n voxels whose stream 0 is a native section with this payload. */
static uint8_t *file_with_payload(uint64_t n, const bytes *payload, size_t *out_size) {
    test_file f;
    if (!test_geometry_file(n, NULL, SVDAG_ATTRIBUTES_LEAF, &f)) return NULL;
    test_file_drop_streams(&f);
    bytes s = {0};
    test_coded_stream(&s, 3, COLOR_SRGB, 0, n, payload);
    test_file_add(&f, TYPE_NATIVE, 0, &s);
    uint8_t *file = test_file_assemble(&f, out_size);
    test_file_free(&f);
    return file;
}

/* ---- the worked example of spec 9.6, byte by byte ------------------- */
/* 6 colours, endpoint bits 5-6-5, pages of 64 colours (one page):
 *   block 0: colours 0-1, bpw 0, colour codes (31, 0, 0)
 *   block 1: colours 2-5, bpw 2, endpoint codes (0,0,0) and (31,63,31),
 *            weights 0 1 2 3
 * Bit stream, LSB first: block 0 R=31 G=0 B=0 (16 bits); block 1 e0 (16
 * zero bits), e1 (16 one bits), weights at bits 48..55: 00 10 01 11 read
 * LSB first = byte 0xE4. 56 bits. */
static void worked_example(bytes *p) {
    bytes_u8(p, 5);    /* endpoint bits R */
    bytes_u8(p, 6);    /* endpoint bits G */
    bytes_u8(p, 5);    /* endpoint bits B */
    bytes_u8(p, 6);    /* page_shift: 64 colours a page */
    bytes_u32(p, 0);   /* reserved */
    bytes_u64(p, 2);   /* block_count */
    bytes_u64(p, 2);   /* descriptor_bytes */
    bytes_u64(p, 56);  /* bit_count */
    bytes_u64(p, 0);   /* page 0: bit offset of block 0 */
    bytes_u32(p, 0);   /* page 0: descriptor offset of block 0 */
    bytes_u32(p, 0);   /* page 0: colours from block 0's start to the page's */
    bytes_u8(p, 0x08); /* descriptor 0: bpw 0 | (length 2 - 1) << 3 */
    bytes_u8(p, 0x1A); /* descriptor 1: bpw 2 | (length 4 - 1) << 3 */
    bytes_pad8(p);
    static const uint8_t bits[7] = {0x1F, 0x00, 0x00, 0x00, 0xFF, 0xFF, 0xE4};
    bytes_raw(p, bits, sizeof bits);
    bytes_pad8(p);
    for (int i = 0; i < 8; i++) bytes_u8(p, 0); /* slack */
}

/* R 31 -> 255 by bit replication; factors 0 21 43 64 for bpw 2;
 * ((64 - f) * 0 + f * 255 + 32) >> 6 = 0, 84, 171, 255. */
static const uint8_t worked_colors[6][3] = {{255, 0, 0},  {255, 0, 0},     {0, 0, 0},
                                            {84, 84, 84}, {171, 171, 171}, {255, 255, 255}};

static void spec_worked_example_decodes_to_the_stated_colours(void) {
    bytes p = {0};
    worked_example(&p);
    CHECK_EQ_U64(p.size, 72);
    size_t size;
    uint8_t *file = file_with_payload(6, &p, &size);
    svdag_error e;
    svdag_reader *r = test_open(file, size, &e);
    CHECK(r != NULL);
    if (r) {
        uint8_t out[18];
        CHECK_RESULT(svdag_reader_attribute_range(r, 0, 0, 6, out, sizeof out), SVDAG_OK);
        CHECK(memcmp(out, worked_colors, sizeof out) == 0);
        for (uint64_t i = 0; i < 6; i++) {
            uint8_t one[3];
            CHECK_RESULT(svdag_reader_attribute(r, 0, i, one, 3), SVDAG_OK);
            CHECK(memcmp(one, worked_colors[i], 3) == 0);
        }
        svdag_reader_close(r);
    } else {
        fprintf(stderr, "  open failed: %s [%s]\n", e.message, e.rule);
    }
    free(file);
    bytes_free(&p);
}

/* The bytes of the dump in the spec's fenced block `fence` (offset: hex
 * bytes ; comment lines, each continuing the one before). */
static bool spec_dump(const char *fence_name, bytes *got) {
    FILE *f = fopen(SVDAG_SPEC, "rb");
    CHECK(f != NULL);
    if (!f) return false;
    static char text[1 << 20];
    size_t n = fread(text, 1, sizeof text - 1, f);
    fclose(f);
    text[n] = 0;
    char fence[64];
    snprintf(fence, sizeof fence, "\n```%s\n", fence_name);
    const char *p = strstr(text, fence);
    CHECK(p != NULL);
    if (!p) return false;
    p += strlen(fence);
    uint64_t expected_offset = 0;
    while (*p && strncmp(p, "```", 3) != 0) {
        const char *colon = strchr(p, ':'), *end = strchr(p, '\n');
        if (!colon || !end) break;
        unsigned long offset = strtoul(p, NULL, 16);
        CHECK_EQ_U64(offset, expected_offset); /* each line continues the one before */
        const char *q = colon + 1;
        while (q < end && *q != ';') {
            while (q < end && *q == ' ') q++;
            if (q >= end || *q == ';') break;
            unsigned v;
            if (sscanf(q, "%2x", &v) != 1) break;
            bytes_u8(got, (uint8_t)v);
            expected_offset++;
            q += 2;
        }
        p = end + 1;
    }
    return true;
}

/* The dump in spec 9.6 is the same bytes (stream header + payload). */
static void spec_dump_matches_the_hand_built_bytes(void) {
    bytes got = {0}, payload = {0}, want = {0};
    if (spec_dump("svdag-native-payload", &got)) {
        worked_example(&payload);
        test_coded_stream(&want, 3, COLOR_SRGB, 0, 6, &payload);
        CHECK_EQ_U64(got.size, want.size);
        CHECK(got.size == want.size && memcmp(got.data, want.data, want.size) == 0);
    }
    bytes_free(&got);
    bytes_free(&want);
    bytes_free(&payload);
}

/* ---- the worked example with a literal block [NAT-012] ---------------- */
/* 5 colours, endpoint bits 4-5-4 (13 bits a colour code):
 *   block 0: colours 0-1, bpw 0, codes (15, 0, 8) = (255, 0, 136)
 *   block 1: colours 2-4, literal: (12, 34, 56), (255, 0, 128), (7, 7, 7)
 * The literal record starts at bit 13, so its bytes straddle the stream's. */
static void literal_example(bytes *p) {
    bytes_u8(p, 4);
    bytes_u8(p, 5);
    bytes_u8(p, 4);
    bytes_u8(p, 6); /* page_shift */
    bytes_u32(p, 0);
    bytes_u64(p, 2);  /* block_count */
    bytes_u64(p, 2);  /* descriptor_bytes */
    bytes_u64(p, 85); /* bit_count: 13 + 3 * 24 */
    bytes_u64(p, 0);  /* page 0 */
    bytes_u32(p, 0);
    bytes_u32(p, 0);
    bytes_u8(p, 0x08);       /* bpw 0, 2 colours */
    bytes_u8(p, 7 | 2 << 3); /* bpw field 7: literal, 3 colours */
    bytes_pad8(p);
    /* LSB first: R 15 (4 bits), G 0 (5), B 8 (4), then 9 literal bytes. */
    uint64_t acc = 15 | 0 << 4 | 8u << 9;
    uint32_t fill = 13;
    static const uint8_t lit[9] = {12, 34, 56, 255, 0, 128, 7, 7, 7};
    bytes stream = {0};
    for (int i = 0; i < 9; i++) {
        acc |= (uint64_t)lit[i] << fill;
        fill += 8;
        while (fill >= 8) {
            bytes_u8(&stream, (uint8_t)acc);
            acc >>= 8;
            fill -= 8;
        }
    }
    if (fill) bytes_u8(&stream, (uint8_t)acc);
    CHECK_EQ_U64(stream.size, 11);
    bytes_raw(p, stream.data, stream.size);
    bytes_free(&stream);
    bytes_pad8(p);
    for (int i = 0; i < 8; i++) bytes_u8(p, 0); /* slack */
}

static const uint8_t literal_colors[5][3] = {
    {255, 0, 136}, {255, 0, 136}, {12, 34, 56}, {255, 0, 128}, {7, 7, 7}};

static void spec_literal_example_decodes_and_matches_the_dump(void) {
    bytes p = {0}, got = {0}, want = {0};
    literal_example(&p);
    CHECK_EQ_U64(p.size, 80);
    if (spec_dump("svdag-native-literal-payload", &got)) {
        test_coded_stream(&want, 3, COLOR_SRGB, 0, 5, &p);
        CHECK_EQ_U64(got.size, want.size);
        CHECK(got.size == want.size && memcmp(got.data, want.data, want.size) == 0);
    }
    size_t size;
    uint8_t *file = file_with_payload(5, &p, &size);
    svdag_error e;
    svdag_reader *r = test_open(file, size, &e);
    CHECK(r != NULL);
    if (r) {
        uint8_t out[15];
        CHECK_RESULT(svdag_reader_attribute_range(r, 0, 0, 5, out, sizeof out), SVDAG_OK);
        CHECK(memcmp(out, literal_colors, sizeof out) == 0);
        uint64_t idx[5] = {4, 0, 2, 3, 1};
        uint8_t batch[15];
        CHECK_RESULT(svdag_reader_attribute_batch(r, 0, idx, 5, batch, sizeof batch), SVDAG_OK);
        for (int i = 0; i < 5; i++) {
            uint8_t one[3];
            CHECK_RESULT(svdag_reader_attribute(r, 0, idx[i], one, 3), SVDAG_OK);
            CHECK(memcmp(one, literal_colors[idx[i]], 3) == 0);
            CHECK(memcmp(batch + 3 * i, literal_colors[idx[i]], 3) == 0);
        }
        svdag_reader_close(r);
    } else {
        fprintf(stderr, "  open failed: %s [%s]\n", e.message, e.rule);
    }
    free(file);
    /* One literal colour bit short, or one too many: the records no longer
     * fill bit_count [NAT-009]; field 6 is not a kind [NAT-007]. */
    static const struct {
        size_t offset;
        uint8_t value;
        const char *rule;
    } cases[] = {{24, 84, "NAT-009"}, {24, 86, "NAT-009"}, {49, 6 | 2 << 3, "NAT-007"}};
    for (size_t c = 0; c < sizeof cases / sizeof cases[0]; c++) {
        bytes q = {0};
        literal_example(&q);
        q.data[cases[c].offset] = cases[c].value;
        file = file_with_payload(5, &q, &size);
        r = test_open(file, size, &e);
        CHECK(r == NULL);
        if (!r && strcmp(e.rule, cases[c].rule) != 0) {
            fprintf(stderr, "  case %zu: rule %s, expected %s (%s)\n", c, e.rule, cases[c].rule,
                    e.message);
            test_failures++;
        }
        svdag_reader_close(r);
        free(file);
        bytes_free(&q);
    }
    bytes_free(&p);
    bytes_free(&got);
    bytes_free(&want);
}

/* Each corruption of the worked example and the rule it breaks. */
static void corrupt_payloads_are_rejected_with_their_rule(void) {
    static const struct {
        size_t offset;
        uint8_t value;
        const char *rule;
    } cases[] = {
        {0, 3, "NAT-002"},     /* endpoint bits below 4 */
        {1, 9, "NAT-002"},     /* endpoint bits above 8 */
        {3, 5, "NAT-003"},     /* page_shift below 6 */
        {3, 25, "NAT-003"},    /* page_shift above 24 */
        {5, 1, "NAT-004"},     /* reserved byte */
        {8, 3, "NAT-009"},     /* block_count 3: more than the descriptors describe */
        {8, 1, "NAT-009"},     /* block_count 1: colours left over */
        {16, 3, "NAT-009"},    /* descriptor_bytes 3: one byte left over */
        {24, 57, "NAT-009"},   /* bit_count 57: the records use 56 */
        {24, 200, "NAT-005"},  /* bit_count 200: past the payload */
        {32, 1, "NAT-010"},    /* page 0 bit offset */
        {40, 1, "NAT-010"},    /* page 0 descriptor offset */
        {44, 1, "NAT-010"},    /* page 0 block offset */
        {48, 0x0E, "NAT-007"}, /* descriptor 0: bpw 6 */
        {49, 0x3A, "NAT-009"}, /* descriptor 1: length 8, past the 6 colours */
        {49, 0xF2, "NAT-006"}, /* descriptor 1: code 30 needs a second byte */
        {50, 1, "NAT-011"},    /* descriptor padding */
        {63, 1, "NAT-011"},    /* bit-stream padding */
        {70, 1, "NAT-011"},    /* slack */
    };
    for (size_t c = 0; c < sizeof cases / sizeof cases[0]; c++) {
        bytes p = {0};
        worked_example(&p);
        p.data[cases[c].offset] = cases[c].value;
        size_t size;
        uint8_t *file = file_with_payload(6, &p, &size);
        svdag_error e;
        svdag_reader *r = test_open(file, size, &e);
        CHECK(r == NULL);
        if (r) {
            fprintf(stderr, "  case %zu (byte %zu = %u) was accepted\n", c, cases[c].offset,
                    cases[c].value);
            svdag_reader_close(r);
        } else if (strcmp(e.rule, cases[c].rule) != 0) {
            fprintf(stderr, "  case %zu (byte %zu = %u): rule %s, expected %s (%s)\n", c,
                    cases[c].offset, cases[c].value, e.rule, cases[c].rule, e.message);
            test_failures++;
        }
        free(file);
        bytes_free(&p);
    }
    /* bit_count 52: bits 52..55 of the last stream byte are left over and
     * set (0xE4 >> 4). */
    bytes p = {0};
    worked_example(&p);
    p.data[24] = 52;
    size_t size;
    uint8_t *file = file_with_payload(6, &p, &size);
    svdag_error e;
    svdag_reader *r = test_open(file, size, &e);
    CHECK(r == NULL);
    if (!r) CHECK(strcmp(e.rule, "NAT-011") == 0);
    svdag_reader_close(r);
    free(file);
    bytes_free(&p);
}

static void every_truncation_of_a_payload_is_rejected(void) {
    bytes p = {0};
    worked_example(&p);
    for (size_t len = 0; len < p.size; len++) {
        bytes t = {0};
        bytes_raw(&t, p.data, len);
        size_t size;
        uint8_t *file = file_with_payload(6, &t, &size);
        svdag_error e;
        svdag_reader *r = test_open(file, size, &e);
        CHECK(r == NULL);
        if (r) {
            fprintf(stderr, "  truncation to %zu bytes accepted\n", len);
            svdag_reader_close(r);
        }
        free(file);
        bytes_free(&t);
    }
    bytes_free(&p);
}

/* ---- encoder round trips ------------------------------------------------- */

/* Encodes n colours with the native codec and returns the opened reader. */
static svdag_reader *encode_native(const uint8_t *rgb, uint64_t n, svdag_color_metric metric,
                                   double max_error, uint32_t threads, uint8_t **out_file,
                                   size_t *out_size) {
    test_file f;
    if (!test_geometry_file(n, rgb, SVDAG_ATTRIBUTES_LEAF, &f)) return NULL;
    size_t raw_size;
    uint8_t *raw = test_file_assemble(&f, &raw_size);
    test_file_free(&f);
    svdag_error e;
    svdag_reader *src = test_open(raw, raw_size, &e);
    if (!src) {
        free(raw);
        return NULL;
    }
    svdag_reencode_options o = {.struct_size = sizeof o};
    svdag_color_encode_options o_color = {.struct_size = sizeof o_color};
    o.color = &o_color;
    o_color.codec = SVDAG_COLOR_NATIVE;
    o_color.metric = metric;
    o_color.max_error = max_error;
    o_color.thread_count = threads;
    void *data = NULL;
    size_t size = 0;
    svdag_result res = svdag_reencode_memory(src, &o, &data, &size, &e);
    svdag_reader_close(src);
    free(raw);
    CHECK_RESULT(res, SVDAG_OK);
    if (res) {
        fprintf(stderr, "  reencode: %s\n", e.message);
        return NULL;
    }
    uint8_t *copy = malloc(size);
    memcpy(copy, data, size);
    svdag_buffer_free(NULL, data, size);
    svdag_reader *r = test_open(copy, size, &e);
    if (!r) fprintf(stderr, "  open of the native file: %s [%s]\n", e.message, e.rule);
    *out_file = copy;
    *out_size = size;
    return r;
}

/* Colours like a voxelized texture: smooth gradients with fine noise, plus
 * the codec-test mix of constant runs, ramps and pure noise. */
static void texture_like_colors(uint8_t *rgb, size_t n, uint64_t seed) {
    test_colors(rgb, n / 2, seed);
    for (size_t i = n / 2; i < n; i++) {
        double t = (double)(i - n / 2);
        for (int c = 0; c < 3; c++) {
            double v = 128 + 90 * sin(t * (0.002 + 0.001 * c)) + 20 * sin(t * 0.05 + c) +
                       (double)(test_rand(&seed) % 7) - 3;
            rgb[3 * i + c] = (uint8_t)(v < 0 ? 0 : v > 255 ? 255 : v);
        }
    }
}

static void round_trip_meets_the_bound_for_every_colour(void) {
    const uint64_t n = 140000; /* three 65536-colour runs, a partial last one */
    uint8_t *rgb = malloc(3 * n), *out = malloc(3 * n);
    texture_like_colors(rgb, n, 7);
    static const double bounds[] = {0, 0.004, 0.02, 0.05, 0.12};
    for (size_t b = 0; b < sizeof bounds / sizeof bounds[0]; b++) {
        for (int metric = 0; metric < 2; metric++) {
            uint8_t *file;
            size_t size;
            svdag_reader *r =
                encode_native(rgb, n, (svdag_color_metric)metric, bounds[b], 2, &file, &size);
            CHECK(r != NULL);
            if (!r) continue;
            CHECK_RESULT(svdag_reader_attribute_range(r, 0, 0, n, out, 3 * n), SVDAG_OK);
            double limit = bounds[b] * 255.0, sse = 0;
            uint64_t bad = 0;
            for (uint64_t i = 0; i < n; i++) {
                uint32_t e2 = test_error2(rgb + 3 * i, out + 3 * i);
                sse += e2;
                if (metric == SVDAG_METRIC_MAX_RGB && (double)e2 > limit * limit) bad++;
            }
            CHECK_EQ_U64(bad, 0);
            /* RMS per block implies RMS over the stream. */
            CHECK(sse <= limit * limit * (double)n + 1e-9);
            if (bounds[b] == 0) CHECK(sse == 0);
            svdag_reader_close(r);
            free(file);
        }
    }
    free(rgb);
    free(out);
}

/* Sizes at the edges: one colour, exactly one run of 65536, one more. */
static void edge_sizes_round_trip(void) {
    static const uint64_t sizes[] = {1, 2, 31, 65536, 65537};
    for (size_t k = 0; k < sizeof sizes / sizeof *sizes; k++) {
        uint64_t n = sizes[k];
        uint8_t *rgb = malloc(3 * n), *out = malloc(3 * n);
        texture_like_colors(rgb, n, 100 + k);
        for (int metric = 0; metric < 2; metric++) {
            uint8_t *file;
            size_t size;
            svdag_reader *r =
                encode_native(rgb, n, (svdag_color_metric)metric, 0.03, 3, &file, &size);
            CHECK(r != NULL);
            if (!r) continue;
            CHECK_RESULT(svdag_reader_attribute_range(r, 0, 0, n, out, 3 * n), SVDAG_OK);
            double limit2 = 0.03 * 255.0 * 0.03 * 255.0, sse = 0;
            for (uint64_t i = 0; i < n; i++) {
                uint32_t e2 = test_error2(rgb + 3 * i, out + 3 * i);
                sse += e2;
                if (metric == SVDAG_METRIC_MAX_RGB) CHECK((double)e2 <= limit2);
            }
            CHECK(sse <= limit2 * (double)n);
            svdag_reader_close(r);
            free(file);
        }
        free(rgb);
        free(out);
    }
}

static void encoding_is_the_same_for_any_thread_count(void) {
    const uint64_t n = 200000; /* four runs: threads 3 and 7 split them unevenly */
    uint8_t *rgb = malloc(3 * n);
    texture_like_colors(rgb, n, 11);
    uint8_t *first = NULL;
    size_t first_size = 0;
    static const uint32_t threads[] = {1, 2, 3, 7};
    for (size_t t = 0; t < 4; t++) {
        uint8_t *file;
        size_t size;
        svdag_reader *r =
            encode_native(rgb, n, SVDAG_METRIC_RMS_RGB, 0.02, threads[t], &file, &size);
        CHECK(r != NULL);
        svdag_reader_close(r);
        if (!r) continue;
        if (!first) {
            first = file;
            first_size = size;
        } else {
            CHECK(size == first_size && memcmp(file, first, size) == 0);
            free(file);
        }
    }
    free(first);
    free(rgb);
}

static void single_and_sorted_decodes_match_the_whole_stream(void) {
    const uint64_t n = 150000;
    uint8_t *rgb = malloc(3 * n), *all = malloc(3 * n);
    texture_like_colors(rgb, n, 3);
    uint8_t *file;
    size_t size;
    svdag_reader *r = encode_native(rgb, n, SVDAG_METRIC_MAX_RGB, 0.03, 1, &file, &size);
    CHECK(r != NULL);
    if (r) {
        CHECK_RESULT(svdag_reader_attribute_range(r, 0, 0, n, all, 3 * n), SVDAG_OK);
        /* Sorted with gaps and repeats, then unsorted. */
        size_t m = 40000;
        uint64_t *idx = malloc(sizeof *idx * m);
        uint8_t *got = malloc(3 * m);
        uint64_t seed = 5, at = 0;
        for (size_t i = 0; i < m; i++) {
            at += test_rand(&seed) % 8;
            idx[i] = at % n;
        }
        CHECK_RESULT(svdag_reader_attribute_batch(r, 0, idx, m, got, 3 * m), SVDAG_OK);
        size_t wrong = 0;
        for (size_t i = 0; i < m; i++) wrong += memcmp(got + 3 * i, all + 3 * idx[i], 3) != 0;
        for (size_t i = 0; i < m; i++) idx[i] = test_rand(&seed) % n;
        CHECK_RESULT(svdag_reader_attribute_batch(r, 0, idx, m, got, 3 * m), SVDAG_OK);
        for (size_t i = 0; i < m; i++) wrong += memcmp(got + 3 * i, all + 3 * idx[i], 3) != 0;
        for (size_t i = 0; i < 2000; i++) {
            uint8_t one[3];
            CHECK_RESULT(svdag_reader_attribute(r, 0, idx[i], one, 3), SVDAG_OK);
            wrong += memcmp(one, all + 3 * idx[i], 3) != 0;
        }
        /* Ranges that start and end inside blocks. */
        for (uint64_t first = 0; first + 1000 < n; first += 12345) {
            CHECK_RESULT(svdag_reader_attribute_range(r, 0, first, 777, got, 3 * 777), SVDAG_OK);
            wrong += memcmp(got, all + 3 * first, 3 * 777) != 0;
        }
        CHECK_EQ_U64(wrong, 0);
        free(idx);
        free(got);
        svdag_reader_close(r);
        free(file);
    }
    free(rgb);
    free(all);
}

static void every_single_byte_corruption_of_a_native_file_is_detected_or_harmless(void) {
    /* The section checksum catches corruption; with checksums skipped the
     * payload checks must still keep the decoders inside the payload. */
    const uint64_t n = 3000;
    uint8_t *rgb = malloc(3 * n), *out = malloc(3 * n);
    texture_like_colors(rgb, n, 9);
    uint8_t *file;
    size_t size;
    svdag_reader *r = encode_native(rgb, n, SVDAG_METRIC_RMS_RGB, 0.03, 1, &file, &size);
    CHECK(r != NULL);
    svdag_reader_close(r);
    test_file f;
    if (r && test_file_parse(file, size, &f)) {
        size_t s = 0;
        while (s < f.n && f.s[s].type != TYPE_NATIVE) s++;
        CHECK(s < f.n);
        if (s < f.n) {
            size_t len = f.s[s].data.size;
            for (size_t at = 32; at < len; at++) {
                for (int flip = 0; flip < 2; flip++) {
                    uint8_t saved = f.s[s].data.data[at];
                    f.s[s].data.data[at] = flip ? (uint8_t)(saved ^ 0x80) : (uint8_t)(saved + 1);
                    size_t csize;
                    uint8_t *cfile = test_file_assemble(&f, &csize);
                    svdag_error e;
                    svdag_reader *c = test_open(cfile, csize, &e);
                    if (c) { /* structurally valid: must decode without leaving the payload */
                        CHECK_RESULT(svdag_reader_attribute_range(c, 0, 0, n, out, 3 * n),
                                     SVDAG_OK);
                        svdag_reader_close(c);
                    } else {
                        CHECK(e.rule[0] != 0);
                    }
                    free(cfile);
                    f.s[s].data.data[at] = saved;
                }
            }
        }
        test_file_free(&f);
    }
    free(file);
    free(rgb);
    free(out);
}

int main(int argc, char **argv) {
    static const test_case tests[] = {
        {"spec_worked_example_decodes_to_the_stated_colours",
         spec_worked_example_decodes_to_the_stated_colours},
        {"spec_dump_matches_the_hand_built_bytes", spec_dump_matches_the_hand_built_bytes},
        {"spec_literal_example_decodes_and_matches_the_dump",
         spec_literal_example_decodes_and_matches_the_dump},
        {"corrupt_payloads_are_rejected_with_their_rule",
         corrupt_payloads_are_rejected_with_their_rule},
        {"every_truncation_of_a_payload_is_rejected", every_truncation_of_a_payload_is_rejected},
        {"round_trip_meets_the_bound_for_every_colour",
         round_trip_meets_the_bound_for_every_colour},
        {"edge_sizes_round_trip", edge_sizes_round_trip},
        {"encoding_is_the_same_for_any_thread_count", encoding_is_the_same_for_any_thread_count},
        {"single_and_sorted_decodes_match_the_whole_stream",
         single_and_sorted_decodes_match_the_whole_stream},
        {"every_single_byte_corruption_of_a_native_file_is_detected_or_harmless",
         every_single_byte_corruption_of_a_native_file_is_detected_or_harmless},
    };
    return test_main(argc, argv, tests, sizeof tests / sizeof tests[0]);
}
