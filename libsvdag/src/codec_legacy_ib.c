/* The legacy-ib colour codec (spec 9.4): the macro-block, variable
 * bits-per-weight layout of Dolonius et al. (paper IB), bit-exact with the
 * published arrays, with the integer-exact 8-bit reconstruction of the spec.
 *
 * Encoder (the published method): per macro block of 2^14 colours, blocks
 * at 0 bits per weight (runs of colours within the bound of one colour),
 * then blocks of each higher bpw built greedily from runs of the blocks one
 * bpw lower (so a parent describes the same colours as its children), and
 * the optimal cut of that tree bottom-up (cost = 64 header bits + bpw per
 * colour). Macro blocks are independent: they are encoded in parallel and
 * assembled in order, so the bytes do not depend on the thread count. */
#include "color_codec.h"

#define MACRO SVDAG_LEGACY_MACRO_SIZE
#define SENTINEL SVDAG_LEGACY_BPW0_SENTINEL
#define LEGACY_MAX_BPW 4u

/* ---- reconstruction (normative, spec [LEG-020] .. [LEG-022]) ------------ */

/* bpw 0: RGB 10-12-10 to 8 bits, rounded to nearest [LEG-022]. */
static inline void rgb101210_to_rgb8(uint32_t v, uint8_t *out) {
    uint32_t r = v & 1023, g = (v >> 10) & 4095, b = v >> 22;
    out[0] = (uint8_t)((r * 255 + 511) / 1023);
    out[1] = (uint8_t)((g * 255 + 2047) / 4095);
    out[2] = (uint8_t)((b * 255 + 511) / 1023);
}

/* The inverse used by the encoder; exact: every 8-bit colour survives. */
static inline uint32_t rgb8_to_rgb101210(const uint8_t *c) {
    uint32_t r = (c[0] * 1023u + 127) / 255, g = (c[1] * 4095u + 127) / 255,
             b = (c[2] * 1023u + 127) / 255;
    return r | g << 10 | b << 22;
}

/* ceil(2^32 / (2^bpw - 1)) for codec_lerp8_fast. */
static const uint64_t recip_table[LEGACY_MAX_BPW + 1] = {0, 0x100000000ull, 0x55555556ull,
                                                          0x24924925ull, 0x11111112ull};

/* ---- decoder state -------------------------------------------------- */

/* The decoder keeps, per macro block, the block that holds each 256th
 * local colour, so a lookup searches a few headers instead of up to 2^14:
 * random lookups on a stream larger than the cache then take two or three
 * misses instead of fourteen. Not part of the format. */
#define COARSE_SHIFT 8u
#define COARSE_PER_MACRO (MACRO >> COARSE_SHIFT)

typedef struct legacy_state {
    const uint8_t *macro;        /* macro_count x {u64 first header, u64 first weight bit} */
    const uint8_t *headers;      /* block_count u32 */
    const uint8_t *colors;       /* block_count u32 */
    const uint8_t *weights;      /* weight_words u32 */
    uint64_t macro_count, block_count, weight_words, element_count;
    uint16_t *coarse;            /* COARSE_PER_MACRO per macro block, relative to its
                                    first header */
} legacy_state;

static inline uint64_t macro_first_header(const legacy_state *s, uint64_t m) {
    return svdag_load64(s->macro + SVDAG_LEGACY_MACRO_ENTRY_SIZE * m);
}
static inline uint64_t macro_weight_bit(const legacy_state *s, uint64_t m) {
    return svdag_load64(s->macro + SVDAG_LEGACY_MACRO_ENTRY_SIZE * m + 8);
}
static inline uint64_t macro_end_header(const legacy_state *s, uint64_t m) {
    return m + 1 < s->macro_count ? macro_first_header(s, m + 1) : s->block_count;
}
static inline uint32_t header_at(const legacy_state *s, uint64_t k) {
    return svdag_load32(s->headers + 4 * k);
}

