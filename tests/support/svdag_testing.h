/* Minimal test harness: each test is a function; CHECK records a failure
 * with its location and keeps going so one run shows every broken case. */
#ifndef SVDAG_TEST_UTIL_H
#define SVDAG_TEST_UTIL_H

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

typedef struct test_case {
    const char *name;
    void (*fn)(void);
} test_case;

/* Runs the named test (argv[1]) or all of them; prints one line per test. */
int test_main(int argc, char **argv, const test_case *tests, size_t count);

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

#endif
