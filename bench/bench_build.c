/*
 * bench_build - builder throughput from unsorted coordinates.
 *
 *   bench_build --depth D [--threads 1,2] [--geometry-only] [--repeat R]
 *               [--input unsorted|sorted] [--no-reserve]
 *               [--counters none|per-node|per-pointer]
 *
 * Generates the procedural scene at 2^D (not timed), shuffles it with a
 * fixed seed (not timed; --input sorted keeps Morton order), then, for each
 * thread count, times only the builder: svdag_builder_reserve for the
 * whole count (unless --no-reserve), svdag_builder_add_voxels over
 * batches of 2^20 voxels, and svdag_builder_build (sort, deduplicate, DAG,
 * counters). Decoding the batches from the stored Morton codes is outside
 * the timer. Prints one "build" line per thread count; voxels_per_s is
 * voxels / (add + finish). builder_peak_mib is the growth of the process's
 * resident-set high-water mark during the build, i.e. the builder's own
 * peak memory (the largest of the R runs; freed memory is handed back to
 * the system between builds). cpu_user_s and cpu_sys_s are the process's CPU time
 * over the timed calls (sys is mostly page faults on fresh memory).
 * sort_s, levels_s and attributes_s split finish_s by the stages the
 * builder reports through its progress callback (sort and deduplicate;
 * leaf and node levels with counters; attribute permutation).
 *
 * With --repeat R each line is the fastest of R builds (default 1).
 *
 * With unsorted input a "sort_baseline" line follows: a plain one-thread
 * LSD radix sort (8-bit digits) of the same shuffled Morton codes, a
 * reference for what the builder's sort alone should cost on this machine.
 */
#include <inttypes.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <sys/resource.h>
#ifdef __GLIBC__
#include <malloc.h>
#endif

#include "bench_common.h"
#include "svdag.h"

#define BATCH ((size_t)1 << 20)

/* Stage times inside svdag_builder_build, from the builder's progress
 * reports: a stage runs from its first report to the next stage's first
 * report (the last one to the end of finish). */
enum {
    MAX_STAGES = 8
};

typedef struct stage_clock {
    const char *names[MAX_STAGES];
    double starts[MAX_STAGES];
    int count;
} stage_clock;

static void on_progress(void *user, const char *stage, uint64_t done, uint64_t total) {
    stage_clock *clock = user;
    (void)done;
    (void)total;
    if (clock->count > 0 && strcmp(clock->names[clock->count - 1], stage) == 0) return;
    if (clock->count == MAX_STAGES) return;
    clock->names[clock->count] = stage;
    clock->starts[clock->count] = bench_now();
    clock->count++;
}

static double stage_seconds(const stage_clock *clock, const char *stage, double end) {
    double seconds = 0.0;
    for (int i = 0; i < clock->count; ++i)
        if (strcmp(clock->names[i], stage) == 0)
            seconds += (i + 1 < clock->count ? clock->starts[i + 1] : end) - clock->starts[i];
    return seconds;
}

typedef struct build_timing {
    double add_s, finish_s;
    double sort_s, levels_s, attributes_s; /* parts of finish_s */
    double user_s, sys_s;                  /* CPU time of the process over the timed calls */
    svdag_build_stats stats;
    uint64_t peak_bytes;
} build_timing;

static void cpu_times(double *user, double *sys) {
    struct rusage usage;
    getrusage(RUSAGE_SELF, &usage);
    *user = (double)usage.ru_utime.tv_sec + (double)usage.ru_utime.tv_usec * 1e-6;
    *sys = (double)usage.ru_stime.tv_sec + (double)usage.ru_stime.tv_usec * 1e-6;
}

static const char *counter_name(svdag_counter_mode mode) {
    switch (mode) {
    case SVDAG_COUNTERS_NONE: return "none";
    case SVDAG_COUNTERS_PER_NODE: return "per-node";
    case SVDAG_COUNTERS_PER_POINTER: return "per-pointer";
    default: break;
    }
    return "unknown";
}

