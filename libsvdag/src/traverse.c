/* Direct, read-only traversal of a part's octree (svdag.h, "Direct
 * traversal"): one node and all its children per call, for consumers that
 * visit many nodes in an order of their own (ray casters, exporters), where
 * svdag_reader_node_at would descend from the root every time.
 *
 * The node references come from the caller, so unlike query.c nothing here
 * trusts them: every word read is bounds-checked against its level, and a
 * reference that does not describe a node of the part fails with
 * SVDAG_ERR_INVALID_ARGUMENT instead of reading outside the level. The
 * structure behind a genuine reference was validated on open (pointers land
 * on node starts [GEOM-022], masks are non-empty), so the attribute indices
 * computed here follow spec 7.4 exactly as svdag_reader_node_at's do. */
#include "reader_internal.h"

/* Part-relative level of the leaf bricks (4x4x4): the last stored level. */
static uint32_t brick_level_of(const svdag_reader *r, const svdag_part_info *pi) {
    return r->level_count - 1 - pi->root_level;
}

static svdag_result part_of(const svdag_reader *r, uint32_t part, const svdag_part_info **out) {
    if (!r) return SVDAG_ERR_INVALID_ARGUMENT;
    if (!r->parts) return SVDAG_ERR_NOT_AVAILABLE;
    if (part >= r->part_count) return SVDAG_ERR_NOT_FOUND;
    *out = &r->parts[part].info;
    return SVDAG_OK;
}

/* The file level a part-relative level lives in, and whether it is ready. */
static svdag_result check_ref(const svdag_reader *r, const svdag_part_info *pi,
                              const svdag_node_ref *node, uint32_t expect_max_level) {
    if (!node || node->level > expect_max_level) return SVDAG_ERR_INVALID_ARGUMENT;
    uint32_t file_level = pi->root_level + node->level;
    if (node->file_level != file_level) return SVDAG_ERR_INVALID_ARGUMENT;
    if (file_level >= r->levels_ready) return SVDAG_ERR_NOT_AVAILABLE;
    if (node->offset >= r->levels[file_level].item_count) return SVDAG_ERR_INVALID_ARGUMENT;
    return SVDAG_OK;
}

/* Non-empty 2x2x2 cells of a brick mask as an 8-bit mask. */
static uint32_t cells_of(uint64_t m) {
    uint32_t cells = 0;
    for (uint32_t c = 0; c < 8; c++) cells |= ((m >> (8 * c)) & 0xFFu ? 1u : 0u) << c;
    return cells;
}

svdag_result svdag_reader_root_node(const svdag_reader *r, uint32_t part, svdag_node_ref *out) {
    const svdag_part_info *pi;
    svdag_result res = part_of(r, part, &pi);
    if (res) return res;
    if (!out) return SVDAG_ERR_INVALID_ARGUMENT;
    if (pi->root == SVDAG_PART_EMPTY_ROOT) return SVDAG_ERR_NOT_FOUND;
    if (pi->root_level >= r->levels_ready) return SVDAG_ERR_NOT_AVAILABLE;
    const reader_level *lv = &r->levels[pi->root_level];
    memset(out, 0, sizeof *out);
    out->level = 0;
    out->file_level = pi->root_level;
    out->offset = pi->root;
    bool brick = pi->root_level + 1 == r->level_count;
    out->child_mask = brick ? cells_of(level_leaf(lv, pi->root)) : level_word(lv, pi->root) & 0xFFu;
    if (r->counters != SVDAG_COUNTERS_NONE) {
        out->attribute_index = pi->attribute_base;
        out->attribute_count = pi->attribute_count;
    }
    return SVDAG_OK;
}

