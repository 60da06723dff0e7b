/* The native colour codec (spec section "Colour stream `native`"): internal
 * interface shared by its encoder, decoder and tests. Not installed.
 *
 * The normative integer arithmetic of the decoder lives here as inline
 * functions so that the encoder measures its error with exactly the values
 * every decoder reproduces. */
#ifndef SVDAG_CODEC_NATIVE_H
#define SVDAG_CODEC_NATIVE_H

#include "color_codec.h"

/* Layout constants (spec section 9.6). */
#define NATIVE_HEADER_SIZE 32u
#define NATIVE_PAGE_ENTRY_SIZE 16u
#define NATIVE_MAX_BPW 5u /* bits per weight 0..5 */
/* Descriptor bpw field 7: a literal block, its colours stored as they are
 * (24 bits each, no endpoints) [NAT-012]: the exact fallback that keeps
 * every chunk within a few bytes of raw. Field value 6 is invalid. */
#define NATIVE_LITERAL 7u
#define NATIVE_LITERAL_BITS 24u
#define NATIVE_KINDS 8u /* descriptor bpw field values 0..7 */
#define NATIVE_MIN_ENDPOINT_BITS 4u
#define NATIVE_MAX_ENDPOINT_BITS 8u
#define NATIVE_MIN_PAGE_SHIFT 6u
#define NATIVE_MAX_PAGE_SHIFT 24u
#define NATIVE_PAGE_BLOCKS 32.0 /* the encoder's target of blocks per page */
/* Block lengths: a descriptor byte holds bpw (bits 0-2) and a length code
 * (bits 3-7): codes 0..29 are lengths 1..30, code 30 is followed by one
 * byte (length 30 + byte), code 31 by a u16 (length 286 + value). */
#define NATIVE_SHORT_LENGTHS 30u
#define NATIVE_MEDIUM_BASE 30u
#define NATIVE_LONG_BASE 286u
#define NATIVE_MAX_BLOCK_LENGTH (NATIVE_LONG_BASE + 65535u)
/* The encoder's cap for blocks with weights (longer ones are rare and make
 * the segmentation's range tables deeper). */
#define NATIVE_MAX_WEIGHTED_LENGTH 1024u

/* Bits of a block's endpoint record: one colour for bpw 0, two for bpw
 * 1..5, none for a literal block. */
static inline uint32_t native_endpoint_record_bits(const uint8_t bits[3], uint32_t bpw) {
    uint32_t one = (uint32_t)bits[0] + bits[1] + bits[2];
    return bpw == NATIVE_LITERAL ? 0 : bpw ? 2 * one : one;
}
/* Bits per colour after the endpoint record: the weight, or a literal
 * colour. */
static inline uint32_t native_colour_bits(uint32_t bpw) {
    return bpw == NATIVE_LITERAL ? NATIVE_LITERAL_BITS : bpw;
}
/* Bits of a block's whole record [NAT-009]. */
static inline uint64_t native_record_bits(const uint8_t bits[3], uint32_t bpw, uint64_t length) {
    return native_endpoint_record_bits(bits, bpw) + length * native_colour_bits(bpw);
}

/* [NAT-020] Expands a bits-wide endpoint channel code to 8 bits by bit
 * replication. */
static inline uint8_t native_expand(uint32_t code, uint32_t bits) {
    if (bits >= 8) return (uint8_t)code;
    return (uint8_t)((code << (8 - bits)) | (code >> (2 * bits - 8)));
}

/* Interpolation factor in 64ths of weight w for bpw bits: round(64 w / (2^bpw - 1)). */
static inline uint32_t native_weight_table(uint32_t bpw, uint32_t w) {
    uint32_t m = (1u << bpw) - 1u;
    return (128u * w + m) / (2u * m);
}

/* [NAT-022] Decoded colour of weight w between 8-bit endpoints e0 and e1
 * ([NAT-021]: a bpw-0 block is e0 itself). */
static inline void native_interpolate(const uint8_t e0[3], const uint8_t e1[3], uint32_t bpw,
                                      uint32_t w, uint8_t out[3]) {
    uint32_t f = native_weight_table(bpw, w);
    for (int k = 0; k < 3; k++) out[k] = (uint8_t)(((64u - f) * e0[k] + f * e1[k] + 32u) >> 6);
}

/* ---- block fitting (codec_native_fit.c) ---------------------------- */
typedef struct native_block_fit {
    uint8_t code0[3], code1[3]; /* endpoint codes at the stream precision */
    uint8_t e0[3], e1[3];       /* expanded to 8 bits (bpw 0: the colour) */
    uint64_t sse;               /* sum over the block of squared RGB error */
    uint32_t max_error;         /* largest squared RGB error of one colour */
} native_block_fit;

