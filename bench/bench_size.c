/*
 * bench_size - DAG size in bits per voxel against baselines, in one run.
 *
 *   bench_size (--depth D | --vox FILE) [--zstd-level L] [--colors]
 *              [--skip-raw-zstd]
 *
 * For one voxel set (the procedural scene at 2^D, or a MagicaVoxel file
 * as-is) prints one "size" line per representation:
 *
 *   svo-node-bytes     pointerless octree, breadth first: one 8-bit child
 *                      mask per non-empty cell of side >= 2 (levels 0 to
 *                      depth-1; the voxels are the set bits of the last
 *                      level's masks). No random access without an index.
 *   svo-brick-bytes    pointerless octree with the DAG's leaves: one 8-bit
 *                      child mask per non-empty cell of side >= 8, plus one
 *                      64-bit mask per non-empty 4^3 brick.
 *   dag-none           the DAG's level payloads (node words, leaf masks),
 *   dag-per-node       as reported by svdag_build_stats.dag_bytes, with
 *   dag-per-pointer    counter mode none / per node / per pointer; overflow
 *                      tables (16 bytes an entry) included.
 *   file-geometry-none   whole .svdag file, geometry only, per-node counters,
 *   file-geometry-zstd   sections stored raw / with zstd at level L.
 *   file-rgb8-none       the same with an RGB8 attribute stream
 *   file-rgb8-zstd       (--colors, or always for .vox input).
 *   zstd-morton-u64      zstd at level L over the sorted Morton codes as
 *                        little-endian u64 (skipped with --skip-raw-zstd),
 *   zstd-morton-delta    ... over the gaps between sorted codes minus one,
 *                        as LEB128 varints.
 *
 * zstd runs with 2 worker threads (when the library has them), which
 * changes sizes by well under 1% against a single thread.
 */
#include <inttypes.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <zstd.h>

#include "bench_common.h"
#include "svdag.h"

#define BATCH ((size_t)1 << 20)

typedef struct size_context {
    const char *scene; /* "procedural" or the .vox base name */
    const bench_voxels *voxels;
    int zstd_level;
} size_context;

static void print_size(const size_context *c, const char *form, uint64_t bytes, double seconds) {
    printf("size scene=%s depth=%u voxels=%zu form=%s bytes=%" PRIu64
           " bits_per_voxel=%.4f seconds=%.2f\n",
           c->scene, c->voxels->depth, c->voxels->count, form, bytes,
           c->voxels->count ? 8.0 * (double)bytes / (double)c->voxels->count : 0.0, seconds);
    fflush(stdout);
}

/* Non-empty cells per level, from the sorted codes: consecutive codes whose
 * highest differing Morton digit is k start new cells on levels depth-k..depth. */
static void count_cells(const bench_voxels *v, uint64_t *cells) {
    uint64_t starts[23] = {0};
    memset(cells, 0, 23 * sizeof *cells);
    if (v->count == 0) return;
    starts[0] = 1;
    for (size_t i = 1; i < v->count; ++i) {
        uint64_t diff = v->codes[i] ^ v->codes[i - 1];
        uint32_t digit = (uint32_t)(63 - __builtin_clzll(diff)) / 3;
        starts[v->depth - digit] += 1;
    }
    for (uint32_t level = 0; level <= v->depth; ++level)
        cells[level] = (level ? cells[level - 1] : 0) + starts[level];
}

static int build(const bench_voxels *v, svdag_counter_mode counters, int with_colors,
                 svdag_builder **out_builder, svdag_build_stats *out_stats) {
    svdag_builder_options options = {.struct_size = sizeof options};
    svdag_builder *builder = NULL;
    svdag_result r;
    uint32_t *xyz = malloc(BATCH * 3 * sizeof *xyz);
    if (!xyz) return 1;
    memset(&options, 0, sizeof options);
    options.struct_size = sizeof options;
    options.depth = v->depth;
    options.counters = counters;
    options.thread_count = 2;
    if (with_colors) {
        options.attribute.channel_count = 3;
        options.attribute.channel_type = SVDAG_CHANNEL_U8;
        options.attribute.semantic = SVDAG_SEMANTIC_COLOR_SRGB;
    }
    r = svdag_builder_create(&options, &builder);
    if (r == SVDAG_OK) r = svdag_builder_reserve(builder, 0, v->count);
    for (size_t done = 0; r == SVDAG_OK && done < v->count; done += BATCH) {
        size_t n = v->count - done < BATCH ? v->count - done : BATCH;
        bench_decode_codes(v->codes + done, n, xyz);
        r = svdag_builder_add_voxels(builder, 0, xyz, with_colors ? v->rgb + 3 * done : NULL, n);
    }
    free(xyz);
    if (r == SVDAG_OK) r = svdag_builder_build(builder);
    out_stats->struct_size = sizeof *out_stats;
    if (r == SVDAG_OK) r = svdag_builder_stats(builder, out_stats);
    if (r != SVDAG_OK) {
        fprintf(stderr, "bench_size: build: %s\n", svdag_result_string(r));
        svdag_builder_destroy(builder);
        return 1;
    }
    *out_builder = builder;
    return 0;
}

