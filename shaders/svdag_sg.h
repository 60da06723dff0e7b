/*
 * svdag_sg.h - decoding and evaluation of spherical-Gaussian light-field
 * lobes (the `sg` attribute semantic, spec/sg-draft.md), one code path that
 * compiles as C11 and as GLSL, like svdag_decode.h, whose language layer and
 * buffer accessor it uses (include that first, or let this file include it).
 *
 * A lobe is G(v) = mu * exp(lambda * (dot(v, u) - 1)) with unit axis u,
 * sharpness lambda > 0 and amplitude mu (RGB, or one channel for visibility
 * lobes). A stream element holds K lobes of one encoding; the radiance a
 * voxel sends toward the unit direction v is the sum of its lobes at v.
 *
 * Lobe encodings (spec/sg-draft.md, "Lobe encodings"; SG-010..SG-016):
 *   SVDAG_SG_ENC_RGB8 (8 bytes, the normative one): word 0 = octahedral
 *     axis 2 x 11 bits | log2 sharpness 10 bits; word 1 = RGB amplitude as
 *     shared-exponent RGB9E5.
 *   SVDAG_SG_ENC_RGB12 (12 bytes): octahedral axis 2 x 16 bits; sharpness,
 *     then R, G, B as IEEE half floats.
 *   SVDAG_SG_ENC_MONO8 (8 bytes, visibility lobes): word 0 as in RGB8;
 *     word 1 = one half-float amplitude in bits 0-15, bits 16-31 zero.
 * Words are little-endian u32 at offsets multiple of 4, read with
 * svdag_read_u32, so the same element bytes work on the CPU and the GPU.
 *
 * Language notes: as in svdag_decode.h (explicit comparisons, SVDAG_U32()
 * casts, no reserved identifiers such as `sample` or `out`, no pointers).
 */
#ifndef SVDAG_SG_H
#define SVDAG_SG_H

#include "svdag_decode.h"

#ifdef SVDAG_GLSL
#define svdag_sg_exp2f exp2
#define svdag_sg_expf exp
#define svdag_sg_ldexpf(x, e) ldexp((x), (e))
#else
#define svdag_sg_exp2f exp2f
#define svdag_sg_expf expf
#define svdag_sg_ldexpf(x, e) ldexpf((x), (e))
#endif

#define SVDAG_SG_ENC_RGB8 1u
#define SVDAG_SG_ENC_RGB12 2u
#define SVDAG_SG_ENC_MONO8 3u

/* Sharpness code range of the 8-byte encodings: lambda = 2^(q * 14 / 1023 - 2),
 * 0.25 .. 4096 in steps of 0.95%. */
#define SVDAG_SG_LOG2_SHARPNESS_MIN (-2.0f)
#define SVDAG_SG_LOG2_SHARPNESS_RANGE 14.0f
#define SVDAG_SG_SHARPNESS_CODES 1023u

/* Bytes of one lobe of an encoding; 0 for an unknown one. */
SVDAG_FN svdag_u32 svdag_sg_lobe_bytes(svdag_u32 encoding) {
    if (encoding == SVDAG_SG_ENC_RGB8 || encoding == SVDAG_SG_ENC_MONO8) return 8u;
    if (encoding == SVDAG_SG_ENC_RGB12) return 12u;
    return 0u;
}

SVDAG_STRUCT(svdag_sg_rgb) {
    svdag_f32 r;
    svdag_f32 g;
    svdag_f32 b;
};

/* A decoded lobe: unit axis, sharpness, amplitude (mono lobes: r = g = b). */
SVDAG_STRUCT(svdag_sg_lobe) {
    svdag_f32 ax;
    svdag_f32 ay;
    svdag_f32 az;
    svdag_f32 sharpness;
    svdag_f32 r;
    svdag_f32 g;
    svdag_f32 b;
};

SVDAG_FN svdag_sg_rgb svdag_sg_rgb_make(svdag_f32 r, svdag_f32 g, svdag_f32 b) {
    svdag_sg_rgb c;
    c.r = r;
    c.g = g;
    c.b = b;
    return c;
}

/* ---- scalar decoders ------------------------------------------------- */

