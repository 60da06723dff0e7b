/* The fixed-ia colour codec (spec 9.5): paper IA's blocks with a fixed
 * number of bits per weight for the whole chunk. Block headers are fixed
 * size (a u32 start index and a u32 RGB565 endpoint pair), found by binary
 * search; the weight of element i is read directly at bit i * bpw.
 *
 * Encoder (the published method): every colour starts as its own block;
 * each pass merges each block with its left or right neighbour, whichever
 * gives the lower error, while the merged block stays within the bound;
 * passes repeat until none merges. Endpoints are the least-squares line's
 * extremes (codec_fit_line). Merging stays inside segments of 2^14 colours,
 * which are encoded in parallel, so the bytes do not depend on the thread
 * count. */
#include "color_codec.h"

#include <math.h>

#define SEGMENT 16384u
#define DEFAULT_BPW 2u

/* The block holding every 256th colour, so that a lookup searches a few
 * starts rather than all of them (a decoder aid, not part of the format). */
#define COARSE_SHIFT 8u

typedef struct fixed_state {
    const uint8_t *starts, *endpoints, *weights;
    uint64_t block_count, element_count;
    uint32_t bpw, d;
    uint64_t recip;
    uint32_t *coarse; /* coarse_count entries */
    uint64_t coarse_count;
} fixed_state;

static inline uint32_t start_at(const fixed_state *s, uint64_t k) {
    return svdag_load32(s->starts + 4 * k);
}

/* [FIA-010] element i of block k: c = lerp(e0, e1, w / (2^bpw - 1)) with the
 * weight at bit i * bpw, reconstructed as legacy-ib's [LEG-021]. */
static inline void decode_at(const fixed_state *s, uint64_t k, uint64_t index, uint8_t *out) {
    uint8_t e0[3], e1[3];
    codec_line_endpoints(svdag_load32(s->endpoints + 4 * k), e0, e1);
    uint32_t w = codec_read_bits_msb(s->weights, index * s->bpw, s->bpw);
    for (int c = 0; c < 3; c++) out[c] = codec_lerp8_fast(e0[c], e1[c], w, s->d, s->recip);
}

static inline uint64_t search(const fixed_state *s, uint64_t lo, uint64_t hi, uint64_t index) {
    while (hi - lo > 1) {
        uint64_t mid = lo + (hi - lo) / 2;
        if (start_at(s, mid) <= index)
            lo = mid;
        else
            hi = mid;
    }
    return lo;
}

static inline uint64_t find(const fixed_state *s, uint64_t index) {
    uint64_t j = index >> COARSE_SHIFT;
    uint64_t lo = s->coarse[j];
    uint64_t hi = j + 1 < s->coarse_count ? (uint64_t)s->coarse[j + 1] + 1 : s->block_count;
    if (hi > s->block_count) hi = s->block_count;
    return search(s, lo, hi, index);
}

static void fixed_decode_one(const void *state, uint64_t index, uint8_t *out) {
    const fixed_state *s = state;
    decode_at(s, find(s, index), index, out);
}

static void fixed_decode_sorted(const void *state, const uint64_t *indices, size_t count,
                                uint8_t *out, codec_cursor *cursor) {
    const fixed_state *s = state;
    uint64_t k = cursor->block < s->block_count ? cursor->block : 0;
    for (size_t i = 0; i < count; i++) {
        uint64_t index = indices[i];
        if (start_at(s, k) <= index) {
            if (k + 1 < s->block_count && start_at(s, k + 1) <= index) {
                k++;
                if (k + 1 < s->block_count && start_at(s, k + 1) <= index) {
                    uint64_t f = find(s, index);
                    k = f > k ? f : search(s, k + 1, s->block_count, index);
                }
            }
        } else {
            k = find(s, index);
        }
        decode_at(s, k, index, out + 3 * i);
    }
    cursor->block = k;
}

static void fixed_decode_range(const void *state, uint64_t first, uint64_t count, uint8_t *out) {
    const fixed_state *s = state;
    if (!count) return;
    uint64_t k = find(s, first);
    uint64_t index = first, stop = first + count;
    while (index < stop) {
        uint64_t end = k + 1 < s->block_count ? start_at(s, k + 1) : s->element_count;
        if (end > stop) end = stop;
        uint8_t e0[3], e1[3], palette[256][3];
        codec_line_endpoints(svdag_load32(s->endpoints + 4 * k), e0, e1);
        if (end - index > s->d) {
            for (uint32_t w = 0; w <= s->d; w++)
                for (int c = 0; c < 3; c++)
                    palette[w][c] = codec_lerp8_fast(e0[c], e1[c], w, s->d, s->recip);
            for (; index < end; index++)
                memcpy(out + 3 * (index - first),
                       palette[codec_read_bits_msb(s->weights, index * s->bpw, s->bpw)], 3);
        } else {
            for (; index < end; index++) decode_at(s, k, index, out + 3 * (index - first));
        }
        k++;
    }
}

