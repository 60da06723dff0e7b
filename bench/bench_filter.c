/*
 * bench_filter - quad-linear samples per second (spec 9.8) on one core:
 * the fast path (corners in Morton order, descents restarted from the
 * deepest shared node, colours decoded in increasing index order) against
 * the naive 16 independent lookups, on the same samples in the same run,
 * rounds interleaved (fast, naive, fast, ...) so that load from other
 * processes hits both alike. The thesis reports 2.5x +- 0.2.
 *
 * The file is built in memory in LOD mode from the procedural scene of
 * `svdag demo` (--depth) or a .vox model (--vox). Samples lie in random
 * occupied voxels (a point uniformly inside each), with lod uniform in
 * [0, --lod-max); they are timed twice: in random order, and sorted by
 * Morton code (a coherent workload, as a screen tile walks a surface).
 *
 *   bench_filter [--depth D | --vox PATH] [--samples N] [--rounds R]
 *                [--lod-max X] [--codec raw|native] [--counters node|pointer]
 *                [--only fast|naive]   (one path, no output: for a profiler)
 *
 * One line per order:
 *   bench_filter scene=S voxels=N depth=D codec=C counters=K order=O samples=N
 *                lod_max=X fast_msamples_s=F naive_msamples_s=G ratio=F/G
 * (medians over the rounds; ratio is the median of the per-round ratios).
 */
#define SVDAG_EXPERIMENTAL
#include "bench_common.h"
#include "svdag.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef bench_dag_file dag_file;

static int make_file(const bench_voxels *v, svdag_counter_mode counters, svdag_color_codec codec,
                     dag_file *out) {
    svdag_color_encode_options color = {.struct_size = sizeof color, .codec = codec};
    svdag_builder_options options = {.struct_size = sizeof options};
    options.counters = counters;
    options.attribute_mode = SVDAG_ATTRIBUTES_LOD;
    options.attribute = (svdag_attribute_format){3, SVDAG_CHANNEL_U8, SVDAG_SEMANTIC_COLOR_SRGB};
    options.color = codec == SVDAG_COLOR_RAW ? NULL : &color;
    options.thread_count = 2;
    return bench_dag_file_make(v, &options, "bench_filter", out);
}

