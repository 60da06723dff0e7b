/* Segmentation for the native colour codec: cuts a run of colours into
 * blocks (kind: bpw 0..5 or literal; length) with the fewest bits such that
 * every block meets the error bound.
 *
 * Exact optimal segmentation would fit every candidate block, O(n * L) fits
 * of O(L) work each. Instead:
 *   1. For every start s and every kind, a two-pointer sweep finds the
 *      longest block [s, e_k(s)) whose predicted error meets the bound.
 *      For bpw 0 the prediction is exact or an upper bound, in O(1): the
 *      squared error around the rounded mean from prefix sums (RMS bound),
 *      or the distance from the bounding box's centre to its farthest
 *      corner, from sliding-window minima and maxima (per-colour bound).
 *      For bpw > 0 it is an estimate from prefix sums (mean, covariance:
 *      the error off the principal axis) and range minima and maxima (the
 *      spread along the axis, hence the quantization step). A literal
 *      block is exact at any length.
 *   2. A dynamic programme over the positions, backwards, takes for every s
 *      the cheapest (bits) block among all kinds and all lengths up to
 *      e_k(s); with cost = overhead(k) + bits(k) * length + best(end), the
 *      minimum over lengths is a sliding-window minimum, so the whole
 *      programme is O(n * kinds).
 *   3. The encoder fits the chosen blocks exactly. A block whose exact
 *      error misses the bound lowers that start's candidate end
 *      (native_segment_limit) and the programme runs again, so a wrong
 *      estimate costs a re-optimized cut around it, not a cascade of
 *      splits.
 * Everything is sequential integer/double arithmetic on one macro run, so
 * the result does not depend on threads. */
#include "codec_native.h"

#include <math.h>

typedef struct segment_state {
    const uint8_t *rgb;
    const native_segment_params *p;
    uint32_t n, levels;
    uint32_t kinds; /* bpw 0..max_bpw, then the literal kind */
    int64_t *s1;    /* 3 per position: prefix sums of r, g, b */
    int64_t *s2;    /* 6 per position: rr gg bb rg rb gb */
    uint8_t *table; /* sparse tables: [level][position][min r, max r, min g, max g, min b, max b] */
    double *best;
    uint32_t *ends;  /* (n + 1) per kind */
    uint32_t *deque; /* (n + 1) per kind */
    uint32_t *choice;
    uint32_t *window;           /* 6 * (n + 1): the bpw-0 sweep's min/max deques */
    uint8_t near_code[3][256];  /* nearest code of the precision per 8-bit value */
    uint8_t near_value[3][256]; /* its expansion */
} segment_state;

static inline uint32_t floor_log2(uint32_t v) { return 31u - (uint32_t)__builtin_clz(v); }

static inline const uint8_t *table_at(const segment_state *r, uint32_t level, uint32_t position) {
    return r->table + ((size_t)level * r->n + position) * 6;
}

/* Per channel, max - min over [s, e): two overlapping power-of-two windows
 * of the sparse table, 6 interleaved bytes each (two cache lines). */
static void range_extent(const segment_state *r, uint32_t s, uint32_t e, uint32_t extent[3]) {
    uint32_t len = e - s, lv = floor_log2(len);
    const uint8_t *a = table_at(r, lv, s), *b = table_at(r, lv, e - (1u << lv));
    for (uint32_t k = 0; k < 3; k++) {
        uint8_t lo = a[2 * k] < b[2 * k] ? a[2 * k] : b[2 * k];
        uint8_t hi = a[2 * k + 1] > b[2 * k + 1] ? a[2 * k + 1] : b[2 * k + 1];
        extent[k] = (uint32_t)(hi - lo);
    }
}

/* The code of `bits` bits whose expansion is nearest to v (the lower one
 * on a tie): rounding gives it or a neighbour (bit replication is not
 * linear). */
