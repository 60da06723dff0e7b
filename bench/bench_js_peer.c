/*
 * bench_js_peer - the C reference's side of bindings/js/bench/decoder.mjs:
 * the same work on the same file and the same inputs as the JavaScript
 * decoder, so that its throughput is a ratio measured in the same run.
 *
 *   bench_js_peer FILE POINTS INDICES REPEAT
 *
 * POINTS: little-endian u32 x, y, z triples (part 0); INDICES: u64
 * attribute indices into stream 0. Prints one line:
 *   js_peer open_ms=.. query_mps=.. found=.. decode_all_mps=.. decode_random_mps=.. sum=..
 * (best of REPEAT; sum: the decoded bytes added up, to compare with the
 * JavaScript side's).
 */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "bench_common.h"
#include "svdag.h"

static void *read_all(const char *path, size_t *size) {
    FILE *f = fopen(path, "rb");
    if (!f) return NULL;
    fseek(f, 0, SEEK_END);
    long n = ftell(f);
    fseek(f, 0, SEEK_SET);
    void *data = malloc(n > 0 ? (size_t)n : 1);
    if (data && fread(data, 1, (size_t)n, f) != (size_t)n) {
        free(data);
        data = NULL;
    }
    fclose(f);
    *size = (size_t)n;
    return data;
}

int main(int argc, char **argv) {
    if (argc != 5) {
        fprintf(stderr, "usage: bench_js_peer FILE POINTS INDICES REPEAT\n");
        return 1;
    }
    size_t size = 0, points_size = 0, indices_size = 0;
    void *file = read_all(argv[1], &size);
    uint32_t *points = read_all(argv[2], &points_size);
    uint64_t *indices = read_all(argv[3], &indices_size);
    int repeat = atoi(argv[4]);
    if (!file || !points || !indices || repeat < 1) {
        fprintf(stderr, "bench_js_peer: cannot read the inputs\n");
        return 2;
    }
    size_t point_count = points_size / 12, index_count = indices_size / 8;
    /* The streams are decoded by the open, as the figures recorded in
     * bench/results/js.md were (the reader's default defers them to their
     * first use). */
    svdag_read_options options = {.struct_size = sizeof options, .decode_optional_at_open = 1};
    double open_best = 1e30, query_best = 1e30, all_best = 1e30, random_best = 1e30;
    uint64_t found = 0, sum = 0;
    for (int r = 0; r < repeat; r++) {
        svdag_reader *reader = NULL;
        svdag_error error;
        double t0 = bench_now();
        if (svdag_reader_open_memory(file, size, &options, &reader, &error) != SVDAG_OK) {
            fprintf(stderr, "bench_js_peer: %s does not open\n", argv[1]);
            return 3;
        }
        double t1 = bench_now();
        if (t1 - t0 < open_best) open_best = t1 - t0;

        found = 0;
        t0 = bench_now();
        for (size_t i = 0; i < point_count; i++) {
            uint64_t index;
            if (svdag_reader_attribute_index(reader, 0, points[3 * i], points[3 * i + 1],
                                             points[3 * i + 2], &index) == SVDAG_OK)
                found += 1 + (index & 1);
        }
        t1 = bench_now();
        if (t1 - t0 < query_best) query_best = t1 - t0;

        svdag_attribute_stream_info si = {.struct_size = sizeof si};
        if (svdag_reader_attribute_stream(reader, 0, &si) != SVDAG_OK) return 4;
        uint8_t *all = malloc((size_t)si.element_count * si.element_size);
        t0 = bench_now();
        if (svdag_reader_attribute_range(reader, 0, 0, si.element_count, all,
                                         (size_t)si.element_count * si.element_size) != SVDAG_OK)
            return 4;
        t1 = bench_now();
        if (t1 - t0 < all_best) all_best = t1 - t0;
        sum = 0;
        for (uint64_t i = 0; i < si.element_count * si.element_size; i++) sum += all[i];
        free(all);

        uint8_t element[64];
        uint64_t random_sum = 0;
        t0 = bench_now();
        for (size_t i = 0; i < index_count; i++) {
            svdag_reader_attribute(reader, 0, indices[i], element, sizeof element);
            random_sum += element[0] + element[1] + element[2];
        }
        t1 = bench_now();
        if (t1 - t0 < random_best) random_best = t1 - t0;
        sum += random_sum;
        svdag_reader_close(reader);
        if (r == repeat - 1) {
            printf("js_peer open_ms=%.3f query_mps=%.3f found=%llu decode_all_mps=%.3f "
                   "decode_random_mps=%.3f sum=%llu\n",
                   open_best * 1e3, (double)point_count / query_best / 1e6,
                   (unsigned long long)found, (double)si.element_count / all_best / 1e6,
                   (double)index_count / random_best / 1e6, (unsigned long long)sum);
        }
    }
    free(file);
    free(points);
    free(indices);
    return 0;
}
