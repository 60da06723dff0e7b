/* Streaming construction for voxels that arrive in increasing Morton order
 * (what voxelizers, generators and `svdag extract` produce): each voxel
 * goes into the current brick; a finished brick is interned into the leaf
 * level and handed to the node above it, and a node is interned as soon as
 * a voxel arrives beyond it (Baert et al. 2014 build octrees out of core
 * the same way). Nothing is sorted and no key array is kept: memory is the
 * DAG plus one pending node per level.
 *
 * The levels come out exactly as the sorting path builds them (both intern
 * nodes in Morton order), so a file does not depend on which path built
 * it. The builder streams optimistically: the first voxel out of order (or
 * voxels for an earlier part) turns what was streamed back into keys,
 * by enumerating it, and the sorting path takes over from there. */
#include "builder_internal.h"

bool svdag_stream_possible(const svdag_builder *b) {
    /* LOD attributes are averaged over sorted runs (dag_build.c). */
    return !(b->element_size && b->attribute_mode == SVDAG_ATTRIBUTES_LOD);
}

static uint32_t root_level_of(const svdag_builder *b, const builder_part *p) {
    return b->depth - p->depth;
}

static svdag_result ensure_levels(svdag_builder *b) {
    if (b->levels) return SVDAG_OK;
    b->levels = svdag_calloc(&b->allocator, b->depth - 1, sizeof *b->levels);
    return b->levels ? SVDAG_OK : SVDAG_ERR_OUT_OF_MEMORY;
}

/* Hands a completed subtree (its key at file level l + 1, node ref and
 * count) to the node at file level l; l below the part root makes it the
 * root. A child beyond the pending node completes that node first, which
 * then goes one level up the same way. */
static svdag_result push_child(svdag_builder *b, builder_part *p, int l, uint64_t key, uint32_t ref,
                               uint64_t count) {
    int root_level = (int)root_level_of(b, p);
    for (;;) {
        if (l < root_level) {
            p->root = ref;
            p->attribute_count = count;
            return SVDAG_OK;
        }
        stream_pending *pn = &b->pending[l];
        uint64_t parent = key >> 3;
        if (pn->active && pn->key == parent) {
            pn->mask |= 1u << (key & 7);
            pn->ref[pn->k] = ref;
            pn->count[pn->k++] = count;
            return SVDAG_OK;
        }
        stream_pending done = *pn;
        pn->active = true;
        pn->key = parent;
        pn->mask = 1u << (key & 7);
        pn->k = 1;
        pn->ref[0] = ref;
        pn->count[0] = count;
        if (!done.active) return SVDAG_OK;
        built_level *lv = &b->levels[l];
        uint64_t total;
        svdag_result r =
            svdag_dag_make_node(b, lv, done.mask, done.ref, done.count, done.k, &ref, &total);
        if (r) return r;
        lv->tree_nodes++;
        key = done.key;
        count = total;
        l--;
    }
}

/* Interns the queued bricks in order and hands them up. The leaf lookups
 * are hinted a few bricks ahead; then the parents that the batch completes
 * (every group of siblings but the last, which may continue in the next
 * batch, and the first when it continues a pending node) are hinted before
 * the bricks go up and complete them. */