static uint32_t nearest_code(uint32_t v, uint32_t bits) {
    uint32_t max = (1u << bits) - 1, q = (v * max + 127) / 255, best = q, best_d = 1u << 30;
    for (uint32_t t = q > 0 ? q - 1 : 0; t <= q + 1 && t <= max; t++) {
        uint32_t x = native_expand(t, bits), d = x > v ? x - v : v - x;
        if (d < best_d) {
            best_d = d;
            best = t;
        }
    }
    return best;
}

/* The nearest code's expansion of every 8-bit value, per channel. */
static void nearest_codes(const uint8_t bits[3], uint8_t code[3][256], uint8_t value[3][256]) {
    for (int k = 0; k < 3; k++)
        for (uint32_t v = 0; v < 256; v++) {
            code[k][v] = (uint8_t)nearest_code(v, bits[k]);
            value[k][v] = native_expand(code[k][v], bits[k]);
        }
}

/* The 8-bit target of a bpw-0 block's colour: the box centre (per-colour
 * bound) or the mean rounded to nearest (RMS bound). */
static inline uint32_t bpw0_target_max(uint32_t lo, uint32_t hi) { return (lo + hi + 1) / 2; }
static inline uint32_t bpw0_target_rms(int64_t sum, uint32_t n) {
    return (uint32_t)((2 * sum + n) / (2 * (int64_t)n));
}

void native_bpw0_colour(const uint8_t *rgb, uint32_t n, svdag_color_metric metric,
                        const uint8_t endpoint_bits[3], uint8_t code[3], uint8_t colour[3]) {
    for (int k = 0; k < 3; k++) {
        uint32_t target;
        if (metric == SVDAG_METRIC_MAX_RGB) {
            uint32_t lo = 255, hi = 0;
            for (uint32_t i = 0; i < n; i++) {
                uint32_t v = rgb[3 * (size_t)i + k];
                if (v < lo) lo = v;
                if (v > hi) hi = v;
            }
            target = bpw0_target_max(lo, hi);
        } else {
            int64_t sum = 0;
            for (uint32_t i = 0; i < n; i++) sum += rgb[3 * (size_t)i + k];
            target = bpw0_target_rms(sum, n);
        }
        code[k] = (uint8_t)nearest_code(target, endpoint_bits[k]);
        colour[k] = native_expand(code[k], endpoint_bits[k]);
    }
}

/* Exact squared error of the bpw-0 block [s, e) under an RMS bound (its
 * colour is the rounded mean's nearest code). */
static uint64_t bpw0_sse(const segment_state *r, uint32_t s, uint32_t e) {
    uint32_t n = e - s;
    const int64_t *a1 = r->s1 + 3 * (size_t)s, *b1 = r->s1 + 3 * (size_t)e;
    const int64_t *a2 = r->s2 + 6 * (size_t)s, *b2 = r->s2 + 6 * (size_t)e;
    int64_t sse = 0;
    for (int k = 0; k < 3; k++) {
        int64_t sum = b1[k] - a1[k], sq = b2[k] - a2[k];
        int64_t c = r->near_value[k][bpw0_target_rms(sum, n)];
        sse += sq - 2 * c * sum + (int64_t)n * c * c;
    }
    return (uint64_t)sse;
}

/* Upper bound of the largest error2 of the bpw-0 block with the box
 * [lo, hi] per channel (its colour is the box centre's nearest code). */
static uint32_t bpw0_box_error2(const segment_state *r, const uint32_t lo[3],
                                const uint32_t hi[3]) {
    uint32_t sum = 0;
    for (int k = 0; k < 3; k++) {
        uint32_t c = r->near_value[k][bpw0_target_max(lo[k], hi[k])];
        uint32_t a = c > lo[k] ? c - lo[k] : lo[k] - c, b = hi[k] > c ? hi[k] - c : c - hi[k];
        uint32_t m = a > b ? a : b;
        sum += m * m;
    }
    return sum;
}

/* Estimated SSE of the weighted block [s, e) with bpw b; axis is a warm
 * start for the power iteration and gets the block's principal axis. */
