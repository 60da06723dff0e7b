/* sg_codec.c - see sg_codec.h. The decoder is the C build of
 * shaders/svdag_sg.h, so the bytes written here are read by exactly the
 * lines the GPU runs. */
#include "sg_codec.h"

#include "svdag_sg_pipeline.h"

#include <math.h>
#include <string.h>

#include "svdag_sg.h"

uint32_t svdag_sg_codec_lobe_bytes(uint32_t encoding) { return svdag_sg_lobe_bytes(encoding); }

uint16_t svdag_sg_codec_half(float value) {
    uint32_t bits;
    memcpy(&bits, &value, 4);
    uint32_t sign = (bits >> 16) & 0x8000u;
    if (value != value) return (uint16_t)(sign | 0x7E00u);
    float a = fabsf(value);
    if (a >= 65520.0f) return (uint16_t)(sign | 0x7BFFu); /* clamp, no infinities */
    if (a < 5.9604645e-8f * 0.5f) return (uint16_t)sign;
    int e;
    float m = frexpf(a, &e); /* a = m 2^e, m in [0.5, 1) */
    if (e < -13) {
        /* Subnormal half: units of 2^-24, round to nearest even. */
        float units = ldexpf(a, 24);
        float r = nearbyintf(units);
        return (uint16_t)(sign | (uint32_t)r);
    }
    /* Normal: 11 significant bits. */
    float scaled = ldexpf(m, 11); /* [1024, 2048) */
    float r = nearbyintf(scaled);
    if (r >= 2048.0f) {
        r = 1024.0f;
        e += 1;
    }
    uint32_t exponent = (uint32_t)(e + 14);
    if (exponent >= 31u) return (uint16_t)(sign | 0x7BFFu);
    return (uint16_t)(sign | exponent << 10 | ((uint32_t)r - 1024u));
}

float svdag_sg_codec_half_value(uint16_t half) { return svdag_sg_half(half); }

uint32_t svdag_sg_codec_rgb9e5(const float rgb[3]) {
    const float max_value = 511.0f * 128.0f; /* 511 * 2^(31 - 24) */
    float c[3];
    for (int i = 0; i < 3; i++) {
        float v = rgb[i] > 0 ? rgb[i] : 0.0f; /* also NaN to 0 */
        c[i] = v < max_value ? v : max_value;
    }
    float maxc = fmaxf(c[0], fmaxf(c[1], c[2]));
    if (!(maxc > 0)) return 0;
    /* The exponent that gives the largest channel a 9-bit mantissa (frexpf
     * is exact where floor(log2f()) can be off by one next to a power of 2). */
    int e;
    (void)frexpf(maxc, &e);
    e -= 1; /* maxc in [2^e, 2^(e+1)) */
    if (e < -16) e = -16;
    int shared = e + 1 + 15;
    float scale = ldexpf(1.0f, -(shared - 24));
    if (floorf(maxc * scale + 0.5f) >= 512.0f) {
        shared += 1;
        scale *= 0.5f;
    }
    if (shared < 0) shared = 0;
    if (shared > 31) shared = 31;
    scale = ldexpf(1.0f, -(shared - 24));
    uint32_t m[3];
    for (int i = 0; i < 3; i++) {
        float q = floorf(c[i] * scale + 0.5f);
        m[i] = q > 511.0f ? 511u : (uint32_t)q;
    }
    return m[0] | m[1] << 9 | m[2] << 18 | (uint32_t)shared << 27;
}

/* Octahedral code of `bits` per coordinate: the best of the four codes
 * around the continuous one (Cigolle et al. 2014, "precise" encoding). */
static void oct_encode(const float axis[3], uint32_t bits, uint32_t *out_qx, uint32_t *out_qy) {
    float s = fabsf(axis[0]) + fabsf(axis[1]) + fabsf(axis[2]);
    if (!(s > 0)) { s = 1; }
    float x = axis[0] / s, y = axis[1] / s;
    if (axis[2] < 0) {
        float ox = (1.0f - fabsf(y)) * (x >= 0 ? 1.0f : -1.0f);
        float oy = (1.0f - fabsf(x)) * (y >= 0 ? 1.0f : -1.0f);
        x = ox;
        y = oy;
    }
    float c = (float)((1u << (bits - 1u)) - 1u);
    uint32_t top = (1u << bits) - 1u;
    float fx = x * c + c, fy = y * c + c;
    uint32_t bx = (uint32_t)floorf(fx < 0 ? 0 : fx), by = (uint32_t)floorf(fy < 0 ? 0 : fy);
    float best = -2.0f;
    uint32_t qx = bx, qy = by;
    for (uint32_t dy = 0; dy < 2; dy++)
        for (uint32_t dx = 0; dx < 2; dx++) {
            uint32_t cx = bx + dx > top ? top : bx + dx, cy = by + dy > top ? top : by + dy;
            svdag_sg_rgb d = svdag_sg_oct_direction(svdag_sg_oct_coordinate(cx, bits),
                                                    svdag_sg_oct_coordinate(cy, bits));
            float dd = d.r * axis[0] + d.g * axis[1] + d.b * axis[2];
            if (dd > best) {
                best = dd;
                qx = cx;
                qy = cy;
            }
        }
    *out_qx = qx;
    *out_qy = qy;
}

