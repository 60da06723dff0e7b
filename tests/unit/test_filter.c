/* Quad-linear sampling (spec 9.8): the worked example's numbers, the fast
 * path equal to the naive one bit for bit, both against a reference that
 * does the spec's arithmetic on its own in double precision (occupancy from
 * the input voxels, node colours read back through the plain queries), and
 * the special cases: isolated voxel, empty space, the grid border, the
 * coarsest level, integer and fractional lod, files without LOD colours,
 * bad input. */
#define SVDAG_EXPERIMENTAL
#include "svdag_testing.h"
#ifdef SVDAG_TEST_WITH_VOX
#include "svdag_vox.h"
#endif

#include <math.h>

/* ---- the reference ------------------------------------------------ */

/* A voxel set with the Morton codes of its occupied nodes on every level. */
typedef struct ref_scene {
    const svdag_reader *r;
    uint32_t depth;
    int srgb, lod;
    uint64_t *codes[22]; /* sorted, per level (0 = voxels) */
    size_t count[22];
} ref_scene;

static int cmp_u64(const void *a, const void *b) {
    uint64_t x = *(const uint64_t *)a, y = *(const uint64_t *)b;
    return x < y ? -1 : x > y;
}

static void ref_init(ref_scene *s, const svdag_reader *r, const uint32_t *xyz, size_t n,
                     uint32_t depth, int srgb, int lod) {
    memset(s, 0, sizeof *s);
    s->r = r;
    s->depth = depth;
    s->srgb = srgb;
    s->lod = lod;
    for (uint32_t L = 0; L <= depth; L++) {
        uint64_t *c = malloc((n ? n : 1) * sizeof *c);
        for (size_t i = 0; i < n; i++)
            c[i] = svdag_morton_encode(xyz[3 * i] >> L, xyz[3 * i + 1] >> L, xyz[3 * i + 2] >> L);
        qsort(c, n, sizeof *c, cmp_u64);
        size_t m = 0;
        for (size_t i = 0; i < n; i++)
            if (!m || c[m - 1] != c[i]) c[m++] = c[i];
        s->codes[L] = c;
        s->count[L] = m;
    }
}

static void ref_free(ref_scene *s) {
    for (uint32_t L = 0; L <= s->depth; L++) free(s->codes[L]);
}

static double srgb_to_linear(uint8_t v) {
    double c = v / 255.0;
    return c <= 0.04045 ? c / 12.92 : pow((c + 0.055) / 1.055, 2.4);
}

/* Colour of node (i, j, k) of level L, or 0 when the node is empty. */
static int ref_node(const ref_scene *s, uint32_t L, int64_t i, int64_t j, int64_t k,
                    double rgb[3]) {
    int64_t n = (int64_t)1 << (s->depth - L);
    if (i < 0 || j < 0 || k < 0 || i >= n || j >= n || k >= n) return 0;
    uint64_t code = svdag_morton_encode((uint32_t)i, (uint32_t)j, (uint32_t)k);
    int occupied = bsearch(&code, s->codes[L], s->count[L], sizeof code, cmp_u64) != NULL;
    svdag_node_ref node;
    svdag_result res = svdag_reader_node_at(s->r, 0, (uint32_t)(i << L), (uint32_t)(j << L),
                                            (uint32_t)(k << L), s->depth - L, &node);
    CHECK(occupied == (res == SVDAG_OK));
    if (!occupied) return 0;
    uint8_t e[4];
    CHECK_RESULT(svdag_reader_attribute(s->r, 0, node.attribute_index, e, sizeof e), SVDAG_OK);
    for (int a = 0; a < 3; a++) rgb[a] = s->srgb ? srgb_to_linear(e[a]) : e[a] / 255.0;
    return 1;
}

