/*
 * bench_codecs - colour codecs: rate, quality, encode and decode speed,
 * and what level-of-detail colours cost.
 *
 *   bench_codecs [--procedural DEPTH | --vox FILE | --svdag FILE]
 *                [--codecs legacy-ib,fixed-ia,native] [--errors 0.02,0.05,...]
 *                [--threads N] [--lod] [--queries N]
 *
 * Input: the procedural scene at DEPTH (default 9), a .vox model, or the
 * first colour stream of an .svdag file (e.g. a voxelized textured mesh).
 * For each codec and bound it prints one line:
 *
 *   bench_codecs source=S codec=C metric=max error=E colors=N bits_per_color=B
 *     psnr=P max_error=M encode_mcps=X threads=T decode_range_mcps=R
 *     decode_sorted_mcps=Q decode_sorted_sparse_mcps=Q2 decode_random_mcps=D
 *
 * (M colours per second. encode_mcps is wall clock on --threads threads;
 * encode_mcps_per_cpu divides by the CPU seconds of all threads, and the
 * decode rates by the CPU seconds of the one decoding thread, because the
 * shared machine makes wall-clock figures measure the neighbours.)
 * With --lod the same scene is built in LOD mode too and, per codec, one
 * line gives the stream's bits per voxel in leaf and LOD mode:
 *
 *   bench_codecs_lod source=S codec=C error=E voxels=V leaf_bits_per_voxel=A
 *     lod_elements=L lod_bits_per_voxel=B lod_cost=B/A
 */
#define SVDAG_EXPERIMENTAL /* re-encoding, traversal */
#include <math.h>
#include <stdio.h>
#include <time.h>
#include <stdlib.h>
#include <string.h>

#include "bench_common.h"
#include "svdag.h"

/* CPU seconds of this thread / of the process: the machine is shared, so
 * wall-clock rates mostly measure the neighbours; CPU time measures the
 * code. */
static double thread_cpu(void) {
    struct timespec t;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}
