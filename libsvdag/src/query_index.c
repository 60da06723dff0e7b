/* Query index: a direct table for the top levels of one part, and batched
 * point queries that keep several traversals in flight.
 *
 * A random query through a deep DAG is a chain of dependent loads, one per
 * level (11 at 4096^3), and the levels below the first few miss the cache.
 * Two things shorten the chain's cost: the table replaces the first
 * table_levels loads by one (its entry is found from the coordinates
 * alone), and the batch calls walk QI_LANES queries level by level
 * together, prefetching each lane's next node, so that their cache misses
 * overlap instead of queueing. */
#include "query_index.h"

#define QI_DEFAULT_BUDGET ((uint64_t)8 << 20)
#define QI_LANES 16

/* Fills the table entries under node (part level pl, file level l) whose
 * Morton prefix is `slot`; recursion depth is at most table_levels. */
static void fill_table(svdag_query_index *q, uint32_t pl, uint64_t node, uint64_t slot,
                       uint64_t index, uint64_t count) {
    if (pl == q->table_levels) {
        q->table_node[slot] = (uint32_t)node;
        if (q->with_index) {
            q->table_index[slot] = index;
            q->table_count[slot] = count;
        }
        return;
    }
    uint32_t l = q->part.root_level + pl;
    uint32_t mask = qi_word(q, l, node) & 0xFFu;
    for (uint32_t c = 0; c < 8; c++) {
        if (!((mask >> c) & 1u)) continue;
        uint64_t i = index, n = count;
        uint64_t child = qi_step(q, l, node, mask, c, q->with_index, &i, &n);
        fill_table(q, pl + 1, child, slot << 3 | c, i, n);
    }
}

svdag_result svdag_query_index_create(const svdag_reader *r,
                                      const svdag_query_index_options *options,
                                      svdag_query_index **out_index) {
    if (!r || !out_index) return SVDAG_ERR_INVALID_ARGUMENT;
    *out_index = NULL;
    svdag_query_index_options o;
    svdag_result sr = SVDAG_STRUCT_IN(options, svdag_query_index_options, &o);
    if (sr) return sr;
    if (!r->parts) return SVDAG_ERR_NOT_AVAILABLE;
    if (o.part >= r->part_count) return SVDAG_ERR_NOT_FOUND;
    /* The index covers the whole part: every level must be there. */
    if (r->levels_ready < r->level_count) return SVDAG_ERR_NOT_AVAILABLE;
    svdag_allocator a = svdag_allocator_or_default(&o.allocator);
    svdag_query_index *q = svdag_calloc(&a, 1, sizeof *q);
    if (!q) return SVDAG_ERR_OUT_OF_MEMORY;
    q->allocator = a;
    q->r = r;
    q->part = r->parts[o.part].info;
    q->part_index = o.part;
    q->depth = r->depth;
    q->leaf_level = r->level_count - 1;
    q->lod = r->attribute_mode == SVDAG_ATTRIBUTES_LOD;
    q->counters = r->counters;
    q->with_index = r->counters != SVDAG_COUNTERS_NONE;
    for (uint32_t l = 0; l < r->level_count; l++) q->payload[l] = r->levels[l].payload;

    uint64_t budget = o.table_budget ? o.table_budget : QI_DEFAULT_BUDGET;
    uint64_t entry = 4 + (q->with_index ? 16 : 0);
    /* The table stops at the nodes above the bricks (the accessor's
     * regions): below them a voxel is one or two loads anyway. */
    uint32_t region_part_level = q->part.depth >= 3 ? q->part.depth - 3 : 0;
    uint32_t t = 0;
    while (t < region_part_level && ((uint64_t)8 << (3 * t)) * entry <= budget) t++;
    if (q->part.root == SVDAG_PART_EMPTY_ROOT) t = 0;
    if (t) {
        uint64_t n = (uint64_t)1 << (3 * t);
        q->table_node = svdag_alloc(&a, (size_t)n * 4);
        if (q->with_index) {
            q->table_index = svdag_alloc(&a, (size_t)n * 8);
            q->table_count = svdag_alloc(&a, (size_t)n * 8);
        }
        if (!q->table_node || (q->with_index && (!q->table_index || !q->table_count))) {
            svdag_query_index_destroy(q);
            return SVDAG_ERR_OUT_OF_MEMORY;
        }
        memset(q->table_node, 0xFF, (size_t)n * 4);
        q->table_levels = t;
        q->table_shift = q->part.depth - t;
        q->table_entries = n;
        q->table_bytes = n * entry;
        fill_table(q, 0, q->part.root, 0, q->part.attribute_base, q->part.attribute_count);
    }
    *out_index = q;
    return SVDAG_OK;
}