/* One level: colour and coverage W (0: empty). */
static double ref_level(const ref_scene *s, const double p[3], uint32_t L, double rgb[3]) {
    double size = (double)(1u << L), f[3];
    int64_t i0[3];
    for (int a = 0; a < 3; a++) {
        double u = p[a] / size - 0.5;
        i0[a] = (int64_t)floor(u);
        f[a] = u - floor(u);
    }
    double W = 0, acc[3] = {0, 0, 0};
    for (int k = 0; k < 8; k++) {
        int d[3] = {k & 1, (k >> 1) & 1, (k >> 2) & 1};
        double w = 1;
        for (int a = 0; a < 3; a++) w *= d[a] ? f[a] : 1 - f[a];
        double c[3];
        if (w == 0 || !ref_node(s, L, i0[0] + d[0], i0[1] + d[1], i0[2] + d[2], c)) continue;
        for (int a = 0; a < 3; a++) acc[a] += w * c[a];
        W += w;
    }
    for (int a = 0; a < 3; a++) rgb[a] = W > 0 ? acc[a] / W : 0;
    return W;
}

static void ref_sample(const ref_scene *s, const float in[4], double out[4]) {
    double p[3] = {in[0], in[1], in[2]}, lod = in[3];
    if (lod < 0 || !s->lod) lod = 0;
    if (lod > s->depth) lod = s->depth;
    uint32_t L = (uint32_t)floor(lod);
    double t = lod - L, c0[3], c1[3];
    double W0 = ref_level(s, p, L, c0), W1 = 0;
    if (t > 0) W1 = ref_level(s, p, L + 1, c1);
    double coverage = t > 0 ? (1 - t) * W0 + t * W1 : W0;
    for (int a = 0; a < 3; a++)
        out[a] = W0 > 0 && W1 > 0 ? (1 - t) * c0[a] + t * c1[a]
                 : W0 > 0         ? c0[a]
                 : W1 > 0         ? c1[a]
                                  : 0;
    out[3] = coverage;
}

/* ---- fixtures ------------------------------------------------------ */

typedef struct scene {
    void *file;
    size_t size;
    svdag_reader *r;
    uint32_t *xyz;
    size_t n;
    uint32_t depth;
} scene;

static void scene_open(scene *sc, uint32_t *xyz, const uint8_t *rgb, size_t n, uint32_t depth,
                       svdag_counter_mode cm, svdag_attribute_mode am, svdag_semantic semantic,
                       svdag_color_codec codec) {
    svdag_color_encode_options color = {.struct_size = sizeof color, .codec = codec};
    svdag_builder_options o = {.struct_size = sizeof o, .depth = depth};
    o.counters = cm;
    o.attribute_mode = am;
    o.attribute = (svdag_attribute_format){3, SVDAG_CHANNEL_U8, semantic};
    o.color = codec == SVDAG_COLOR_RAW ? NULL : &color;
    sc->file = test_build_file(&o, xyz, rgb, n, &sc->size);
    CHECK(sc->file != NULL);
    svdag_error err;
    sc->r = NULL;
    CHECK_RESULT(svdag_reader_open_memory(sc->file, sc->size, NULL, &sc->r, &err), SVDAG_OK);
    sc->xyz = xyz;
    sc->n = n;
    sc->depth = depth;
}

static void scene_close(scene *sc) {
    svdag_reader_close(sc->r);
    free(sc->file);
}

static float uniform(uint64_t *seed, float lo, float hi) {
    return lo + (hi - lo) * (float)((double)(uint32_t)(test_rand(seed) >> 40) / 16777216.0);
}

/* Positions around random voxels (up to 1.5 voxels away on each side, so
 * empty space, borders and weight-0 corners all occur) and lods from below
 * 0 to above the depth, a quarter of them integers. */
static float *random_samples(const scene *sc, uint64_t *seed, size_t count) {
    float *in = malloc(count * 4 * sizeof *in);
    for (size_t i = 0; i < count; i++) {
        const uint32_t *v = sc->xyz + 3 * (test_rand(seed) % sc->n);
        for (int a = 0; a < 3; a++) in[4 * i + a] = (float)v[a] + uniform(seed, -1.5f, 2.5f);
        float lod = uniform(seed, -0.5f, (float)sc->depth + 0.5f);
        in[4 * i + 3] = test_rand(seed) % 4 == 0 ? floorf(lod) : lod;
    }
    return in;
}

static svdag_sample_options path_options(svdag_sample_path path) {
    svdag_sample_options o = {.struct_size = sizeof o};
    o.path = path;
    return o;
}

