/* Occupancy coding (spec 7.5): the tree walk and its contexts, and the
 * binary range coder (LZMA's, with 12-bit probabilities).
 *
 * Why the tree and not the DAG: the DAG's sharing pays off for random
 * access in memory, but its pointers are costly to code, while octree
 * occupancy with spatial contexts codes surfaces in about one bit per
 * voxel (as point-cloud geometry codecs do). The reader rebuilds the DAG.
 *
 * The context of child c of a node (its child position p one level down)
 * is what is already known around p: whether p - x, p - y and p - z are
 * occupied (all three precede p in Morton order, so they are decoded: in
 * this node's earlier bits or in earlier nodes of the level), whether the
 * cells of this level containing p + x, p + y and p + z exist (the level is
 * complete), how many children of this node are set so far, c itself, and
 * how far the level is from the voxels. Neighbours are found without any
 * search: a node's face neighbours are its siblings or children of its
 * parent's face neighbours, so they are carried down level by level. */
#include "occupancy.h"
#include <pthread.h>

void occ_tree_init(occ_tree *t, const svdag_allocator *a, uint32_t depth, uint32_t part_count,
                   const occ_part *parts) {
    memset(t, 0, sizeof *t);
    t->a = a;
    t->depth = depth;
    t->part_count = part_count;
    t->parts = parts;
    t->nb_level = UINT32_MAX;
}

void occ_tree_free(occ_tree *t) {
    for (uint32_t l = 0; l < SVDAG_MAX_DEPTH; l++) {
        svdag_free(t->a, t->mask[l], (size_t)t->count[l]);
        if (t->part_first[l]) svdag_free(t->a, t->part_first[l], (size_t)t->part_count * 8);
        if (t->part_nodes[l]) svdag_free(t->a, t->part_nodes[l], (size_t)t->part_count * 8);
        if (t->first_child[l])
            svdag_free(t->a, t->first_child[l], (size_t)(t->count[l] ? t->count[l] : 1) * 4);
    }
    svdag_free(t->a, t->nb, (size_t)t->nb_count * 24);
    memset(t, 0, sizeof *t);
}

static inline uint32_t rank8(uint32_t m, uint32_t c) {
    return svdag_popcount32(m & ((1u << c) - 1u));
}

