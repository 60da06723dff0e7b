/* Segmentation for the native colour codec: cuts a run of colours into
 * blocks (length, bits per weight) with the fewest bits such that every
 * block meets the error bound.
 *
 * Exact optimal segmentation would fit every candidate block, O(n * L) fits
 * of O(L) work each. Instead:
 *   1. For every start s and every bpw b, a two-pointer sweep finds the
 *      longest block [s, e_b(s)) whose ESTIMATED error meets the bound. The
 *      estimate is O(1) per candidate from prefix sums (mean, covariance:
 *      the error off the principal axis, exact for bpw 0) and range minima
 *      and maxima (the spread along the axis, hence the quantization step).
 *   2. A dynamic programme over the positions, backwards, takes for every s
 *      the cheapest (bits) block among all b and all lengths up to e_b(s);
 *      with cost = overhead(b) + b * length + best(end), the minimum over
 *      lengths is a sliding-window minimum, so the whole programme is
 *      O(n * bpw count).
 *   3. The caller fits the chosen blocks exactly and splits any block whose
 *      exact error misses the bound (native_segment_fix in the encoder), so
 *      the estimate only steers the cut; it never decides whether the bound
 *      holds.
 * Everything is sequential integer/double arithmetic on one macro run, so
 * the result does not depend on threads. */
#include "codec_native.h"

#include <math.h>

typedef struct range_stats {
    const int64_t *s1;   /* 3 per position: prefix sums of r, g, b */
    const int64_t *s2;   /* 6 per position: rr gg bb rg rb gb */
    uint8_t *table;      /* sparse tables: [level][position][min r, max r, min g, max g, min b, max b] */
    uint32_t n, levels;
} range_stats;

static inline uint32_t floor_log2(uint32_t v) { return 31u - (uint32_t)__builtin_clz(v); }

static inline const uint8_t *table_at(const range_stats *r, uint32_t level, uint32_t position) {
    return r->table + ((size_t)level * r->n + position) * 6;
}

/* Per channel, max - min over [s, e): two overlapping power-of-two windows
 * of the sparse table, 6 interleaved bytes each (two cache lines). */
static void range_extent(const range_stats *r, uint32_t s, uint32_t e, uint32_t extent[3]) {
    uint32_t len = e - s, lv = floor_log2(len);
    const uint8_t *a = table_at(r, lv, s), *b = table_at(r, lv, e - (1u << lv));
    for (uint32_t k = 0; k < 3; k++) {
        uint8_t lo = a[2 * k] < b[2 * k] ? a[2 * k] : b[2 * k];
        uint8_t hi = a[2 * k + 1] > b[2 * k + 1] ? a[2 * k + 1] : b[2 * k + 1];
        extent[k] = (uint32_t)(hi - lo);
    }
}

/* Estimated SSE of the block [s, e) with bpw b; axis is a warm start for
 * the power iteration and gets the block's principal axis. */