/* Fast equal to naive bit for bit; optionally both against the reference. */
static void check_paths(const scene *sc, uint64_t seed, size_t count, int with_reference,
                        int srgb) {
    float *in = random_samples(sc, &seed, count);
    float *fast = malloc(count * 16), *naive = malloc(count * 16);
    svdag_sample_options of = path_options(SVDAG_SAMPLE_FAST),
                         on = path_options(SVDAG_SAMPLE_NAIVE);
    /* A file without LOD colours samples level 0 ([FILT-005]). */
    of.clamp_lod = on.clamp_lod = 1;
    CHECK_RESULT(svdag_reader_sample_quadlinear(sc->r, 0, in, count, &of, fast), SVDAG_OK);
    CHECK_RESULT(svdag_reader_sample_quadlinear(sc->r, 0, in, count, &on, naive), SVDAG_OK);
    size_t differ = 0, empty = 0, bad = 0;
    for (size_t i = 0; i < count; i++) {
        differ += memcmp(fast + 4 * i, naive + 4 * i, 16) != 0;
        empty += fast[4 * i + 3] == 0;
    }
    CHECK_EQ_U64(differ, 0);
    /* The random set reaches empty samples and non-empty ones. */
    CHECK(empty > 0 && empty < count);
    if (with_reference) {
        ref_scene ref;
        svdag_info info = {.struct_size = sizeof info};
        CHECK_RESULT(svdag_reader_info(sc->r, &info), SVDAG_OK);
        ref_init(&ref, sc->r, sc->xyz, sc->n, sc->depth, srgb,
                 info.attribute_mode == SVDAG_ATTRIBUTES_LOD);
        for (size_t i = 0; i < count; i++) {
            double want[4];
            ref_sample(&ref, in + 4 * i, want);
            int ok = (want[3] == 0) == (fast[4 * i + 3] == 0);
            for (int a = 0; a < 4; a++) ok &= fabs(want[a] - fast[4 * i + a]) <= 1e-5;
            if (!ok && bad++ < 5)
                fprintf(stderr, "sample (%g %g %g lod %g): %g %g %g %g, reference %g %g %g %g\n",
                        in[4 * i], in[4 * i + 1], in[4 * i + 2], in[4 * i + 3], fast[4 * i],
                        fast[4 * i + 1], fast[4 * i + 2], fast[4 * i + 3], want[0], want[1],
                        want[2], want[3]);
        }
        CHECK_EQ_U64(bad, 0);
        ref_free(&ref);
    }
    printf("     %zu samples, %zu empty, fast = naive\n", count, empty);
    free(in);
    free(fast);
    free(naive);
}

static uint8_t *random_colors(uint64_t *seed, size_t n) {
    uint8_t *rgb = malloc(3 * n);
    for (size_t i = 0; i < 3 * n; i++) rgb[i] = (uint8_t)test_rand(seed);
    return rgb;
}

/* ---- tests ----------------------------------------------------------- */

/* Spec 9.8's worked example on the file of 7.4's example. */
static void worked_example_gives_the_spec_numbers(void) {
    uint32_t xyz[] = {0, 0, 0, 1, 0, 0, 7, 7, 3, 4, 4, 4, 5, 4, 4, 6, 5, 4, 5, 6, 7};
    uint8_t rgb[21] = {255, 0, 0, 0, 0, 255};
    for (int i = 6; i < 21; i++) rgb[i] = 90;
    scene sc;
    scene_open(&sc, xyz, rgb, 7, 3, SVDAG_COUNTERS_PER_NODE, SVDAG_ATTRIBUTES_LOD,
               SVDAG_SEMANTIC_COLOR_SRGB, SVDAG_COLOR_RAW);
    uint8_t cell[3];
    CHECK_RESULT(svdag_reader_attribute(sc.r, 0, 2, cell, sizeof cell), SVDAG_OK);
    CHECK(cell[0] == 188 && cell[1] == 0 && cell[2] == 188);
    static const struct {
        float in[4];
        double want[4];
    } cases[] = {
        {{1.0f, 0.5f, 0.5f, 0.5f}, {0.501443, 0, 0.501443, 0.78125}},
        {{1.0f, 0.5f, 0.5f, 0.0f}, {0.5, 0, 0.5, 1.0}},
        {{1.0f, 0.5f, 0.5f, 1.0f}, {0.502886, 0, 0.502886, 0.5625}},
        {{3.5f, 3.5f, 3.5f, 0.0f}, {0, 0, 0, 0}},
    };
    for (size_t c = 0; c < sizeof cases / sizeof cases[0]; c++)
        for (int path = 0; path < 2; path++) {
            svdag_sample_options o = path_options((svdag_sample_path)path);
            float out[4];
            CHECK_RESULT(svdag_reader_sample(sc.r, 0, cases[c].in[0], cases[c].in[1],
                                             cases[c].in[2], cases[c].in[3], &o, out),
                         SVDAG_OK);
            for (int a = 0; a < 4; a++) CHECK(fabs(out[a] - cases[c].want[a]) <= 1e-5);
        }
    scene_close(&sc);
}

