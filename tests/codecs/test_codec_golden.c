/* legacy-ib and fixed-ia golden bytes, built BY HAND from the layout of
 * spec 9.4 / 9.5 (not by the library's encoder): every word below is
 * written out with its fields in the comment, and every expected colour is
 * worked out from the reconstruction rules [LEG-020] .. [LEG-022]. The same
 * payloads, corrupted one field at a time, must be rejected with the rule
 * they break. */
#define SVDAG_EXPERIMENTAL /* re-encoding, traversal */
#include "testing_file.h"

#define COLOR_SRGB 1

/* A file of n voxels whose stream 0 is the given coded section. */
static uint8_t *file_with_payload(uint64_t n, uint32_t type, const bytes *payload,
                                  size_t *out_size) {
    test_file f;
    if (!test_geometry_file(n, NULL, SVDAG_ATTRIBUTES_LEAF, &f)) return NULL;
    test_file_drop_streams(&f);
    bytes s = {0};
    test_coded_stream(&s, 3, COLOR_SRGB, 0, n, payload);
    test_file_add(&f, type, 0, &s);
    uint8_t *file = test_file_assemble(&f, out_size);
    test_file_free(&f);
    return file;
}

/* ---- golden A: one macro block, bpw 0 (sentinel) and bpw 1..4 --------- */
/* 12 colours, 5 blocks:
 *   block 0: colours 0-1, bpw 0: RGB 10-12-10 (1023, 2048, 0)
 *   block 1: colours 2-4, bpw 1, endpoints RGB565 (31,0,0) (0,63,0), weights 1 0 1
 *   block 2: colours 5-6, bpw 2, endpoints black, white, weights 1 2
 *   block 3: colours 7-8, bpw 3, endpoints (10,20,30) (20,40,5), weights 3 6
 *   block 4: colours 9-11, bpw 4, endpoints (1,2,3) (31,62,29), weights 0 7 15
 * Weight bits, MSB first from bit 0 of word 0:
 *   1 0 1 | 01 10 | 011 110 | 0000 0111 1111  (25 bits) then 7 zero bits
 *   = 1010 1100 1111 0000 0011 1111 1000 0000 = 0xACF03F80 */
static void golden_a(bytes *p) {
    bytes_u64(p, 1);           /* macro_count = ceil(12 / 16384) */
    bytes_u64(p, 5);           /* block_count */
    bytes_u64(p, 1);           /* weight_word_count */
    bytes_u64(p, 0);           /* macro 0: first block header 0 */
    bytes_u64(p, 0);           /* macro 0: first weight bit 0 */
    bytes_u32(p, 0xFFFF0000u); /* header 0: start 0, bits 14-15 0, offset 0xFFFF = bpw 0 */
    bytes_u32(p, 0x00000002u); /* header 1: start 2, bpw-1 = 0, offset 0 */
    bytes_u32(p, 0x00034005u); /* header 2: start 5, bpw-1 = 1 (bit 14), offset 3 */
    bytes_u32(p, 0x00078007u); /* header 3: start 7, bpw-1 = 2 (bit 15), offset 7 */
    bytes_u32(p, 0x000DC009u); /* header 4: start 9, bpw-1 = 3, offset 13 */
    bytes_u32(p, 0x002003FFu); /* colour 0: R10 1023 | G12 2048 << 10 | B10 0 << 22 */
    bytes_u32(p, 0x07E0001Fu); /* colour 1: e0 = 0x001F (R 31), e1 = 0x07E0 (G 63) */
    bytes_u32(p, 0xFFFF0000u); /* colour 2: e0 = 0x0000 black, e1 = 0xFFFF white */
    bytes_u32(p, 0x2D14F28Au); /* colour 3: e0 = 10 | 20<<5 | 30<<11, e1 = 20 | 40<<5 | 5<<11 */
    bytes_u32(p, 0xEFDF1841u); /* colour 4: e0 = 1 | 2<<5 | 3<<11, e1 = 31 | 62<<5 | 29<<11 */
    bytes_u32(p, 0xACF03F80u); /* weights */
    bytes_pad8(p);             /* 84 -> 88 bytes */
}