void svdag_query_index_destroy(svdag_query_index *q) {
    if (!q) return;
    svdag_allocator a = q->allocator;
    svdag_free(&a, q->table_node, (size_t)q->table_entries * 4);
    svdag_free(&a, q->table_index, q->table_index ? (size_t)q->table_entries * 8 : 0);
    svdag_free(&a, q->table_count, q->table_count ? (size_t)q->table_entries * 8 : 0);
    svdag_free(&a, q, sizeof *q);
}

svdag_result svdag_query_index_info(const svdag_query_index *q, uint32_t *out_table_levels,
                                    uint64_t *out_table_bytes) {
    if (!q) return SVDAG_ERR_INVALID_ARGUMENT;
    if (out_table_levels) *out_table_levels = q->table_levels;
    if (out_table_bytes) *out_table_bytes = q->table_bytes;
    return SVDAG_OK;
}

static inline bool qi_in_part(const svdag_query_index *q, uint32_t x, uint32_t y, uint32_t z) {
    return ((x | y | z) >> q->part.depth) == 0;
}

/* Where a walk starts: after the table when there is one, else the root.
 * Returns false when the table says the cell is empty. */
static inline bool qi_start(const svdag_query_index *q, uint32_t x, uint32_t y, uint32_t z,
                            uint32_t *level, uint64_t *node, uint64_t *index, uint64_t *count) {
    if (q->table_levels) {
        uint64_t s = qi_table_slot(q, x, y, z);
        uint32_t n = q->table_node[s];
        if (n == SVDAG_PART_EMPTY_ROOT) return false;
        *node = n;
        *level = q->part.root_level + q->table_levels;
        if (q->with_index) {
            *index = q->table_index[s];
            *count = q->table_count[s];
        }
        return true;
    }
    *node = q->part.root;
    *level = q->part.root_level;
    *index = q->part.attribute_base;
    *count = q->part.attribute_count;
    return q->part.root != SVDAG_PART_EMPTY_ROOT;
}

/* One query, found or not; *out_index gets the attribute index when the
 * index has counters. */
static bool qi_query(const svdag_query_index *q, uint32_t x, uint32_t y, uint32_t z,
                     uint64_t *out_index) {
    if (!q->with_index) out_index = NULL;
    uint32_t l;
    uint64_t node, index = 0, count = 0;
    if (!qi_start(q, x, y, z, &l, &node, &index, &count)) return false;
    for (; l < q->leaf_level; l++) {
        uint32_t mask = qi_word(q, l, node) & 0xFFu;
        uint32_t c = qi_child_digit(x, y, z, q->depth - 1 - l);
        if (!((mask >> c) & 1u)) return false;
        node = qi_step(q, l, node, mask, c, out_index != NULL, &index, &count);
    }
    uint64_t m = qi_leaf(q, node);
    uint32_t b = qi_brick_bit(x, y, z);
    if (!((m >> b) & 1u)) return false;
    if (out_index) *out_index = qi_brick_index(q, m, index, b);
    return true;
}

svdag_result svdag_query_contains(const svdag_query_index *q, uint32_t x, uint32_t y, uint32_t z,
                                  uint8_t *out_found) {
    if (!q || !out_found) return SVDAG_ERR_INVALID_ARGUMENT;
    *out_found = (uint8_t)(qi_in_part(q, x, y, z) && qi_query(q, x, y, z, NULL));
    return SVDAG_OK;
}

svdag_result svdag_query_attribute_index(const svdag_query_index *q, uint32_t x, uint32_t y,
                                         uint32_t z, uint64_t *out_index) {
    if (!q || !out_index) return SVDAG_ERR_INVALID_ARGUMENT;
    if (!q->with_index) return SVDAG_ERR_NO_ATTRIBUTES;
    if (!qi_in_part(q, x, y, z) || !qi_query(q, x, y, z, out_index)) return SVDAG_ERR_NOT_FOUND;
    return SVDAG_OK;
}

