/*
 * color_codec.h - the internal interface every block colour codec implements
 * (legacy-ib, fixed-ia, native), and the framework services they share.
 * Not installed. Spec: svdag-format.md section 9 (coded attribute streams).
 *
 * ------------------------------------------------------------------------
 * WHAT A CODEC IS
 * ------------------------------------------------------------------------
 * A codec turns `count` elements of `channel_count` u8 channels (element i =
 * bytes [i*channel_count, (i+1)*channel_count) of the input, in attribute
 * order: Morton order, or pre-order with LOD, spec 7.4) into one CHUNK
 * PAYLOAD: a self-contained byte string that decodes those elements with
 * element indices 0..count-1 local to the chunk. The framework
 * (color_codec.c) does everything around it:
 *
 *   - the 32-byte coded-stream header of the section (channel count,
 *     semantic, element count, chunk count) [CSTR-001];
 *   - splitting a stream into chunks for the chunk index (section type
 *     0x0038), optional zstd per chunk, and chunk checksums [CHK-...];
 *   - mapping a global element index to (chunk, local index), checking
 *     every index against the element count before it reaches a codec
 *     [ATTR-001], and copying results to the caller;
 *   - the threshold search for a target rate, the thread count.
 *
 * So a codec never sees the container, never sees zstd, and never sees an
 * index outside [0, count) of its own chunk.
 *
 * ------------------------------------------------------------------------
 * THE CONTRACT
 * ------------------------------------------------------------------------
 * encode   Pure function of (params, elements): the same bytes for any
 *          params->thread_count [determinism is tested with 1, 2, 3, 7
 *          threads]. Appends the payload to *out (codec_buffer_* helpers
 *          below; they track allocation failure). Two obligations, in this
 *          order of precedence:
 *          1. SIZE [CSTR-006]: the payload is never larger than the
 *             elements as they are (count * channel_count bytes) plus the
 *             codec's fixed costs (its header, one table entry per macro
 *             block or page, one block, padding: spec 9.4-9.6, "Size
 *             against raw"), tested on every shared model.
 *          2. BOUND: for every element, codec_element_error(metric,
 *             original, DECODED) <= max_error, where DECODED is what this
 *             codec's own decode_one returns - i.e. evaluate the error on
 *             the exact integer reconstruction, not on unquantized
 *             endpoints. native meets it always (literal blocks). An
 *             element the representation cannot bring within the bound
 *             (fixed-ia's RGB565 lines) gets the smallest error a block of
 *             its own gives it, and a block of such elements may merge at
 *             those errors; where meeting the bound would break the size
 *             obligation (legacy-ib, fixed-ia on noisy colours at tight
 *             bounds), the codec relaxes the bound of that macro block or
 *             segment just enough to fit.
 *          Every element left above the bound is counted in
 *          result->over_bound, which the framework reports to the caller.
 *          RATE: the payload does not grow as max_error grows (to within
 *          0.5%: test_codec_bounds over a ladder of bounds on every shared
 *          model; the cuts are optimal over the candidates they verified,
 *          and a looser bound changes which ones get verified).
 *          Returns SVDAG_ERR_OUT_OF_MEMORY or SVDAG_ERR_INVALID_ARGUMENT
 *          (e.g. unsupported channel count or metric), never a partial
 *          success.
 *
 * open     Validates a payload COMPLETELY (untrusted input: every count
 *          against the payload size before it is multiplied or used, every
 *          offset, every order rule) and builds a decoder state. After a
 *          successful open, decode_* MUST be memory-safe for every local
 *          index in [0, element_count): all checks happen here, so the
 *          decoders have no failure path and no per-call bounds checks
 *          beyond what the data layout implies. Errors: svdag_fail(e,
 *          SVDAG_ERR_MALFORMED, "<RULE-ID>", offset, ...) with the rule id
 *          of the spec rule broken and the absolute file offset of the
 *          offending field when params->file_offset != UINT64_MAX
 *          (payload byte k is at file_offset + k), else UINT64_MAX (a
 *          zstd-compressed chunk: the framework substitutes the chunk's
 *          offset). The payload memory outlives the state (the state may
 *          point into it). Allocate only through params->allocator, at
 *          most a constant times the payload size [LIM-002].
 *
 * decoders       Produce exactly the bytes of the spec's reconstruction
 *                rules, in integer arithmetic [CSTR-005].
 *
 * decode_one     Element `index` (local, < element_count) into out
 *                (channel_count bytes). Thread-safe: the state is read-only.
 *
 * decode_sorted  count elements at indices[0..count) into out
 *                (count * channel_count bytes, packed). Indices are
 *                usually non-decreasing (queries sorted by Morton order),
 *                but correctness must not depend on it. The rule (paper II,
 *                DESIGN.md 5): keep a cursor on the block of the previous
 *                index; for the next index, check the cursor's block, then
 *                the next block; only when neither holds it, binary search
 *                from the cursor as the lower bound (or from 0 when the
 *                index is below the cursor's block). The cursor persists
 *                across calls (the framework passes the same one for one
 *                batch; a zeroed cursor means "start of the chunk").
 *
 * decode_range   count consecutive elements from `first` into out: the
 *                whole-stream path, block by block without any search.
 *
 * close          Frees the state (NULL-safe).
 *
 * stats          Optional (may be NULL): fills block/bit statistics for
 *                `svdag info` and the benchmarks.
 *
 * ------------------------------------------------------------------------
 * ADDING A CODEC
 * ------------------------------------------------------------------------
 * 1. Implement the functions below in libsvdag/src/codec_<name>.c and
 *    define `const codec_vtable svdag_codec_<name>` there (see
 *    codec_legacy_ib.c for a complete example); list the file in
 *    libsvdag/CMakeLists.txt.
 * 2. Return it from codec_for_id and codec_for_section_type.
 * 3. Spec: a section of svdag-format.md with its rule ids, each MUST cited
 *    at its check in the codec's source.
 */
