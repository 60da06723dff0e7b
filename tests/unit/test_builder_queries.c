/* The builder and every query against a brute-force reference: sorted
 * unique Morton codes, ranks for leaf indices, and pre-order positions
 * counted level by level for LOD indices. */
#include "test_util.h"

typedef struct reference {
    uint64_t *codes;   /* sorted unique */
    uint8_t *rgb;      /* color per unique code (last added wins) */
    uint64_t *lod;     /* pre-order index per voxel */
    size_t n;
    uint32_t depth;
} reference;

typedef struct pair {
    uint64_t code;
    size_t order;
} pair;

static int compare_pair(const void *a, const void *b) {
    const pair *x = a, *y = b;
    if (x->code != y->code) return x->code < y->code ? -1 : 1;
    return x->order < y->order ? -1 : x->order > y->order;
}

static void reference_build(reference *ref, const uint32_t *xyz, const uint8_t *rgb, size_t n,
                            uint32_t depth) {
    pair *p = malloc((n ? n : 1) * sizeof *p);
    for (size_t i = 0; i < n; i++) {
        p[i].code = svdag_morton_encode(xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]);
        p[i].order = i;
    }
    qsort(p, n, sizeof *p, compare_pair);
    ref->codes = malloc((n ? n : 1) * 8);
    ref->rgb = malloc((n ? n : 1) * 3);
    ref->lod = malloc((n ? n : 1) * 8);
    ref->depth = depth;
    size_t u = 0;
    for (size_t i = 0; i < n; i++) {
        if (i + 1 < n && p[i + 1].code == p[i].code) continue;
        ref->codes[u] = p[i].code;
        if (rgb) memcpy(ref->rgb + 3 * u, rgb + 3 * p[i].order, 3);
        u++;
    }
    ref->n = u;
    /* Pre-order index of voxel i = number of distinct octree nodes (all
     * levels 0..depth) whose first voxel is at or before i, minus one. */
    uint64_t seen = 0;
    for (size_t i = 0; i < u; i++) {
        for (uint32_t l = 0; l <= depth; l++) {
            uint32_t shift = 3 * (depth - l);
            uint64_t pre = shift >= 64 ? 0 : ref->codes[i] >> shift;
            uint64_t prev = i ? (shift >= 64 ? 0 : ref->codes[i - 1] >> shift) : ~0ull;
            if (i == 0 || pre != prev) seen++;
        }
        ref->lod[i] = seen - 1;
    }
    free(p);
}

static void reference_free(reference *ref) {
    free(ref->codes);
    free(ref->rgb);
    free(ref->lod);
}

static long reference_find(const reference *ref, uint64_t code) {
    size_t lo = 0, hi = ref->n;
    while (lo < hi) {
        size_t mid = (lo + hi) / 2;
        if (ref->codes[mid] == code) return (long)mid;
        if (ref->codes[mid] < code) lo = mid + 1;
        else hi = mid;
    }
    return -1;
}

/* Clustered random voxels: blobs make repeated subtrees, so deduplication
 * and sibling counters are exercised, and duplicates appear. */
static uint32_t *random_voxels(uint64_t *seed, uint32_t depth, size_t n, uint8_t **out_rgb) {
    uint32_t *xyz = malloc((n ? n : 1) * 12);
    uint8_t *rgb = malloc((n ? n : 1) * 3);
    uint32_t size = 1u << depth;
    uint32_t cx = 0, cy = 0, cz = 0;
    for (size_t i = 0; i < n; i++) {
        if (i % 97 == 0) {
            cx = (uint32_t)(test_rand(seed) % size);
            cy = (uint32_t)(test_rand(seed) % size);
            cz = (uint32_t)(test_rand(seed) % size);
        }
        uint32_t spread = size < 16 ? size : 16;
        xyz[3 * i] = (cx + (uint32_t)(test_rand(seed) % spread)) % size;
        xyz[3 * i + 1] = (cy + (uint32_t)(test_rand(seed) % spread)) % size;
        xyz[3 * i + 2] = (cz + (uint32_t)(test_rand(seed) % spread)) % size;
        uint64_t c = test_rand(seed);
        rgb[3 * i] = (uint8_t)c;
        rgb[3 * i + 1] = (uint8_t)(c >> 8);
        rgb[3 * i + 2] = (uint8_t)(c >> 16);
    }
    *out_rgb = rgb;
    return xyz;
}

typedef struct enum_check {
    const reference *ref;
    size_t next;
    int lod;
    int bad;
} enum_check;

