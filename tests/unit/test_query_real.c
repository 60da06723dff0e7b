/* The query index's batches and the accessor (cached regions, inline fast
 * path, batch) against svdag_reader_contains and
 * svdag_reader_attribute_index on the real voxel sets in
 * ../shared/data/vox/: every voxel in Morton order, a coherent walk (each
 * voxel, then its six face neighbours), and random points of the grid,
 * under several table sizes. Skips (exit 77) when the shared data is
 * absent. */
#define SVDAG_EXPERIMENTAL
#include "svdag_testing.h"
#include "svdag_vox.h"


static int compare_u64(const void *a, const void *b) {
    uint64_t x = *(const uint64_t *)a, y = *(const uint64_t *)b;
    return x < y ? -1 : x > y;
}

/* The query set: the voxels sorted, the coherent walk over the first
 * `walk` of them (in Morton order), then `random` points of the grid. */
static uint32_t *query_set(const uint32_t *xyz, size_t n, uint32_t depth, size_t walk,
                           size_t random, uint64_t *seed, size_t *out_count) {
    static const int face[6][3] = {{1, 0, 0},  {-1, 0, 0}, {0, 1, 0},
                                   {0, -1, 0}, {0, 0, 1},  {0, 0, -1}};
    if (walk > n) walk = n;
    size_t total = n + 7 * walk + random;
    uint32_t *q = malloc(3 * (total ? total : 1) * sizeof *q);
    uint64_t *codes = malloc((n ? n : 1) * sizeof *codes);
    for (size_t i = 0; i < n; i++)
        codes[i] = svdag_morton_encode(xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]);
    qsort(codes, n, sizeof *codes, compare_u64);
    size_t k = 0;
    for (size_t i = 0; i < n; i++, k += 3)
        svdag_morton_decode(codes[i], &q[k], &q[k + 1], &q[k + 2]);
    for (size_t i = 0; i < walk; i++) {
        uint32_t v[3];
        svdag_morton_decode(codes[i], &v[0], &v[1], &v[2]);
        for (int a = 0; a < 3; a++) q[k++] = v[a];
        /* Stepping below 0 wraps to a coordinate outside the grid. */
        for (int d = 0; d < 6; d++)
            for (int a = 0; a < 3; a++) q[k++] = (uint32_t)((int64_t)v[a] + face[d][a]);
    }
    uint32_t size = 1u << depth;
    for (size_t i = 0; i < random; i++)
        for (int a = 0; a < 3; a++) q[k++] = (uint32_t)(test_rand(seed) % (size + 2));
    free(codes);
    *out_count = k / 3;
    return q;
}

/* Every query through every fast path against the plain reader; returns
 * the number of disagreements. */
static size_t check_queries(const svdag_reader *r, uint64_t budget, const uint32_t *q, size_t n,
                            int with_index, size_t *out_hits) {
    svdag_query_index_options o = {.struct_size = sizeof o};
    o.table_budget = budget;
    svdag_query_index *qi = NULL;
    CHECK_RESULT(svdag_query_index_create(r, &o, &qi), SVDAG_OK);
    if (!qi) return 1;
    svdag_accessor *inl = NULL, *call = NULL, *idx = NULL, *bat = NULL;
    CHECK_RESULT(svdag_accessor_create(qi, &inl), SVDAG_OK);
    CHECK_RESULT(svdag_accessor_create(qi, &call), SVDAG_OK);
    CHECK_RESULT(svdag_accessor_create(qi, &idx), SVDAG_OK);
    CHECK_RESULT(svdag_accessor_create(qi, &bat), SVDAG_OK);
    uint8_t *batch = calloc(n ? n : 1, 1), *acc_batch = calloc(n ? n : 1, 1);
    CHECK_RESULT(svdag_query_contains_batch(qi, q, n, batch), SVDAG_OK);
    CHECK_RESULT(svdag_accessor_contains_batch(bat, q, n, acc_batch), SVDAG_OK);
    size_t bad = 0, hits = 0;
    for (size_t i = 0; i < n; i++) {
        uint32_t x = q[3 * i], y = q[3 * i + 1], z = q[3 * i + 2];
        uint8_t want = 2;
        CHECK_RESULT(svdag_reader_contains(r, 0, x, y, z, &want), SVDAG_OK);
        hits += want;
        int a = svdag_accessor_contains_inline(inl, x, y, z);
        int b = svdag_accessor_contains(call, x, y, z);
        if (a != want || b != want || batch[i] != want || acc_batch[i] != want) bad++;
        if (with_index) {
            uint64_t want_i = UINT64_MAX, got_i = UINT64_MAX;
            svdag_result rw = svdag_reader_attribute_index(r, 0, x, y, z, &want_i);
            svdag_result rg = svdag_accessor_attribute_index(idx, x, y, z, &got_i);
            if (rw != rg || (rw == SVDAG_OK && got_i != want_i)) bad++;
        }
    }
    free(batch);
    free(acc_batch);
    svdag_accessor_destroy(inl);
    svdag_accessor_destroy(call);
    svdag_accessor_destroy(idx);
    svdag_accessor_destroy(bat);
    svdag_query_index_destroy(qi);
    *out_hits = hits;
    return bad;
}

