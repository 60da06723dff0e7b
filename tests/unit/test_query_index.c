/* The query index (direct table, interleaved batches) and the accessor
 * (cached path) against the plain queries: identical answers on random
 * clustered data in every counter and attribute mode, several parts, every
 * table size, and random, sorted, coherent and out-of-grid query sets. */
#define SVDAG_EXPERIMENTAL
#include "svdag_testing.h"

#define PARTS 3

typedef struct fixture {
    void *file;
    size_t size;
    svdag_reader *reader;
    uint32_t part_depth[PARTS];
    uint32_t *voxels[PARTS];
    size_t voxel_count[PARTS];
} fixture;

static void fixture_build(fixture *f, uint32_t depth, svdag_counter_mode cm,
                          svdag_attribute_mode am, uint64_t seed) {
    memset(f, 0, sizeof *f);
    svdag_builder_options o = {.struct_size = sizeof o};
    o.depth = depth;
    o.counters = cm;
    o.attribute_mode = am;
    svdag_builder *b = NULL;
    CHECK_RESULT(svdag_builder_create(&o, &b), SVDAG_OK);
    /* Part 0 the full grid, part 1 a coarser one (root below level 0),
     * part 2 empty. */
    const uint32_t depths[PARTS] = {depth, depth > 3 ? depth - 2 : depth, depth};
    const size_t counts[PARTS] = {depth > 6 ? 20000 : 300, depth > 6 ? 3000 : 50, 0};
    for (uint32_t p = 0; p < PARTS; p++) {
        uint32_t id = 0;
        CHECK_RESULT(svdag_builder_add_part(b, depths[p], &id), SVDAG_OK);
        CHECK_EQ_U64(id, p);
        f->part_depth[p] = depths[p];
        f->voxels[p] = test_clustered_voxels(&seed, depths[p], counts[p], 61);
        f->voxel_count[p] = counts[p];
        if (counts[p])
            CHECK_RESULT(svdag_builder_add_voxels(b, p, f->voxels[p], NULL, counts[p]), SVDAG_OK);
    }
    CHECK_RESULT(svdag_builder_build(b), SVDAG_OK);
    svdag_write_options w = {.struct_size = sizeof w};
    CHECK_RESULT(svdag_builder_write_memory(b, &w, &f->file, &f->size, NULL), SVDAG_OK);
    svdag_builder_destroy(b);
    CHECK_RESULT(svdag_reader_open_memory(f->file, f->size, NULL, &f->reader, NULL), SVDAG_OK);
}

static void fixture_free(fixture *f) {
    svdag_reader_close(f->reader);
    svdag_buffer_free(NULL, f->file, f->size);
    for (uint32_t p = 0; p < PARTS; p++) free(f->voxels[p]);
}

static int compare_u64(const void *a, const void *b) {
    uint64_t x = *(const uint64_t *)a, y = *(const uint64_t *)b;
    return x < y ? -1 : x > y;
}

/* Random points (half near voxels), the voxels sorted in Morton order, and
 * a coherent walk: each voxel, then its six face neighbours. */
static uint32_t *query_set(const fixture *f, uint32_t p, uint64_t *seed, size_t *out_n) {
    size_t nv = f->voxel_count[p], n = 2000 + nv + 7 * (nv < 500 ? nv : 500);
    uint32_t *q = calloc(3 * n, 4), size = 1u << f->part_depth[p];
    size_t k = 0;
    for (size_t i = 0; i < 2000; i++) {
        for (int a = 0; a < 3; a++) {
            uint32_t v = nv && (i & 1) ? f->voxels[p][3 * (test_rand(seed) % nv) + (size_t)a]
                                       : (uint32_t)(test_rand(seed) % size);
            /* A few coordinates just outside the grid. */
            if (i % 97 == 0) v = size + (uint32_t)(test_rand(seed) % 3);
            q[k++] = v;
        }
    }
    uint64_t *codes = calloc(nv ? nv : 1, 8);
    for (size_t i = 0; i < nv; i++)
        codes[i] = svdag_morton_encode(f->voxels[p][3 * i], f->voxels[p][3 * i + 1],
                                       f->voxels[p][3 * i + 2]);
    qsort(codes, nv, 8, compare_u64);
    for (size_t i = 0; i < nv; i++) {
        svdag_morton_decode(codes[i], &q[k], &q[k + 1], &q[k + 2]);
        k += 3;
    }
    static const int face[6][3] = {{1, 0, 0},  {-1, 0, 0}, {0, 1, 0},
                                   {0, -1, 0}, {0, 0, 1},  {0, 0, -1}};
    for (size_t i = 0; i < nv && i < 500; i++) {
        const uint32_t *v = f->voxels[p] + 3 * i;
        for (int a = 0; a < 3; a++) q[k++] = v[a];
        for (int d = 0; d < 6; d++)
            for (int a = 0; a < 3; a++) q[k++] = (uint32_t)((int64_t)v[a] + face[d][a]);
    }
    free(codes);
    *out_n = k / 3;
    return q;
}