static uint64_t at(const codec_open_params *p, uint64_t k) {
    return p->file_offset == UINT64_MAX ? UINT64_MAX : p->file_offset + k;
}

static svdag_result fixed_open(const codec_open_params *p, const uint8_t *d, uint64_t size,
                               void **out_state, svdag_error *e) {
    *out_state = NULL;
    if (size < SVDAG_FIXED_PAYLOAD_HEADER_SIZE)
        return svdag_fail(e, SVDAG_ERR_MALFORMED, "FIA-001", at(p, 0),
                          "fixed-ia payload shorter than its header");
    uint32_t bpw = svdag_load32(d);
    uint64_t blocks = svdag_load64(d + 8), n = p->element_count;
    if (bpw < 1 || bpw > SVDAG_FIXED_MAX_BPW || svdag_load32(d + 4))
        return svdag_fail(e, SVDAG_ERR_MALFORMED, "FIA-001", at(p, 0),
                          "fixed-ia header: %u bits per weight (1..8), reserved %u", bpw,
                          svdag_load32(d + 4));
    if (n > (uint64_t)UINT32_MAX + 1)
        return svdag_fail(e, SVDAG_ERR_MALFORMED, "FIA-001", at(p, 0),
                          "fixed-ia chunk of %llu elements (at most 2^32)", (unsigned long long)n);
    uint64_t room = size - SVDAG_FIXED_PAYLOAD_HEADER_SIZE;
    uint64_t words = (n * bpw + 31) / 32;
    /* [FIA-002] exact size, each count bounded before use [LIM-001]. */
    if (blocks > room / 8 || words > (room - 8 * blocks) / 4 ||
        ((SVDAG_FIXED_PAYLOAD_HEADER_SIZE + 8 * blocks + 4 * words + 7) & ~(uint64_t)7) != size)
        return svdag_fail(e, SVDAG_ERR_MALFORMED, "FIA-002", at(p, 8),
                          "fixed-ia payload of %llu bytes for %llu blocks and %llu colours",
                          (unsigned long long)size, (unsigned long long)blocks,
                          (unsigned long long)n);
    uint64_t used = SVDAG_FIXED_PAYLOAD_HEADER_SIZE + 8 * blocks + 4 * words;
    for (uint64_t i = used; i < size; i++)
        if (d[i])
            return svdag_fail(e, SVDAG_ERR_MALFORMED, "FIA-002", at(p, i),
                              "non-zero padding after the weights");
    fixed_state s;
    s.starts = d + SVDAG_FIXED_PAYLOAD_HEADER_SIZE;
    s.endpoints = s.starts + 4 * blocks;
    s.weights = s.endpoints + 4 * blocks;
    s.block_count = blocks;
    s.element_count = n;
    s.bpw = bpw;
    s.d = (1u << bpw) - 1;
    s.recip = codec_recip(s.d);
    /* [FIA-003] starts: 0 first, strictly increasing, below the count. */
    if ((n > 0) != (blocks > 0))
        return svdag_fail(e, SVDAG_ERR_MALFORMED, "FIA-003", at(p, 8),
                          "%llu blocks for %llu colours", (unsigned long long)blocks,
                          (unsigned long long)n);
    for (uint64_t k = 0; k < blocks; k++) {
        uint64_t v = start_at(&s, k);
        if ((k == 0 && v != 0) || (k > 0 && v <= start_at(&s, k - 1)) || v >= n)
            return svdag_fail(e, SVDAG_ERR_MALFORMED, "FIA-003",
                              at(p, SVDAG_FIXED_PAYLOAD_HEADER_SIZE + 4 * k),
                              "block %llu starts at %llu: not after the block before it or "
                              "past the %llu colours",
                              (unsigned long long)k, (unsigned long long)v, (unsigned long long)n);
    }
    fixed_state *st = svdag_alloc(p->allocator, sizeof *st);
    if (!st) return SVDAG_ERR_OUT_OF_MEMORY;
    *st = s;
    /* 4 bytes per 256 colours against at least bpw / 8 bytes per colour of
     * payload: a constant times the payload [LIM-002]. */
    st->coarse_count = n ? ((n - 1) >> COARSE_SHIFT) + 1 : 1;
    st->coarse = svdag_alloc(p->allocator, (size_t)st->coarse_count * sizeof *st->coarse);
    if (!st->coarse) {
        svdag_free(p->allocator, st, sizeof *st);
        return SVDAG_ERR_OUT_OF_MEMORY;
    }
    uint64_t k = 0;
    for (uint64_t j = 0; j < st->coarse_count; j++) {
        uint64_t at = j << COARSE_SHIFT;
        while (k + 1 < blocks && start_at(st, k + 1) <= at) k++;
        st->coarse[j] = (uint32_t)k;
    }
    *out_state = st;
    return SVDAG_OK;
}