#ifndef SVDAG_COLOR_CODEC_H
#define SVDAG_COLOR_CODEC_H

#include "internal.h"

/* ---- growable output buffer ---------------------------------------- */
typedef struct codec_buffer {
    const svdag_allocator *allocator;
    uint8_t *data;
    size_t size, capacity;
    bool failed; /* an allocation failed; data is incomplete */
} codec_buffer;

/* Appends n bytes (copies bytes when non-NULL, else zero-fills) and
 * returns a pointer to them, or NULL (and sets failed) when out of memory.
 * The pointer is valid until the next append. */
uint8_t *codec_buffer_append(codec_buffer *b, const void *bytes, size_t n);
static inline void codec_buffer_put32(codec_buffer *b, uint32_t v) {
    uint8_t *p = codec_buffer_append(b, NULL, 4);
    if (p) svdag_store32(p, v);
}
static inline void codec_buffer_put64(codec_buffer *b, uint64_t v) {
    uint8_t *p = codec_buffer_append(b, NULL, 8);
    if (p) svdag_store64(p, v);
}
/* Zero bytes up to a multiple of 8 of the size. */
void codec_buffer_pad8(codec_buffer *b);
void codec_buffer_free(codec_buffer *b);

/* ---- error metrics --------------------------------------------------- */
/* The error of one element: a decoded value d against the original o,
 * both channel_count u8 channels, in the unit of max_error:
 *   SVDAG_METRIC_MAX_RGB: Euclidean distance of the values normalized to
 *     [0, 1] (c / 255), over all channels: sqrt(sum ((o - d) / 255)^2).
 *     The published legacy encoder's metric (threshold 0.05 in its demo).
 *   SVDAG_METRIC_RMS_RGB: the same distance, but the bound applies to the
 *     root mean square over each block, not to every element (codecs that
 *     support it say so; the per-element function is the same).
 * Codecs compare squared values against max_error^2 to skip the sqrt:
 * codec_element_error2 returns sum ((o - d))^2 in 8-bit units, and
 * codec_threshold2 converts max_error to the same scale. */
static inline uint32_t codec_element_error2(const uint8_t *o, const uint8_t *d, uint32_t channels) {
    uint32_t s = 0;
    for (uint32_t c = 0; c < channels; c++) {
        int v = (int)o[c] - (int)d[c];
        s += (uint32_t)(v * v);
    }
    return s;
}
/* max_error (normalized units) -> bound on codec_element_error2 (inclusive,
 * rounded down so that meeting it always meets max_error). */
