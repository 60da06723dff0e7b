/* The streaming build (Morton-ordered input, no sort) against the sorting
 * build: the same bytes for the same voxels in every counter and attribute
 * mode, with several parts and duplicates, and when the order breaks at any
 * point (the streamed voxels go back to the sorting path). */
#include "svdag_testing.h"

typedef struct voxels {
    uint32_t *xyz;
    uint8_t *rgb;
    size_t n;
} voxels;

static int compare_code(const void *a, const void *b) {
    const uint32_t *p = a, *q = b;
    uint64_t x = svdag_morton_encode(p[0], p[1], p[2]), y = svdag_morton_encode(q[0], q[1], q[2]);
    return x < y ? -1 : x > y;
}

/* Clustered voxels of a grid 2^d with colours, in Morton order, with some
 * consecutive duplicates (whose colours differ: the last must win). The
 * colour is packed after the coordinates while sorting. */
static voxels ordered_voxels(uint64_t *seed, uint32_t d, size_t n) {
    uint32_t *rec = calloc(n ? 4 * n : 4, 4);
    uint32_t size = 1u << d, cx = 0, cy = 0, cz = 0;
    for (size_t i = 0; i < n; i++) {
        if (i % 53 == 0) {
            cx = (uint32_t)(test_rand(seed) % size);
            cy = (uint32_t)(test_rand(seed) % size);
            cz = (uint32_t)(test_rand(seed) % size);
        }
        uint32_t spread = size < 8 ? size : 8;
        rec[4 * i] = (cx + (uint32_t)(test_rand(seed) % spread)) % size;
        rec[4 * i + 1] = (cy + (uint32_t)(test_rand(seed) % spread)) % size;
        rec[4 * i + 2] = (cz + (uint32_t)(test_rand(seed) % spread)) % size;
        rec[4 * i + 3] = (uint32_t)test_rand(seed) & 0xFFFFFFu;
    }
    qsort(rec, n, 16, compare_code);
    voxels v = {calloc(n ? 3 * n : 3, 4), calloc(n ? 3 * n : 3, 1), n};
    for (size_t i = 0; i < n; i++) {
        memcpy(v.xyz + 3 * i, rec + 4 * i, 12);
        for (int c = 0; c < 3; c++) v.rgb[3 * i + c] = (uint8_t)(rec[4 * i + 3] >> (8 * c));
    }
    free(rec);
    return v;
}

static void voxels_free(voxels *v) {
    free(v->xyz);
    free(v->rgb);
}

/* Keeps the last of each run of equal coordinates (the one a build keeps). */
static void unique(voxels *v) {
    size_t k = 0;
    for (size_t i = 0; i < v->n; i++) {
        if (i + 1 < v->n && memcmp(v->xyz + 3 * i, v->xyz + 3 * (i + 1), 12) == 0) continue;
        memmove(v->xyz + 3 * k, v->xyz + 3 * i, 12);
        memmove(v->rgb + 3 * k, v->rgb + 3 * i, 3);
        k++;
    }
    v->n = k;
}

/* The sorting path's input: the same voxels, one of each, shuffled. */
static void shuffle(uint64_t *seed, voxels *v) {
    unique(v);
    for (size_t i = v->n; i > 1; i--) {
        size_t j = (size_t)(test_rand(seed) % i);
        for (int a = 0; a < 3; a++) {
            uint32_t t = v->xyz[3 * (i - 1) + a];
            v->xyz[3 * (i - 1) + a] = v->xyz[3 * j + a];
            v->xyz[3 * j + a] = t;
            uint8_t c = v->rgb[3 * (i - 1) + a];
            v->rgb[3 * (i - 1) + a] = v->rgb[3 * j + a];
            v->rgb[3 * j + a] = c;
        }
    }
}

typedef struct step {
    uint32_t part;
    size_t first, count;
} step;

/* Builds a file from the parts' voxel lists, adding them in the given
 * steps (part, range); returns the bytes. */
static void *build(const svdag_builder_options *o, const uint32_t *part_depths, uint32_t parts,
                   voxels *const *lists, const step *steps, size_t step_count, size_t *out_size) {
    svdag_builder *b = NULL;
    CHECK_RESULT(svdag_builder_create(o, &b), SVDAG_OK);
    for (uint32_t p = 0; p < parts; p++)
        CHECK_RESULT(svdag_builder_add_part(b, part_depths[p], NULL), SVDAG_OK);
    for (size_t s = 0; s < step_count; s++) {
        const voxels *v = lists[steps[s].part];
        CHECK_RESULT(svdag_builder_add_voxels(
                         b, steps[s].part, v->xyz + 3 * steps[s].first,
                         o->attribute.channel_count ? v->rgb + 3 * steps[s].first : NULL,
                         steps[s].count),
                     SVDAG_OK);
    }
    CHECK_RESULT(svdag_builder_build(b), SVDAG_OK);
    void *data = NULL;
    svdag_write_options w = {.struct_size = sizeof w};
    CHECK_RESULT(svdag_builder_write_memory(b, &w, &data, out_size, NULL), SVDAG_OK);
    svdag_builder_destroy(b);
    return data;
}

