/* Point queries, node lookups and voxel enumeration (spec 7.4). The
 * structure was proven on open (pointers land on node starts of the next
 * level, masks are non-empty, overflow entries exist), so the walks below
 * read words without further checks. */
#include "query_walk.h"

svdag_result svdag_walker_init(svdag_walker *w, const svdag_reader *r, uint32_t part,
                               uint32_t need_levels_below_root, bool want_index) {
    if (!r) return SVDAG_ERR_INVALID_ARGUMENT;
    if (!r->parts) return SVDAG_ERR_NOT_AVAILABLE;
    if (part >= r->part_count) return SVDAG_ERR_NOT_FOUND;
    if (want_index && r->counters == SVDAG_COUNTERS_NONE) return SVDAG_ERR_NO_ATTRIBUTES;
    const svdag_part_info *pi = &r->parts[part].info;
    uint32_t last = pi->root_level + need_levels_below_root;
    if (last > r->level_count - 1) last = r->level_count - 1;
    if (last >= r->levels_ready) return SVDAG_ERR_NOT_AVAILABLE;
    w->r = r;
    w->part = pi;
    w->want_index = want_index;
    w->valid = 0;
    return SVDAG_OK;
}

static uint64_t prefix_word(const reader_level *lv, uint64_t at) {
    uint32_t v = level_word(lv, at);
    return v == SVDAG_POINTER_COUNTER_ESCAPE ? svdag_overflow_lookup(lv, at) : v;
}

/* Descends to part level `target` (0 = root, part depth = voxel). Static,
 * so that the batch loops below inline it; svdag_walk is its exported name. */
static void walk(svdag_walker *w, uint32_t x, uint32_t y, uint32_t z, uint32_t target,
                 svdag_walk_result *out) {
    const svdag_reader *r = w->r;
    const svdag_part_info *pi = w->part;
    uint32_t R = pi->root_level, leaf_level = r->level_count - 1;
    bool lod = r->attribute_mode == SVDAG_ATTRIBUTES_LOD;
    memset(out, 0, sizeof *out);
    if (pi->root == SVDAG_PART_EMPTY_ROOT) return;
    uint32_t start = R;
    if (w->valid) {
        uint32_t diff = (x ^ w->px) | (y ^ w->py) | (z ^ w->pz);
        uint32_t l0 = diff ? r->depth - 1 - (31u - (uint32_t)__builtin_clz(diff)) : leaf_level;
        uint32_t deepest = R + w->valid - 1;
        start = l0 < deepest ? l0 : deepest;
        if (start < R) start = R;
        if (start > R + target) start = R + target;
    }
    uint64_t node, index, count;
    if (start == R && !w->valid) {
        node = pi->root;
        index = pi->attribute_base;
        count = pi->attribute_count;
    } else {
        node = w->node[start];
        index = w->index[start];
        count = w->count[start];
    }
    w->px = x;
    w->py = y;
    w->pz = z;
    uint32_t l = start;
    for (; l < leaf_level; l++) {
        w->node[l] = node;
        w->index[l] = index;
        w->count[l] = count;
        w->valid = l - R + 1;
        const reader_level *lv = &r->levels[l];
        uint32_t h = level_word(lv, node);
        uint32_t mask = h & 0xFFu;
        if (l - R == target) {
            out->found = 1;
            out->file_level = l;
            out->node = node;
            out->child_mask = mask;
            out->index = index;
            out->count = count;
            return;
        }
        uint32_t shift = r->depth - 1 - l;
        uint32_t c = ((x >> shift) & 1u) | ((y >> shift) & 1u) << 1 | ((z >> shift) & 1u) << 2;
        if (!((mask >> c) & 1u)) return;
        uint32_t rank = svdag_popcount32(mask & ((1u << c) - 1u));
        uint64_t child = level_word(lv, node + 1 + rank);
        if (w->want_index) {
            uint64_t before = 0, child_count;
            if (r->counters == SVDAG_COUNTERS_PER_POINTER) {
                uint32_t n = svdag_popcount32(mask);
                before = prefix_word(lv, node + 1 + n + rank);
                uint64_t after =
                    rank + 1 < n ? prefix_word(lv, node + 2 + n + rank) : count - (lod ? 1 : 0);
                child_count = after - before;
            } else {
                for (uint32_t j = 0; j < rank; j++)
                    before += svdag_subtree_count(r, l + 1, level_word(lv, node + 1 + j));
                child_count = svdag_subtree_count(r, l + 1, child);
            }
            index += before + (lod ? 1 : 0);
            count = child_count;
        }
        node = child;
    }
    w->node[l] = node;
    w->index[l] = index;
    w->count[l] = count;
    w->valid = l - R + 1;
    uint64_t m = level_leaf(&r->levels[leaf_level], node);
    uint32_t brick_level = leaf_level - R;
    out->file_level = leaf_level;
    out->node = node;
    uint32_t lx = x & 3u, ly = y & 3u, lz = z & 3u;
    uint32_t b = (lx & 1u) | (ly & 1u) << 1 | (lz & 1u) << 2 | (lx >> 1) << 3 | (ly >> 1) << 4 |
                 (lz >> 1) << 5;
    uint32_t cell = b >> 3;
    uint32_t cells = 0;
    for (uint32_t c = 0; c < 8; c++) cells |= ((m >> (8 * c)) & 0xFFu ? 1u : 0u) << c;
    if (target == brick_level) {
        out->found = 1;
        out->child_mask = cells;
        out->index = index;
        out->count = svdag_leaf_attribute_count(m, r->attribute_mode);
        return;
    }
    uint32_t cell_bits = (uint32_t)(m >> (8 * cell)) & 0xFFu;
    if (!cell_bits) return;
    uint64_t below_cell = cell ? m & ((1ull << (8 * cell)) - 1) : 0;
    uint64_t cell_index = lod ? index + 1 + svdag_popcount32(cells & ((1u << cell) - 1u)) +
                                    svdag_popcount64(below_cell)
                              : index + svdag_popcount64(below_cell);
    if (target == brick_level + 1) {
        out->found = 1;
        out->child_mask = cell_bits;
        out->index = cell_index;
        out->count = svdag_popcount32(cell_bits) + (lod ? 1 : 0);
        return;
    }
    uint32_t v = b & 7u;
    if (!((cell_bits >> v) & 1u)) return;
    out->found = 1;
    out->child_mask = 1;
    out->index = cell_index + (lod ? 1 : 0) + svdag_popcount32(cell_bits & ((1u << v) - 1u));
    out->count = 1;
}