uint32_t codec_threshold2(double max_error);

/* ---- parameters ------------------------------------------------------ */
typedef struct codec_encode_params {
    const svdag_allocator *allocator;
    uint32_t channel_count; /* channels per element (u8 each) */
    svdag_color_metric metric;
    double max_error;         /* in the metric's unit; 0: as exact as the codec can */
    uint32_t bits_per_weight; /* codec-specific; 0 = the codec's default */
    uint32_t thread_count;    /* >= 1; output must not depend on it */
} codec_encode_params;

typedef struct codec_open_params {
    const svdag_allocator *allocator;
    uint32_t channel_count; /* from the stream header, already checked for the codec */
    uint64_t element_count; /* elements of this chunk (from the stream header or
                                    the chunk index); the payload must describe exactly
                                    these */
    uint64_t file_offset;   /* absolute offset of payload byte 0, or UINT64_MAX */
} codec_open_params;

/* Persistent position of decode_sorted: codec-defined meaning (e.g. block
 * index and macro block); all zero = start. */
typedef struct codec_cursor {
    uint64_t block;
    uint64_t aux;
} codec_cursor;

typedef struct codec_stats {
    uint64_t block_count;       /* blocks (all macro blocks) */
    uint64_t blocks_by_bpw[17]; /* blocks per bits per weight, 0..16 */
    uint64_t header_bits;       /* bits of headers, endpoints, tables */
    uint64_t weight_bits;       /* bits of the weight stream */
    uint64_t literal_blocks;    /* native: blocks storing their colours as they are */
    uint64_t literal_bits;      /* and their colours' bits */
} codec_stats;

/* What an encoder tells the framework besides the payload. */
typedef struct codec_encode_result {
    /* Elements coded above the bound: under the max metric the elements
     * whose error exceeds it, under the rms metric the elements of blocks
     * whose RMS exceeds it. Nonzero only where the codec keeps its size
     * bound (below) instead: legacy-ib and fixed-ia. */
    uint64_t over_bound;
} codec_encode_result;

typedef struct codec_vtable {
    svdag_color_codec id;
    uint32_t section_type; /* 0x0030, 0x0031, 0x0032 */
    const char *name;      /* "legacy-ib", "fixed-ia", "native" */
    /* Channel counts the codec accepts: min..max (legacy-ib, fixed-ia: 3..3). */
    uint32_t min_channels, max_channels;
    svdag_result (*encode)(const codec_encode_params *params, const uint8_t *elements,
                           uint64_t count, codec_buffer *out, codec_encode_result *result);
    svdag_result (*open)(const codec_open_params *params, const uint8_t *payload,
                         uint64_t payload_size, void **out_state, svdag_error *e);
    void (*decode_one)(const void *state, uint64_t index, uint8_t *out);
    void (*decode_sorted)(const void *state, const uint64_t *indices, size_t count, uint8_t *out,
                          codec_cursor *cursor);
    void (*decode_range)(const void *state, uint64_t first, uint64_t count, uint8_t *out);
    void (*close)(const svdag_allocator *allocator, void *state);
    void (*stats)(const void *state, codec_stats *out); /* optional */
} codec_vtable;

extern const codec_vtable svdag_codec_legacy_ib;
extern const codec_vtable svdag_codec_fixed_ia;
extern const codec_vtable svdag_codec_native;

/* The codec for an API id or a section type; NULL for raw and for values
 * that name no codec. */
const codec_vtable *codec_for_id(svdag_color_codec id);
const codec_vtable *codec_for_section_type(uint32_t type);

/* ---- the framework (color_codec.c, coded_stream.c) -------------------- */
/* Writer side: encodes count elements into the decoded bytes of a coded
 * stream section (*section: stream header + chunk payloads) and, when
 * o->chunk_elements > 0, of its chunk index section (*chunk_index, else
 * left empty). *out_type is the stream's section type. Both buffers are
 * initialised here; the caller frees them with codec_buffer_free.
 * SVDAG_ERR_UNSUPPORTED_CODEC for native without the native codec,
 * SVDAG_ERR_INVALID_ARGUMENT for options or a channel count the codec does
 * not take. *out_report (may be NULL) receives what the stream achieved,
 * measured by decoding every chunk with the codec's own decoder. */