static void put32(uint8_t *p, uint32_t v) {
    p[0] = (uint8_t)v;
    p[1] = (uint8_t)(v >> 8);
    p[2] = (uint8_t)(v >> 16);
    p[3] = (uint8_t)(v >> 24);
}

void svdag_sg_codec_encode_lobe(uint32_t encoding, const float axis[3], float sharpness,
                                const float *amplitude, uint8_t *out) {
    float len = sqrtf(axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]);
    float a[3] = {0, 0, 1};
    if (len > 0) {
        a[0] = axis[0] / len;
        a[1] = axis[1] / len;
        a[2] = axis[2] / len;
    }
    if (encoding == SVDAG_SG_ENC_RGB8 || encoding == SVDAG_SG_ENC_MONO8) {
        uint32_t qx, qy;
        oct_encode(a, 11u, &qx, &qy);
        float l = sharpness > 0 ? log2f(sharpness) : (float)SVDAG_SG_LOG2_SHARPNESS_MIN;
        float q =
            nearbyintf((l - (float)SVDAG_SG_LOG2_SHARPNESS_MIN) *
                       ((float)SVDAG_SG_SHARPNESS_CODES / (float)SVDAG_SG_LOG2_SHARPNESS_RANGE));
        if (!(q > 0)) q = 0;
        if (q > (float)SVDAG_SG_SHARPNESS_CODES) q = (float)SVDAG_SG_SHARPNESS_CODES;
        put32(out, qx | qy << 11 | (uint32_t)q << 22);
        if (encoding == SVDAG_SG_ENC_RGB8) {
            put32(out + 4, svdag_sg_codec_rgb9e5(amplitude));
        } else {
            float m = amplitude[0] > 0 ? amplitude[0] : 0.0f;
            put32(out + 4, svdag_sg_codec_half(m));
        }
    } else if (encoding == SVDAG_SG_ENC_RGB12) {
        uint32_t qx, qy;
        oct_encode(a, 16u, &qx, &qy);
        float s = sharpness > 0 ? sharpness : 0.0f;
        float c[3];
        for (int i = 0; i < 3; i++) c[i] = amplitude[i] > 0 ? amplitude[i] : 0.0f;
        put32(out, qx | qy << 16);
        put32(out + 4, (uint32_t)svdag_sg_codec_half(s) | (uint32_t)svdag_sg_codec_half(c[0])
                                                              << 16);
        put32(out + 8, (uint32_t)svdag_sg_codec_half(c[1]) | (uint32_t)svdag_sg_codec_half(c[2])
                                                                 << 16);
    }
}

void svdag_sg_codec_decode_lobe(uint32_t encoding, const uint8_t *lobe, float out_axis[3],
                                float *out_sharpness, float out_amplitude[3]) {
    svdag_sg_lobe l = svdag_sg_lobe_load(lobe, 0, encoding);
    out_axis[0] = l.ax;
    out_axis[1] = l.ay;
    out_axis[2] = l.az;
    *out_sharpness = l.sharpness;
    out_amplitude[0] = l.r;
    out_amplitude[1] = l.g;
    out_amplitude[2] = l.b;
}

void svdag_sg_codec_eval(uint32_t encoding, const uint8_t *element, uint32_t lobe_count,
                         const float direction[3], float out_rgb[3]) {
    svdag_sg_rgb c =
        svdag_sg_eval(element, 0, lobe_count, encoding, direction[0], direction[1], direction[2]);
    out_rgb[0] = c.r;
    out_rgb[1] = c.g;
    out_rgb[2] = c.b;
}

/* ---- the public codec of svdag_sg_pipeline.h ---------------------------- */

uint32_t svdag_sg_encoding_lobe_bytes(uint32_t encoding) { return svdag_sg_lobe_bytes(encoding); }

void svdag_sg_encode_lobe(uint32_t encoding, const svdag_sg_lobe_value *lobe, uint8_t *out) {
    svdag_sg_codec_encode_lobe(encoding, lobe->axis, lobe->sharpness, lobe->amplitude, out);
}

void svdag_sg_decode_lobe(uint32_t encoding, const uint8_t *lobe, svdag_sg_lobe_value *out) {
    svdag_sg_codec_decode_lobe(encoding, lobe, out->axis, &out->sharpness, out->amplitude);
}

void svdag_sg_eval_element(uint32_t encoding, const uint8_t *element, uint32_t lobe_count,
                           const float direction[3], float out_rgb[3]) {
    svdag_sg_codec_eval(encoding, element, lobe_count, direction, out_rgb);
}

uint16_t svdag_sg_float_to_half(float value) { return svdag_sg_codec_half(value); }
float svdag_sg_half_to_float(uint16_t half) { return svdag_sg_codec_half_value(half); }
