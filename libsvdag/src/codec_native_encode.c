/* Encoder of the native colour codec (spec 9.6): picks the endpoint
 * precision from the bound, cuts the colours into blocks (segmentation in
 * codec_native_segment.c), fits every block exactly, optimizes the cut
 * again around the blocks whose exact error misses the bound, and writes
 * the payload, or the colours as literal blocks when that is smaller.
 *
 * Runs of NATIVE_MACRO colours are segmented independently on worker
 * threads; a run's blocks depend only on its colours, and the runs are
 * serialized in order afterwards, so the bytes are the same for any thread
 * count. */
#include "block_cut.h"
#include "codec_native.h"
#include "color_codec.h"

#include <math.h>

#define NATIVE_MACRO 65536u

/* Largest distance from an 8-bit value to its nearest expanded code. */
static uint32_t worst_channel_error(uint32_t bits) {
    uint32_t worst = 0;
    for (uint32_t v = 0; v < 256; v++) {
        uint32_t best = 255;
        for (uint32_t q = 0; q < (1u << bits); q++) {
            uint32_t e = native_expand(q, bits);
            uint32_t d = e > v ? e - v : v - e;
            if (d < best) best = d;
        }
        if (best > worst) worst = best;
    }
    return worst;
}

/* Endpoint precision (R and B get p bits, G p + 1, capped at 8): the
 * coarsest whose mean squared quantization error stays below 1/40 of the
 * squared bound and whose worst single colour still meets it, so a
 * one-colour bpw-0 block always fits (the exact fallback). A zero bound
 * gives 8 bits: exact. Measured (spec/rationale.md): full precision costs
 * only the endpoint bits but lets blocks grow, so it wins up to bounds of
 * about 0.02; coarser codes pay off only at low rates. */
static void choose_precision(uint32_t bound2, uint8_t bits[3]) {
    for (uint32_t p = NATIVE_MIN_ENDPOINT_BITS + 1; p < NATIVE_MAX_ENDPOINT_BITS; p++) {
        uint32_t g = p + 1 > NATIVE_MAX_ENDPOINT_BITS ? NATIVE_MAX_ENDPOINT_BITS : p + 1;
        double sr = 255.0 / ((1u << p) - 1), sg = 255.0 / ((1u << g) - 1);
        double mean2 = (2 * sr * sr + sg * sg) / 12.0;
        uint32_t wr = worst_channel_error(p), wg = worst_channel_error(g);
        uint32_t worst2 = 2 * wr * wr + wg * wg;
        if (mean2 <= bound2 / 40.0 && worst2 <= bound2) {
            bits[0] = bits[2] = (uint8_t)p;
            bits[1] = (uint8_t)g;
            return;
        }
    }
    bits[0] = bits[1] = bits[2] = NATIVE_MAX_ENDPOINT_BITS;
}

typedef struct native_block {
    uint32_t length;
    uint8_t kind; /* bpw 0..5, or NATIVE_LITERAL */
    uint8_t code0[3], code1[3];
} native_block;

typedef struct macro_job {
    const uint8_t *rgb; /* all colours */
    uint32_t first_macro, macro_step, macro_count;
    uint64_t count;
    const native_segment_params *seg;
    const uint8_t *bits;
    svdag_color_metric metric;
    uint32_t bound2;
    const svdag_allocator *allocator;
    /* outputs, indexed by macro */
    native_block **blocks;
    uint32_t *block_counts, *block_capacities;
    uint8_t *weights; /* count bytes: the weight of every colour */
    bool failed;
} macro_job;

/* What the fits of one worker need (block_cut's ctx). */
typedef struct fit_ctx {
    const uint8_t *bits;
    svdag_color_metric metric;
    uint32_t bound2;
    uint8_t *weights, *scratch; /* NATIVE_MAX_BLOCK_LENGTH each */
} fit_ctx;

static bool meets_bound(const native_block_fit *f, uint32_t n, svdag_color_metric metric,
                        uint32_t bound2) {
    if (metric == SVDAG_METRIC_MAX_RGB) return f->max_error <= bound2;
    return f->sse <= (uint64_t)bound2 * n;
}