svdag_result occ_layout(occ_tree *t, uint32_t L, uint64_t max_nodes) {
    const svdag_allocator *a = t->a;
    if (L >= t->depth || L != t->laid_out || (L > 0 && t->nb_level != L - 1))
        return SVDAG_ERR_INVALID_ARGUMENT;
    t->part_first[L] = svdag_alloc(a, (size_t)t->part_count * 8);
    t->part_nodes[L] = svdag_alloc(a, (size_t)t->part_count * 8);
    if (!t->part_first[L] || !t->part_nodes[L]) return SVDAG_ERR_OUT_OF_MEMORY;
    const uint8_t *up = L ? t->mask[L - 1] : NULL;
    uint32_t *fc = NULL;
    if (L > 0) {
        fc = t->first_child[L - 1] =
            svdag_alloc(a, (size_t)(t->count[L - 1] ? t->count[L - 1] : 1) * 4);
        if (!fc) return SVDAG_ERR_OUT_OF_MEMORY;
        t->memory += t->count[L - 1] * 4;
    }
    uint64_t n = 0;
    for (uint32_t p = 0; p < t->part_count; p++) {
        uint32_t R = t->parts[p].root_level;
        uint64_t nodes = 0;
        t->part_first[L][p] = n;
        if (t->parts[p].nonempty && R == L) {
            nodes = 1;
        } else if (t->parts[p].nonempty && R < L) {
            uint64_t first = t->part_first[L - 1][p], end = first + t->part_nodes[L - 1][p];
            for (uint64_t i = first; i < end; i++) {
                /* n + nodes stays below 2^32 - 1 here (checked after each node). */
                fc[i] = (uint32_t)(n + nodes);
                nodes += svdag_popcount32(up[i]);
                if (n + nodes >= OCC_NONE || n + nodes > max_nodes) return SVDAG_ERR_LIMIT_EXCEEDED;
            }
        }
        t->part_nodes[L][p] = nodes;
        n += nodes;
        if (n >= OCC_NONE || n > max_nodes) return SVDAG_ERR_LIMIT_EXCEEDED;
    }
    t->count[L] = n;
    if (!t->mask[L]) {
        t->mask[L] = svdag_calloc(a, n ? (size_t)n : 1, 1);
        if (!t->mask[L]) return SVDAG_ERR_OUT_OF_MEMORY;
        if (!n) { /* keep the size bookkeeping exact for free */
            svdag_free(a, t->mask[L], 1);
            t->mask[L] = NULL;
        }
    }
    t->memory += n;
    /* Neighbours of the new level from those of the level above. */
    uint32_t *nb = svdag_alloc(a, (size_t)(n ? n : 1) * 24);
    if (!nb) return SVDAG_ERR_OUT_OF_MEMORY;
    for (uint64_t q = 0; q < 6 * n; q++) nb[q] = OCC_NONE;
    const uint32_t *old = t->nb;
    for (uint32_t p = 0; p < t->part_count && L > 0; p++) {
        if (!t->parts[p].nonempty || t->parts[p].root_level >= L) continue;
        uint64_t first = t->part_first[L - 1][p], end = first + t->part_nodes[L - 1][p];
        for (uint64_t i = first; i < end; i++) {
            uint32_t m = up[i], q0 = fc[i], k = 0;
            const uint32_t *on = old + 6 * i;
            for (uint32_t c = 0; c < 8; c++) {
                if (!((m >> c) & 1u)) continue;
                uint32_t *qn = nb + 6 * (uint64_t)(q0 + k++);
                for (uint32_t axis = 0; axis < 3; axis++) {
                    uint32_t bit = 1u << axis;
                    /* The neighbour on the side where c has its bit clear is
                     * a sibling; on the other side it is a child of the
                     * parent's neighbour there. */
                    uint32_t inside = c ^ bit;
                    uint32_t sib = (m >> inside) & 1u ? q0 + rank8(m, inside) : OCC_NONE;
                    uint32_t M = on[2 * axis + ((c & bit) ? 1 : 0)], across = OCC_NONE;
                    if (M != OCC_NONE && (up[M] >> inside) & 1u)
                        across = fc[M] + rank8(up[M], inside);
                    qn[2 * axis] = (c & bit) ? sib : across;
                    qn[2 * axis + 1] = (c & bit) ? across : sib;
                }
            }
        }
    }
    svdag_free(a, t->nb, (size_t)t->nb_count * 24);
    t->nb = nb;
    t->nb_count = n ? n : 1;
    t->nb_level = L;
    t->laid_out = L + 1;
    return SVDAG_OK;
}

static inline uint32_t level_class(const occ_tree *t, uint32_t L) {
    uint32_t up = t->depth - 1 - L;
    return up > 3 ? 3 : up;
}

/* The context of child c of node i on level L (spec 7.5.3) is the bit
 * field lc << 11 | c << 8 | A << 5 | B << 2 | n. The parts that do not
 * depend on the node's own bits (A from the neighbours across, B) are
 * computed once per node into node_ctx[c]; the rest comes from
 * partial_ctx[c][bits so far]. */
static uint8_t partial_ctx[8][128];
static pthread_once_t partial_ctx_once = PTHREAD_ONCE_INIT;

static void partial_ctx_fill(void) {
    for (uint32_t c = 0; c < 8; c++)
        for (uint32_t partial = 0; partial < 128; partial++) {
            uint32_t A = 0, set = svdag_popcount32(partial & ((1u << c) - 1u));
            for (uint32_t axis = 0; axis < 3; axis++) {
                uint32_t bit = 1u << axis;
                if (c & bit) A |= ((partial >> (c ^ bit)) & 1u) << axis;
            }
            partial_ctx[c][partial] = (uint8_t)(A << 5 | (set > 3 ? 3 : set));
        }
}

/* Readers and writers of coded geometry may start on several threads at
 * once: a plain flag would let one see the flag before the table. */
