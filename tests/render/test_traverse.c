/* The direct traversal API (svdag_reader_root_node, _node_children,
 * _brick_mask, svdag_brick_*_index), which `svdag render` walks: a full
 * walk of random files in every counter and attribute mode must find
 * exactly the voxels and attribute indices of svdag_reader_foreach_voxel,
 * every node it passes must agree with svdag_reader_node_at, and forged
 * references must be refused without reading outside the file. */
#define SVDAG_EXPERIMENTAL /* re-encoding, traversal */
#include "svdag_testing.h"

typedef struct walk_state {
    const svdag_reader *r;
    uint32_t part, brick_level;
    int counters;
    svdag_attribute_mode mode;
    test_voxel_list found;
    size_t nodes_checked;
} walk_state;

/* Compares a node reached by traversal with svdag_reader_node_at at its
 * corner. */
static void check_against_node_at(walk_state *w, const svdag_node_ref *n, uint32_t x, uint32_t y,
                                  uint32_t z) {
    svdag_node_ref ref;
    CHECK_RESULT(svdag_reader_node_at(w->r, w->part, x, y, z, n->level, &ref), SVDAG_OK);
    CHECK_EQ_U64(ref.level, n->level);
    CHECK_EQ_U64(ref.file_level, n->file_level);
    CHECK_EQ_U64(ref.offset, n->offset);
    CHECK_EQ_U64(ref.child_mask, n->child_mask);
    if (w->counters) {
        CHECK_EQ_U64(ref.attribute_index, n->attribute_index);
        CHECK_EQ_U64(ref.attribute_count, n->attribute_count);
    }
    w->nodes_checked++;
}

/* Brick-local coordinate of bit b (spec 7.2). */
static void bit_to_local(uint32_t b, uint32_t v[3]) {
    v[0] = (b & 1u) | ((b >> 3) & 1u) << 1;
    v[1] = ((b >> 1) & 1u) | ((b >> 4) & 1u) << 1;
    v[2] = ((b >> 2) & 1u) | ((b >> 5) & 1u) << 1;
}

static void walk(walk_state *w, const svdag_node_ref *n, uint32_t x, uint32_t y, uint32_t z) {
    uint32_t shift = w->brick_level - n->level + 2; /* node size 2^shift voxels */
    check_against_node_at(w, n, x << shift, y << shift, z << shift);
    if (n->level == w->brick_level) {
        uint64_t mask;
        CHECK_RESULT(svdag_reader_brick_mask(w->r, w->part, n, &mask), SVDAG_OK);
        for (uint32_t cell = 0; cell < 8; cell++) {
            if (!((mask >> (8 * cell)) & 0xFFu)) continue;
            svdag_node_ref ref;
            uint32_t v[3];
            bit_to_local(cell << 3, v);
            CHECK_RESULT(svdag_reader_node_at(w->r, w->part, 4 * x + v[0], 4 * y + v[1],
                                              4 * z + v[2], n->level + 1, &ref),
                         SVDAG_OK);
            uint64_t index = UINT64_MAX;
            CHECK_RESULT(svdag_brick_cell_index(w->mode, n->attribute_index, mask, cell, &index),
                         SVDAG_OK);
            if (w->counters) CHECK_EQ_U64(index, ref.attribute_index);
        }
        for (uint32_t b = 0; b < 64; b++) {
            if (!((mask >> b) & 1u)) continue;
            uint32_t v[3];
            bit_to_local(b, v);
            uint32_t p[3] = {4 * x + v[0], 4 * y + v[1], 4 * z + v[2]};
            uint64_t index = UINT64_MAX;
            CHECK_RESULT(svdag_brick_voxel_index(w->mode, n->attribute_index, mask, b, &index),
                         SVDAG_OK);
            if (!w->counters) index = 0;
            test_collect_voxels(&w->found, p, &index, 1);
        }
        return;
    }
    svdag_node_ref children[8];
    CHECK_RESULT(svdag_reader_node_children(w->r, w->part, n, children), SVDAG_OK);
    for (uint32_t c = 0; c < 8; c++)
        if ((n->child_mask >> c) & 1u)
            walk(w, &children[c], 2 * x + (c & 1u), 2 * y + ((c >> 1) & 1u),
                 2 * z + ((c >> 2) & 1u));
}