/* Decodes local index `local` of block k in macro block m. */
static inline void decode_in_block(const legacy_state *s, uint64_t m, uint64_t k, uint32_t local,
                                   uint8_t *out) {
    uint32_t h = header_at(s, k);
    uint32_t color = svdag_load32(s->colors + 4 * k);
    uint32_t offset = h >> 16;
    if (offset == SENTINEL) { /* bits 14-15 are ignored here [LEG-012] */
        rgb101210_to_rgb8(color, out);
        return;
    }
    uint32_t bpw = ((h >> 14) & 3) + 1;
    uint32_t start = h & 0x3FFF;
    /* [LEG-013] weight of local index i: bpw bits, MSB first, at macro
     * offset + block offset + (i - start) * bpw. */
    uint64_t bit = macro_weight_bit(s, m) + offset + (uint64_t)(local - start) * bpw;
    uint32_t w = codec_read_bits_msb(s->weights, bit, bpw);
    uint32_t d = (1u << bpw) - 1;
    uint8_t e0[3], e1[3];
    codec_line_endpoints(color, e0, e1);
    uint64_t rc = recip_table[bpw];
    for (int c = 0; c < 3; c++) out[c] = codec_lerp8_fast(e0[c], e1[c], w, d, rc);
}

/* Last block in [lo, hi) whose start is <= local (lo's start is <= local). */
static inline uint64_t search_block(const legacy_state *s, uint64_t lo, uint64_t hi,
                                    uint32_t local) {
    while (hi - lo > 1) {
        uint64_t mid = lo + (hi - lo) / 2;
        if ((header_at(s, mid) & 0x3FFF) <= local) lo = mid;
        else hi = mid;
    }
    return lo;
}

/* The block of macro block m (headers [first, end)) that holds local. */
static inline uint64_t find_block(const legacy_state *s, uint64_t m, uint64_t first,
                                  uint64_t end, uint32_t local) {
    const uint16_t *c = s->coarse + m * COARSE_PER_MACRO;
    uint32_t j = local >> COARSE_SHIFT;
    uint64_t lo = first + c[j];
    uint64_t hi = j + 1 < COARSE_PER_MACRO ? first + c[j + 1] + 1 : end;
    if (hi > end) hi = end;
    return search_block(s, lo, hi, local);
}

static void legacy_decode_one(const void *state, uint64_t index, uint8_t *out) {
    const legacy_state *s = state;
    uint64_t m = index / MACRO;
    uint32_t local = (uint32_t)(index % MACRO);
    uint64_t k = find_block(s, m, macro_first_header(s, m), macro_end_header(s, m), local);
    decode_in_block(s, m, k, local, out);
}

/* Sorted lookups (paper II): the cursor holds the block of the previous
 * lookup (block) and its macro block + 1 (aux, 0 = none). */
static void legacy_decode_sorted(const void *state, const uint64_t *indices, size_t count,
                                 uint8_t *out, codec_cursor *cursor) {
    const legacy_state *s = state;
    uint64_t k = cursor->block, cm = cursor->aux;
    uint64_t first = 0, end = 0;
    if (cm) {
        first = macro_first_header(s, cm - 1);
        end = macro_end_header(s, cm - 1);
    }
    for (size_t i = 0; i < count; i++) {
        uint64_t index = indices[i];
        uint64_t m = index / MACRO;
        uint32_t local = (uint32_t)(index % MACRO);
        if (m + 1 != cm) {
            cm = m + 1;
            first = macro_first_header(s, m);
            end = macro_end_header(s, m);
            k = find_block(s, m, first, end, local);
        } else if ((header_at(s, k) & 0x3FFF) <= local) {
            /* The same block, or the next, or a search from the next on
             * (the lower bound), narrowed by the coarse table. */
            if (k + 1 < end && (header_at(s, k + 1) & 0x3FFF) <= local) {
                k++;
                if (k + 1 < end && (header_at(s, k + 1) & 0x3FFF) <= local) {
                    uint64_t f = find_block(s, m, first, end, local);
                    k = f > k ? f : search_block(s, k + 1, end, local);
                }
            }
        } else {
            k = find_block(s, m, first, end, local);
        }
        decode_in_block(s, m, k, local, out + 3 * i);
    }
    cursor->block = k;
    cursor->aux = cm;
}