svdag_result svdag_color_encode_stream(const svdag_allocator *allocator,
                                       const svdag_color_encode_options *o,
                                       uint32_t default_threads, uint32_t channel_count,
                                       uint32_t semantic, const uint8_t *elements, uint64_t count,
                                       codec_buffer *section, codec_buffer *chunk_index,
                                       uint32_t *out_type, svdag_color_report *out_report);

/* The caller's array of reports (svdag_color_encode_options.report): its
 * elements are report[0].struct_size bytes apart, the size the caller's
 * header gives them. Valid when absent, or when every element carries the
 * same struct_size of at least the 1.0 size. */
bool svdag_color_reports_valid(const svdag_color_encode_options *o);
/* The report of stream s, or NULL when the caller asked for none. */
svdag_color_report *svdag_color_report_slot(const svdag_color_encode_options *o, uint32_t stream);
/* Every report emptied, struct_size kept (streams not coded by the call). */
void svdag_color_reports_clear(const svdag_color_encode_options *o);

/* ---- shared helpers for block codecs --------------------------------- */

/* Weight bit streams of u32 words, MSB first (legacy-ib, fixed-ia):
 * stream bit p is bit (31 - p % 32) of word p / 32, words little-endian.
 * Reads bpw (1..16) bits at bit offset p; the caller has checked that
 * p + bpw <= 32 * word_count. */
static inline uint32_t codec_read_bits_msb(const uint8_t *words, uint64_t p, uint32_t bpw) {
    uint64_t w = p >> 5;
    uint32_t shift = (uint32_t)(p & 31);
    uint64_t hi = svdag_load32(words + 4 * w);
    uint64_t pair = hi << 32;
    if (shift + bpw > 32) pair |= svdag_load32(words + 4 * (w + 1));
    return (uint32_t)((pair << shift) >> (64 - bpw));
}

/* Writes v as bpw bits at bit offset p of a zeroed MSB-first word stream
 * (the encoders' side of codec_read_bits_msb). */
static inline void codec_put_bits_msb(uint8_t *words, uint64_t p, uint32_t v, uint32_t bpw) {
    for (uint32_t i = 0; i < bpw; i++, p++) {
        if (!((v >> (bpw - 1 - i)) & 1)) continue;
        uint8_t *w = words + 4 * (p >> 5);
        svdag_store32(w, svdag_load32(w) | (1u << (31 - (p & 31))));
    }
}

/* RGB565 (R bits 0-4, G 5-10, B 11-15) to 8-bit channels by bit
 * replication: (v << 3) | (v >> 2) and (v << 2) | (v >> 4) [LEG-020]. */
static inline void codec_rgb565_to_rgb8(uint32_t v, uint8_t *out) {
    uint32_t r = v & 31, g = (v >> 5) & 63, b = (v >> 11) & 31;
    out[0] = (uint8_t)((r << 3) | (r >> 2));
    out[1] = (uint8_t)((g << 2) | (g >> 4));
    out[2] = (uint8_t)((b << 3) | (b >> 2));
}

/* c = round(e0 + w / D * (e1 - e0)) with D = 2^bpw - 1, exactly, in
 * integers: (e0 * (D - w) + e1 * w + D / 2) / D. D is odd, so the exact
 * quotient is never a tie [LEG-021]. */
static inline uint8_t codec_lerp8(uint32_t e0, uint32_t e1, uint32_t w, uint32_t d) {
    return (uint8_t)((e0 * (d - w) + e1 * w + (d >> 1)) / d);
}

/* The same with the division done as a multiplication by
 * recip = ceil(2^32 / d): exact for d <= 255 and every numerator below
 * 2^24 (the error term x * (recip * d - 2^32) / (d * 2^32) stays below
 * 1 / d), so decoders avoid three divisions per element. */
static inline uint64_t codec_recip(uint32_t d) { return ((((uint64_t)1 << 32) + d - 1) / d); }
static inline uint8_t codec_lerp8_fast(uint32_t e0, uint32_t e1, uint32_t w, uint32_t d,
                                       uint64_t recip) {
    uint64_t x = e0 * (d - w) + e1 * w + (d >> 1);
    return (uint8_t)((x * recip) >> 32);
}

