/* What the fuzz targets of whole .svdag files (fuzz_reader, fuzz_stream)
 * share: a check that aborts, and each input run twice, as given and with
 * its checksums recomputed. Random mutations almost never keep an xxh64
 * intact, so without the second run the fuzzer would only ever see the
 * checksum checks; with it, the structure checks behind them. */
#ifndef SVDAG_FUZZ_SVDAG_FILE_H
#define SVDAG_FUZZ_SVDAG_FILE_H

#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define XXH_INLINE_ALL
#include <xxhash.h>

#define REQUIRE(cond)                                                                              \
    do {                                                                                           \
        if (!(cond)) {                                                                             \
            fprintf(stderr, "%s:%d: %s does not hold\n", __FILE__, __LINE__, #cond);               \
            abort();                                                                               \
        }                                                                                          \
    } while (0)

static inline uint64_t fuzz_load_le(const uint8_t *p, int bytes) {
    uint64_t v = 0;
    for (int i = bytes - 1; i >= 0; i--) v = v << 8 | p[i];
    return v;
}

static inline void fuzz_store_le64(uint8_t *p, uint64_t v) {
    for (int i = 0; i < 8; i++) p[i] = (uint8_t)(v >> (8 * i));
}

/* Recomputes the header, directory and section checksums as far as the
 * bytes allow (header and directory layout of spec sections 3 and 4). */
static inline void fuzz_fix_checksums(uint8_t *d, size_t size) {
    uint64_t count = fuzz_load_le(d + 32, 4), room = (size - 64) / 48;
    size_t entries = (size_t)(count < room ? count : room);
    for (size_t i = 0; i < entries; i++) {
        uint8_t *e = d + 64 + 48 * i;
        uint64_t offset = fuzz_load_le(e + 8, 8), length = fuzz_load_le(e + 16, 8);
        if (offset > size || length > size - offset) continue;
        fuzz_store_le64(e + 40, XXH64(d + offset, (size_t)length, 0));
    }
    fuzz_store_le64(d + 48, XXH64(d + 64, entries * 48, 0));
    fuzz_store_le64(d + 56, XXH64(d, 56, 0));
}

/* run(data, size), then run again on a copy with its checksums fixed when
 * that changed a byte. */
static inline void fuzz_run_as_given_and_fixed(const uint8_t *data, size_t size,
                                               void (*run)(const uint8_t *, size_t)) {
    run(data, size);
    if (size < 64) return;
    uint8_t *fixed = malloc(size);
    memcpy(fixed, data, size);
    fuzz_fix_checksums(fixed, size);
    if (memcmp(fixed, data, size) != 0) run(fixed, size);
    free(fixed);
}

#endif