static void legacy_decode_range(const void *state, uint64_t first, uint64_t count,
                                uint8_t *out) {
    const legacy_state *s = state;
    uint64_t index = first, stop = first + count;
    while (index < stop) {
        uint64_t m = index / MACRO;
        uint32_t local = (uint32_t)(index % MACRO);
        uint64_t mb_end = m + 1 < s->macro_count ? (m + 1) * MACRO : s->element_count;
        uint64_t kend = macro_end_header(s, m);
        uint64_t k = find_block(s, m, macro_first_header(s, m), kend, local);
        uint64_t wbase = macro_weight_bit(s, m);
        while (index < stop && index < mb_end) {
            uint32_t block_end = k + 1 < kend ? (header_at(s, k + 1) & 0x3FFF)
                                              : (uint32_t)(mb_end - m * MACRO);
            uint32_t h = header_at(s, k), color = svdag_load32(s->colors + 4 * k);
            uint32_t n = block_end - local;
            if (n > stop - index) n = (uint32_t)(stop - index);
            uint8_t *o = out + 3 * (index - first);
            if ((h >> 16) == SENTINEL) {
                uint8_t c[3];
                rgb101210_to_rgb8(color, c);
                for (uint32_t i = 0; i < n; i++) memcpy(o + 3 * i, c, 3);
            } else {
                uint32_t bpw = ((h >> 14) & 3) + 1, d = (1u << bpw) - 1;
                uint64_t rc = recip_table[bpw];
                uint8_t e0[3], e1[3];
                codec_line_endpoints(color, e0, e1);
                /* The 2^bpw colours of the block, then one lookup each. */
                uint8_t palette[16][3];
                for (uint32_t w = 0; w <= d; w++)
                    for (int c = 0; c < 3; c++)
                        palette[w][c] = codec_lerp8_fast(e0[c], e1[c], w, d, rc);
                uint64_t bit = wbase + (h >> 16) + (uint64_t)(local - (h & 0x3FFF)) * bpw;
                for (uint32_t i = 0; i < n; i++, bit += bpw)
                    memcpy(o + 3 * i, palette[codec_read_bits_msb(s->weights, bit, bpw)], 3);
            }
            index += n;
            local += n;
            k++;
        }
    }
}

/* ---- validation ------------------------------------------------------ */

static uint64_t at(const codec_open_params *p, uint64_t k) {
    return p->file_offset == UINT64_MAX ? UINT64_MAX : p->file_offset + k;
}

