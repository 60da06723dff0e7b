/* The builder and every query against a brute-force reference: sorted
 * unique Morton codes, ranks for leaf indices, and pre-order positions
 * counted level by level for LOD indices. */
#include "svdag_testing.h"
#include "testing_reference.h"

#include <pthread.h>

/* Clustered random voxels: blobs make repeated subtrees, so deduplication
 * and sibling counters are exercised, and duplicates appear. */
static uint32_t *random_voxels(uint64_t *seed, uint32_t depth, size_t n, uint8_t **out_rgb) {
    uint32_t *xyz = calloc(n ? n : 1, 12);
    uint8_t *rgb = calloc(n ? n : 1, 3);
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

static void run_case(uint32_t depth, size_t n, svdag_counter_mode cm, svdag_attribute_mode am,
                     int with_rgb, uint64_t seed) {
    uint8_t *rgb = NULL;
    uint32_t *xyz = random_voxels(&seed, depth, n, &rgb);
    reference_build_and_check(xyz, rgb, n, depth, cm, am, with_rgb, seed);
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
                run_case(depths[d], n, (svdag_counter_mode)cm, (svdag_attribute_mode)am,
                         cm != SVDAG_COUNTERS_NONE,
                         1000 + d * 10 + (uint64_t)cm * 3 + (uint64_t)am);
            }
        }
    }
}

static void single_voxel_and_full_brick(void) {
    uint32_t one[3] = {5, 6, 7};
    run_case(3, 0, SVDAG_COUNTERS_PER_NODE, SVDAG_ATTRIBUTES_LEAF, 0, 1); /* empty */
    svdag_builder_options o = {.struct_size = sizeof o};
    o.depth = 3;
    size_t size;
    void *f = test_build_file(&o, one, NULL, 1, &size);
    svdag_reader *r = NULL;
    CHECK_RESULT(svdag_reader_open_memory(f, size, NULL, &r, NULL), SVDAG_OK);
    uint8_t found = 0;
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
    svdag_info info = {.struct_size = sizeof info};
    svdag_reader_info(r, &info);
    CHECK_EQ_U64(info.voxel_count, 64);
    CHECK_EQ_U64(info.level_count, 1);
    CHECK_RESULT(svdag_reader_attribute_index(r, 0, 3, 3, 3, &idx), SVDAG_OK);
    CHECK_EQ_U64(idx, 63);
    svdag_reader_close(r);
    free(f);
}

