/* Stable radix sort of 64-bit keys (optionally carrying a u32 value).
 *
 * Large inputs take one most-significant-digit pass that scatters the keys
 * into buckets small enough to stay in cache, then sort each bucket with
 * least-significant-digit passes of 8 bits. The MSD pass is split across
 * threads by contiguous chunks (per-thread offsets keep it stable); the
 * buckets are then shared out among the threads. Passes over a digit that
 * is constant within the range are skipped. */
#include "internal.h"


#define LSD_BITS 8
#define LSD_BUCKETS (1u << LSD_BITS)
#define MSD_MAX_BITS 9
/* Target bucket size after the MSD pass. Smaller buckets fit L2 better but
 * need more MSD buckets, and a scatter into more than a few hundred
 * destinations stalls on TLB and write-combining misses; 2^16 keys (about
 * 512 buckets for 2^25 keys) measured best on the development machine. */
#define BUCKET_TARGET 65536

typedef struct sort_arrays {
    uint64_t *keys, *scratch_keys;
    uint32_t *values, *scratch_values; /* NULL when there are none */
} sort_arrays;

/* LSD-sorts [begin, end) on bits [low, low + bits); the result ends in keys. */
static void lsd_range(const sort_arrays *a, size_t begin, size_t end, uint32_t low, uint32_t bits) {
    uint64_t *src_k = a->keys + begin, *dst_k = a->scratch_keys + begin;
    uint32_t *src_v = a->values ? a->values + begin : NULL;
    uint32_t *dst_v = a->values ? a->scratch_values + begin : NULL;
    size_t n = end - begin;
    if (n < 2) return;
    bool in_scratch = false;
    for (uint32_t shift = low; shift < low + bits; shift += LSD_BITS) {
        /* The last digit may be narrower; masking keeps higher bits (zero
         * by construction) out of it. */
        uint64_t digit_mask =
            low + bits - shift < LSD_BITS ? (1u << (low + bits - shift)) - 1 : LSD_BUCKETS - 1;
        size_t count[LSD_BUCKETS] = {0};
        for (size_t i = 0; i < n; i++) count[(src_k[i] >> shift) & digit_mask]++;
        size_t sum = 0;
        bool constant = false;
        for (uint32_t d = 0; d < LSD_BUCKETS; d++) {
            if (count[d] == n) constant = true;
            size_t c = count[d];
            count[d] = sum;
            sum += c;
        }
        if (constant) continue;
        if (src_v) {
            for (size_t i = 0; i < n; i++) {
                size_t d = count[(src_k[i] >> shift) & digit_mask]++;
                dst_k[d] = src_k[i];
                dst_v[d] = src_v[i];
            }
        } else {
            for (size_t i = 0; i < n; i++)
                dst_k[count[(src_k[i] >> shift) & digit_mask]++] = src_k[i];
        }
        uint64_t *tk = src_k;
        src_k = dst_k;
        dst_k = tk;
        uint32_t *tv = src_v;
        src_v = dst_v;
        dst_v = tv;
        in_scratch = !in_scratch;
    }
    if (in_scratch) {
        memcpy(a->keys + begin, src_k, n * sizeof(uint64_t));
        if (src_v) memcpy(a->values + begin, src_v, n * sizeof(uint32_t));
    }
}

typedef struct msd_worker {
    const sort_arrays *a;
    size_t begin, end;          /* MSD phase: chunk of the input */
    uint32_t shift;             /* MSD digit position */
    uint32_t low, low_bits;     /* bits left for the LSD phase */
    size_t *count;              /* this worker's MSD histogram / offsets */
    const size_t *bucket_start; /* LSD phase: bucket boundaries */
    uint32_t first_bucket, last_bucket;
} msd_worker;

static void msd_count(void *arg) {
    msd_worker *w = arg;
    const uint64_t *k = w->a->keys;
    for (size_t i = w->begin; i < w->end; i++) w->count[k[i] >> w->shift]++;
}

static void msd_scatter(void *arg) {
    msd_worker *w = arg;
    const sort_arrays *a = w->a;
    size_t *off = w->count;
    if (a->values) {
        for (size_t i = w->begin; i < w->end; i++) {
            size_t d = off[a->keys[i] >> w->shift]++;
            a->scratch_keys[d] = a->keys[i];
            a->scratch_values[d] = a->values[i];
        }
    } else {
        for (size_t i = w->begin; i < w->end; i++)
            a->scratch_keys[off[a->keys[i] >> w->shift]++] = a->keys[i];
    }
}

#define SUB_MSD_BITS 9

/* Sorts [begin, end) on bits [low, low + bits); the range currently lives in
 * the scratch arrays when in_scratch is set, and the result always ends in
 * keys/values. Ranges too big for the cache are split by their top digit
 * first (recursively), so every LSD pass runs on cache-resident data. */