static void check_same(const svdag_builder_options *o, const uint32_t *depths, uint32_t parts,
                       voxels *ordered, const step *steps, size_t step_count, uint64_t seed) {
    voxels shuffled[4];
    voxels *olist[4], *slist[4];
    step ssteps[4];
    for (uint32_t p = 0; p < parts; p++) {
        shuffled[p].n = ordered[p].n;
        shuffled[p].xyz = malloc(12 * (ordered[p].n + 1));
        shuffled[p].rgb = malloc(3 * (ordered[p].n + 1));
        memcpy(shuffled[p].xyz, ordered[p].xyz, 12 * ordered[p].n);
        memcpy(shuffled[p].rgb, ordered[p].rgb, 3 * ordered[p].n);
        shuffle(&seed, &shuffled[p]);
        olist[p] = &ordered[p];
        slist[p] = &shuffled[p];
        ssteps[p] = (step){p, 0, shuffled[p].n};
    }
    size_t a_size = 0, b_size = 0;
    void *a = build(o, depths, parts, olist, steps, step_count, &a_size);
    void *b = build(o, depths, parts, slist, ssteps, parts, &b_size);
    CHECK_EQ_U64(a_size, b_size);
    CHECK(a && b && a_size == b_size && memcmp(a, b, a_size) == 0);
    svdag_buffer_free(NULL, a, a_size);
    svdag_buffer_free(NULL, b, b_size);
    for (uint32_t p = 0; p < parts; p++) voxels_free(&shuffled[p]);
}

static svdag_builder_options mode(uint32_t depth, int cm, int am, int rgb) {
    svdag_builder_options o = {.struct_size = sizeof o};
    o.depth = depth;
    o.counters = (svdag_counter_mode)cm;
    o.attribute_mode = (svdag_attribute_mode)am;
    o.thread_count = 2;
    if (rgb) {
        o.attribute.channel_count = 3;
        o.attribute.channel_type = SVDAG_CHANNEL_U8;
        o.attribute.semantic = SVDAG_SEMANTIC_COLOR_SRGB;
    }
    return o;
}

static void ordered_input_builds_the_same_file_in_every_mode(void) {
    const uint32_t depths[] = {2, 4, 9, 14};
    for (size_t d = 0; d < sizeof depths / sizeof *depths; d++)
        for (int cm = 0; cm <= 2; cm++)
            for (int am = 0; am <= 1; am++)
                for (int rgb = 0; rgb <= 1; rgb++) {
                    if (cm == SVDAG_COUNTERS_NONE && (am || rgb)) continue;
                    uint64_t seed =
                        500 + d * 17 + (uint64_t)cm * 5 + (uint64_t)am * 2 + (uint64_t)rgb;
                    uint32_t D = depths[d];
                    uint32_t pd[3] = {D, D > 3 ? D - 2 : D, D};
                    voxels v[3] = {ordered_voxels(&seed, pd[0], D > 4 ? 5000 : 60),
                                   ordered_voxels(&seed, pd[1], D > 4 ? 700 : 10),
                                   ordered_voxels(&seed, pd[2], 0)};
                    /* Several calls per part, split at arbitrary points. */
                    step steps[] = {{0, 0, v[0].n / 3},
                                    {0, v[0].n / 3, v[0].n - v[0].n / 3},
                                    {1, 0, 1},
                                    {1, 1, v[1].n - 1}};
                    svdag_builder_options o = mode(D, cm, am, rgb);
                    check_same(&o, pd, 3, v, steps, 4, seed);
                    for (int p = 0; p < 3; p++) voxels_free(&v[p]);
                }
}