static int run_build(const bench_voxels *v, uint32_t threads, svdag_counter_mode counters,
                     int reserve, uint32_t *xyz_batch, build_timing *out) {
    svdag_builder_options options = {.struct_size = sizeof options};
    svdag_builder *builder = NULL;
    svdag_result r;
    uint64_t rss_before;
    stage_clock clock;
    double t;
    memset(&options, 0, sizeof options);
    options.struct_size = sizeof options;
    memset(out, 0, sizeof *out);
    memset(&clock, 0, sizeof clock);
    options.progress = on_progress;
    options.progress_user = &clock;
    options.depth = v->depth;
    options.counters = counters;
    options.thread_count = threads;
    if (v->rgb && counters != SVDAG_COUNTERS_NONE) {
        options.attribute.channel_count = 3;
        options.attribute.channel_type = SVDAG_CHANNEL_U8;
        options.attribute.semantic = SVDAG_SEMANTIC_COLOR_SRGB;
    }
    bench_reset_peak_rss();
    rss_before = bench_rss_bytes();
    if ((r = svdag_builder_create(&options, &builder)) != SVDAG_OK) {
        fprintf(stderr, "bench_build: create: %s\n", svdag_result_string(r));
        return 1;
    }
    if (reserve) {
        double user0, sys0, user1, sys1;
        cpu_times(&user0, &sys0);
        t = bench_now();
        r = svdag_builder_reserve(builder, 0, v->count);
        out->add_s += bench_now() - t;
        cpu_times(&user1, &sys1);
        out->user_s += user1 - user0;
        out->sys_s += sys1 - sys0;
        if (r != SVDAG_OK) {
            fprintf(stderr, "bench_build: reserve: %s\n", svdag_result_string(r));
            svdag_builder_destroy(builder);
            return 1;
        }
    }
    for (size_t done = 0; done < v->count; done += BATCH) {
        size_t n = v->count - done < BATCH ? v->count - done : BATCH;
        double user0, sys0, user1, sys1;
        bench_decode_codes(v->codes + done, n, xyz_batch);
        cpu_times(&user0, &sys0);
        t = bench_now();
        r = svdag_builder_add_voxels(builder, 0, xyz_batch,
                                     options.attribute.channel_count ? v->rgb + 3 * done : NULL, n);
        out->add_s += bench_now() - t;
        cpu_times(&user1, &sys1);
        out->user_s += user1 - user0;
        out->sys_s += sys1 - sys0;
        if (r != SVDAG_OK) {
            fprintf(stderr, "bench_build: add: %s\n", svdag_result_string(r));
            svdag_builder_destroy(builder);
            return 1;
        }
    }
    {
        double user0, sys0, user1, sys1;
        cpu_times(&user0, &sys0);
        t = bench_now();
        r = svdag_builder_build(builder);
        out->finish_s = bench_now() - t;
        out->sort_s = stage_seconds(&clock, "sort", t + out->finish_s);
        out->levels_s = stage_seconds(&clock, "levels", t + out->finish_s);
        out->attributes_s = stage_seconds(&clock, "attributes", t + out->finish_s);
        cpu_times(&user1, &sys1);
        out->user_s += user1 - user0;
        out->sys_s += sys1 - sys0;
    }
    out->stats.struct_size = sizeof out->stats;
    if (r == SVDAG_OK) r = svdag_builder_stats(builder, &out->stats);
    out->peak_bytes = bench_peak_rss_bytes() - rss_before;
    svdag_builder_destroy(builder);
#ifdef __GLIBC__
    /* Give freed heap memory back, so the next build's growth of the
     * resident set is its own again. */
    malloc_trim(0);
#endif
    if (r != SVDAG_OK) {
        fprintf(stderr, "bench_build: finish: %s\n", svdag_result_string(r));
        return 1;
    }
    if (out->stats.voxel_count != v->count) {
        fprintf(stderr, "bench_build: the builder kept %" PRIu64 " of %zu unique voxels\n",
                out->stats.voxel_count, v->count);
        return 1;
    }
    return 0;
}

/* Reference for the builder's sort: one thread, LSD radix sort with 8-bit
 * digits over the 3*depth significant bits of the same shuffled codes, no
 * attributes. Returns seconds, or a negative value without memory. */
static double radix_sort_baseline(const bench_voxels *v, uint32_t *out_passes) {
    uint64_t *keys = malloc(v->count * sizeof *keys + 1);
    uint64_t *scratch = malloc(v->count * sizeof *scratch + 1);
    uint32_t passes = (3 * v->depth + 7) / 8;
    double t;
    if (!keys || !scratch) {
        free(keys);
        free(scratch);
        return -1.0;
    }
    memcpy(keys, v->codes, v->count * sizeof *keys);
    t = bench_now();
    for (uint32_t pass = 0; pass < passes; ++pass) {
        size_t offsets[256] = {0}, sum = 0;
        uint32_t shift = 8 * pass;
        uint64_t *swap;
        for (size_t i = 0; i < v->count; ++i) offsets[(keys[i] >> shift) & 0xffu]++;
        for (int d = 0; d < 256; ++d) {
            size_t n = offsets[d];
            offsets[d] = sum;
            sum += n;
        }
        for (size_t i = 0; i < v->count; ++i)
            scratch[offsets[(keys[i] >> shift) & 0xffu]++] = keys[i];
        swap = keys;
        keys = scratch;
        scratch = swap;
    }
    t = bench_now() - t;
    for (size_t i = 1; i < v->count; ++i)
        if (keys[i - 1] > keys[i]) {
            fprintf(stderr, "bench_build: the baseline sort is wrong\n");
            t = -1.0;
            break;
        }
    free(keys);
    free(scratch);
    *out_passes = passes;
    return t;
}

static void usage(void) {
    fprintf(stderr, "usage: bench_build --depth D [--threads 1,2] [--geometry-only] [--repeat R]\n"
                    "                   [--input unsorted|sorted] [--no-reserve]\n"
                    "                   [--counters none|per-node|per-pointer]\n");
}