/* Expected 8-bit colours. Expansion: R/B (v<<3)|(v>>2), G (v<<2)|(v>>4);
 * interpolation (e0*(D-w) + e1*w + D/2) / D with D = 2^bpw - 1;
 * bpw 0: R (r*255+511)/1023, G (g*255+2047)/4095, B as R. */
static const uint8_t golden_a_colors[12][3] = {
    {255, 128, 0},   {255, 128, 0},                    /* (2048*255+2047)/4095 = 128 */
    {0, 255, 0},     {255, 0, 0},     {0, 255, 0},     /* w = 1, 0, 1 */
    {85, 85, 85},    {170, 170, 170},                  /* (255*1 + 1)/3 = 85, (510 + 1)/3 = 170 */
    {118, 116, 159}, {153, 150, 70},                   /* e0 (82,81,247) e1 (165,162,41), D 7 */
    {8, 8, 24},      {123, 121, 124}, {255, 251, 239}, /* e0 (8,8,24) e1 (255,251,239), D 15 */
};

static void check_all(const svdag_reader *r, uint64_t n, const uint8_t *expected) {
    uint8_t *all = malloc(3 * n);
    CHECK_RESULT(svdag_reader_attribute_range(r, 0, 0, n, all, 3 * n), SVDAG_OK);
    CHECK(memcmp(all, expected, 3 * n) == 0);
    uint64_t *idx = malloc(8 * n);
    for (uint64_t i = 0; i < n; i++) idx[i] = i;
    uint8_t *batch = malloc(3 * n);
    CHECK_RESULT(svdag_reader_attribute_batch(r, 0, idx, n, batch, 3 * n), SVDAG_OK);
    CHECK(memcmp(batch, expected, 3 * n) == 0);
    for (uint64_t i = 0; i < n; i++) idx[i] = n - 1 - i; /* descending: still correct */
    CHECK_RESULT(svdag_reader_attribute_batch(r, 0, idx, n, batch, 3 * n), SVDAG_OK);
    for (uint64_t i = 0; i < n; i++)
        CHECK(memcmp(batch + 3 * i, expected + 3 * (n - 1 - i), 3) == 0);
    uint64_t step = n > 5000 ? 97 : 1;
    for (uint64_t i = 0; i < n; i += step) {
        uint8_t c[3];
        CHECK_RESULT(svdag_reader_attribute(r, 0, i, c, 3), SVDAG_OK);
        if (memcmp(c, expected + 3 * i, 3) != 0) {
            fprintf(stderr, "element %llu: %u %u %u, expected %u %u %u\n", (unsigned long long)i,
                    c[0], c[1], c[2], expected[3 * i], expected[3 * i + 1], expected[3 * i + 2]);
            CHECK(0);
            break;
        }
    }
    uint8_t c[3];
    CHECK_RESULT(svdag_reader_attribute(r, 0, n, c, 3), SVDAG_ERR_OUT_OF_BOUNDS);
    free(all);
    free(idx);
    free(batch);
}

static void legacy_golden_bpw0_to_4_decode_exactly(void) {
    bytes p = {0};
    golden_a(&p);
    CHECK_EQ_U64(p.size, 88);
    size_t size;
    uint8_t *file = file_with_payload(12, 0x30, &p, &size);
    svdag_error e;
    svdag_reader *r = test_open(file, size, &e);
    CHECK(r != NULL);
    if (!r) fprintf(stderr, "open: %s [%s]\n", e.message, e.rule);
    if (r) {
        svdag_attribute_stream_info si = {.struct_size = sizeof si};
        CHECK_RESULT(svdag_reader_attribute_stream(r, 0, &si), SVDAG_OK);
        CHECK(si.color_codec == SVDAG_COLOR_LEGACY_IB && si.data == NULL && si.decodable);
        CHECK_EQ_U64(si.element_count, 12);
        check_all(r, 12, &golden_a_colors[0][0]);
    }
    svdag_reader_close(r);
    free(file);
    bytes_free(&p);
}

