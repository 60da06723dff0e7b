/* Brute-force reference for the builder and the queries: sorted unique
 * Morton codes, ranks for leaf indices, and pre-order positions counted
 * level by level for LOD indices. */
#include "testing_reference.h"

typedef struct pair {
    uint64_t code;
    size_t order;
} pair;

static int compare_pair(const void *a, const void *b) {
    const pair *x = a, *y = b;
    if (x->code != y->code) return x->code < y->code ? -1 : 1;
    return x->order < y->order ? -1 : x->order > y->order;
}

void reference_build(reference *ref, const uint32_t *xyz, const uint8_t *rgb, size_t n,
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

void reference_free(reference *ref) {
    free(ref->codes);
    free(ref->rgb);
    free(ref->lod);
}

long reference_find(const reference *ref, uint64_t code) {
    size_t lo = 0, hi = ref->n;
    while (lo < hi) {
        size_t mid = (lo + hi) / 2;
        if (ref->codes[mid] == code) return (long)mid;
        if (ref->codes[mid] < code)
            lo = mid + 1;
        else
            hi = mid;
    }
    return -1;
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
        if (c->next >= c->ref->n || c->ref->codes[c->next] != code)
            c->bad++;
        else if (index && index[i] != (c->lod ? c->ref->lod[c->next] : c->next))
            c->bad++;
        c->next++;
    }
    return 0;
}

void reference_check_reader(const svdag_reader *r, const reference *ref, svdag_counter_mode cm,
                            svdag_attribute_mode am, int with_rgb, uint64_t *seed) {
    svdag_info info = {.struct_size = sizeof info};
    CHECK_RESULT(svdag_reader_info(r, &info), SVDAG_OK);
    CHECK_EQ_U64(info.voxel_count, ref->n);
    CHECK_EQ_U64(info.depth, ref->depth);
    svdag_attribute_stream_info si = {.struct_size = sizeof si};
    int have_stream = svdag_reader_attribute_stream(r, 0, &si) == SVDAG_OK;
    CHECK(have_stream == with_rgb);
    uint32_t *qxyz = malloc((ref->n + 1) * 12);
    for (size_t i = 0; i < ref->n; i++) {
        uint32_t x, y, z;
        svdag_morton_decode(ref->codes[i], &x, &y, &z);
        qxyz[3 * i] = x;
        qxyz[3 * i + 1] = y;
        qxyz[3 * i + 2] = z;
        uint8_t found = 0;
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
        uint8_t found = 2;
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


size_t reference_build_and_check(const uint32_t *xyz, const uint8_t *rgb, size_t n, uint32_t depth,
                                 svdag_counter_mode cm, svdag_attribute_mode am, int with_rgb,
                                 uint64_t seed) {
    reference ref;
    reference_build(&ref, xyz, rgb, n, depth);
    svdag_builder_options o = {.struct_size = sizeof o};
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
        if (r) reference_check_reader(r, &ref, cm, am, with_rgb, &seed);
        svdag_reader_close(r);
        free(file);
    }
    reference_free(&ref);
    return size;
}
