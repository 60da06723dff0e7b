/* Accessor: one thread's cached path through a part, for coherent queries
 * (neighbours, scanlines, sorted sets), in the way NanoVDB's ReadAccessor
 * keeps its last nodes.
 *
 * The unit it caches is the region of the node just above the bricks: 8^3
 * voxels, up to eight 64-bit brick masks, loaded together when a query
 * enters the region (independent loads, so their misses overlap). A query
 * inside the region is then one mask test, as in a NanoVDB leaf of the
 * same size. Two regions are cached, and the inline fast path of svdag.h
 * tests both; a new region replaces the one not hit last, so a walk that
 * steps over a region boundary to a face neighbour and back finds both in
 * the cache.
 *
 * Any other query walks down from the deepest node it shares with one of
 * the two last descents (each kept as a path of nodes by level), or from
 * the query index's table when neither shares the table's cell.
 * Prefetching the next region in Morton order on each region load was
 * measured on bench_peers' sorted and coherent query sets and gave
 * nothing, so it is not done. */
#include "query_index.h"

typedef struct acc_region_index {
    bool valid;         /* rindex holds attribute indices */
    uint64_t rindex[8]; /* attribute index of each brick of the region */
} acc_region_index;

/* One descent: its coordinates and the nodes it passed, by file level, for
 * levels top..deep, with attribute indices and counts when has_index. */
typedef struct acc_path {
    uint32_t px, py, pz;
    uint32_t top, deep;
    bool valid, has_index;
    uint64_t node[SVDAG_MAX_DEPTH], index[SVDAG_MAX_DEPTH], count[SVDAG_MAX_DEPTH];
} acc_path;

struct svdag_accessor {
    /* First, for svdag_accessor_contains_inline (svdag.h): two regions,
     * voxel coordinates >> 3 (rx UINT32_MAX in a slot not used yet), and
     * their brick masks by child digit (0 where absent). */
    svdag_accessor_region region[2];
    /* The slot of the last query answered (written by the inline path
     * too): a descent loads into the other one. */
    uint32_t last_hit;
    const svdag_query_index *q;
    acc_region_index region_index[2];
    /* The descents to the two regions (path[k] for region[k]), or the
     * last failed descent in place of the replaced one's. */
    acc_path path[2];
};

/* svdag_accessor_contains_inline reads the regions through the handle. */
_Static_assert(offsetof(struct svdag_accessor, region) == 0, "the regions come first");
_Static_assert(offsetof(struct svdag_accessor, last_hit) == 2 * sizeof(svdag_accessor_region),
               "the slot of the last hit follows them");

svdag_result svdag_accessor_create(const svdag_query_index *q, svdag_accessor **out) {
    if (!q || !out) return SVDAG_ERR_INVALID_ARGUMENT;
    svdag_accessor *a = svdag_calloc(&q->allocator, 1, sizeof *a);
    if (!a) return SVDAG_ERR_OUT_OF_MEMORY;
    a->q = q;
    a->region[0].rx = a->region[1].rx = UINT32_MAX;
    /* A part of depth 2 is one brick: it is the whole region, for good. */
    if (q->part.root_level == q->leaf_level && q->part.root != SVDAG_PART_EMPTY_ROOT) {
        a->region[0].rx = 0;
        a->region[0].masks[0] = qi_leaf(q, q->part.root);
        a->region[0].valid = 1;
        a->region_index[0].rindex[0] = q->part.attribute_base;
        a->region_index[0].valid = true;
    }
    *out = a;
    return SVDAG_OK;
}

void svdag_accessor_destroy(svdag_accessor *a) {
    if (!a) return;
    svdag_allocator al = a->q->allocator;
    svdag_free(&al, a, sizeof *a);
}

/* Loads the region of the node at file level leaf_level - 1 into slot k.
 * Branch-free over the eight children: an absent child reads the first
 * pointer (every region node has one) and is masked to 0, so the loads do
 * not wait on unpredictable branches. */