/* Endpoint codes packed in a cut_block's code: code0 in bits 0-23, code1
 * in bits 24-47, a channel a byte. */
static uint64_t pack_codes(const uint8_t code0[3], const uint8_t code1[3]) {
    uint64_t v = 0;
    for (int k = 0; k < 3; k++)
        v |= (uint64_t)code0[k] << (8 * k) | (uint64_t)code1[k] << (24 + 8 * k);
    return v;
}

/* block_cut's fit: bpw 0 takes the colour the segmentation predicted with
 * (native_bpw0_colour), weighted blocks the cheap fit then the
 * least-squares refinement within the bound, a literal block is exact. */
static bool native_fit(void *ctx, const uint8_t *rgb, uint32_t n, uint32_t kind, uint64_t *code) {
    fit_ctx *c = ctx;
    native_block_fit f;
    memset(&f, 0, sizeof f);
    *code = 0;
    if (kind == NATIVE_SEG_LITERAL) return true;
    if (kind == 0) {
        native_bpw0_colour(rgb, n, c->metric, c->bits, f.code0, f.e0);
        for (uint32_t i = 0; i < n; i++) {
            uint32_t e = codec_element_error2(rgb + 3 * (size_t)i, f.e0, 3);
            f.sse += e;
            if (e > f.max_error) f.max_error = e;
        }
        *code = pack_codes(f.code0, f.code0);
        return meets_bound(&f, n, c->metric, c->bound2);
    }
    native_fit_block(rgb, n, kind, c->bits, &f, c->weights);
    uint32_t cap = c->metric == SVDAG_METRIC_MAX_RGB ? c->bound2 : UINT32_MAX;
    native_refine_block(rgb, n, kind, c->bits, cap, &f, c->weights, c->scratch);
    *code = pack_codes(f.code0, f.code1);
    return meets_bound(&f, n, c->metric, c->bound2);
}

static uint32_t descriptor_size(uint32_t length) {
    return length <= NATIVE_SHORT_LENGTHS ? 1 : (length < NATIVE_LONG_BASE ? 2 : 3);
}

/* The cut of one run as native blocks (codes unpacked, weights assigned
 * into w for the run); returns false when out of memory. */
static bool run_blocks(macro_job *j, const uint8_t *rgb, uint8_t *w, const cut_block *cut,
                       uint32_t k, native_block **list, uint32_t *count, uint32_t *capacity,
                       uint64_t *out_bits) {
    uint64_t bits = 0;
    for (uint32_t i = 0; i < k; i++) {
        const cut_block *c = &cut[i];
        uint32_t kind = c->kind == NATIVE_SEG_LITERAL ? NATIVE_LITERAL : c->kind;
        if (*count == *capacity) {
            size_t cap = *capacity;
            if (!svdag_grow(j->allocator, (void **)list, &cap, (size_t)*count + 1, sizeof **list))
                return false;
            *capacity = (uint32_t)cap;
        }
        native_block *b = &(*list)[(*count)++];
        memset(b, 0, sizeof *b);
        b->length = c->length;
        b->kind = (uint8_t)kind;
        for (int q = 0; q < 3; q++) {
            b->code0[q] = (uint8_t)(c->code >> (8 * q));
            b->code1[q] = (uint8_t)(c->code >> (24 + 8 * q));
        }
        if (kind != 0 && kind != NATIVE_LITERAL) {
            uint8_t e0[3], e1[3];
            for (int q = 0; q < 3; q++) {
                e0[q] = native_expand(b->code0[q], j->bits[q]);
                e1[q] = native_expand(b->code1[q], j->bits[q]);
            }
            uint32_t worst;
            native_block_weights(rgb + 3 * (size_t)c->start, c->length, kind, e0, e1, w + c->start,
                                 &worst);
        }
        bits += 8u * descriptor_size(c->length) + native_record_bits(j->bits, kind, c->length);
    }
    *out_bits = bits;
    return true;
}