static void coordinates_outside_the_grid_are_rejected(void) {
    svdag_builder_options o = {.struct_size = sizeof o};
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
    svdag_builder_options o = {.struct_size = sizeof o};
    o.depth = 8;
    svdag_builder *b;
    CHECK_RESULT(svdag_builder_create(&o, &b), SVDAG_OK);
    CHECK_RESULT(svdag_builder_add_voxels(b, 0, xyz, NULL, n), SVDAG_OK);
    CHECK_RESULT(svdag_builder_build(b), SVDAG_OK);
    svdag_build_stats st = {.struct_size = sizeof st};
    CHECK_RESULT(svdag_builder_stats(b, &st), SVDAG_OK);
    /* One 8^3 blob = 8 bricks; the copy adds none. */
    svdag_level_info leaves = {.struct_size = sizeof leaves};
    CHECK_RESULT(svdag_builder_level(b, st.level_count - 1, &leaves), SVDAG_OK);
    CHECK(leaves.node_count <= 8);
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
        svdag_builder_options o = {.struct_size = sizeof o};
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

static int compare_code(const void *a, const void *b) {
    uint64_t x = *(const uint64_t *)a, y = *(const uint64_t *)b;
    return x < y ? -1 : x > y;
}

/* Morton-ordered input skips the sort; it must give the same file as the
 * same voxels shuffled, and keep the last of adjacent duplicates. */
static void morton_ordered_input_gives_the_same_file(void) {
    const size_t n = 300000;
    uint64_t seed = 11;
    uint64_t *codes = malloc(n * 8);
    for (size_t i = 0; i < n; i++) codes[i] = test_rand(&seed) & ((1ull << 36) - 1);
    qsort(codes, n, 8, compare_code);
    uint32_t *sorted = malloc(n * 12), *shuffled = malloc(n * 12);
    uint8_t *rgb_sorted = malloc(n * 3), *rgb_shuffled = malloc(n * 3);
    size_t u = 0;
    for (size_t i = 0; i < n; i++) {
        if (i && codes[i] == codes[i - 1]) continue;
        svdag_morton_decode(codes[i], &sorted[3 * u], &sorted[3 * u + 1], &sorted[3 * u + 2]);
        for (int c = 0; c < 3; c++) rgb_sorted[3 * u + c] = (uint8_t)(codes[i] >> (8 * c));
        u++;
    }
    memcpy(shuffled, sorted, u * 12);
    memcpy(rgb_shuffled, rgb_sorted, u * 3);
    for (size_t i = u - 1; i > 0; i--) {
        size_t j = (size_t)(test_rand(&seed) % (i + 1));
        for (int c = 0; c < 3; c++) {
            uint32_t t = shuffled[3 * i + c];
            shuffled[3 * i + c] = shuffled[3 * j + c];
            shuffled[3 * j + c] = t;
            uint8_t q = rgb_shuffled[3 * i + c];
            rgb_shuffled[3 * i + c] = rgb_shuffled[3 * j + c];
            rgb_shuffled[3 * j + c] = q;
        }
    }
    svdag_builder_options o = {.struct_size = sizeof o};
    o.depth = 12;
    o.thread_count = 2;
    o.attribute.channel_count = 3;
    size_t size_a = 0, size_b = 0;
    void *a = test_build_file(&o, sorted, rgb_sorted, u, &size_a);
    void *b = test_build_file(&o, shuffled, rgb_shuffled, u, &size_b);
    CHECK(a && b && size_a == size_b && memcmp(a, b, size_a) == 0);
    free(a);
    free(b);
    /* Sorted input with an adjacent duplicate: the second color wins. */
    uint32_t dup[9] = {1, 1, 1, 1, 1, 1, 2, 2, 2};
    uint8_t dup_rgb[9] = {10, 10, 10, 20, 20, 20, 30, 30, 30};
    void *f = test_build_file(&o, dup, dup_rgb, 3, &size_a);
    svdag_reader *r = NULL;
    CHECK_RESULT(svdag_reader_open_memory(f, size_a, NULL, &r, NULL), SVDAG_OK);
    uint64_t idx = 9;
    uint8_t c[3] = {0, 0, 0};
    CHECK_RESULT(svdag_reader_attribute_index(r, 0, 1, 1, 1, &idx), SVDAG_OK);
    CHECK_RESULT(svdag_reader_attribute(r, 0, idx, c, 3), SVDAG_OK);
    CHECK(c[0] == 20);
    svdag_reader_close(r);
    free(f);
    free(codes);
    free(sorted);
    free(shuffled);
    free(rgb_sorted);
    free(rgb_shuffled);
}

typedef struct query_thread {
    const svdag_reader *r;
    const reference *ref;
    size_t mismatches;
} query_thread;

static void *query_all(void *arg) {
    query_thread *q = arg;
    for (size_t i = 0; i < q->ref->n; i++) {
        uint32_t x, y, z;
        svdag_morton_decode(q->ref->codes[i], &x, &y, &z);
        uint64_t idx = UINT64_MAX;
        if (svdag_reader_attribute_index(q->r, 0, x, y, z, &idx) != SVDAG_OK || idx != i)
            q->mismatches++;
    }
    return NULL;
}

/* One reader, many threads: queries only read, so they must all agree. */
static void concurrent_queries_on_one_reader_agree(void) {
    uint64_t seed = 5;
    uint8_t *rgb = NULL;
    uint32_t *xyz = random_voxels(&seed, 11, 50000, &rgb);
    reference ref;
    reference_build(&ref, xyz, rgb, 50000, 11);
    svdag_builder_options o = {.struct_size = sizeof o};
    o.depth = 11;
    size_t size;
    void *f = test_build_file(&o, xyz, NULL, 50000, &size);
    svdag_reader *r = NULL;
    CHECK_RESULT(svdag_reader_open_memory(f, size, NULL, &r, NULL), SVDAG_OK);
    query_thread q[4];
    pthread_t t[4];
    for (int i = 0; i < 4; i++) {
        q[i] = (query_thread){r, &ref, 0};
        CHECK(pthread_create(&t[i], NULL, query_all, &q[i]) == 0);
    }
    for (int i = 0; i < 4; i++) {
        pthread_join(t[i], NULL);
        CHECK_EQ_U64(q[i].mismatches, 0);
    }
    svdag_reader_close(r);
    free(f);
    reference_free(&ref);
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
        {"concurrent_queries_on_one_reader_agree", concurrent_queries_on_one_reader_agree},
        {"morton_ordered_input_gives_the_same_file", morton_ordered_input_gives_the_same_file},
    };
    return test_main(argc, argv, tests, sizeof tests / sizeof *tests);
}
