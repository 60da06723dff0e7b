/* Internal declarations shared by the libsvdag sources. Not installed. */
#ifndef SVDAG_INTERNAL_H
#define SVDAG_INTERNAL_H

#include "svdag.h"
#include "format.h"

#include <stdbool.h>
#include <string.h>

/* ---- allocation (alloc.c) ------------------------------------------ */
svdag_allocator svdag_allocator_or_default(const svdag_allocator *a);
void *svdag_alloc(const svdag_allocator *a, size_t size);
void *svdag_calloc(const svdag_allocator *a, size_t count, size_t size);
void svdag_free(const svdag_allocator *a, void *ptr, size_t size);
/* Grows *ptr (capacity in elements) to hold at least need elements. */
bool svdag_grow(const svdag_allocator *a, void **ptr, size_t *capacity, size_t need,
                size_t element_size);

/* ---- little-endian loads and stores -------------------------------- */
/* [CONT-001] every field is read with these, never by casting file bytes. */
static inline uint16_t svdag_load16(const uint8_t *p) { return (uint16_t)(p[0] | (p[1] << 8)); }
static inline uint32_t svdag_load32(const uint8_t *p) {
    uint32_t v;
    memcpy(&v, p, 4);
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_BIG_ENDIAN__
    v = __builtin_bswap32(v);
#endif
    return v;
}
static inline uint64_t svdag_load64(const uint8_t *p) {
    uint64_t v;
    memcpy(&v, p, 8);
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_BIG_ENDIAN__
    v = __builtin_bswap64(v);
#endif
    return v;
}
static inline void svdag_store16(uint8_t *p, uint16_t v) {
    p[0] = (uint8_t)v;
    p[1] = (uint8_t)(v >> 8);
}
static inline void svdag_store32(uint8_t *p, uint32_t v) {
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_BIG_ENDIAN__
    v = __builtin_bswap32(v);
#endif
    memcpy(p, &v, 4);
}
static inline void svdag_store64(uint8_t *p, uint64_t v) {
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_BIG_ENDIAN__
    v = __builtin_bswap64(v);
#endif
    memcpy(p, &v, 8);
}

/* Without -mpopcnt (the x86-64 baseline) __builtin_popcount is a call into
 * libgcc; the queries count child masks at every level, so the inline
 * bit-parallel count is used instead there. */
#if defined(__POPCNT__) || !defined(__x86_64__)
static inline uint32_t svdag_popcount64(uint64_t v) { return (uint32_t)__builtin_popcountll(v); }
static inline uint32_t svdag_popcount32(uint32_t v) { return (uint32_t)__builtin_popcount(v); }
#else
static inline uint32_t svdag_popcount64(uint64_t v) {
    v = v - ((v >> 1) & 0x5555555555555555ull);
    v = (v & 0x3333333333333333ull) + ((v >> 2) & 0x3333333333333333ull);
    return (uint32_t)((((v + (v >> 4)) & 0x0F0F0F0F0F0F0F0Full) * 0x0101010101010101ull) >> 56);
}
static inline uint32_t svdag_popcount32(uint32_t v) {
    v = v - ((v >> 1) & 0x55555555u);
    v = (v & 0x33333333u) + ((v >> 2) & 0x33333333u);
    return (((v + (v >> 4)) & 0x0F0F0F0Fu) * 0x01010101u) >> 24;
}
#endif

/* ---- errors (result.c) --------------------------------------------- */
/* Fills *err (if non-NULL) and returns r. rule may be NULL. */
svdag_result svdag_fail(svdag_error *err, svdag_result r, const char *rule, uint64_t offset,
                        const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 5, 6)))
#endif
    ;

/* Clears *err (if non-NULL) at the start of a public call. */
void svdag_error_reset(svdag_error *err);
/* At the end of a public call: makes sure a failure left *err filled. */
svdag_result svdag_error_finish(svdag_error *err, svdag_result r);

/* ---- growable structs (result.c) -------------------------------------- */
/* The 1.0 size of a public struct: the smallest struct_size accepted. When
 * a struct grows in a later version, pin its 1.0 size here instead of
 * sizeof. */
#define SVDAG_V1_SIZE(type) sizeof(type)
/* Options structs: svdag.h's svdag_options_copy_in, the one implementation
 * of the rule that the converters and the GPU runner use too. */
#define SVDAG_STRUCT_IN(user, type, out)                                                           \
    svdag_options_copy_in(user, SVDAG_V1_SIZE(type), sizeof(type), out)
/* Output structs: checks the caller's struct_size, then copies what this
 * library filled, zeroing the caller's fields it does not know. */
