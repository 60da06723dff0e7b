/* Accessor: one thread's cached path through a part, for coherent queries
 * (neighbours, scanlines, sorted sets), in the way NanoVDB's ReadAccessor
 * keeps its last nodes. A query inside the last brick is one mask test; a
 * query elsewhere restarts from the deepest node it shares with the last
 * descent, or from the query index's table, whichever is deeper. */
#include "query_index.h"

struct svdag_accessor {
    const svdag_query_index *q;
    /* The last brick reached, by brick coordinates (voxel >> 2). */
    uint32_t bx, by, bz;
    uint64_t brick_mask, brick_index;
    bool have_brick;
    /* The last descent: its coordinates and the nodes it passed, for file
     * levels start..start+valid-1 (start = first level below the table). */
    uint32_t px, py, pz;
    uint32_t valid;
    uint64_t node[SVDAG_MAX_DEPTH], index[SVDAG_MAX_DEPTH], count[SVDAG_MAX_DEPTH];
};

svdag_result svdag_accessor_create(const svdag_query_index *q, svdag_accessor **out) {
    if (!q || !out) return SVDAG_ERR_INVALID_ARGUMENT;
    svdag_accessor *a = svdag_calloc(&q->allocator, 1, sizeof *a);
    if (!a) return SVDAG_ERR_OUT_OF_MEMORY;
    a->q = q;
    *out = a;
    return SVDAG_OK;
}

void svdag_accessor_destroy(svdag_accessor *a) {
    if (!a) return;
    svdag_allocator al = a->q->allocator;
    svdag_free(&al, a, sizeof *a);
}

/* Descends to the brick of (x, y, z); false when the voxel's cell is empty
 * above the brick level. Leaves the brick cached on success. */
static bool descend(svdag_accessor *a, uint32_t x, uint32_t y, uint32_t z) {
    const svdag_query_index *q = a->q;
    uint32_t first = q->part.root_level + q->table_levels;
    uint32_t l;
    uint64_t node, index = 0, count = 0;
    uint32_t diff = (x ^ a->px) | (y ^ a->py) | (z ^ a->pz);
    /* Nodes at file level l cover bits below depth - l: the last descent's
     * node at l contains (x, y, z) when diff has no bit at or above that. */
    uint32_t common = diff ? q->depth - 1 - (31u - (uint32_t)__builtin_clz(diff)) : q->leaf_level;
    if (a->valid && common >= first) {
        l = first + a->valid - 1;
        if (common < l) l = common;
        node = a->node[l - first];
        index = a->index[l - first];
        count = a->count[l - first];
    } else {
        a->valid = 0;
        if (((x | y | z) >> q->part.depth) != 0) return false;
        if (q->table_levels) {
            uint64_t s = qi_table_slot(q, x, y, z);
            uint32_t n = q->table_node[s];
            if (n == SVDAG_PART_EMPTY_ROOT) return false;
            node = n;
            if (q->with_index) {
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
    }
    a->px = x;
    a->py = y;
    a->pz = z;
    for (;; l++) {
        a->node[l - first] = node;
        a->index[l - first] = index;
        a->count[l - first] = count;
        a->valid = l - first + 1;
        if (l == q->leaf_level) break;
        uint32_t mask = qi_word(q, l, node) & 0xFFu;
        uint32_t c = qi_child_digit(x, y, z, q->depth - 1 - l);
        if (!((mask >> c) & 1u)) return false;
        node = qi_step(q, l, node, mask, c, &index, &count);
    }
    a->bx = x >> 2;
    a->by = y >> 2;
    a->bz = z >> 2;
    a->brick_mask = qi_leaf(q, node);
    a->brick_index = index;
    a->have_brick = true;
    return true;
}

int svdag_accessor_contains(svdag_accessor *a, uint32_t x, uint32_t y, uint32_t z) {
    if (!a) return 0;
    if (!(a->have_brick && (x >> 2) == a->bx && (y >> 2) == a->by && (z >> 2) == a->bz)) {
        /* Outside the part, the first digit differs from any cached one. */
        if (((x | y | z) >> a->q->part.depth) != 0) return 0;
        if (!descend(a, x, y, z)) return 0;
    }
    return (int)((a->brick_mask >> qi_brick_bit(x, y, z)) & 1u);
}

svdag_result svdag_accessor_attribute_index(svdag_accessor *a, uint32_t x, uint32_t y, uint32_t z,
                                            uint64_t *out_index) {
    if (!a || !out_index) return SVDAG_ERR_INVALID_ARGUMENT;
    if (!a->q->with_index) return SVDAG_ERR_NO_ATTRIBUTES;
    if (!svdag_accessor_contains(a, x, y, z)) return SVDAG_ERR_NOT_FOUND;
    *out_index = qi_brick_index(a->q, a->brick_mask, a->brick_index, qi_brick_bit(x, y, z));
    return SVDAG_OK;
}

svdag_result svdag_accessor_contains_batch(svdag_accessor *a, const uint32_t *xyz, size_t count,
                                           uint8_t *out_found) {
    if (!a || (count && (!xyz || !out_found))) return SVDAG_ERR_INVALID_ARGUMENT;
    for (size_t i = 0; i < count; i++)
        out_found[i] = (uint8_t)svdag_accessor_contains(a, xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]);
    return SVDAG_OK;
}