/* ---- golden B: a macro-block boundary, a weight across two words ------- */
/* 16387 colours: macro block 0 = colours 0..16383, macro block 1 = 3 more.
 *   macro 0: block 0 colours 0..16353 bpw 0 (R10 0, G12 4095, B10 1023);
 *            block 1 colours 16354..16383 bpw 1, black..white, weights 1,0,1,0,...
 *            (30 bits: stream bits 0..29)
 *   macro 1: first header 2, first weight bit 30;
 *            block 2 local 0..2 bpw 2, black..white, weights 3 0 2:
 *            stream bits 30..35, across words 0 and 1.
 *   word 0 = "10" x 15 then "11"                     = 0xAAAAAAAB
 *   word 1 = "00" "10" then zeros                    = 0x20000000 */
static void golden_b(bytes *p) {
    bytes_u64(p, 2);           /* macro_count = ceil(16387 / 16384) */
    bytes_u64(p, 3);           /* block_count */
    bytes_u64(p, 2);           /* weight_word_count */
    bytes_u64(p, 0);           /* macro 0: first header */
    bytes_u64(p, 0);           /* macro 0: first weight bit */
    bytes_u64(p, 2);           /* macro 1: first header */
    bytes_u64(p, 30);          /* macro 1: first weight bit */
    bytes_u32(p, 0xFFFF0000u); /* header 0: start 0, bpw 0 */
    bytes_u32(p, 0x00003FE2u); /* header 1: start 16354 = 0x3FE2, bpw 1, offset 0 */
    bytes_u32(p, 0x00004000u); /* header 2: start 0, bpw 2 (bpw-1 = 1 at bit 14), offset 0 */
    bytes_u32(p, 0xFFFFFC00u); /* colour 0: R 0 | G 4095 << 10 | B 1023 << 22 */
    bytes_u32(p, 0xFFFF0000u); /* colour 1: black, white */
    bytes_u32(p, 0xFFFF0000u); /* colour 2: black, white */
    bytes_u32(p, 0xAAAAAAABu); /* weights word 0 */
    bytes_u32(p, 0x20000000u); /* weights word 1 */
    bytes_pad8(p);
}

static uint8_t *golden_b_colors(void) {
    uint64_t n = 16387;
    uint8_t *c = malloc(3 * n);
    for (uint64_t i = 0; i < 16354; i++) {
        c[3 * i] = 0;
        c[3 * i + 1] = 255;
        c[3 * i + 2] = 255;
    }
    for (uint64_t i = 16354; i < 16384; i++) memset(c + 3 * i, (i - 16354) % 2 ? 0 : 255, 3);
    memset(c + 3 * 16384, 255, 3); /* w 3 */
    memset(c + 3 * 16385, 0, 3);   /* w 0 */
    memset(c + 3 * 16386, 170, 3); /* w 2: (255*2 + 1) / 3 = 170 */
    return c;
}

static void legacy_golden_macro_block_boundary(void) {
    bytes p = {0};
    golden_b(&p);
    size_t size;
    uint8_t *file = file_with_payload(16387, 0x30, &p, &size);
    svdag_error e;
    svdag_reader *r = test_open(file, size, &e);
    CHECK(r != NULL);
    if (!r) fprintf(stderr, "open: %s [%s]\n", e.message, e.rule);
    uint8_t *expected = golden_b_colors();
    if (r) check_all(r, 16387, expected);
    svdag_reader_close(r);
    free(expected);
    free(file);
    bytes_free(&p);
}

/* ---- golden C: a multiple of 2^14 colours --------------------------- */
/* 32768 colours = exactly 2 macro blocks. The published code would add a
 * third, empty macro block; the spec has ceil(n / 2^14) = 2 [LEG-001]. */
static void golden_c(bytes *p, int published_defect) {
    bytes_u64(p, published_defect ? 3 : 2); /* macro_count */
    bytes_u64(p, published_defect ? 3 : 2); /* block_count */
    bytes_u64(p, 0);                        /* no weights */
    bytes_u64(p, 0);                        /* macro 0: header 0 */
    bytes_u64(p, 0);
    bytes_u64(p, 1); /* macro 1: header 1 */
    bytes_u64(p, 0);
    if (published_defect) {
        bytes_u64(p, 2); /* macro 2: header 2, for no colours */
        bytes_u64(p, 0);
    }
    bytes_u32(p, 0xFFFF0000u); /* header 0: bpw 0 */
    bytes_u32(p, 0xFFFF0000u); /* header 1: bpw 0 */
    if (published_defect) bytes_u32(p, 0xFFFF0000u);
    bytes_u32(p, 0x00000000u); /* colour 0: black */
    bytes_u32(p, 0xFFFFFFFFu); /* colour 1: white (1023, 4095, 1023) */
    if (published_defect) bytes_u32(p, 0);
    bytes_pad8(p);
}