/* ---- interleaved batches ------------------------------------------- */

typedef struct qi_lane {
    uint64_t node, index, count;
    uint32_t x, y, z;
    uint32_t slot; /* position in the batch */
} qi_lane;

static inline void qi_prefetch_node(const svdag_query_index *q, uint32_t level, uint64_t node) {
    const uint8_t *p = q->payload[level] + (level == q->leaf_level ? 8 : 4) * node;
    __builtin_prefetch(p);
    /* A node's pointers may run into the next cache line. */
    if (level != q->leaf_level) __builtin_prefetch(p + 32);
}

/* Walks up to QI_LANES queries of the batch together, level by level.
 * Every lane is at the same level at every step (they all start below the
 * table or at the root), so a lane that misses simply drops out. */
static void qi_group(const svdag_query_index *q, const uint32_t *xyz, size_t first, size_t n,
                     uint8_t *out_found, uint64_t *out_index) {
    qi_lane lane[QI_LANES];
    uint32_t live = 0, start_level = q->part.root_level + q->table_levels;
    if (q->table_levels) {
        uint64_t slots[QI_LANES];
        for (size_t i = 0; i < n; i++) {
            const uint32_t *p = xyz + 3 * (first + i);
            slots[i] =
                qi_in_part(q, p[0], p[1], p[2]) ? qi_table_slot(q, p[0], p[1], p[2]) : UINT64_MAX;
            if (slots[i] != UINT64_MAX) __builtin_prefetch(q->table_node + slots[i]);
        }
        for (size_t i = 0; i < n; i++) {
            const uint32_t *p = xyz + 3 * (first + i);
            uint32_t node =
                slots[i] == UINT64_MAX ? SVDAG_PART_EMPTY_ROOT : q->table_node[slots[i]];
            if (node == SVDAG_PART_EMPTY_ROOT) continue;
            qi_lane *ln = &lane[live++];
            ln->node = node;
            ln->x = p[0];
            ln->y = p[1];
            ln->z = p[2];
            ln->slot = (uint32_t)i;
            if (q->with_index && out_index) {
                ln->index = q->table_index[slots[i]];
                ln->count = q->table_count[slots[i]];
            }
            qi_prefetch_node(q, start_level, node);
        }
    } else if (q->part.root != SVDAG_PART_EMPTY_ROOT) {
        for (size_t i = 0; i < n; i++) {
            const uint32_t *p = xyz + 3 * (first + i);
            if (!qi_in_part(q, p[0], p[1], p[2])) continue;
            qi_lane *ln = &lane[live++];
            ln->node = q->part.root;
            ln->index = q->part.attribute_base;
            ln->count = q->part.attribute_count;
            ln->x = p[0];
            ln->y = p[1];
            ln->z = p[2];
            ln->slot = (uint32_t)i;
        }
    }
    bool want_index = q->with_index && out_index;
    bool sibling_counts = want_index && q->counters == SVDAG_COUNTERS_PER_NODE;
    for (uint32_t l = start_level; l < q->leaf_level && live; l++) {
        uint32_t kept = 0, shift = q->depth - 1 - l;
        for (uint32_t k = 0; k < live; k++) {
            qi_lane ln = lane[k];
            uint32_t mask = qi_word(q, l, ln.node) & 0xFFu;
            uint32_t c = qi_child_digit(ln.x, ln.y, ln.z, shift);
            if (!((mask >> c) & 1u)) continue;
            if (sibling_counts) {
                /* The counts of the earlier siblings are read in the second
                 * pass below; fetch their headers now with the child's. */
                uint32_t rank = svdag_popcount32(mask & ((1u << c) - 1u));
                for (uint32_t j = 0; j <= rank; j++)
                    qi_prefetch_node(q, l + 1, qi_word(q, l, ln.node + 1 + j));
                lane[kept++] = ln;
                continue;
            }
            if (want_index)
                ln.node = qi_step(q, l, ln.node, mask, c, true, &ln.index, &ln.count);
            else
                ln.node = qi_word(q, l, ln.node + 1 + svdag_popcount32(mask & ((1u << c) - 1u)));
            qi_prefetch_node(q, l + 1, ln.node);
            lane[kept++] = ln;
        }
        if (sibling_counts) {
            for (uint32_t k = 0; k < kept; k++) {
                qi_lane *ln = &lane[k];
                uint32_t mask = qi_word(q, l, ln->node) & 0xFFu;
                uint32_t c = qi_child_digit(ln->x, ln->y, ln->z, shift);
                ln->node = qi_step(q, l, ln->node, mask, c, true, &ln->index, &ln->count);
            }
        }
        live = kept;
    }
    for (uint32_t k = 0; k < live; k++) {
        qi_lane *ln = &lane[k];
        uint64_t m = qi_leaf(q, ln->node);
        uint32_t b = qi_brick_bit(ln->x, ln->y, ln->z);
        if (!((m >> b) & 1u)) continue;
        if (out_found) out_found[first + ln->slot] = 1;
        if (want_index) out_index[first + ln->slot] = qi_brick_index(q, m, ln->index, b);
    }
}

