/* Reading occupancy-coded geometry (spec 7.5): each coded section adds one
 * tree level; after the last one the DAG is rebuilt bottom-up with the
 * builder's deduplication (so it is the canonical DAG the builder makes),
 * serialized as geometry-level sections and checked by the same code as a
 * file's own levels. The tree is freed then: the reader keeps the DAG. */
#include "builder_internal.h"
#include "geometry_coded.h"
#include "occupancy.h"
#include "reader_internal.h"

typedef struct coded_geometry {
    occ_part *parts;
    occ_tree tree;
    bool tree_live;
    uint32_t next; /* tree level expected next */
    /* What the tree levels reserved against the limits [OCC-014], given
     * back when the tree is freed: memory_used then counts the DAG. */
    uint64_t tree_reserved;
    uint8_t *level[SVDAG_MAX_DEPTH]; /* rebuilt geometry-level sections */
    size_t level_size[SVDAG_MAX_DEPTH];
} coded_geometry;

bool svdag_coded_level_bytes(const svdag_reader *r, uint32_t level, const uint8_t **out_data,
                             size_t *out_size) {
    const coded_geometry *c = r->coded;
    if (!c || level + 1 >= r->depth || !c->level[level]) return false;
    *out_data = c->level[level];
    *out_size = c->level_size[level];
    return true;
}

void svdag_coded_geometry_free(svdag_reader *r) {
    coded_geometry *c = r->coded;
    if (!c) return;
    if (c->tree_live) occ_tree_free(&c->tree);
    for (uint32_t l = 0; l < SVDAG_MAX_DEPTH; l++)
        svdag_free(&r->allocator, c->level[l], c->level_size[l]);
    svdag_free(&r->allocator, c->parts, (size_t)r->part_count * sizeof *c->parts);
    svdag_free(&r->allocator, c, sizeof *c);
    r->coded = NULL;
}

/* Serializes a built level as a geometry-level section (spec 7). */
static uint8_t *level_bytes(const svdag_allocator *a, const built_level *lv, bool leaf,
                            size_t *out_size) {
    size_t items = leaf ? lv->leaf_count : lv->word_count;
    size_t payload = leaf ? 8 * items : ((4 * items + 7) & ~(size_t)7);
    size_t size =
        SVDAG_LEVEL_HEADER_SIZE + payload + SVDAG_OVERFLOW_ENTRY_SIZE * lv->overflow_count;
    uint8_t *d = svdag_calloc(a, 1, size);
    if (!d) return NULL;
    svdag_store64(d, items);
    svdag_store64(d + 8, lv->overflow_count);
    uint8_t *p = d + SVDAG_LEVEL_HEADER_SIZE;
    if (leaf)
        for (size_t i = 0; i < items; i++) svdag_store64(p + 8 * i, lv->leaves[i]);
    else
        for (size_t i = 0; i < items; i++) svdag_store32(p + 4 * i, lv->words[i]);
    p += payload;
    for (size_t i = 0; i < lv->overflow_count; i++) {
        svdag_store64(p + 16 * i, lv->overflow[2 * i]);
        svdag_store64(p + 16 * i + 8, lv->overflow[2 * i + 1]);
    }
    *out_size = size;
    return d;
}

