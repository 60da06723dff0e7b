/* libFuzzer target for the colour codecs: the input, after a 4-byte
 * prefix, is the chunk payload of a legacy-ib, fixed-ia or native stream
 * inside an otherwise valid file (the geometry of n voxels, the stream
 * header, every checksum right), so the fuzzer spends its time in the
 * codecs' payload checks instead of the container's.
 *
 *   byte 0   codec: 0 legacy-ib, 1 fixed-ia, 2 native (mod 3)
 *   byte 1   n: one of the element counts below (mod their number)
 *   byte 2   a bound for the re-encode below, in 1/256ths of 0.25
 *   byte 3   seeds the queries
 *   rest     the payload
 *
 * A payload must be rejected with an error and a rule, or decode to the
 * same colours through every path: the whole stream, sub-ranges, single
 * elements, and sorted and unsorted batches. A payload that decodes is
 * then encoded again by the same codec (and by native) from its colours:
 * the new stream must open, decode within its report (the colours above
 * the bound counted exactly, native never above it) and be no larger than
 * raw plus the fixed costs ([CSTR-006]). */
#define SVDAG_EXPERIMENTAL /* svdag_reencode_memory */
#include "svdag.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define XXH_INLINE_ALL
#include <xxhash.h>

#define REQUIRE(cond)                                                                              \
    do {                                                                                           \
        if (!(cond)) {                                                                             \
            fprintf(stderr, "fuzz_coded_stream: %s:%d: %s does not hold\n", __FILE__, __LINE__,    \
                    #cond);                                                                        \
            abort();                                                                               \
        }                                                                                          \
    } while (0)

/* Element counts around the codecs' boundaries: macro blocks of 2^14
 * colours (legacy-ib), segments of 2^14 (fixed-ia's encoder), runs of
 * 2^16 (native's encoder), pages. */
static const uint32_t counts[] = {1,   2,   3,    5,    12,    31,    64,    65,
                                  100, 257, 1000, 4096, 16383, 16384, 16385, 40000};
#define COUNTS (sizeof counts / sizeof counts[0])
static const uint32_t section_types[3] = {0x0030, 0x0031, 0x0032};
static const svdag_color_codec codecs[3] = {SVDAG_COLOR_LEGACY_IB, SVDAG_COLOR_FIXED_IA,
                                            SVDAG_COLOR_NATIVE};

/* A raw file of n voxels (Morton codes 0..n-1, so element i is voxel i)
 * whose raw stream is its last section, built once per count. */
typedef struct base_file {
    uint8_t *data;
    size_t size;
    size_t entry; /* offset of the stream's directory entry */
    uint64_t stream_offset;
} base_file;
static base_file bases[COUNTS];

static uint64_t get64(const uint8_t *p) {
    uint64_t v = 0;
    for (int i = 7; i >= 0; i--) v = v << 8 | p[i];
    return v;
}
static uint32_t get32(const uint8_t *p) {
    return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
}
static void put64(uint8_t *p, uint64_t v) {
    for (int i = 0; i < 8; i++) p[i] = (uint8_t)(v >> (8 * i));
}
static void put32(uint8_t *p, uint32_t v) {
    for (int i = 0; i < 4; i++) p[i] = (uint8_t)(v >> (8 * i));
}

static void build_base(uint32_t n, base_file *out) {
    uint32_t depth = 2;
    while (((uint64_t)1 << (3 * depth)) < n) depth++;
    uint32_t *xyz = malloc(12 * (size_t)n);
    uint8_t *rgb = calloc(3, n);
    for (uint32_t i = 0; i < n; i++)
        svdag_morton_decode(i, &xyz[3 * i], &xyz[3 * i + 1], &xyz[3 * i + 2]);
    svdag_builder_options o = {.struct_size = sizeof o};
    o.depth = depth;
    o.attribute = (svdag_attribute_format){3, SVDAG_CHANNEL_U8, SVDAG_SEMANTIC_COLOR_SRGB};
    svdag_builder *b = NULL;
    void *data = NULL;
    size_t size = 0;
    REQUIRE(svdag_builder_create(&o, &b) == SVDAG_OK);
    REQUIRE(svdag_builder_add_voxels(b, 0, xyz, rgb, n) == SVDAG_OK);
    REQUIRE(svdag_builder_write_memory(b, NULL, &data, &size, NULL) == SVDAG_OK);
    svdag_builder_destroy(b);
    free(xyz);
    free(rgb);
    uint32_t sections = get32((uint8_t *)data + 32);
    uint8_t *last = (uint8_t *)data + 64 + 48 * (size_t)(sections - 1);
    REQUIRE(get32(last) == 0x0020 && get32(last + 36) == 0); /* raw stream 0, last */
    out->data = data;
    out->size = size;
    out->entry = (size_t)(last - (uint8_t *)data);
    out->stream_offset = get64(last + 8);
    REQUIRE(out->stream_offset + get64(last + 16) == size);
}

int LLVMFuzzerInitialize(int *argc, char ***argv);
int LLVMFuzzerInitialize(int *argc, char ***argv) {
    (void)argc;
    (void)argv;
    for (size_t i = 0; i < COUNTS; i++) build_base(counts[i], &bases[i]);
    return 0;
}

/* The base file with its raw stream replaced by a coded one: the 32-byte
 * stream header (spec 9.2) and the payload, every checksum recomputed. */
static uint8_t *wrap(const base_file *b, uint32_t type, uint32_t n, const uint8_t *payload,
                     size_t payload_size, size_t *out_size) {
    size_t length = 32 + payload_size, size = (size_t)b->stream_offset + length;
    uint8_t *f = malloc(size);
    memcpy(f, b->data, (size_t)b->stream_offset);
    uint8_t *s = f + b->stream_offset;
    memset(s, 0, 32);
    put32(s, 3);      /* channel_count */
    put32(s + 8, 1);  /* semantic: colour sRGB */
    put64(s + 16, n); /* element_count; chunk_count 0 */
    if (payload_size) memcpy(s + 32, payload, payload_size);
    uint8_t *e = f + b->entry;
    put32(e, type);
    put64(e + 16, length);
    put64(e + 24, length);
    put32(e + 32, 0);
    put64(e + 40, XXH64(s, length, 0));
    uint32_t sections = get32(f + 32);
    put64(f + 16, size);
    put64(f + 48, XXH64(f + 64, 48 * (size_t)sections, 0));
    put64(f + 56, XXH64(f, 56, 0));
    *out_size = size;
    return f;
}

static uint64_t next(uint64_t *s) {
    *s = *s * 6364136223846793005ull + 1442695040888963407ull;
    return *s >> 11;
}

/* Every decode path agrees with the whole-stream decode `all`. */
static void decode_paths(const svdag_reader *r, uint32_t n, const uint8_t *all, uint64_t seed) {
    uint8_t got[3 * 64];
    for (int k = 0; k < 8; k++) {
        uint64_t first = next(&seed) % n, count = 1 + next(&seed) % 64;
        if (count > n - first) count = n - first;
        REQUIRE(svdag_reader_attribute_range(r, 0, first, count, got, sizeof got) == SVDAG_OK);
        REQUIRE(memcmp(got, all + 3 * first, 3 * count) == 0);
    }
    uint64_t probe[] = {0, n - 1, n / 2, next(&seed) % n, next(&seed) % n};
    for (size_t k = 0; k < sizeof probe / sizeof *probe; k++) {
        REQUIRE(svdag_reader_attribute(r, 0, probe[k], got, 3) == SVDAG_OK);
        REQUIRE(memcmp(got, all + 3 * probe[k], 3) == 0);
    }
    uint64_t idx[64];
    uint64_t at = next(&seed) % n;
    for (int k = 0; k < 64; k++) { /* sorted, with repeats and skips */
        idx[k] = at;
        at += next(&seed) % 3 == 0 ? 0 : next(&seed) % 200;
        if (at >= n) at = n - 1;
    }
    REQUIRE(svdag_reader_attribute_batch(r, 0, idx, 64, got, sizeof got) == SVDAG_OK);
    for (int k = 0; k < 64; k++) REQUIRE(memcmp(got + 3 * k, all + 3 * idx[k], 3) == 0);
    for (int k = 0; k < 64; k++) idx[k] = next(&seed) % n; /* unsorted */
    REQUIRE(svdag_reader_attribute_batch(r, 0, idx, 64, got, sizeof got) == SVDAG_OK);
    for (int k = 0; k < 64; k++) REQUIRE(memcmp(got + 3 * k, all + 3 * idx[k], 3) == 0);
    idx[0] = n;
    REQUIRE(svdag_reader_attribute_batch(r, 0, idx, 1, got, 3) == SVDAG_ERR_OUT_OF_BOUNDS);
    REQUIRE(svdag_reader_attribute(r, 0, n, got, 3) == SVDAG_ERR_OUT_OF_BOUNDS);
}

/* The decoded colours encoded again: a valid file whose report is what
 * its decoded colours show. */
static void encode_again(const svdag_reader *r, svdag_color_codec codec, double bound, uint32_t n,
                         const uint8_t *all) {
    svdag_reencode_options o = {.struct_size = sizeof o};
    svdag_color_encode_options color = {.struct_size = sizeof color};
    o.color = &color;
    color.codec = codec;
    color.max_error = bound;
    color.thread_count = 1;
    svdag_color_report rep = {.struct_size = sizeof rep};
    color.report = &rep;
    color.report_count = 1;
    void *data = NULL;
    size_t size = 0;
    REQUIRE(svdag_reencode_memory(r, &o, &data, &size, NULL) == SVDAG_OK);
    svdag_reader *cr = NULL;
    REQUIRE(svdag_reader_open_memory(data, size, NULL, &cr, NULL) == SVDAG_OK);
    REQUIRE(rep.encoded && rep.element_count == n);
    REQUIRE(rep.stored_bytes <= rep.raw_bytes + 64 + 16 * ((n + 8191) / 8192));
    uint8_t *got = malloc(3 * (size_t)n);
    REQUIRE(svdag_reader_attribute_range(cr, 0, 0, n, got, 3 * (size_t)n) == SVDAG_OK);
    uint32_t bound2 = (uint32_t)(bound * 255.0 * bound * 255.0);
    uint64_t over = 0;
    for (uint32_t i = 0; i < n; i++) {
        uint32_t e2 = 0;
        for (int c = 0; c < 3; c++) {
            int d = (int)all[3 * i + c] - (int)got[3 * i + c];
            e2 += (uint32_t)(d * d);
        }
        over += e2 > bound2;
    }
    REQUIRE(over == rep.over_bound);
    if (codec == SVDAG_COLOR_NATIVE) REQUIRE(over == 0);
    free(got);
    svdag_reader_close(cr);
    svdag_buffer_free(NULL, data, size);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
    if (size < 4) return 0;
    uint32_t c = data[0] % 3;
    const base_file *b = &bases[data[1] % COUNTS];
    uint32_t n = counts[data[1] % COUNTS];
    double bound = 0.25 * data[2] / 256.0;
    size_t fsize;
    uint8_t *file = wrap(b, section_types[c], n, data + 4, size - 4, &fsize);
    svdag_reader *r = NULL;
    svdag_error e;
    svdag_result res = svdag_reader_open_memory(file, fsize, NULL, &r, &e);
    REQUIRE((res == SVDAG_OK) == (r != NULL));
    if (res) {
        REQUIRE(e.result == res && e.message[0]);
    } else {
        /* A stream may be checked at its first decode: an error then is a
         * rejection too, and every decode of it must fail the same way. */
        uint8_t *all = malloc(3 * (size_t)n);
        svdag_result d = svdag_reader_attribute_range(r, 0, 0, n, all, 3 * (size_t)n);
        if (d == SVDAG_OK) {
            decode_paths(r, n, all, XXH64(data, size, data[3]));
            /* Encoding costs a hundred times more than decoding: one input
             * in 64, streams of up to 1000 colours, keeps the target fast. */
            if (n <= 1000 && (data[3] & 63) == 0) {
                encode_again(r, codecs[c], bound, n, all);
                if (codecs[c] != SVDAG_COLOR_NATIVE)
                    encode_again(r, SVDAG_COLOR_NATIVE, bound, n, all);
            }
        } else {
            uint8_t one[3];
            REQUIRE(svdag_reader_attribute(r, 0, 0, one, 3) != SVDAG_OK);
        }
        free(all);
        svdag_reader_close(r);
    }
    free(file);
    return 0;
}