static void partial_ctx_init(void) { pthread_once(&partial_ctx_once, partial_ctx_fill); }

static inline void node_contexts(const occ_tree *t, const uint8_t *mk, uint64_t i, uint32_t lc,
                                 uint32_t out[8]) {
    const uint32_t *nb = t->nb + 6 * i;
    uint32_t across[3], plus[3];
    for (uint32_t axis = 0; axis < 3; axis++) {
        uint32_t M = nb[2 * axis];
        across[axis] = M != OCC_NONE ? mk[M] : 0;
        plus[axis] = nb[2 * axis + 1] != OCC_NONE;
    }
    for (uint32_t c = 0; c < 8; c++) {
        uint32_t A = 0, B = 0;
        for (uint32_t axis = 0; axis < 3; axis++) {
            uint32_t bit = 1u << axis;
            if (c & bit) {
                B |= plus[axis] << axis;
            } else {
                A |= ((across[axis] >> (c | bit)) & 1u) << axis;
                B |= bit;
            }
        }
        out[c] = lc << 11 | c << 8 | A << 5 | B << 2;
    }
}

/* ---- range coder ---------------------------------------------------- */

typedef struct rc_encoder {
    const svdag_allocator *a;
    uint8_t *out;
    size_t size, capacity;
    uint64_t low;
    uint32_t range;
    uint8_t cache;
    uint64_t cache_size;
    bool failed;
} rc_encoder;

static void rc_put(rc_encoder *e, uint8_t byte) {
    if (e->size == e->capacity &&
        !svdag_grow(e->a, (void **)&e->out, &e->capacity, e->size + 1, 1)) {
        e->failed = true;
        return;
    }
    e->out[e->size++] = byte;
}

static void rc_shift_low(rc_encoder *e) {
    if ((uint32_t)e->low < 0xFF000000u || (e->low >> 32) != 0) {
        uint8_t carry = (uint8_t)(e->low >> 32);
        uint8_t temp = e->cache;
        do {
            rc_put(e, (uint8_t)(temp + carry));
            temp = 0xFF;
        } while (--e->cache_size != 0);
        e->cache = (uint8_t)(e->low >> 24);
    }
    e->cache_size++;
    e->low = (e->low & 0x00FFFFFFu) << 8;
}

static inline void rc_encode(rc_encoder *e, uint16_t *p, uint32_t bit) {
    uint32_t bound = (e->range >> OCC_PROB_BITS) * *p;
    if (!bit) {
        e->range = bound;
        *p = (uint16_t)(*p + (((1u << OCC_PROB_BITS) - *p) >> OCC_ADAPT_SHIFT));
    } else {
        e->low += bound;
        e->range -= bound;
        *p = (uint16_t)(*p - (*p >> OCC_ADAPT_SHIFT));
    }
    while (e->range < (1u << 24)) {
        e->range <<= 8;
        rc_shift_low(e);
    }
}

typedef struct rc_decoder {
    const uint8_t *in, *end;
    uint32_t range, code;
    bool overrun;
} rc_decoder;

static inline uint8_t rc_next(rc_decoder *d) {
    if (d->in == d->end) {
        d->overrun = true;
        return 0;
    }
    return *d->in++;
}

static inline uint32_t rc_decode(rc_decoder *d, uint16_t *p) {
    /* Branch-free: the decisions are data, a branch on them mispredicts. */
    uint32_t prob = *p;
    uint32_t bound = (d->range >> OCC_PROB_BITS) * prob;
    uint32_t bit = d->code >= bound;
    uint32_t m = 0u - bit;
    d->code -= bound & m;
    d->range = (bound & ~m) | ((d->range - bound) & m);
    uint32_t up = prob + (((1u << OCC_PROB_BITS) - prob) >> OCC_ADAPT_SHIFT);
    uint32_t down = prob - (prob >> OCC_ADAPT_SHIFT);
    *p = (uint16_t)((up & ~m) | (down & m));
    /* With 12-bit probabilities the range can fall below 2^16: two bytes. */
    while (d->range < (1u << 24)) {
        d->range <<= 8;
        d->code = d->code << 8 | rc_next(d);
    }
    return bit;
}