static int cmp_double(const void *a, const void *b) {
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

static double median(double *v, int n) {
    qsort(v, (size_t)n, sizeof *v, cmp_double);
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

typedef struct keyed_sample {
    uint64_t key;
    float in[4];
} keyed_sample;

static int cmp_key(const void *a, const void *b) {
    uint64_t x = ((const keyed_sample *)a)->key, y = ((const keyed_sample *)b)->key;
    return x < y ? -1 : x > y;
}

static double time_path(const dag_file *f, const float *in, size_t n, svdag_sample_path path,
                        float *out) {
    svdag_sample_options o = {.struct_size = sizeof o};
    o.path = path;
    double t0 = bench_now();
    svdag_result r = svdag_reader_sample_quadlinear(f->reader, 0, in, n, &o, out);
    double t = bench_now() - t0;
    if (r != SVDAG_OK) {
        fprintf(stderr, "bench_filter: sampling: %s\n", svdag_result_string(r));
        exit(1);
    }
    return t;
}

int main(int argc, char **argv) {
    uint32_t depth = 10;
    const char *vox = NULL;
    size_t samples = 200000;
    int rounds = 7;
    float lod_max = 3.0f;
    svdag_color_codec codec = SVDAG_COLOR_RAW;
    svdag_counter_mode counters = SVDAG_COUNTERS_PER_NODE;
    int only = -1; /* --only fast|naive: one path, for a profiler */
    for (int i = 1; i < argc; i++) {
        if (strcmp(argv[i], "--depth") == 0 && i + 1 < argc)
            depth = (uint32_t)strtoul(argv[++i], NULL, 10);
        else if (strcmp(argv[i], "--vox") == 0 && i + 1 < argc)
            vox = argv[++i];
        else if (strcmp(argv[i], "--samples") == 0 && i + 1 < argc)
            samples = (size_t)strtoull(argv[++i], NULL, 10);
        else if (strcmp(argv[i], "--rounds") == 0 && i + 1 < argc)
            rounds = (int)strtol(argv[++i], NULL, 10);
        else if (strcmp(argv[i], "--lod-max") == 0 && i + 1 < argc)
            lod_max = strtof(argv[++i], NULL);
        else if (strcmp(argv[i], "--codec") == 0 && i + 1 < argc) {
            const char *c = argv[++i];
            codec = strcmp(c, "native") == 0 ? SVDAG_COLOR_NATIVE : SVDAG_COLOR_RAW;
        } else if (strcmp(argv[i], "--counters") == 0 && i + 1 < argc) {
            const char *c = argv[++i];
            counters =
                strcmp(c, "pointer") == 0 ? SVDAG_COUNTERS_PER_POINTER : SVDAG_COUNTERS_PER_NODE;
        } else if (strcmp(argv[i], "--only") == 0 && i + 1 < argc) {
            only = strcmp(argv[++i], "naive") == 0 ? SVDAG_SAMPLE_NAIVE : SVDAG_SAMPLE_FAST;
        } else {
            fprintf(stderr,
                    "usage: bench_filter [--depth D | --vox PATH] [--samples N] [--rounds R]\n"
                    "                    [--lod-max X] [--codec raw|native] "
                    "[--counters node|pointer]\n");
            return 2;
        }
    }
    if (rounds < 1 || samples < 1 || !(lod_max >= 0.0f)) return 2;
    bench_voxels v;
    if (vox ? bench_voxels_vox(vox, 1, &v) : bench_voxels_procedural(depth, 2, 1, &v)) {
        fprintf(stderr, "bench_filter: cannot load the scene\n");
        return 1;
    }
    dag_file f;
    if (make_file(&v, counters, codec, &f)) return 1;
    const char *scene = vox ? strrchr(vox, '/') ? strrchr(vox, '/') + 1 : vox : "procedural";

    keyed_sample *ks = malloc(samples * sizeof *ks);
    float *in = malloc(samples * 4 * sizeof *in);
    float *out_fast = malloc(samples * 4 * sizeof *out_fast);
    float *out_naive = malloc(samples * 4 * sizeof *out_naive);
    if (!ks || !in || !out_fast || !out_naive) return 1;
    uint64_t seed = 0x5eedu;
    for (size_t i = 0; i < samples; i++) {
        uint64_t code = v.codes[bench_random(&seed) % v.count];
        uint32_t xyz[3] = {bench_compact_bits(code), bench_compact_bits(code >> 1),
                           bench_compact_bits(code >> 2)};
        for (int a = 0; a < 3; a++)
            ks[i].in[a] = (float)xyz[a] + (float)(bench_random(&seed) >> 40) / 16777216.0f;
        ks[i].in[3] = lod_max * (float)(bench_random(&seed) >> 40) / 16777216.0f;
        ks[i].key = code;
    }
    for (int order = 0; order < 2; order++) {
        if (order == 1) qsort(ks, samples, sizeof *ks, cmp_key);
        for (size_t i = 0; i < samples; i++) memcpy(in + 4 * i, ks[i].in, sizeof ks[i].in);
        double *tf = malloc((size_t)rounds * sizeof *tf), *tn = malloc((size_t)rounds * sizeof *tn);
        double *ratio = malloc((size_t)rounds * sizeof *ratio);
        /* One warm-up of each (first-use decode, caches). */
        if (only != SVDAG_SAMPLE_NAIVE) time_path(&f, in, samples, SVDAG_SAMPLE_FAST, out_fast);
        if (only != SVDAG_SAMPLE_FAST) time_path(&f, in, samples, SVDAG_SAMPLE_NAIVE, out_naive);
        for (int r = 0; only >= 0 && r < rounds; r++)
            time_path(&f, in, samples, (svdag_sample_path)only, out_fast);
        if (only >= 0) continue;
        for (int r = 0; r < rounds; r++) {
            tf[r] = time_path(&f, in, samples, SVDAG_SAMPLE_FAST, out_fast);
            tn[r] = time_path(&f, in, samples, SVDAG_SAMPLE_NAIVE, out_naive);
            ratio[r] = tn[r] / tf[r];
        }
        if (memcmp(out_fast, out_naive, samples * 4 * sizeof *out_fast) != 0) {
            fprintf(stderr, "bench_filter: the fast and naive paths disagree\n");
            return 1;
        }
        double mf = median(tf, rounds), mn = median(tn, rounds), mr = median(ratio, rounds);
        printf("bench_filter scene=%s voxels=%zu depth=%u codec=%s counters=%s order=%s "
               "samples=%zu lod_max=%.2f fast_msamples_s=%.3f naive_msamples_s=%.3f "
               "ratio=%.2f\n",
               scene, v.count, v.depth, codec == SVDAG_COLOR_RAW ? "raw" : "native",
               counters == SVDAG_COUNTERS_PER_POINTER ? "pointer" : "node",
               order ? "morton" : "random", samples, (double)lod_max, (double)samples / mf / 1e6,
               (double)samples / mn / 1e6, mr);
        fflush(stdout);
        free(tf);
        free(tn);
        free(ratio);
    }
    free(ks);
    free(in);
    free(out_fast);
    free(out_naive);
    bench_dag_file_free(&f);
    bench_voxels_free(&v);
    return 0;
}
