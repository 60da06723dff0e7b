/* Counter verification [CNT-003] and part totals [PART-004], [GEOM-004]:
 * one bottom-up pass computing, for every node, the voxels and attributes
 * of its subtree. Nodes are numbered by rank of their start bit, so the
 * arrays hold one entry per node rather than per word. */
#include "reader_internal.h"

typedef struct level_counts {
    uint64_t *rank;   /* start bits before each 64-word block */
    uint64_t *voxels; /* per node */
    uint64_t *attributes;
    uint64_t nodes;
} level_counts;

static uint64_t node_rank(const level_counts *c, const uint64_t *starts, uint64_t w) {
    uint64_t below = starts[w >> 6] & ((1ull << (w & 63)) - 1);
    return c->rank[w >> 6] + svdag_popcount64(below);
}

static void free_counts(const svdag_allocator *a, level_counts *c, size_t blocks) {
    svdag_free(a, c->rank, blocks * 8);
    svdag_free(a, c->voxels, c->nodes * 8);
    svdag_free(a, c->attributes, c->nodes * 8);
    memset(c, 0, sizeof *c);
}

static svdag_result mismatch(svdag_error *e, uint32_t level, uint64_t word, uint64_t stored,
                             uint64_t actual) {
    return svdag_fail(e, SVDAG_ERR_COUNTER_MISMATCH, "CNT-003", UINT64_MAX,
                      "level %u word %llu: counter %llu, subtree holds %llu", level,
                      (unsigned long long)word, (unsigned long long)stored,
                      (unsigned long long)actual);
}

static svdag_result check_part(const svdag_reader *r, uint32_t p, uint64_t voxels,
                               uint64_t attributes, svdag_error *e) {
    const svdag_part_info *pi = &r->parts[p].info;
    uint64_t want_attributes = r->counters == SVDAG_COUNTERS_NONE ? 0 : attributes;
    if (pi->voxel_count != voxels || pi->attribute_count != want_attributes)
        return svdag_fail(e, SVDAG_ERR_COUNTER_MISMATCH, "PART-004", UINT64_MAX,
                          "part %u declares %llu voxels / %llu attributes, its root holds "
                          "%llu / %llu",
                          p, (unsigned long long)pi->voxel_count,
                          (unsigned long long)pi->attribute_count, (unsigned long long)voxels,
                          (unsigned long long)want_attributes);
    return SVDAG_OK;
}

/* Per-node counters with one attribute per voxel (the default layout): a
 * child's subtree count is its own header counter, verified when its level
 * was (bottom-up), or a brick's popcount, and a subtree's voxels are its
 * attributes. So the pass needs no per-node arrays: opening holds nothing
 * beyond the decoded levels. */
static svdag_result check_per_node_leaf_counters(svdag_reader *r, svdag_error *e) {
    uint32_t leaf_level = r->level_count - 1;
    const reader_level *leaves = &r->levels[leaf_level];
    for (uint32_t p = 0; p < r->part_count; p++) {
        const svdag_part_info *pi = &r->parts[p].info;
        uint64_t count = pi->root == SVDAG_PART_EMPTY_ROOT ? 0
                         : pi->root_level == leaf_level
                             ? svdag_popcount64(level_leaf(leaves, pi->root))
                             : UINT64_MAX;
        if (count == UINT64_MAX) continue; /* checked with its level below */
        svdag_result res = check_part(r, p, count, count, e);
        if (res) return res;
    }
    for (uint32_t l = leaf_level; l-- > 0;) {
        const reader_level *lv = &r->levels[l];
        bool child_leaf = l + 1 == leaf_level;
        const reader_level *child = &r->levels[l + 1];
        for (uint64_t w = 0; w < lv->item_count;) {
            uint32_t h = level_word(lv, w);
            uint32_t n = svdag_popcount32(h & 0xFFu);
            uint64_t sum = 0;
            for (uint32_t k = 0; k < n; k++) {
                uint32_t ptr = level_word(lv, w + 1 + k);
                uint64_t c = child_leaf ? svdag_popcount64(level_leaf(child, ptr))
                                        : svdag_subtree_count(r, l + 1, ptr);
                /* A hostile file could claim more than fits: checked. */
                if (__builtin_add_overflow(sum, c, &sum)) return mismatch(e, l, w, 0, UINT64_MAX);
            }
            uint32_t counter = h >> 8;
            uint64_t stored =
                counter == SVDAG_NODE_COUNTER_ESCAPE ? svdag_overflow_lookup(lv, w) : counter;
            bool must_escape = sum >= SVDAG_NODE_COUNTER_ESCAPE;
            if (stored != sum || must_escape != (counter == SVDAG_NODE_COUNTER_ESCAPE))
                return mismatch(e, l, w, stored, sum);
            w += 1 + (uint64_t)n;
        }
        for (uint32_t p = 0; p < r->part_count; p++) {
            const svdag_part_info *pi = &r->parts[p].info;
            if (pi->root_level != l || pi->root == SVDAG_PART_EMPTY_ROOT) continue;
            uint64_t count = svdag_subtree_count(r, l, pi->root);
            svdag_result res = check_part(r, p, count, count, e);
            if (res) return res;
        }
    }
    return SVDAG_OK;
}