static int check_file(const char *path, svdag_counter_mode cm, uint64_t *seed) {
    svdag_error error;
    svdag_vox_scene *scene = NULL;
    if (svdag_vox_load_file(path, NULL, &scene, &error) != SVDAG_OK) {
        fprintf(stderr, "%s: %s\n", path, error.message);
        test_failures++;
        return 0;
    }
    size_t n = scene->voxel_count;
    uint32_t *xyz = malloc((n ? n : 1) * 12);
    uint8_t *rgba = malloc((n ? n : 1) * 4);
    svdag_vox_scene_pack(scene, xyz, rgba);
    svdag_vox_scene_destroy(scene);
    free(rgba);
    uint32_t extent = 0;
    for (size_t i = 0; i < 3 * n; i++) extent = xyz[i] > extent ? xyz[i] : extent;
    uint32_t depth = 2;
    while ((1u << depth) <= extent) depth++;
    svdag_builder_options o = {.struct_size = sizeof o};
    o.depth = depth;
    o.counters = cm;
    svdag_builder *b = NULL;
    CHECK_RESULT(svdag_builder_create(&o, &b), SVDAG_OK);
    CHECK_RESULT(svdag_builder_add_voxels(b, 0, xyz, NULL, n), SVDAG_OK);
    CHECK_RESULT(svdag_builder_build(b), SVDAG_OK);
    svdag_write_options w = {.struct_size = sizeof w};
    void *file = NULL;
    size_t size = 0;
    CHECK_RESULT(svdag_builder_write_memory(b, &w, &file, &size, NULL), SVDAG_OK);
    svdag_builder_destroy(b);
    svdag_reader *r = NULL;
    CHECK_RESULT(svdag_reader_open_memory(file, size, NULL, &r, NULL), SVDAG_OK);
    size_t count = 0;
    uint32_t *q = query_set(xyz, n, depth, 20000, 20000, seed, &count);
    /* No table, a two-level table, and the default budget. */
    const uint64_t budgets[] = {1, 64 * 20, 0};
    for (size_t i = 0; r && i < sizeof budgets / sizeof *budgets; i++) {
        size_t hits = 0;
        size_t bad = check_queries(r, budgets[i], q, count, cm != SVDAG_COUNTERS_NONE, &hits);
        printf("     %s: %zu voxels, depth %u, counters %d, budget %llu: %zu queries, %zu hits, "
               "%zu disagreements\n",
               path, n, depth, (int)cm, (unsigned long long)budgets[i], count, hits, bad);
        CHECK_EQ_U64(bad, 0);
        /* Every voxel is among the queries. */
        CHECK(hits >= n);
    }
    free(q);
    svdag_reader_close(r);
    svdag_buffer_free(NULL, file, size);
    free(xyz);
    return 1;
}

typedef struct query_real_run {
    int files;
    uint64_t seed;
} query_real_run;

static void check_vox_file(void *user, const char *path, const char *name) {
    (void)name;
    query_real_run *run = user;
    run->files += check_file(path, SVDAG_COUNTERS_PER_NODE, &run->seed);
    check_file(path, SVDAG_COUNTERS_NONE, &run->seed);
}

static void accessor_and_batches_match_the_reader_on_shared_vox_scenes(void) {
    query_real_run run = {0, 13};
    CHECK(test_for_each_file(SVDAG_SHARED_DATA "/vox", ".vox", check_vox_file, &run) >= 1);
    CHECK(run.files >= 1);
}

int main(int argc, char **argv) {
    int skip = test_skip_without_shared_data(SVDAG_SHARED_DATA "/vox");
    if (skip) return skip;
    static const test_case tests[] = {
        {"accessor_and_batches_match_the_reader_on_shared_vox_scenes",
         accessor_and_batches_match_the_reader_on_shared_vox_scenes},
    };
    return test_main(argc, argv, tests, sizeof tests / sizeof *tests);
}