/* Coherent sets: a run is a stretch of consecutive queries inside one 8^3
 * region (the node above the bricks). Up to QI_LANES run heads walk down
 * to their regions together, level by level, so that the misses of
 * different runs overlap; then each region's brick masks are fetched at
 * once and answer the whole run.
 *
 * Sorted and coherent sets visit neighbouring regions one after another,
 * so a run head shares its upper nodes with the run before it: where the
 * coordinates of the two agree above level l, the node at l is the one the
 * previous run found (or its absence), and no load is made. Only the
 * levels below that deepest shared node are walked, as an accessor does
 * from its cached path, and the table is read only when not even the
 * table's cell is shared. */
typedef struct qi_run {
    size_t first, count;
} qi_run;

/* The walk of one run head: its coordinates, the nodes it found from level
 * l0 (node[l - l0]) down to `reached` (the region level when the region
 * exists, above it when a node on the way lacks the child). */
typedef struct qi_walk {
    bool valid; /* a walk is recorded */
    uint32_t x, y, z;
    int reached; /* deepest level with a node; l0 - 1: none (empty table cell) */
    uint64_t node[SVDAG_MAX_DEPTH];
} qi_walk;

/* Deepest file level whose node contains both points (the region level at
 * most), for points in the same part. */
static inline int qi_common_level(const svdag_query_index *q, uint32_t x, uint32_t y, uint32_t z,
                                  const qi_walk *w) {
    uint32_t diff = (x ^ w->x) | (y ^ w->y) | (z ^ w->z);
    int region_level = (int)q->leaf_level - 1;
    if (!diff) return region_level;
    int common = (int)q->depth - 1 - (31 - __builtin_clz(diff));
    return common < region_level ? common : region_level;
}

/* Index of voxel (x, y, z) in its region's 512-bit mask (the eight brick
 * masks by child digit): the Morton code of its coordinates in the region. */
static inline uint32_t qi_region_bit(uint32_t x, uint32_t y, uint32_t z) {
    static const uint16_t spread[8] = {0, 1, 8, 9, 64, 65, 72, 73};
    return (uint32_t)spread[x & 7u] | (uint32_t)spread[y & 7u] << 1 | (uint32_t)spread[z & 7u] << 2;
}

/* Walks the n (<= QI_LANES) runs to their regions; *prev is the walk of
 * the run before them (not valid before the first group) and gets the
 * last. */
