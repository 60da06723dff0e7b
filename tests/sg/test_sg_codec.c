/* The lobe encodings of shaders/svdag_sg.h through the public codec of
 * svdag_sg_pipeline.h: every quantization round trip within the tolerance
 * spec/sg-draft.md states (SG-010..SG-016), and the evaluation of stored
 * bytes equal to the formula over the decoded lobes (SG-030). */
#include <float.h>
#include <math.h>

#include "svdag_sg_pipeline.h"
#include "svdag_testing.h"

/* Tolerances of spec/sg-draft.md, "Lobe encodings". */
#define AXIS8_MAX_DEGREES 0.085  /* oct 2 x 11 bits */
#define AXIS12_MAX_DEGREES 0.008 /* oct 2 x 16 bits */
#define SHARPNESS8_MAX_RELATIVE 0.0048
#define RGB9E5_MAX_RELATIVE 0.00196 /* of the largest channel (half a 9-bit step) */
#define HALF_MAX_RELATIVE 0.00049   /* 2^-11 */

static double uniform(uint64_t *state) {
    return (double)(test_rand(state) >> 11) * (1.0 / 9007199254740992.0);
}

static void random_axis(uint64_t *state, float a[3]) {
    double z = 2 * uniform(state) - 1, phi = 2 * 3.14159265358979 * uniform(state);
    double r = sqrt(1 - z * z);
    a[0] = (float)(r * cos(phi));
    a[1] = (float)(r * sin(phi));
    a[2] = (float)z;
}

static double angle_degrees(const float a[3], const float b[3]) {
    double d = (double)a[0] * b[0] + (double)a[1] * b[1] + (double)a[2] * b[2];
    double la = sqrt((double)a[0] * a[0] + (double)a[1] * a[1] + (double)a[2] * a[2]);
    double lb = sqrt((double)b[0] * b[0] + (double)b[1] * b[1] + (double)b[2] * b[2]);
    d /= la * lb;
    if (d > 1) d = 1;
    return acos(d) * 180.0 / 3.14159265358979;
}

static void half_round_trips_every_finite_half(void) {
    int bad = 0;
    for (uint32_t h = 0; h < 65536; h++) {
        uint32_t e = (h >> 10) & 31;
        if (e == 31) continue; /* infinities and NaN are never written */
        float f = svdag_sg_half_to_float((uint16_t)h);
        uint16_t back = svdag_sg_float_to_half(f);
        if (back != h && !(h == 0x8000 && back == 0x8000)) bad++;
    }
    CHECK_EQ_U64(bad, 0);
    /* Rounding of arbitrary floats: nearest, within half a unit. */
    uint64_t state = 7;
    double worst = 0;
    for (int i = 0; i < 200000; i++) {
        float x = (float)ldexp(uniform(&state) * 2 - 1, (int)(test_rand(&state) % 30) - 14);
        float y = svdag_sg_half_to_float(svdag_sg_float_to_half(x));
        if (fabsf(x) >= 6.1035156e-5f) {
            double rel = fabs((double)y - x) / fabs((double)x);
            if (rel > worst) worst = rel;
        } else {
            CHECK(fabs((double)y - x) <= ldexp(1.0, -25) * 1.0000001);
        }
    }
    CHECK(worst <= HALF_MAX_RELATIVE);
    CHECK(svdag_sg_half_to_float(svdag_sg_float_to_half(1e9f)) ==
          65504.0f); /* clamped, no infinity */
}