/* IEEE 754 binary16 (bits 0-15 of h) to float, exactly. */
SVDAG_FN svdag_f32 svdag_sg_half(svdag_u32 h) {
#ifdef SVDAG_GLSL
    return unpackHalf2x16(h & 0xFFFFu).x;
#else
    svdag_u32 e = (h >> 10) & 31u;
    svdag_u32 m = h & 1023u;
    svdag_f32 v;
    if (e == 0u)
        v = svdag_sg_ldexpf(SVDAG_F32(m), -24);
    else if (e == 31u)
        v = m == 0u ? INFINITY : NAN;
    else
        v = svdag_sg_ldexpf(SVDAG_F32(m + 1024u), SVDAG_I32(e) - 25);
    return (h & 0x8000u) != 0u ? -v : v;
#endif
}

/* One octahedral coordinate of `bits` bits: code q maps to (q - c) / c
 * with c = 2^(bits-1) - 1, so 0 and +-1 are exact; the top code clamps to 1. */
SVDAG_FN svdag_f32 svdag_sg_oct_coordinate(svdag_u32 q, svdag_u32 bits) {
    svdag_f32 c = SVDAG_F32((1u << (bits - 1u)) - 1u);
    return svdag_minf((SVDAG_F32(q) - c) / c, 1.0f);
}

/* The unit vector of octahedral coordinates (px, py) in [-1, 1]^2
 * (the upper hemisphere is the inner diamond |px| + |py| <= 1). */
SVDAG_FN svdag_sg_rgb svdag_sg_oct_direction(svdag_f32 px, svdag_f32 py) {
    svdag_f32 z = 1.0f - svdag_absf(px) - svdag_absf(py);
    svdag_f32 x = px;
    svdag_f32 y = py;
    if (z < 0.0f) {
        x = (1.0f - svdag_absf(py)) * (px >= 0.0f ? 1.0f : -1.0f);
        y = (1.0f - svdag_absf(px)) * (py >= 0.0f ? 1.0f : -1.0f);
    }
    svdag_f32 len = svdag_sqrtf(x * x + y * y + z * z);
    return svdag_sg_rgb_make(x / len, y / len, z / len);
}

/* Shared-exponent RGB9E5: 9-bit mantissas R (bits 0-8), G (9-17), B
 * (18-26), exponent (27-31, bias 15): channel = m * 2^(e - 24). */
SVDAG_FN svdag_sg_rgb svdag_sg_rgb9e5(svdag_u32 w) {
    svdag_i32 e = SVDAG_I32(w >> 27u) - 24;
    return svdag_sg_rgb_make(svdag_sg_ldexpf(SVDAG_F32(w & 511u), e),
                             svdag_sg_ldexpf(SVDAG_F32((w >> 9u) & 511u), e),
                             svdag_sg_ldexpf(SVDAG_F32((w >> 18u) & 511u), e));
}

/* ---- lobes ----------------------------------------------------------- */

/* Decodes one lobe of `encoding` whose first byte is at `offset` (a
 * multiple of 4) in buf. An unknown encoding gives a zero lobe. */