static inline __attribute__((always_inline)) void load_region(svdag_accessor *a, uint32_t k,
                                                              uint64_t node, uint64_t index,
                                                              bool want_index, uint32_t x,
                                                              uint32_t y, uint32_t z) {
    const svdag_query_index *q = a->q;
    svdag_accessor_region *r = &a->region[k];
    uint32_t l = q->leaf_level - 1;
    uint32_t mask = qi_word(q, l, node) & 0xFFu;
    for (uint32_t c = 0; c < 8; c++) {
        uint32_t bit = (mask >> c) & 1u;
        uint32_t rank = svdag_popcount32(mask & ((1u << c) - 1u)) & (0u - bit);
        uint64_t m = qi_leaf(q, qi_word(q, l, node + 1 + rank));
        r->masks[c] = m & (0ull - (uint64_t)bit);
    }
    if (want_index) {
        uint64_t next = index + (q->lod ? 1 : 0);
        svdag_attribute_mode mode = q->lod ? SVDAG_ATTRIBUTES_LOD : SVDAG_ATTRIBUTES_LEAF;
        for (uint32_t c = 0; c < 8; c++) {
            a->region_index[k].rindex[c] = next;
            if (r->masks[c]) next += svdag_leaf_attribute_count(r->masks[c], mode);
        }
    }
    r->rx = x >> 3;
    r->ry = y >> 3;
    r->rz = z >> 3;
    r->valid = 1;
    a->region_index[k].valid = want_index;
}

/* The deepest level at which path p's node contains (x, y, z), or -1 when
 * p holds no walk (or none with indices, as want_index needs). Nodes at
 * file level l cover bits below depth - l: the node at l contains (x, y, z)
 * when the coordinates' difference has no bit at or above that. The path
 * can start a walk there when that level is at or below its top. */
static inline int path_common(const svdag_query_index *q, const acc_path *p, uint32_t x, uint32_t y,
                              uint32_t z, bool want_index) {
    if (!p->valid || (want_index && !p->has_index)) return -1;
    uint32_t diff = (x ^ p->px) | (y ^ p->py) | (z ^ p->pz);
    uint32_t common = diff ? q->depth - 1 - (31u - (uint32_t)__builtin_clz(diff)) : p->deep;
    return (int)(common < p->deep ? common : p->deep);
}

/* Descends to the region of (x, y, z) and loads it into the slot not hit
 * last (a walk that steps to a face neighbour's region keeps the region it
 * returns to); returns the slot, or -1 when the voxel's cell is empty
 * above the region (the cache then keeps its regions). The walk is recorded in
 * that slot's path; it starts from whichever path shares the deeper node
 * with (x, y, z). */
static inline __attribute__((always_inline)) int descend(svdag_accessor *a, uint32_t x, uint32_t y,
                                                         uint32_t z, bool want_index) {
    const svdag_query_index *q = a->q;
    uint32_t region_level = q->leaf_level - 1;
    int c0 = path_common(q, &a->path[0], x, y, z, want_index);
    int c1 = path_common(q, &a->path[1], x, y, z, want_index);
    int s0 = c0 >= (int)a->path[0].top ? c0 : -1, s1 = c1 >= (int)a->path[1].top ? c1 : -1;
    uint32_t k = a->last_hit ^ 1u;
    acc_path *src = &a->path[k ^ 1u], *dst = &a->path[k];
    int s_cur = k ? s0 : s1, s_other = k ? s1 : s0;
    int best = s_cur > s_other ? s_cur : s_other;
    uint32_t l;
    uint64_t node, index = 0, count = 0;
    if (best >= 0) {
        if (s_cur > s_other) {
            /* Start from the current path: copy its shared top. */
            l = (uint32_t)s_cur;
            for (uint32_t j = src->top; j <= l; j++) dst->node[j] = src->node[j];
            if (want_index)
                for (uint32_t j = src->top; j <= l; j++) {
                    dst->index[j] = src->index[j];
                    dst->count[j] = src->count[j];
                }
            dst->top = src->top;
            dst->has_index = src->has_index;
        } else {
            l = (uint32_t)s_other;
        }
        node = dst->node[l];
        index = dst->index[l];
        count = dst->count[l];
    } else if (q->table_levels) {
        dst->valid = false;
        uint64_t s = qi_table_slot(q, x, y, z);
        uint32_t n = q->table_node[s];
        if (n == SVDAG_PART_EMPTY_ROOT) return -1;
        node = n;
        if (want_index) {
            index = q->table_index[s];
            count = q->table_count[s];
        }
        l = dst->top = q->part.root_level + q->table_levels;
        dst->has_index = want_index;
    } else {
        dst->valid = false;
        if (q->part.root == SVDAG_PART_EMPTY_ROOT) return -1;
        node = q->part.root;
        index = q->part.attribute_base;
        count = q->part.attribute_count;
        l = dst->top = q->part.root_level;
        dst->has_index = want_index;
    }
    if (!want_index) dst->has_index = false;
    dst->px = x;
    dst->py = y;
    dst->pz = z;
    dst->valid = true;
    uint32_t c = 0;
    for (;; l++) {
        dst->node[l] = node;
        dst->deep = l;
        if (want_index) {
            dst->index[l] = index;
            dst->count[l] = count;
        }
        if (l == region_level) break;
        uint32_t mask = qi_word(q, l, node) & 0xFFu;
        c = qi_child_digit(x, y, z, q->depth - 1 - l);
        if (!((mask >> c) & 1u)) return -1;
        if (want_index)
            node = qi_step(q, l, node, mask, c, true, &index, &count);
        else
            node = qi_word(q, l, node + 1 + svdag_popcount32(mask & ((1u << c) - 1u)));
    }
    load_region(a, k, node, index, want_index, x, y, z);
    a->last_hit = k;
    return (int)k;
}