static void check_index(const fixture *f, uint32_t p, uint64_t budget, uint64_t seed) {
    svdag_query_index_options o = {.struct_size = sizeof o};
    o.part = p;
    o.table_budget = budget;
    svdag_query_index *qi = NULL;
    CHECK_RESULT(svdag_query_index_create(f->reader, &o, &qi), SVDAG_OK);
    if (!qi) return;
    svdag_info info = {.struct_size = sizeof info};
    CHECK_RESULT(svdag_reader_info(f->reader, &info), SVDAG_OK);
    int with_index = info.counters != SVDAG_COUNTERS_NONE;
    svdag_accessor *acc = NULL;
    CHECK_RESULT(svdag_accessor_create(qi, &acc), SVDAG_OK);
    size_t n = 0;
    uint32_t *q = query_set(f, p, &seed, &n);
    uint8_t *plain = calloc(n, 1), *batch = calloc(n, 1), *accb = calloc(n, 1);
    uint64_t *plain_i = calloc(n, 8), *batch_i = calloc(n, 8);
    CHECK_RESULT(svdag_reader_contains_batch(f->reader, p, q, n, plain), SVDAG_OK);
    CHECK_RESULT(svdag_query_contains_batch(qi, q, n, batch), SVDAG_OK);
    CHECK_RESULT(svdag_accessor_contains_batch(acc, q, n, accb), SVDAG_OK);
    if (with_index) {
        CHECK_RESULT(svdag_reader_attribute_index_batch(f->reader, p, q, n, plain_i), SVDAG_OK);
        CHECK_RESULT(svdag_query_attribute_index_batch(qi, q, n, batch_i), SVDAG_OK);
    } else {
        CHECK_RESULT(svdag_query_attribute_index_batch(qi, q, n, batch_i), SVDAG_ERR_NO_ATTRIBUTES);
    }
    size_t bad = 0, hits = 0;
    for (size_t i = 0; i < n; i++) {
        uint32_t x = q[3 * i], y = q[3 * i + 1], z = q[3 * i + 2];
        uint8_t single = 2, direct = 2;
        CHECK_RESULT(svdag_reader_contains(f->reader, p, x, y, z, &single), SVDAG_OK);
        CHECK_RESULT(svdag_query_contains(qi, x, y, z, &direct), SVDAG_OK);
        int a = svdag_accessor_contains(acc, x, y, z);
        int inl = svdag_accessor_contains_inline(acc, x, y, z);
        hits += single == 1;
        if (single != plain[i] || direct != single || batch[i] != single || accb[i] != single ||
            a != single || inl != single)
            bad++;
        if (with_index) {
            uint64_t want = UINT64_MAX, got = UINT64_MAX, got_acc = UINT64_MAX;
            svdag_result rs = svdag_reader_attribute_index(f->reader, p, x, y, z, &want);
            svdag_result rq = svdag_query_attribute_index(qi, x, y, z, &got);
            svdag_result ra = svdag_accessor_attribute_index(acc, x, y, z, &got_acc);
            if (rs != (single ? SVDAG_OK : SVDAG_ERR_NOT_FOUND)) bad++;
            if (rq != rs || ra != rs) bad++;
            if (!rs && (got != want || got_acc != want || batch_i[i] != want || plain_i[i] != want))
                bad++;
            if (rs && batch_i[i] != UINT64_MAX) bad++;
        }
    }
    if (bad)
        fprintf(stderr, "part %u budget %llu: %zu disagreements in %zu queries\n", p,
                (unsigned long long)budget, bad, n);
    CHECK_EQ_U64(bad, 0);
    /* The query sets hold the part's voxels, so hits are never zero there. */
    CHECK(f->voxel_count[p] == 0 || hits > 0);
    free(q);
    free(plain);
    free(batch);
    free(accb);
    free(plain_i);
    free(batch_i);
    svdag_accessor_destroy(acc);
    svdag_query_index_destroy(qi);
}