static void sort_range(const sort_arrays *a, bool in_scratch, size_t begin, size_t end,
                       uint32_t low, uint32_t bits) {
    size_t n = end - begin;
    if (n <= 2 * (size_t)BUCKET_TARGET || bits <= SUB_MSD_BITS) {
        if (!in_scratch) {
            lsd_range(a, begin, end, low, bits);
            return;
        }
        sort_arrays swapped = {a->scratch_keys, a->keys, a->scratch_values, a->values};
        lsd_range(&swapped, begin, end, low, bits);
        /* lsd_range left the range in the scratch arrays; move it home. */
        memcpy(a->keys + begin, a->scratch_keys + begin, n * sizeof(uint64_t));
        if (a->values) memcpy(a->values + begin, a->scratch_values + begin, n * sizeof(uint32_t));
        return;
    }
    /* Just enough digit bits to bring the pieces down to the target size. */
    uint32_t msd = 1;
    while (msd < SUB_MSD_BITS && (n >> msd) > BUCKET_TARGET) msd++;
    uint32_t shift = low + bits - msd;
    const uint64_t *src_k = in_scratch ? a->scratch_keys : a->keys;
    const uint32_t *src_v = a->values ? (in_scratch ? a->scratch_values : a->values) : NULL;
    uint64_t *dst_k = in_scratch ? a->keys : a->scratch_keys;
    uint32_t *dst_v = a->values ? (in_scratch ? a->values : a->scratch_values) : NULL;
    size_t count[1u << SUB_MSD_BITS] = {0};
    size_t start[(1u << SUB_MSD_BITS) + 1];
    const uint64_t mask = (1u << msd) - 1;
    for (size_t i = begin; i < end; i++) count[(src_k[i] >> shift) & mask]++;
    size_t pos = begin;
    for (uint32_t d = 0; d < (1u << msd); d++) {
        start[d] = pos;
        pos += count[d];
        count[d] = start[d];
    }
    start[1u << msd] = end;
    for (size_t i = begin; i < end; i++) {
        size_t d = count[(src_k[i] >> shift) & mask]++;
        dst_k[d] = src_k[i];
        if (dst_v) dst_v[d] = src_v[i];
    }
    for (uint32_t d = 0; d < (1u << msd); d++)
        if (start[d + 1] > start[d])
            sort_range(a, !in_scratch, start[d], start[d + 1], low, bits - msd);
}

/* Buckets were scattered into the scratch arrays by the parallel MSD pass;
 * each worker sorts its run of buckets, ending in keys. */
static void bucket_sort(void *arg) {
    msd_worker *w = arg;
    for (uint32_t b = w->first_bucket; b < w->last_bucket; b++)
        sort_range(w->a, true, w->bucket_start[b], w->bucket_start[b + 1], w->low, w->low_bits);
}

bool svdag_radix_sort(const svdag_allocator *allocator, uint64_t *keys, uint32_t *values,
                      uint64_t *scratch_keys, uint32_t *scratch_values, size_t count,
                      uint32_t low_bit, uint32_t key_bits, uint32_t thread_count) {
    if (count < 2) return true; /* also keeps NULL arrays of empty parts out of the math */
    sort_arrays a = {keys, scratch_keys, values, scratch_values};
    uint32_t msd_bits = 0;
    while (msd_bits < MSD_MAX_BITS && (count >> msd_bits) > BUCKET_TARGET) msd_bits++;
    if (msd_bits > key_bits) msd_bits = key_bits;
    if (msd_bits == 0) {
        lsd_range(&a, 0, count, low_bit, key_bits);
        return true;
    }
    uint32_t n = thread_count ? thread_count : 1;
    if (n > SVDAG_MAX_THREADS) n = SVDAG_MAX_THREADS;
    if (count < 4 * BUCKET_TARGET) n = 1;
    uint32_t buckets = 1u << msd_bits;
    /* Histograms and bucket bounds are too big for a small thread stack. */
    size_t table_bytes = ((size_t)n * buckets + buckets + 1) * sizeof(size_t);
    size_t *tables = svdag_alloc(allocator, table_bytes);
    if (!tables) return false;
    memset(tables, 0, table_bytes);
    size_t *bucket_start = tables + (size_t)n * buckets;
    msd_worker workers[SVDAG_MAX_THREADS];
    uint32_t shift = low_bit + key_bits - msd_bits;
    for (uint32_t t = 0; t < n; t++)
        workers[t] = (msd_worker){&a,
                                  count * t / n,
                                  count * (t + 1) / n,
                                  shift,
                                  low_bit,
                                  key_bits - msd_bits,
                                  tables + (size_t)t * buckets,
                                  NULL,
                                  0,
                                  0};
    svdag_parallel_run(n, msd_count, workers, sizeof *workers);
    size_t base = 0;
    for (uint32_t b = 0; b < buckets; b++) {
        bucket_start[b] = base;
        for (uint32_t t = 0; t < n; t++) {
            size_t c = workers[t].count[b];
            workers[t].count[b] = base;
            base += c;
        }
    }
    bucket_start[buckets] = base;
    svdag_parallel_run(n, msd_scatter, workers, sizeof *workers);
    /* Share the buckets out in contiguous runs of about equal size. */
    uint32_t b = 0;
    for (uint32_t t = 0; t < n; t++) {
        workers[t].bucket_start = bucket_start;
        workers[t].first_bucket = b;
        size_t goal = count * (t + 1) / n;
        while (b < buckets && (t + 1 == n || bucket_start[b + 1] <= goal)) b++;
        workers[t].last_bucket = t + 1 == n ? buckets : b;
    }
    svdag_parallel_run(n, bucket_sort, workers, sizeof *workers);
    svdag_free(allocator, tables, table_bytes);
    return true;
}