static void qi_region_group(const svdag_query_index *q, const uint32_t *xyz, const qi_run *runs,
                            size_t n, qi_walk *prev, uint8_t *out_found) {
    qi_walk lane[QI_LANES];
    int common[QI_LANES];
    const int l0 = (int)(q->part.root_level + q->table_levels);
    const int region_level = (int)q->leaf_level - 1;
    for (size_t k = 0; k < n; k++) {
        const uint32_t *p = xyz + 3 * runs[k].first;
        const qi_walk *before = k ? &lane[k - 1] : prev;
        lane[k].valid = true;
        lane[k].x = p[0];
        lane[k].y = p[1];
        lane[k].z = p[2];
        common[k] = before->valid ? qi_common_level(q, p[0], p[1], p[2], before) : -1;
        if (common[k] < l0 && q->table_levels)
            __builtin_prefetch(q->table_node + qi_table_slot(q, p[0], p[1], p[2]));
    }
    /* Level l0: shared with the run before, or from the table (or root). */
    for (size_t k = 0; k < n; k++) {
        const qi_walk *before = k ? &lane[k - 1] : prev;
        uint64_t start;
        if (common[k] >= l0) {
            lane[k].reached = before->reached;
            if (before->reached < l0) continue;
            start = before->node[0];
        } else {
            start = q->table_levels
                        ? q->table_node[qi_table_slot(q, lane[k].x, lane[k].y, lane[k].z)]
                        : q->part.root;
            if (start == SVDAG_PART_EMPTY_ROOT) {
                lane[k].reached = l0 - 1;
                continue;
            }
        }
        lane[k].node[0] = start;
        lane[k].reached = l0;
        qi_prefetch_node(q, (uint32_t)l0, start);
    }
    /* One level at a time over all lanes, so that the loads of different
     * lanes are in flight together. A lane whose node at l + 1 is shared
     * with the lane before copies it, or its absence. */
    for (int l = l0; l < region_level; l++) {
        uint32_t shift = q->depth - 1 - (uint32_t)l;
        for (size_t k = 0; k < n; k++) {
            qi_walk *w = &lane[k];
            if (w->reached < l) continue;
            if (common[k] > l) {
                const qi_walk *before = k ? &lane[k - 1] : prev;
                if (before->reached > l) {
                    w->node[l + 1 - l0] = before->node[l + 1 - l0];
                    w->reached = l + 1;
                }
                continue;
            }
            uint64_t node = w->node[l - l0];
            uint32_t mask = qi_word(q, (uint32_t)l, node) & 0xFFu;
            uint32_t c = qi_child_digit(w->x, w->y, w->z, shift);
            if (!((mask >> c) & 1u)) continue;
            uint64_t child =
                qi_word(q, (uint32_t)l, node + 1 + svdag_popcount32(mask & ((1u << c) - 1u)));
            qi_prefetch_node(q, (uint32_t)l + 1, child);
            w->node[l + 1 - l0] = child;
            w->reached = l + 1;
        }
    }
    /* Fetch every region's bricks before reading any of them. */
    const uint8_t *leaves = q->payload[q->leaf_level];
    for (size_t k = 0; k < n; k++) {
        if (lane[k].reached != region_level) continue;
        uint64_t node = lane[k].node[region_level - l0];
        uint32_t mask = qi_word(q, (uint32_t)region_level, node) & 0xFFu;
        if (runs[k].count == 1) {
            /* One query (a neighbour's visit, a random point): its brick. */
            uint32_t c = qi_child_digit(lane[k].x, lane[k].y, lane[k].z, 2);
            if ((mask >> c) & 1u)
                __builtin_prefetch(
                    leaves +
                    8 * (uint64_t)qi_word(q, (uint32_t)region_level,
                                          node + 1 + svdag_popcount32(mask & ((1u << c) - 1u))));
            continue;
        }
        uint32_t count = svdag_popcount32(mask);
        for (uint32_t j = 0; j < count; j++)
            __builtin_prefetch(leaves +
                               8 * (uint64_t)qi_word(q, (uint32_t)region_level, node + 1 + j));
    }
    for (size_t k = 0; k < n; k++) {
        if (lane[k].reached != region_level) continue;
        uint64_t node = lane[k].node[region_level - l0];
        uint32_t mask = qi_word(q, (uint32_t)region_level, node) & 0xFFu;
        if (runs[k].count == 1) {
            uint32_t c = qi_child_digit(lane[k].x, lane[k].y, lane[k].z, 2);
            if (!((mask >> c) & 1u)) continue;
            uint64_t m = qi_leaf(q, qi_word(q, (uint32_t)region_level,
                                            node + 1 + svdag_popcount32(mask & ((1u << c) - 1u))));
            out_found[runs[k].first] =
                (uint8_t)((m >> qi_brick_bit(lane[k].x, lane[k].y, lane[k].z)) & 1u);
            continue;
        }
        uint64_t bricks[8];
        /* Branch-free: an absent child reads the first pointer and is
         * masked to 0. */
        for (uint32_t c = 0; c < 8; c++) {
            uint32_t bit = (mask >> c) & 1u;
            uint32_t rank = svdag_popcount32(mask & ((1u << c) - 1u)) & (0u - bit);
            bricks[c] = qi_leaf(q, qi_word(q, (uint32_t)region_level, node + 1 + rank)) &
                        (0ull - (uint64_t)bit);
        }
        const qi_run *run = &runs[k];
        for (size_t i = run->first; i < run->first + run->count; i++) {
            const uint32_t *p = xyz + 3 * i;
            uint32_t b = qi_region_bit(p[0], p[1], p[2]);
            out_found[i] = (uint8_t)((bricks[b >> 6] >> (b & 63u)) & 1u);
        }
    }
    if (n) {
        /* Only the levels the next group can share need to be kept. */
        qi_walk *last = &lane[n - 1];
        prev->valid = true;
        prev->x = last->x;
        prev->y = last->y;
        prev->z = last->z;
        prev->reached = last->reached;
        for (int l = l0; l <= last->reached; l++) prev->node[l - l0] = last->node[l - l0];
    }
}