/* ---- levels ----------------------------------------------------------- */

/* [OCC-020] LZMA's range encoder with the decoder's probability updates. */
svdag_result occ_encode_level(occ_tree *t, uint32_t L, uint8_t **out, size_t *out_size) {
    if (L + 1 != t->laid_out) return SVDAG_ERR_INVALID_ARGUMENT;
    uint16_t *prob = svdag_alloc(t->a, OCC_CONTEXTS * sizeof *prob);
    if (!prob) return SVDAG_ERR_OUT_OF_MEMORY;
    for (uint32_t k = 0; k < OCC_CONTEXTS; k++) prob[k] = OCC_PROB_INIT;
    rc_encoder e = {t->a, NULL, 0, 0, 0, 0xFFFFFFFFu, 0, 1, false};
    const uint8_t *mk = t->mask[L];
    uint32_t lc = level_class(t, L), ctx[8];
    partial_ctx_init();
    for (uint64_t i = 0; i < t->count[L]; i++) {
        uint32_t m = mk[i], partial = 0;
        node_contexts(t, mk, i, lc, ctx);
        for (uint32_t c = 0; c < 8; c++) {
            if (c == 7 && !partial) break; /* a mask is never 0: bit 7 is implied */
            uint32_t bit = (m >> c) & 1u;
            rc_encode(&e, &prob[ctx[c] | partial_ctx[c][partial]], bit);
            partial |= bit << c;
        }
    }
    for (int k = 0; k < 5; k++) rc_shift_low(&e);
    svdag_free(t->a, prob, OCC_CONTEXTS * sizeof *prob);
    if (e.failed) {
        svdag_free(t->a, e.out, e.capacity);
        return SVDAG_ERR_OUT_OF_MEMORY;
    }
    /* Hand back an exactly sized buffer so the caller frees what it got. */
    uint8_t *exact = svdag_alloc(t->a, e.size);
    if (!exact) {
        svdag_free(t->a, e.out, e.capacity);
        return SVDAG_ERR_OUT_OF_MEMORY;
    }
    memcpy(exact, e.out, e.size);
    svdag_free(t->a, e.out, e.capacity);
    *out = exact;
    *out_size = e.size;
    return SVDAG_OK;
}

svdag_result occ_decode_level(occ_tree *t, uint32_t L, const uint8_t *coded, size_t size) {
    if (L + 1 != t->laid_out) return SVDAG_ERR_INVALID_ARGUMENT;
    /* [OCC-012] the encoder's first byte is always 0 (its carry cache). */
    if (size < 5 || coded[0] != 0) return SVDAG_ERR_CODEC;
    rc_decoder d = {coded + 1, coded + size, 0xFFFFFFFFu, 0, false};
    for (int k = 0; k < 4; k++) d.code = d.code << 8 | rc_next(&d);
    uint16_t *prob = svdag_alloc(t->a, OCC_CONTEXTS * sizeof *prob);
    if (!prob) return SVDAG_ERR_OUT_OF_MEMORY;
    for (uint32_t k = 0; k < OCC_CONTEXTS; k++) prob[k] = OCC_PROB_INIT;
    uint8_t *mk = t->mask[L];
    uint32_t lc = level_class(t, L), ctx[8];
    partial_ctx_init();
    for (uint64_t i = 0; i < t->count[L] && !d.overrun; i++) {
        uint32_t partial = 0;
        node_contexts(t, mk, i, lc, ctx);
        for (uint32_t c = 0; c < 7; c++)
            partial |= rc_decode(&d, &prob[ctx[c] | partial_ctx[c][partial]]) << c;
        if (!partial)
            partial = 0x80;
        else
            partial |= rc_decode(&d, &prob[ctx[7] | partial_ctx[7][partial]]) << 7;
        mk[i] = (uint8_t)partial;
    }
    svdag_free(t->a, prob, OCC_CONTEXTS * sizeof *prob);
    return d.overrun ? SVDAG_ERR_CODEC : SVDAG_OK;
}
