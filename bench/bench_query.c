/*
 * bench_query - point-query throughput on one core.
 *
 *   bench_query --depth D [--random N] [--sorted-limit N] [--repeat R]
 *
 * Builds the procedural scene at 2^D (geometry only) twice, with per-node
 * and with per-pointer counters, into memory, opens both with
 * svdag_reader_open_memory, and times, on the calling thread only:
 *
 *   set=random   N queries (default 2^21), half of them voxels of the scene
 *                drawn uniformly, half random grid points that are empty,
 *                interleaved at random;
 *   set=sorted   the scene's voxels in Morton order (the first
 *                --sorted-limit of them when given: a contiguous Morton
 *                range, i.e. a part of the scene).
 *
 * with these methods:
 *   contains              svdag_reader_contains, one call per query
 *   contains_batch        svdag_reader_contains_batch, 2^16 queries a call
 *   attribute_index       svdag_reader_attribute_index, one call per query
 *   attribute_index_batch svdag_reader_attribute_index_batch, 2^16 a call
 *   hash_set              baseline: Morton-encode the query, then probe an
 *                         open-addressing hash set of the Morton codes
 *                         (linear probing, load factor <= 0.5, multiplicative
 *                         hashing; about 16 bytes per voxel)
 *
 * Each timing is the fastest of R runs (default 3), which filters out
 * interference from other work on a shared machine.
 *
 * Every method's answers are checked (found counts, and indices equal to
 * the Morton rank); a wrong answer fails the run instead of timing it.
 */
#include <inttypes.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "bench_common.h"
#include "svdag.h"

#define BATCH ((size_t)1 << 16)

/* ---- the baseline hash set ------------------------------------------ */

typedef struct hash_set {
    uint64_t *slots; /* code + 1; 0 = empty */
    uint64_t mask;
    uint32_t shift;
} hash_set;

static inline uint64_t hash_slot(const hash_set *h, uint64_t key) {
    return (key * 0x9e3779b97f4a7c15u) >> h->shift;
}

static int hash_set_init(hash_set *h, const uint64_t *codes, size_t count) {
    uint32_t bits = 4;
    while (((uint64_t)1 << bits) < 2 * (uint64_t)count) ++bits;
    h->slots = calloc((size_t)1 << bits, sizeof *h->slots);
    if (!h->slots) return 1;
    h->mask = ((uint64_t)1 << bits) - 1;
    h->shift = 64 - bits;
    for (size_t i = 0; i < count; ++i) {
        uint64_t key = codes[i] + 1, slot = hash_slot(h, key);
        while (h->slots[slot] != 0 && h->slots[slot] != key) slot = (slot + 1) & h->mask;
        h->slots[slot] = key;
    }
    return 0;
}

static inline int hash_set_contains(const hash_set *h, uint64_t code) {
    uint64_t key = code + 1, slot = hash_slot(h, key);
    for (;;) {
        uint64_t s = h->slots[slot];
        if (s == key) return 1;
        if (s == 0) return 0;
        slot = (slot + 1) & h->mask;
    }
}

/* ---- files ------------------------------------------------------------ */

typedef bench_dag_file dag_file;

static int make_file(const bench_voxels *v, svdag_counter_mode counters, dag_file *out) {
    svdag_builder_options options = {.struct_size = sizeof options};
    options.counters = counters;
    options.thread_count = 2;
    return bench_dag_file_make(v, &options, "bench_query", out);
}

/* ---- the runs --------------------------------------------------------- */

typedef struct query_set {
    const char *name;
    uint32_t *xyz;
    size_t count;
    size_t expected_found;
    int sorted; /* query i is the voxel of Morton rank i */
} query_set;

typedef struct context {
    const bench_voxels *voxels;
    int repeat; /* each timing is the fastest of this many runs */
    uint8_t *found;
    uint64_t *index;
    int failed;
} context;

static void report(const context *c, const query_set *q, const char *method, const char *counters,
                   double seconds) {
    printf("query scene=procedural depth=%u voxels=%zu set=%s queries=%zu method=%s "
           "counters=%s repeat=%d seconds=%.3f mqueries_per_s=%.2f ns_per_query=%.1f\n",
           c->voxels->depth, c->voxels->count, q->name, q->count, method, counters, c->repeat,
           seconds, (double)q->count / seconds / 1e6, seconds * 1e9 / (double)q->count);
    fflush(stdout);
}

