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
    t->laid_out = L + 1;
    return SVDAG_OK;
}

static inline uint32_t level_class(const occ_tree *t, uint32_t L) {
    uint32_t up = t->depth - 1 - L;
    return up > 3 ? 3 : up;
}

/* The context of child c of node i on level L (spec 7.5.3) is the bit
 * field lc << 11 | c << 8 | A << 5 | B << 2 | n. The parts that do not
 * depend on the node's own bits (A from the neighbours across, B) come
 * from tables indexed by the neighbours' masks, byte c of one word per
 * node; the rest comes from partial_ctx[c][bits so far]. */
static uint8_t partial_ctx[8][128];
static uint64_t across_ctx[3][256]; /* byte c: A's bit from axis `axis` */
static uint64_t plus_ctx[8];        /* byte c: B from the +x, +y, +z cells */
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
    for (uint32_t axis = 0; axis < 3; axis++) {
        uint32_t bit = 1u << axis;
        for (uint32_t m = 0; m < 256; m++) {
            uint64_t w = 0;
            for (uint32_t c = 0; c < 8; c++)
                if (!(c & bit)) w |= (uint64_t)(((m >> (c | bit)) & 1u) << axis << 5) << (8 * c);
            across_ctx[axis][m] = w;
        }
    }
    for (uint32_t plus = 0; plus < 8; plus++) {
        uint64_t w = 0;
        for (uint32_t c = 0; c < 8; c++) {
            uint32_t B = 0;
            for (uint32_t axis = 0; axis < 3; axis++) {
                uint32_t bit = 1u << axis;
                B |= (c & bit) ? ((plus >> axis) & 1u) << axis : bit;
            }
            w |= (uint64_t)(B << 2) << (8 * c);
        }
        plus_ctx[plus] = w;
    }
}

/* Readers and writers of coded geometry may start on several threads at
 * once: a plain flag would let one see the flag before the tables. */
static void partial_ctx_init(void) { pthread_once(&partial_ctx_once, partial_ctx_fill); }

/* What a node's children need of their parent's face neighbour in each
 * direction: its child mask (0 when there is none) and first child. */
typedef struct occ_side {
    uint32_t mask, first;
} occ_side;

static inline void parent_sides(const uint8_t *up, const uint32_t *fc, const uint32_t *on,
                                occ_side side[6]) {
    for (uint32_t k = 0; k < 6; k++) {
        uint32_t M = on[k];
        side[k].mask = M != OCC_NONE ? up[M] : 0;
        side[k].first = M != OCC_NONE ? fc[M] : 0;
    }
}

/* The face neighbours of child c of a node (mask m, its children from q0,
 * its neighbours' sides): on the side where c has an axis bit clear the
 * neighbour is a sibling; on the other side it is a child of the parent's
 * neighbour there. */
static inline void child_neighbours(const occ_side side[6], uint32_t m, uint32_t q0, uint32_t c,
                                    uint32_t out[6]) {
    for (uint32_t axis = 0; axis < 3; axis++) {
        uint32_t bit = 1u << axis;
        uint32_t inside = c ^ bit;
        uint32_t sib = (m >> inside) & 1u ? q0 + rank8(m, inside) : OCC_NONE;
        const occ_side *S = &side[2 * axis + ((c & bit) ? 1 : 0)];
        uint32_t across = (S->mask >> inside) & 1u ? S->first + rank8(S->mask, inside) : OCC_NONE;
        out[2 * axis] = (c & bit) ? sib : across;
        out[2 * axis + 1] = (c & bit) ? across : sib;
    }
}

/* A << 5 | B << 2 of every child of a node with neighbours nb, byte c
 * for child c. */
static inline uint64_t node_contexts(const uint8_t *mk, const uint32_t nb[6]) {
    uint64_t w = 0;
    uint32_t plus = 0;
    for (uint32_t axis = 0; axis < 3; axis++) {
        uint32_t M = nb[2 * axis];
        w |= across_ctx[axis][M != OCC_NONE ? mk[M] : 0];
        plus |= (uint32_t)(nb[2 * axis + 1] != OCC_NONE) << axis;
    }
    return w | plus_ctx[plus];
}

/* node_contexts of child c without its neighbours' indices (what the
 * last level needs): the -x, -y, -z neighbours' masks and whether the +x,
 * +y, +z cells exist. */