int main(int argc, char **argv) {
    uint32_t depth = 0, thread_counts[8] = {1, 2};
    size_t thread_count_count = 2;
    int with_colors = 1, shuffled = 1, repeat = 1, reserve = 1;
    svdag_counter_mode counters = SVDAG_COUNTERS_PER_NODE;
    bench_voxels v;
    uint32_t *xyz_batch;
    double t, generate_s, shuffle_s = 0.0;
    int failed = 0;

    for (int i = 1; i < argc; ++i) {
        if (strcmp(argv[i], "--depth") == 0 && i + 1 < argc) {
            depth = (uint32_t)strtoul(argv[++i], NULL, 10);
        } else if (strcmp(argv[i], "--threads") == 0 && i + 1 < argc) {
            thread_count_count = bench_parse_list(argv[++i], thread_counts, 8);
        } else if (strcmp(argv[i], "--repeat") == 0 && i + 1 < argc) {
            repeat = (int)strtol(argv[++i], NULL, 10);
        } else if (strcmp(argv[i], "--no-reserve") == 0) {
            reserve = 0;
        } else if (strcmp(argv[i], "--geometry-only") == 0) {
            with_colors = 0;
        } else if (strcmp(argv[i], "--input") == 0 && i + 1 < argc) {
            ++i;
            if (strcmp(argv[i], "sorted") == 0)
                shuffled = 0;
            else if (strcmp(argv[i], "unsorted") != 0)
                thread_count_count = 0;
        } else if (strcmp(argv[i], "--counters") == 0 && i + 1 < argc) {
            ++i;
            if (strcmp(argv[i], "none") == 0)
                counters = SVDAG_COUNTERS_NONE;
            else if (strcmp(argv[i], "per-pointer") == 0)
                counters = SVDAG_COUNTERS_PER_POINTER;
            else if (strcmp(argv[i], "per-node") != 0)
                thread_count_count = 0;
        } else {
            thread_count_count = 0;
        }
    }
    if (depth < 4 || depth > 17 || thread_count_count == 0 || repeat < 1 || repeat > 100) {
        usage();
        return 2;
    }

    t = bench_now();
    if (bench_voxels_procedural(depth, 2, with_colors, &v) != 0) return 1;
    generate_s = bench_now() - t;
    if (shuffled) {
        t = bench_now();
        bench_voxels_shuffle(&v, 0x5eedu);
        shuffle_s = bench_now() - t;
    }
    printf("scene name=procedural depth=%u voxels=%zu attributes=%s generate_s=%.2f "
           "shuffle_s=%.2f held_mib=%.0f\n",
           depth, v.count, with_colors ? "rgb8" : "none", generate_s, shuffle_s,
           (double)(v.count * (8 + (with_colors ? 3 : 0))) / 1048576.0);
    fflush(stdout);

    xyz_batch = malloc(BATCH * 3 * sizeof *xyz_batch);
    if (!xyz_batch) {
        bench_voxels_free(&v);
        return 1;
    }
    for (size_t k = 0; k < thread_count_count && !failed; ++k) {
        build_timing timing;
        double total = 0.0;
        uint64_t peak = 0;
        memset(&timing, 0, sizeof timing);
        for (int run = 0; run < repeat && !failed; ++run) {
            build_timing attempt;
            if (run_build(&v, thread_counts[k], counters, reserve, xyz_batch, &attempt) != 0) {
                failed = 1;
                break;
            }
            if (attempt.peak_bytes > peak) peak = attempt.peak_bytes;
            if (run == 0 || attempt.add_s + attempt.finish_s < total) {
                timing = attempt;
                total = attempt.add_s + attempt.finish_s;
            }
        }
        if (failed) break;
        timing.peak_bytes = peak;
        printf("build scene=procedural depth=%u input=%s attributes=%s counters=%s threads=%u "
               "repeat=%d reserve=%d voxels=%zu add_s=%.3f finish_s=%.3f sort_s=%.3f levels_s=%.3f "
               "attributes_s=%.3f total_s=%.3f mvoxels_per_s=%.2f "
               "cpu_user_s=%.2f cpu_sys_s=%.2f dag_bytes=%" PRIu64 " builder_peak_mib=%.0f\n",
               depth, shuffled ? "unsorted" : "sorted", with_colors ? "rgb8" : "none",
               counter_name(counters), thread_counts[k], repeat, reserve, v.count, timing.add_s,
               timing.finish_s, timing.sort_s, timing.levels_s, timing.attributes_s, total,
               (double)v.count / total / 1e6, timing.user_s, timing.sys_s, timing.stats.dag_bytes,
               (double)timing.peak_bytes / 1048576.0);
        fflush(stdout);
    }
    free(xyz_batch);
    if (!failed && shuffled) {
        uint32_t passes = 0;
        double seconds = radix_sort_baseline(&v, &passes);
        if (seconds < 0.0)
            failed = 1;
        else
            printf("sort_baseline depth=%u keys=%zu passes=%u threads=1 seconds=%.3f "
                   "mkeys_per_s=%.2f\n",
                   depth, v.count, passes, seconds, (double)v.count / seconds / 1e6);
    }
    bench_voxels_free(&v);
    return failed;
}
