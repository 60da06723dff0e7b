/* Brute-force reference model of a voxel set, shared by the tests. */
#ifndef SVDAG_TEST_REFERENCE_H
#define SVDAG_TEST_REFERENCE_H

#include "svdag_testing.h"

typedef struct reference {
    uint64_t *codes; /* sorted unique */
    uint8_t *rgb;    /* color per unique code (last added wins) */
    uint64_t *lod;   /* pre-order index per voxel */
    size_t n;
    uint32_t depth;
} reference;

/* Sorted unique codes of xyz (rgb may be NULL); a voxel added twice keeps
 * the color of the last addition. */
void reference_build(reference *ref, const uint32_t *xyz, const uint8_t *rgb, size_t n,
                     uint32_t depth);
void reference_free(reference *ref);
/* Index of code in ref->codes, or -1. */
long reference_find(const reference *ref, uint64_t code);
/* Checks every query of the reader (part 0) against the reference. */
void reference_check_reader(const svdag_reader *r, const reference *ref, svdag_counter_mode cm,
                            svdag_attribute_mode am, int with_rgb, uint64_t *seed);

/* Builds a file from the voxels with the given modes (RGB8 sRGB colors when
 * with_rgb), opens it and runs reference_check_reader on it. Returns the
 * file size. */
size_t reference_build_and_check(const uint32_t *xyz, const uint8_t *rgb, size_t n, uint32_t depth,
                                 svdag_counter_mode cm, svdag_attribute_mode am, int with_rgb,
                                 uint64_t seed);

#endif