static double estimate_sse(const segment_state *r, uint32_t s, uint32_t e, uint32_t b,
                           double axis[3]) {
    const native_segment_params *p = r->p;
    double n = (double)(e - s), inv_n = 1.0 / n;
    const int64_t *a1 = r->s1 + 3 * (size_t)s, *b1 = r->s1 + 3 * (size_t)e;
    const int64_t *a2 = r->s2 + 6 * (size_t)s, *b2 = r->s2 + 6 * (size_t)e;
    double m[3], c[6];
    for (int k = 0; k < 3; k++) m[k] = (double)(b1[k] - a1[k]);
    c[0] = (double)(b2[0] - a2[0]) - m[0] * m[0] * inv_n;
    c[1] = (double)(b2[1] - a2[1]) - m[1] * m[1] * inv_n;
    c[2] = (double)(b2[2] - a2[2]) - m[2] * m[2] * inv_n;
    double trace = c[0] + c[1] + c[2];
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
    return (trace - lambda) + n * (p->quant_factor * shape * range2 * il * il * (1.0 / 12.0) +
                                   p->endpoint_quant_error);
}

static size_t align64(size_t v) { return (v + 63) & ~(size_t)63; }

static uint32_t table_levels(uint32_t n) {
    return n > 1 ? floor_log2(n > NATIVE_MAX_WEIGHTED_LENGTH ? NATIVE_MAX_WEIGHTED_LENGTH : n) + 1
                 : 1;
}

size_t native_segment_scratch_size(uint32_t n) {
    size_t sz = align64(sizeof(segment_state));
    sz += align64(sizeof(int64_t) * 3 * ((size_t)n + 1));                 /* s1 */
    sz += align64(sizeof(int64_t) * 6 * ((size_t)n + 1));                 /* s2 */
    sz += align64(sizeof(double) * ((size_t)n + 1));                      /* best */
    sz += align64(sizeof(uint32_t) * ((size_t)n + 1) * NATIVE_SEG_KINDS); /* ends */
    sz += align64(sizeof(uint32_t) * ((size_t)n + 1) * NATIVE_SEG_KINDS); /* deques */
    sz += align64(sizeof(uint32_t) * ((size_t)n + 1));                    /* choice */
    sz += align64(sizeof(uint32_t) * 6 * ((size_t)n + 1));                /* sweep windows */
    sz += (size_t)table_levels(n) * 6 * n;                                /* sparse tables */
    return sz;
}

/* The bpw-0 sweep: the longest block from each start whose predicted error
 * (above) meets the bound. Under a per-colour bound the box of [s, e) comes
 * from monotonic deques of the minima and maxima (both ends only move
 * forward). */
