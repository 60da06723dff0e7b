/* Helpers of the colour-codec tests: files whose attribute sections are
 * written by the test itself (hand-built golden payloads, corrupted
 * streams), assembled by an implementation independent of the library's
 * writer, and error measures. */
#ifndef SVDAG_CODEC_TEST_UTIL_H
#define SVDAG_CODEC_TEST_UTIL_H

#include "svdag_testing.h"

/* A growable little-endian byte string. */
typedef struct bytes {
    uint8_t *data;
    size_t size, capacity;
} bytes;
void bytes_u8(bytes *b, uint8_t v);
void bytes_u32(bytes *b, uint32_t v);
void bytes_u64(bytes *b, uint64_t v);
void bytes_raw(bytes *b, const void *p, size_t n);
void bytes_pad8(bytes *b);
void bytes_free(bytes *b);

/* One section of a file: type, param, flags, codec and its stored bytes. */
typedef struct test_section {
    uint32_t type, flags, param, codec;
    bytes data;
    uint64_t decoded_length; /* 0: = data.size (codec none) */
} test_section;

typedef struct test_file {
    test_section s[64];
    size_t n;
    uint64_t required_features;
} test_file;

/* Splits a valid file into its sections (stored bytes copied). */
int test_file_parse(const uint8_t *file, size_t size, test_file *out);
/* Writes header, directory, checksums and padding; returns malloc'd bytes. */
uint8_t *test_file_assemble(const test_file *f, size_t *out_size);
void test_file_free(test_file *f);
/* Removes every attribute and chunk-index section. */
void test_file_drop_streams(test_file *f);
/* Appends a section (takes the bytes). */
void test_file_add(test_file *f, uint32_t type, uint32_t param, bytes *data);

/* The geometry of n voxels at Morton codes 0..n-1 (so attribute order is
 * the order of the codes) with a raw stream of the given colours (NULL:
 * zeros), as a parsed file. */
int test_geometry_file(uint64_t n, const uint8_t *rgb, svdag_attribute_mode mode, test_file *out);

/* A coded stream section: the 32-byte stream header, then payload. */
void test_coded_stream(bytes *out, uint32_t channels, uint32_t semantic, uint32_t chunk_count,
                       uint64_t element_count, const bytes *payload);

/* Opens a file in memory and checks all of it, its streams (decoded on
 * first use) included; NULL with *out_error filled when anything fails. */
svdag_reader *test_open(const uint8_t *file, size_t size, svdag_error *out_error);

static inline uint64_t rd_u64_at(const uint8_t *p) {
    uint64_t v = 0;
    for (int i = 7; i >= 0; i--) v = v << 8 | p[i];
    return v;
}

/* Squared 8-bit RGB distance. */
static inline uint32_t test_error2(const uint8_t *a, const uint8_t *b) {
    uint32_t s = 0;
    for (int c = 0; c < 3; c++) {
        int d = (int)a[c] - (int)b[c];
        s += (uint32_t)(d * d);
    }
    return s;
}

/* How decoded colours got differ from the colours wanted: the largest and
 * the summed squared distance, and how many are above limit2 (a squared
 * distance). */
typedef struct test_color_errors {
    uint32_t worst2;
    double sum2;
    uint64_t over;
} test_color_errors;
test_color_errors test_measure_colors(const uint8_t *want, const uint8_t *got, uint64_t n,
                                      double limit2);

/* The colour's own RGB565 round trip (what a single-colour fixed-ia block
 * can do at best). */
uint32_t test_rgb565_error2(const uint8_t *c);

/* Deterministic test colours: smooth ramps, constant runs and noise. */
void test_colors(uint8_t *rgb, size_t n, uint64_t seed);

/* Counting allocator that fails the allocation number fail_at. */
typedef struct failing_allocator {
    size_t allocations, fail_at, live;
} failing_allocator;
svdag_allocator failing_allocator_make(failing_allocator *state);

#endif