/* Walks every part of a file and compares with the enumeration. */
static void check_file(const void *data, size_t size) {
    svdag_reader *r = NULL;
    CHECK_RESULT(svdag_reader_open_memory(data, size, NULL, &r, NULL), SVDAG_OK);
    if (!r) return;
    svdag_info info = {.struct_size = sizeof info};
    CHECK_RESULT(svdag_reader_info(r, &info), SVDAG_OK);
    for (uint32_t p = 0; p < info.part_count; p++) {
        svdag_part_info pi = {.struct_size = sizeof pi};
        CHECK_RESULT(svdag_reader_part(r, p, &pi), SVDAG_OK);
        walk_state w;
        memset(&w, 0, sizeof w);
        w.r = r;
        w.part = p;
        w.brick_level = pi.depth - 2;
        w.counters = info.counters != SVDAG_COUNTERS_NONE;
        w.mode = info.attribute_mode;
        test_voxel_list expected = {0};
        CHECK_RESULT(svdag_reader_foreach_voxel(r, p, test_collect_voxels, &expected), SVDAG_OK);
        svdag_node_ref root;
        svdag_result res = svdag_reader_root_node(r, p, &root);
        if (pi.voxel_count == 0) {
            CHECK_RESULT(res, SVDAG_ERR_NOT_FOUND);
        } else {
            CHECK_RESULT(res, SVDAG_OK);
            walk(&w, &root, 0, 0, 0);
        }
        CHECK_EQ_U64(w.found.n, expected.n);
        size_t n = w.found.n < expected.n ? w.found.n : expected.n;
        size_t mismatches = 0;
        for (size_t i = 0; i < n; i++)
            if (memcmp(w.found.xyz + 3 * i, expected.xyz + 3 * i, 3 * sizeof(uint32_t)) ||
                w.found.index[i] != expected.index[i])
                mismatches++;
        CHECK_EQ_U64(mismatches, 0);
        test_voxel_list_free(&w.found);
        test_voxel_list_free(&expected);
    }
    svdag_reader_close(r);
}

/* Clustered random voxels, so that some subtrees repeat and bricks are
 * neither full nor single voxels. */
static size_t random_voxels(uint64_t seed, uint32_t depth, size_t count, uint32_t *xyz,
                            uint8_t *rgb) {
    uint64_t s = seed;
    uint32_t n = 1u << depth;
    for (size_t i = 0; i < count; i++) {
        uint32_t cx = (uint32_t)(test_rand(&s) % n), cy = (uint32_t)(test_rand(&s) % n),
                 cz = (uint32_t)(test_rand(&s) % n);
        if (i % 4 && i) {
            cx = (xyz[3 * (i - 1)] + (uint32_t)(test_rand(&s) % 3)) % n;
            cy = (xyz[3 * (i - 1) + 1] + (uint32_t)(test_rand(&s) % 3)) % n;
            cz = (xyz[3 * (i - 1) + 2] + (uint32_t)(test_rand(&s) % 3)) % n;
        }
        xyz[3 * i] = cx;
        xyz[3 * i + 1] = cy;
        xyz[3 * i + 2] = cz;
        for (int k = 0; k < 3; k++) rgb[3 * i + k] = (uint8_t)test_rand(&s);
    }
    return count;
}

