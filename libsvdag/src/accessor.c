/* Accessor: one thread's cached path through a part, for coherent queries
 * (neighbours, scanlines, sorted sets), in the way NanoVDB's ReadAccessor
 * keeps its last nodes.
 *
 * The unit it caches is the region of the node just above the bricks: 8^3
 * voxels, up to eight 64-bit brick masks, loaded together when a query
 * enters the region (independent loads, so their misses overlap). A query
 * inside the region is then one mask test, as in a NanoVDB leaf of the
 * same size; one outside restarts from the deepest node it shares with the
 * last descent, or from the query index's table, whichever is deeper. */
#include "query_index.h"

struct svdag_accessor {
    /* First, for svdag_accessor_contains_inline (svdag.h): the region,
     * voxel coordinates >> 3, and its brick masks by child digit (0 where
     * absent); region.valid says one is cached. */
    svdag_accessor_region region;
    const svdag_query_index *q;
    /* With indices, the attribute index of each brick of the region. */
    bool region_has_index;
    uint64_t rindex[8];
    /* The last descent: its coordinates and the nodes it passed, for file
     * levels first..first+valid-1 (first = the level below the table). */
    uint32_t px, py, pz;
    uint32_t valid;
    bool path_has_index;
    uint64_t node[SVDAG_MAX_DEPTH], index[SVDAG_MAX_DEPTH], count[SVDAG_MAX_DEPTH];
};

/* svdag_accessor_contains_inline reads the region through the handle. */
_Static_assert(offsetof(struct svdag_accessor, region) == 0, "the region comes first");

svdag_result svdag_accessor_create(const svdag_query_index *q, svdag_accessor **out) {
    if (!q || !out) return SVDAG_ERR_INVALID_ARGUMENT;
    svdag_accessor *a = svdag_calloc(&q->allocator, 1, sizeof *a);
    if (!a) return SVDAG_ERR_OUT_OF_MEMORY;
    a->q = q;
    /* A part of depth 2 is one brick: it is the whole region, for good. */
    if (q->part.root_level == q->leaf_level && q->part.root != SVDAG_PART_EMPTY_ROOT) {
        a->region.masks[0] = qi_leaf(q, q->part.root);
        a->rindex[0] = q->part.attribute_base;
        a->region.valid = 1;
        a->region_has_index = true;
    }
    *out = a;
    return SVDAG_OK;
}

void svdag_accessor_destroy(svdag_accessor *a) {
    if (!a) return;
    svdag_allocator al = a->q->allocator;
    svdag_free(&al, a, sizeof *a);
}

/* Loads the region of the node at file level leaf_level - 1. */
static void load_region(svdag_accessor *a, uint64_t node, uint64_t index, bool want_index,
                        uint32_t x, uint32_t y, uint32_t z) {
    const svdag_query_index *q = a->q;
    uint32_t l = q->leaf_level - 1;
    uint32_t mask = qi_word(q, l, node) & 0xFFu;
    uint32_t k = 0;
    for (uint32_t c = 0; c < 8; c++)
        a->region.masks[c] = (mask >> c) & 1u ? qi_leaf(q, qi_word(q, l, node + 1 + k++)) : 0;
    if (want_index) {
        uint64_t next = index + (q->lod ? 1 : 0);
        svdag_attribute_mode mode = q->lod ? SVDAG_ATTRIBUTES_LOD : SVDAG_ATTRIBUTES_LEAF;
        for (uint32_t c = 0; c < 8; c++) {
            a->rindex[c] = next;
            if (a->region.masks[c]) next += svdag_leaf_attribute_count(a->region.masks[c], mode);
        }
    }
    a->region.rx = x >> 3;
    a->region.ry = y >> 3;
    a->region.rz = z >> 3;
    a->region.valid = 1;
    a->region_has_index = want_index;
}

/* Descends to the region of (x, y, z) and loads it; false when the voxel's
 * cell is empty above the region (the cache then keeps the old region). */
