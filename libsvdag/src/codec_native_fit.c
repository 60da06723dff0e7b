/* Block fitting for the native colour codec: given a run of colours and a
 * weight width, find two endpoints and one weight per colour whose decoded
 * colours (the normative integer interpolation of codec_native.h) are close
 * to the input, and measure the error exactly as the decoder will see it.
 * The encoder's segmentation calls this many times per colour, so the cheap
 * fit (principal axis, extremes, nearest level) is separate from the
 * refinement (least-squares endpoints for the chosen weights) that only the
 * final blocks get. */
#include "codec_native.h"

#include <math.h>

/* Principal axis of the colours by power iteration on the 3x3 covariance.
 * Returns false when the colours are all equal (no axis). */
static bool principal_axis(const uint8_t *rgb, uint32_t n, double mean[3], double axis[3]) {
    double s[3] = {0, 0, 0};
    for (uint32_t i = 0; i < n; i++)
        for (int k = 0; k < 3; k++) s[k] += rgb[3 * i + k];
    for (int k = 0; k < 3; k++) mean[k] = s[k] / n;
    double c[6] = {0, 0, 0, 0, 0, 0}; /* xx yy zz xy xz yz */
    for (uint32_t i = 0; i < n; i++) {
        double d0 = rgb[3 * i] - mean[0], d1 = rgb[3 * i + 1] - mean[1],
               d2 = rgb[3 * i + 2] - mean[2];
        c[0] += d0 * d0;
        c[1] += d1 * d1;
        c[2] += d2 * d2;
        c[3] += d0 * d1;
        c[4] += d0 * d2;
        c[5] += d1 * d2;
    }
    double trace = c[0] + c[1] + c[2];
    if (trace <= 1e-9) return false;
    /* Start from the largest diagonal direction: never orthogonal to the
     * principal axis unless two eigenvalues tie, where any axis will do. */
    double v[3] = {0, 0, 0};
    int big = c[0] >= c[1] && c[0] >= c[2] ? 0 : (c[1] >= c[2] ? 1 : 2);
    v[big] = 1;
    for (int it = 0; it < 8; it++) {
        double w0 = c[0] * v[0] + c[3] * v[1] + c[4] * v[2];
        double w1 = c[3] * v[0] + c[1] * v[1] + c[5] * v[2];
        double w2 = c[4] * v[0] + c[5] * v[1] + c[2] * v[2];
        double len = sqrt(w0 * w0 + w1 * w1 + w2 * w2);
        if (len <= 1e-12) break;
        v[0] = w0 / len;
        v[1] = w1 / len;
        v[2] = w2 / len;
    }
    axis[0] = v[0];
    axis[1] = v[1];
    axis[2] = v[2];
    return true;
}

static inline uint32_t clamp_quantize(double value, uint32_t bits) {
    uint32_t max = (1u << bits) - 1u;
    double q = value * max / 255.0 + 0.5;
    if (q <= 0) return 0;
    if (q >= max) return max;
    return (uint32_t)q;
}

/* Quantizes an 8-bit-range colour to the stream's endpoint precision, picking
 * per channel the code whose expansion is nearest (bit replication is not
 * linear, so rounding alone is sometimes one code off). */
static void quantize_endpoint(const double c[3], const uint8_t bits[3], uint8_t out_code[3]) {
    for (int k = 0; k < 3; k++) {
        uint32_t q = clamp_quantize(c[k], bits[k]);
        uint32_t best = q;
        double best_err = 1e30;
        for (int d = -1; d <= 1; d++) {
            int64_t t = (int64_t)q + d;
            if (t < 0 || t > (int64_t)((1u << bits[k]) - 1u)) continue;
            double e = native_expand((uint32_t)t, bits[k]) - c[k];
            if (e * e < best_err) {
                best_err = e * e;
                best = (uint32_t)t;
            }
        }
        out_code[k] = (uint8_t)best;
    }
}

/* Assigns every colour its nearest palette level and returns the squared
 * error sum; *out_max gets the largest squared error of one colour. */
static uint64_t assign_weights(const uint8_t *rgb, uint32_t n, uint32_t bpw, const uint8_t e0[3],
                               const uint8_t e1[3], uint8_t *weights, uint32_t *out_max) {
    uint32_t levels = 1u << bpw;
    uint8_t palette[32][3];
    for (uint32_t w = 0; w < levels; w++) native_interpolate(e0, e1, bpw, w, palette[w]);
    /* Projection onto the endpoint line gives the right level or a neighbour. */
    int32_t d[3] = {(int32_t)e1[0] - e0[0], (int32_t)e1[1] - e0[1], (int32_t)e1[2] - e0[2]};
    int64_t dd = (int64_t)d[0] * d[0] + (int64_t)d[1] * d[1] + (int64_t)d[2] * d[2];
    uint64_t sse = 0;
    uint32_t worst = 0;
    for (uint32_t i = 0; i < n; i++) {
        const uint8_t *c = rgb + 3 * i;
        int32_t guess = 0;
        if (dd > 0) {
            int64_t t = (int64_t)(c[0] - e0[0]) * d[0] + (int64_t)(c[1] - e0[1]) * d[1] +
                        (int64_t)(c[2] - e0[2]) * d[2];
            guess = (int32_t)((t * (int64_t)(levels - 1) * 2 + dd) / (2 * dd));
            if (t < 0) guess = 0;
            if (guess > (int32_t)(levels - 1)) guess = (int32_t)(levels - 1);
        }
        uint32_t best_w = 0, best_e = UINT32_MAX;
        int32_t lo = guess > 0 ? guess - 1 : 0;
        int32_t hi = guess + 1 < (int32_t)levels ? guess + 1 : (int32_t)levels - 1;
        for (int32_t w = lo; w <= hi; w++) {
            int32_t a = (int32_t)c[0] - palette[w][0], b = (int32_t)c[1] - palette[w][1],
                    g = (int32_t)c[2] - palette[w][2];
            uint32_t e = (uint32_t)(a * a + b * b + g * g);
            if (e < best_e) {
                best_e = e;
                best_w = (uint32_t)w;
            }
        }
        if (weights) weights[i] = (uint8_t)best_w;
        sse += best_e;
        if (best_e > worst) worst = best_e;
    }
    *out_max = worst;
    return sse;
}