static double estimate_sse(const range_stats *r, uint32_t s, uint32_t e, uint32_t b,
                           const native_segment_params *p, double axis[3]) {
    double n = (double)(e - s), inv_n = 1.0 / n;
    const int64_t *a1 = r->s1 + 3 * (size_t)s, *b1 = r->s1 + 3 * (size_t)e;
    const int64_t *a2 = r->s2 + 6 * (size_t)s, *b2 = r->s2 + 6 * (size_t)e;
    double m[3], c[6];
    for (int k = 0; k < 3; k++) m[k] = (double)(b1[k] - a1[k]);
    c[0] = (double)(b2[0] - a2[0]) - m[0] * m[0] * inv_n;
    c[1] = (double)(b2[1] - a2[1]) - m[1] * m[1] * inv_n;
    c[2] = (double)(b2[2] - a2[2]) - m[2] * m[2] * inv_n;
    double trace = c[0] + c[1] + c[2];
    if (b == 0) return trace + n * p->b0_quant_error;
    if (trace <= 1e-9) return n * p->endpoint_quant_error;
    c[3] = (double)(b2[3] - a2[3]) - m[0] * m[1] * inv_n;
    c[4] = (double)(b2[4] - a2[4]) - m[0] * m[2] * inv_n;
    c[5] = (double)(b2[5] - a2[5]) - m[1] * m[2] * inv_n;
    /* Three power steps from the previous block's axis (the axis changes
     * slowly along the sweep), normalized once: entries stay below 2^64
     * times the start, far from overflow. */
    double v0 = axis[0], v1 = axis[1], v2 = axis[2];
    for (int it = 0; it < 3; it++) {
        double w0 = c[0] * v0 + c[3] * v1 + c[4] * v2;
        double w1 = c[3] * v0 + c[1] * v1 + c[5] * v2;
        double w2 = c[4] * v0 + c[5] * v1 + c[2] * v2;
        v0 = w0 * 1e-6;
        v1 = w1 * 1e-6;
        v2 = w2 * 1e-6;
    }
    double len2 = v0 * v0 + v1 * v1 + v2 * v2;
    if (!(len2 > 1e-200)) return trace + n * p->endpoint_quant_error;
    /* With the unnormalized axis v: lambda = v'Cv / v'v (Rayleigh
     * quotient), the range along the unit axis is q / |v| with q =
     * sum |v_k| extent_k, and kappa = lambda / (n range^2) = v'Cv / (n q^2):
     * no square root. */
    double w0 = c[0] * v0 + c[3] * v1 + c[4] * v2;
    double w1 = c[3] * v0 + c[1] * v1 + c[5] * v2;
    double w2 = c[4] * v0 + c[5] * v1 + c[2] * v2;
    double vcv = w0 * v0 + w1 * v1 + w2 * v2;
    double inv_len2 = 1.0 / len2;
    double lambda = vcv * inv_len2;
    if (lambda > trace) lambda = trace;
    double norm = 1.0 / (fabs(v0) + fabs(v1) + fabs(v2));
    axis[0] = v0 * norm;
    axis[1] = v1 * norm;
    axis[2] = v2 * norm;
    uint32_t ext[3];
    range_extent(r, s, e, ext);
    double q = fabs(v0) * ext[0] + fabs(v1) * ext[1] + fabs(v2) * ext[2];
    double range2 = q * q * inv_len2;
    /* Spread along the axis relative to the range: kappa = 1/12 for
     * uniformly spread colours (the quantization error is then step^2 /
     * 12), up to 1/4 when the colours sit at the two ends (palette data: no
     * error at one bit and above). Scale the estimate down between the two. */
    double shape = 1.0;
    if (q > 0) {
        double kappa = vcv / (n * q * q);
        shape = (0.25 - kappa) * 6.0;
        if (shape > 1.0) shape = 1.0;
        if (shape < 0.0) shape = 0.0;
    }
    double il = p->inverse_levels[b];
    return (trace - lambda) +
           n * (p->quant_factor * shape * range2 * il * il * (1.0 / 12.0) + p->endpoint_quant_error);
}

size_t native_segment_scratch_size(uint32_t n) {
    uint32_t levels = n > 1 ? floor_log2(n > NATIVE_MAX_WEIGHTED_LENGTH ? NATIVE_MAX_WEIGHTED_LENGTH : n) + 1
                            : 1;
    size_t sz = 0;
    sz += sizeof(int64_t) * 3 * ((size_t)n + 1);       /* s1 */
    sz += sizeof(int64_t) * 6 * ((size_t)n + 1);       /* s2 */
    sz += (size_t)levels * 6 * n;                       /* sparse tables */
    sz += sizeof(uint32_t) * ((size_t)n + 1) * (NATIVE_MAX_BPW + 1); /* ends */
    sz += sizeof(double) * ((size_t)n + 1);             /* best */
    sz += sizeof(uint32_t) * ((size_t)n + 1) * (NATIVE_MAX_BPW + 1); /* deques */
    sz += sizeof(uint32_t) * ((size_t)n + 1);           /* choice */
    return sz + 64;
}