static svdag_result drain_bricks(svdag_builder *b, builder_part *p) {
    uint32_t n = b->queue_count;
    b->queue_count = 0;
    if (n == 0) return SVDAG_OK;
    uint32_t leaf_level = b->depth - 2;
    built_level *lv = &b->levels[leaf_level];
    enum {
        AHEAD = 8
    };
    uint32_t refs[SVDAG_STREAM_QUEUE];
    uint64_t counts[SVDAG_STREAM_QUEUE];
    for (uint32_t i = 0; i < n && i < AHEAD; i++) svdag_dag_prefetch_leaf(lv, b->queue_mask[i]);
    for (uint32_t i = 0; i < n; i++) {
        if (i + AHEAD < n) svdag_dag_prefetch_leaf(lv, b->queue_mask[i + AHEAD]);
        svdag_result failure;
        refs[i] = svdag_dag_intern_leaf(b, lv, b->queue_mask[i], &failure);
        if (refs[i] == UINT32_MAX) return failure;
        counts[i] = svdag_leaf_attribute_count(b->queue_mask[i], b->attribute_mode);
    }
    lv->tree_nodes += n;
    int parent_level = (int)leaf_level - 1;
    if (parent_level >= (int)root_level_of(b, p)) {
        const stream_pending *pn = &b->pending[parent_level];
        built_level *up = &b->levels[parent_level];
        for (uint32_t i = 0; i < n;) {
            uint64_t parent = b->queue_key[i] >> 3;
            uint32_t e = i, mask = 0;
            while (e < n && (b->queue_key[e] >> 3) == parent) mask |= 1u << (b->queue_key[e++] & 7);
            bool continues = i == 0 && pn->active && pn->key == parent;
            if (e < n && !continues)
                svdag_dag_prefetch_node(b, up, mask, refs + i, counts + i, e - i);
            i = e;
        }
    }
    for (uint32_t i = 0; i < n; i++) {
        svdag_result r = push_child(b, p, parent_level, b->queue_key[i], refs[i], counts[i]);
        if (r) return r;
    }
    return SVDAG_OK;
}

static svdag_result flush_brick(svdag_builder *b, builder_part *p) {
    if (!b->have_brick) return SVDAG_OK;
    b->have_brick = false;
    b->queue_key[b->queue_count] = b->brick_key;
    b->queue_mask[b->queue_count] = b->brick_mask;
    if (++b->queue_count == SVDAG_STREAM_QUEUE) return drain_bricks(b, p);
    return SVDAG_OK;
}

/* Completes the streaming part: the last brick, then every pending node
 * from the bottom up; its root is then known. */
static svdag_result close_part(svdag_builder *b, builder_part *p) {
    p->root = SVDAG_PART_EMPTY_ROOT;
    p->attribute_count = 0;
    svdag_result r = flush_brick(b, p);
    if (!r) r = drain_bricks(b, p);
    int root_level = (int)root_level_of(b, p);
    for (int l = (int)b->depth - 3; l >= root_level && !r; l--) {
        stream_pending *pn = &b->pending[l];
        if (!pn->active) continue;
        pn->active = false;
        uint32_t ref;
        uint64_t total;
        r = svdag_dag_make_node(b, &b->levels[l], pn->mask, pn->ref, pn->count, pn->k, &ref,
                                &total);
        if (r) break;
        b->levels[l].tree_nodes++;
        /* The pending nodes above are this one's ancestors: it only appends. */
        r = push_child(b, p, l - 1, pn->key, ref, total);
    }
    if (!p->streamed) p->attribute_count = 0;
    return r;
}

/* Bit of local coordinates (x & 3, y & 3, z & 3) in a brick mask, indexed
 * by (x & 3) | (y & 3) << 2 | (z & 3) << 4 (spec 7.2). */
static const uint8_t brick_bit[64] = {
    0,  1,  8,  9,  2,  3,  10, 11, 16, 17, 24, 25, 18, 19, 26, 27, 4,  5,  12, 13, 6,  7,
    14, 15, 20, 21, 28, 29, 22, 23, 30, 31, 32, 33, 40, 41, 34, 35, 42, 43, 48, 49, 56, 57,
    50, 51, 58, 59, 36, 37, 44, 45, 38, 39, 46, 47, 52, 53, 60, 61, 54, 55, 62, 63};