uint64_t native_block_weights(const uint8_t *rgb, uint32_t n, uint32_t bpw, const uint8_t e0[3],
                              const uint8_t e1[3], uint8_t *weights, uint32_t *out_max) {
    return assign_weights(rgb, n, bpw, e0, e1, weights, out_max);
}

void native_fit_block(const uint8_t *rgb, uint32_t n, uint32_t bpw, const uint8_t endpoint_bits[3],
                      native_block_fit *out, uint8_t *weights) {
    double mean[3], axis[3];
    if (bpw == 0) {
        double s[3] = {0, 0, 0};
        for (uint32_t i = 0; i < n; i++)
            for (int k = 0; k < 3; k++) s[k] += rgb[3 * i + k];
        for (int k = 0; k < 3; k++) out->e0[k] = (uint8_t)(s[k] / n + 0.5);
        memcpy(out->e1, out->e0, 3);
        uint64_t sse = 0;
        uint32_t worst = 0;
        for (uint32_t i = 0; i < n; i++) {
            uint32_t e = 0;
            for (int k = 0; k < 3; k++) {
                int32_t d = (int32_t)rgb[3 * i + k] - out->e0[k];
                e += (uint32_t)(d * d);
            }
            sse += e;
            if (e > worst) worst = e;
        }
        out->sse = sse;
        out->max_error = worst;
        return;
    }
    if (!principal_axis(rgb, n, mean, axis)) { axis[0] = axis[1] = axis[2] = 0; }
    double tmin = 0, tmax = 0;
    for (uint32_t i = 0; i < n; i++) {
        double t = (rgb[3 * i] - mean[0]) * axis[0] + (rgb[3 * i + 1] - mean[1]) * axis[1] +
                   (rgb[3 * i + 2] - mean[2]) * axis[2];
        if (t < tmin) tmin = t;
        if (t > tmax) tmax = t;
    }
    double c0[3], c1[3];
    for (int k = 0; k < 3; k++) {
        c0[k] = mean[k] + tmin * axis[k];
        c1[k] = mean[k] + tmax * axis[k];
    }
    uint8_t q0[3], q1[3];
    quantize_endpoint(c0, endpoint_bits, q0);
    quantize_endpoint(c1, endpoint_bits, q1);
    for (int k = 0; k < 3; k++) {
        out->code0[k] = q0[k];
        out->code1[k] = q1[k];
        out->e0[k] = native_expand(q0[k], endpoint_bits[k]);
        out->e1[k] = native_expand(q1[k], endpoint_bits[k]);
    }
    out->sse = assign_weights(rgb, n, bpw, out->e0, out->e1, weights, &out->max_error);
}

void native_refine_block(const uint8_t *rgb, uint32_t n, uint32_t bpw,
                         const uint8_t endpoint_bits[3], uint32_t max_error_cap,
                         native_block_fit *fit, uint8_t *weights, uint8_t *trial_w) {
    if (bpw == 0 || n < 2) return;
    for (int round = 0; round < 2; round++) {
        /* Least squares for c_i ~ (1 - a_i) e0 + a_i e1 with the weights fixed. */
        double saa = 0, sab = 0, sbb = 0, xa[3] = {0, 0, 0}, xb[3] = {0, 0, 0};
        for (uint32_t i = 0; i < n; i++) {
            double a = native_weight_table(bpw, weights[i]) / 64.0, b = 1.0 - a;
            saa += b * b;
            sab += a * b;
            sbb += a * a;
            for (int k = 0; k < 3; k++) {
                xa[k] += b * rgb[3 * i + k];
                xb[k] += a * rgb[3 * i + k];
            }
        }
        double det = saa * sbb - sab * sab;
        if (fabs(det) < 1e-9) return;
        double c0[3], c1[3];
        for (int k = 0; k < 3; k++) {
            c0[k] = (sbb * xa[k] - sab * xb[k]) / det;
            c1[k] = (saa * xb[k] - sab * xa[k]) / det;
        }
        native_block_fit trial;
        quantize_endpoint(c0, endpoint_bits, trial.code0);
        quantize_endpoint(c1, endpoint_bits, trial.code1);
        for (int k = 0; k < 3; k++) {
            trial.e0[k] = native_expand(trial.code0[k], endpoint_bits[k]);
            trial.e1[k] = native_expand(trial.code1[k], endpoint_bits[k]);
        }
        trial.sse = assign_weights(rgb, n, bpw, trial.e0, trial.e1, trial_w, &trial.max_error);
        if (trial.sse >= fit->sse || trial.max_error > max_error_cap) return;
        *fit = trial;
        memcpy(weights, trial_w, n);
    }
}