static int file_size(svdag_builder *builder, svdag_codec codec, int level, uint64_t *out_bytes,
                     double *out_seconds) {
    svdag_write_options options = {.struct_size = sizeof options};
    void *data = NULL;
    size_t size = 0;
    double t = bench_now();
    svdag_result r;
    memset(&options, 0, sizeof options);
    options.struct_size = sizeof options;
    options.codec = codec;
    options.zstd_level = level;
    r = svdag_builder_write_memory(builder, &options, &data, &size, NULL);
    *out_seconds = bench_now() - t;
    if (r != SVDAG_OK) {
        fprintf(stderr, "bench_size: write: %s\n", svdag_result_string(r));
        return 1;
    }
    svdag_buffer_free(NULL, data, size);
    *out_bytes = size;
    return 0;
}

static int zstd_size(const void *data, size_t size, int level, uint64_t *out_bytes,
                     double *out_seconds) {
    ZSTD_CCtx *cctx = ZSTD_createCCtx();
    size_t bound = ZSTD_compressBound(size), written;
    void *out = malloc(bound ? bound : 1);
    double t = bench_now();
    if (!cctx || !out) {
        ZSTD_freeCCtx(cctx);
        free(out);
        return 1;
    }
    ZSTD_CCtx_setParameter(cctx, ZSTD_c_compressionLevel, level);
    /* Ignored (error) when libzstd has no threads; compression still works. */
    ZSTD_CCtx_setParameter(cctx, ZSTD_c_nbWorkers, 2);
    written = ZSTD_compress2(cctx, out, bound, data, size);
    *out_seconds = bench_now() - t;
    ZSTD_freeCCtx(cctx);
    free(out);
    if (ZSTD_isError(written)) {
        fprintf(stderr, "bench_size: zstd: %s\n", ZSTD_getErrorName(written));
        return 1;
    }
    *out_bytes = written;
    return 0;
}

static size_t put_leb128(uint8_t *out, uint64_t value) {
    size_t n = 0;
    while (value >= 0x80) {
        out[n++] = (uint8_t)(value | 0x80);
        value >>= 7;
    }
    out[n++] = (uint8_t)value;
    return n;
}

static void usage(void) {
    fprintf(stderr, "usage: bench_size (--depth D | --vox FILE) [--zstd-level L] [--colors]\n"
                    "                  [--skip-raw-zstd]\n");
}