static void sweep_bpw0(segment_state *r, uint32_t *end) {
    const native_segment_params *p = r->p;
    uint32_t n = r->n, maxlen = p->max_length;
    if (p->metric != SVDAG_METRIC_MAX_RGB) {
        uint32_t e = 1;
        for (uint32_t s = 0; s < n; s++) {
            if (e < s + 1) e = s + 1;
            uint32_t limit = s + maxlen < n ? s + maxlen : n;
            if (e > limit) e = limit;
            while (e < limit && bpw0_sse(r, s, e + 1) <= (uint64_t)p->bound2 * (e + 1 - s)) e++;
            end[s] = e;
        }
        return;
    }
    /* Deque k (0..5: min r, max r, min g, max g, min b, max b) holds the
     * positions of [s, e) whose value may still be the window's extreme. */
    uint32_t *dq[6], head[6], tail[6];
    for (int k = 0; k < 6; k++) {
        dq[k] = r->window + (size_t)k * (n + 1);
        head[k] = tail[k] = 0;
    }
    const uint8_t *c = r->rgb;
    uint32_t e = 0;
    for (uint32_t s = 0; s < n; s++) {
        for (int k = 0; k < 6; k++)
            while (head[k] < tail[k] && dq[k][head[k]] < s) head[k]++;
        uint32_t limit = s + maxlen < n ? s + maxlen : n;
        for (;;) {
            if (e >= limit) break;
            uint32_t lo[3], hi[3];
            for (int ch = 0; ch < 3; ch++) {
                uint32_t v = c[3 * (size_t)e + ch];
                int kmin = 2 * ch, kmax = 2 * ch + 1;
                lo[ch] = head[kmin] < tail[kmin] ? c[3 * (size_t)dq[kmin][head[kmin]] + ch] : v;
                hi[ch] = head[kmax] < tail[kmax] ? c[3 * (size_t)dq[kmax][head[kmax]] + ch] : v;
                if (v < lo[ch]) lo[ch] = v;
                if (v > hi[ch]) hi[ch] = v;
            }
            /* The first colour of a start always joins (a one-colour block
             * is as close as the precision allows: choose_precision makes
             * that meet the bound, else the literal kind takes over). */
            if (e > s && bpw0_box_error2(r, lo, hi) > p->bound2) break;
            for (int ch = 0; ch < 3; ch++) {
                uint32_t v = c[3 * (size_t)e + ch];
                int kmin = 2 * ch, kmax = 2 * ch + 1;
                while (tail[kmin] > head[kmin] && c[3 * (size_t)dq[kmin][tail[kmin] - 1] + ch] >= v)
                    tail[kmin]--;
                dq[kmin][tail[kmin]++] = e;
                while (tail[kmax] > head[kmax] && c[3 * (size_t)dq[kmax][tail[kmax] - 1] + ch] <= v)
                    tail[kmax]--;
                dq[kmax][tail[kmax]++] = e;
            }
            e++;
        }
        end[s] = e;
    }
}

void native_segment_prepare(const uint8_t *rgb, uint32_t n, const native_segment_params *p,
                            void *scratch) {
    uint8_t *mem = scratch;
    segment_state *r = (segment_state *)mem;
    mem += align64(sizeof *r);
    r->rgb = rgb;
    r->p = p;
    r->n = n;
    r->levels = table_levels(n);
    r->kinds = NATIVE_SEG_KINDS;
    r->s1 = (int64_t *)mem;
    mem += align64(sizeof(int64_t) * 3 * ((size_t)n + 1));
    r->s2 = (int64_t *)mem;
    mem += align64(sizeof(int64_t) * 6 * ((size_t)n + 1));
    r->best = (double *)mem;
    mem += align64(sizeof(double) * ((size_t)n + 1));
    r->ends = (uint32_t *)mem;
    mem += align64(sizeof(uint32_t) * ((size_t)n + 1) * NATIVE_SEG_KINDS);
    r->deque = (uint32_t *)mem;
    mem += align64(sizeof(uint32_t) * ((size_t)n + 1) * NATIVE_SEG_KINDS);
    r->choice = (uint32_t *)mem;
    mem += align64(sizeof(uint32_t) * ((size_t)n + 1));
    r->window = (uint32_t *)mem;
    mem += align64(sizeof(uint32_t) * 6 * ((size_t)n + 1));
    r->table = mem;
    nearest_codes(p->endpoint_bits, r->near_code, r->near_value);
    if (n == 0) return;

    int64_t *s1 = r->s1, *s2 = r->s2;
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
        uint8_t *t = r->table + 6 * (size_t)i;
        const uint8_t *c = rgb + 3 * (size_t)i;
        t[0] = t[1] = c[0];
        t[2] = t[3] = c[1];
        t[4] = t[5] = c[2];
    }
    for (uint32_t lv = 1; lv < r->levels; lv++) {
        const uint8_t *prev = r->table + (size_t)(lv - 1) * n * 6;
        uint8_t *cur = r->table + (size_t)lv * n * 6;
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

    /* 1. Longest predicted-feasible block per start and kind. Kinds above
     * max_bpw other than the literal one get no candidates. */
    for (uint32_t k = 0; k < NATIVE_SEG_KINDS; k++) {
        uint32_t *end = r->ends + (size_t)k * (n + 1);
        if (k == 0) {
            sweep_bpw0(r, end);
        } else if (k == NATIVE_SEG_LITERAL) {
            for (uint32_t s = 0; s < n; s++)
                end[s] = !p->literal ? s : s + p->max_length < n ? s + p->max_length : n;
        } else if (k > p->max_bpw) {
            for (uint32_t s = 0; s < n; s++) end[s] = s;
        } else {
            uint32_t e = 1;
            double axis[3] = {0.57735, 0.57735, 0.57735};
            uint32_t maxlen = p->max_weighted_length;
            for (uint32_t s = 0; s < n; s++) {
                if (e < s + 1) e = s + 1;
                uint32_t limit = s + maxlen < n ? s + maxlen : n;
                if (e > limit) e = limit;
                while (e < limit) {
                    double est = estimate_sse(r, s, e + 1, k, axis);
                    if (est > p->sse_per_color * (double)(e + 1 - s)) break;
                    e++;
                }
                end[s] = e;
            }
        }
        end[n] = n;
    }
}

