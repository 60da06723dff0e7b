/* Line blocks shared by the legacy-ib and fixed-ia encoders: a block of
 * colours represented by two RGB565 endpoints and one weight per colour.
 * Encoder only: decoders need none of this, so nothing here is normative
 * except that errors are measured on the exact reconstruction. */
#include "color_codec.h"

#include <math.h>

void codec_bound_init(codec_bound *b, svdag_color_metric metric, double max_error) {
    b->metric = metric;
    b->floor2 = NULL;
    b->max2 = codec_threshold2(max_error);
    double x = max_error * 255.0;
    b->rms2 = x * x;
}

uint32_t codec_threshold2(double max_error) {
    if (!(max_error > 0)) return 0;
    double x = max_error * 255.0;
    x *= x;
    if (x >= 4.0e9) return UINT32_MAX;
    return (uint32_t)floor(x);
}

/* Mean and covariance (xx xy xz yy yz zz) from the nine sums. */
static void moments(const uint64_t *sum, size_t n, double mean[3], double cov[6]) {
    double inv = 1.0 / (double)n;
    for (int c = 0; c < 3; c++) mean[c] = (double)sum[c] * inv;
    cov[0] = (double)sum[3] * inv - mean[0] * mean[0];
    cov[1] = (double)sum[4] * inv - mean[0] * mean[1];
    cov[2] = (double)sum[5] * inv - mean[0] * mean[2];
    cov[3] = (double)sum[6] * inv - mean[1] * mean[1];
    cov[4] = (double)sum[7] * inv - mean[1] * mean[2];
    cov[5] = (double)sum[8] * inv - mean[2] * mean[2];
}

static void sums_of(const uint8_t *rgb, size_t n, uint64_t sum[9]) {
    memset(sum, 0, 9 * sizeof *sum);
    for (size_t i = 0; i < n; i++) {
        uint32_t r = rgb[3 * i], g = rgb[3 * i + 1], b = rgb[3 * i + 2];
        sum[0] += r;
        sum[1] += g;
        sum[2] += b;
        sum[3] += r * r;
        sum[4] += r * g;
        sum[5] += r * b;
        sum[6] += g * g;
        sum[7] += g * b;
        sum[8] += b * b;
    }
}

bool codec_prefix_init(codec_prefix *p, const svdag_allocator *a, size_t capacity) {
    p->capacity = capacity;
    p->rows = svdag_alloc(a, (capacity + 1) * 9 * sizeof *p->rows);
    return p->rows != NULL;
}

void codec_prefix_free(codec_prefix *p, const svdag_allocator *a) {
    if (p->rows) svdag_free(a, p->rows, (p->capacity + 1) * 9 * sizeof *p->rows);
    p->rows = NULL;
}

void codec_prefix_build(codec_prefix *p, const uint8_t *rgb, size_t n) {
    uint64_t *row = p->rows;
    memset(row, 0, 9 * sizeof *row);
    for (size_t i = 0; i < n; i++, row += 9) {
        uint64_t one[9];
        sums_of(rgb + 3 * i, 1, one);
        for (int k = 0; k < 9; k++) row[9 + k] = row[k] + one[k];
    }
}

/* The principal axis of colours with the given moments, and the extremes of
 * their projections on it. */
static void axis_of(const uint8_t *rgb, size_t n, const double mean[3], const double cov[6],
                    double axis[3], double *lo, double *hi);

void codec_principal_axis(const uint8_t *rgb, size_t n, double mean[3], double axis[3], double *lo,
                          double *hi) {
    uint64_t sum[9];
    double cov[6];
    sums_of(rgb, n, sum);
    moments(sum, n, mean, cov);
    axis_of(rgb, n, mean, cov, axis, lo, hi);
}