/* The DAG of the decoded tree, into the reader's levels. */
static svdag_result rebuild_dag(svdag_reader *r, const reader_section *s, svdag_error *e) {
    coded_geometry *c = r->coded;
    occ_tree *t = &c->tree;
    uint32_t d = r->depth, leaf_level = d - 2;
    svdag_builder_options o = {.struct_size = sizeof o};
    o.allocator = r->allocator;
    o.depth = d;
    o.counters = r->counters;
    o.attribute_mode = r->attribute_mode;
    svdag_builder *b = NULL;
    svdag_result res = svdag_builder_create(&o, &b);
    if (res) return res;
    b->streaming = false;
    b->levels = svdag_calloc(&b->allocator, d - 1, sizeof *b->levels);
    if (!b->levels) res = SVDAG_ERR_OUT_OF_MEMORY;
    uint32_t *below = NULL, *here = NULL;
    uint64_t *below_count = NULL, *here_count = NULL;
    uint64_t below_n = 0, here_n = 0;
    uint32_t *roots = svdag_alloc(&r->allocator, (size_t)r->part_count * 4);
    if (!roots) res = SVDAG_ERR_OUT_OF_MEMORY;
    for (uint32_t p = 0; p < r->part_count && !res; p++) roots[p] = SVDAG_PART_EMPTY_ROOT;
    for (int L = (int)leaf_level; L >= 0 && !res; L--) {
        uint64_t n = here_n = t->count[L];
        here = svdag_alloc(&r->allocator, (size_t)(n ? n : 1) * 4);
        here_count = svdag_alloc(&r->allocator, (size_t)(n ? n : 1) * 8);
        if (!here || !here_count) {
            res = SVDAG_ERR_OUT_OF_MEMORY;
            break;
        }
        built_level *lv = &b->levels[L];
        for (uint32_t p = 0; p < r->part_count && !res; p++) {
            if (!c->parts[p].nonempty || c->parts[p].root_level > (uint32_t)L) continue;
            uint64_t first = t->part_first[L][p], end = first + t->part_nodes[L][p];
            for (uint64_t i = first; i < end && !res; i++) {
                uint32_t m = t->mask[L][i], q = t->first_child[L][i], k = 0;
                uint32_t ref;
                uint64_t count;
                if ((uint32_t)L == leaf_level) {
                    uint64_t brick = 0;
                    for (uint32_t cell = 0; cell < 8; cell++)
                        if ((m >> cell) & 1u)
                            brick |= (uint64_t)t->mask[L + 1][q + k++] << (8 * cell);
                    ref = svdag_dag_intern_leaf(b, lv, brick, &res);
                    if (ref == UINT32_MAX) break;
                    res = SVDAG_OK;
                    count = svdag_leaf_attribute_count(brick, r->attribute_mode);
                } else {
                    uint32_t k_n = svdag_popcount32(m);
                    res = svdag_dag_make_node(b, lv, m, below + q, below_count + q, k_n, &ref,
                                              &count);
                    if (res) break;
                }
                here[i] = ref;
                here_count[i] = count;
                if (c->parts[p].root_level == (uint32_t)L) roots[p] = ref;
            }
        }
        svdag_free(&r->allocator, below, (size_t)(below_n ? below_n : 1) * 4);
        svdag_free(&r->allocator, below_count, (size_t)(below_n ? below_n : 1) * 8);
        below = here;
        below_count = here_count;
        below_n = n;
        here = NULL;
        here_count = NULL;
    }
    svdag_free(&r->allocator, here, (size_t)(here_n ? here_n : 1) * 4);
    svdag_free(&r->allocator, here_count, (size_t)(here_n ? here_n : 1) * 8);
    svdag_free(&r->allocator, below, (size_t)(below_n ? below_n : 1) * 4);
    svdag_free(&r->allocator, below_count, (size_t)(below_n ? below_n : 1) * 8);
    /* The tree is no longer needed; the DAG replaces it, and what the
     * tree reserved is released before the DAG's levels are counted. */
    occ_tree_free(t);
    c->tree_live = false;
    r->memory_used -= c->tree_reserved;
    c->tree_reserved = 0;
    for (uint32_t l = 0; l + 1 < d && !res; l++) {
        c->level[l] = level_bytes(&r->allocator, &b->levels[l], l == leaf_level, &c->level_size[l]);
        if (!c->level[l])
            res = SVDAG_ERR_OUT_OF_MEMORY;
        else if (!reader_reserve_memory(r, c->level_size[l]))
            res = svdag_fail(e, SVDAG_ERR_LIMIT_EXCEEDED, "OCC-014", s->info.offset,
                             "the rebuilt DAG would exceed the memory limit");
    }
    svdag_builder_destroy(b);
    for (uint32_t p = 0; p < r->part_count && !res; p++) r->parts[p].info.root = roots[p];
    svdag_free(&r->allocator, roots, roots ? (size_t)r->part_count * 4 : 0);
    /* The same checks as for stored levels: pointers, node starts, roots. */
    for (uint32_t l = 0; l + 1 < d && !res; l++) {
        reader_section level = {0};
        level.info.type = SVDAG_SECTION_GEOMETRY_LEVEL;
        level.info.type_name = "geometry-level";
        level.info.param = l;
        level.info.offset = s->info.offset;
        level.info.stored_length = level.info.decoded_length = c->level_size[l];
        level.data = c->level[l];
        res = svdag_check_level(r, &level, e);
    }
    return res;
}