static void encode_macros(void *arg) {
    macro_job *j = arg;
    const svdag_allocator *a = j->allocator;
    cut_scratch cs;
    /* Scratch for the longest run this stream has (small streams are
     * common: a part, a .vox model). */
    uint32_t run = j->count < NATIVE_MACRO ? (uint32_t)j->count : NATIVE_MACRO;
    bool ok = cut_scratch_init(&cs, a, run ? run : 1);
    fit_ctx fc = {j->bits, j->metric, j->bound2, svdag_alloc(a, NATIVE_MAX_BLOCK_LENGTH),
                  svdag_alloc(a, NATIVE_MAX_BLOCK_LENGTH)};
    cut_ops ops = {native_fit, &fc, NATIVE_SEG_LITERAL};
    uint8_t *alt_w = svdag_alloc(a, run ? run : 1);
    cut_block *cut = NULL, *alt_cut = NULL;
    uint32_t cut_capacity = 0, alt_cut_capacity = 0;
    native_block *alt = NULL;
    uint32_t alt_capacity = 0;
    if (!ok || !fc.weights || !fc.scratch || !alt_w) {
        j->failed = true;
        goto done;
    }
    for (uint32_t m = j->first_macro; m < j->macro_count; m += j->macro_step) {
        uint64_t base = (uint64_t)m * NATIVE_MACRO;
        uint32_t n = (uint32_t)(j->count - base < NATIVE_MACRO ? j->count - base : NATIVE_MACRO);
        const uint8_t *rgb = j->rgb + 3 * base;
        uint8_t *w = j->weights + base;
        native_block *list = NULL;
        uint32_t count = 0, capacity = 0, k = 0;
        uint64_t bits = 0;
        ok = cut_run(&ops, j->seg, rgb, n, &cs, a, &cut, &k, &cut_capacity) &&
             run_blocks(j, rgb, w, cut, k, &list, &count, &capacity, &bits);
        if (ok && cut_few_colours(rgb, n)) {
            /* Palette runs: also try trusting the bound to the exact fits
             * (no quantization estimate) and keep the cheaper cut. */
            native_segment_params flat = *j->seg;
            flat.quant_factor = 0;
            uint32_t alt_count = 0, alt_k = 0;
            uint64_t alt_bits = 0;
            ok = cut_run(&ops, &flat, rgb, n, &cs, a, &alt_cut, &alt_k, &alt_cut_capacity) &&
                 run_blocks(j, rgb, alt_w, alt_cut, alt_k, &alt, &alt_count, &alt_capacity,
                            &alt_bits);
            if (ok && alt_bits < bits) {
                native_block *t = list;
                list = alt;
                alt = t;
                uint32_t tc = capacity;
                capacity = alt_capacity;
                alt_capacity = tc;
                count = alt_count;
                memcpy(w, alt_w, n);
            }
        }
        j->blocks[m] = list; /* freed by the caller, also on failure */
        j->block_counts[m] = count;
        j->block_capacities[m] = capacity;
        if (!ok) {
            j->failed = true;
            goto done;
        }
    }
done:
    svdag_free(a, alt, sizeof *alt * alt_capacity);
    svdag_free(a, cut, sizeof *cut * cut_capacity);
    svdag_free(a, alt_cut, sizeof *alt_cut * alt_cut_capacity);
    cut_scratch_free(&cs, a);
    svdag_free(a, fc.weights, NATIVE_MAX_BLOCK_LENGTH);
    svdag_free(a, fc.scratch, NATIVE_MAX_BLOCK_LENGTH);
    svdag_free(a, alt_w, run ? run : 1);
}

/* LSB-first bit writer into a codec_buffer. */
typedef struct bit_writer {
    codec_buffer *out;
    uint64_t acc;
    uint32_t fill;
    uint64_t bits;
} bit_writer;

static void put_bits(bit_writer *w, uint32_t value, uint32_t n) {
    w->acc |= (uint64_t)value << w->fill;
    w->fill += n;
    w->bits += n;
    while (w->fill >= 8) {
        uint8_t byte = (uint8_t)w->acc;
        codec_buffer_append(w->out, &byte, 1);
        w->acc >>= 8;
        w->fill -= 8;
    }
}