#define QI_BLOCK 512

svdag_result svdag_query_contains_batch(const svdag_query_index *q, const uint32_t *xyz,
                                        size_t count, uint8_t *out_found) {
    if (!q || (count && (!xyz || !out_found))) return SVDAG_ERR_INVALID_ARGUMENT;
    if (count) memset(out_found, 0, count);
    /* Parts of depth 2 have no region level: plain lanes. */
    bool regions = q->leaf_level > q->part.root_level && q->part.root != SVDAG_PART_EMPTY_ROOT;
    qi_run runs[QI_BLOCK];
    qi_walk prev;
    prev.valid = false;
    for (size_t b = 0; b < count; b += QI_BLOCK) {
        size_t n = count - b < QI_BLOCK ? count - b : QI_BLOCK, nr = 0;
        if (regions) {
            /* The region as one key (coordinates >> 3, 21 bits each at
             * most); UINT64_MAX after a point outside the part. The open
             * run's count stays in a register: an increment in memory
             * would chain every query to the one before. */
            uint64_t key = UINT64_MAX;
            size_t first = 0, len = 0;
            for (size_t i = b; i < b + n; i++) {
                const uint32_t *p = xyz + 3 * i;
                if (!qi_in_part(q, p[0], p[1], p[2])) {
                    key = UINT64_MAX;
                    continue;
                }
                uint64_t k = (uint64_t)(p[0] >> 3) | (uint64_t)(p[1] >> 3) << 21 |
                             (uint64_t)(p[2] >> 3) << 42;
                if (k == key) {
                    len++;
                    continue;
                }
                if (len) runs[nr++] = (qi_run){first, len};
                key = k;
                first = i;
                len = 1;
            }
            if (len) runs[nr++] = (qi_run){first, len};
        }
        /* Mostly one query per region (random sets): a region costs up to
         * eight brick loads where one brick is enough. */
        if (regions && 4 * nr <= 3 * n) {
            for (size_t k = 0; k < nr; k += QI_LANES)
                qi_region_group(q, xyz, runs + k, nr - k < QI_LANES ? nr - k : QI_LANES, &prev,
                                out_found);
        } else {
            for (size_t i = b; i < b + n; i += QI_LANES)
                qi_group(q, xyz, i, b + n - i < QI_LANES ? b + n - i : QI_LANES, out_found, NULL);
        }
    }
    return SVDAG_OK;
}

svdag_result svdag_query_attribute_index_batch(const svdag_query_index *q, const uint32_t *xyz,
                                               size_t count, uint64_t *out_index) {
    if (!q || (count && (!xyz || !out_index))) return SVDAG_ERR_INVALID_ARGUMENT;
    if (!q->with_index) return SVDAG_ERR_NO_ATTRIBUTES;
    for (size_t i = 0; i < count; i++) out_index[i] = UINT64_MAX;
    for (size_t i = 0; i < count; i += QI_LANES)
        qi_group(q, xyz, i, count - i < QI_LANES ? count - i : QI_LANES, NULL, out_index);
    return SVDAG_OK;
}