static double process_cpu(void) {
    struct timespec t;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static const struct {
    const char *name;
    svdag_color_codec codec;
} codec_names[] = {{"raw", SVDAG_COLOR_RAW},
                   {"legacy-ib", SVDAG_COLOR_LEGACY_IB},
                   {"fixed-ia", SVDAG_COLOR_FIXED_IA},
                   {"native", SVDAG_COLOR_NATIVE}};

static int parse_codecs(const char *text, svdag_color_codec *out, int max) {
    int n = 0;
    char buf[256];
    snprintf(buf, sizeof buf, "%s", text);
    for (char *tok = strtok(buf, ","); tok && n < max; tok = strtok(NULL, ",")) {
        int found = 0;
        for (size_t i = 0; i < sizeof codec_names / sizeof *codec_names; i++)
            if (strcmp(tok, codec_names[i].name) == 0) {
                out[n++] = codec_names[i].codec;
                found = 1;
            }
        if (!found) return 0;
    }
    return n;
}

static int parse_doubles(const char *text, double *out, int max) {
    int n = 0;
    const char *p = text;
    while (*p && n < max) {
        char *end;
        out[n++] = strtod(p, &end);
        if (end == p) return 0;
        p = *end == ',' ? end + 1 : end;
    }
    return n;
}

/* A raw file of the voxels, in leaf or LOD mode. */
static void *build_raw(const bench_voxels *v, svdag_attribute_mode mode, uint32_t threads,
                       size_t *out_size) {
    svdag_builder_options o = {.struct_size = sizeof o};
    svdag_color_encode_options o_color = {.struct_size = sizeof o_color};
    o.color = &o_color;
    o.depth = v->depth;
    o.attribute_mode = mode;
    o.attribute = (svdag_attribute_format){3, SVDAG_CHANNEL_U8, SVDAG_SEMANTIC_COLOR_SRGB};
    o.thread_count = threads;
    svdag_builder *b;
    if (svdag_builder_create(&o, &b)) return NULL;
    uint32_t *xyz = malloc(v->count * 12);
    bench_decode_codes(v->codes, v->count, xyz);
    void *data = NULL;
    if (svdag_builder_add_voxels(b, 0, xyz, v->rgb, v->count) == SVDAG_OK)
        svdag_builder_write_memory(b, NULL, &data, out_size, NULL);
    free(xyz);
    svdag_builder_destroy(b);
    return data;
}

static uint64_t stream_bytes(const svdag_reader *r) {
    svdag_attribute_stream_info si = {.struct_size = sizeof si};
    return svdag_reader_attribute_stream(r, 0, &si) == SVDAG_OK ? si.stored_bytes : 0;
}

typedef struct run {
    const char *source;
    uint32_t threads;
    size_t queries;
} run;

static void measure(const run *ctx, const svdag_reader *raw, svdag_color_codec codec,
                    double error) {
    svdag_info info = {.struct_size = sizeof info};
    svdag_reader_info(raw, &info);
    uint64_t n = info.attribute_count;
    uint8_t *want = malloc(3 * n + 3), *got = malloc(3 * n + 3);
    svdag_reader_attribute_range(raw, 0, 0, n, want, 3 * n);
    svdag_reencode_options o = {.struct_size = sizeof o};
    svdag_color_encode_options o_color = {.struct_size = sizeof o_color};
    o.color = &o_color;
    o_color.codec = codec;
    o_color.max_error = error;
    o_color.thread_count = ctx->threads;
    void *file = NULL;
    size_t size = 0;
    svdag_error e;
    double t0 = bench_now(), c0 = process_cpu();
    svdag_result res = svdag_reencode_memory(raw, &o, &file, &size, &e);
    double encode_s = bench_now() - t0, encode_cpu = process_cpu() - c0;
    if (res) {
        printf("bench_codecs source=%s codec=%s error=%g status=%s\n", ctx->source,
               svdag_color_codec_name(codec), error, svdag_result_string(res));
        free(want);
        free(got);
        return;
    }
    svdag_reader *r = NULL;
    svdag_reader_open_memory(file, size, NULL, &r, &e);
    t0 = thread_cpu();
    svdag_reader_attribute_range(r, 0, 0, n, got, 3 * n);
    double range_s = thread_cpu() - t0;
    double sum2 = 0;
    uint32_t max2 = 0;
    for (uint64_t i = 0; i < n; i++) {
        uint32_t s = 0;
        for (int c = 0; c < 3; c++) {
            int d = (int)want[3 * i + c] - (int)got[3 * i + c];
            s += (uint32_t)(d * d);
        }
        sum2 += s;
        if (s > max2) max2 = s;
    }
    double mse = sum2 / (3.0 * (double)n);
    double psnr = mse > 0 ? 10.0 * log10(255.0 * 255.0 / mse) : 99.0;
    /* sorted batch: every index in order (a whole Morton-ordered query set)
     * and a sorted sparse subset (every ~8th); random single lookups. */
    uint64_t *idx = malloc(8 * n + 8);
    for (uint64_t i = 0; i < n; i++) idx[i] = i;
    t0 = thread_cpu();
    svdag_reader_attribute_batch(r, 0, idx, n, got, 3 * n);
    double sorted_s = thread_cpu() - t0;
    uint64_t seed = 42, m = 0;
    for (uint64_t i = 0; i < n; i++)
        if (bench_random(&seed) % 8 == 0) idx[m++] = i;
    t0 = thread_cpu();
    svdag_reader_attribute_batch(r, 0, idx, m, got, 3 * n);
    double sparse_s = thread_cpu() - t0;
    size_t q = ctx->queries;
    for (size_t i = 0; i < q && i < n; i++) idx[i] = bench_random(&seed) % n;
    if (q > n) q = n;
    uint8_t c[3];
    unsigned sink = 0;
    t0 = thread_cpu();
    for (size_t i = 0; i < q; i++) {
        svdag_reader_attribute(r, 0, idx[i], c, 3);
        sink += c[0];
    }
    double random_s = thread_cpu() - t0;
    printf("bench_codecs source=%s codec=%s metric=max error=%g colors=%llu bits_per_color=%.3f "
           "psnr=%.2f max_error=%.4f encode_mcps=%.2f encode_mcps_per_cpu=%.2f threads=%u "
           "decode_range_mcps=%.1f "
           "decode_sorted_mcps=%.1f decode_sorted_sparse_mcps=%.1f decode_random_mcps=%.1f%s\n",
           ctx->source, svdag_color_codec_name(codec), error, (unsigned long long)n,
           8.0 * (double)stream_bytes(r) / (double)n, psnr, sqrt((double)max2) / 255.0,
           (double)n / encode_s / 1e6, (double)n / encode_cpu / 1e6, ctx->threads,
           (double)n / range_s / 1e6, (double)n / sorted_s / 1e6, (double)m / sparse_s / 1e6,
           (double)q / random_s / 1e6, sink == 1 ? " " : "");
    fflush(stdout);
    svdag_reader_close(r);
    svdag_buffer_free(NULL, file, size);
    free(idx);
    free(want);
    free(got);
}

static double coded_bits(const svdag_reader *raw, svdag_color_codec codec, double error,
                         uint32_t threads) {
    if (codec == SVDAG_COLOR_RAW) return 8.0 * (double)stream_bytes(raw);
    svdag_reencode_options o = {.struct_size = sizeof o};
    svdag_color_encode_options o_color = {.struct_size = sizeof o_color};
    o.color = &o_color;
    o_color.codec = codec;
    o_color.max_error = error;
    o_color.thread_count = threads;
    void *file = NULL;
    size_t size = 0;
    if (svdag_reencode_memory(raw, &o, &file, &size, NULL)) return -1;
    svdag_reader *r = NULL;
    double bits = -1;
    if (svdag_reader_open_memory(file, size, NULL, &r, NULL) == SVDAG_OK)
        bits = 8.0 * (double)stream_bytes(r);
    svdag_reader_close(r);
    svdag_buffer_free(NULL, file, size);
    return bits;
}

int main(int argc, char **argv) {
    uint32_t depth = 9, threads = 2;
    const char *vox = NULL, *svdag_path = NULL;
    svdag_color_codec codecs[8] = {SVDAG_COLOR_LEGACY_IB, SVDAG_COLOR_FIXED_IA, SVDAG_COLOR_NATIVE};
    int codec_count = 3;
    double errors[16] = {0.02, 0.05, 0.1};
    int error_count = 3, lod = 0;
    size_t queries = 2000000;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i], *v = i + 1 < argc ? argv[i + 1] : NULL;
        if (!strcmp(a, "--procedural") && v)
            depth = (uint32_t)atoi(argv[++i]);
        else if (!strcmp(a, "--vox") && v)
            vox = argv[++i];
        else if (!strcmp(a, "--svdag") && v)
            svdag_path = argv[++i];
        else if (!strcmp(a, "--threads") && v)
            threads = (uint32_t)atoi(argv[++i]);
        else if (!strcmp(a, "--queries") && v)
            queries = (size_t)atol(argv[++i]);
        else if (!strcmp(a, "--codecs") && v)
            codec_count = parse_codecs(argv[++i], codecs, 8);
        else if (!strcmp(a, "--errors") && v)
            error_count = parse_doubles(argv[++i], errors, 16);
        else if (!strcmp(a, "--lod"))
            lod = 1;
        else {
            fprintf(stderr,
                    "usage: bench_codecs [--procedural DEPTH | --vox FILE | --svdag FILE] "
                    "[--codecs LIST] [--errors LIST] [--threads N] [--lod] [--queries N]\n");
            return 1;
        }
    }
    if (!codec_count || !error_count) {
        fprintf(stderr, "bench_codecs: bad --codecs or --errors list\n");
        return 1;
    }
    bench_voxels v;
    memset(&v, 0, sizeof v);
    char source[512];
    svdag_reader *raw = NULL;
    void *raw_file = NULL;
    size_t raw_size = 0;
    if (svdag_path) {
        snprintf(source, sizeof source, "%s", svdag_path);
        svdag_reader *in = NULL;
        svdag_error e;
        if (svdag_reader_open_file(svdag_path, NULL, &in, &e)) {
            fprintf(stderr, "bench_codecs: %s: %s\n", svdag_path, e.message);
            return 2;
        }
        /* re-encoded to raw, so every codec starts from the same colours */
        svdag_reencode_options o = {.struct_size = sizeof o};
        svdag_color_encode_options o_color = {.struct_size = sizeof o_color};
        o.color = &o_color;
        if (svdag_reencode_memory(in, &o, &raw_file, &raw_size, &e)) {
            fprintf(stderr, "bench_codecs: %s: %s\n", svdag_path, e.message);
            return 2;
        }
        svdag_reader_close(in);
        lod = 0; /* the voxels are not at hand */
    } else {
        if (vox) {
            snprintf(source, sizeof source, "%s", vox);
            if (bench_voxels_vox(vox, 1, &v)) {
                fprintf(stderr, "bench_codecs: cannot load %s\n", vox);
                return 2;
            }
        } else {
            snprintf(source, sizeof source, "procedural-%u", 1u << depth);
            if (bench_voxels_procedural(depth, threads, 1, &v)) return 2;
        }
        raw_file = build_raw(&v, SVDAG_ATTRIBUTES_LEAF, threads, &raw_size);
    }
    if (!raw_file || svdag_reader_open_memory(raw_file, raw_size, NULL, &raw, NULL)) {
        fprintf(stderr, "bench_codecs: cannot build the raw file\n");
        return 2;
    }
    run ctx = {source, threads, queries};
    for (int c = 0; c < codec_count; c++)
        for (int k = 0; k < error_count; k++) {
            measure(&ctx, raw, codecs[c], errors[k]);
            if (codecs[c] == SVDAG_COLOR_RAW) break;
        }
    if (lod) {
        size_t lod_size = 0;
        void *lod_file = build_raw(&v, SVDAG_ATTRIBUTES_LOD, threads, &lod_size);
        svdag_reader *lr = NULL;
        if (lod_file && svdag_reader_open_memory(lod_file, lod_size, NULL, &lr, NULL) == SVDAG_OK) {
            svdag_info li = {.struct_size = sizeof li};
            svdag_reader_info(lr, &li);
            svdag_color_codec all[4] = {SVDAG_COLOR_RAW, SVDAG_COLOR_LEGACY_IB,
                                        SVDAG_COLOR_FIXED_IA, SVDAG_COLOR_NATIVE};
            for (int c = 0; c < 4; c++) {
                double e = 0.05;
                double leaf = coded_bits(raw, all[c], e, threads);
                double lodb = coded_bits(lr, all[c], e, threads);
                if (leaf < 0 || lodb < 0) continue;
                printf("bench_codecs_lod source=%s codec=%s error=%g voxels=%llu "
                       "leaf_bits_per_voxel=%.3f lod_elements=%llu lod_bits_per_voxel=%.3f "
                       "lod_cost=%.3f\n",
                       source, svdag_color_codec_name(all[c]), e, (unsigned long long)v.count,
                       leaf / (double)v.count, (unsigned long long)li.attribute_count,
                       lodb / (double)v.count, lodb / leaf);
            }
        }
        svdag_reader_close(lr);
        svdag_buffer_free(NULL, lod_file, lod_size);
    }
    svdag_reader_close(raw);
    svdag_buffer_free(NULL, raw_file, raw_size);
    bench_voxels_free(&v);
    return 0;
}