static int enum_callback(void *user, const uint32_t *xyz, const uint64_t *index, size_t count) {
    enum_check *c = user;
    for (size_t i = 0; i < count; i++) {
        uint64_t code = svdag_morton_encode(xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]);
        if (c->next >= c->ref->n || c->ref->codes[c->next] != code) c->bad++;
        else if (index && index[i] != (c->lod ? c->ref->lod[c->next] : c->next)) c->bad++;
        c->next++;
    }
    return 0;
}

static void check_reader(const svdag_reader *r, const reference *ref, svdag_counter_mode cm,
                         svdag_attribute_mode am, int with_rgb, uint64_t *seed) {
    svdag_info info;
    CHECK_RESULT(svdag_reader_info(r, &info), SVDAG_OK);
    CHECK_EQ_U64(info.voxel_count, ref->n);
    CHECK_EQ_U64(info.depth, ref->depth);
    svdag_attribute_stream_info si;
    int have_stream = svdag_reader_attribute_stream(r, 0, &si) == SVDAG_OK;
    CHECK(have_stream == with_rgb);
    uint32_t *qxyz = malloc((ref->n + 1) * 12);
    for (size_t i = 0; i < ref->n; i++) {
        uint32_t x, y, z;
        svdag_morton_decode(ref->codes[i], &x, &y, &z);
        qxyz[3 * i] = x;
        qxyz[3 * i + 1] = y;
        qxyz[3 * i + 2] = z;
        int found = 0;
        CHECK_RESULT(svdag_reader_contains(r, 0, x, y, z, &found), SVDAG_OK);
        CHECK(found);
        if (cm == SVDAG_COUNTERS_NONE) continue;
        uint64_t idx = 0;
        CHECK_RESULT(svdag_reader_attribute_index(r, 0, x, y, z, &idx), SVDAG_OK);
        uint64_t want = am == SVDAG_ATTRIBUTES_LOD ? ref->lod[i] : i;
        if (idx != want) {
            CHECK_EQ_U64(idx, want);
            break;
        }
        if (with_rgb) {
            uint8_t c[3];
            CHECK_RESULT(svdag_reader_attribute(r, 0, idx, c, 3), SVDAG_OK);
            CHECK(memcmp(c, ref->rgb + 3 * i, 3) == 0);
        }
        /* Node ranges in leaf mode: the level-L node holds the voxels that
         * share the code prefix. */
        if (am == SVDAG_ATTRIBUTES_LEAF && i % 7 == 0) {
            uint32_t level = (uint32_t)(test_rand(seed) % (ref->depth + 1));
            svdag_node_ref node;
            CHECK_RESULT(svdag_reader_node_at(r, 0, x, y, z, level, &node), SVDAG_OK);
            uint32_t shift = 3 * (ref->depth - level);
            uint64_t pre = shift >= 64 ? 0 : ref->codes[i] >> shift;
            size_t first = i, last = i;
            while (first > 0 && (shift >= 64 ? 0 : ref->codes[first - 1] >> shift) == pre) first--;
            while (last + 1 < ref->n && (shift >= 64 ? 0 : ref->codes[last + 1] >> shift) == pre)
                last++;
            CHECK_EQ_U64(node.attribute_index, first);
            CHECK_EQ_U64(node.attribute_count, last - first + 1);
        }
        if (am == SVDAG_ATTRIBUTES_LOD && i % 5 == 0) {
            svdag_node_ref node;
            CHECK_RESULT(svdag_reader_node_at(r, 0, x, y, z, ref->depth, &node), SVDAG_OK);
            CHECK_EQ_U64(node.attribute_index, ref->lod[i]);
        }
    }
    /* Random points: hits and misses against the reference. */
    uint32_t size = 1u << ref->depth;
    for (int k = 0; k < 2000; k++) {
        uint32_t x = (uint32_t)(test_rand(seed) % size), y = (uint32_t)(test_rand(seed) % size),
                 z = (uint32_t)(test_rand(seed) % size);
        int found = -1;
        CHECK_RESULT(svdag_reader_contains(r, 0, x, y, z, &found), SVDAG_OK);
        CHECK(found == (reference_find(ref, svdag_morton_encode(x, y, z)) >= 0));
    }
    /* Batches on sorted input reuse the previous path; they must agree. */
    uint8_t *found = malloc(ref->n + 1);
    CHECK_RESULT(svdag_reader_contains_batch(r, 0, qxyz, ref->n, found), SVDAG_OK);
    size_t hits = 0;
    for (size_t i = 0; i < ref->n; i++) hits += found[i];
    CHECK_EQ_U64(hits, ref->n);
    if (cm != SVDAG_COUNTERS_NONE) {
        uint64_t *idx = malloc((ref->n + 1) * 8);
        CHECK_RESULT(svdag_reader_attribute_index_batch(r, 0, qxyz, ref->n, idx), SVDAG_OK);
        for (size_t i = 0; i < ref->n; i++) {
            uint64_t want = am == SVDAG_ATTRIBUTES_LOD ? ref->lod[i] : i;
            if (idx[i] != want) {
                CHECK_EQ_U64(idx[i], want);
                break;
            }
        }
        free(idx);
    } else {
        uint64_t idx;
        CHECK_RESULT(svdag_reader_attribute_index(r, 0, 0, 0, 0, &idx), SVDAG_ERR_NO_ATTRIBUTES);
    }
    enum_check ec = {ref, 0, am == SVDAG_ATTRIBUTES_LOD, 0};
    CHECK_RESULT(svdag_reader_foreach_voxel(r, 0, enum_callback, &ec), SVDAG_OK);
    CHECK_EQ_U64(ec.next, ref->n);
    CHECK_EQ_U64(ec.bad, 0);
    free(found);
    free(qxyz);
}