svdag_result svdag_stream_add(svdag_builder *b, uint32_t part, const uint32_t *xyz,
                              const uint8_t *attributes, size_t count, size_t *out_taken) {
    *out_taken = 0;
    if (part < b->stream_part) return svdag_stream_fallback(b);
    svdag_result r = ensure_levels(b);
    if (r) return r;
    while (b->stream_part < part) {
        r = close_part(b, &b->parts[b->stream_part]);
        if (r) return r;
        b->stream_part++;
    }
    builder_part *p = &b->parts[part];
    uint32_t es = b->element_size;
    if (es && !svdag_grow(&b->allocator, (void **)&p->attributes, &p->attribute_capacity,
                          (size_t)p->streamed + count, es))
        return SVDAG_ERR_OUT_OF_MEMORY;
    /* The Morton order is checked without encoding every voxel: inside the
     * current brick by the voxel's bit, across bricks by the brick code. */
    uint32_t bx = b->brick_x, by = b->brick_y, bz = b->brick_z, last = b->brick_last_bit;
    uint64_t mask = b->brick_mask, streamed = p->streamed;
    bool have = b->have_brick, in_order = true;
    /* Without a current brick, an x that no coordinate reaches (they are
     * below 2^21) keeps the one-branch same-brick test false. */
    if (!have) bx = UINT32_MAX;
    size_t i = 0;
    for (; i < count; i++) {
        uint32_t x = xyz[3 * i], y = xyz[3 * i + 1], z = xyz[3 * i + 2];
        uint32_t bit = brick_bit[(x & 3u) | (y & 3u) << 2 | (z & 3u) << 4];
        if ((((x >> 2) ^ bx) | ((y >> 2) ^ by) | ((z >> 2) ^ bz)) == 0) {
            if (bit > last) {
                mask |= 1ull << bit;
                last = bit;
                if (es) memcpy(p->attributes + streamed * es, attributes + i * es, es);
                streamed++;
                continue;
            }
            if (bit == last) { /* a duplicate: the last addition wins */
                if (es) memcpy(p->attributes + (streamed - 1) * es, attributes + i * es, es);
                continue;
            }
            in_order = false;
            break;
        }
        uint64_t key = svdag_morton_encode(x >> 2, y >> 2, z >> 2);
        if (have && key < b->brick_key) {
            in_order = false;
            break;
        }
        if (have) {
            b->brick_mask = mask;
            b->have_brick = true;
            r = flush_brick(b, p);
            if (r) break;
        }
        have = true;
        b->brick_key = key;
        bx = x >> 2;
        by = y >> 2;
        bz = z >> 2;
        mask = 1ull << bit;
        last = bit;
        if (es) memcpy(p->attributes + streamed * es, attributes + i * es, es);
        streamed++;
    }
    b->have_brick = have;
    b->brick_mask = mask;
    b->brick_x = bx;
    b->brick_y = by;
    b->brick_z = bz;
    b->brick_last_bit = last;
    p->streamed = streamed;
    if (r) return r;
    *out_taken = i;
    return in_order ? SVDAG_OK : svdag_stream_fallback(b);
}

/* ---- back to keys --------------------------------------------------- */

typedef struct key_writer {
    builder_part *p;
    uint32_t payload_bits, element_size;
    size_t n;
} key_writer;

static void emit(key_writer *w, uint64_t code) {
    uint64_t key = code;
    if (w->payload_bits) {
        const uint8_t *e = w->p->attributes + w->n * w->element_size;
        uint64_t v = 0;
        for (uint32_t k = 0; k < w->element_size; k++) v |= (uint64_t)e[k] << (8 * k);
        key = code << w->payload_bits | v;
    }
    w->p->keys[w->n++] = key;
}

static void emit_brick(key_writer *w, uint64_t brick_key, uint64_t mask) {
    while (mask) {
        uint32_t bit = (uint32_t)__builtin_ctzll(mask);
        mask &= mask - 1;
        emit(w, brick_key << 6 | bit);
    }
}

/* The voxels of a completed subtree in Morton order; recursion depth is
 * bounded by the level count. */
static void emit_subtree(const svdag_builder *b, key_writer *w, uint32_t l, uint32_t ref,
                         uint64_t key) {
    const built_level *lv = &b->levels[l];
    if (l == b->depth - 2) {
        emit_brick(w, key, lv->leaves[ref]);
        return;
    }
    uint32_t mask = lv->words[ref] & 0xFFu, k = 0;
    for (uint32_t c = 0; c < 8; c++)
        if ((mask >> c) & 1u) emit_subtree(b, w, l + 1, lv->words[ref + 1 + k++], key << 3 | c);
}