svdag_result svdag_reader_node_children(const svdag_reader *r, uint32_t part,
                                        const svdag_node_ref *node,
                                        svdag_node_ref out_children[8]) {
    const svdag_part_info *pi;
    svdag_result res = part_of(r, part, &pi);
    if (res) return res;
    if (!out_children) return SVDAG_ERR_INVALID_ARGUMENT;
    uint32_t brick_level = brick_level_of(r, pi);
    /* Bricks have no child nodes of their own: their cells and voxels are
     * bits of the mask (svdag_reader_brick_mask). */
    if (brick_level == 0) return SVDAG_ERR_INVALID_ARGUMENT;
    res = check_ref(r, pi, node, brick_level - 1);
    if (res) return res;
    uint32_t l = node->file_level;
    const reader_level *lv = &r->levels[l];
    if (l + 1 >= r->levels_ready) return SVDAG_ERR_NOT_AVAILABLE;
    const reader_level *child_lv = &r->levels[l + 1];
    bool child_brick = l + 2 == r->level_count;
    uint32_t mask = level_word(lv, node->offset) & 0xFFu;
    uint32_t n = svdag_popcount32(mask);
    bool per_pointer = r->counters == SVDAG_COUNTERS_PER_POINTER;
    uint64_t words = per_pointer ? 1 + 2 * (uint64_t)n : 1 + (uint64_t)n;
    if (mask != node->child_mask || words > lv->item_count - node->offset)
        return SVDAG_ERR_INVALID_ARGUMENT;
    bool counters = r->counters != SVDAG_COUNTERS_NONE;
    bool lod = r->attribute_mode == SVDAG_ATTRIBUTES_LOD;
    /* Running attribute index: the first attribute after the node's own
     * (LOD: the node itself takes one index, [ATTR-003]). */
    uint64_t next = node->attribute_index + (lod ? 1 : 0);
    uint32_t k = 0;
    for (uint32_t c = 0; c < 8; c++) {
        if (!((mask >> c) & 1u)) continue;
        uint64_t child = level_word(lv, node->offset + 1 + k);
        if (child >= child_lv->item_count) return SVDAG_ERR_INVALID_ARGUMENT;
        svdag_node_ref *o = &out_children[c];
        memset(o, 0, sizeof *o);
        o->level = node->level + 1;
        o->file_level = l + 1;
        o->offset = child;
        uint64_t m = 0;
        if (child_brick) {
            m = level_leaf(child_lv, child);
            o->child_mask = cells_of(m);
        } else {
            o->child_mask = level_word(child_lv, child) & 0xFFu;
        }
        if (counters) {
            uint64_t count;
            if (per_pointer) {
                /* [ATTR-002]/[ATTR-003]: the prefix word is before(c); the
                 * child's count is the next prefix, or for the last child
                 * what remains of the node's own count. */
                uint64_t at = node->offset + 1 + n + k;
                uint32_t word = level_word(lv, at);
                uint64_t before =
                    word == SVDAG_POINTER_COUNTER_ESCAPE ? svdag_overflow_lookup(lv, at) : word;
                uint64_t after;
                if (k + 1 < n) {
                    uint32_t next_word = level_word(lv, at + 1);
                    after = next_word == SVDAG_POINTER_COUNTER_ESCAPE
                                ? svdag_overflow_lookup(lv, at + 1)
                                : next_word;
                } else {
                    after = node->attribute_count - (lod ? 1 : 0);
                }
                if (after < before) return SVDAG_ERR_INVALID_ARGUMENT;
                next = node->attribute_index + (lod ? 1 : 0) + before;
                count = after - before;
            } else {
                count = child_brick ? svdag_leaf_attribute_count(m, r->attribute_mode)
                                    : svdag_subtree_count(r, l + 1, child);
            }
            o->attribute_index = next;
            o->attribute_count = count;
            next += count;
        }
        k++;
    }
    return SVDAG_OK;
}

svdag_result svdag_reader_brick_mask(const svdag_reader *r, uint32_t part,
                                     const svdag_node_ref *brick, uint64_t *out_mask) {
    const svdag_part_info *pi;
    svdag_result res = part_of(r, part, &pi);
    if (res) return res;
    if (!out_mask || !brick) return SVDAG_ERR_INVALID_ARGUMENT;
    uint32_t brick_level = brick_level_of(r, pi);
    if (brick->level != brick_level) return SVDAG_ERR_INVALID_ARGUMENT;
    res = check_ref(r, pi, brick, brick_level);
    if (res) return res;
    *out_mask = level_leaf(&r->levels[brick->file_level], brick->offset);
    return SVDAG_OK;
}

/* Attribute index of a non-empty cell; the caller has checked it. */
static uint64_t cell_index(svdag_attribute_mode mode, uint64_t brick_index, uint64_t mask,
                           uint32_t cell) {
    uint64_t below = cell ? mask & ((1ull << (8 * cell)) - 1) : 0;
    if (mode != SVDAG_ATTRIBUTES_LOD) return brick_index + svdag_popcount64(below);
    /* [ATTR-003]: the brick, then per earlier non-empty cell the cell and
     * its voxels. */
    return brick_index + 1 + svdag_leaf_cell_count(below) + svdag_popcount64(below);
}

/* The index arithmetic assumes a real brick: a cell or bit out of range,
 * an empty cell or a clear bit has no index, and an unknown mode no
 * numbering, so each is refused rather than answered with a number. */
svdag_result svdag_brick_cell_index(svdag_attribute_mode mode, uint64_t brick_index, uint64_t mask,
                                    uint32_t cell, uint64_t *out_index) {
    if (!out_index || (unsigned)mode > SVDAG_ATTRIBUTES_LOD || cell > 7 ||
        !((mask >> (8 * cell)) & 0xFFu))
        return SVDAG_ERR_INVALID_ARGUMENT;
    *out_index = cell_index(mode, brick_index, mask, cell);
    return SVDAG_OK;
}

svdag_result svdag_brick_voxel_index(svdag_attribute_mode mode, uint64_t brick_index, uint64_t mask,
                                     uint32_t bit, uint64_t *out_index) {
    if (!out_index || (unsigned)mode > SVDAG_ATTRIBUTES_LOD || bit > 63 || !((mask >> bit) & 1u))
        return SVDAG_ERR_INVALID_ARGUMENT;
    if (mode != SVDAG_ATTRIBUTES_LOD) {
        *out_index = brick_index + svdag_popcount64(bit ? mask & ((1ull << bit) - 1) : 0);
        return SVDAG_OK;
    }
    uint32_t cell = bit >> 3, v = bit & 7u;
    uint32_t cell_bits = (uint32_t)(mask >> (8 * cell)) & 0xFFu;
    *out_index = cell_index(mode, brick_index, mask, cell) + 1 +
                 svdag_popcount32(cell_bits & ((1u << v) - 1u));
    return SVDAG_OK;
}