static void index_matches_plain_queries_in_every_mode(void) {
    const uint32_t depths[] = {2, 3, 5, 9, 12};
    /* No table, one level, a few levels, and everything down to the regions. */
    const uint64_t budgets[] = {1, 40, 4096, (uint64_t)1 << 34};
    for (size_t d = 0; d < sizeof depths / sizeof *depths; d++)
        for (int cm = 0; cm <= 2; cm++)
            for (int am = 0; am <= 1; am++) {
                if (cm == SVDAG_COUNTERS_NONE && am == SVDAG_ATTRIBUTES_LOD) continue;
                fixture f;
                uint64_t seed = 77 + d * 11 + (uint64_t)cm * 3 + (uint64_t)am;
                fixture_build(&f, depths[d], (svdag_counter_mode)cm, (svdag_attribute_mode)am,
                              seed);
                for (uint32_t p = 0; p < PARTS && f.reader; p++)
                    for (size_t b = 0; b < sizeof budgets / sizeof *budgets; b++) {
                        /* A full table at depth 12 would be 8^10 entries. */
                        if (depths[d] > 9 && b == 3) continue;
                        check_index(&f, p, budgets[b], seed + p * 100 + b);
                    }
                fixture_free(&f);
            }
}

static void table_size_follows_the_budget(void) {
    fixture f;
    fixture_build(&f, 9, SVDAG_COUNTERS_PER_NODE, SVDAG_ATTRIBUTES_LEAF, 5);
    const struct {
        uint64_t budget;
        uint32_t levels;
    } cases[] = {{1, 0}, {8 * 20, 1}, {64 * 20 - 1, 1}, {64 * 20, 2}, {(uint64_t)1 << 40, 6}};
    for (size_t i = 0; i < sizeof cases / sizeof *cases; i++) {
        svdag_query_index_options o = {.struct_size = sizeof o};
        o.table_budget = cases[i].budget;
        svdag_query_index *qi = NULL;
        CHECK_RESULT(svdag_query_index_create(f.reader, &o, &qi), SVDAG_OK);
        uint32_t levels = 99;
        uint64_t bytes = 0;
        CHECK_RESULT(svdag_query_index_info(qi, &levels, &bytes), SVDAG_OK);
        CHECK_EQ_U64(levels, cases[i].levels);
        CHECK(bytes <= cases[i].budget);
        svdag_query_index_destroy(qi);
    }
    fixture_free(&f);
}

static void index_needs_every_level_and_a_valid_part(void) {
    fixture f;
    fixture_build(&f, 8, SVDAG_COUNTERS_PER_NODE, SVDAG_ATTRIBUTES_LEAF, 9);
    svdag_query_index *qi = NULL;
    svdag_query_index_options o = {.struct_size = sizeof o};
    o.part = PARTS;
    CHECK_RESULT(svdag_query_index_create(f.reader, &o, &qi), SVDAG_ERR_NOT_FOUND);
    o.part = 0;
    /* The growable-struct rules of svdag.h: zeroed but not sized is an
     * error; a later, larger struct is taken while its unknown tail is 0. */
    o.struct_size = 0;
    CHECK_RESULT(svdag_query_index_create(f.reader, &o, &qi), SVDAG_ERR_INVALID_ARGUMENT);
    struct {
        svdag_query_index_options known;
        uint64_t later;
    } larger = {.known = {.struct_size = sizeof larger}};
    CHECK_RESULT(svdag_query_index_create(f.reader, &larger.known, &qi), SVDAG_OK);
    svdag_query_index_destroy(qi);
    qi = NULL;
    larger.later = 1;
    CHECK_RESULT(svdag_query_index_create(f.reader, &larger.known, &qi),
                 SVDAG_ERR_UNSUPPORTED_FEATURE);
    CHECK_RESULT(svdag_query_index_create(NULL, NULL, &qi), SVDAG_ERR_INVALID_ARGUMENT);
    /* A stream prefix without the leaf level. */
    svdag_reader *prefix = NULL;
    CHECK_RESULT(svdag_reader_open_prefix(NULL, &prefix), SVDAG_OK);
    svdag_section_info last = {.struct_size = sizeof last};
    uint32_t sections = 0;
    svdag_info info = {.struct_size = sizeof info};
    CHECK_RESULT(svdag_reader_info(f.reader, &info), SVDAG_OK);
    sections = info.section_count;
    CHECK_RESULT(svdag_reader_section(f.reader, sections - 1, &last), SVDAG_OK);
    CHECK_RESULT(svdag_reader_append(prefix, f.file, (size_t)last.offset, NULL), SVDAG_OK);
    CHECK(svdag_reader_available_levels(prefix) < info.level_count);
    CHECK_RESULT(svdag_query_index_create(prefix, NULL, &qi), SVDAG_ERR_NOT_AVAILABLE);
    svdag_reader_close(prefix);
    svdag_query_index_destroy(NULL);
    svdag_accessor_destroy(NULL);
    fixture_free(&f);
}

int main(int argc, char **argv) {
    static const test_case tests[] = {
        {"index_matches_plain_queries_in_every_mode", index_matches_plain_queries_in_every_mode},
        {"table_size_follows_the_budget", table_size_follows_the_budget},
        {"index_needs_every_level_and_a_valid_part", index_needs_every_level_and_a_valid_part},
    };
    return test_main(argc, argv, tests, sizeof tests / sizeof *tests);
}
