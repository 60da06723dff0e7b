/* Stable LSD radix sort of 64-bit keys (optionally carrying a u32 value),
 * 8 bits per pass, passes over constant digits skipped. Threads split the
 * array into contiguous chunks: each counts its chunk, the counts become
 * per-thread bucket offsets, and each scatters its chunk; stability holds
 * because chunk t's elements land before chunk t+1's within every bucket. */
#include "internal.h"

#include <pthread.h>

#define RADIX_BITS 8
#define RADIX_BUCKETS (1u << RADIX_BITS)
#define MAX_SORT_THREADS 16 /* workers live on the stack: 16 x 4 KiB */

typedef struct sort_pass {
    const uint64_t *src_keys;
    const uint32_t *src_values;
    uint64_t *dst_keys;
    uint32_t *dst_values;
    uint32_t shift;
} sort_pass;

typedef struct sort_worker {
    const sort_pass *pass;
    size_t begin, end;
    size_t counts[RADIX_BUCKETS];
    size_t offsets[RADIX_BUCKETS];
} sort_worker;

static void *count_chunk(void *arg) {
    sort_worker *w = arg;
    const uint64_t *k = w->pass->src_keys;
    uint32_t shift = w->pass->shift;
    memset(w->counts, 0, sizeof w->counts);
    for (size_t i = w->begin; i < w->end; i++) w->counts[(k[i] >> shift) & (RADIX_BUCKETS - 1)]++;
    return NULL;
}

static void *scatter_chunk(void *arg) {
    sort_worker *w = arg;
    const sort_pass *p = w->pass;
    uint32_t shift = p->shift;
    size_t *off = w->offsets;
    if (p->src_values) {
        for (size_t i = w->begin; i < w->end; i++) {
            uint64_t key = p->src_keys[i];
            size_t d = off[(key >> shift) & (RADIX_BUCKETS - 1)]++;
            p->dst_keys[d] = key;
            p->dst_values[d] = p->src_values[i];
        }
    } else {
        for (size_t i = w->begin; i < w->end; i++) {
            uint64_t key = p->src_keys[i];
            p->dst_keys[off[(key >> shift) & (RADIX_BUCKETS - 1)]++] = key;
        }
    }
    return NULL;
}

/* Runs fn on every worker, on threads when there is more than one. */
static void run_workers(sort_worker *workers, uint32_t n, void *(*fn)(void *)) {
    pthread_t threads[MAX_SORT_THREADS];
    uint32_t started = 0;
    for (uint32_t t = 1; t < n; t++) {
        if (pthread_create(&threads[t], NULL, fn, &workers[t]) != 0) break;
        started = t;
    }
    fn(&workers[0]);
    /* A thread that could not be created runs here instead. */
    for (uint32_t t = started + 1; t < n; t++) fn(&workers[t]);
    for (uint32_t t = 1; t <= started; t++) pthread_join(threads[t], NULL);
}

int svdag_radix_sort(uint64_t *keys, uint32_t *values, uint64_t *scratch_keys,
                     uint32_t *scratch_values, size_t count, uint32_t key_bits,
                     uint32_t thread_count) {
    uint32_t n = thread_count ? thread_count : 1;
    if (n > MAX_SORT_THREADS) n = MAX_SORT_THREADS;
    if (count < 65536) n = 1;
    sort_worker workers[MAX_SORT_THREADS];
    int in_scratch = 0;
    sort_pass pass;
    for (uint32_t shift = 0; shift < key_bits; shift += RADIX_BITS) {
        pass.src_keys = in_scratch ? scratch_keys : keys;
        pass.src_values = values ? (in_scratch ? scratch_values : values) : NULL;
        pass.dst_keys = in_scratch ? keys : scratch_keys;
        pass.dst_values = values ? (in_scratch ? values : scratch_values) : NULL;
        pass.shift = shift;
        for (uint32_t t = 0; t < n; t++) {
            workers[t].pass = &pass;
            workers[t].begin = count * t / n;
            workers[t].end = count * (t + 1) / n;
        }
        run_workers(workers, n, count_chunk);
        size_t total[RADIX_BUCKETS] = {0};
        uint32_t used = 0;
        for (uint32_t b = 0; b < RADIX_BUCKETS; b++) {
            for (uint32_t t = 0; t < n; t++) total[b] += workers[t].counts[b];
            used += total[b] != 0;
        }
        if (used <= 1) continue; /* every key has the same digit: order unchanged */
        size_t base = 0;
        for (uint32_t b = 0; b < RADIX_BUCKETS; b++) {
            for (uint32_t t = 0; t < n; t++) {
                workers[t].offsets[b] = base;
                base += workers[t].counts[b];
            }
        }
        run_workers(workers, n, scatter_chunk);
        in_scratch = !in_scratch;
    }
    return in_scratch;
}