static svdag_result legacy_open(const codec_open_params *p, const uint8_t *d, uint64_t size,
                                void **out_state, svdag_error *e) {
    *out_state = NULL;
    if (size < SVDAG_LEGACY_PAYLOAD_HEADER_SIZE)
        return svdag_fail(e, SVDAG_ERR_MALFORMED, "LEG-001", at(p, 0),
                          "legacy-ib payload shorter than its header");
    uint64_t macro_count = svdag_load64(d), block_count = svdag_load64(d + 8),
             weight_words = svdag_load64(d + 16);
    uint64_t n = p->element_count;
    uint64_t want_macros = n ? (n - 1) / MACRO + 1 : 0;
    /* [LEG-001] ceil(n / 2^14) macro blocks: a count that is a multiple of
     * 2^14 has no empty last macro block (the published code's defect). */
    if (macro_count != want_macros)
        return svdag_fail(e, SVDAG_ERR_MALFORMED, "LEG-001", at(p, 0),
                          "%llu macro blocks for %llu colours (expected %llu)",
                          (unsigned long long)macro_count, (unsigned long long)n,
                          (unsigned long long)want_macros);
    /* [LEG-002] the arrays fill the payload exactly; each count is bounded
     * by the size before it is multiplied [LIM-001]. */
    uint64_t room = size - SVDAG_LEGACY_PAYLOAD_HEADER_SIZE;
    if (macro_count > room / SVDAG_LEGACY_MACRO_ENTRY_SIZE ||
        block_count > (room - macro_count * SVDAG_LEGACY_MACRO_ENTRY_SIZE) / 8 ||
        weight_words > (room - macro_count * SVDAG_LEGACY_MACRO_ENTRY_SIZE - block_count * 8) / 4)
        return svdag_fail(e, SVDAG_ERR_MALFORMED, "LEG-002", at(p, 8),
                          "legacy-ib arrays (%llu macro blocks, %llu blocks, %llu weight words) "
                          "exceed the %llu-byte payload",
                          (unsigned long long)macro_count, (unsigned long long)block_count,
                          (unsigned long long)weight_words, (unsigned long long)size);
    uint64_t used = SVDAG_LEGACY_PAYLOAD_HEADER_SIZE + macro_count * SVDAG_LEGACY_MACRO_ENTRY_SIZE +
                    block_count * 8 + weight_words * 4;
    uint64_t padded = (used + 7) & ~(uint64_t)7;
    if (size != padded)
        return svdag_fail(e, SVDAG_ERR_MALFORMED, "LEG-002", at(p, used),
                          "legacy-ib payload of %llu bytes, its arrays take %llu",
                          (unsigned long long)size, (unsigned long long)padded);
    for (uint64_t i = used; i < size; i++)
        if (d[i])
            return svdag_fail(e, SVDAG_ERR_MALFORMED, "LEG-002", at(p, i),
                              "non-zero padding after the weights");
    legacy_state s;
    s.macro = d + SVDAG_LEGACY_PAYLOAD_HEADER_SIZE;
    s.headers = s.macro + macro_count * SVDAG_LEGACY_MACRO_ENTRY_SIZE;
    s.colors = s.headers + 4 * block_count;
    s.weights = s.colors + 4 * block_count;
    s.macro_count = macro_count;
    s.block_count = block_count;
    s.weight_words = weight_words;
    s.element_count = n;
    uint64_t total_bits = weight_words * 32;
    uint64_t expected_first = 0;
    for (uint64_t m = 0; m < macro_count; m++) {
        uint64_t entry = SVDAG_LEGACY_PAYLOAD_HEADER_SIZE + m * SVDAG_LEGACY_MACRO_ENTRY_SIZE;
        uint64_t first = macro_first_header(&s, m);
        /* [LEG-003] macro block m's headers are [first(m), first(m+1)):
         * non-empty, in order, inside the header array. */
        if (m == 0 ? first != 0 : first <= expected_first - 1)
            return svdag_fail(e, SVDAG_ERR_MALFORMED, "LEG-003", at(p, entry),
                              "macro block %llu starts at header %llu, not after the headers "
                              "of the one before",
                              (unsigned long long)m, (unsigned long long)first);
        if (first >= block_count)
            return svdag_fail(e, SVDAG_ERR_MALFORMED, "LEG-003", at(p, entry),
                              "macro block %llu points at header %llu of %llu",
                              (unsigned long long)m, (unsigned long long)first,
                              (unsigned long long)block_count);
        uint64_t end = macro_end_header(&s, m);
        if (m + 1 < macro_count && end <= first)
            return svdag_fail(e, SVDAG_ERR_MALFORMED, "LEG-003",
                              at(p, entry + SVDAG_LEGACY_MACRO_ENTRY_SIZE),
                              "macro block %llu has no block headers", (unsigned long long)m);
        if (m + 1 < macro_count && end > block_count)
            return svdag_fail(e, SVDAG_ERR_MALFORMED, "LEG-003",
                              at(p, entry + SVDAG_LEGACY_MACRO_ENTRY_SIZE),
                              "macro block %llu points at header %llu of %llu",
                              (unsigned long long)(m + 1), (unsigned long long)end,
                              (unsigned long long)block_count);
        uint64_t wbase = macro_weight_bit(&s, m);
        if (wbase > total_bits)
            return svdag_fail(e, SVDAG_ERR_MALFORMED, "LEG-004", at(p, entry + 8),
                              "macro block %llu's weights start at bit %llu, past the %llu-bit "
                              "weight stream",
                              (unsigned long long)m, (unsigned long long)wbase,
                              (unsigned long long)total_bits);
        uint32_t macro_len = (uint32_t)(m + 1 < macro_count ? MACRO : n - m * MACRO);
        for (uint64_t k = first; k < end; k++) {
            uint64_t hat = SVDAG_LEGACY_PAYLOAD_HEADER_SIZE +
                           macro_count * SVDAG_LEGACY_MACRO_ENTRY_SIZE + 4 * k;
            uint32_t h = header_at(&s, k);
            uint32_t start = h & 0x3FFF;
            uint32_t next = k + 1 < end ? header_at(&s, k + 1) & 0x3FFF : macro_len;
            /* [LEG-010] local starts: 0 first, strictly increasing, inside
             * the macro block. */
            if ((k == first && start != 0) || next <= start || start >= macro_len)
                return svdag_fail(e, SVDAG_ERR_MALFORMED, "LEG-010", at(p, hat),
                                  "block header %llu: local start %u, next block at %u (macro "
                                  "block of %u colours)",
                                  (unsigned long long)k, start, next, macro_len);
            uint32_t offset = h >> 16;
            if (offset == SENTINEL) continue;
            uint32_t bpw = ((h >> 14) & 3) + 1;
            /* [LEG-011] every weight of the block lies in the weight stream. */
            uint64_t last = (uint64_t)offset + (uint64_t)(next - start) * bpw;
            if (last > total_bits - wbase)
                return svdag_fail(e, SVDAG_ERR_MALFORMED, "LEG-011", at(p, hat),
                                  "block header %llu: weights at bit %llu + %u .. %llu pass the "
                                  "%llu-bit weight stream",
                                  (unsigned long long)k, (unsigned long long)wbase, offset,
                                  (unsigned long long)(wbase + last),
                                  (unsigned long long)total_bits);
        }
        expected_first = end;
    }
    if (macro_count ? expected_first != block_count : block_count != 0)
        return svdag_fail(e, SVDAG_ERR_MALFORMED, "LEG-003", at(p, 8),
                          "%llu block headers, the macro blocks use %llu",
                          (unsigned long long)block_count, (unsigned long long)expected_first);
    legacy_state *st = svdag_alloc(p->allocator, sizeof *st);
    if (!st) return SVDAG_ERR_OUT_OF_MEMORY;
    *st = s;
    /* At most 128 bytes per macro block, and a macro block takes at least
     * 24 bytes of payload: a constant times the payload [LIM-002]. */
    st->coarse = svdag_alloc(p->allocator, (size_t)(macro_count ? macro_count : 1) *
                                               COARSE_PER_MACRO * sizeof *st->coarse);
    if (!st->coarse) {
        svdag_free(p->allocator, st, sizeof *st);
        return SVDAG_ERR_OUT_OF_MEMORY;
    }
    for (uint64_t m = 0; m < macro_count; m++) {
        uint64_t first = macro_first_header(st, m), end = macro_end_header(st, m), k = first;
        uint16_t *c = st->coarse + m * COARSE_PER_MACRO;
        for (uint32_t j = 0; j < COARSE_PER_MACRO; j++) {
            uint32_t at = j << COARSE_SHIFT;
            while (k + 1 < end && (header_at(st, k + 1) & 0x3FFF) <= at) k++;
            c[j] = (uint16_t)(k - first);
        }
    }
    *out_state = st;
    return SVDAG_OK;
}