static void fixed_close(const svdag_allocator *a, void *state) {
    fixed_state *s = state;
    if (!s) return;
    svdag_free(a, s->coarse, (size_t)s->coarse_count * sizeof *s->coarse);
    svdag_free(a, s, sizeof *s);
}

static void fixed_stats(const void *state, codec_stats *out) {
    const fixed_state *s = state;
    memset(out, 0, sizeof *out);
    out->block_count = s->block_count;
    out->blocks_by_bpw[s->bpw] = s->block_count;
    out->header_bits = 8 * (SVDAG_FIXED_PAYLOAD_HEADER_SIZE + 8 * s->block_count);
    out->weight_bits = (s->element_count * s->bpw + 31) / 32 * 32;
}

/* ---- encoder --------------------------------------------------------- */

typedef struct merge_block {
    uint32_t start, length; /* within the segment */
    uint32_t endpoints;
    uint32_t pass; /* the pass that last changed it */
} merge_block;

/* Two neighbours that neither of the last two passes changed were already
 * tried together in the pass before and failed: the same colours give the
 * same fit, so they are not tried again. */
static inline bool worth_trying(const merge_block *a, const merge_block *b, uint32_t pass) {
    return a->pass + 2 > pass || b->pass + 2 > pass;
}

typedef struct fixed_job {
    const codec_encode_params *p;
    const uint8_t *colors;
    uint64_t count;
    uint64_t seg_begin, seg_end;
    merge_block *blocks;    /* SEGMENT per segment of the job */
    uint32_t *block_counts; /* per segment (global array) */
    merge_block *scratch;
    uint32_t *floor2; /* SEGMENT: each colour's error in a block of its own */
    uint32_t bpw;
    codec_prefix prefix;
} fixed_job;

/* Error of a fit for choosing between the two neighbours: the metric's
 * own measure (largest, or mean, squared error). */
static double fit_error(const codec_bound *b, const codec_line_fit *f, uint32_t n) {
    return b->metric == SVDAG_METRIC_MAX_RGB ? (double)f->max2 : (double)f->sum2 / n;
}

static uint32_t merge_segment(const uint8_t *c, uint32_t n, uint32_t bpw, const codec_bound *bound,
                              merge_block *blocks, merge_block *scratch,
                              const codec_prefix *prefix) {
    codec_line_fit fit;
    codec_bound single = *bound;
    single.floor2 = NULL;
    for (uint32_t i = 0; i < n; i++) {
        codec_fit_line(c + 3 * i, 1, bpw, &single, &fit);
        blocks[i] = (merge_block){i, 1, fit.endpoints, 1};
    }
    uint32_t count = n, pass = 1;
    bool merged = true;
    while (merged) {
        merged = false;
        pass++;
        uint32_t out = 0;
        /* The right-hand fit of a block that is then kept as it is, is the
         * left-hand fit of the next block: reuse it. */
        codec_line_fit carried;
        bool carried_ok = false, carried_valid = false;
        for (uint32_t i = 0; i < count; i++) {
            merge_block cur = blocks[i];
            codec_line_fit fl = {0, 0, 0}, fr = {0, 0, 0};
            bool left = false;
            /* A block merges at most once per pass, so blocks about double
             * per pass and a pass costs O(n) colour evaluations, not O(L^2)
             * for a run of L similar colours. */
            if (out > 0 && scratch[out - 1].pass != pass) {
                if (carried_valid) {
                    left = carried_ok;
                    fl = carried;
                } else if (worth_trying(&scratch[out - 1], &cur, pass)) {
                    left =
                        codec_fit_line_run(c, prefix, scratch[out - 1].start,
                                           scratch[out - 1].length + cur.length, bpw, bound, &fl);
                }
            }
            bool right = i + 1 < count && worth_trying(&cur, &blocks[i + 1], pass) &&
                         codec_fit_line_run(c, prefix, cur.start, cur.length + blocks[i + 1].length,
                                            bpw, bound, &fr);
            carried_valid = false;
            if (left && right) {
                if (fit_error(bound, &fl, scratch[out - 1].length + cur.length) <=
                    fit_error(bound, &fr, cur.length + blocks[i + 1].length))
                    right = false;
                else
                    left = false;
            }
            if (left) {
                scratch[out - 1].length += cur.length;
                scratch[out - 1].endpoints = fl.endpoints;
                scratch[out - 1].pass = pass;
                merged = true;
            } else if (right) {
                scratch[out++] =
                    (merge_block){cur.start, cur.length + blocks[i + 1].length, fr.endpoints, pass};
                i++;
                merged = true;
            } else {
                scratch[out++] = cur;
                if (i + 1 < count) {
                    carried = fr;
                    carried_ok = false; /* right failed (else it would merge) */
                    carried_valid = true;
                }
            }
        }
        memcpy(blocks, scratch, out * sizeof *blocks);
        count = out;
    }
    return count;
}