void svdag_walk(svdag_walker *w, uint32_t x, uint32_t y, uint32_t z, uint32_t target,
                svdag_walk_result *out) {
    walk(w, x, y, z, target, out);
}

static bool in_part(const svdag_part_info *pi, uint32_t x, uint32_t y, uint32_t z) {
    uint32_t n = 1u << pi->depth;
    return x < n && y < n && z < n;
}

svdag_result svdag_reader_contains(const svdag_reader *r, uint32_t part, uint32_t x, uint32_t y,
                                   uint32_t z, uint8_t *out_found) {
    if (!out_found) return SVDAG_ERR_INVALID_ARGUMENT;
    svdag_walker w;
    svdag_result res = svdag_walker_init(&w, r, part, SVDAG_MAX_DEPTH, false);
    if (res) return res;
    *out_found = 0;
    if (!in_part(w.part, x, y, z)) return SVDAG_OK;
    svdag_walk_result o;
    walk(&w, x, y, z, w.part->depth, &o);
    *out_found = o.found ? 1 : 0;
    return SVDAG_OK;
}

svdag_result svdag_reader_attribute_index(const svdag_reader *r, uint32_t part, uint32_t x,
                                          uint32_t y, uint32_t z, uint64_t *out_index) {
    if (!out_index) return SVDAG_ERR_INVALID_ARGUMENT;
    svdag_walker w;
    svdag_result res = svdag_walker_init(&w, r, part, SVDAG_MAX_DEPTH, true);
    if (res) return res;
    if (!in_part(w.part, x, y, z)) return SVDAG_ERR_NOT_FOUND;
    svdag_walk_result o;
    walk(&w, x, y, z, w.part->depth, &o);
    if (!o.found) return SVDAG_ERR_NOT_FOUND;
    *out_index = o.index;
    return SVDAG_OK;
}