static void rgb8_lobes_round_trip_within_tolerance(void) {
    uint64_t state = 11;
    double worst_axis = 0, worst_sharpness = 0, worst_amplitude = 0;
    for (int i = 0; i < 100000; i++) {
        svdag_sg_lobe_value in, out;
        random_axis(&state, in.axis);
        in.sharpness = (float)exp2(-2 + 14 * uniform(&state));
        double scale = ldexp(1.0, (int)(test_rand(&state) % 28) - 14);
        for (int c = 0; c < 3; c++) in.amplitude[c] = (float)(uniform(&state) * scale);
        uint8_t bytes[8];
        svdag_sg_encode_lobe(SVDAG_SG_ENCODING_RGB8, &in, bytes);
        svdag_sg_decode_lobe(SVDAG_SG_ENCODING_RGB8, bytes, &out);
        double a = angle_degrees(in.axis, out.axis);
        if (a > worst_axis) worst_axis = a;
        double s = fabs((double)out.sharpness / in.sharpness - 1);
        if (s > worst_sharpness) worst_sharpness = s;
        /* Relative to the largest channel, down to the format's smallest
         * step (2^-24 below 2^-16). */
        double m =
            fmax(fmax(in.amplitude[0], fmax(in.amplitude[1], in.amplitude[2])), ldexp(1.0, -15));
        for (int c = 0; c < 3; c++) {
            double e = fabs((double)out.amplitude[c] - in.amplitude[c]) / m;
            if (e > worst_amplitude) worst_amplitude = e;
        }
        /* Encoding the decoded lobe again gives the same sharpness and
         * amplitude bytes, and the same axis up to the octahedral seams
         * (where both sides name the same direction). */
        uint8_t again[8];
        svdag_sg_lobe_value twice;
        svdag_sg_encode_lobe(SVDAG_SG_ENCODING_RGB8, &out, again);
        svdag_sg_decode_lobe(SVDAG_SG_ENCODING_RGB8, again, &twice);
        uint32_t sharp_a = (uint32_t)(bytes[2] >> 6 | bytes[3] << 2),
                 sharp_b = (uint32_t)(again[2] >> 6 | again[3] << 2);
        if (memcmp(bytes + 4, again + 4, 4) != 0 || sharp_a != sharp_b ||
            angle_degrees(out.axis, twice.axis) > AXIS8_MAX_DEGREES)
            test_failures++;
    }
    printf("  rgb8: axis %.4f deg, sharpness %.4f%%, amplitude %.4f%% of the largest channel\n",
           worst_axis, 100 * worst_sharpness, 100 * worst_amplitude);
    CHECK(worst_axis <= AXIS8_MAX_DEGREES);
    CHECK(worst_sharpness <= SHARPNESS8_MAX_RELATIVE);
    CHECK(worst_amplitude <= RGB9E5_MAX_RELATIVE);
}

static void rgb12_lobes_round_trip_within_tolerance(void) {
    uint64_t state = 13;
    double worst_axis = 0, worst_sharpness = 0, worst_amplitude = 0;
    for (int i = 0; i < 100000; i++) {
        svdag_sg_lobe_value in, out;
        random_axis(&state, in.axis);
        in.sharpness = (float)exp2(-2 + 14 * uniform(&state));
        for (int c = 0; c < 3; c++) in.amplitude[c] = (float)(0.01 + 100 * uniform(&state));
        uint8_t bytes[12];
        svdag_sg_encode_lobe(SVDAG_SG_ENCODING_RGB12, &in, bytes);
        svdag_sg_decode_lobe(SVDAG_SG_ENCODING_RGB12, bytes, &out);
        double a = angle_degrees(in.axis, out.axis);
        if (a > worst_axis) worst_axis = a;
        double s = fabs((double)out.sharpness / in.sharpness - 1);
        if (s > worst_sharpness) worst_sharpness = s;
        for (int c = 0; c < 3; c++) {
            double e = fabs((double)out.amplitude[c] / in.amplitude[c] - 1);
            if (e > worst_amplitude) worst_amplitude = e;
        }
    }
    printf("  rgb12: axis %.5f deg, sharpness %.4f%%, amplitude %.4f%%\n", worst_axis,
           100 * worst_sharpness, 100 * worst_amplitude);
    CHECK(worst_axis <= AXIS12_MAX_DEGREES);
    CHECK(worst_sharpness <= HALF_MAX_RELATIVE);
    CHECK(worst_amplitude <= HALF_MAX_RELATIVE);
}

