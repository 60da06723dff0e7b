/* block_cut.h - the cut of a run of colours into blocks that all meet an
 * error bound with the fewest bits, shared by the native and legacy-ib
 * encoders. Not installed.
 *
 * The segmentation (codec_native_segment.c) proposes the cheapest cut
 * from O(1) predictions of each candidate block's error; block_cut fits
 * the proposed blocks exactly through the codec's callback, and where a
 * block misses the bound it lowers the candidates around it and optimizes
 * the cut again over a window around the miss, for a few rounds; a block
 * still missing after them is cut greedily. Every block of the result
 * meets the bound, and the rate falls as the bound grows: a looser bound
 * only widens the candidates (tested over a ladder of bounds on every
 * shared model). Pure function of the colours and the parameters. */
#ifndef SVDAG_BLOCK_CUT_H
#define SVDAG_BLOCK_CUT_H

#include "codec_native.h"

/* A block of the cut: a segmentation kind (bpw, or NATIVE_SEG_LITERAL),
 * and the codec's description of it (endpoint codes, a colour). */
typedef struct cut_block {
    uint32_t start, length, kind;
    uint64_t code;
} cut_block;

typedef struct cut_ops {
    /* Fits colours rgb[0, n) as one block of `kind`: *code gets the
     * codec's description of the block; returns whether it meets the bound
     * (every colour under the max metric, the block's mean under rms). */
    bool (*fit)(void *ctx, const uint8_t *rgb, uint32_t n, uint32_t kind, uint64_t *code);
    void *ctx; /* the codec's, per worker (it may hold scratch) */
    /* A kind that holds one colour within any bound: the literal kind
     * (native, any length), or bpw 0 (legacy-ib's 10-12-10 colours are
     * exact) at length 1. */
    uint32_t exact_kind;
} cut_ops;

/* Scratch of one worker for runs of up to max_n colours. */
typedef struct cut_scratch {
    uint32_t max_n;
    uint8_t *segment;                 /* native_segment_scratch_size(max_n) */
    native_segment_block *seg, *next; /* max_n each: a cut, the next one */
    uint8_t *miss;                    /* max_n: the blocks of a cut that miss the bound */
    uint32_t *verified;               /* NATIVE_SEG_KINDS * max_n: by kind and start, the length
                                    whose fit met the bound */
    struct cut_cached {               /* max_n, by start: the last verified block there */
        uint32_t length, kind;
        uint64_t code;
    } * fit_at;
} cut_scratch;

bool cut_scratch_init(cut_scratch *s, const svdag_allocator *a, uint32_t max_n);
void cut_scratch_free(cut_scratch *s, const svdag_allocator *a);

/* Cuts rgb[0, n) (n <= the scratch's max_n) into blocks appended to
 * *list (grown with svdag_grow; *count and *capacity updated). Returns
 * false when out of memory (the list is then still the caller's to
 * free). */
bool cut_run(const cut_ops *ops, const native_segment_params *sp, const uint8_t *rgb, uint32_t n,
             cut_scratch *s, const svdag_allocator *a, cut_block **list, uint32_t *count,
             uint32_t *capacity);

/* True when the run has at most 256 distinct colours (a palette model, as
 * in .vox scenes): its colours then often sit exactly on a block's levels,
 * which the segmentation's estimates cannot see, so the encoders also try
 * a cut that trusts the exact fits (no quantization estimate) and keep the
 * cheaper. */
bool cut_few_colours(const uint8_t *rgb, uint32_t n);

#endif