int main(int argc, char **argv) {
    uint32_t depth = 0;
    const char *vox = NULL;
    int colors = 0, skip_raw_zstd = 0, bad = 0, failed = 0;
    size_context c;
    bench_voxels v;
    uint64_t cells[23], bytes;
    double seconds;
    static const svdag_counter_mode modes[3] = {SVDAG_COUNTERS_NONE, SVDAG_COUNTERS_PER_NODE,
                                                SVDAG_COUNTERS_PER_POINTER};
    static const char *const mode_forms[3] = {"dag-none", "dag-per-node", "dag-per-pointer"};
    uint64_t dag_bytes[3] = {0, 0, 0};

    c.zstd_level = 19;
    for (int i = 1; i < argc; ++i) {
        if (strcmp(argv[i], "--depth") == 0 && i + 1 < argc)
            depth = (uint32_t)strtoul(argv[++i], NULL, 10);
        else if (strcmp(argv[i], "--vox") == 0 && i + 1 < argc)
            vox = argv[++i];
        else if (strcmp(argv[i], "--zstd-level") == 0 && i + 1 < argc)
            c.zstd_level = (int)strtol(argv[++i], NULL, 10);
        else if (strcmp(argv[i], "--colors") == 0)
            colors = 1;
        else if (strcmp(argv[i], "--skip-raw-zstd") == 0)
            skip_raw_zstd = 1;
        else
            bad = 1;
    }
    if (bad || (!vox && (depth < 4 || depth > 17)) || (vox && depth) || c.zstd_level < 1 ||
        c.zstd_level > 22) {
        usage();
        return 2;
    }
    if (vox) {
        const char *slash = strrchr(vox, '/');
        int r;
        colors = 1;
        c.scene = slash ? slash + 1 : vox;
        r = bench_voxels_vox(vox, 1, &v);
        if (r == 2) {
            printf("size scene=%s skipped=no-vox-importer\n", c.scene);
            return 0;
        }
        if (r != 0) return 1;
    } else {
        c.scene = "procedural";
        if (bench_voxels_procedural(depth, 2, colors, &v) != 0) return 1;
    }
    c.voxels = &v;

    count_cells(&v, cells);
    {
        uint64_t node_bytes = 0, brick_bytes = 0;
        for (uint32_t level = 0; level < v.depth; ++level) node_bytes += cells[level];
        for (uint32_t level = 0; level + 2 < v.depth; ++level) brick_bytes += cells[level];
        brick_bytes += 8 * cells[v.depth - 2];
        print_size(&c, "svo-node-bytes", node_bytes, 0.0);
        print_size(&c, "svo-brick-bytes", brick_bytes, 0.0);
    }

    for (int m = 0; m < 3 && !failed; ++m) {
        svdag_builder *builder = NULL;
        svdag_build_stats stats = {.struct_size = sizeof stats};
        double t = bench_now();
        if (build(&v, modes[m], 0, &builder, &stats) != 0) {
            failed = 1;
            break;
        }
        dag_bytes[m] = stats.dag_bytes;
        print_size(&c, mode_forms[m], stats.dag_bytes, bench_now() - t);
        if (modes[m] == SVDAG_COUNTERS_PER_NODE) {
            if (file_size(builder, SVDAG_CODEC_NONE, 0, &bytes, &seconds) == 0)
                print_size(&c, "file-geometry-none", bytes, seconds);
            else
                failed = 1;
            if (file_size(builder, SVDAG_CODEC_ZSTD, c.zstd_level, &bytes, &seconds) == 0)
                print_size(&c, "file-geometry-zstd", bytes, seconds);
            else
                failed = 1;
        }
        svdag_builder_destroy(builder);
    }
    if (!failed && dag_bytes[0] > 0)
        printf("counters scene=%s depth=%u voxels=%zu per_node_overhead_percent=%.3f "
               "per_pointer_overhead_percent=%.3f\n",
               c.scene, v.depth, v.count,
               100.0 * ((double)dag_bytes[1] / (double)dag_bytes[0] - 1.0),
               100.0 * ((double)dag_bytes[2] / (double)dag_bytes[0] - 1.0));

    if (!failed && colors) {
        svdag_builder *builder = NULL;
        svdag_build_stats stats = {.struct_size = sizeof stats};
        if (build(&v, SVDAG_COUNTERS_PER_NODE, 1, &builder, &stats) != 0) {
            failed = 1;
        } else {
            if (file_size(builder, SVDAG_CODEC_NONE, 0, &bytes, &seconds) == 0)
                print_size(&c, "file-rgb8-none", bytes, seconds);
            else
                failed = 1;
            if (file_size(builder, SVDAG_CODEC_ZSTD, c.zstd_level, &bytes, &seconds) == 0)
                print_size(&c, "file-rgb8-zstd", bytes, seconds);
            else
                failed = 1;
            svdag_builder_destroy(builder);
        }
    }

    if (!failed && !skip_raw_zstd) {
        /* The codes are stored in host order; on a little-endian host that
         * is the little-endian u64 stream. */
        uint8_t *raw = malloc(v.count * 8 + 1);
        if (!raw) {
            failed = 1;
        } else {
            for (size_t i = 0; i < v.count; ++i)
                for (int b = 0; b < 8; ++b)
                    raw[8 * i + (size_t)b] = (uint8_t)(v.codes[i] >> (8 * b));
            if (zstd_size(raw, v.count * 8, c.zstd_level, &bytes, &seconds) == 0)
                print_size(&c, "zstd-morton-u64", bytes, seconds);
            else
                failed = 1;
            free(raw);
        }
    }
    if (!failed) {
        uint8_t *deltas = malloc(v.count * 10 + 1);
        size_t length = 0;
        if (!deltas) {
            failed = 1;
        } else {
            for (size_t i = 0; i < v.count; ++i)
                length +=
                    put_leb128(deltas + length, i ? v.codes[i] - v.codes[i - 1] - 1 : v.codes[0]);
            if (zstd_size(deltas, length, c.zstd_level, &bytes, &seconds) == 0)
                print_size(&c, "zstd-morton-delta", bytes, seconds);
            else
                failed = 1;
            free(deltas);
        }
    }
    bench_voxels_free(&v);
    return failed;
}