static void traversal_matches_enumeration_in_every_mode(void) {
    enum {
        COUNT = 6000
    };
    uint32_t *xyz = malloc(COUNT * 3 * sizeof *xyz);
    uint8_t *rgb = malloc(COUNT * 3);
    const svdag_counter_mode counters[] = {SVDAG_COUNTERS_PER_NODE, SVDAG_COUNTERS_PER_POINTER,
                                           SVDAG_COUNTERS_NONE};
    const uint32_t depths[] = {2, 3, 7};
    for (size_t d = 0; d < sizeof depths / sizeof depths[0]; d++) {
        size_t n = random_voxels(17 + d, depths[d], COUNT, xyz, rgb);
        for (size_t c = 0; c < 3; c++) {
            for (int lod = 0; lod < 2; lod++) {
                if (lod && counters[c] == SVDAG_COUNTERS_NONE) continue;
                svdag_builder_options o = {.struct_size = sizeof o};
                o.depth = depths[d];
                o.counters = counters[c];
                o.attribute_mode = lod ? SVDAG_ATTRIBUTES_LOD : SVDAG_ATTRIBUTES_LEAF;
                if (counters[c] != SVDAG_COUNTERS_NONE) {
                    o.attribute.channel_count = 3;
                    o.attribute.channel_type = SVDAG_CHANNEL_U8;
                    o.attribute.semantic = SVDAG_SEMANTIC_COLOR_SRGB;
                }
                size_t size = 0;
                void *file =
                    test_build_file(&o, xyz, o.attribute.channel_count ? rgb : NULL, n, &size);
                CHECK(file != NULL);
                if (file) check_file(file, size);
                free(file);
            }
        }
    }
    free(xyz);
    free(rgb);
}

/* Parts of different depths share the leaf level; the walk of each must
 * still match its own enumeration, with its own attribute range. */
static void traversal_matches_enumeration_for_parts(void) {
    enum {
        COUNT = 3000
    };
    uint32_t *xyz = malloc(COUNT * 3 * sizeof *xyz);
    uint8_t *rgb = malloc(COUNT * 3);
    for (int lod = 0; lod < 2; lod++) {
        for (int per_pointer = 0; per_pointer < 2; per_pointer++) {
            svdag_builder_options o = {.struct_size = sizeof o};
            o.depth = 7;
            o.counters = per_pointer ? SVDAG_COUNTERS_PER_POINTER : SVDAG_COUNTERS_PER_NODE;
            o.attribute_mode = lod ? SVDAG_ATTRIBUTES_LOD : SVDAG_ATTRIBUTES_LEAF;
            o.attribute.channel_count = 3;
            o.attribute.channel_type = SVDAG_CHANNEL_U8;
            o.attribute.semantic = SVDAG_SEMANTIC_COLOR_SRGB;
            svdag_builder *b = NULL;
            CHECK_RESULT(svdag_builder_create(&o, &b), SVDAG_OK);
            if (!b) continue;
            const uint32_t part_depths[] = {7, 4, 2, 5};
            for (uint32_t p = 0; p < 4; p++) {
                uint32_t part;
                CHECK_RESULT(svdag_builder_add_part(b, part_depths[p], &part), SVDAG_OK);
                size_t n = random_voxels(100 + p, part_depths[p], COUNT, xyz, rgb);
                CHECK_RESULT(svdag_builder_add_voxels(b, part, xyz, rgb, n), SVDAG_OK);
            }
            void *file = NULL;
            size_t size = 0;
            CHECK_RESULT(svdag_builder_write_memory(b, NULL, &file, &size, NULL), SVDAG_OK);
            if (file) check_file(file, size);
            svdag_buffer_free(NULL, file, size);
            svdag_builder_destroy(b);
        }
    }
    free(xyz);
    free(rgb);
}