static void legacy_close(const svdag_allocator *a, void *state) {
    legacy_state *s = state;
    if (!s) return;
    svdag_free(a, s->coarse, (size_t)(s->macro_count ? s->macro_count : 1) * COARSE_PER_MACRO *
                                 sizeof *s->coarse);
    svdag_free(a, s, sizeof *s);
}

static void legacy_stats(const void *state, codec_stats *out) {
    const legacy_state *s = state;
    memset(out, 0, sizeof *out);
    out->block_count = s->block_count;
    for (uint64_t m = 0; m < s->macro_count; m++) {
        uint64_t end = macro_end_header(s, m);
        for (uint64_t k = macro_first_header(s, m); k < end; k++) {
            uint32_t h = header_at(s, k);
            out->blocks_by_bpw[(h >> 16) == SENTINEL ? 0 : ((h >> 14) & 3) + 1]++;
        }
    }
    out->header_bits = 8 * (SVDAG_LEGACY_PAYLOAD_HEADER_SIZE +
                            s->macro_count * SVDAG_LEGACY_MACRO_ENTRY_SIZE + 8 * s->block_count);
    out->weight_bits = 32 * s->weight_words;
}

/* ---- encoder --------------------------------------------------------- */

/* A node of the block tree of one macro block. Level 0 nodes are bpw-0
 * runs; a level-b node covers the children [child, child + child_count) of
 * level b - 1. */
typedef struct tree_node {
    uint32_t start, length;      /* local colour range */
    uint32_t child, child_count;
    uint32_t color;              /* bpw 0: RGB 10-12-10; else the RGB565 pair */
    uint64_t best;               /* cost of the best cut below and at this node */
    bool self;                   /* the best cut is this node itself */
} tree_node;

/* One chosen block of a macro block, ready to assemble. */
typedef struct chosen_block {
    uint32_t start, length, bpw, color;
} chosen_block;