static void axis_of(const uint8_t *rgb, size_t n, const double mean[3], const double cov[6],
                    double axis[3], double *lo, double *hi) {
    /* Power iteration from the axis of the largest variance: a fixed number
     * of steps keeps the result a pure function of the colours. */
    double v[3] = {0, 0, 0};
    int start = cov[0] >= cov[3] ? (cov[0] >= cov[5] ? 0 : 2) : (cov[3] >= cov[5] ? 1 : 2);
    v[start] = 1;
    /* Scaled by the largest component each step (one division, no square
     * root); normalized once at the end. */
    for (int it = 0; it < 8; it++) {
        double w0 = cov[0] * v[0] + cov[1] * v[1] + cov[2] * v[2];
        double w1 = cov[1] * v[0] + cov[3] * v[1] + cov[4] * v[2];
        double w2 = cov[2] * v[0] + cov[4] * v[1] + cov[5] * v[2];
        double m = fabs(w0) > fabs(w1) ? fabs(w0) : fabs(w1);
        if (fabs(w2) > m) m = fabs(w2);
        if (!(m > 1e-12)) break;
        double inv = 1.0 / m;
        v[0] = w0 * inv;
        v[1] = w1 * inv;
        v[2] = w2 * inv;
    }
    double len = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    v[0] /= len;
    v[1] /= len;
    v[2] /= len;
    axis[0] = v[0];
    axis[1] = v[1];
    axis[2] = v[2];
    double l = 0, h = 0;
    for (size_t i = 0; i < n; i++) {
        double t = (rgb[3 * i] - mean[0]) * v[0] + (rgb[3 * i + 1] - mean[1]) * v[1] +
                   (rgb[3 * i + 2] - mean[2]) * v[2];
        if (t < l) l = t;
        if (t > h) h = t;
    }
    *lo = l;
    *hi = h;
}

static uint32_t quantize565(const double p[3]) {
    static const double scale[3] = {31.0, 63.0, 31.0};
    uint32_t q[3];
    for (int c = 0; c < 3; c++) {
        double v = p[c] < 0 ? 0 : p[c] > 255 ? 255 : p[c];
        q[c] = (uint32_t)floor(v * scale[c] / 255.0 + 0.5);
    }
    return q[0] | q[1] << 5 | q[2] << 11;
}

/* Error2 of colour c reconstructed from weight w. */
static inline uint32_t line_error2(const uint8_t *c, const uint8_t *e0, const uint8_t *e1,
                                   uint32_t w, uint32_t d, uint64_t recip) {
    uint32_t s = 0;
    for (int k = 0; k < 3; k++) {
        int v = (int)c[k] - (int)codec_lerp8_fast(e0[k], e1[k], w, d, recip);
        s += (uint32_t)(v * v);
    }
    return s;
}

/* What the weight search needs about a block's endpoints. */
typedef struct line_ctx {
    uint8_t e0[3], e1[3];
    int32_t dx, dy, dz;
    double scale; /* d / |e1 - e0|^2, 0 when the endpoints coincide */
    uint32_t d;
    uint64_t recip;
} line_ctx;

static void line_ctx_init(line_ctx *l, const uint8_t *e0, const uint8_t *e1, uint32_t d) {
    memcpy(l->e0, e0, 3);
    memcpy(l->e1, e1, 3);
    l->dx = (int32_t)e1[0] - e0[0];
    l->dy = (int32_t)e1[1] - e0[1];
    l->dz = (int32_t)e1[2] - e0[2];
    int32_t dd = l->dx * l->dx + l->dy * l->dy + l->dz * l->dz;
    l->scale = dd ? (double)d / (double)dd : 0.0;
    l->d = d;
    l->recip = codec_recip(d);
}

/* The weight search; with `enough` > 0 the neighbours are only tried when
 * the nearest level's error is above it (the fit then reports an upper
 * bound of the error the emitted weights, searched fully, will have). */
static inline uint32_t line_weight_until(const line_ctx *l, const uint8_t *c, uint32_t enough,
                                         uint32_t *out_error2) {
    uint32_t d = l->d, w = 0;
    if (l->scale > 0) {
        int32_t dot =
            (c[0] - l->e0[0]) * l->dx + (c[1] - l->e0[1]) * l->dy + (c[2] - l->e0[2]) * l->dz;
        double t = (double)dot * l->scale + 0.5;
        w = t <= 0 ? 0 : t >= (double)d ? d : (uint32_t)t;
    }
    uint32_t e2 = line_error2(c, l->e0, l->e1, w, d, l->recip);
    /* The nearest level along the line is not always the nearest
     * reconstruction once every channel is rounded: try the neighbours. */
    if (e2 > enough && l->scale > 0) {
        if (w > 0) {
            uint32_t e = line_error2(c, l->e0, l->e1, w - 1, d, l->recip);
            if (e < e2) {
                e2 = e;
                w--;
            }
        }
        if (w < d) {
            uint32_t e = line_error2(c, l->e0, l->e1, w + 1, d, l->recip);
            if (e < e2) {
                e2 = e;
                w++;
            }
        }
    }
    *out_error2 = e2;
    return w;
}

