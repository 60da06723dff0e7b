/* libFuzzer target for the coded-geometry decoder (spec 7.5): the input
 * becomes the range-coded stream of the last tree level of a valid small
 * file with coded geometry, so every input reaches the decoder, not the
 * checksums. A stream that decodes gives some tree; its voxel count is then
 * written into the file (the first open reports it) and the file opened
 * again, so the DAG rebuild runs on arbitrary trees too, and its answers
 * are checked: every enumerated voxel is contained, the count matches.
 *
 * Allocations go through a counting allocator that aborts on a single
 * request above the read limits, which are set to 64 bytes a coded node
 * of the largest level the stream could claim ([OCC-014]). */
#define SVDAG_EXPERIMENTAL
#include "svdag.h"

#include <inttypes.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define XXH_INLINE_ALL
#include <xxhash.h>

#define DEPTH 7
#define MIB ((size_t)1 << 20)

static uint8_t *base;
static size_t base_size, last_offset, last_entry;
static size_t allocation_bound;

static void *fuzz_alloc(void *user, size_t size) {
    (void)user;
    if (size > allocation_bound) {
        fprintf(stderr, "fuzz_coded_geometry: allocation of %zu bytes exceeds %zu\n", size,
                allocation_bound);
        abort();
    }
    return malloc(size);
}
static void fuzz_free(void *user, void *p, size_t size) {
    (void)user;
    (void)size;
    free(p);
}

static uint64_t get64(const uint8_t *p) {
    uint64_t v;
    memcpy(&v, p, 8);
    return v;
}
static void put64(uint8_t *p, uint64_t v) { memcpy(p, &v, 8); }
static uint32_t get32(const uint8_t *p) {
    uint32_t v;
    memcpy(&v, p, 4);
    return v;
}

/* A geometry-only file (no counters, so only voxel counts must agree)
 * whose last section is the last coded level. */
static void make_base(void) {
    svdag_builder_options o = {.struct_size = sizeof o};
    o.depth = DEPTH;
    o.counters = SVDAG_COUNTERS_NONE;
    svdag_builder *b = NULL;
    if (svdag_builder_create(&o, &b)) abort();
    uint32_t xyz[3 * 600];
    uint64_t s = 1;
    for (int i = 0; i < 600; i++)
        for (int a = 0; a < 3; a++) {
            s = s * 6364136223846793005ull + 1442695040888963407ull;
            xyz[3 * i + a] = (uint32_t)(40 + (s >> 33) % 24) & ((1u << DEPTH) - 1);
        }
    if (svdag_builder_add_voxels(b, 0, xyz, NULL, 600)) abort();
    svdag_write_options w = {.struct_size = sizeof w};
    w.geometry = SVDAG_GEOMETRY_TRANSPORT;
    void *d = NULL;
    if (svdag_builder_write_memory(b, &w, &d, &base_size, NULL)) abort();
    svdag_builder_destroy(b);
    base = malloc(base_size);
    memcpy(base, d, base_size);
    svdag_buffer_free(NULL, d, base_size);
    uint32_t sections = get32(base + 32);
    last_entry = 64 + 48 * (size_t)(sections - 1);
    last_offset = (size_t)get64(base + last_entry + 8);
}

static void fix_checksums(uint8_t *f, size_t size) {
    uint32_t sections = get32(f + 32);
    put64(f + 16, size);
    for (uint32_t i = 0; i < sections; i++) {
        uint8_t *e = f + 64 + 48 * (size_t)i;
        put64(e + 40, XXH64(f + get64(e + 8), (size_t)get64(e + 16), 0));
    }
    put64(f + 48, XXH64(f + 64, 48 * (size_t)sections, 0));
    put64(f + 56, XXH64(f, 56, 0));
}

static int count_voxels(void *user, const uint32_t *xyz, const uint64_t *index, size_t count) {
    (void)xyz;
    (void)index;
    *(uint64_t *)user += count;
    return 0;
}

typedef struct check {
    const svdag_reader *r;
    int bad;
} check;

static int contained(void *user, const uint32_t *xyz, const uint64_t *index, size_t count) {
    (void)index;
    check *c = user;
    for (size_t i = 0; i < count; i++) {
        uint8_t found = 0;
        if (svdag_reader_contains(c->r, 0, xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2], &found) ||
            !found)
            c->bad = 1;
    }
    return c->bad;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
    if (!base) make_base();
    if (size > 1 << 16) return 0;
    size_t file_size = last_offset + 16 + size;
    uint8_t *f = calloc(1, file_size);
    memcpy(f, base, last_offset + 16);
    memcpy(f + last_offset + 16, data, size);
    put64(f + last_offset + 8, size); /* coded_length [OCC-003] */
    put64(f + last_entry + 16, 16 + size);
    put64(f + last_entry + 24, 16 + size);
    fix_checksums(f, file_size);
    uint64_t nodes = get64(f + last_offset);
    allocation_bound = (size_t)(64 * nodes + 4 * file_size) + MIB;
    svdag_read_options o = {.struct_size = sizeof o};
    o.allocator.alloc = fuzz_alloc;
    o.allocator.free = fuzz_free;
    o.max_decoded_section = allocation_bound;
    o.max_total_memory = allocation_bound;
    svdag_reader *r = NULL;
    svdag_error e;
    svdag_result res = svdag_reader_open_memory(f, file_size, &o, &r, &e);
    uint64_t voxels = 0;
    if (res == SVDAG_ERR_COUNTER_MISMATCH && !strcmp(e.rule, "OCC-006") &&
        sscanf(e.message, "part 0: the coded tree holds %" SCNu64, &voxels) == 1) {
        /* The tree decoded: give the file its voxel count and rebuild. */
        for (uint32_t i = 0; i < get32(f + 32); i++) {
            uint8_t *en = f + 64 + 48 * (size_t)i;
            uint8_t *sec = f + get64(en + 8);
            if (get32(en) == 0x0010) put64(sec + 16, voxels);
            if (get32(en) == 0x0012) put64(sec + 8 + 8, voxels);
        }
        fix_checksums(f, file_size);
        res = svdag_reader_open_memory(f, file_size, &o, &r, &e);
        if (res) {
            fprintf(stderr, "fuzz_coded_geometry: a decoded tree was refused: [%s] %s\n", e.rule,
                    e.message);
            abort();
        }
    }
    if (!res) {
        uint64_t n = 0;
        check c = {r, 0};
        if (svdag_reader_foreach_voxel(r, 0, count_voxels, &n) || (voxels && n != voxels)) abort();
        if (svdag_reader_foreach_voxel(r, 0, contained, &c) || c.bad) abort();
        if (svdag_reader_validate(r, NULL)) abort();
    }
    svdag_reader_close(r);
    free(f);
    return 0;
}