SVDAG_FN svdag_sg_lobe svdag_sg_lobe_load(svdag_buf buf, svdag_u64 offset, svdag_u32 encoding) {
    svdag_sg_lobe lobe;
    lobe.ax = 0.0f;
    lobe.ay = 0.0f;
    lobe.az = 1.0f;
    lobe.sharpness = 1.0f;
    lobe.r = 0.0f;
    lobe.g = 0.0f;
    lobe.b = 0.0f;
    svdag_u32 w0 = svdag_read_u32(buf, offset);
    svdag_u32 w1 = svdag_read_u32(buf, offset + 4u);
    svdag_sg_rgb axis;
    if (encoding == SVDAG_SG_ENC_RGB8 || encoding == SVDAG_SG_ENC_MONO8) {
        axis = svdag_sg_oct_direction(svdag_sg_oct_coordinate(w0 & 2047u, 11u),
                                      svdag_sg_oct_coordinate((w0 >> 11u) & 2047u, 11u));
        lobe.sharpness =
            svdag_sg_exp2f(SVDAG_F32(w0 >> 22u) * SVDAG_F32(SVDAG_SG_LOG2_SHARPNESS_RANGE /
                                                            SVDAG_F32(SVDAG_SG_SHARPNESS_CODES)) +
                           SVDAG_F32(SVDAG_SG_LOG2_SHARPNESS_MIN));
        if (encoding == SVDAG_SG_ENC_RGB8) {
            svdag_sg_rgb mu = svdag_sg_rgb9e5(w1);
            lobe.r = mu.r;
            lobe.g = mu.g;
            lobe.b = mu.b;
        } else {
            lobe.r = svdag_sg_half(w1 & 0xFFFFu);
            lobe.g = lobe.r;
            lobe.b = lobe.r;
        }
    } else if (encoding == SVDAG_SG_ENC_RGB12) {
        svdag_u32 w2 = svdag_read_u32(buf, offset + 8u);
        axis = svdag_sg_oct_direction(svdag_sg_oct_coordinate(w0 & 0xFFFFu, 16u),
                                      svdag_sg_oct_coordinate(w0 >> 16u, 16u));
        lobe.sharpness = svdag_sg_half(w1 & 0xFFFFu);
        lobe.r = svdag_sg_half(w1 >> 16u);
        lobe.g = svdag_sg_half(w2 & 0xFFFFu);
        lobe.b = svdag_sg_half(w2 >> 16u);
    } else {
        return lobe;
    }
    lobe.ax = axis.r;
    lobe.ay = axis.g;
    lobe.az = axis.b;
    return lobe;
}

/* exp(lambda * (dot(v, u) - 1)) for the unit direction (vx, vy, vz). */
SVDAG_FN svdag_f32 svdag_sg_lobe_weight(SVDAG_IN(svdag_sg_lobe) lobe, svdag_f32 vx, svdag_f32 vy,
                                        svdag_f32 vz) {
    svdag_f32 c = SVDAG_DEREF(lobe).ax * vx + SVDAG_DEREF(lobe).ay * vy + SVDAG_DEREF(lobe).az * vz;
    return svdag_sg_expf(SVDAG_DEREF(lobe).sharpness * (svdag_minf(c, 1.0f) - 1.0f));
}

/* The sum of the `lobe_count` lobes of the element at `offset` toward the
 * unit direction (vx, vy, vz): the radiance a voxel sends that way (or, for
 * visibility lobes, the visibility in r = g = b). */
SVDAG_FN svdag_sg_rgb svdag_sg_eval(svdag_buf buf, svdag_u64 offset, svdag_u32 lobe_count,
                                    svdag_u32 encoding, svdag_f32 vx, svdag_f32 vy, svdag_f32 vz) {
    svdag_sg_rgb sum = svdag_sg_rgb_make(0.0f, 0.0f, 0.0f);
    svdag_u32 stride = svdag_sg_lobe_bytes(encoding);
    for (svdag_u32 k = 0u; k < lobe_count; k++) {
        svdag_sg_lobe lobe = svdag_sg_lobe_load(buf, offset + SVDAG_U64(k * stride), encoding);
        svdag_f32 w = svdag_sg_lobe_weight(SVDAG_REF(lobe), vx, vy, vz);
        sum.r += lobe.r * w;
        sum.g += lobe.g * w;
        sum.b += lobe.b * w;
    }
    return sum;
}

/* The visibility-weighted environment term of a voxel (spec SG-040):
 * reflected environment light toward the mirror direction (rx, ry, rz) is
 * V(r) * E(r), where V, the illumination-weighted environment visibility,
 * is the sum of the voxel's visibility lobes at r clamped to [0, 1] and E
 * (er, eg, eb) the environment map pre-convolved with the voxel's
 * reflection lobe, looked up at r by the caller. */
SVDAG_FN svdag_sg_rgb svdag_sg_env_term(svdag_buf buf, svdag_u64 offset, svdag_u32 lobe_count,
                                        svdag_u32 encoding, svdag_f32 rx, svdag_f32 ry,
                                        svdag_f32 rz, svdag_f32 er, svdag_f32 eg, svdag_f32 eb) {
    svdag_sg_rgb v = svdag_sg_eval(buf, offset, lobe_count, encoding, rx, ry, rz);
    svdag_f32 vis = svdag_minf(svdag_maxf(v.r, 0.0f), 1.0f);
    return svdag_sg_rgb_make(vis * er, vis * eg, vis * eb);
}

#endif /* SVDAG_SG_H */