static svdag_result check_totals(const svdag_reader *r, svdag_error *e);

svdag_result svdag_check_counters(svdag_reader *r, svdag_error *e) {
    if (r->counters == SVDAG_COUNTERS_PER_NODE && r->attribute_mode == SVDAG_ATTRIBUTES_LEAF) {
        svdag_result res = check_per_node_leaf_counters(r, e);
        return res ? res : check_totals(r, e);
    }
    const svdag_allocator *a = &r->allocator;
    uint32_t leaf_level = r->level_count - 1;
    const reader_level *leaves = &r->levels[leaf_level];
    svdag_result res = SVDAG_OK;
    for (uint32_t p = 0; p < r->part_count && !res; p++) {
        const svdag_part_info *pi = &r->parts[p].info;
        if (pi->root == SVDAG_PART_EMPTY_ROOT)
            res = check_part(r, p, 0, 0, e);
        else if (pi->root_level == leaf_level) {
            uint64_t m = level_leaf(leaves, pi->root);
            res = check_part(r, p, svdag_popcount64(m),
                             svdag_leaf_attribute_count(m, r->attribute_mode), e);
        }
    }
    level_counts below = {0}, here = {0};
    size_t below_blocks = 0;
    bool lod = r->attribute_mode == SVDAG_ATTRIBUTES_LOD;
    for (uint32_t l = leaf_level; l-- > 0 && !res;) {
        const reader_level *lv = &r->levels[l];
        size_t blocks = (size_t)((lv->item_count + 63) / 64);
        here.nodes = lv->node_count;
        here.rank = svdag_alloc(a, (blocks ? blocks : 1) * 8);
        here.voxels = svdag_alloc(a, (here.nodes ? here.nodes : 1) * 8);
        here.attributes = svdag_alloc(a, (here.nodes ? here.nodes : 1) * 8);
        if (!here.rank || !here.voxels || !here.attributes) {
            res = SVDAG_ERR_OUT_OF_MEMORY;
            free_counts(a, &here, blocks ? blocks : 1);
            break;
        }
        uint64_t acc = 0;
        for (size_t b = 0; b < blocks; b++) {
            here.rank[b] = acc;
            acc += svdag_popcount64(lv->starts[b]);
        }
        bool child_leaf = l + 1 == leaf_level;
        const reader_level *child = &r->levels[l + 1];
        uint64_t node = 0;
        for (uint64_t w = 0; w < lv->item_count && !res; node++) {
            uint32_t h = level_word(lv, w);
            uint32_t n = svdag_popcount32(h & 0xFFu);
            uint64_t vox = 0, attr = lod ? 1 : 0, prefix = 0;
            for (uint32_t k = 0; k < n; k++) {
                uint32_t ptr = level_word(lv, w + 1 + k);
                uint64_t cv, ca;
                if (child_leaf) {
                    uint64_t m = level_leaf(child, ptr);
                    cv = svdag_popcount64(m);
                    ca = svdag_leaf_attribute_count(m, r->attribute_mode);
                } else {
                    uint64_t ci = node_rank(&below, child->starts, ptr);
                    cv = below.voxels[ci];
                    ca = below.attributes[ci];
                }
                if (r->counters == SVDAG_COUNTERS_PER_POINTER) {
                    uint64_t pw = w + 1 + n + k;
                    uint32_t word = level_word(lv, pw);
                    uint64_t stored =
                        word == SVDAG_POINTER_COUNTER_ESCAPE ? svdag_overflow_lookup(lv, pw) : word;
                    if (stored != prefix) {
                        res = mismatch(e, l, pw, stored, prefix);
                        break;
                    }
                }
                /* Subtree sizes cannot exceed 2^63 voxels / 2^64 nodes in a
                 * 21-level grid, but a hostile file could claim more through
                 * a broken counter: check instead of wrapping. */
                if (__builtin_add_overflow(vox, cv, &vox) ||
                    __builtin_add_overflow(attr, ca, &attr) ||
                    __builtin_add_overflow(prefix, ca, &prefix)) {
                    res = mismatch(e, l, w, 0, UINT64_MAX);
                    break;
                }
            }
            if (res) break;
            if (r->counters == SVDAG_COUNTERS_PER_NODE) {
                uint32_t c = h >> 8;
                uint64_t stored = c == SVDAG_NODE_COUNTER_ESCAPE ? svdag_overflow_lookup(lv, w) : c;
                bool must_escape = attr >= SVDAG_NODE_COUNTER_ESCAPE;
                if (stored != attr || must_escape != (c == SVDAG_NODE_COUNTER_ESCAPE)) {
                    res = mismatch(e, l, w, stored, attr);
                    break;
                }
            }
            here.voxels[node] = vox;
            here.attributes[node] = attr;
            w += r->counters == SVDAG_COUNTERS_PER_POINTER ? 1 + 2 * (uint64_t)n : 1 + (uint64_t)n;
        }
        for (uint32_t p = 0; p < r->part_count && !res; p++) {
            const svdag_part_info *pi = &r->parts[p].info;
            if (pi->root_level != l || pi->root == SVDAG_PART_EMPTY_ROOT) continue;
            uint64_t ri = node_rank(&here, lv->starts, pi->root);
            res = check_part(r, p, here.voxels[ri], here.attributes[ri], e);
        }
        free_counts(a, &below, below_blocks ? below_blocks : 1);
        below = here;
        below_blocks = blocks;
        memset(&here, 0, sizeof here);
    }
    free_counts(a, &below, below_blocks ? below_blocks : 1);
    if (res) return res;
    return check_totals(r, e);
}

/* [GEOM-004] the parts' totals against geometry-info. */
static svdag_result check_totals(const svdag_reader *r, svdag_error *e) {
    uint64_t voxels = 0, attributes = 0;
    for (uint32_t p = 0; p < r->part_count; p++) {
        if (__builtin_add_overflow(voxels, r->parts[p].info.voxel_count, &voxels) ||
            __builtin_add_overflow(attributes, r->parts[p].info.attribute_count, &attributes))
            return svdag_fail(e, SVDAG_ERR_COUNTER_MISMATCH, "GEOM-004", UINT64_MAX,
                              "part totals overflow");
    }
    if (voxels != r->voxel_count || attributes != r->attribute_count)
        return svdag_fail(e, SVDAG_ERR_COUNTER_MISMATCH, "GEOM-004", UINT64_MAX,
                          "geometry-info declares %llu voxels / %llu attributes, the parts "
                          "hold %llu / %llu",
                          (unsigned long long)r->voxel_count,
                          (unsigned long long)r->attribute_count, (unsigned long long)voxels,
                          (unsigned long long)attributes);
    /* Attribute streams were matched against attribute_count on arrival
     * [RAW-002]; the part sums above tie that count to the DAG. */
    return SVDAG_OK;
}
