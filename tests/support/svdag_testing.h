/* The test harness of every C test (library svdag_testing, tests/README.md):
 * each test is a function; CHECK records a failure with its location and
 * keeps going so one run shows every broken case. The other headers of
 * tests/support add what several folders share: testing_reference.h (a
 * brute-force model of a voxel set), testing_file.h (files assembled
 * section by section), testing_vox.h (.vox files written in memory),
 * testing_vulkan.h (the main of a test on a Vulkan device). */
#ifndef SVDAG_TESTING_H
#define SVDAG_TESTING_H

#include "svdag.h"

#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

extern int test_failures;

#define CHECK(cond)                                                                                \
    do {                                                                                           \
        if (!(cond)) {                                                                             \
            fprintf(stderr, "%s:%d: CHECK failed: %s\n", __FILE__, __LINE__, #cond);               \
            test_failures++;                                                                       \
        }                                                                                          \
    } while (0)

#define CHECK_EQ_U64(a, b)                                                                         \
    do {                                                                                           \
        unsigned long long va_ = (unsigned long long)(a), vb_ = (unsigned long long)(b);           \
        if (va_ != vb_) {                                                                          \
            fprintf(stderr, "%s:%d: CHECK failed: %s == %s (%llu vs %llu)\n", __FILE__, __LINE__,  \
                    #a, #b, va_, vb_);                                                             \
            test_failures++;                                                                       \
        }                                                                                          \
    } while (0)

#define CHECK_RESULT(expr, expected)                                                               \
    do {                                                                                           \
        svdag_result r_ = (expr);                                                                  \
        if (r_ != (expected)) {                                                                    \
            fprintf(stderr, "%s:%d: %s returned %d (%s), expected %s\n", __FILE__, __LINE__,       \
                    #expr, (int)r_, svdag_result_string(r_), #expected);                           \
            test_failures++;                                                                       \
        }                                                                                          \
    } while (0)

#define CHECK_EQ_I64(actual, expected)                                                             \
    do {                                                                                           \
        long long va_ = (long long)(actual), ve_ = (long long)(expected);                          \
        if (va_ != ve_) {                                                                          \
            fprintf(stderr, "%s:%d: %s is %lld, expected %lld\n", __FILE__, __LINE__, #actual,     \
                    va_, ve_);                                                                     \
            test_failures++;                                                                       \
        }                                                                                          \
    } while (0)

typedef struct test_case {
    const char *name;
    void (*fn)(void);
} test_case;

/* Runs the named test (argv[1]) or all of them; prints one line per test. */
int test_main(int argc, char **argv, const test_case *tests, size_t count);
/* Runs all of them (for tests whose arguments are not a test name). */
int test_run_all(const test_case *tests, size_t count);

/* Deterministic PRNG (splitmix64) so failures reproduce. */
static inline uint64_t test_rand(uint64_t *state) {
    uint64_t z = (*state += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

/* Builds a file in memory from xyz (+ optional rgb) with the given options;
 * returns the buffer (free with free()) and its size. */
void *test_build_file(const svdag_builder_options *o, const uint32_t *xyz, const uint8_t *rgb,
                      size_t count, size_t *out_size);

/* Clustered voxels of a grid 2^depth (blobs share subtrees): a new centre
 * every `cluster` voxels, each voxel within 8 of it. calloc'd, 3 * n. */
uint32_t *test_clustered_voxels(uint64_t *seed, uint32_t depth, size_t n, size_t cluster);

/* Voxels and indices gathered from svdag_reader_for_each_voxel and the
 * traversal calls (test_collect_voxels is their callback). */
typedef struct test_voxel_list {
    uint32_t *xyz;
    uint64_t *index;
    size_t n, cap;
} test_voxel_list;
int test_collect_voxels(void *user, const uint32_t *xyz, const uint64_t *index, size_t count);
void test_voxel_list_free(test_voxel_list *l);

/* Reads a whole file into a malloc'd buffer, followed by a NUL byte (not
 * counted in *out_size, which may be NULL); NULL when it cannot. */
uint8_t *test_read_file(const char *path, size_t *out_size);

/* Calls fn on every file of dir whose name ends with suffix (in readdir
 * order); returns how many there were, or -1 when dir cannot be read. */
int test_for_each_file(const char *dir, const char *suffix,
                       void (*fn)(void *user, const char *path, const char *name), void *user);

/* 77 (CTest's "skipped") after saying so on stdout when the shared test
 * data folder dir cannot be read, else 0: for main() of a test that needs
 * ../shared/data. */
int test_skip_without_shared_data(const char *dir);

#endif
