/* Size, error bound and rate of the colour encoders on real scenes (issue
 * 11, defect 12): every shared .vox model and the shared textured meshes
 * voxelized at a small resolution, through legacy-ib, fixed-ia and native
 * over a ladder of bounds, with the public API (svdag_reencode_memory and
 * its svdag_color_report).
 *
 *   - size [CSTR-006]: no stream is larger than its raw form plus a few
 *     fixed bytes (64, and 16 per 8192 colours);
 *   - report: the colours the report counts above the bound are exactly
 *     the decoded colours above it, and its largest and RMS errors are the
 *     decoded ones; native never misses;
 *   - rate: the stream does not grow as the bound loosens (by at most
 *     RATE_SLACK: see there).
 *
 *   test_codec_bounds CASE [DIR] [--sanitizer-subset]
 *       DIR: the voxelized meshes (*.svdag); --sanitizer-subset (passed by
 *       the sanitizer build, tests/README.md): every model and codec, at
 *       the bounds of sanitizer_ladder only. */
#define SVDAG_EXPERIMENTAL /* re-encoding */
#include "testing_file.h"

#include <math.h>

#include "testing_vox.h"

/* How much a stream may grow as the bound loosens. The cuts are optimal
 * over the candidates they verified, and a looser bound changes which
 * candidates get verified (native, legacy-ib), or shifts the greedy merges
 * (fixed-ia): the largest rise measured over 15 bounds from 0 to 0.5 on
 * these models is 0.17% (legacy-ib, test_multiple_model_scene, 0 to
 * 0.005). The native figures grew by 27%, the published legacy-ib
 * encoder's by up to 10.6%. */
#define RATE_SLACK 0.005

typedef struct bound_ladder {
    const double *bounds;
    size_t count;
} bound_ladder;

static const double full_max[] = {0.0, 0.005, 0.01, 0.02, 0.05, 0.1, 0.2};
static const double full_rms[] = {0.01, 0.05};
/* The sanitizer build's share: the ends and the middle of the max ladder,
 * so every encoder still runs instrumented from lossless to loose, and the
 * rate check still compares a tighter with a looser bound. */
static const double sanitizer_max[] = {0.0, 0.02, 0.2};
static const double sanitizer_rms[] = {0.05};
#define LADDER_OF(a) ((bound_ladder){a, sizeof a / sizeof a[0]})
static bound_ladder ladder, rms_ladder;

static const svdag_color_codec codecs[] = {SVDAG_COLOR_LEGACY_IB, SVDAG_COLOR_FIXED_IA,
                                           SVDAG_COLOR_NATIVE};

/* What the size obligation allows over the raw section. */
static uint64_t size_slack(uint64_t n) { return 64 + 16 * ((n + 8191) / 8192); }

/* A raw file of a .vox scene (NULL when it has no voxels). */
static uint8_t *vox_file(const char *path, size_t *out_size) {
    uint32_t *xyz = NULL, depth = 0;
    uint8_t *rgb = NULL;
    size_t n = 0;
    if (!test_vox_voxels(path, &xyz, &rgb, &n, &depth)) return NULL;
    svdag_builder_options o = {.struct_size = sizeof o};
    o.depth = depth;
    o.attribute = (svdag_attribute_format){3, SVDAG_CHANNEL_U8, SVDAG_SEMANTIC_COLOR_SRGB};
    svdag_builder *b = NULL;
    void *data = NULL;
    svdag_result r = svdag_builder_create(&o, &b);
    if (!r) r = svdag_builder_add_voxels(b, 0, xyz, rgb, n);
    if (!r) r = svdag_builder_write_memory(b, NULL, &data, out_size, NULL);
    CHECK_RESULT(r, SVDAG_OK);
    svdag_builder_destroy(b);
    free(xyz);
    free(rgb);
    return data;
}

/* One encode of stream 0 and the checks of the report against the decoded
 * colours. Returns the stream's stored bytes (0 on failure). */