static void check_found(context *c, const query_set *q, const char *method, size_t found) {
    if (found != q->expected_found) {
        fprintf(stderr, "bench_query: %s on %s: %zu found, expected %zu\n", method, q->name, found,
                q->expected_found);
        c->failed = 1;
    }
}

static void check_indices(context *c, const query_set *q, const char *method) {
    size_t found = 0;
    for (size_t i = 0; i < q->count; ++i) {
        if (c->index[i] == UINT64_MAX) continue;
        ++found;
        if (c->index[i] >= c->voxels->count || (q->sorted && c->index[i] != i)) {
            fprintf(stderr, "bench_query: %s on %s: query %zu got index %" PRIu64 "\n", method,
                    q->name, i, c->index[i]);
            c->failed = 1;
            return;
        }
    }
    check_found(c, q, method, found);
}

static double fastest(int run, double best, double seconds) {
    return run == 0 || seconds < best ? seconds : best;
}

static void run_reader_methods(context *c, const query_set *q, const dag_file *f,
                               const char *counters, int with_single_calls) {
    double t = 0.0;
    size_t found = 0;
    if (with_single_calls) {
        for (int run = 0; run < c->repeat; ++run) {
            double start = bench_now();
            found = 0;
            for (size_t i = 0; i < q->count; ++i) {
                uint8_t hit = 0;
                svdag_reader_contains(f->reader, 0, q->xyz[3 * i], q->xyz[3 * i + 1],
                                      q->xyz[3 * i + 2], &hit);
                found += (size_t)hit;
            }
            t = fastest(run, t, bench_now() - start);
        }
        check_found(c, q, "contains", found);
        report(c, q, "contains", counters, t);
    }

    for (int run = 0; run < c->repeat; ++run) {
        double start = bench_now();
        for (size_t done = 0; done < q->count; done += BATCH) {
            size_t n = q->count - done < BATCH ? q->count - done : BATCH;
            svdag_reader_contains_batch(f->reader, 0, q->xyz + 3 * done, n, c->found + done);
        }
        t = fastest(run, t, bench_now() - start);
    }
    found = 0;
    for (size_t i = 0; i < q->count; ++i) found += c->found[i];
    check_found(c, q, "contains_batch", found);
    report(c, q, "contains_batch", counters, t);

    if (with_single_calls) {
        for (int run = 0; run < c->repeat; ++run) {
            double start = bench_now();
            for (size_t i = 0; i < q->count; ++i) {
                if (svdag_reader_attribute_index(f->reader, 0, q->xyz[3 * i], q->xyz[3 * i + 1],
                                                 q->xyz[3 * i + 2], &c->index[i]) != SVDAG_OK)
                    c->index[i] = UINT64_MAX;
            }
            t = fastest(run, t, bench_now() - start);
        }
        check_indices(c, q, "attribute_index");
        report(c, q, "attribute_index", counters, t);
    }

    for (int run = 0; run < c->repeat; ++run) {
        double start = bench_now();
        for (size_t done = 0; done < q->count; done += BATCH) {
            size_t n = q->count - done < BATCH ? q->count - done : BATCH;
            svdag_reader_attribute_index_batch(f->reader, 0, q->xyz + 3 * done, n, c->index + done);
        }
        t = fastest(run, t, bench_now() - start);
    }
    check_indices(c, q, "attribute_index_batch");
    report(c, q, "attribute_index_batch", counters, t);
}

static void run_hash(context *c, const query_set *q, const hash_set *h) {
    size_t found = 0;
    double t = 0.0;
    for (int run = 0; run < c->repeat; ++run) {
        double start = bench_now();
        found = 0;
        for (size_t i = 0; i < q->count; ++i)
            found += (size_t)hash_set_contains(
                h, bench_morton(q->xyz[3 * i], q->xyz[3 * i + 1], q->xyz[3 * i + 2]));
        t = fastest(run, t, bench_now() - start);
    }
    check_found(c, q, "hash_set", found);
    report(c, q, "hash_set", "none", t);
}