typedef struct macro_result {
    chosen_block *blocks;        /* into the job's shared array */
    uint32_t block_count;
    uint8_t *weights;            /* one per colour of bpw > 0 blocks, in order */
    uint32_t weight_count;
} macro_result;

typedef struct legacy_job {
    const codec_encode_params *p;
    const uint8_t *colors;
    uint64_t count;
    uint64_t macro_begin, macro_end;
    macro_result *results;       /* per macro block */
    chosen_block *blocks;        /* MACRO per macro block of the job */
    uint8_t *weights;            /* MACRO per macro block of the job */
    tree_node *levels[LEGACY_MAX_BPW + 1];
    uint32_t level_counts[LEGACY_MAX_BPW + 1];
    codec_prefix prefix;
} legacy_job;

static bool fits(const codec_bound *bound, uint32_t e2, uint64_t sum, uint64_t n) {
    return bound->metric == SVDAG_METRIC_MAX_RGB ? e2 <= bound->max2
                                                 : codec_bound_ok_sum(bound, sum, n);
}

/* bpw-0 runs: extend while one 10-12-10 colour (the first's, exact) stays
 * within the bound of every colour. */
static uint32_t build_level0(const uint8_t *c, uint32_t n, const codec_bound *bound,
                             tree_node *out) {
    uint32_t count = 0, i = 0;
    while (i < n) {
        const uint8_t *rep = c + 3 * i;
        uint32_t j = i + 1;
        uint64_t sum = 0;
        while (j < n) {
            uint32_t e2 = codec_element_error2(c + 3 * j, rep, 3);
            if (!fits(bound, e2, sum + e2, j + 1 - i)) break;
            sum += e2;
            j++;
        }
        tree_node *t = &out[count++];
        memset(t, 0, sizeof *t);
        t->start = i;
        t->length = j - i;
        t->color = rgb8_to_rgb101210(rep);
        t->best = 64;
        t->self = true;
        i = j;
    }
    return count;
}

/* Level bpw from runs of the level below: grow each parent over as many
 * consecutive children as one line block of bpw can hold within the bound
 * (doubling, then bisection on the child count). */
static uint32_t build_level(const uint8_t *c, const codec_prefix *prefix, const tree_node *below,
                            uint32_t below_count, uint32_t bpw, const codec_bound *bound,
                            tree_node *out) {
    uint32_t count = 0, i = 0;
    codec_line_fit fit;
    while (i < below_count) {
        uint32_t good = 1, step = 1;
        uint32_t good_color = 0;
        bool have = false;
        /* A single child is always a valid parent of itself, even when the
         * line block cannot hold it: the cut then keeps the child. */
        {
            const tree_node *a = &below[i];
            if (codec_fit_line_run(c, prefix, a->start, a->length, bpw, bound, &fit)) {
                good_color = fit.endpoints;
                have = true;
            }
        }
        if (have) {
            uint32_t bad = 0;
            while (!bad) {
                uint32_t tryn = good + step;
                if (i + tryn > below_count) tryn = below_count - i;
                if (tryn <= good) break;
                uint32_t s0 = below[i].start;
                uint32_t len = below[i + tryn - 1].start + below[i + tryn - 1].length - s0;
                if (codec_fit_line_run(c, prefix, s0, len, bpw, bound, &fit)) {
                    good = tryn;
                    good_color = fit.endpoints;
                    step *= 2;
                } else {
                    bad = tryn;
                }
            }
            while (bad && bad - good > 1) {
                uint32_t mid = good + (bad - good) / 2;
                uint32_t s0 = below[i].start;
                uint32_t len = below[i + mid - 1].start + below[i + mid - 1].length - s0;
                if (codec_fit_line_run(c, prefix, s0, len, bpw, bound, &fit)) {
                    good = mid;
                    good_color = fit.endpoints;
                } else {
                    bad = mid;
                }
            }
        }
        tree_node *t = &out[count++];
        t->start = below[i].start;
        t->length = below[i + good - 1].start + below[i + good - 1].length - t->start;
        t->child = i;
        t->child_count = good;
        t->color = good_color;
        uint64_t children = 0;
        for (uint32_t k = i; k < i + good; k++) children += below[k].best;
        uint64_t own = have ? 64 + (uint64_t)bpw * t->length : UINT64_MAX;
        /* [the optimal cut] keep this block when it is cheaper than the best
         * cut of its children; a block of one colour never is. */
        t->self = own < children;
        t->best = t->self ? own : children;
        i += good;
    }
    return count;
}

