/*
 * bench_common.h - what the benchmarks share: clocks, a seeded random
 * generator, Morton codes, the procedural scene as sorted Morton codes,
 * shuffling, memory high-water marks and the one-line result format.
 *
 * Every benchmark prints one line per figure:
 *     <benchmark> key=value key=value ...
 * with keys in a fixed order, so run_all.sh (and a diff between two runs)
 * can rely on them.
 */
#ifndef SVDAG_BENCH_COMMON_H
#define SVDAG_BENCH_COMMON_H

#include <stddef.h>
#include <stdint.h>

#include "svdag.h"

/* Monotonic seconds. */
double bench_now(void);

/* splitmix64: a small, fast, seeded generator; the same seed gives the same
 * sequence on every machine. */
uint64_t bench_random(uint64_t *state);

/* Morton code as in svdag.h: x in bit 3k, y in 3k+1, z in 3k+2. Inline so
 * that the hash set baseline pays no call per query. */
static inline uint64_t bench_spread_bits(uint32_t v) {
    uint64_t x = v & 0x1fffffu;
    x = (x | x << 32) & 0x1f00000000ffffu;
    x = (x | x << 16) & 0x1f0000ff0000ffu;
    x = (x | x << 8) & 0x100f00f00f00f00fu;
    x = (x | x << 4) & 0x10c30c30c30c30c3u;
    x = (x | x << 2) & 0x1249249249249249u;
    return x;
}

static inline uint64_t bench_morton(uint32_t x, uint32_t y, uint32_t z) {
    return bench_spread_bits(x) | bench_spread_bits(y) << 1 | bench_spread_bits(z) << 2;
}

static inline uint32_t bench_compact_bits(uint64_t x) {
    x &= 0x1249249249249249u;
    x = (x | x >> 2) & 0x10c30c30c30c30c3u;
    x = (x | x >> 4) & 0x100f00f00f00f00fu;
    x = (x | x >> 8) & 0x1f0000ff0000ffu;
    x = (x | x >> 16) & 0x1f00000000ffffu;
    x = (x | x >> 32) & 0x1fffffu;
    return (uint32_t)x;
}

/* Writes 3*count coordinates for count codes. */
void bench_decode_codes(const uint64_t *codes, size_t count, uint32_t *out_xyz);

/* A voxel set held as Morton codes (8 bytes a voxel instead of 12), with
 * optional RGB8 colors, element i belonging to code i. */
typedef struct bench_voxels {
    uint32_t depth;
    uint64_t *codes;
    uint8_t *rgb; /* NULL when geometry only */
    size_t count;
    size_t capacity;
} bench_voxels;

/* The procedural scene (tools/scene_procedural.h) at depth, in Morton
 * order, generated with thread_count threads. Returns 0 on success. */
int bench_voxels_procedural(uint32_t depth, uint32_t thread_count, int with_colors,
                            bench_voxels *out);

/* Loads a MagicaVoxel file through the importer when the build has it
 * (BENCH_HAVE_VOX), shifted to start at 0, sorted by Morton code. Returns 0
 * on success, 1 when the file cannot be loaded, 2 without the importer. */
int bench_voxels_vox(const char *path, int with_colors, bench_voxels *out);

/* Sorts by Morton code (colors follow). */
void bench_voxels_sort(bench_voxels *v);

/* Fisher-Yates with a fixed seed; colors follow their voxels. */
void bench_voxels_shuffle(bench_voxels *v, uint64_t seed);

void bench_voxels_free(bench_voxels *v);

/* A file built in memory from a voxel set, and its reader. */
typedef struct bench_dag_file {
    void *data;
    size_t size;
    svdag_reader *reader;
} bench_dag_file;

/* Builds v with options (its depth set from v; colours from v->rgb when
 * options->attribute has elements, else none), 1 Mi voxels a call, writes
 * the file to memory and opens it. 0, or 1 after a message that starts
 * with who. */
int bench_dag_file_make(const bench_voxels *v, const svdag_builder_options *options,
                        const char *who, bench_dag_file *out);
void bench_dag_file_free(bench_dag_file *f);

/* Resident set now and its high-water mark, in bytes (Linux /proc; 0 when
 * unavailable). bench_reset_peak_rss makes the mark start again from the
 * current RSS, so a phase's own peak can be measured. */
uint64_t bench_rss_bytes(void);
uint64_t bench_peak_rss_bytes(void);
void bench_reset_peak_rss(void);

/* Parses "1,2,4" into out (at most max values); returns the count, 0 on a
 * malformed list. */
size_t bench_parse_list(const char *text, uint32_t *out, size_t max);

#endif /* SVDAG_BENCH_COMMON_H */