/* Bits of a segment of n colours in `blocks` blocks (8-byte header each). */
static inline uint64_t segment_bits(uint32_t blocks, uint32_t n, uint32_t bpw) {
    return 64ull * blocks + (uint64_t)bpw * n;
}

static void encode_segments(void *arg) {
    fixed_job *j = arg;
    codec_bound bound;
    codec_bound_init(&bound, j->p->metric, j->p->max_error);
    for (uint64_t g = j->seg_begin; g < j->seg_end; g++) {
        uint32_t n =
            (uint32_t)(j->count - g * SEGMENT < SEGMENT ? j->count - g * SEGMENT : SEGMENT);
        const uint8_t *c = j->colors + 3 * g * SEGMENT;
        merge_block *blocks = j->blocks + (g - j->seg_begin) * SEGMENT;
        codec_prefix_build(&j->prefix, c, n);
        /* Each colour's floor: the error of a block of its own, the best
         * RGB565 endpoints allow. A colour whose floor is above the bound
         * (the bound is below the endpoints' precision) keeps that error
         * and still merges with colours it fits as well. */
        codec_line_fit fit;
        for (uint32_t i = 0; i < n; i++) {
            codec_fit_line(c + 3 * i, 1, j->bpw, &bound, &fit);
            j->floor2[i] = (uint32_t)fit.sum2; /* one colour: at most 3 * 255^2 */
        }
        codec_bound b = bound;
        b.floor2 = j->floor2;
        uint32_t count = merge_segment(c, n, j->bpw, &b, blocks, j->scratch, &j->prefix);
        /* [CSTR-006] the size obligation (color_codec.h): at most the raw colours'
         * 24 bits each, or one block. Where the bound asks for more (colours
         * too varied for it), the smallest bound that fits, by bisection
         * (the sqrt(3) bound holds every colour: one block). */
        uint64_t budget = 24ull * n;
        if (budget < segment_bits(1, n, j->bpw)) budget = segment_bits(1, n, j->bpw);
        if (segment_bits(count, n, j->bpw) > budget) {
            /* Over the whole range, not from the bound asked: every bound
             * below the threshold then gives the same cut. */
            double lo = 0, hi = sqrt(3.0);
            for (int it = 0; it < 16; it++) {
                double mid = 0.5 * (lo + hi);
                codec_bound_init(&b, j->p->metric, mid);
                b.floor2 = j->floor2;
                uint32_t k = merge_segment(c, n, j->bpw, &b, blocks, j->scratch, &j->prefix);
                if (segment_bits(k, n, j->bpw) <= budget)
                    hi = mid;
                else
                    lo = mid;
            }
            codec_bound_init(&b, j->p->metric, hi);
            b.floor2 = j->floor2;
            count = merge_segment(c, n, j->bpw, &b, blocks, j->scratch, &j->prefix);
        }
        j->block_counts[g] = count;
    }
}