uint32_t codec_line_weight(const uint8_t *c, const uint8_t *e0, const uint8_t *e1, uint32_t d,
                           uint32_t *out_error2) {
    line_ctx l;
    line_ctx_init(&l, e0, e1, d);
    return line_weight_until(&l, c, 0, out_error2);
}

static bool fit_with_moments(const uint8_t *rgb, size_t n, const double mean[3],
                             const double cov[6], uint32_t bpw, const codec_bound *bound,
                             const uint32_t *floor2, codec_line_fit *fit);

bool codec_fit_line(const uint8_t *rgb, size_t n, uint32_t bpw, const codec_bound *bound,
                    codec_line_fit *fit) {
    uint64_t sum[9];
    double mean[3], cov[6];
    sums_of(rgb, n, sum);
    moments(sum, n, mean, cov);
    return fit_with_moments(rgb, n, mean, cov, bpw, bound, bound->floor2, fit);
}

bool codec_fit_line_run(const uint8_t *rgb, const codec_prefix *p, size_t begin, size_t n,
                        uint32_t bpw, const codec_bound *bound, codec_line_fit *fit) {
    uint64_t sum[9];
    const uint64_t *a = p->rows + 9 * begin, *b = p->rows + 9 * (begin + n);
    for (int k = 0; k < 9; k++) sum[k] = b[k] - a[k];
    double mean[3], cov[6];
    moments(sum, n, mean, cov);
    return fit_with_moments(rgb + 3 * begin, n, mean, cov, bpw, bound,
                            bound->floor2 ? bound->floor2 + begin : NULL, fit);
}

static bool fit_with_moments(const uint8_t *rgb, size_t n, const double mean[3],
                             const double cov[6], uint32_t bpw, const codec_bound *bound,
                             const uint32_t *floor2, codec_line_fit *fit) {
    double p0[3], p1[3];
    if (n <= 2) {
        /* The line through one or two colours ends at them: no axis to
         * search (the greedy merges try many pairs). */
        for (int c = 0; c < 3; c++) {
            p0[c] = rgb[c];
            p1[c] = rgb[3 * (n - 1) + c];
        }
    } else {
        double axis[3], lo, hi;
        axis_of(rgb, n, mean, cov, axis, &lo, &hi);
        for (int c = 0; c < 3; c++) {
            p0[c] = mean[c] + lo * axis[c];
            p1[c] = mean[c] + hi * axis[c];
        }
    }
    uint32_t q0 = quantize565(p0), q1 = quantize565(p1);
    fit->endpoints = q0 | q1 << 16;
    uint8_t e0[3], e1[3];
    codec_rgb565_to_rgb8(q0, e0);
    codec_rgb565_to_rgb8(q1, e1);
    line_ctx l;
    line_ctx_init(&l, e0, e1, (1u << bpw) - 1);
    uint32_t max2 = 0;
    uint64_t sum2 = 0;
    double allowed = 0; /* RMS with floors: the block's allowance */
    bool max_metric = bound->metric == SVDAG_METRIC_MAX_RGB;
    for (size_t i = 0; i < n; i++) {
        uint32_t e2, limit = bound->max2;
        if (floor2) {
            if (floor2[i] > limit) limit = floor2[i];
            allowed += floor2[i] > bound->rms2 ? (double)floor2[i] : bound->rms2;
        }
        /* Against the MAX bound only an error above it matters. */
        (void)line_weight_until(&l, rgb + 3 * i, max_metric ? limit : 0, &e2);
        if (e2 > max2) max2 = e2;
        sum2 += e2;
        if (max_metric && e2 > limit) {
            fit->max2 = max2;
            fit->sum2 = sum2;
            return false;
        }
    }
    fit->max2 = max2;
    fit->sum2 = sum2;
    if (max_metric) return true;
    return floor2 ? (double)sum2 <= allowed : codec_bound_ok_sum(bound, sum2, n);
}