static void emit(legacy_job *j, const uint8_t *c, uint32_t level, uint32_t node,
                 macro_result *mr) {
    const tree_node *t = &j->levels[level][node];
    if (!t->self) {
        for (uint32_t k = t->child; k < t->child + t->child_count; k++) emit(j, c, level - 1, k, mr);
        return;
    }
    chosen_block *b = &mr->blocks[mr->block_count++];
    b->start = t->start;
    b->length = t->length;
    b->bpw = level;
    b->color = t->color;
    if (level == 0) return;
    uint8_t e0[3], e1[3];
    codec_line_endpoints(t->color, e0, e1);
    uint32_t d = (1u << level) - 1, e2;
    for (uint32_t i = 0; i < t->length; i++)
        mr->weights[mr->weight_count++] =
            (uint8_t)codec_line_weight(c + 3 * (t->start + i), e0, e1, d, &e2);
}

static void encode_macro_blocks(void *arg) {
    legacy_job *j = arg;
    codec_bound bound;
    codec_bound_init(&bound, j->p->metric, j->p->max_error);
    for (uint64_t m = j->macro_begin; m < j->macro_end; m++) {
        uint32_t n = (uint32_t)(j->count - m * MACRO < MACRO ? j->count - m * MACRO : MACRO);
        const uint8_t *c = j->colors + 3 * m * MACRO;
        j->level_counts[0] = build_level0(c, n, &bound, j->levels[0]);
        codec_prefix_build(&j->prefix, c, n);
        for (uint32_t b = 1; b <= LEGACY_MAX_BPW; b++)
            j->level_counts[b] = build_level(c, &j->prefix, j->levels[b - 1],
                                             j->level_counts[b - 1], b, &bound, j->levels[b]);
        macro_result *mr = &j->results[m];
        mr->blocks = j->blocks + (m - j->macro_begin) * MACRO;
        mr->weights = j->weights + (m - j->macro_begin) * MACRO;
        mr->block_count = mr->weight_count = 0;
        for (uint32_t k = 0; k < j->level_counts[LEGACY_MAX_BPW]; k++)
            emit(j, c, LEGACY_MAX_BPW, k, mr);
    }
}