int main(int argc, char **argv) {
    uint32_t depth = 0;
    size_t random_count = (size_t)1 << 21, sorted_limit = 0;
    bench_voxels v;
    dag_file per_node, per_pointer;
    hash_set h;
    query_set random_set, sorted_set;
    context c;
    uint64_t state = 0x0123456789abcdefu;
    double t;
    int bad = 0, repeat = 3;

    for (int i = 1; i < argc; ++i) {
        if (strcmp(argv[i], "--depth") == 0 && i + 1 < argc)
            depth = (uint32_t)strtoul(argv[++i], NULL, 10);
        else if (strcmp(argv[i], "--random") == 0 && i + 1 < argc)
            random_count = (size_t)strtoull(argv[++i], NULL, 10);
        else if (strcmp(argv[i], "--sorted-limit") == 0 && i + 1 < argc)
            sorted_limit = (size_t)strtoull(argv[++i], NULL, 10);
        else if (strcmp(argv[i], "--repeat") == 0 && i + 1 < argc)
            repeat = (int)strtol(argv[++i], NULL, 10);
        else
            bad = 1;
    }
    if (bad || depth < 4 || depth > 17 || random_count < 2 || repeat < 1 || repeat > 100) {
        fprintf(stderr, "usage: bench_query --depth D [--random N] [--sorted-limit N] "
                        "[--repeat R]\n");
        return 2;
    }
    random_count &= ~(size_t)1;

    t = bench_now();
    if (bench_voxels_procedural(depth, 2, 0, &v) != 0) return 1;
    printf("scene name=procedural depth=%u voxels=%zu generate_s=%.2f\n", depth, v.count,
           bench_now() - t);
    if (make_file(&v, SVDAG_COUNTERS_PER_NODE, &per_node) != 0 ||
        make_file(&v, SVDAG_COUNTERS_PER_POINTER, &per_pointer) != 0 ||
        hash_set_init(&h, v.codes, v.count) != 0) {
        fprintf(stderr, "bench_query: setup failed\n");
        return 1;
    }

    /* Random queries: half hits, half verified misses, shuffled. */
    random_set.name = "random";
    random_set.count = random_count;
    random_set.expected_found = random_count / 2;
    random_set.sorted = 0;
    random_set.xyz = malloc(random_count * 3 * sizeof *random_set.xyz);
    sorted_set.name = "sorted";
    sorted_set.count = sorted_limit && sorted_limit < v.count ? sorted_limit : v.count;
    sorted_set.expected_found = sorted_set.count;
    sorted_set.sorted = 1;
    sorted_set.xyz = malloc(sorted_set.count * 3 * sizeof *sorted_set.xyz + 1);
    {
        size_t most = random_count > sorted_set.count ? random_count : sorted_set.count;
        c.found = malloc(most + 1);
        c.index = malloc(most * sizeof *c.index + 1);
    }
    c.voxels = &v;
    c.repeat = repeat;
    c.failed = 0;
    if (!random_set.xyz || !sorted_set.xyz || !c.found || !c.index) {
        fprintf(stderr, "bench_query: out of memory\n");
        return 1;
    }
    {
        uint32_t mask = (1u << depth) - 1u;
        uint64_t *codes = malloc(random_count * sizeof *codes);
        bench_voxels shuffled;
        if (!codes) return 1;
        for (size_t i = 0; i < random_count / 2; ++i)
            codes[i] = v.codes[bench_random(&state) % v.count];
        for (size_t i = random_count / 2; i < random_count;) {
            uint64_t bits = bench_random(&state);
            uint64_t code = bench_morton((uint32_t)bits & mask, (uint32_t)(bits >> 21) & mask,
                                         (uint32_t)(bits >> 42) & mask);
            if (!hash_set_contains(&h, code)) codes[i++] = code;
        }
        memset(&shuffled, 0, sizeof shuffled);
        shuffled.codes = codes;
        shuffled.count = random_count;
        bench_voxels_shuffle(&shuffled, 0xfeedu);
        bench_decode_codes(codes, random_count, random_set.xyz);
        free(codes);
    }
    bench_decode_codes(v.codes, sorted_set.count, sorted_set.xyz);

    run_reader_methods(&c, &random_set, &per_node, "per-node", 1);
    run_reader_methods(&c, &random_set, &per_pointer, "per-pointer", 0);
    run_hash(&c, &random_set, &h);
    run_reader_methods(&c, &sorted_set, &per_node, "per-node", 1);
    run_reader_methods(&c, &sorted_set, &per_pointer, "per-pointer", 0);
    run_hash(&c, &sorted_set, &h);

    free(random_set.xyz);
    free(sorted_set.xyz);
    free(c.found);
    free(c.index);
    free(h.slots);
    bench_dag_file_free(&per_node);
    bench_dag_file_free(&per_pointer);
    bench_voxels_free(&v);
    return c.failed;
}