static bool descend(svdag_accessor *a, uint32_t x, uint32_t y, uint32_t z, bool want_index) {
    const svdag_query_index *q = a->q;
    uint32_t first = q->part.root_level + q->table_levels;
    uint32_t region_level = q->leaf_level - 1;
    uint32_t l;
    uint64_t node, index = 0, count = 0;
    uint32_t diff = (x ^ a->px) | (y ^ a->py) | (z ^ a->pz);
    /* Nodes at file level l cover bits below depth - l: the last descent's
     * node at l contains (x, y, z) when diff has no bit at or above that. */
    uint32_t common = diff ? q->depth - 1 - (31u - (uint32_t)__builtin_clz(diff)) : region_level;
    /* A path walked without indices cannot give one: walk it again. */
    if (want_index && !a->path_has_index) a->valid = 0;
    if (a->valid && common >= first) {
        l = first + a->valid - 1;
        if (common < l) l = common;
        node = a->node[l - first];
        index = a->index[l - first];
        count = a->count[l - first];
    } else {
        a->valid = 0;
        if (q->table_levels) {
            uint64_t s = qi_table_slot(q, x, y, z);
            uint32_t n = q->table_node[s];
            if (n == SVDAG_PART_EMPTY_ROOT) return false;
            node = n;
            if (want_index) {
                index = q->table_index[s];
                count = q->table_count[s];
            }
        } else {
            if (q->part.root == SVDAG_PART_EMPTY_ROOT) return false;
            node = q->part.root;
            index = q->part.attribute_base;
            count = q->part.attribute_count;
        }
        l = first;
        a->path_has_index = want_index;
    }
    if (!want_index) a->path_has_index = false;
    a->px = x;
    a->py = y;
    a->pz = z;
    for (;; l++) {
        a->node[l - first] = node;
        a->valid = l - first + 1;
        if (want_index) {
            a->index[l - first] = index;
            a->count[l - first] = count;
        }
        if (l == region_level) break;
        uint32_t mask = qi_word(q, l, node) & 0xFFu;
        uint32_t c = qi_child_digit(x, y, z, q->depth - 1 - l);
        if (!((mask >> c) & 1u)) return false;
        node = qi_step(q, l, node, mask, c, want_index, &index, &count);
    }
    load_region(a, node, index, want_index, x, y, z);
    return true;
}

/* The brick digit of (x, y, z) in its region and, through *mask, the brick;
 * 0 when the voxel is not set. */
static inline int accessor_test(svdag_accessor *a, uint32_t x, uint32_t y, uint32_t z,
                                bool want_index, uint32_t *out_brick) {
    if (!(a->region.valid && (x >> 3) == a->region.rx && (y >> 3) == a->region.ry &&
          (z >> 3) == a->region.rz && (a->region_has_index || !want_index))) {
        /* Outside the part the top digit differs from any cached one. */
        if (((x | y | z) >> a->q->part.depth) != 0) return 0;
        if (a->q->part.root_level == a->q->leaf_level) return 0; /* one-brick part: cached */
        if (!descend(a, x, y, z, want_index)) return 0;
    }
    uint32_t c = qi_child_digit(x, y, z, 2);
    *out_brick = c;
    return (int)((a->region.masks[c] >> qi_brick_bit(x, y, z)) & 1u);
}

int svdag_accessor_contains(svdag_accessor *a, uint32_t x, uint32_t y, uint32_t z) {
    if (!a) return 0;
    uint32_t c;
    return accessor_test(a, x, y, z, false, &c);
}

svdag_result svdag_accessor_attribute_index(svdag_accessor *a, uint32_t x, uint32_t y, uint32_t z,
                                            uint64_t *out_index) {
    if (!a || !out_index) return SVDAG_ERR_INVALID_ARGUMENT;
    if (!a->q->with_index) return SVDAG_ERR_NO_ATTRIBUTES;
    uint32_t c;
    if (!accessor_test(a, x, y, z, true, &c)) return SVDAG_ERR_NOT_FOUND;
    *out_index = qi_brick_index(a->q, a->region.masks[c], a->rindex[c], qi_brick_bit(x, y, z));
    return SVDAG_OK;
}

svdag_result svdag_accessor_contains_batch(svdag_accessor *a, const uint32_t *xyz, size_t count,
                                           uint8_t *out_found) {
    if (!a || (count && (!xyz || !out_found))) return SVDAG_ERR_INVALID_ARGUMENT;
    uint32_t c;
    for (size_t i = 0; i < count; i++)
        out_found[i] =
            (uint8_t)accessor_test(a, xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2], false, &c);
    return SVDAG_OK;
}