static void flush_bits(bit_writer *w) {
    if (w->fill) {
        uint8_t byte = (uint8_t)w->acc;
        codec_buffer_append(w->out, &byte, 1);
    }
    w->acc = 0;
    w->fill = 0;
}

static void put_descriptor(uint8_t *d, uint32_t length, uint32_t bpw) {
    if (length <= NATIVE_SHORT_LENGTHS) {
        d[0] = (uint8_t)(bpw | ((length - 1) << 3));
    } else if (length < NATIVE_LONG_BASE) {
        d[0] = (uint8_t)(bpw | (30u << 3));
        d[1] = (uint8_t)(length - NATIVE_MEDIUM_BASE);
    } else {
        d[0] = (uint8_t)(bpw | (31u << 3));
        svdag_store16(d + 1, (uint16_t)(length - NATIVE_LONG_BASE));
    }
}

/* Pages of about NATIVE_PAGE_BLOCKS blocks (the nearest power of two in
 * colours): a random lookup walks half of them on average, and the page
 * table costs 128 / NATIVE_PAGE_BLOCKS bits a block. */
static uint32_t choose_page_shift(uint64_t count, uint64_t block_count) {
    uint32_t page_shift = NATIVE_MIN_PAGE_SHIFT;
    if (block_count) {
        double colours = NATIVE_PAGE_BLOCKS * (double)count / (double)block_count;
        while (page_shift < NATIVE_MAX_PAGE_SHIFT - 4 &&
               (double)(1u << page_shift) * 1.41421356 < colours)
            page_shift++;
    }
    return page_shift;
}

/* [NAT-005] the payload's size. */
static uint64_t payload_bytes(uint64_t count, uint32_t page_shift, uint64_t descriptor_bytes,
                              uint64_t bit_count) {
    uint64_t pages = count ? ((count - 1) >> page_shift) + 1 : 0;
    return NATIVE_HEADER_SIZE + pages * NATIVE_PAGE_ENTRY_SIZE + ((descriptor_bytes + 7) & ~7ull) +
           (((bit_count + 7) / 8 + 7) & ~7ull) + 8;
}