void native_segment_limit(void *scratch, uint32_t kind, uint32_t start, uint32_t end) {
    segment_state *r = scratch;
    uint32_t *e = r->ends + (size_t)kind * (r->n + 1);
    if (e[start] > end) e[start] = end;
    for (uint32_t s = start; s-- > 0 && e[s] > end;) e[s] = end;
}

uint32_t native_segment_end(const void *scratch, uint32_t kind, uint32_t start) {
    const segment_state *r = scratch;
    return r->ends[(size_t)kind * (r->n + 1) + start];
}

uint32_t native_segment_solve(void *scratch, uint32_t first, uint32_t last,
                              native_segment_block *out_blocks) {
    segment_state *r = scratch;
    const native_segment_params *p = r->p;
    uint32_t n = r->n;
    if (first >= last) return 0;
    double *best = r->best;
    uint32_t *choice = r->choice;
    /* Backward dynamic programme with one sliding-window minimum per kind:
     * h_k(t) = best[t] + bits_k * t, cost(s -> t) = overhead(k) - bits_k * s
     * + h_k(t), bits_k being the kind's bits per colour. Blocks end at or
     * before `last`. */
    uint32_t lo[NATIVE_SEG_KINDS], hi[NATIVE_SEG_KINDS];
    double per[NATIVE_SEG_KINDS];
    for (uint32_t k = 0; k < NATIVE_SEG_KINDS; k++) {
        lo[k] = hi[k] = 0;
        per[k] = k == NATIVE_SEG_LITERAL ? (double)NATIVE_LITERAL_BITS : (double)k;
    }
    best[last] = 0;
    for (uint32_t s = last; s-- > first;) {
        double best_cost = 1e300;
        uint32_t best_choice = 0;
        for (uint32_t k = 0; k < NATIVE_SEG_KINDS; k++) {
            uint32_t e = r->ends[(size_t)k * (n + 1) + s];
            if (e > last) e = last;
            uint32_t *dq = r->deque + (size_t)k * (n + 1);
            uint32_t t_new = s + 1;
            double h_new = best[t_new] + per[k] * t_new;
            while (hi[k] > lo[k] && best[dq[hi[k] - 1]] + per[k] * dq[hi[k] - 1] >= h_new) hi[k]--;
            dq[hi[k]++] = t_new;
            while (lo[k] < hi[k] && dq[lo[k]] > e) lo[k]++;
            if (lo[k] == hi[k]) continue; /* no block of this kind from s */
            uint32_t t = dq[lo[k]];
            double cost = p->overhead[k] + per[k] * (t - s) + best[t];
            if (cost < best_cost) {
                best_cost = cost;
                best_choice = (t - s) | (k << 24);
            }
        }
        best[s] = best_cost;
        choice[s] = best_choice;
    }
    uint32_t count = 0;
    for (uint32_t s = first; s < last;) {
        uint32_t len = choice[s] & 0xFFFFFFu, k = choice[s] >> 24;
        out_blocks[count].start = s;
        out_blocks[count].length = len;
        out_blocks[count].kind = k;
        count++;
        s += len;
    }
    return count;
}