static svdag_result fixed_encode(const codec_encode_params *p, const uint8_t *colors,
                                 uint64_t count, codec_buffer *out, codec_encode_result *result) {
    uint32_t bpw = p->bits_per_weight ? p->bits_per_weight : DEFAULT_BPW;
    if (p->channel_count != 3 || bpw > SVDAG_FIXED_MAX_BPW || count > (uint64_t)UINT32_MAX + 1)
        return SVDAG_ERR_INVALID_ARGUMENT;
    const svdag_allocator *a = p->allocator;
    uint64_t segs = count ? (count - 1) / SEGMENT + 1 : 0;
    uint32_t threads = p->thread_count;
    if (threads > segs) threads = segs ? (uint32_t)segs : 1;
    fixed_job jobs[SVDAG_MAX_THREADS];
    memset(jobs, 0, sizeof jobs);
    uint32_t *block_counts = svdag_calloc(a, segs ? segs : 1, sizeof *block_counts);
    merge_block *blocks = svdag_alloc(a, (segs ? segs : 1) * SEGMENT * sizeof *blocks);
    svdag_result r = block_counts && blocks ? SVDAG_OK : SVDAG_ERR_OUT_OF_MEMORY;
    for (uint32_t t = 0; t < threads && !r; t++) {
        fixed_job *j = &jobs[t];
        *j = (fixed_job){
            p,    colors, count, segs * t / threads, segs * (t + 1) / threads, NULL, block_counts,
            NULL, NULL,   bpw,   {NULL, 0}};
        j->blocks = blocks + j->seg_begin * SEGMENT;
        j->scratch = svdag_alloc(a, SEGMENT * sizeof *j->scratch);
        j->floor2 = svdag_alloc(a, SEGMENT * sizeof *j->floor2);
        if (!j->scratch || !j->floor2 || !codec_prefix_init(&j->prefix, a, SEGMENT))
            r = SVDAG_ERR_OUT_OF_MEMORY;
    }
    if (!r && segs) svdag_parallel_run(threads, encode_segments, jobs, sizeof *jobs);
    if (!r) {
        uint64_t total = 0;
        for (uint64_t g = 0; g < segs; g++) total += block_counts[g];
        uint64_t words = (count * bpw + 31) / 32;
        size_t base = out->size;
        codec_buffer_put32(out, bpw);
        codec_buffer_put32(out, 0);
        codec_buffer_put64(out, total);
        codec_buffer_append(out, NULL, (size_t)(8 * total + 4 * words));
        codec_buffer_pad8(out);
        if (out->failed) {
            r = SVDAG_ERR_OUT_OF_MEMORY;
        } else {
            uint8_t *starts = out->data + base + SVDAG_FIXED_PAYLOAD_HEADER_SIZE;
            uint8_t *ends = starts + 4 * total, *weights = ends + 4 * total;
            uint32_t d = (1u << bpw) - 1;
            uint64_t k = 0;
            codec_bound bound;
            codec_bound_init(&bound, p->metric, p->max_error);
            for (uint64_t g = 0; g < segs; g++) {
                const merge_block *b = blocks + g * SEGMENT;
                for (uint32_t i = 0; i < block_counts[g]; i++, k++) {
                    uint64_t s0 = g * SEGMENT + b[i].start;
                    svdag_store32(starts + 4 * k, (uint32_t)s0);
                    svdag_store32(ends + 4 * k, b[i].endpoints);
                    uint8_t e0[3], e1[3];
                    codec_line_endpoints(b[i].endpoints, e0, e1);
                    uint64_t sum2 = 0;
                    for (uint32_t x = 0; x < b[i].length; x++) {
                        uint32_t e2;
                        uint32_t w = codec_line_weight(colors + 3 * (s0 + x), e0, e1, d, &e2);
                        codec_put_bits_msb(weights, (s0 + x) * bpw, w, bpw);
                        sum2 += e2;
                        if (p->metric == SVDAG_METRIC_MAX_RGB && e2 > bound.max2)
                            result->over_bound++;
                    }
                    if (p->metric == SVDAG_METRIC_RMS_RGB &&
                        !codec_bound_ok_sum(&bound, sum2, b[i].length))
                        result->over_bound += b[i].length;
                }
            }
        }
    }
    for (uint32_t t = 0; t < threads; t++) {
        if (jobs[t].scratch) svdag_free(a, jobs[t].scratch, SEGMENT * sizeof *jobs[t].scratch);
        if (jobs[t].floor2) svdag_free(a, jobs[t].floor2, SEGMENT * sizeof *jobs[t].floor2);
        codec_prefix_free(&jobs[t].prefix, a);
    }
    if (blocks) svdag_free(a, blocks, (segs ? segs : 1) * SEGMENT * sizeof *blocks);
    if (block_counts) svdag_free(a, block_counts, (segs ? segs : 1) * sizeof *block_counts);
    return r;
}

const codec_vtable svdag_codec_fixed_ia = {
    SVDAG_COLOR_FIXED_IA,
    SVDAG_SECTION_COLOR_FIXED_IA,
    "fixed-ia",
    3,
    3,
    fixed_encode,
    fixed_open,
    fixed_decode_one,
    fixed_decode_sorted,
    fixed_decode_range,
    fixed_close,
    fixed_stats,
};