static void legacy_golden_exact_multiple_of_macro_size(void) {
    bytes p = {0};
    golden_c(&p, 0);
    size_t size;
    uint8_t *file = file_with_payload(32768, 0x30, &p, &size);
    svdag_error e;
    svdag_reader *r = test_open(file, size, &e);
    CHECK(r != NULL);
    uint8_t *expected = malloc(3 * 32768);
    memset(expected, 0, 3 * 16384);
    memset(expected + 3 * 16384, 255, 3 * 16384);
    if (r) check_all(r, 32768, expected);
    svdag_reader_close(r);
    free(file);
    bytes_free(&p);
    /* The published layout with an empty last macro block is refused. */
    golden_c(&p, 1);
    file = file_with_payload(32768, 0x30, &p, &size);
    r = test_open(file, size, &e);
    CHECK(r == NULL);
    if (!r) CHECK(strcmp(e.rule, "LEG-001") == 0);
    svdag_reader_close(r);
    free(file);
    bytes_free(&p);
    free(expected);
}

/* The encoder on the same sizes: 2^14 and 2 * 2^14 colours give 1 and 2
 * macro blocks. */
static void legacy_encoder_exact_multiple_gives_no_empty_macro_block(void) {
    for (uint64_t n = 16384; n <= 32768; n += 16384) {
        uint8_t *rgb = malloc(3 * n);
        test_colors(rgb, n, n);
        test_file f;
        CHECK(test_geometry_file(n, rgb, SVDAG_ATTRIBUTES_LEAF, &f));
        size_t size;
        uint8_t *raw = test_file_assemble(&f, &size);
        svdag_reader *r = test_open(raw, size, NULL);
        svdag_reencode_options o = {.struct_size = sizeof o};
        svdag_color_encode_options o_color = {.struct_size = sizeof o_color};
        o.color = &o_color;
        o_color.codec = SVDAG_COLOR_LEGACY_IB;
        o_color.max_error = 0.05;
        void *out = NULL;
        size_t out_size = 0;
        CHECK_RESULT(svdag_reencode_memory(r, &o, &out, &out_size, NULL), SVDAG_OK);
        test_file g;
        CHECK(test_file_parse(out, out_size, &g));
        for (size_t i = 0; i < g.n; i++)
            if (g.s[i].type == 0x30) CHECK_EQ_U64(rd_u64_at(g.s[i].data.data + 32), n / 16384);
        test_file_free(&g);
        svdag_buffer_free(NULL, out, out_size);
        svdag_reader_close(r);
        free(raw);
        test_file_free(&f);
        free(rgb);
    }
}

/* ---- corrupt legacy-ib payloads ------------------------------------- */
static void put32(bytes *p, size_t at, uint32_t v) {
    for (int i = 0; i < 4; i++) p->data[at + i] = (uint8_t)(v >> (8 * i));
}
static void put64(bytes *p, size_t at, uint64_t v) {
    for (int i = 0; i < 8; i++) p->data[at + i] = (uint8_t)(v >> (8 * i));
}

static void expect_rule(const bytes *p, uint64_t n, uint32_t type, const char *rule) {
    size_t size;
    uint8_t *file = file_with_payload(n, type, p, &size);
    svdag_error e;
    memset(&e, 0, sizeof e);
    svdag_reader *r = test_open(file, size, &e);
    CHECK(r == NULL);
    if (r || strcmp(e.rule, rule) != 0) {
        fprintf(stderr, "expected [%s], got %s [%s]: %s\n", rule, r ? "success" : "failure", e.rule,
                e.message);
        CHECK(0);
    }
    svdag_reader_close(r);
    free(file);
}

/* Golden B layout: header 24, macros 24..55, headers 56..67, colours
 * 68..79, weights 80..87. */