static uint64_t encode_and_check(const char *model, svdag_reader *r, const uint8_t *want,
                                 uint64_t n, svdag_color_codec codec, svdag_color_metric metric,
                                 double bound, svdag_color_report *out_rep) {
    svdag_reencode_options o = {.struct_size = sizeof o};
    svdag_color_encode_options o_color = {.struct_size = sizeof o_color};
    o.color = &o_color;
    o_color.codec = codec;
    o_color.metric = metric;
    o_color.max_error = bound;
    o_color.thread_count = 2;
    svdag_color_report rep[2] = {{.struct_size = sizeof rep[0]}, {.struct_size = sizeof rep[1]}};
    o_color.report = rep;
    o_color.report_count = 2;
    void *coded = NULL;
    size_t size = 0;
    svdag_error e;
    svdag_result res = svdag_reencode_memory(r, &o, &coded, &size, &e);
    CHECK_RESULT(res, SVDAG_OK);
    if (res) return 0;
    CHECK(rep[0].encoded && rep[0].codec == codec && rep[0].element_count == n);
    CHECK(!rep[1].encoded);                          /* no stream 1: zeroed */
    CHECK_EQ_U64(rep[1].struct_size, sizeof rep[1]); /* kept when zeroed */
    svdag_reader *cr = test_open(coded, size, &e);
    CHECK(cr != NULL);
    uint64_t stored = 0;
    if (cr) {
        svdag_attribute_stream_info si = {.struct_size = sizeof si};
        CHECK_RESULT(svdag_reader_attribute_stream(cr, 0, &si), SVDAG_OK);
        stored = si.stored_bytes;
        CHECK_EQ_U64(rep[0].stored_bytes, stored);
        CHECK_EQ_U64(rep[0].raw_bytes, 32 + 3 * n);
        if (stored > rep[0].raw_bytes + size_slack(n)) {
            fprintf(stderr, "  %s %s %s %.3f: %llu bytes for %llu raw\n", model,
                    svdag_color_codec_name(codec), metric ? "rms" : "max", bound,
                    (unsigned long long)stored, (unsigned long long)rep[0].raw_bytes);
            test_failures++;
        }
        uint8_t *got = malloc(3 * n + 3);
        CHECK_RESULT(svdag_reader_attribute_range(cr, 0, 0, n, got, 3 * n), SVDAG_OK);
        double limit2 = bound * 255.0 * bound * 255.0 + 1e-6;
        test_color_errors m = test_measure_colors(want, got, n, limit2);
        double sum2 = m.sum2;
        uint64_t over = m.over;
        uint32_t worst = m.worst2;
        CHECK(fabs(rep[0].max_error - sqrt((double)worst) / 255.0) < 1e-9);
        CHECK(fabs(rep[0].rms_error - sqrt(sum2 / (double)n) / 255.0) < 1e-9);
        if (metric == SVDAG_METRIC_MAX_RGB)
            CHECK_EQ_U64(rep[0].over_bound, over);
        else if (rep[0].over_bound == 0)
            CHECK(sum2 / (double)n <= limit2);
        if (codec == SVDAG_COLOR_NATIVE) CHECK_EQ_U64(rep[0].over_bound, 0);
        free(got);
        svdag_reader_close(cr);
    }
    svdag_buffer_free(NULL, coded, size);
    if (out_rep) *out_rep = rep[0];
    return stored;
}

/* Every codec over the ladders on one model: size, report and rate. */
static void check_model(const char *model, const uint8_t *file, size_t size) {
    svdag_error e;
    svdag_reader *r = test_open(file, size, &e);
    CHECK(r != NULL);
    if (!r) return;
    svdag_info info = {.struct_size = sizeof info};
    svdag_reader_info(r, &info);
    uint64_t n = info.attribute_count;
    uint8_t *want = malloc(3 * n + 3);
    CHECK_RESULT(svdag_reader_attribute_range(r, 0, 0, n, want, 3 * n), SVDAG_OK);
    for (size_t c = 0; c < sizeof codecs / sizeof codecs[0]; c++) {
        for (int metric = 0; metric < 2; metric++) {
            /* The rms metric on native, whose blocks are bounded by it. */
            if (metric && codecs[c] != SVDAG_COLOR_NATIVE) continue;
            const double *bounds = metric ? rms_ladder.bounds : ladder.bounds;
            size_t count = metric ? rms_ladder.count : ladder.count;
            uint64_t best = UINT64_MAX;
            double worst_rise = 0;
            printf("  %-26s %-9s %s:", model, svdag_color_codec_name(codecs[c]),
                   metric ? "rms" : "max");
            for (size_t b = 0; b < count; b++) {
                uint64_t stored = encode_and_check(model, r, want, n, codecs[c],
                                                   (svdag_color_metric)metric, bounds[b], NULL);
                printf(" %.4f", 8.0 * (double)stored / (double)n);
                if (best != UINT64_MAX && stored > best) {
                    double rise = (double)(stored - best) / (double)best;
                    if (rise > worst_rise) worst_rise = rise;
                    if (rise > RATE_SLACK) {
                        fprintf(stderr, "\n  %s %s: %llu bytes at %.3f, %llu at a tighter bound\n",
                                model, svdag_color_codec_name(codecs[c]),
                                (unsigned long long)stored, bounds[b], (unsigned long long)best);
                        test_failures++;
                    }
                }
                if (stored < best) best = stored;
            }
            printf(" bits/colour; largest rise %.2f%%\n", 100 * worst_rise);
        }
    }
    free(want);
    svdag_reader_close(r);
}

/* The palette scene of the report: the largest shared .vox scene
 * (scene_store8, 441,118 colours in 49 palette colours). Before the fix,
 * fixed-ia at 0.01 stored 64.7 bits a colour (2.7x raw) with its largest
 * error 0.0235 above the bound and nothing said; native stored 54.8, 58.2
 * and 69.6 KB at 0.01, 0.05 and 0.1 (growing as the bound loosened). */