static svdag_result legacy_encode(const codec_encode_params *p, const uint8_t *colors,
                                  uint64_t count, codec_buffer *out) {
    if (p->channel_count != 3) return SVDAG_ERR_INVALID_ARGUMENT;
    const svdag_allocator *a = p->allocator;
    uint64_t macro_count = count ? (count - 1) / MACRO + 1 : 0;
    uint32_t threads = p->thread_count;
    if (threads > macro_count) threads = macro_count ? (uint32_t)macro_count : 1;
    legacy_job jobs[SVDAG_MAX_THREADS];
    memset(jobs, 0, sizeof jobs);
    macro_result *results = svdag_calloc(a, macro_count ? macro_count : 1, sizeof *results);
    svdag_result r = results ? SVDAG_OK : SVDAG_ERR_OUT_OF_MEMORY;
    for (uint32_t t = 0; t < threads && !r; t++) {
        legacy_job *j = &jobs[t];
        j->p = p;
        j->colors = colors;
        j->count = count;
        j->results = results;
        j->macro_begin = macro_count * t / threads;
        j->macro_end = macro_count * (t + 1) / threads;
        size_t mb = (size_t)(j->macro_end - j->macro_begin);
        j->blocks = svdag_alloc(a, (mb ? mb : 1) * MACRO * sizeof *j->blocks);
        j->weights = svdag_alloc(a, (mb ? mb : 1) * MACRO);
        if (!j->blocks || !j->weights || !codec_prefix_init(&j->prefix, a, MACRO))
            r = SVDAG_ERR_OUT_OF_MEMORY;
        for (uint32_t b = 0; b <= LEGACY_MAX_BPW && !r; b++) {
            j->levels[b] = svdag_alloc(a, MACRO * sizeof(tree_node));
            if (!j->levels[b]) r = SVDAG_ERR_OUT_OF_MEMORY;
        }
    }
    if (!r && macro_count) svdag_parallel_run(threads, encode_macro_blocks, jobs, sizeof *jobs);
    if (!r) {
        /* Assembly, in macro-block order. */
        uint64_t block_count = 0, weight_bits = 0;
        for (uint64_t m = 0; m < macro_count; m++) {
            block_count += results[m].block_count;
            for (uint32_t k = 0; k < results[m].block_count; k++)
                weight_bits += (uint64_t)results[m].blocks[k].bpw * results[m].blocks[k].length;
        }
        uint64_t weight_words = (weight_bits + 31) / 32;
        size_t base = out->size;
        codec_buffer_put64(out, macro_count);
        codec_buffer_put64(out, block_count);
        codec_buffer_put64(out, weight_words);
        uint8_t *body = codec_buffer_append(out, NULL,
                                            (size_t)(macro_count * SVDAG_LEGACY_MACRO_ENTRY_SIZE +
                                                     8 * block_count + 4 * weight_words));
        codec_buffer_pad8(out);
        if (!body || out->failed) {
            r = SVDAG_ERR_OUT_OF_MEMORY;
        } else {
            body = out->data + base + SVDAG_LEGACY_PAYLOAD_HEADER_SIZE;
            uint8_t *macro = body;
            uint8_t *headers = macro + macro_count * SVDAG_LEGACY_MACRO_ENTRY_SIZE;
            uint8_t *cols = headers + 4 * block_count;
            uint8_t *weights = cols + 4 * block_count;
            uint64_t k = 0, wbit = 0;
            for (uint64_t m = 0; m < macro_count; m++) {
                const macro_result *mr = &results[m];
                svdag_store64(macro + SVDAG_LEGACY_MACRO_ENTRY_SIZE * m, k);
                svdag_store64(macro + SVDAG_LEGACY_MACRO_ENTRY_SIZE * m + 8, wbit);
                uint32_t local_bit = 0, wi = 0;
                for (uint32_t b = 0; b < mr->block_count; b++, k++) {
                    const chosen_block *cb = &mr->blocks[b];
                    uint32_t h = cb->start;
                    if (cb->bpw == 0) {
                        h |= SENTINEL << 16; /* bits 14-15 stay 0 [LEG-012] */
                    } else {
                        /* An offset of 0xFFFF would read as the sentinel; the
                         * cut never makes one (a bpw > 0 block holds at least
                         * two colours, so its weights start before bit
                         * 4 * (2^14 - 2)). */
                        if (local_bit >= SENTINEL) {
                            r = SVDAG_ERR_INVALID_ARGUMENT;
                            break;
                        }
                        h |= (cb->bpw - 1) << 14 | local_bit << 16;
                        for (uint32_t i = 0; i < cb->length; i++)
                            codec_put_bits_msb(weights, wbit + local_bit + (uint64_t)i * cb->bpw,
                                     mr->weights[wi++], cb->bpw);
                        local_bit += cb->bpw * cb->length;
                    }
                    svdag_store32(headers + 4 * k, h);
                    svdag_store32(cols + 4 * k, cb->color);
                }
                wbit += local_bit;
            }
        }
    }
    for (uint32_t t = 0; t < threads; t++) {
        legacy_job *j = &jobs[t];
        size_t mb = (size_t)(j->macro_end - j->macro_begin);
        if (j->blocks) svdag_free(a, j->blocks, (mb ? mb : 1) * MACRO * sizeof *j->blocks);
        if (j->weights) svdag_free(a, j->weights, (mb ? mb : 1) * MACRO);
        for (uint32_t b = 0; b <= LEGACY_MAX_BPW; b++)
            if (j->levels[b]) svdag_free(a, j->levels[b], MACRO * sizeof(tree_node));
        codec_prefix_free(&j->prefix, a);
    }
    if (results) svdag_free(a, results, (macro_count ? macro_count : 1) * sizeof *results);
    return r;
}

const codec_vtable svdag_codec_legacy_ib = {
    SVDAG_COLOR_LEGACY_IB, SVDAG_SECTION_COLOR_LEGACY_IB, "legacy-ib", 3, 3,
    legacy_encode, legacy_open, legacy_decode_one, legacy_decode_sorted, legacy_decode_range,
    legacy_close, legacy_stats,
};