static void run_case(uint32_t depth, size_t n, svdag_counter_mode cm, svdag_attribute_mode am,
                     int with_rgb, uint64_t seed) {
    uint8_t *rgb = NULL;
    uint32_t *xyz = random_voxels(&seed, depth, n, &rgb);
    reference ref;
    reference_build(&ref, xyz, rgb, n, depth);
    svdag_builder_options o;
    memset(&o, 0, sizeof o);
    o.depth = depth;
    o.counters = cm;
    o.attribute_mode = am;
    o.thread_count = 2;
    if (with_rgb) {
        o.attribute.channel_count = 3;
        o.attribute.channel_type = SVDAG_CHANNEL_U8;
        o.attribute.semantic = SVDAG_SEMANTIC_COLOR_SRGB;
    }
    size_t size = 0;
    void *file = test_build_file(&o, xyz, with_rgb ? rgb : NULL, n, &size);
    CHECK(file != NULL);
    if (file) {
        svdag_reader *r = NULL;
        svdag_error err;
        svdag_result res = svdag_reader_open_memory(file, size, NULL, &r, &err);
        if (res != SVDAG_OK)
            fprintf(stderr, "open failed: %s [%s] at %llu: %s\n", svdag_result_string(res),
                    err.rule, (unsigned long long)err.offset, err.message);
        CHECK_RESULT(res, SVDAG_OK);
        if (r) check_reader(r, &ref, cm, am, with_rgb, &seed);
        svdag_reader_close(r);
        free(file);
    }
    reference_free(&ref);
    free(xyz);
    free(rgb);
}

static void builder_matches_reference_in_every_mode(void) {
    const uint32_t depths[] = {2, 3, 5, 8, 13, 17};
    for (size_t d = 0; d < sizeof depths / sizeof *depths; d++) {
        for (int cm = 0; cm <= 2; cm++) {
            for (int am = 0; am <= 1; am++) {
                if (cm == SVDAG_COUNTERS_NONE && am == SVDAG_ATTRIBUTES_LOD) continue;
                size_t n = depths[d] <= 3 ? 40 : 6000;
                run_case(depths[d], n, (svdag_counter_mode)cm, (svdag_attribute_mode)am, cm != SVDAG_COUNTERS_NONE,
                         1000 + d * 10 + (uint64_t)cm * 3 + (uint64_t)am);
            }
        }
    }
}

static void single_voxel_and_full_brick(void) {
    uint32_t one[3] = {5, 6, 7};
    run_case(3, 0, SVDAG_COUNTERS_PER_NODE, SVDAG_ATTRIBUTES_LEAF, 0, 1); /* empty */
    svdag_builder_options o;
    memset(&o, 0, sizeof o);
    o.depth = 3;
    size_t size;
    void *f = test_build_file(&o, one, NULL, 1, &size);
    svdag_reader *r = NULL;
    CHECK_RESULT(svdag_reader_open_memory(f, size, NULL, &r, NULL), SVDAG_OK);
    int found = 0;
    CHECK_RESULT(svdag_reader_contains(r, 0, 5, 6, 7, &found), SVDAG_OK);
    CHECK(found);
    uint64_t idx = 9;
    CHECK_RESULT(svdag_reader_attribute_index(r, 0, 5, 6, 7, &idx), SVDAG_OK);
    CHECK_EQ_U64(idx, 0);
    CHECK_RESULT(svdag_reader_attribute_index(r, 0, 5, 6, 6, &idx), SVDAG_ERR_NOT_FOUND);
    svdag_reader_close(r);
    free(f);
    uint32_t brick[64 * 3];
    for (uint32_t i = 0; i < 64; i++) {
        brick[3 * i] = i & 3;
        brick[3 * i + 1] = (i >> 2) & 3;
        brick[3 * i + 2] = i >> 4;
    }
    o.depth = 2;
    f = test_build_file(&o, brick, NULL, 64, &size);
    CHECK_RESULT(svdag_reader_open_memory(f, size, NULL, &r, NULL), SVDAG_OK);
    svdag_info info;
    svdag_reader_info(r, &info);
    CHECK_EQ_U64(info.voxel_count, 64);
    CHECK_EQ_U64(info.level_count, 1);
    CHECK_RESULT(svdag_reader_attribute_index(r, 0, 3, 3, 3, &idx), SVDAG_OK);
    CHECK_EQ_U64(idx, 63);
    svdag_reader_close(r);
    free(f);
}