svdag_result svdag_reader_node_at(const svdag_reader *r, uint32_t part, uint32_t x, uint32_t y,
                                  uint32_t z, uint32_t level, svdag_node_ref *out) {
    if (!out || !r) return SVDAG_ERR_INVALID_ARGUMENT;
    svdag_walker w;
    svdag_result res = svdag_walker_init(&w, r, part, level, r->counters != SVDAG_COUNTERS_NONE);
    if (res) return res;
    if (level > w.part->depth) return SVDAG_ERR_INVALID_ARGUMENT;
    /* Coordinates are voxels; the node at `level` contains the voxel. */
    if (!in_part(w.part, x, y, z)) return SVDAG_ERR_NOT_FOUND;
    svdag_walk_result o;
    walk(&w, x, y, z, level, &o);
    if (!o.found) return SVDAG_ERR_NOT_FOUND;
    out->level = level;
    out->file_level = o.file_level;
    out->offset = o.node;
    out->child_mask = o.child_mask;
    out->attribute_index = o.index;
    out->attribute_count = o.count;
    return SVDAG_OK;
}

svdag_result svdag_reader_contains_batch(const svdag_reader *r, uint32_t part, const uint32_t *xyz,
                                         size_t count, uint8_t *out_found) {
    if ((count && (!xyz || !out_found))) return SVDAG_ERR_INVALID_ARGUMENT;
    svdag_walker w;
    svdag_result res = svdag_walker_init(&w, r, part, SVDAG_MAX_DEPTH, false);
    if (res) return res;
    for (size_t i = 0; i < count; i++) {
        uint32_t x = xyz[3 * i], y = xyz[3 * i + 1], z = xyz[3 * i + 2];
        if (!in_part(w.part, x, y, z)) {
            out_found[i] = 0;
            continue;
        }
        svdag_walk_result o;
        walk(&w, x, y, z, w.part->depth, &o);
        out_found[i] = (uint8_t)o.found;
    }
    return SVDAG_OK;
}

svdag_result svdag_reader_attribute_index_batch(const svdag_reader *r, uint32_t part,
                                                const uint32_t *xyz, size_t count,
                                                uint64_t *out_index) {
    if ((count && (!xyz || !out_index))) return SVDAG_ERR_INVALID_ARGUMENT;
    svdag_walker w;
    svdag_result res = svdag_walker_init(&w, r, part, SVDAG_MAX_DEPTH, true);
    if (res) return res;
    for (size_t i = 0; i < count; i++) {
        uint32_t x = xyz[3 * i], y = xyz[3 * i + 1], z = xyz[3 * i + 2];
        out_index[i] = UINT64_MAX;
        if (!in_part(w.part, x, y, z)) continue;
        svdag_walk_result o;
        walk(&w, x, y, z, w.part->depth, &o);
        if (o.found) out_index[i] = o.index;
    }
    return SVDAG_OK;
}

/* ---- enumeration ---------------------------------------------------- */

#define ENUM_BATCH 4096

typedef struct enumerator {
    const svdag_reader *r;
    svdag_voxel_callback callback;
    void *user;
    uint32_t xyz[3 * ENUM_BATCH];
    uint64_t index[ENUM_BATCH];
    size_t n;
    uint64_t next_index; /* running attribute index (both modes) */
    bool with_index, stopped;
} enumerator;

static void flush(enumerator *en) {
    if (en->n && !en->stopped)
        en->stopped =
            en->callback(en->user, en->xyz, en->with_index ? en->index : NULL, en->n) != 0;
    en->n = 0;
}

static void emit_brick(enumerator *en, uint64_t m, uint32_t bx, uint32_t by, uint32_t bz) {
    bool lod = en->r->attribute_mode == SVDAG_ATTRIBUTES_LOD;
    if (lod) en->next_index++; /* the brick itself */
    for (uint32_t cell = 0; cell < 8 && !en->stopped; cell++) {
        uint32_t bits = (uint32_t)(m >> (8 * cell)) & 0xFFu;
        if (!bits) continue;
        if (lod) en->next_index++; /* the cell */
        for (uint32_t v = 0; v < 8; v++) {
            if (!((bits >> v) & 1u)) continue;
            uint32_t b = cell << 3 | v;
            uint32_t lx = (b & 1u) | ((b >> 3) & 1u) << 1;
            uint32_t ly = ((b >> 1) & 1u) | ((b >> 4) & 1u) << 1;
            uint32_t lz = ((b >> 2) & 1u) | ((b >> 5) & 1u) << 1;
            en->xyz[3 * en->n] = bx * 4 + lx;
            en->xyz[3 * en->n + 1] = by * 4 + ly;
            en->xyz[3 * en->n + 2] = bz * 4 + lz;
            en->index[en->n] = en->next_index++;
            if (++en->n == ENUM_BATCH) flush(en);
        }
    }
}