static inline uint64_t child_contexts(const uint8_t *mk, const occ_side side[6], uint32_t m,
                                      uint32_t q0, uint32_t c) {
    uint64_t w = 0;
    uint32_t plus = 0;
    for (uint32_t axis = 0; axis < 3; axis++) {
        uint32_t bit = 1u << axis;
        uint32_t inside = c ^ bit, across;
        if (c & bit) {
            across = (m >> inside) & 1u ? mk[q0 + rank8(m, inside)] : 0;
            plus |= ((side[2 * axis + 1].mask >> inside) & 1u) << axis;
        } else {
            const occ_side *S = &side[2 * axis];
            across = (S->mask >> inside) & 1u ? mk[S->first + rank8(S->mask, inside)] : 0;
            plus |= ((m >> inside) & 1u) << axis;
        }
        w |= across_ctx[axis][across];
    }
    return w | plus_ctx[plus];
}

/* The context of decision c of a node: lc << 11 | c << 8 from the level
 * class and the child, then the node's byte and the bits so far. */
static inline uint32_t context(uint32_t lc, uint64_t w, uint32_t c, uint32_t partial) {
    return lc << 11 | c << 8 | (uint32_t)(w >> (8 * c) & 0xFFu) | partial_ctx[c][partial];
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

/* One decision with probability *p (held by the caller, which stores it
 * back), so that the caller can load the next decision's candidates while
 * this one is decoded. */
static inline uint32_t rc_decode(rc_decoder *d, uint32_t *p) {
    /* Branch-free: the decisions are data, a branch on them mispredicts. */
    uint32_t prob = *p;
    uint32_t bound = (d->range >> OCC_PROB_BITS) * prob;
    uint32_t bit = d->code >= bound;
    uint32_t m = 0u - bit;
    d->code -= bound & m;
    d->range = (bound & ~m) | ((d->range - bound) & m);
    uint32_t up = prob + (((1u << OCC_PROB_BITS) - prob) >> OCC_ADAPT_SHIFT);
    uint32_t down = prob - (prob >> OCC_ADAPT_SHIFT);
    *p = (up & ~m) | (down & m);
    /* With 12-bit probabilities the range can fall below 2^16: two bytes. */
    while (d->range < (1u << 24)) {
        d->range <<= 8;
        d->code = d->code << 8 | rc_next(d);
    }
    return bit;
}

/* ---- levels ----------------------------------------------------------- */

typedef struct occ_coder {
    rc_encoder *e; /* exactly one of e and d */
    rc_decoder *d;
    uint16_t *prob;
} occ_coder;

static inline void encode_node(const occ_coder *k, uint32_t lc, uint64_t w, uint32_t m) {
    uint32_t partial = 0;
    for (uint32_t c = 0; c < 8; c++) {
        if (c == 7 && !partial) break; /* a mask is never 0: bit 7 is implied */
        uint32_t bit = (m >> c) & 1u;
        rc_encode(k->e, &k->prob[context(lc, w, c, partial)], bit);
        partial |= bit << c;
    }
}

/* The decoder's time is the chain from one decision to the next; the
 * probability of decision c + 1 depends on bit c only through two
 * candidates, so both are loaded before bit c is known (they are other
 * contexts than c's: the child index is part of the context). */
static inline uint32_t decode_node(const occ_coder *k, uint32_t lc, uint64_t w) {
    uint16_t *prob = k->prob;
    /* The coder's state in locals: the caller's byte stores (the masks)
     * could alias it, which would keep it in memory. */
    rc_decoder d = *k->d;
    uint32_t partial = 0;
    uint32_t at = context(lc, w, 0, 0);
    uint32_t pv = prob[at];
    /* Unrolled: c is then a constant in every context. */
#pragma GCC unroll 7
    for (uint32_t c = 0; c < 7; c++) {
        uint32_t a0 = context(lc, w, c + 1, partial);
        uint32_t a1 = context(lc, w, c + 1, partial | 1u << c);
        uint32_t p0 = prob[a0], p1 = prob[a1];
        uint32_t bit = rc_decode(&d, &pv);
        prob[at] = (uint16_t)pv;
        uint32_t sel = 0u - bit;
        partial |= bit << c;
        at = a0 ^ ((a0 ^ a1) & sel);
        pv = p0 ^ ((p0 ^ p1) & sel);
    }
    if (!partial) {
        partial = 0x80; /* bit 7 implied */
    } else {
        partial |= rc_decode(&d, &pv) << 7;
        prob[at] = (uint16_t)pv;
    }
    *k->d = d;
    return partial;
}

/* Codes level L node by node in order (part by part, each part's nodes
 * parent by parent), finding each node's neighbours from its parent's
 * (kept from the level above) as it goes, and keeping them for the next
 * level unless L is the last: the largest level never holds its
 * neighbours (24 bytes a node). Inlined into the encoder and the decoder,
 * so that the two walk the same contexts. */
static inline __attribute__((always_inline)) svdag_result code_level(occ_tree *t, uint32_t L,
                                                                     const occ_coder *k) {
    static const uint32_t no_neighbours[6] = {OCC_NONE, OCC_NONE, OCC_NONE,
                                              OCC_NONE, OCC_NONE, OCC_NONE};
    bool keep = L + 1 < t->depth;
    uint64_t n = t->count[L];
    uint32_t *next = NULL;
    if (keep) {
        next = svdag_alloc(t->a, (size_t)(n ? n : 1) * 24);
        if (!next) return SVDAG_ERR_OUT_OF_MEMORY;
    }
    const uint8_t *up = L ? t->mask[L - 1] : NULL;
    const uint32_t *fc = L ? t->first_child[L - 1] : NULL;
    const uint32_t *old = t->nb;
    uint8_t *mk = t->mask[L];
    uint32_t lc = level_class(t, L);
    for (uint32_t p = 0; p < t->part_count; p++) {
        uint32_t R = t->parts[p].root_level;
        if (!t->parts[p].nonempty || R > L) continue;
        if (R == L) { /* the part's root: no neighbours */
            uint64_t q = t->part_first[L][p];
            uint64_t w = node_contexts(mk, no_neighbours);
            if (k->d)
                mk[q] = (uint8_t)decode_node(k, lc, w);
            else
                encode_node(k, lc, w, mk[q]);
            if (keep) memcpy(next + 6 * q, no_neighbours, 24);
            continue;
        }
        uint64_t first = t->part_first[L - 1][p], end = first + t->part_nodes[L - 1][p];
        for (uint64_t i = first; i < end; i++) {
            if (k->d && k->d->overrun) break;
            uint32_t m = up[i], q0 = fc[i];
            occ_side side[6];
            parent_sides(up, fc, old + 6 * i, side);
            for (uint32_t bits = m; bits; bits &= bits - 1) {
                uint32_t c = (uint32_t)__builtin_ctz(bits);
                uint32_t q = q0 + rank8(m, c);
                uint64_t w;
                if (keep) {
                    uint32_t nb[6];
                    child_neighbours(side, m, q0, c, nb);
                    w = node_contexts(mk, nb);
                    memcpy(next + 6 * (uint64_t)q, nb, 24);
                } else {
                    w = child_contexts(mk, side, m, q0, c);
                }
                if (k->d)
                    mk[q] = (uint8_t)decode_node(k, lc, w);
                else
                    encode_node(k, lc, w, mk[q]);
            }
        }
    }
    svdag_free(t->a, t->nb, (size_t)t->nb_count * 24);
    t->nb = next;
    t->nb_count = keep ? (n ? n : 1) : 0;
    t->nb_level = L;
    return SVDAG_OK;
}

static uint16_t *new_probabilities(const svdag_allocator *a) {
    uint16_t *prob = svdag_alloc(a, OCC_CONTEXTS * sizeof *prob);
    if (prob)
        for (uint32_t k = 0; k < OCC_CONTEXTS; k++) prob[k] = OCC_PROB_INIT;
    return prob;
}

/* [OCC-020] LZMA's range encoder with the decoder's probability updates. */
svdag_result occ_encode_level(occ_tree *t, uint32_t L, uint8_t **out, size_t *out_size) {
    if (L + 1 != t->laid_out) return SVDAG_ERR_INVALID_ARGUMENT;
    uint16_t *prob = new_probabilities(t->a);
    if (!prob) return SVDAG_ERR_OUT_OF_MEMORY;
    rc_encoder e = {t->a, NULL, 0, 0, 0, 0xFFFFFFFFu, 0, 1, false};
    partial_ctx_init();
    occ_coder k = {&e, NULL, prob};
    svdag_result r = code_level(t, L, &k);
    for (int i = 0; i < 5; i++) rc_shift_low(&e);
    svdag_free(t->a, prob, OCC_CONTEXTS * sizeof *prob);
    if (r || e.failed) {
        svdag_free(t->a, e.out, e.capacity);
        return r ? r : SVDAG_ERR_OUT_OF_MEMORY;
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
    for (int i = 0; i < 4; i++) d.code = d.code << 8 | rc_next(&d);
    uint16_t *prob = new_probabilities(t->a);
    if (!prob) return SVDAG_ERR_OUT_OF_MEMORY;
    partial_ctx_init();
    occ_coder k = {NULL, &d, prob};
    svdag_result r = code_level(t, L, &k);
    svdag_free(t->a, prob, OCC_CONTEXTS * sizeof *prob);
    if (r) return r;
    return d.overrun ? SVDAG_ERR_CODEC : SVDAG_OK;
}