/* Cheap fit: principal axis, extremes, nearest levels. weights may be NULL. */
void native_fit_block(const uint8_t *rgb, uint32_t n, uint32_t bpw, const uint8_t endpoint_bits[3],
                      native_block_fit *out, uint8_t *weights);
/* The weights of n colours between 8-bit endpoints e0 and e1 (the nearest
 * level of each, as native_fit_block assigns them); returns their squared
 * error sum and the largest in *out_max. */
uint64_t native_block_weights(const uint8_t *rgb, uint32_t n, uint32_t bpw, const uint8_t e0[3],
                              const uint8_t e1[3], uint8_t *weights, uint32_t *out_max);
/* Least-squares endpoints for the weights of fit; keeps the better result
 * among those whose largest error stays within max_error_cap. */
void native_refine_block(const uint8_t *rgb, uint32_t n, uint32_t bpw,
                         const uint8_t endpoint_bits[3], uint32_t max_error_cap,
                         native_block_fit *fit, uint8_t *weights, uint8_t *scratch_weights);

/* ---- encoder (codec_native_encode.c) -------------------------------- */
svdag_result native_encode_payload(const codec_encode_params *params, const uint8_t *elements,
                                   uint64_t count, codec_buffer *out, codec_encode_result *result);

/* ---- segmentation (codec_native_segment.c) ------------------------- */
/* Kinds of block the segmentation chooses from: bpw 0..max_bpw and, at
 * index NATIVE_SEG_LITERAL, a literal block. */
#define NATIVE_SEG_LITERAL (NATIVE_MAX_BPW + 1u)
#define NATIVE_SEG_KINDS (NATIVE_MAX_BPW + 2u)

typedef struct native_segment_params {
    svdag_color_metric metric;
    uint32_t bound2;                           /* the bound on codec_element_error2 */
    uint8_t endpoint_bits[3];                  /* the chunk's endpoint precision */
    double sse_per_color;                      /* weighted blocks: estimated SSE <= this * length */
    double overhead[NATIVE_SEG_KINDS];         /* bits per block besides its colours' bits */
    double quant_factor;                       /* scale of the along-axis quantization estimate */
    double endpoint_quant_error;               /* per-colour SSE added by endpoint precision */
    double inverse_levels[NATIVE_MAX_BPW + 1]; /* 1 / (2^b - 1), 0 for b = 0 */
    uint32_t max_bpw;                          /* <= NATIVE_MAX_BPW */
    bool literal;                 /* literal blocks are candidates (native, not legacy-ib) */
    uint32_t max_length;          /* bpw-0 and literal blocks, <= NATIVE_MAX_BLOCK_LENGTH */
    uint32_t max_weighted_length; /* bpw > 0 blocks, <= NATIVE_MAX_WEIGHTED_LENGTH */
} native_segment_params;

typedef struct native_segment_block {
    uint32_t start, length, kind; /* kind: bpw, or NATIVE_SEG_LITERAL */
} native_segment_block;

/* The representative colour of a bpw-0 block [start, start + n) as the
 * segmentation predicts its error: the centre of the colours' bounding box
 * under a per-colour bound (the largest error is then at most the box
 * corner's), their mean under an RMS bound (the squared error is then
 * exact from sums), each channel at the nearest code of the precision. */
void native_bpw0_colour(const uint8_t *rgb, uint32_t n, svdag_color_metric metric,
                        const uint8_t endpoint_bits[3], uint8_t code[3], uint8_t colour[3]);

/* Bytes of scratch a segmentation of n colours needs. */
size_t native_segment_scratch_size(uint32_t n);
/* Prepares the segmentation of n colours (range tables, the longest
 * candidate block per start and kind) in scratch, which the colours and
 * params must outlive until the last native_segment_solve. */
void native_segment_prepare(const uint8_t *rgb, uint32_t n, const native_segment_params *p,
                            void *scratch);
/* The cheapest cut (in bits) of colours [first, last) into candidate
 * blocks that end at or before last: at most last - first blocks to
 * out_blocks, in order; returns the count. Deterministic. */
uint32_t native_segment_solve(void *scratch, uint32_t first, uint32_t last,
                              native_segment_block *out_blocks);
/* Records that a block of `kind` from `start` may end at most at `end`
 * (> start): its exact fit missed the bound past it. Starts before it
 * are capped there too (the candidate ends stay non-decreasing). */
void native_segment_limit(void *scratch, uint32_t kind, uint32_t start, uint32_t end);
/* The longest candidate end of `kind` from `start` (start: none). */
uint32_t native_segment_end(const void *scratch, uint32_t kind, uint32_t start);

#endif