svdag_result svdag_stream_fallback(svdag_builder *b) {
    if (!b->streaming) return SVDAG_OK;
    const svdag_allocator *a = &b->allocator;
    /* Queued bricks are the current part's, before the current brick. */
    if (b->stream_part < b->part_count) {
        svdag_result r = drain_bricks(b, &b->parts[b->stream_part]);
        if (r) return r;
    }
    for (uint32_t pi = 0; pi <= b->stream_part && pi < b->part_count; pi++) {
        builder_part *p = &b->parts[pi];
        if (!p->streamed) continue;
        if (!svdag_grow(a, (void **)&p->keys, &p->capacity, (size_t)p->streamed, 8))
            return SVDAG_ERR_OUT_OF_MEMORY;
        key_writer w = {p, p->payload_bits, b->element_size, 0};
        uint32_t R = root_level_of(b, p);
        if (pi < b->stream_part) {
            if (p->root != SVDAG_PART_EMPTY_ROOT) emit_subtree(b, &w, R, p->root, 0);
        } else {
            /* Completed children of the pending nodes come before everything
             * deeper, which comes before the current brick. */
            for (uint32_t l = R; l + 2 < b->depth; l++) {
                const stream_pending *pn = &b->pending[l];
                if (!pn->active) continue;
                for (uint32_t j = 0, c = 0; c < 8; c++)
                    if ((pn->mask >> c) & 1u)
                        emit_subtree(b, &w, l + 1, pn->ref[j++], pn->key << 3 | c);
            }
            if (b->have_brick) emit_brick(&w, b->brick_key, b->brick_mask);
        }
        if (w.n != p->streamed) return SVDAG_ERR_COUNTER_MISMATCH; /* internal bug guard */
        p->count = (size_t)p->streamed;
        p->streamed = 0;
        /* Attributes that fit ride in the keys; the others stay, in the
         * keys' order, for the gather after sorting. */
        if (p->payload_bits) {
            svdag_free(a, p->attributes, p->attribute_capacity * b->element_size);
            p->attributes = NULL;
            p->attribute_capacity = 0;
        }
    }
    svdag_built_levels_free(b);
    memset(b->pending, 0, sizeof b->pending);
    b->have_brick = false;
    b->streaming = false;
    return SVDAG_OK;
}

svdag_result svdag_stream_finish(svdag_builder *b) {
    const svdag_allocator *a = &b->allocator;
    svdag_result r = ensure_levels(b);
    for (; !r && b->stream_part < b->part_count; b->stream_part++)
        r = close_part(b, &b->parts[b->stream_part]);
    if (r) return r;
    uint32_t es = b->element_size;
    uint64_t total_attributes = 0, base = 0;
    for (uint32_t pi = 0; pi < b->part_count; pi++)
        total_attributes += b->parts[pi].attribute_count;
    if (es && total_attributes) {
        b->attributes = svdag_alloc(a, (size_t)total_attributes * es);
        if (!b->attributes) return SVDAG_ERR_OUT_OF_MEMORY;
    }
    for (uint32_t pi = 0; pi < b->part_count; pi++) {
        builder_part *p = &b->parts[pi];
        p->voxel_count = p->streamed;
        p->attribute_base = base;
        if (b->counters == SVDAG_COUNTERS_NONE) p->attribute_count = 0;
        /* Leaf attributes are in Morton order already: the stream order. */
        if (es && p->attribute_count)
            memcpy(b->attributes + base * es, p->attributes, (size_t)p->attribute_count * es);
        base += p->attribute_count;
        svdag_free(a, p->attributes, p->attribute_capacity * es);
        p->attributes = NULL;
        p->attribute_capacity = 0;
        svdag_free(a, p->keys, p->capacity * 8);
        p->keys = NULL;
        p->capacity = 0;
    }
    b->attribute_count = base;
    svdag_built_tables_free(b);
    return SVDAG_OK;
}