static void fast_path_equals_naive_and_reference_on_a_procedural_scene(void) {
    uint64_t seed = 14;
    size_t n = 4000;
    uint32_t *xyz = test_clustered_voxels(&seed, 7, n, 250);
    uint8_t *rgb = random_colors(&seed, n);
    scene sc;
    scene_open(&sc, xyz, rgb, n, 7, SVDAG_COUNTERS_PER_NODE, SVDAG_ATTRIBUTES_LOD,
               SVDAG_SEMANTIC_COLOR_SRGB, SVDAG_COLOR_RAW);
    check_paths(&sc, 1, 3000, 1, 1);
    scene_close(&sc);
    /* Per-pointer counters, a coded stream (the fast path's sorted batch
     * decode against single decodes), linear colours. */
    scene_open(&sc, xyz, rgb, n, 7, SVDAG_COUNTERS_PER_POINTER, SVDAG_ATTRIBUTES_LOD,
               SVDAG_SEMANTIC_COLOR_LINEAR, SVDAG_COLOR_NATIVE);
    check_paths(&sc, 2, 3000, 1, 0);
    scene_close(&sc);
    free(xyz);
    free(rgb);
}

#ifdef SVDAG_TEST_WITH_VOX
static const char *const vox_path = SVDAG_SHARED_DATA "/vox/Dragon_K.vox";

static void fast_path_equals_naive_and_reference_on_a_shared_vox_model(void) {
    svdag_error err;
    svdag_vox_scene *vs = NULL;
    CHECK_RESULT(svdag_vox_load_file(vox_path, NULL, &vs, &err), SVDAG_OK);
    if (!vs) return;
    size_t n = vs->voxel_count;
    uint32_t *xyz = malloc(n * 12);
    uint8_t *rgba = malloc(n * 4), *rgb = malloc(n * 3);
    svdag_vox_scene_pack(vs, xyz, rgba);
    uint32_t extent = 0, depth = 2;
    for (size_t i = 0; i < 3 * n; i++) extent = xyz[i] > extent ? xyz[i] : extent;
    while ((1u << depth) <= extent) depth++;
    for (size_t i = 0; i < n; i++) memcpy(rgb + 3 * i, rgba + 4 * i, 3);
    scene sc;
    scene_open(&sc, xyz, rgb, n, depth, SVDAG_COUNTERS_PER_NODE, SVDAG_ATTRIBUTES_LOD,
               SVDAG_SEMANTIC_COLOR_SRGB, SVDAG_COLOR_NATIVE);
    printf("     Dragon_K.vox: %zu voxels, depth %u\n", n, depth);
    check_paths(&sc, 3, 4000, 1, 1);
    scene_close(&sc);
    svdag_vox_scene_destroy(vs);
    free(xyz);
    free(rgba);
    free(rgb);
}
#endif

/* One voxel in the grid: its colour wherever it has weight, at every lod
 * (its ancestors' means are its own colour); empty elsewhere. */