/* descend, compiled apart for each kind of query. */
static __attribute__((noinline)) int descend_contains(svdag_accessor *a, uint32_t x, uint32_t y,
                                                      uint32_t z) {
    return descend(a, x, y, z, false);
}

static __attribute__((noinline)) int descend_index(svdag_accessor *a, uint32_t x, uint32_t y,
                                                   uint32_t z) {
    return descend(a, x, y, z, true);
}

/* The slot whose region holds (x, y, z) (with attribute indices when
 * want_index), loading it when neither does; -1 when the voxel's region is
 * empty or outside the part. */
static inline __attribute__((always_inline)) int
accessor_slot(svdag_accessor *a, uint32_t x, uint32_t y, uint32_t z, bool want_index) {
    uint32_t rx = x >> 3, ry = y >> 3, rz = z >> 3;
    for (int k = 0; k < 2; k++)
        if (((rx ^ a->region[k].rx) | (ry ^ a->region[k].ry) | (rz ^ a->region[k].rz)) == 0 &&
            (!want_index || a->region_index[k].valid)) {
            a->last_hit = (uint32_t)k;
            return k;
        }
    /* Outside the part the top digit differs from any cached one. */
    if (((x | y | z) >> a->q->part.depth) != 0) return -1;
    if (a->q->part.root_level == a->q->leaf_level) return -1; /* one-brick part: cached */
    return want_index ? descend_index(a, x, y, z) : descend_contains(a, x, y, z);
}

int svdag_accessor_contains(svdag_accessor *a, uint32_t x, uint32_t y, uint32_t z) {
    if (!a) return 0;
    int k = accessor_slot(a, x, y, z, false);
    return k >= 0 && (a->region[k].masks[qi_child_digit(x, y, z, 2)] >> qi_brick_bit(x, y, z)) & 1u;
}

svdag_result svdag_accessor_attribute_index(svdag_accessor *a, uint32_t x, uint32_t y, uint32_t z,
                                            uint64_t *out_index) {
    if (!a || !out_index) return SVDAG_ERR_INVALID_ARGUMENT;
    if (!a->q->with_index) return SVDAG_ERR_NO_ATTRIBUTES;
    int k = accessor_slot(a, x, y, z, true);
    uint32_t c = qi_child_digit(x, y, z, 2), b = qi_brick_bit(x, y, z);
    if (k < 0 || !((a->region[k].masks[c] >> b) & 1u)) return SVDAG_ERR_NOT_FOUND;
    *out_index = qi_brick_index(a->q, a->region[k].masks[c], a->region_index[k].rindex[c], b);
    return SVDAG_OK;
}

svdag_result svdag_accessor_contains_batch(svdag_accessor *a, const uint32_t *xyz, size_t count,
                                           uint8_t *out_found) {
    if (!a || (count && (!xyz || !out_found))) return SVDAG_ERR_INVALID_ARGUMENT;
    for (size_t i = 0; i < count; i++)
        out_found[i] =
            (uint8_t)svdag_accessor_contains_inline(a, xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]);
    return SVDAG_OK;
}