svdag_result native_encode_payload(const codec_encode_params *params, const uint8_t *elements,
                                   uint64_t count, codec_buffer *out, codec_encode_result *result) {
    /* Every block meets the bound: literal blocks are the exact fallback. */
    result->over_bound = 0;
    if (params->channel_count != 3 ||
        (params->metric != SVDAG_METRIC_MAX_RGB && params->metric != SVDAG_METRIC_RMS_RGB))
        return SVDAG_ERR_INVALID_ARGUMENT;
    const svdag_allocator *a = params->allocator;
    uint32_t bound2 = codec_threshold2(params->max_error);
    uint8_t bits[3];
    choose_precision(bound2, bits);

    native_segment_params seg;
    memset(&seg, 0, sizeof seg);
    seg.metric = params->metric;
    seg.bound2 = bound2;
    memcpy(seg.endpoint_bits, bits, 3);
    /* The segmentation steers weighted blocks by mean error; under a
     * per-colour bound it aims lower so that few blocks miss. */
    seg.sse_per_color = params->metric == SVDAG_METRIC_MAX_RGB ? 0.3 * bound2 : (double)bound2;
    seg.quant_factor = 0.6;
    double sr = 255.0 / ((1u << bits[0]) - 1), sg = 255.0 / ((1u << bits[1]) - 1);
    double q2 = bits[0] >= 8 ? 0.0 : (2 * sr * sr + sg * sg) / 12.0;
    seg.endpoint_quant_error = 0.5 * q2;
    seg.max_bpw = NATIVE_MAX_BPW;
    seg.literal = true;
    seg.max_length = NATIVE_MAX_BLOCK_LENGTH;
    seg.max_weighted_length = NATIVE_MAX_WEIGHTED_LENGTH;
    /* Bits of a block besides its colours' bits: descriptor (1 byte for
     * most; the two-pointer lengths are mostly medium, so count 1.5),
     * endpoints, and its share of the page table (128 bits a page of
     * NATIVE_PAGE_BLOCKS blocks). A literal block is usually long: a
     * 3-byte descriptor. */
    for (uint32_t b = 0; b <= NATIVE_MAX_BPW; b++) {
        seg.overhead[b] = 12.0 + 128.0 / NATIVE_PAGE_BLOCKS + native_endpoint_record_bits(bits, b);
        seg.inverse_levels[b] = b ? 1.0 / (double)((1u << b) - 1u) : 0.0;
    }
    seg.overhead[NATIVE_SEG_LITERAL] = 24.0 + 128.0 / NATIVE_PAGE_BLOCKS;

    uint64_t macro_count64 = count ? (count - 1) / NATIVE_MACRO + 1 : 0;
    if (macro_count64 > UINT32_MAX) return SVDAG_ERR_LIMIT_EXCEEDED;
    uint32_t macro_count = (uint32_t)macro_count64;
    svdag_result r = SVDAG_OK;
    native_block **blocks = svdag_calloc(a, macro_count ? macro_count : 1, sizeof *blocks);
    uint32_t *block_counts = svdag_calloc(a, macro_count ? macro_count : 1, sizeof *block_counts);
    uint32_t *block_capacities =
        svdag_calloc(a, macro_count ? macro_count : 1, sizeof *block_capacities);
    uint8_t *weights = svdag_alloc(a, count ? (size_t)count : 1);
    if (!blocks || !block_counts || !block_capacities || !weights) {
        r = SVDAG_ERR_OUT_OF_MEMORY;
        goto done;
    }
    uint32_t threads = params->thread_count;
    if (threads > macro_count) threads = macro_count;
    if (threads < 1) threads = 1;
    if (threads > SVDAG_MAX_THREADS) threads = SVDAG_MAX_THREADS;
    macro_job jobs[SVDAG_MAX_THREADS];
    for (uint32_t t = 0; t < threads; t++) {
        jobs[t] = (macro_job){elements,
                              t,
                              threads,
                              macro_count,
                              count,
                              &seg,
                              bits,
                              params->metric,
                              bound2,
                              a,
                              blocks,
                              block_counts,
                              block_capacities,
                              weights,
                              false};
    }
    if (macro_count) svdag_parallel_run(threads, encode_macros, jobs, sizeof *jobs);
    for (uint32_t t = 0; t < threads; t++)
        if (jobs[t].failed) r = SVDAG_ERR_OUT_OF_MEMORY;
    if (r) goto done;

    /* Sizes, then the payload: header, page table, descriptors, bits. */
    uint64_t block_count = 0, descriptor_bytes = 0, bit_count = 0;
    for (uint32_t m = 0; m < macro_count; m++) {
        block_count += block_counts[m];
        for (uint32_t i = 0; i < block_counts[m]; i++) {
            const native_block *b = &blocks[m][i];
            descriptor_bytes += descriptor_size(b->length);
            bit_count += native_record_bits(bits, b->kind, b->length);
        }
    }
    uint32_t page_shift = choose_page_shift(count, block_count);
    /* [CSTR-006] the exact fallback for the whole chunk: one literal block per run,
     * when that is smaller (colours that no block shares, or a bound so
     * tight that every colour is its own block). So a payload is never
     * larger than the colours as they are plus its fixed costs. */
    uint64_t literal_descriptors = 0;
    for (uint32_t m = 0; m < macro_count; m++) {
        uint64_t n = count - (uint64_t)m * NATIVE_MACRO < NATIVE_MACRO
                         ? count - (uint64_t)m * NATIVE_MACRO
                         : NATIVE_MACRO;
        literal_descriptors += descriptor_size((uint32_t)n);
    }
    uint32_t literal_shift = choose_page_shift(count, macro_count);
    if (payload_bytes(count, literal_shift, literal_descriptors, count * NATIVE_LITERAL_BITS) <
        payload_bytes(count, page_shift, descriptor_bytes, bit_count)) {
        for (uint32_t m = 0; m < macro_count; m++) {
            uint64_t n = count - (uint64_t)m * NATIVE_MACRO < NATIVE_MACRO
                             ? count - (uint64_t)m * NATIVE_MACRO
                             : NATIVE_MACRO;
            blocks[m][0] = (native_block){(uint32_t)n, NATIVE_LITERAL, {0, 0, 0}, {0, 0, 0}};
            block_counts[m] = 1;
        }
        block_count = macro_count;
        descriptor_bytes = literal_descriptors;
        bit_count = count * NATIVE_LITERAL_BITS;
        page_shift = literal_shift;
    }
    if (descriptor_bytes > UINT32_MAX) {
        r = SVDAG_ERR_LIMIT_EXCEEDED; /* [NAT-008] page entries hold u32 descriptor offsets */
        goto done;
    }
    uint64_t page_count = count ? ((count - 1) >> page_shift) + 1 : 0;
    uint8_t *h = codec_buffer_append(out, NULL, NATIVE_HEADER_SIZE);
    if (h) {
        h[0] = bits[0];
        h[1] = bits[1];
        h[2] = bits[2];
        h[3] = (uint8_t)page_shift;
        svdag_store64(h + 8, block_count);
        svdag_store64(h + 16, descriptor_bytes);
        svdag_store64(h + 24, bit_count);
    }
    size_t pages_at = out->size;
    codec_buffer_append(out, NULL, (size_t)page_count * NATIVE_PAGE_ENTRY_SIZE);
    size_t desc_at = out->size;
    codec_buffer_append(out, NULL, (size_t)descriptor_bytes);
    codec_buffer_pad8(out);
    if (out->failed) {
        r = SVDAG_ERR_OUT_OF_MEMORY;
        goto done;
    }
    bit_writer bw = {out, 0, 0, 0};
    uint64_t position = 0, bit_offset = 0, desc_offset = 0, next_page = 0;
    for (uint32_t m = 0; m < macro_count; m++) {
        for (uint32_t i = 0; i < block_counts[m]; i++) {
            const native_block *b = &blocks[m][i];
            /* Pages whose first colour falls in this block point at it. */
            while (next_page < page_count && (next_page << page_shift) < position + b->length) {
                if (!out->failed) {
                    uint8_t *e = out->data + pages_at + next_page * NATIVE_PAGE_ENTRY_SIZE;
                    svdag_store64(e, bit_offset);
                    svdag_store32(e + 8, (uint32_t)desc_offset);
                    svdag_store32(e + 12, (uint32_t)((next_page << page_shift) - position));
                }
                next_page++;
            }
            if (!out->failed) put_descriptor(out->data + desc_at + desc_offset, b->length, b->kind);
            desc_offset += descriptor_size(b->length);
            if (b->kind == NATIVE_LITERAL) {
                /* [NAT-012] the colours as they are, R, G, B of 8 bits. */
                const uint8_t *c = elements + 3 * position;
                for (uint32_t x = 0; x < 3 * b->length; x++) put_bits(&bw, c[x], 8);
            } else {
                for (int k = 0; k < 3; k++) put_bits(&bw, b->code0[k], bits[k]);
                if (b->kind) {
                    for (int k = 0; k < 3; k++) put_bits(&bw, b->code1[k], bits[k]);
                    const uint8_t *w = weights + position;
                    for (uint32_t c = 0; c < b->length; c++) put_bits(&bw, w[c], b->kind);
                }
            }
            bit_offset += native_record_bits(bits, b->kind, b->length);
            position += b->length;
        }
    }
    flush_bits(&bw);
    codec_buffer_pad8(out);
    codec_buffer_append(out, NULL, 8); /* [NAT-005] slack for unchecked loads */
    if (out->failed) r = SVDAG_ERR_OUT_OF_MEMORY;
done:
    if (blocks && block_capacities)
        for (uint32_t m = 0; m < macro_count; m++)
            svdag_free(a, blocks[m], sizeof **blocks * block_capacities[m]);
    svdag_free(a, blocks, sizeof *blocks * (macro_count ? macro_count : 1));
    svdag_free(a, block_counts, sizeof *block_counts * (macro_count ? macro_count : 1));
    svdag_free(a, block_capacities, sizeof *block_capacities * (macro_count ? macro_count : 1));
    svdag_free(a, weights, count ? (size_t)count : 1);
    return r;
}