static void an_isolated_voxel_returns_its_own_colour(void) {
    uint32_t xyz[] = {9, 20, 13};
    uint8_t rgb[] = {200, 30, 120};
    scene sc;
    scene_open(&sc, xyz, rgb, 1, 5, SVDAG_COUNTERS_PER_NODE, SVDAG_ATTRIBUTES_LOD,
               SVDAG_SEMANTIC_COLOR_SRGB, SVDAG_COLOR_RAW);
    uint64_t seed = 5;
    for (int i = 0; i < 500; i++) {
        float p[3], lod = i % 5 == 0 ? (float)(i % 7) : uniform(&seed, 0, 6);
        for (int a = 0; a < 3; a++) p[a] = (float)xyz[a] + 0.5f + uniform(&seed, -0.99f, 0.99f);
        float out[4];
        CHECK_RESULT(svdag_reader_sample(sc.r, 0, p[0], p[1], p[2], lod, NULL, out), SVDAG_OK);
        for (int a = 0; a < 3; a++) CHECK(fabs(out[a] - srgb_to_linear(rgb[a])) <= 1e-5);
        CHECK(out[3] > 0 && out[3] <= 1);
    }
    /* Two voxels away at lod 0: no occupied corner. */
    float out[4] = {1, 1, 1, 1};
    CHECK_RESULT(svdag_reader_sample(sc.r, 0, 11.5f, 20.5f, 13.5f, 0, NULL, out), SVDAG_OK);
    CHECK(out[0] == 0 && out[1] == 0 && out[2] == 0 && out[3] == 0);
    /* At its centre, exactly: full coverage. */
    CHECK_RESULT(svdag_reader_sample(sc.r, 0, 9.5f, 20.5f, 13.5f, 0, NULL, out), SVDAG_OK);
    CHECK(out[3] == 1.0f);
    scene_close(&sc);
}

/* The grid border: corners outside are empty (not clamped), positions far
 * outside are empty, the coarsest level is the root whatever lod above the
 * depth asks, and negative lod is lod 0. */
static void border_coarsest_level_and_lod_clamps(void) {
    uint32_t xyz[] = {0, 0, 0, 31, 31, 31, 1, 0, 0};
    uint8_t rgb[] = {250, 0, 0, 0, 250, 0, 0, 0, 250};
    scene sc;
    scene_open(&sc, xyz, rgb, 3, 5, SVDAG_COUNTERS_PER_NODE, SVDAG_ATTRIBUTES_LOD,
               SVDAG_SEMANTIC_COLOR_SRGB, SVDAG_COLOR_RAW);
    float out[4], ref[4];
    /* u = -0.3 on each axis: only corner 7, voxel (0,0,0), is in the grid. */
    CHECK_RESULT(svdag_reader_sample(sc.r, 0, 0.2f, 0.2f, 0.2f, 0, NULL, out), SVDAG_OK);
    CHECK(fabs(out[0] - srgb_to_linear(250)) <= 1e-5 && out[1] == 0 && out[2] == 0);
    CHECK(fabs(out[3] - 0.7 * 0.7 * 0.7) <= 1e-5);
    CHECK_RESULT(svdag_reader_sample(sc.r, 0, -5.0f, 3.0f, 1e30f, 0.5f, NULL, out), SVDAG_OK);
    CHECK(out[3] == 0);
    CHECK_RESULT(svdag_reader_sample(sc.r, 0, -0.6f, 0.5f, 0.5f, 0, NULL, out), SVDAG_OK);
    CHECK(out[3] == 0);
    /* Coarsest: the root, one node with its centre at 16: coverage is the
     * weight of that single corner, the colour the root's. */
    CHECK_RESULT(svdag_reader_sample(sc.r, 0, 16.0f, 16.0f, 16.0f, 5, NULL, ref), SVDAG_OK);
    CHECK(ref[3] == 1.0f);
    uint8_t root[3];
    CHECK_RESULT(svdag_reader_attribute(sc.r, 0, 0, root, sizeof root), SVDAG_OK);
    for (int a = 0; a < 3; a++) CHECK(fabs(ref[a] - srgb_to_linear(root[a])) <= 1e-5);
    CHECK_RESULT(svdag_reader_sample(sc.r, 0, 16.0f, 16.0f, 16.0f, 1e9f, NULL, out), SVDAG_OK);
    CHECK(memcmp(out, ref, sizeof out) == 0);
    CHECK_RESULT(svdag_reader_sample(sc.r, 0, 8.0f, 16.0f, 16.0f, 5, NULL, out), SVDAG_OK);
    CHECK(fabs(out[3] - 0.75) <= 1e-6);
    /* Between the last two levels: a blend of level 4 and the root. */
    CHECK_RESULT(svdag_reader_sample(sc.r, 0, 16.0f, 16.0f, 16.0f, 4.5f, NULL, out), SVDAG_OK);
    CHECK(out[3] > 0 && out[3] < 1);
    CHECK_RESULT(svdag_reader_sample(sc.r, 0, 0.7f, 0.5f, 0.5f, -3.0f, NULL, out), SVDAG_OK);
    CHECK_RESULT(svdag_reader_sample(sc.r, 0, 0.7f, 0.5f, 0.5f, 0.0f, NULL, ref), SVDAG_OK);
    CHECK(memcmp(out, ref, sizeof out) == 0);
    /* Integer lod reads one level: equal to the reference of level L alone,
     * and lod just above it is close (continuity from above). */
    CHECK_RESULT(svdag_reader_sample(sc.r, 0, 1.3f, 0.9f, 0.6f, 1.0f, NULL, ref), SVDAG_OK);
    CHECK_RESULT(svdag_reader_sample(sc.r, 0, 1.3f, 0.9f, 0.6f, 1.0001f, NULL, out), SVDAG_OK);
    for (int a = 0; a < 4; a++) CHECK(fabs(out[a] - ref[a]) <= 1e-3);
    scene_close(&sc);
}