static void legacy_corrupt_payloads_are_rejected_with_their_rule(void) {
    bytes p = {0};
    golden_b(&p);
    bytes q = {0};
    /* weights past the weight stream: block 2's offset 40 needs bits
     * 30 + 40 .. 30 + 46 of a 64-bit stream */
    bytes_raw(&q, p.data, p.size);
    put32(&q, 64, 0x00004000u | 40u << 16);
    expect_rule(&q, 16387, 0x30, "LEG-011");
    bytes_free(&q);
    /* headers out of order: block 1 starts at 0, like block 0 */
    bytes_raw(&q, p.data, p.size);
    put32(&q, 60, 0x00000000u);
    expect_rule(&q, 16387, 0x30, "LEG-010");
    bytes_free(&q);
    /* first header of a macro block not 0 */
    bytes_raw(&q, p.data, p.size);
    put32(&q, 56, 0xFFFF0001u);
    expect_rule(&q, 16387, 0x30, "LEG-010");
    bytes_free(&q);
    /* a macro block pointing past the header array */
    bytes_raw(&q, p.data, p.size);
    put64(&q, 40, 7);
    expect_rule(&q, 16387, 0x30, "LEG-003");
    bytes_free(&q);
    /* a macro block with no headers (points at the one before's) */
    bytes_raw(&q, p.data, p.size);
    put64(&q, 40, 0);
    expect_rule(&q, 16387, 0x30, "LEG-003");
    bytes_free(&q);
    /* macro weights starting past the stream */
    bytes_raw(&q, p.data, p.size);
    put64(&q, 48, 1000);
    expect_rule(&q, 16387, 0x30, "LEG-004");
    bytes_free(&q);
    /* wrong macro count */
    bytes_raw(&q, p.data, p.size);
    put64(&q, 0, 1);
    expect_rule(&q, 16387, 0x30, "LEG-001");
    bytes_free(&q);
    /* counts larger than the payload */
    bytes_raw(&q, p.data, p.size);
    put64(&q, 8, 1ull << 60);
    expect_rule(&q, 16387, 0x30, "LEG-002");
    bytes_free(&q);
    /* every truncation of the payload */
    for (size_t cut = 0; cut < p.size; cut += 4) {
        bytes_raw(&q, p.data, cut);
        expect_rule(&q, 16387, 0x30, cut < 24 ? "LEG-001" : "LEG-002");
        bytes_free(&q);
    }
    /* non-zero padding */
    bytes_raw(&q, p.data, p.size);
    bytes_u32(&q, 0);
    bytes_u32(&q, 1);
    expect_rule(&q, 16387, 0x30, "LEG-002");
    bytes_free(&q);
    bytes_free(&p);
}

/* ---- fixed-ia -------------------------------------------------------- */
/* 8 colours, bpw 2, blocks at 0 and 5.
 *   block 0: black .. white, weights 0 1 2 3 0
 *   block 1: (31,0,0) .. (0,0,31), weights 3 2 1
 * weights MSB first: 00 01 10 11 00 | 11 10 01 = 0x1B390000 (16 bits) */
static void golden_fixed(bytes *p) {
    bytes_u32(p, 2);           /* bits_per_weight */
    bytes_u32(p, 0);           /* reserved */
    bytes_u64(p, 2);           /* block_count */
    bytes_u32(p, 0);           /* start 0 */
    bytes_u32(p, 5);           /* start 1 */
    bytes_u32(p, 0xFFFF0000u); /* endpoints 0: black, white */
    bytes_u32(p, 0xF800001Fu); /* endpoints 1: e0 R 31, e1 B 31 (31 << 11) */
    bytes_u32(p, 0x1B390000u); /* weights */
    bytes_pad8(p);
}