static int palette_status = 0;
static void palette_scene_of_the_report_stays_within_raw_and_says_what_it_missed(void) {
    size_t size;
    uint8_t *file = vox_file(SVDAG_SHARED_DATA "/vox/scene_store8.vox", &size);
    if (!file) {
        palette_status = 77;
        return;
    }
    svdag_reader *r = test_open(file, size, NULL);
    CHECK(r != NULL);
    if (r) {
        svdag_info info = {.struct_size = sizeof info};
        svdag_reader_info(r, &info);
        uint64_t n = info.attribute_count;
        CHECK_EQ_U64(n, 441118);
        uint8_t *want = malloc(3 * n);
        CHECK_RESULT(svdag_reader_attribute_range(r, 0, 0, n, want, 3 * n), SVDAG_OK);
        svdag_color_report rep = {.struct_size = sizeof rep};
        uint64_t fixed = encode_and_check("scene_store8", r, want, n, SVDAG_COLOR_FIXED_IA,
                                          SVDAG_METRIC_MAX_RGB, 0.01, &rep);
        printf("  fixed-ia at 0.01: %.2f bits per colour (raw 24), largest error %.4f, %llu "
               "colours above the bound\n",
               8.0 * (double)fixed / (double)n, rep.max_error, (unsigned long long)rep.over_bound);
        CHECK(fixed <= rep.raw_bytes + size_slack(n));
        CHECK(rep.max_error > 0.01 && rep.over_bound > 0); /* said, not silent */
        uint64_t native[3];
        static const double bounds[3] = {0.01, 0.05, 0.1};
        for (int b = 0; b < 3; b++) {
            native[b] = encode_and_check("scene_store8", r, want, n, SVDAG_COLOR_NATIVE,
                                         SVDAG_METRIC_MAX_RGB, bounds[b], &rep);
            CHECK_EQ_U64(rep.over_bound, 0);
            CHECK(rep.max_error <= bounds[b]);
        }
        printf("  native at 0.01, 0.05, 0.1: %.1f, %.1f, %.1f KB\n", (double)native[0] / 1000.0,
               (double)native[1] / 1000.0, (double)native[2] / 1000.0);
        CHECK(native[1] <= native[0] && native[2] <= native[1]);
        free(want);
    }
    svdag_reader_close(r);
    free(file);
}

static int vox_status = 0;
static int vox_files = 0;
static void check_vox_model(void *user, const char *path, const char *name) {
    (void)user;
    size_t size;
    uint8_t *file = vox_file(path, &size);
    if (!file) return;
    check_model(name, file, size);
    free(file);
    vox_files++;
}

static void every_shared_vox_model_within_raw_reported_and_monotone(void) {
    vox_files = 0;
    if (test_for_each_file(SVDAG_SHARED_DATA "/vox", ".vox", check_vox_model, NULL) < 0 ||
        !vox_files)
        vox_status = 77;
}

/* The voxelized meshes come from the fixture codecs.voxelize_meshes
 * (svdag voxelize at 128^3) in the directory given on the command line. */
static const char *mesh_dir = NULL;
static int mesh_status = 0;
static int mesh_files = 0;
static void check_mesh_model(void *user, const char *path, const char *name) {
    (void)user;
    size_t size;
    uint8_t *file = test_read_file(path, &size);
    if (!file) return;
    check_model(name, file, size);
    free(file);
    mesh_files++;
}

static void voxelized_shared_meshes_within_raw_reported_and_monotone(void) {
    mesh_files = 0;
    if (!mesh_dir || test_for_each_file(mesh_dir, ".svdag", check_mesh_model, NULL) < 0 ||
        !mesh_files)
        mesh_status = 77;
}

int main(int argc, char **argv) {
    static const test_case cases[] = {
        {"palette_scene_of_the_report_stays_within_raw_and_says_what_it_missed",
         palette_scene_of_the_report_stays_within_raw_and_says_what_it_missed},
        {"every_shared_vox_model_within_raw_reported_and_monotone",
         every_shared_vox_model_within_raw_reported_and_monotone},
        {"voxelized_shared_meshes_within_raw_reported_and_monotone",
         voxelized_shared_meshes_within_raw_reported_and_monotone},
    };
    int sanitizer_subset = 0;
    for (int i = 2; i < argc; i++) {
        if (!strcmp(argv[i], "--sanitizer-subset"))
            sanitizer_subset = 1;
        else
            mesh_dir = argv[i];
    }
    ladder = sanitizer_subset ? LADDER_OF(sanitizer_max) : LADDER_OF(full_max);
    rms_ladder = sanitizer_subset ? LADDER_OF(sanitizer_rms) : LADDER_OF(full_rms);
    if (sanitizer_subset) printf("  sanitizer build: the bounds of sanitizer_max and _rms only\n");
    int rc = test_main(argc, argv, cases, sizeof cases / sizeof cases[0]);
    if (rc == 0 && argc > 1) {
        if (!strcmp(argv[1], cases[0].name) && palette_status) return palette_status;
        if (!strcmp(argv[1], cases[1].name) && vox_status) return vox_status;
        if (!strcmp(argv[1], cases[2].name) && mesh_status) return mesh_status;
    }
    return rc;
}
