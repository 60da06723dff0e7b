/* Random lobe elements and query directions shared by the GLSL and Python
 * evaluation tests: deterministic for a seed, every encoding, 1..16 lobes,
 * sharpnesses over the whole code range, axes and directions anywhere on
 * the sphere (including exactly on the octahedral seams and poles). */
#ifndef SVDAG_SG_TEST_LOBES_H
#define SVDAG_SG_TEST_LOBES_H

#include <math.h>
#include <stdint.h>

#include "svdag_sg_pipeline.h"
#include "svdag_testing.h"

static inline double sg_test_uniform(uint64_t *state) {
    return (double)(test_rand(state) >> 11) * (1.0 / 9007199254740992.0);
}

static inline void sg_test_direction(uint64_t *state, float d[3]) {
    uint64_t kind = test_rand(state) % 16;
    if (kind == 0) { /* a pole or an axis */
        uint64_t a = test_rand(state) % 6;
        d[0] = d[1] = d[2] = 0;
        d[a / 2] = a % 2 ? -1.0f : 1.0f;
        return;
    }
    double z = 2 * sg_test_uniform(state) - 1, phi = 2 * 3.14159265358979 * sg_test_uniform(state);
    double r = sqrt(1 - z * z);
    d[0] = (float)(r * cos(phi));
    d[1] = (float)(r * sin(phi));
    d[2] = (float)z;
    if (kind == 1) d[0] = 0; /* on a seam of the lower half */
    double l = sqrt((double)d[0] * d[0] + (double)d[1] * d[1] + (double)d[2] * d[2]);
    for (int k = 0; k < 3; k++) d[k] = (float)(d[k] / l);
}

/* Fills element with k lobes of encoding; returns its byte count. */
static inline uint32_t sg_test_element(uint64_t *state, uint32_t encoding, uint32_t k,
                                       uint8_t *element) {
    uint32_t lb = svdag_sg_encoding_lobe_bytes(encoding);
    for (uint32_t j = 0; j < k; j++) {
        svdag_sg_lobe_value l;
        sg_test_direction(state, l.axis);
        l.sharpness = (float)exp2(-2 + 14 * sg_test_uniform(state));
        double scale = exp2(-6 + 12 * sg_test_uniform(state));
        for (int c = 0; c < 3; c++) l.amplitude[c] = (float)(scale * sg_test_uniform(state));
        svdag_sg_encode_lobe(encoding, &l, element + j * lb);
    }
    return k * lb;
}

#endif