static void forged_references_are_refused(void) {
    enum {
        COUNT = 500
    };
    uint32_t xyz[3 * COUNT];
    uint8_t rgb[3 * COUNT];
    size_t n = random_voxels(5, 6, COUNT, xyz, rgb);
    svdag_builder_options o = {.struct_size = sizeof o};
    o.depth = 6;
    o.attribute.channel_count = 3;
    o.attribute.semantic = SVDAG_SEMANTIC_COLOR_SRGB;
    size_t size = 0;
    void *file = test_build_file(&o, xyz, rgb, n, &size);
    svdag_reader *r = NULL;
    CHECK_RESULT(svdag_reader_open_memory(file, size, NULL, &r, NULL), SVDAG_OK);
    if (!r) {
        free(file);
        return;
    }
    svdag_node_ref root, children[8], forged;
    uint64_t mask;
    CHECK_RESULT(svdag_reader_root_node(r, 1, &root), SVDAG_ERR_NOT_FOUND);
    CHECK_RESULT(svdag_reader_root_node(NULL, 0, &root), SVDAG_ERR_INVALID_ARGUMENT);
    CHECK_RESULT(svdag_reader_root_node(r, 0, NULL), SVDAG_ERR_INVALID_ARGUMENT);
    CHECK_RESULT(svdag_reader_root_node(r, 0, &root), SVDAG_OK);
    CHECK_RESULT(svdag_reader_node_children(r, 0, NULL, children), SVDAG_ERR_INVALID_ARGUMENT);
    CHECK_RESULT(svdag_reader_node_children(r, 0, &root, NULL), SVDAG_ERR_INVALID_ARGUMENT);
    /* Past the end of the level. */
    forged = root;
    forged.offset = UINT64_MAX / 2;
    CHECK_RESULT(svdag_reader_node_children(r, 0, &forged, children), SVDAG_ERR_INVALID_ARGUMENT);
    /* A child mask that is not the node's. */
    forged = root;
    forged.child_mask ^= 0xFFu;
    CHECK_RESULT(svdag_reader_node_children(r, 0, &forged, children), SVDAG_ERR_INVALID_ARGUMENT);
    /* Levels that do not match the part. */
    forged = root;
    forged.file_level++;
    CHECK_RESULT(svdag_reader_node_children(r, 0, &forged, children), SVDAG_ERR_INVALID_ARGUMENT);
    forged = root;
    forged.level = 4; /* the bricks of a depth-6 part */
    forged.file_level = 4;
    forged.offset = 0;
    CHECK_RESULT(svdag_reader_node_children(r, 0, &forged, children), SVDAG_ERR_INVALID_ARGUMENT);
    CHECK_RESULT(svdag_reader_brick_mask(r, 0, &forged, &mask), SVDAG_OK);
    forged.offset = UINT64_MAX;
    CHECK_RESULT(svdag_reader_brick_mask(r, 0, &forged, &mask), SVDAG_ERR_INVALID_ARGUMENT);
    CHECK_RESULT(svdag_reader_brick_mask(r, 0, &root, &mask), SVDAG_ERR_INVALID_ARGUMENT);
    /* A node that is not a node start is still read only inside its level:
     * whatever it returns, it must not crash (run under ASan in CI). */
    svdag_level_info li = {.struct_size = sizeof li};
    CHECK_RESULT(svdag_reader_level(r, 0, &li), SVDAG_OK);
    for (uint64_t w = 0; w < li.word_count; w++) {
        forged = root;
        forged.offset = w;
        for (uint32_t m = 1; m < 256; m++) {
            forged.child_mask = m;
            svdag_result res = svdag_reader_node_children(r, 0, &forged, children);
            CHECK(res == SVDAG_OK || res == SVDAG_ERR_INVALID_ARGUMENT);
        }
    }
    svdag_reader_close(r);
    free(file);
}

static uint64_t voxel_index(svdag_attribute_mode mode, uint64_t brick, uint64_t mask,
                            uint32_t bit) {
    uint64_t index = UINT64_MAX;
    CHECK_RESULT(svdag_brick_voxel_index(mode, brick, mask, bit, &index), SVDAG_OK);
    return index;
}

static uint64_t cell_index(svdag_attribute_mode mode, uint64_t brick, uint64_t mask,
                           uint32_t cell) {
    uint64_t index = UINT64_MAX;
    CHECK_RESULT(svdag_brick_cell_index(mode, brick, mask, cell, &index), SVDAG_OK);
    return index;
}

