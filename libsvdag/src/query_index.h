/* The query index shared by query_index.c (the direct table of the top
 * levels, interleaved batches) and accessor.c (the cached path). */
#ifndef SVDAG_QUERY_INDEX_H
#define SVDAG_QUERY_INDEX_H

#include "reader_internal.h"

struct svdag_query_index {
    svdag_allocator allocator;
    const svdag_reader *r;
    svdag_part_info part;
    uint32_t part_index;
    uint32_t depth;      /* file depth: child digit at level l is bit depth-1-l */
    uint32_t leaf_level; /* file level of the bricks */
    bool lod, with_index;
    svdag_counter_mode counters;
    /* Payload pointers per file level, copied so a walk reads one array. */
    const uint8_t *payload[SVDAG_MAX_DEPTH];
    /* The direct table resolves the first table_levels part levels in one
     * load: entry morton(x >> s, y >> s, z >> s), s = part depth -
     * table_levels, holds the node (or brick) at part level table_levels,
     * SVDAG_PART_EMPTY_ROOT where that cell is empty, and with counters its
     * attribute index and count. table_levels = 0: no table. */
    uint32_t table_levels;
    uint32_t table_shift;
    uint64_t table_entries;
    uint32_t *table_node;
    uint64_t *table_index;
    uint64_t *table_count;
    uint64_t table_bytes;
};

static inline uint32_t qi_word(const svdag_query_index *q, uint32_t level, uint64_t at) {
    return svdag_load32(q->payload[level] + 4 * at);
}

static inline uint64_t qi_leaf(const svdag_query_index *q, uint64_t at) {
    return svdag_load64(q->payload[q->leaf_level] + 8 * at);
}

static inline uint32_t qi_child_digit(uint32_t x, uint32_t y, uint32_t z, uint32_t shift) {
    return ((x >> shift) & 1u) | ((y >> shift) & 1u) << 1 | ((z >> shift) & 1u) << 2;
}

/* Morton code of up to 21 bits per axis (same interleave as the spec). */
static inline uint64_t spread3(uint32_t v) {
    uint64_t x = v & 0x1FFFFFu;
    x = (x | x << 32) & 0x1F00000000FFFFull;
    x = (x | x << 16) & 0x1F0000FF0000FFull;
    x = (x | x << 8) & 0x100F00F00F00F00Full;
    x = (x | x << 4) & 0x10C30C30C30C30C3ull;
    x = (x | x << 2) & 0x1249249249249249ull;
    return x;
}

static inline uint64_t qi_table_slot(const svdag_query_index *q, uint32_t x, uint32_t y,
                                     uint32_t z) {
    uint32_t s = q->table_shift;
    return spread3(x >> s) | spread3(y >> s) << 1 | spread3(z >> s) << 2;
}

/* Bit of voxel (x, y, z) in its brick mask (spec 7.2). */
static inline uint32_t qi_brick_bit(uint32_t x, uint32_t y, uint32_t z) {
    return (x & 1u) | (y & 1u) << 1 | (z & 1u) << 2 | (x & 2u) << 2 | (y & 2u) << 3 | (z & 2u) << 4;
}

/* Attribute count of the subtree at (level, node) for per-node counters. */
static inline uint64_t qi_subtree_count(const svdag_query_index *q, uint32_t level, uint64_t node) {
    if (level == q->leaf_level)
        return svdag_leaf_attribute_count(qi_leaf(q, node),
                                          q->lod ? SVDAG_ATTRIBUTES_LOD : SVDAG_ATTRIBUTES_LEAF);
    uint32_t c = qi_word(q, level, node) >> 8;
    return c == SVDAG_NODE_COUNTER_ESCAPE ? svdag_overflow_lookup(&q->r->levels[level], node) : c;
}

static inline uint64_t qi_prefix(const svdag_query_index *q, uint32_t level, uint64_t at) {
    uint32_t v = qi_word(q, level, at);
    return v == SVDAG_POINTER_COUNTER_ESCAPE ? svdag_overflow_lookup(&q->r->levels[level], at) : v;
}

/* One step down from node (at file level `level`, attribute index *index
 * and count *count) into child digit c, which the caller found in mask.
 * Returns the child; updates *index and *count when want_index (which
 * needs counters). */
static inline uint64_t qi_step(const svdag_query_index *q, uint32_t level, uint64_t node,
                               uint32_t mask, uint32_t c, bool want_index, uint64_t *index,
                               uint64_t *count) {
    uint32_t rank = svdag_popcount32(mask & ((1u << c) - 1u));
    uint64_t child = qi_word(q, level, node + 1 + rank);
    if (!want_index) return child;
    uint64_t before = 0, child_count;
    if (q->counters == SVDAG_COUNTERS_PER_POINTER) {
        uint32_t n = svdag_popcount32(mask);
        before = qi_prefix(q, level, node + 1 + n + rank);
        uint64_t after =
            rank + 1 < n ? qi_prefix(q, level, node + 2 + n + rank) : *count - (q->lod ? 1 : 0);
        child_count = after - before;
    } else {
        for (uint32_t j = 0; j < rank; j++)
            before += qi_subtree_count(q, level + 1, qi_word(q, level, node + 1 + j));
        child_count = qi_subtree_count(q, level + 1, child);
    }
    *index += before + (q->lod ? 1 : 0);
    *count = child_count;
    return child;
}

/* The voxel's attribute index inside a brick with mask m and index i,
 * for a bit b that is set in m (spec 7.4). */
static inline uint64_t qi_brick_index(const svdag_query_index *q, uint64_t m, uint64_t i,
                                      uint32_t b) {
    uint32_t cell = b >> 3;
    uint64_t below_cell = m & ((1ull << (8 * cell)) - 1);
    if (!q->lod) return i + svdag_popcount64(m & ((1ull << b) - 1));
    uint32_t cells = 0;
    for (uint32_t c = 0; c < cell; c++) cells += ((m >> (8 * c)) & 0xFFu) != 0;
    uint32_t cell_bits = (uint32_t)(m >> (8 * cell)) & 0xFFu;
    return i + 1 + cells + svdag_popcount64(below_cell) + 1 +
           svdag_popcount32(cell_bits & ((1u << (b & 7u)) - 1u));
}

#endif