svdag_result svdag_struct_out_check(const void *user, size_t min_size);
void svdag_struct_out(void *user, const void *filled, size_t known_size);
#define SVDAG_STRUCT_OUT_CHECK(user, type) svdag_struct_out_check(user, SVDAG_V1_SIZE(type))

/* ---- metadata.c ------------------------------------------------------ */
/* [META-002] strict UTF-8, as readers check it. */
bool svdag_utf8_valid(const uint8_t *s, size_t n);

/* ---- metadata_keys.c ---------------------------------------------- */
/* [META-004] SVDAG_ERR_METADATA for an undefined `svdag.` key or a value
 * of a defined key that does not have the spec's syntax. */
svdag_result svdag_metadata_check(const char *key, const char *value);
/* [META-005] the transform's rows scale by the voxel size. */
svdag_result svdag_metadata_check_transform(const char *voxel_size, const char *transform);

/* ---- checksum.c ------------------------------------------------------ */
uint64_t svdag_xxh64(const void *data, size_t size);

/* ---- radix_sort.c ---------------------------------------------------- */
/* Sorts keys ascending (stable), permuting values alongside when values is
 * non-NULL; the result is in keys/values. scratch_keys/scratch_values hold
 * count elements. Bits [low_bit, low_bit + key_bits) are compared; bits
 * above them must be zero, bits below ride along (a packed payload).
 * Returns false when a temporary allocation fails. */
bool svdag_radix_sort(const svdag_allocator *allocator, uint64_t *keys, uint32_t *values,
                      uint64_t *scratch_keys, uint32_t *scratch_values, size_t count,
                      uint32_t low_bit, uint32_t key_bits, uint32_t thread_count);

/* ---- parallel.c ---------------------------------------------------- */
#define SVDAG_MAX_THREADS 16
/* Runs fn on each of count jobs (an array of job_size-byte records), on up
 * to SVDAG_MAX_THREADS threads; returns when all are done. */
void svdag_parallel_run(uint32_t count, void (*fn)(void *job), void *jobs, size_t job_size);

/* Faults the pages of a fresh block in on thread_count threads. A block
 * that is then written at random (a radix scatter) would otherwise take its
 * page faults one at a time, in the order of the scatter. */
void svdag_touch_pages(void *memory, size_t size, uint32_t thread_count);
/* Asks the kernel for transparent huge pages on a large working array of
 * the library's default allocator before it is first written: the
 * builder's key and sort arrays take GiBs at 8192^3, and faulting them in
 * 4 KiB pages cost a third of the build's time. No effect elsewhere. */
void svdag_advise_huge_pages(const svdag_allocator *a, void *ptr, size_t size);

/* ---- morton.c -------------------------------------------------------- */
/* Encodes count xyz triples into Morton codes, on up to thread_count
 * threads. With payload_size > 0 each code is shifted up by 8*payload_size
 * bits and the element's payload bytes (little-endian) fill the low bits. */
void svdag_morton_encode_many(const uint32_t *xyz, const uint8_t *payload, uint32_t payload_size,
                              uint64_t *out, size_t count, uint32_t thread_count);

/* ---- file_io.c ------------------------------------------------------- */
svdag_result svdag_write_file_atomic(const char *path, const void *data, size_t size,
                                     svdag_error *err);
/* Opens a file for reading, refusing (at once, without blocking) anything
 * that is not a regular file: a FIFO would block open and read. */
svdag_result svdag_file_open_regular(const char *path, int *out_fd, uint64_t *out_size,
                                     svdag_error *err);
/* Reads exactly length bytes at offset; a file that ends early (it shrank
 * since it was opened) fails with SVDAG_ERR_IO. */
svdag_result svdag_file_read_at(int fd, uint64_t offset, void *buffer, size_t length,
                                const char *path, svdag_error *err);

/* ---- leaf helpers ---------------------------------------------------- */
/* Number of non-empty 2x2x2 cells of a 4x4x4 leaf mask. */
static inline uint32_t svdag_leaf_cell_count(uint64_t mask) {
    uint64_t m = mask;
    m |= m >> 4;
    m |= m >> 2;
    m |= m >> 1;
    return svdag_popcount64(m & 0x0101010101010101ull);
}
/* Attribute count of a leaf brick's subtree (spec 7.3). */
static inline uint64_t svdag_leaf_attribute_count(uint64_t mask, svdag_attribute_mode mode) {
    return mode == SVDAG_ATTRIBUTES_LOD ? 1u + svdag_leaf_cell_count(mask) + svdag_popcount64(mask)
                                        : svdag_popcount64(mask);
}

#endif