static void fixed_ia_golden_decodes_and_corruptions_are_rejected(void) {
    bytes p = {0};
    golden_fixed(&p);
    static const uint8_t expected[8][3] = {
        {0, 0, 0},   {85, 85, 85}, {170, 170, 170}, {255, 255, 255}, {0, 0, 0},
        {0, 0, 255}, {85, 0, 170}, {170, 0, 85}, /* (255*(3-w) + 1)/3 red, (255*w+1)/3 blue */
    };
    size_t size;
    uint8_t *file = file_with_payload(8, 0x31, &p, &size);
    svdag_error e;
    svdag_reader *r = test_open(file, size, &e);
    CHECK(r != NULL);
    if (!r) fprintf(stderr, "open: %s [%s]\n", e.message, e.rule);
    if (r) check_all(r, 8, &expected[0][0]);
    svdag_reader_close(r);
    free(file);
    bytes q = {0};
    bytes_raw(&q, p.data, p.size);
    put32(&q, 0, 9); /* bpw 9 */
    expect_rule(&q, 8, 0x31, "FIA-001");
    bytes_free(&q);
    bytes_raw(&q, p.data, p.size);
    put32(&q, 20, 0); /* second block starts at 0 again */
    expect_rule(&q, 8, 0x31, "FIA-003");
    bytes_free(&q);
    bytes_raw(&q, p.data, p.size);
    put32(&q, 20, 8); /* starts past the colours */
    expect_rule(&q, 8, 0x31, "FIA-003");
    bytes_free(&q);
    bytes_raw(&q, p.data, p.size - 8); /* truncated */
    expect_rule(&q, 8, 0x31, "FIA-002");
    bytes_free(&q);
    bytes_raw(&q, p.data, p.size);
    put64(&q, 8, 1ull << 62);
    expect_rule(&q, 8, 0x31, "FIA-002");
    bytes_free(&q);
    bytes_free(&p);
}

/* ---- stream header rules ---------------------------------------------- */
static void coded_stream_header_rules(void) {
    bytes p = {0};
    golden_a(&p);
    test_file f;
    CHECK(test_geometry_file(12, NULL, SVDAG_ATTRIBUTES_LEAF, &f));
    test_file_drop_streams(&f);
    bytes s = {0};
    test_coded_stream(&s, 3, COLOR_SRGB, 0, 11, &p); /* 11 elements for 12 attributes */
    test_file_add(&f, 0x30, 0, &s);
    size_t size;
    uint8_t *file = test_file_assemble(&f, &size);
    svdag_error e;
    svdag_reader *r = test_open(file, size, &e);
    CHECK(r == NULL && strcmp(e.rule, "CSTR-002") == 0);
    svdag_reader_close(r);
    free(file);
    f.s[f.n - 1].data.data[4] = 1; /* channel type u16 */
    file = test_file_assemble(&f, &size);
    r = test_open(file, size, &e);
    CHECK(r == NULL && strcmp(e.rule, "CSTR-001") == 0);
    svdag_reader_close(r);
    free(file);
    f.s[f.n - 1].data.data[4] = 0;
    f.s[f.n - 1].data.data[0] = 4; /* 4 channels in legacy-ib */
    f.s[f.n - 1].data.data[16] = 12;
    file = test_file_assemble(&f, &size);
    r = test_open(file, size, &e);
    CHECK(r == NULL && strcmp(e.rule, "CSTR-003") == 0);
    svdag_reader_close(r);
    free(file);
    /* A chunked header without a chunk index before it. */
    f.s[f.n - 1].data.data[0] = 3;
    f.s[f.n - 1].data.data[12] = 1;
    file = test_file_assemble(&f, &size);
    r = test_open(file, size, &e);
    CHECK(r == NULL && strcmp(e.rule, "CHK-001") == 0);
    svdag_reader_close(r);
    free(file);
    test_file_free(&f);
    bytes_free(&p);
}

/* The worked example of spec 9.4 is the same bytes as golden A (stream
 * header + payload), read from the ```svdag-payload block. */
static void spec_worked_example_matches_the_golden_bytes(void) {
    FILE *f = fopen(SVDAG_SPEC, "rb");
    CHECK(f != NULL);
    if (!f) return;
    static char text[1 << 20];
    size_t n = fread(text, 1, sizeof text - 1, f);
    fclose(f);
    text[n] = 0;
    const char *p = strstr(text, "\n```svdag-payload\n");
    CHECK(p != NULL);
    if (!p) return;
    p += strlen("\n```svdag-payload\n");
    bytes got = {0};
    while (*p && strncmp(p, "```", 3) != 0) {
        const char *colon = strchr(p, ':'), *end = strchr(p, '\n');
        if (!colon || !end) break;
        const char *q = colon + 1;
        while (q < end && *q != ';') {
            while (q < end && *q == ' ') q++;
            if (q >= end || *q == ';') break;
            unsigned v;
            if (sscanf(q, "%2x", &v) != 1) break;
            bytes_u8(&got, (uint8_t)v);
            q += 2;
        }
        p = end + 1;
    }
    bytes payload = {0}, want = {0};
    golden_a(&payload);
    test_coded_stream(&want, 3, COLOR_SRGB, 0, 12, &payload);
    CHECK_EQ_U64(got.size, want.size);
    CHECK(got.size == want.size && memcmp(got.data, want.data, want.size) == 0);
    bytes_free(&got);
    bytes_free(&want);
    bytes_free(&payload);
}