/* Principal-axis fit of n RGB colours (the least-squares line through
 * them): mean, and a unit direction of largest variance (power iteration
 * with a fixed number of steps, so it is deterministic). Extremes of the
 * projections give the line segment [lo, hi] along the axis. */
void codec_principal_axis(const uint8_t *rgb, size_t n, double mean[3], double axis[3], double *lo,
                          double *hi);

/* ---- line blocks: two RGB565 endpoints and one weight per colour ------ */
/* The error bound an encoder works against, in squared 8-bit units
 * (codec_element_error2). */
typedef struct codec_bound {
    svdag_color_metric metric;
    uint32_t max2; /* MAX_RGB: every element's error2 <= max2 */
    double rms2;   /* RMS_RGB: sum of error2 <= rms2 * n */
    /* Optional floors, one per element of the run codec_fit_line_run works
     * on (NULL: none): element i may have error2 up to max(max2, floor2[i])
     * (RMS: the block's sum up to the sum of max(rms2, floor2[i])). A
     * codec sets an element's floor to the error a block of its own gives
     * it, so that elements no block can bring within the bound still merge
     * at the error they have anyway. */
    const uint32_t *floor2;
} codec_bound;
void codec_bound_init(codec_bound *b, svdag_color_metric metric, double max_error);
static inline bool codec_bound_ok_sum(const codec_bound *b, uint64_t sum2, uint64_t n) {
    return (double)sum2 <= b->rms2 * (double)n;
}

typedef struct codec_line_fit {
    uint32_t endpoints; /* e0 in bits 0-15, e1 in bits 16-31, RGB565 */
    uint32_t max2;      /* largest element error2 */
    uint64_t sum2;      /* sum of element error2 */
} codec_line_fit;

/* Fits n >= 1 RGB colours with a line block of bpw (1..8) bits per
 * weight: least-squares axis, extremes of the projections, RGB565
 * endpoints, nearest weight per colour, errors measured on the exact
 * reconstruction (codec_lerp8). Returns whether the block meets the bound
 * (bound->floor2, if any, indexed from rgb); with the MAX metric it stops
 * at the first colour that breaks it (fit is then incomplete). */
bool codec_fit_line(const uint8_t *rgb, size_t n, uint32_t bpw, const codec_bound *bound,
                    codec_line_fit *fit);
/* Weight of one colour for endpoints (8-bit e0, e1) and d = 2^bpw - 1: the
 * level whose exact reconstruction is nearest (checked around the
 * projection); *out_error2 receives its error2. codec_fit_line measures
 * with it, so emitting the weights it returns reproduces the fit. */
uint32_t codec_line_weight(const uint8_t *c, const uint8_t *e0, const uint8_t *e1, uint32_t d,
                           uint32_t *out_error2);
/* Prefix sums of the colours of a run (a macro block, a segment): row i
 * holds the sums over colours 0..i-1 of r, g, b, rr, rg, rb, gg, gb, bb,
 * so the mean and covariance of any sub-run cost O(1). */
typedef struct codec_prefix {
    uint64_t *rows; /* (capacity + 1) * 9 */
    size_t capacity;
} codec_prefix;
bool codec_prefix_init(codec_prefix *p, const svdag_allocator *a, size_t capacity);
void codec_prefix_free(codec_prefix *p, const svdag_allocator *a);
void codec_prefix_build(codec_prefix *p, const uint8_t *rgb, size_t n);
/* codec_fit_line for colours [begin, begin + n) of the run the prefix
 * sums were built from (rgb = the run's first colour, bound->floor2
 * indexed from it); the same result. */
bool codec_fit_line_run(const uint8_t *rgb, const codec_prefix *p, size_t begin, size_t n,
                        uint32_t bpw, const codec_bound *bound, codec_line_fit *fit);

/* 8-bit endpoints of a packed RGB565 pair. */
static inline void codec_line_endpoints(uint32_t endpoints, uint8_t *e0, uint8_t *e1) {
    codec_rgb565_to_rgb8(endpoints & 0xFFFFu, e0);
    codec_rgb565_to_rgb8(endpoints >> 16, e1);
}

#endif