static void out_of_range_values_are_clamped(void) {
    svdag_sg_lobe_value in = {{0, 0, 1}, 1e6f, {-1, 1e9f, 0.5f}}, out;
    uint8_t bytes[12];
    svdag_sg_encode_lobe(SVDAG_SG_ENCODING_RGB8, &in, bytes);
    svdag_sg_decode_lobe(SVDAG_SG_ENCODING_RGB8, bytes, &out);
    CHECK(out.sharpness == 4096.0f);
    CHECK(out.amplitude[0] == 0.0f);
    CHECK(out.amplitude[1] == 65408.0f);
    CHECK(out.axis[2] == 1.0f && out.axis[0] == 0.0f && out.axis[1] == 0.0f);
    in.sharpness = 0.001f;
    svdag_sg_encode_lobe(SVDAG_SG_ENCODING_RGB8, &in, bytes);
    svdag_sg_decode_lobe(SVDAG_SG_ENCODING_RGB8, bytes, &out);
    CHECK(out.sharpness == 0.25f);
    /* The axes 0 and +-1 per coordinate are exact. */
    const float exact[6][3] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
    for (int k = 0; k < 6; k++) {
        memcpy(in.axis, exact[k], sizeof in.axis);
        svdag_sg_encode_lobe(SVDAG_SG_ENCODING_RGB8, &in, bytes);
        svdag_sg_decode_lobe(SVDAG_SG_ENCODING_RGB8, bytes, &out);
        CHECK(out.axis[0] == exact[k][0] && out.axis[1] == exact[k][1] &&
              out.axis[2] == exact[k][2]);
    }
}

static void evaluation_is_the_sum_of_the_decoded_lobes(void) {
    uint64_t state = 17;
    const uint32_t encodings[3] = {SVDAG_SG_ENCODING_RGB8, SVDAG_SG_ENCODING_RGB12,
                                   SVDAG_SG_ENCODING_MONO8};
    for (int e = 0; e < 3; e++) {
        uint32_t enc = encodings[e], lb = svdag_sg_encoding_lobe_bytes(enc);
        for (int i = 0; i < 2000; i++) {
            uint32_t k = 1 + (uint32_t)(test_rand(&state) % 16);
            uint8_t element[16 * 12];
            svdag_sg_lobe_value lobes[16];
            for (uint32_t j = 0; j < k; j++) {
                random_axis(&state, lobes[j].axis);
                lobes[j].sharpness = (float)exp2(-2 + 10 * uniform(&state));
                for (int c = 0; c < 3; c++) lobes[j].amplitude[c] = (float)(3 * uniform(&state));
                svdag_sg_encode_lobe(enc, &lobes[j], element + j * lb);
                svdag_sg_decode_lobe(enc, element + j * lb, &lobes[j]);
            }
            float v[3], got[3];
            random_axis(&state, v);
            svdag_sg_eval_element(enc, element, k, v, got);
            for (int c = 0; c < 3; c++) {
                double expect = 0, scale = 0;
                for (uint32_t j = 0; j < k; j++) {
                    double d = (double)lobes[j].axis[0] * v[0] + (double)lobes[j].axis[1] * v[1] +
                               (double)lobes[j].axis[2] * v[2];
                    double g = exp(lobes[j].sharpness * (fmin(d, 1.0) - 1));
                    double a = enc == SVDAG_SG_ENCODING_MONO8 ? lobes[j].amplitude[0]
                                                              : lobes[j].amplitude[c];
                    expect += a * g;
                    scale += fabs(a);
                }
                /* SG-031: within 1e-4 of the sum of |amplitude| (float evaluation). */
                if (fabs(got[c] - expect) > 1e-4 * scale + 1e-30) {
                    if (test_failures < 5)
                        fprintf(stderr, "encoding %u: %g vs %g\n", enc, (double)got[c], expect);
                    test_failures++;
                }
            }
        }
    }
    CHECK_EQ_U64(svdag_sg_encoding_lobe_bytes(99), 0);
}

int main(int argc, char **argv) {
    static const test_case tests[] = {
        {"half_round_trips_every_finite_half", half_round_trips_every_finite_half},
        {"rgb8_lobes_round_trip_within_tolerance", rgb8_lobes_round_trip_within_tolerance},
        {"rgb12_lobes_round_trip_within_tolerance", rgb12_lobes_round_trip_within_tolerance},
        {"out_of_range_values_are_clamped", out_of_range_values_are_clamped},
        {"evaluation_is_the_sum_of_the_decoded_lobes", evaluation_is_the_sum_of_the_decoded_lobes},
    };
    return test_main(argc, argv, tests, sizeof tests / sizeof *tests);
}