static void brick_indices_follow_the_spec_example(void) {
    /* Spec 7.4: brick C = bits 0, 1, 10, 53 with its index 3 (leaf mode) or
     * 8 (LOD); voxel (6,5,4) is bit 10. */
    uint64_t c = 1ull | 1ull << 1 | 1ull << 10 | 1ull << 53;
    CHECK_EQ_U64(voxel_index(SVDAG_ATTRIBUTES_LEAF, 3, c, 10), 5);
    CHECK_EQ_U64(voxel_index(SVDAG_ATTRIBUTES_LEAF, 3, c, 53), 6);
    CHECK_EQ_U64(cell_index(SVDAG_ATTRIBUTES_LOD, 8, c, 0), 9);
    CHECK_EQ_U64(cell_index(SVDAG_ATTRIBUTES_LOD, 8, c, 1), 12);
    CHECK_EQ_U64(cell_index(SVDAG_ATTRIBUTES_LOD, 8, c, 6), 14);
    CHECK_EQ_U64(voxel_index(SVDAG_ATTRIBUTES_LOD, 8, c, 0), 10);
    CHECK_EQ_U64(voxel_index(SVDAG_ATTRIBUTES_LOD, 8, c, 1), 11);
    CHECK_EQ_U64(voxel_index(SVDAG_ATTRIBUTES_LOD, 8, c, 10), 13);
    CHECK_EQ_U64(voxel_index(SVDAG_ATTRIBUTES_LOD, 8, c, 53), 15);
}

/* Issue 11 item 9: a cell above 7 (99 gave an index from a shifted mask),
 * an empty cell, a bit above 63, a clear bit and an unknown mode have no
 * attribute index: refused, and the output left alone. */
static void brick_indices_refuse_cells_and_bits_outside_the_brick(void) {
    uint64_t c = 1ull | 1ull << 1 | 1ull << 10 | 1ull << 53;
    uint64_t index = 77;
    CHECK_RESULT(svdag_brick_cell_index(SVDAG_ATTRIBUTES_LEAF, 3, c, 99, &index),
                 SVDAG_ERR_INVALID_ARGUMENT);
    CHECK_RESULT(svdag_brick_cell_index(SVDAG_ATTRIBUTES_LOD, 3, c, 8, &index),
                 SVDAG_ERR_INVALID_ARGUMENT);
    CHECK_RESULT(svdag_brick_cell_index(SVDAG_ATTRIBUTES_LEAF, 3, c, 2, &index),
                 SVDAG_ERR_INVALID_ARGUMENT); /* cell 2 is empty */
    CHECK_RESULT(svdag_brick_voxel_index(SVDAG_ATTRIBUTES_LEAF, 3, c, 64, &index),
                 SVDAG_ERR_INVALID_ARGUMENT);
    CHECK_RESULT(svdag_brick_voxel_index(SVDAG_ATTRIBUTES_LOD, 3, c, 2, &index),
                 SVDAG_ERR_INVALID_ARGUMENT); /* bit 2 is clear */
    CHECK_RESULT(svdag_brick_voxel_index((svdag_attribute_mode)7, 3, c, 0, &index),
                 SVDAG_ERR_INVALID_ARGUMENT);
    CHECK_RESULT(svdag_brick_cell_index(SVDAG_ATTRIBUTES_LEAF, 3, c, 0, NULL),
                 SVDAG_ERR_INVALID_ARGUMENT);
    CHECK_EQ_U64(index, 77);
}

int main(int argc, char **argv) {
    static const test_case tests[] = {
        {"traversal_matches_enumeration_in_every_mode",
         traversal_matches_enumeration_in_every_mode},
        {"traversal_matches_enumeration_for_parts", traversal_matches_enumeration_for_parts},
        {"forged_references_are_refused", forged_references_are_refused},
        {"brick_indices_follow_the_spec_example", brick_indices_follow_the_spec_example},
        {"brick_indices_refuse_cells_and_bits_outside_the_brick",
         brick_indices_refuse_cells_and_bits_outside_the_brick},
    };
    return test_main(argc, argv, tests, sizeof tests / sizeof tests[0]);
}