static void broken_order_falls_back_to_the_sorting_build(void) {
    uint64_t seed = 99;
    uint32_t pd[2] = {11, 9};
    voxels v[2] = {ordered_voxels(&seed, pd[0], 20000), ordered_voxels(&seed, pd[1], 3000)};
    /* Added out of order, duplicates would change which addition is last:
     * keep one of each. */
    for (int p = 0; p < 2; p++) unique(&v[p]);
    const int rgbs[] = {0, 1};
    for (int ri = 0; ri < 2; ri++) {
        svdag_builder_options o =
            mode(11, SVDAG_COUNTERS_PER_NODE, SVDAG_ATTRIBUTES_LEAF, rgbs[ri]);
        size_t n0 = v[0].n, n1 = v[1].n;
        /* The order breaks: inside one call (a later range first), across
         * calls, between parts (part 1 then part 0 again), and right at the
         * start. */
        step a[] = {{0, n0 / 2, n0 - n0 / 2}, {0, 0, n0 / 2}, {1, 0, n1}};
        check_same(&o, pd, 2, v, a, 3, seed);
        step b[] = {
            {0, 0, n0 / 2}, {1, 0, n1 / 2}, {0, n0 / 2, n0 - n0 / 2}, {1, n1 / 2, n1 - n1 / 2}};
        check_same(&o, pd, 2, v, b, 4, seed);
        step c[] = {{0, 0, n0 - 1}, {0, 0, 1}, {0, n0 - 1, 1}, {1, 0, n1}};
        check_same(&o, pd, 2, v, c, 4, seed);
        step d[] = {{1, 0, n1}, {0, 0, n0}};
        check_same(&o, pd, 2, v, d, 2, seed);
    }
    /* LOD with attributes never streams; it must still agree. */
    svdag_builder_options lod = mode(11, SVDAG_COUNTERS_PER_NODE, SVDAG_ATTRIBUTES_LOD, 1);
    step e[] = {{0, 0, v[0].n}, {1, 0, v[1].n}};
    check_same(&lod, pd, 2, v, e, 2, seed);
    voxels_free(&v[0]);
    voxels_free(&v[1]);
}

/* The streaming path interns finished bricks in batches (64 in
 * libsvdag/src/dag_stream.c); an order break must hand the batch's bricks
 * back too, whatever its fill: breaks after m bricks in order leave
 * (m - 1) % 64 of them queued (the last is still open), so these m cover
 * an empty, a one-brick, a full-but-one and a just-drained batch. */
static void order_break_at_every_batch_fill(void) {
    uint64_t seed = 7;
    const size_t n = 300;
    /* One or two voxels in each of bricks 0..n-1 of a 512^3 grid, in order. */
    voxels v = {calloc(2 * 3 * n, 4), calloc(2 * 3 * n, 1), 0};
    for (size_t i = 0; i < n; i++) {
        uint32_t bx, by, bz;
        svdag_morton_decode(i, &bx, &by, &bz);
        uint32_t k = i % 3 == 0 ? 2 : 1;
        for (uint32_t j = 0; j < k; j++) {
            /* local cells 0 and 63: Morton order inside the brick */
            uint32_t *c = v.xyz + 3 * v.n;
            c[0] = 4 * bx + 3 * j;
            c[1] = 4 * by + 3 * j;
            c[2] = 4 * bz + 3 * j;
            for (int ch = 0; ch < 3; ch++) v.rgb[3 * v.n + ch] = (uint8_t)test_rand(&seed);
            v.n++;
        }
    }
    /* first_of[m]: index of the first voxel of brick m */
    size_t first_of[301];
    for (size_t i = 0, f = 0; i <= n; i++) {
        first_of[i] = f;
        f += i % 3 == 0 ? 2 : 1;
    }
    const size_t fills[] = {1, 2, 64, 65, 66, 128, 129, 130, 200};
    uint32_t depth = 9;
    for (int rgb = 0; rgb <= 1; rgb++)
        for (size_t t = 0; t < sizeof fills / sizeof *fills; t++) {
            size_t m = fills[t];
            svdag_builder_options o =
                mode(depth, SVDAG_COUNTERS_PER_NODE, SVDAG_ATTRIBUTES_LEAF, rgb);
            /* bricks 1..m in order, then brick 0 (the break), then the rest */
            size_t a = first_of[1], z = first_of[m + 1];
            step steps[] = {{0, a, z - a}, {0, 0, a}, {0, z, v.n - z}};
            check_same(&o, &depth, 1, &v, steps, 3, seed + t);
        }
    voxels_free(&v);
}

int main(int argc, char **argv) {
    static const test_case tests[] = {
        {"ordered_input_builds_the_same_file_in_every_mode",
         ordered_input_builds_the_same_file_in_every_mode},
        {"broken_order_falls_back_to_the_sorting_build",
         broken_order_falls_back_to_the_sorting_build},
        {"order_break_at_every_batch_fill", order_break_at_every_batch_fill},
    };
    return test_main(argc, argv, tests, sizeof tests / sizeof *tests);
}