/* A per-voxel file has level 0 only: lod > 0 fails unless clamped. */
static void a_file_without_lod_colours_samples_level_0_only(void) {
    uint64_t seed = 8;
    size_t n = 600;
    uint32_t *xyz = test_clustered_voxels(&seed, 6, n, 100);
    uint8_t *rgb = random_colors(&seed, n);
    scene sc;
    scene_open(&sc, xyz, rgb, n, 6, SVDAG_COUNTERS_PER_NODE, SVDAG_ATTRIBUTES_LEAF,
               SVDAG_SEMANTIC_COLOR_SRGB, SVDAG_COLOR_RAW);
    float p[3] = {(float)xyz[0] + 0.7f, (float)xyz[1] + 0.4f, (float)xyz[2] + 0.5f};
    float out[4] = {7, 7, 7, 7}, at0[4];
    CHECK_RESULT(svdag_reader_sample(sc.r, 0, p[0], p[1], p[2], 1.5f, NULL, out),
                 SVDAG_ERR_UNSUPPORTED_FEATURE);
    CHECK(out[0] == 7);
    CHECK_RESULT(svdag_reader_sample(sc.r, 0, p[0], p[1], p[2], 0, NULL, at0), SVDAG_OK);
    CHECK(at0[3] > 0);
    svdag_sample_options o = {.struct_size = sizeof o, .clamp_lod = 1};
    CHECK_RESULT(svdag_reader_sample(sc.r, 0, p[0], p[1], p[2], 1.5f, &o, out), SVDAG_OK);
    CHECK(memcmp(out, at0, sizeof out) == 0);
    /* The reference at level 0, fast = naive. */
    check_paths(&sc, 9, 1500, 0, 1);
    scene_close(&sc);
    free(xyz);
    free(rgb);
}