uint32_t native_segment(const uint8_t *rgb, uint32_t n, const native_segment_params *p,
                        void *scratch, native_segment_block *out_blocks) {
    if (n == 0) return 0;
    uint32_t wmax = p->max_weighted_length;
    uint32_t levels = n > 1 ? floor_log2(n > wmax ? wmax : n) + 1 : 1;
    uint8_t *mem = scratch;
    int64_t *s1 = (int64_t *)mem;
    mem += sizeof(int64_t) * 3 * ((size_t)n + 1);
    int64_t *s2 = (int64_t *)mem;
    mem += sizeof(int64_t) * 6 * ((size_t)n + 1);
    /* 8-byte arrays first, then the 4-byte ones, then bytes: each stays
     * aligned to its type. */
    double *best = (double *)mem;
    mem += sizeof(double) * ((size_t)n + 1);
    uint32_t *ends = (uint32_t *)mem;
    mem += sizeof(uint32_t) * ((size_t)n + 1) * (NATIVE_MAX_BPW + 1);
    uint32_t *deque = (uint32_t *)mem;
    mem += sizeof(uint32_t) * ((size_t)n + 1) * (NATIVE_MAX_BPW + 1);
    uint32_t *choice = (uint32_t *)mem;
    mem += sizeof(uint32_t) * ((size_t)n + 1);
    range_stats rs = {s1, s2, mem, n, levels};

    for (int k = 0; k < 3; k++) s1[k] = 0;
    for (int k = 0; k < 6; k++) s2[k] = 0;
    for (uint32_t i = 0; i < n; i++) {
        const uint8_t *c = rgb + 3 * (size_t)i;
        int64_t *a = s1 + 3 * (size_t)i, *b = a + 3;
        int64_t *a2 = s2 + 6 * (size_t)i, *b2 = a2 + 6;
        for (int k = 0; k < 3; k++) b[k] = a[k] + c[k];
        b2[0] = a2[0] + c[0] * c[0];
        b2[1] = a2[1] + c[1] * c[1];
        b2[2] = a2[2] + c[2] * c[2];
        b2[3] = a2[3] + c[0] * c[1];
        b2[4] = a2[4] + c[0] * c[2];
        b2[5] = a2[5] + c[1] * c[2];
    }
    for (uint32_t i = 0; i < n; i++) {
        uint8_t *t = rs.table + 6 * (size_t)i;
        const uint8_t *c = rgb + 3 * (size_t)i;
        t[0] = t[1] = c[0];
        t[2] = t[3] = c[1];
        t[4] = t[5] = c[2];
    }
    for (uint32_t lv = 1; lv < levels; lv++) {
        const uint8_t *prev = rs.table + (size_t)(lv - 1) * n * 6;
        uint8_t *cur = rs.table + (size_t)lv * n * 6;
        size_t half = (size_t)6 << (lv - 1);
        for (size_t i = 0; i + ((size_t)1 << lv) <= n; i++) {
            const uint8_t *a = prev + 6 * i, *b = a + half;
            uint8_t *t = cur + 6 * i;
            for (int k = 0; k < 6; k += 2) {
                t[k] = a[k] < b[k] ? a[k] : b[k];
                t[k + 1] = a[k + 1] > b[k + 1] ? a[k + 1] : b[k + 1];
            }
        }
    }

    /* 1. Longest estimated-feasible block per start and bpw (two pointers). */
    uint32_t bmax = p->max_bpw;
    for (uint32_t b = 0; b <= bmax; b++) {
        uint32_t *end = ends + (size_t)b * (n + 1);
        uint32_t e = 1;
        double axis[3] = {0.57735, 0.57735, 0.57735};
        uint32_t maxlen = b ? wmax : p->max_length;
        for (uint32_t s = 0; s < n; s++) {
            if (e < s + 1) e = s + 1;
            uint32_t limit = s + maxlen < n ? s + maxlen : n;
            if (e > limit) e = limit;
            while (e < limit) {
                double est = estimate_sse(&rs, s, e + 1, b, p, axis);
                if (est > p->sse_per_color * (double)(e + 1 - s)) break;
                e++;
            }
            end[s] = e;
        }
    }

    /* 2. Backward dynamic programme with one sliding-window minimum per bpw:
     * h_b(t) = best[t] + b * t, cost(s -> t) = overhead(b) - b * s + h_b(t). */
    uint32_t lo[NATIVE_MAX_BPW + 1], hi[NATIVE_MAX_BPW + 1];
    for (uint32_t b = 0; b <= bmax; b++) lo[b] = hi[b] = 0;
    best[n] = 0;
    for (uint32_t s = n; s-- > 0;) {
        double best_cost = 1e300;
        uint32_t best_choice = 0;
        for (uint32_t b = 0; b <= bmax; b++) {
            uint32_t *dq = deque + (size_t)b * (n + 1);
            uint32_t t_new = s + 1;
            double h_new = best[t_new] + (double)b * t_new;
            while (hi[b] > lo[b] && best[dq[hi[b] - 1]] + (double)b * dq[hi[b] - 1] >= h_new) hi[b]--;
            dq[hi[b]++] = t_new;
            uint32_t e = ends[(size_t)b * (n + 1) + s];
            while (lo[b] < hi[b] && dq[lo[b]] > e) lo[b]++;
            if (lo[b] == hi[b]) continue; /* cannot happen: t = s + 1 <= e */
            uint32_t t = dq[lo[b]];
            double cost = p->overhead[b] + (double)b * (t - s) + best[t];
            if (cost < best_cost) {
                best_cost = cost;
                best_choice = (t - s) | (b << 24);
            }
        }
        best[s] = best_cost;
        choice[s] = best_choice;
    }
    uint32_t count = 0;
    for (uint32_t s = 0; s < n;) {
        uint32_t len = choice[s] & 0xFFFFFFu, b = choice[s] >> 24;
        out_blocks[count].start = s;
        out_blocks[count].length = len;
        out_blocks[count].bpw = b;
        count++;
        s += len;
    }
    return count;
}