/* With checksums skipped, every damaged payload byte is either rejected
 * by a structural rule or decodes (to some colours) without touching memory
 * outside the payload: the sanitizer builds run this. */
static void damaged_payloads_never_read_out_of_bounds(void) {
    struct {
        void (*make)(bytes *);
        uint64_t n;
        uint32_t type;
    } cases[] = {{golden_a, 12, 0x30}, {golden_b, 16387, 0x30}, {golden_fixed, 8, 0x31}};
    for (size_t c = 0; c < sizeof cases / sizeof *cases; c++) {
        bytes p = {0};
        cases[c].make(&p);
        uint64_t n = cases[c].n;
        uint8_t *out = malloc(3 * n);
        size_t rejected = 0, decoded = 0;
        for (size_t at = 0; at < p.size; at++) {
            for (int k = 0; k < 3; k++) {
                static const uint8_t flips[3] = {0x01, 0x80, 0xFF};
                bytes q = {0};
                bytes_raw(&q, p.data, p.size);
                q.data[at] ^= flips[k];
                size_t size;
                uint8_t *file = file_with_payload(n, cases[c].type, &q, &size);
                svdag_read_options ro = {.struct_size = sizeof ro};
                ro.skip_checksums = 1;
                svdag_reader *r = NULL;
                /* Rejected at open or at the first use of the stream (which
                 * decodes and checks it), or else every decode works. */
                svdag_attribute_stream_info si = {.struct_size = sizeof si};
                svdag_result res = svdag_reader_open_memory(file, size, &ro, &r, NULL);
                if (res == SVDAG_OK) res = svdag_reader_attribute_stream(r, 0, &si);
                if (res == SVDAG_OK) {
                    CHECK_RESULT(svdag_reader_attribute_range(r, 0, 0, n, out, 3 * n), SVDAG_OK);
                    uint8_t one[3];
                    for (uint64_t i = 0; i<n; i += n> 100 ? 37 : 1)
                        CHECK_RESULT(svdag_reader_attribute(r, 0, i, one, 3), SVDAG_OK);
                    decoded++;
                } else {
                    rejected++;
                }
                svdag_reader_close(r);
                free(file);
                bytes_free(&q);
            }
        }
        CHECK(rejected > 0 && decoded > 0);
        free(out);
        bytes_free(&p);
    }
}

static const test_case tests[] = {
    {"damaged_payloads_never_read_out_of_bounds", damaged_payloads_never_read_out_of_bounds},
    {"spec_worked_example_matches_the_golden_bytes", spec_worked_example_matches_the_golden_bytes},
    {"legacy_golden_bpw0_to_4_decode_exactly", legacy_golden_bpw0_to_4_decode_exactly},
    {"legacy_golden_macro_block_boundary", legacy_golden_macro_block_boundary},
    {"legacy_golden_exact_multiple_of_macro_size", legacy_golden_exact_multiple_of_macro_size},
    {"legacy_encoder_exact_multiple_gives_no_empty_macro_block",
     legacy_encoder_exact_multiple_gives_no_empty_macro_block},
    {"legacy_corrupt_payloads_are_rejected_with_their_rule",
     legacy_corrupt_payloads_are_rejected_with_their_rule},
    {"fixed_ia_golden_decodes_and_corruptions_are_rejected",
     fixed_ia_golden_decodes_and_corruptions_are_rejected},
    {"coded_stream_header_rules", coded_stream_header_rules},
};

int main(int argc, char **argv) {
    return test_main(argc, argv, tests, sizeof tests / sizeof *tests);
}