static void bad_input_is_refused_before_anything_is_written(void) {
    uint32_t xyz[] = {3, 3, 3};
    uint8_t rgb[] = {1, 2, 3};
    scene sc;
    scene_open(&sc, xyz, rgb, 1, 3, SVDAG_COUNTERS_PER_NODE, SVDAG_ATTRIBUTES_LOD,
               SVDAG_SEMANTIC_COLOR_SRGB, SVDAG_COLOR_RAW);
    float in[8] = {3.5f, 3.5f, 3.5f, 0, 3.5f, NAN, 3.5f, 0};
    float out[8] = {9, 9, 9, 9, 9, 9, 9, 9};
    CHECK_RESULT(svdag_reader_sample_quadlinear(sc.r, 0, in, 2, NULL, out),
                 SVDAG_ERR_INVALID_ARGUMENT);
    CHECK(out[0] == 9 && out[4] == 9);
    in[5] = 3.5f;
    in[7] = INFINITY;
    CHECK_RESULT(svdag_reader_sample_quadlinear(sc.r, 0, in, 2, NULL, out),
                 SVDAG_ERR_INVALID_ARGUMENT);
    in[7] = 0;
    CHECK_RESULT(svdag_reader_sample_quadlinear(sc.r, 0, in, 2, NULL, out), SVDAG_OK);
    CHECK(out[3] == 1.0f && out[7] == 1.0f);
    CHECK_RESULT(svdag_reader_sample_quadlinear(sc.r, 0, in, 0, NULL, NULL), SVDAG_OK);
    CHECK_RESULT(svdag_reader_sample_quadlinear(sc.r, 0, NULL, 1, NULL, out),
                 SVDAG_ERR_INVALID_ARGUMENT);
    CHECK_RESULT(svdag_reader_sample_quadlinear(NULL, 0, in, 1, NULL, out),
                 SVDAG_ERR_INVALID_ARGUMENT);
    CHECK_RESULT(svdag_reader_sample_quadlinear(sc.r, 1, in, 1, NULL, out), SVDAG_ERR_NOT_FOUND);
    svdag_sample_options o = {0};
    CHECK_RESULT(svdag_reader_sample_quadlinear(sc.r, 0, in, 1, &o, out),
                 SVDAG_ERR_INVALID_ARGUMENT);
    o.struct_size = sizeof o;
    o.path = (svdag_sample_path)7;
    CHECK_RESULT(svdag_reader_sample_quadlinear(sc.r, 0, in, 1, &o, out),
                 SVDAG_ERR_INVALID_ARGUMENT);
    o.path = SVDAG_SAMPLE_FAST;
    o.stream = 1;
    CHECK_RESULT(svdag_reader_sample_quadlinear(sc.r, 0, in, 1, &o, out), SVDAG_ERR_NOT_FOUND);
    scene_close(&sc);
    /* Not a colour: a one-channel scalar stream. */
    svdag_builder_options bo = {.struct_size = sizeof bo, .depth = 3};
    bo.attribute_mode = SVDAG_ATTRIBUTES_LOD;
    bo.attribute = (svdag_attribute_format){1, SVDAG_CHANNEL_U8, SVDAG_SEMANTIC_SCALAR};
    size_t size;
    void *file = test_build_file(&bo, xyz, rgb, 1, &size);
    svdag_reader *r = NULL;
    svdag_error err;
    CHECK_RESULT(svdag_reader_open_memory(file, size, NULL, &r, &err), SVDAG_OK);
    CHECK_RESULT(svdag_reader_sample_quadlinear(r, 0, in, 1, NULL, out),
                 SVDAG_ERR_UNSUPPORTED_FEATURE);
    svdag_reader_close(r);
    free(file);
}

int main(int argc, char **argv) {
    static const test_case tests[] = {
        {"worked_example_gives_the_spec_numbers", worked_example_gives_the_spec_numbers},
        {"fast_path_equals_naive_and_reference_on_a_procedural_scene",
         fast_path_equals_naive_and_reference_on_a_procedural_scene},
#ifdef SVDAG_TEST_WITH_VOX
        {"fast_path_equals_naive_and_reference_on_a_shared_vox_model",
         fast_path_equals_naive_and_reference_on_a_shared_vox_model},
#endif
        {"an_isolated_voxel_returns_its_own_colour", an_isolated_voxel_returns_its_own_colour},
        {"border_coarsest_level_and_lod_clamps", border_coarsest_level_and_lod_clamps},
        {"a_file_without_lod_colours_samples_level_0_only",
         a_file_without_lod_colours_samples_level_0_only},
        {"bad_input_is_refused_before_anything_is_written",
         bad_input_is_refused_before_anything_is_written},
    };
#ifdef SVDAG_TEST_WITH_VOX
    if (argc > 1 && strstr(argv[1], "vox_model")) {
        FILE *f = fopen(vox_path, "rb");
        if (!f) {
            printf("skipped: %s is absent\n", vox_path);
            return 77;
        }
        fclose(f);
    }
#endif
    return test_main(argc, argv, tests, sizeof tests / sizeof tests[0]);
}
