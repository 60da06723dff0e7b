/* The legacy-ib colour codec (spec 9.4): the macro-block, variable
 * bits-per-weight layout of Dolonius et al. (paper IB), bit-exact with the
 * published arrays, with the integer-exact 8-bit reconstruction of the spec.
 *
 * Encoder: per macro block of 2^14 colours, the cheapest cut into blocks
 * that meet the bound (block_cut.h: a dynamic programme over the
 * positions with O(1) error predictions, exact fits, re-optimization
 * around misses; cost = 64 bits of header and colours + bpw per colour),
 * under [CSTR-006]'s size obligation. The published encoder (bpw-0 runs,
 * then blocks of each higher bpw greedily from runs of the lower ones, and
 * the optimal cut of that tree) grew by up to 10.6% as the bound loosened
 * (the Fox at 128^3, 0.15 to 0.2: its long bpw-0 runs fence the weighted
 * blocks in); the programme does not, and spends fewer bits (rationale:
 * "legacy-ib encoder"). Macro blocks are independent: they are encoded in
 * parallel and assembled in order, so the bytes do not depend on the
 * thread count. */
#include "block_cut.h"
#include "color_codec.h"

#include <math.h>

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
    const uint8_t *macro;   /* macro_count x {u64 first header, u64 first weight bit} */
    const uint8_t *headers; /* block_count u32 */
    const uint8_t *colors;  /* block_count u32 */
    const uint8_t *weights; /* weight_words u32 */
    uint64_t macro_count, block_count, weight_words, element_count;
    uint16_t *coarse; /* COARSE_PER_MACRO per macro block, relative to its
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
        if ((header_at(s, mid) & 0x3FFF) <= local)
            lo = mid;
        else
            hi = mid;
    }
    return lo;
}

/* The block of macro block m (headers [first, end)) that holds local. */
static inline uint64_t find_block(const legacy_state *s, uint64_t m, uint64_t first, uint64_t end,
                                  uint32_t local) {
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

static void legacy_decode_range(const void *state, uint64_t first, uint64_t count, uint8_t *out) {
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
            uint32_t block_end =
                k + 1 < kend ? (header_at(s, k + 1) & 0x3FFF) : (uint32_t)(mb_end - m * MACRO);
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
            return svdag_fail(
                e, SVDAG_ERR_MALFORMED, "LEG-003", at(p, entry + SVDAG_LEGACY_MACRO_ENTRY_SIZE),
                "macro block %llu points at header %llu of %llu", (unsigned long long)(m + 1),
                (unsigned long long)end, (unsigned long long)block_count);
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
    svdag_free(a, s->coarse,
               (size_t)(s->macro_count ? s->macro_count : 1) * COARSE_PER_MACRO *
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

/* One chosen block of a macro block, ready to assemble. */
typedef struct chosen_block {
    uint32_t start, length, bpw, color;
} chosen_block;

typedef struct macro_result {
    chosen_block *blocks; /* into the job's shared array */
    uint32_t block_count;
    uint8_t *weights; /* one per colour of bpw > 0 blocks, in order */
    uint32_t weight_count;
    uint64_t over_bound; /* colours above the requested bound (codec_encode_result) */
} macro_result;

/* What the fits need (block_cut's ctx). */
typedef struct legacy_fit_ctx {
    codec_bound bound;
} legacy_fit_ctx;

typedef struct legacy_job {
    const codec_encode_params *p;
    const uint8_t *colors;
    uint64_t count;
    uint64_t macro_begin, macro_end;
    macro_result *results; /* per macro block */
    chosen_block *blocks;  /* MACRO per macro block of the job */
    uint8_t *weights;      /* MACRO per macro block of the job */
    cut_scratch cut;
    cut_block *list, *alt; /* a macro block's cut, and the other one tried */
    uint32_t list_capacity, alt_capacity;
    bool palette; /* the macro block has few colours (cut_few_colours) */
    bool failed;
} legacy_job;

static const uint8_t full_precision[3] = {8, 8, 8};

/* block_cut's fit for the legacy layout: bpw 0 is one 10-12-10 colour,
 * which holds any 8-bit colour exactly: the one the segmentation predicted
 * with (native_bpw0_colour at 8 bits: the box centre, or the rounded mean
 * under the rms metric); bpw 1-4 a line between RGB565 endpoints
 * (codec_fit_line). */
static bool legacy_fit(void *ctx, const uint8_t *rgb, uint32_t n, uint32_t kind, uint64_t *code) {
    const legacy_fit_ctx *c = ctx;
    if (kind == 0) {
        uint8_t codes[3], colour[3];
        native_bpw0_colour(rgb, n, c->bound.metric, full_precision, codes, colour);
        *code = rgb8_to_rgb101210(colour);
        uint64_t sum = 0;
        uint32_t worst = 0;
        for (uint32_t i = 0; i < n; i++) {
            uint32_t e2 = codec_element_error2(rgb + 3 * (size_t)i, colour, 3);
            sum += e2;
            if (e2 > worst) worst = e2;
        }
        return c->bound.metric == SVDAG_METRIC_MAX_RGB ? worst <= c->bound.max2
                                                       : codec_bound_ok_sum(&c->bound, sum, n);
    }
    codec_line_fit fit;
    bool ok = codec_fit_line(rgb, n, kind, &c->bound, &fit);
    *code = fit.endpoints;
    return ok;
}

/* The segmentation's parameters for a bound: legacy-ib's costs (every
 * block 64 bits of header and colours, plus bpw bits a colour) and
 * RGB565's quantization for the weighted blocks' estimate. */
static void legacy_segment_params(native_segment_params *sp, svdag_color_metric metric,
                                  double max_error) {
    memset(sp, 0, sizeof *sp);
    sp->metric = metric;
    sp->bound2 = codec_threshold2(max_error);
    memcpy(sp->endpoint_bits, full_precision, 3);
    sp->sse_per_color = metric == SVDAG_METRIC_MAX_RGB ? 0.3 * sp->bound2 : (double)sp->bound2;
    sp->quant_factor = 0.6;
    double sr = 255.0 / 31.0, sg = 255.0 / 63.0;
    sp->endpoint_quant_error = 0.5 * (2 * sr * sr + sg * sg) / 12.0;
    sp->max_bpw = LEGACY_MAX_BPW;
    sp->literal = false;
    sp->max_length = MACRO;
    sp->max_weighted_length = NATIVE_MAX_WEIGHTED_LENGTH;
    for (uint32_t b = 0; b <= LEGACY_MAX_BPW; b++) {
        sp->overhead[b] = 64.0;
        sp->inverse_levels[b] = b ? 1.0 / (double)((1u << b) - 1u) : 0.0;
    }
    sp->overhead[NATIVE_SEG_LITERAL] = 1e30;
}

static uint64_t cut_bits(const cut_block *list, uint32_t count) {
    uint64_t bits = 0;
    for (uint32_t i = 0; i < count; i++) bits += 64 + (uint64_t)list[i].kind * list[i].length;
    return bits;
}

/* The cut of one macro block under a bound into j->list; its bits, or
 * UINT64_MAX when out of memory. Palette colours (cut_few_colours) also
 * get a cut that trusts the exact fits, kept when cheaper. */
static uint64_t cut_macro(legacy_job *j, const uint8_t *c, uint32_t n, double max_error,
                          uint32_t *out_count) {
    const svdag_allocator *a = j->p->allocator;
    native_segment_params sp;
    legacy_segment_params(&sp, j->p->metric, max_error);
    legacy_fit_ctx fc;
    codec_bound_init(&fc.bound, j->p->metric, max_error);
    cut_ops ops = {legacy_fit, &fc, 0};
    uint32_t count = 0;
    if (!cut_run(&ops, &sp, c, n, &j->cut, a, &j->list, &count, &j->list_capacity))
        return UINT64_MAX;
    uint64_t bits = cut_bits(j->list, count);
    if (j->palette) {
        sp.quant_factor = 0;
        sp.endpoint_quant_error = 0;
        uint32_t alt = 0;
        if (!cut_run(&ops, &sp, c, n, &j->cut, a, &j->alt, &alt, &j->alt_capacity))
            return UINT64_MAX;
        uint64_t alt_bits = cut_bits(j->alt, alt);
        if (alt_bits < bits) {
            cut_block *t = j->list;
            j->list = j->alt;
            j->alt = t;
            uint32_t tc = j->list_capacity;
            j->list_capacity = j->alt_capacity;
            j->alt_capacity = tc;
            count = alt;
            bits = alt_bits;
        }
    }
    *out_count = count;
    return bits;
}

static void encode_macro_blocks(void *arg) {
    legacy_job *j = arg;
    codec_bound asked;
    codec_bound_init(&asked, j->p->metric, j->p->max_error);
    for (uint64_t m = j->macro_begin; m < j->macro_end; m++) {
        uint32_t n = (uint32_t)(j->count - m * MACRO < MACRO ? j->count - m * MACRO : MACRO);
        const uint8_t *c = j->colors + 3 * m * MACRO;
        uint32_t count = 0;
        j->palette = cut_few_colours(c, n);
        uint64_t cost = cut_macro(j, c, n, j->p->max_error, &count);
        /* [CSTR-006] the size obligation (color_codec.h): a macro block's
         * headers, colours and weights take at most the raw colours' 24
         * bits each (or one block). Where the bound asks for more (varied
         * colours at a tight bound: single-colour blocks cost 64 bits), the
         * smallest bound that fits, by bisection (at sqrt(3) one bpw-0
         * block holds the whole macro block). */
        uint64_t budget = 24ull * n < 64 ? 64 : 24ull * n;
        if (cost != UINT64_MAX && cost > budget) {
            /* Over the whole range, not from the bound asked: every bound
             * below the threshold then gives the same cut. */
            double lo = 0, hi = sqrt(3.0);
            for (int it = 0; it < 16 && cost != UINT64_MAX; it++) {
                double mid = 0.5 * (lo + hi);
                cost = cut_macro(j, c, n, mid, &count);
                if (cost <= budget)
                    hi = mid;
                else
                    lo = mid;
            }
            if (cost != UINT64_MAX) cost = cut_macro(j, c, n, hi, &count);
        }
        if (cost == UINT64_MAX) {
            j->failed = true;
            return;
        }
        macro_result *mr = &j->results[m];
        mr->blocks = j->blocks + (m - j->macro_begin) * MACRO;
        mr->weights = j->weights + (m - j->macro_begin) * MACRO;
        mr->block_count = mr->weight_count = 0;
        mr->over_bound = 0;
        for (uint32_t i = 0; i < count; i++) {
            const cut_block *cb = &j->list[i];
            chosen_block *b = &mr->blocks[mr->block_count++];
            b->start = cb->start;
            b->length = cb->length;
            b->bpw = cb->kind;
            b->color = (uint32_t)cb->code;
            /* The error of every colour as decoded, against the bound asked
             * for (the cut may have been made under a relaxed one). */
            uint64_t sum2 = 0, over = 0;
            if (b->bpw == 0) {
                uint8_t rep[3];
                rgb101210_to_rgb8(b->color, rep);
                for (uint32_t x = 0; x < b->length; x++) {
                    uint32_t e2 = codec_element_error2(c + 3 * (b->start + x), rep, 3);
                    sum2 += e2;
                    over += e2 > asked.max2;
                }
            } else {
                uint8_t e0[3], e1[3];
                codec_line_endpoints(b->color, e0, e1);
                uint32_t d = (1u << b->bpw) - 1, e2;
                for (uint32_t x = 0; x < b->length; x++) {
                    mr->weights[mr->weight_count++] =
                        (uint8_t)codec_line_weight(c + 3 * (b->start + x), e0, e1, d, &e2);
                    sum2 += e2;
                    over += e2 > asked.max2;
                }
            }
            if (asked.metric == SVDAG_METRIC_MAX_RGB)
                mr->over_bound += over;
            else if (!codec_bound_ok_sum(&asked, sum2, b->length))
                mr->over_bound += b->length;
        }
    }
}

static svdag_result legacy_encode(const codec_encode_params *p, const uint8_t *colors,
                                  uint64_t count, codec_buffer *out, codec_encode_result *result) {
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
        uint32_t run = count < MACRO ? (uint32_t)count : MACRO;
        if (!cut_scratch_init(&j->cut, a, run ? run : 1) || !j->blocks || !j->weights)
            r = SVDAG_ERR_OUT_OF_MEMORY;
    }
    if (!r && macro_count) svdag_parallel_run(threads, encode_macro_blocks, jobs, sizeof *jobs);
    for (uint32_t t = 0; t < threads && !r; t++)
        if (jobs[t].failed) r = SVDAG_ERR_OUT_OF_MEMORY;
    if (!r) {
        /* Assembly, in macro-block order. */
        uint64_t block_count = 0, weight_bits = 0;
        for (uint64_t m = 0; m < macro_count; m++) {
            block_count += results[m].block_count;
            result->over_bound += results[m].over_bound;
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
        cut_scratch_free(&j->cut, a);
        svdag_free(a, j->list, sizeof *j->list * j->list_capacity);
        svdag_free(a, j->alt, sizeof *j->alt * j->alt_capacity);
    }
    if (results) svdag_free(a, results, (macro_count ? macro_count : 1) * sizeof *results);
    return r;
}

const codec_vtable svdag_codec_legacy_ib = {
    SVDAG_COLOR_LEGACY_IB,
    SVDAG_SECTION_COLOR_LEGACY_IB,
    "legacy-ib",
    3,
    3,
    legacy_encode,
    legacy_open,
    legacy_decode_one,
    legacy_decode_sorted,
    legacy_decode_range,
    legacy_close,
    legacy_stats,
};