/* Recursion depth is bounded by the level count (at most 20). */
static void enumerate(enumerator *en, uint32_t level, uint64_t node, uint32_t x, uint32_t y,
                      uint32_t z) {
    const svdag_reader *r = en->r;
    if (en->stopped) return;
    if (level + 1 == r->level_count) {
        emit_brick(en, level_leaf(&r->levels[level], node), x, y, z);
        return;
    }
    if (r->attribute_mode == SVDAG_ATTRIBUTES_LOD) en->next_index++;
    const reader_level *lv = &r->levels[level];
    uint32_t mask = level_word(lv, node) & 0xFFu;
    uint32_t k = 0;
    for (uint32_t c = 0; c < 8 && !en->stopped; c++) {
        if (!((mask >> c) & 1u)) continue;
        enumerate(en, level + 1, level_word(lv, node + 1 + k), x * 2 + (c & 1u),
                  y * 2 + ((c >> 1) & 1u), z * 2 + ((c >> 2) & 1u));
        k++;
    }
}

svdag_result svdag_reader_foreach_voxel(const svdag_reader *r, uint32_t part,
                                        svdag_voxel_callback callback, void *user) {
    if (!callback) return SVDAG_ERR_INVALID_ARGUMENT;
    svdag_walker w;
    svdag_result res = svdag_walker_init(&w, r, part, SVDAG_MAX_DEPTH, false);
    if (res) return res;
    enumerator *en = svdag_alloc(&r->allocator, sizeof *en);
    if (!en) return SVDAG_ERR_OUT_OF_MEMORY;
    en->r = r;
    en->callback = callback;
    en->user = user;
    en->n = 0;
    en->next_index = w.part->attribute_base;
    en->with_index = r->counters != SVDAG_COUNTERS_NONE;
    en->stopped = false;
    if (w.part->root != SVDAG_PART_EMPTY_ROOT)
        enumerate(en, w.part->root_level, w.part->root, 0, 0, 0);
    flush(en);
    svdag_free(&r->allocator, en, sizeof *en);
    return SVDAG_OK;
}

/* ---- re-validation -------------------------------------------------- */

static svdag_result validate_checked(const svdag_reader *r, svdag_error *out_error);

svdag_result svdag_reader_validate(const svdag_reader *r, svdag_error *out_error) {
    svdag_error_reset(out_error);
    return svdag_error_finish(out_error, validate_checked(r, out_error));
}

static svdag_result validate_checked(const svdag_reader *r, svdag_error *out_error) {
    if (!r) return SVDAG_ERR_INVALID_ARGUMENT;
    if (!r->complete)
        return svdag_fail(out_error, SVDAG_ERR_NOT_AVAILABLE, "STRM-003", r->received,
                          "the file has not fully arrived");
    /* Stored bytes the reader still sees: the caller's (a memory or mapped
     * reader), or its own copy of an uncompressed or not yet decoded
     * section; the decoded-only ones were verified before decoding. */
    for (uint32_t i = 0; i < r->section_count; i++) {
        const reader_section *rs = &r->sections[i];
        const svdag_section_info *s = &rs->info;
        /* A lazy decode on another thread frees a zstd section's stored
         * copy once it has the decoded bytes: hash under its lock. */
        pthread_mutex_lock(&((svdag_reader *)r)->lazy_lock);
        const uint8_t *stored = r->base                                    ? r->base + s->offset
                                : rs->stored                               ? rs->stored
                                : s->codec == SVDAG_CODEC_NONE && rs->data ? rs->data
                                                                           : NULL;
        bool mismatch = stored && svdag_xxh64(stored, (size_t)s->stored_length) != s->checksum;
        pthread_mutex_unlock(&((svdag_reader *)r)->lazy_lock);
        if (mismatch)
            return svdag_fail(out_error, SVDAG_ERR_CHECKSUM, "DIR-005", s->offset,
                              "section %u (%s) checksum mismatch", i, s->type_name);
    }
    svdag_result decoded = svdag_sections_ensure_all(r, out_error);
    if (decoded) return decoded;
    /* The counter pass only reads; the cast drops const for its signature. */
    return svdag_check_counters((svdag_reader *)r, out_error);
}