static void coordinates_outside_the_grid_are_rejected(void) {
    svdag_builder_options o;
    memset(&o, 0, sizeof o);
    o.depth = 4;
    svdag_builder *b;
    CHECK_RESULT(svdag_builder_create(&o, &b), SVDAG_OK);
    uint32_t p[3] = {16, 0, 0};
    CHECK_RESULT(svdag_builder_add_voxels(b, 0, p, NULL, 1), SVDAG_ERR_INVALID_ARGUMENT);
    svdag_builder_destroy(b);
    o.depth = 22;
    CHECK_RESULT(svdag_builder_create(&o, &b), SVDAG_ERR_INVALID_ARGUMENT);
}

/* Two identical blobs far apart: the DAG stores their subtree once. */
static void identical_subtrees_are_stored_once(void) {
    uint32_t xyz[2 * 512 * 3];
    size_t n = 0;
    for (uint32_t copy = 0; copy < 2; copy++)
        for (uint32_t i = 0; i < 512; i++) {
            uint32_t x = i & 7, y = (i >> 3) & 7, z = i >> 6;
            if ((x + y + z) % 3) continue;
            xyz[3 * n] = x + copy * 64;
            xyz[3 * n + 1] = y;
            xyz[3 * n + 2] = z + copy * 128;
            n++;
        }
    svdag_builder_options o;
    memset(&o, 0, sizeof o);
    o.depth = 8;
    svdag_builder *b;
    CHECK_RESULT(svdag_builder_create(&o, &b), SVDAG_OK);
    CHECK_RESULT(svdag_builder_add_voxels(b, 0, xyz, NULL, n), SVDAG_OK);
    CHECK_RESULT(svdag_builder_finish(b), SVDAG_OK);
    svdag_build_stats st;
    CHECK_RESULT(svdag_builder_stats(b, &st), SVDAG_OK);
    /* One 8^3 blob = 8 bricks; the copy adds none. */
    CHECK(st.nodes_per_level[st.level_count - 1] <= 8);
    CHECK_EQ_U64(st.voxel_count, n);
    svdag_builder_destroy(b);
}

/* Large inputs take the multi-threaded MSD+LSD sort path; the result must
 * match the reference and be byte-identical for any thread count. */
static void large_input_is_deterministic_across_thread_counts(void) {
    run_case(12, 300000, SVDAG_COUNTERS_PER_NODE, SVDAG_ATTRIBUTES_LEAF, 1, 77);
    uint64_t seed = 78;
    uint8_t *rgb = NULL;
    uint32_t *xyz = random_voxels(&seed, 14, 400000, &rgb);
    void *files[3] = {NULL, NULL, NULL};
    size_t sizes[3] = {0, 0, 0};
    const uint32_t threads[3] = {1, 2, 5};
    for (int t = 0; t < 3; t++) {
        svdag_builder_options o;
        memset(&o, 0, sizeof o);
        o.depth = 14;
        o.thread_count = threads[t];
        o.attribute.channel_count = 3;
        files[t] = test_build_file(&o, xyz, rgb, 400000, &sizes[t]);
        CHECK(files[t] != NULL);
    }
    for (int t = 1; t < 3; t++)
        CHECK(sizes[t] == sizes[0] && files[t] && files[0] &&
              memcmp(files[t], files[0], sizes[0]) == 0);
    for (int t = 0; t < 3; t++) free(files[t]);
    free(xyz);
    free(rgb);
}

int main(int argc, char **argv) {
    static const test_case tests[] = {
        {"builder_matches_reference_in_every_mode", builder_matches_reference_in_every_mode},
        {"single_voxel_and_full_brick", single_voxel_and_full_brick},
        {"coordinates_outside_the_grid_are_rejected", coordinates_outside_the_grid_are_rejected},
        {"identical_subtrees_are_stored_once", identical_subtrees_are_stored_once},
        {"large_input_is_deterministic_across_thread_counts",
         large_input_is_deterministic_across_thread_counts},
    };
    return test_main(argc, argv, tests, sizeof tests / sizeof *tests);
}