svdag_result svdag_check_coded_level(svdag_reader *r, const reader_section *s, svdag_error *e) {
    const svdag_allocator *a = &r->allocator;
    uint32_t L = s->info.param;
    uint64_t len = s->info.decoded_length;
    if (!r->coded) {
        coded_geometry *c = svdag_calloc(a, 1, sizeof *c);
        if (!c) return SVDAG_ERR_OUT_OF_MEMORY;
        r->coded = c;
        c->parts = svdag_alloc(a, (size_t)r->part_count * sizeof *c->parts);
        if (!c->parts) return SVDAG_ERR_OUT_OF_MEMORY;
        for (uint32_t p = 0; p < r->part_count; p++) {
            const svdag_part_info *pi = &r->parts[p].info;
            /* [OCC-004] roots come from the tree; the table says only
             * which parts are empty. */
            if (pi->root != 0 && pi->root != SVDAG_PART_EMPTY_ROOT)
                return svdag_fail(e, SVDAG_ERR_MALFORMED, "OCC-004", s->info.offset,
                                  "part %u: root %u in a file with coded geometry (must be 0 or "
                                  "0xFFFFFFFF)",
                                  p, pi->root);
            c->parts[p].root_level = pi->root_level;
            c->parts[p].nonempty = pi->root != SVDAG_PART_EMPTY_ROOT;
        }
        occ_tree_init(&c->tree, a, r->depth, r->part_count, c->parts);
        c->tree_live = true;
    }
    coded_geometry *c = r->coded;
    if (L != c->next || L >= r->depth)
        return svdag_fail(e, SVDAG_ERR_MALFORMED, "OCC-001", s->info.offset,
                          "coded geometry level %u where level %u was expected", L, c->next);
    if (len < OCC_HEADER_SIZE || svdag_load64(s->data + 8) != len - OCC_HEADER_SIZE)
        return svdag_fail(e, SVDAG_ERR_MALFORMED, "OCC-003", s->info.offset,
                          "coded level %u: coded_length disagrees with the section length", L);
    uint64_t nodes = svdag_load64(s->data), coded = len - OCC_HEADER_SIZE;
    /* [OCC-005] no level of the tree holds more nodes than there are voxels;
     * [OCC-013] no coded stream holds more than 256 nodes a byte. Both hold
     * before anything is allocated for the level. */
    if (nodes > r->voxel_count)
        return svdag_fail(e, SVDAG_ERR_MALFORMED, "OCC-005", s->info.offset,
                          "coded level %u: %llu nodes for %llu voxels", L,
                          (unsigned long long)nodes, (unsigned long long)r->voxel_count);
    if (nodes / 256 > coded + 8)
        return svdag_fail(e, SVDAG_ERR_CODEC, "OCC-013", s->info.offset,
                          "coded level %u: %llu bytes cannot code %llu nodes", L,
                          (unsigned long long)coded, (unsigned long long)nodes);
    /* [OCC-014] a coded level counts as 64 bytes a node against the limits
     * (its masks, neighbours and child indices, and the DAG built from it). */
    uint64_t cost = nodes * OCC_BYTES_PER_NODE;
    if (cost > r->limits.max_decoded_section || !reader_reserve_memory(r, cost))
        return svdag_fail(e, SVDAG_ERR_LIMIT_EXCEEDED, "OCC-014", s->info.offset,
                          "decoding coded level %u (%llu nodes) would exceed the memory limits", L,
                          (unsigned long long)nodes);
    c->tree_reserved += cost;
    svdag_result res = occ_layout(&c->tree, L, nodes);
    if (res == SVDAG_ERR_LIMIT_EXCEEDED || (!res && c->tree.count[L] != nodes))
        return svdag_fail(e, SVDAG_ERR_MALFORMED, "OCC-005", s->info.offset,
                          "coded level %u: node_count %llu, the level above gives %llu", L,
                          (unsigned long long)nodes,
                          (unsigned long long)(res ? nodes + 1 : c->tree.count[L]));
    if (res) return res;
    res = occ_decode_level(&c->tree, L, s->data + OCC_HEADER_SIZE, (size_t)coded);
    if (res == SVDAG_ERR_CODEC)
        return svdag_fail(e, SVDAG_ERR_CODEC, "OCC-012", s->info.offset,
                          "coded level %u: the range-coded stream is invalid or ends early", L);
    if (res) return res;
    c->next++;
    if (L + 1 < r->depth) return SVDAG_OK;
    /* [OCC-006] the voxels of each part are the set bits of its cells. */
    for (uint32_t p = 0; p < r->part_count; p++) {
        uint64_t v = 0;
        if (c->parts[p].nonempty && c->parts[p].root_level <= L) {
            uint64_t first = c->tree.part_first[L][p], end = first + c->tree.part_nodes[L][p];
            for (uint64_t i = first; i < end; i++) v += svdag_popcount32(c->tree.mask[L][i]);
        }
        if (v != r->parts[p].info.voxel_count)
            return svdag_fail(e, SVDAG_ERR_COUNTER_MISMATCH, "OCC-006", s->info.offset,
                              "part %u: the coded tree holds %llu voxels, the part table %llu", p,
                              (unsigned long long)v,
                              (unsigned long long)r->parts[p].info.voxel_count);
    }
    return rebuild_dag(r, s, e);
}
