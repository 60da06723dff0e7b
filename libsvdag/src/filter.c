/* Quad-linear filtered sampling of a colour stream (spec 9.8). A sample is
 * planned (levels, corners, weights), its corners looked up by one of two
 * paths, and combined by one function, so that the naive and the fast path
 * differ only in how they find the same attribute indices and colours and
 * give the same bits. */
#include "query_walk.h"

#include <math.h>

/* Up to two levels of 8 corners each. */
typedef struct sample_plan {
    uint32_t level_count;  /* 1 (integer lod) or 2 */
    uint32_t level[2];     /* finest-relative: 0 = voxels */
    float t;               /* blend towards level[1] */
    float weight[2][8];    /* [FILT-002] corner weights, before emptiness */
    uint32_t xyz[2][8][3]; /* each corner node's first voxel */
    uint32_t inside[2];    /* corners in the grid with non-zero weight */
    int64_t i0[2][3];      /* the lowest corner's node coordinates */
    uint8_t order[2][8];   /* corners in increasing Morton order */
} sample_plan;

/* What the lookups found: the colour of each corner they were asked for. */
typedef struct sample_colors {
    uint32_t occupied[2]; /* subset of plan.inside */
    float rgb[2][8][3];
} sample_colors;

typedef struct sampler {
    const svdag_reader *r;
    uint32_t part;
    const svdag_part_info *pi;
    svdag_sample_options o;
    uint32_t stream;
    uint32_t element_size;
    bool srgb;
    svdag_walker walker; /* fast path: kept across corners and samples */
    /* Fast path: the last 4x4x4 brick a corner of levels 0..2 fell in (an
     * empty one too), so that the other corners in it are a mask test and
     * a popcount instead of a descent: the bottom of the restart stack. */
    struct {
        bool valid;
        uint32_t bx, by, bz; /* brick coordinates: voxel >> 2 */
        uint64_t mask;       /* 0: no brick there */
        uint64_t index;      /* the brick's attribute index */
        uint64_t cell_index[8];
    } brick;
} sampler;

/* [FILT-004] the sRGB transfer function on the 256 stored values,
 * evaluated in double and rounded once. */
static float srgb_table[256];
static pthread_once_t srgb_once = PTHREAD_ONCE_INIT;

static void srgb_table_init(void) {
    for (int v = 0; v < 256; v++) {
        double c = v / 255.0;
        srgb_table[v] = (float)(c <= 0.04045 ? c / 12.92 : pow((c + 0.055) / 1.055, 2.4));
    }
}

static void decode_color(const sampler *s, const uint8_t *e, float rgb[3]) {
    for (int c = 0; c < 3; c++) rgb[c] = s->srgb ? srgb_table[e[c]] : (float)e[c] / 255.0f;
}

/* [FILT-001] finite inputs; lod clamped to [0, part depth]; [FILT-005]
 * leaf-mode files have level 0 only. */
static svdag_result check_sample(const sampler *s, const float *in) {
    for (int a = 0; a < 4; a++)
        if (!isfinite(in[a])) return SVDAG_ERR_INVALID_ARGUMENT;
    if (in[3] > 0.0f && s->r->attribute_mode != SVDAG_ATTRIBUTES_LOD && !s->o.clamp_lod)
        return SVDAG_ERR_UNSUPPORTED_FEATURE;
    return SVDAG_OK;
}

/* The 8 corners i0 + d in increasing Morton order, without computing
 * codes: on axis a the two values i0 and i0 + 1 first differ at bit h, the
 * number of trailing ones of i0, which is interleaved bit 3h + a; two
 * corners compare on the differing axis whose bit is highest, so the order
 * is d read as a binary number with the axes ranked by 3h + a. (An axis
 * with i0 < 0 has only its d = 1 corners in the grid and never decides.) */
static void corner_order(const int64_t i0[3], uint8_t order[8]) {
    uint32_t key[3], rank[3] = {0, 1, 2};
    for (int a = 0; a < 3; a++) {
        uint64_t v = i0[a] < 0 ? 0 : (uint64_t)i0[a];
        key[a] = 3u * (uint32_t)__builtin_ctzll(~v) + (uint32_t)a;
    }
    /* rank[0] the most significant axis. */
    for (int i = 0; i < 3; i++)
        for (int j = i + 1; j < 3; j++)
            if (key[rank[j]] > key[rank[i]]) {
                uint32_t t = rank[i];
                rank[i] = rank[j];
                rank[j] = t;
            }
    for (uint32_t n = 0; n < 8; n++)
        order[n] = (uint8_t)(((n >> 2) & 1u) << rank[0] | ((n >> 1) & 1u) << rank[1] |
                             (n & 1u) << rank[2]);
}

/* [FILT-002] the 8 corners of one level around p. */
static void plan_level(const sampler *s, const float p[3], uint32_t L, sample_plan *plan,
                       uint32_t slot) {
    uint32_t D = s->pi->depth;
    float size = (float)(1u << L);
    int64_t n = (int64_t)1 << (D - L);
    float w0[3], w1[3];
    int64_t i0[3];
    bool any = true;
    for (int a = 0; a < 3; a++) {
        float u = p[a] / size - 0.5f;
        /* Far outside the grid every corner is empty; keep the integer
         * conversion in range. */
        if (u < -2.0f || u > (float)n + 1.0f) {
            any = false;
            u = 0.0f;
        }
        float fl = floorf(u);
        float f = u - fl;
        i0[a] = (int64_t)fl;
        w0[a] = 1.0f - f;
        w1[a] = f;
    }
    plan->level[slot] = L;
    plan->inside[slot] = 0;
    corner_order(i0, plan->order[slot]);
    for (int a = 0; a < 3; a++) plan->i0[slot][a] = i0[a];
    for (uint32_t k = 0; k < 8; k++) {
        uint32_t d[3] = {k & 1u, (k >> 1) & 1u, (k >> 2) & 1u};
        float w = (d[0] ? w1[0] : w0[0]) * (d[1] ? w1[1] : w0[1]) * (d[2] ? w1[2] : w0[2]);
        plan->weight[slot][k] = w;
        bool in = any && w != 0.0f;
        for (int a = 0; a < 3; a++) {
            int64_t i = i0[a] + (int64_t)d[a];
            if (i < 0 || i >= n) in = false;
            plan->xyz[slot][k][a] = in ? (uint32_t)(i << L) : 0u;
        }
        if (in) plan->inside[slot] |= 1u << k;
    }
}

/* [FILT-001] [FILT-003] which levels, and the blend between them. */
static void plan_sample(const sampler *s, const float *in, sample_plan *plan) {
    float lod = in[3];
    uint32_t D = s->pi->depth;
    if (lod < 0.0f || s->r->attribute_mode != SVDAG_ATTRIBUTES_LOD) lod = 0.0f;
    if (lod > (float)D) lod = (float)D;
    uint32_t L = (uint32_t)floorf(lod);
    float t = lod - (float)L;
    if (L >= D) {
        L = D;
        t = 0.0f;
    }
    plan->t = t;
    plan->level_count = t > 0.0f ? 2u : 1u;
    for (uint32_t l = 0; l < plan->level_count; l++) plan_level(s, in, L + l, plan, l);
}

/* [FILT-002] [FILT-003] the one place where the arithmetic happens, in
 * binary32 and in the spec's order ([FILT-006]: both paths give the same bits). */
static void combine(const sample_plan *plan, const sample_colors *col, float out[4]) {
    float c[2][3] = {{0}}, W[2] = {0, 0};
    for (uint32_t l = 0; l < plan->level_count; l++) {
        float acc[3] = {0, 0, 0};
        for (uint32_t k = 0; k < 8; k++) {
            if (!((col->occupied[l] >> k) & 1u)) continue;
            float w = plan->weight[l][k];
            for (int a = 0; a < 3; a++) acc[a] += w * col->rgb[l][k][a];
            W[l] += w;
        }
        if (W[l] > 0.0f)
            for (int a = 0; a < 3; a++) c[l][a] = acc[a] / W[l];
    }
    float t = plan->t;
    float coverage = plan->level_count == 2 ? (1.0f - t) * W[0] + t * W[1] : W[0];
    if (plan->level_count == 2 && W[0] > 0.0f && W[1] > 0.0f) {
        for (int a = 0; a < 3; a++) out[a] = (1.0f - t) * c[0][a] + t * c[1][a];
    } else {
        int l = W[0] > 0.0f ? 0 : 1;
        for (int a = 0; a < 3; a++) out[a] = c[l][a];
    }
    out[3] = coverage;
    if (!(coverage > 0.0f)) out[0] = out[1] = out[2] = out[3] = 0.0f;
}

/* ---- the naive path: 16 independent lookups ------------------------ */
static svdag_result lookup_naive(sampler *s, const sample_plan *plan, sample_colors *col) {
    uint8_t e[16];
    for (uint32_t l = 0; l < plan->level_count; l++) {
        col->occupied[l] = 0;
        uint32_t target = s->pi->depth - plan->level[l];
        for (uint32_t k = 0; k < 8; k++) {
            if (!((plan->inside[l] >> k) & 1u)) continue;
            const uint32_t *v = plan->xyz[l][k];
            svdag_node_ref node;
            svdag_result res = svdag_reader_node_at(s->r, s->part, v[0], v[1], v[2], target, &node);
            if (res == SVDAG_ERR_NOT_FOUND) continue;
            if (res) return res;
            res = svdag_reader_attribute(s->r, s->stream, node.attribute_index, e, sizeof e);
            if (res) return res;
            decode_color(s, e, col->rgb[l][k]);
            col->occupied[l] |= 1u << k;
        }
    }
    return SVDAG_OK;
}

/* ---- the fast path (Paper II) --------------------------------------- */
typedef struct keyed {
    uint64_t key;
    uint32_t slot; /* level * 8 + corner */
} keyed;

static void sort_keyed(keyed *a, uint32_t n) {
    for (uint32_t i = 1; i < n; i++) {
        keyed x = a[i];
        uint32_t j = i;
        for (; j > 0 && a[j - 1].key > x.key; j--) a[j] = a[j - 1];
        a[j] = x;
    }
}

/* A corner at level 0, 1 or 2 through the brick cache; its attribute
 * index as [ATTR-002] / [ATTR-003] give it, or 0 when it is empty. */
static int brick_corner(sampler *s, const uint32_t v[3], uint32_t L, uint64_t *out_index) {
    uint32_t bx = v[0] >> 2, by = v[1] >> 2, bz = v[2] >> 2;
    bool lod = s->r->attribute_mode == SVDAG_ATTRIBUTES_LOD;
    if (!s->brick.valid || bx != s->brick.bx || by != s->brick.by || bz != s->brick.bz) {
        svdag_walk_result o;
        svdag_walk(&s->walker, v[0], v[1], v[2], s->pi->depth - 2, &o);
        s->brick.valid = true;
        s->brick.bx = bx;
        s->brick.by = by;
        s->brick.bz = bz;
        s->brick.mask = o.found ? level_leaf(&s->r->levels[o.file_level], o.node) : 0;
        s->brick.index = o.index;
        uint64_t next = o.index + (lod ? 1 : 0);
        for (uint32_t c = 0; c < 8; c++) {
            uint32_t bits = (uint32_t)(s->brick.mask >> (8 * c)) & 0xFFu;
            s->brick.cell_index[c] = next;
            if (bits) next += svdag_popcount32(bits) + (lod ? 1 : 0);
        }
    }
    uint64_t m = s->brick.mask;
    if (!m) return 0;
    if (L == 2) {
        *out_index = s->brick.index;
        return 1;
    }
    uint32_t lx = v[0] & 3u, ly = v[1] & 3u, lz = v[2] & 3u;
    uint32_t cell = (lx >> 1) | (ly >> 1) << 1 | (lz >> 1) << 2;
    uint32_t bits = (uint32_t)(m >> (8 * cell)) & 0xFFu;
    if (!bits) return 0;
    if (L == 1) {
        *out_index = s->brick.cell_index[cell];
        return 1;
    }
    uint32_t voxel = (lx & 1u) | (ly & 1u) << 1 | (lz & 1u) << 2;
    if (!((bits >> voxel) & 1u)) return 0;
    *out_index =
        s->brick.cell_index[cell] + (lod ? 1 : 0) + svdag_popcount32(bits & ((1u << voxel) - 1u));
    return 1;
}

static svdag_result lookup_fast(sampler *s, const sample_plan *plan, sample_colors *col) {
    keyed found[16];
    uint32_t nfound = 0;
    /* The corners of both levels in one increasing Morton order of their
     * first voxels, each coarser corner before the finer ones it contains:
     * consecutive descents share all but their last levels, so each
     * restarts near the bottom from the path the walker kept; and since
     * LOD indices are in pre-order, the indices then come out increasing.
     * Each level's order is corner_order's; a finer corner goes right
     * after its parent, which is one of the coarser corners. */
    uint8_t seq[16];
    uint32_t n = 0;
    col->occupied[0] = col->occupied[1] = 0;
    if (plan->level_count == 1) {
        for (uint32_t j = 0; j < 8; j++) seq[n++] = plan->order[0][j];
    } else {
        uint8_t rank1[8];
        for (uint32_t j = 0; j < 8; j++) rank1[plan->order[1][j]] = (uint8_t)j;
        uint32_t next = 0;
        for (uint32_t j = 0; j < 8; j++) {
            uint32_t k = plan->order[0][j], e = 0;
            if ((plan->inside[0] >> k) & 1u) {
                for (uint32_t a = 0; a < 3; a++) {
                    int64_t i = plan->i0[0][a] + (int64_t)((k >> a) & 1u);
                    e |= (uint32_t)((i >> 1) - plan->i0[1][a]) << a;
                }
                for (; next <= rank1[e]; next++) seq[n++] = (uint8_t)(8 + plan->order[1][next]);
            }
            seq[n++] = (uint8_t)k;
        }
        for (; next < 8; next++) seq[n++] = (uint8_t)(8 + plan->order[1][next]);
    }
    keyed order[16];
    uint32_t m = 0;
    for (uint32_t i = 0; i < n; i++) {
        uint32_t l = seq[i] / 8u, k = seq[i] % 8u;
        if ((plan->inside[l] >> k) & 1u) order[m++].slot = l * 8 + k;
    }
    n = m;
    for (uint32_t i = 0; i < n; i++) {
        uint32_t l = order[i].slot / 8, k = order[i].slot % 8;
        const uint32_t *v = plan->xyz[l][k];
        uint64_t index;
        if (plan->level[l] <= 2) {
            if (!brick_corner(s, v, plan->level[l], &index)) continue;
        } else {
            svdag_walk_result o;
            svdag_walk(&s->walker, v[0], v[1], v[2], s->pi->depth - plan->level[l], &o);
            if (!o.found) continue;
            index = o.index;
        }
        found[nfound].key = index;
        found[nfound++].slot = order[i].slot;
    }
    /* Colours decoded in increasing index order, so the block decoders
     * step forward from the previous block instead of searching. The visit
     * order made them increasing already; the insertion sort then costs a
     * pass, and keeps the order right should a file break the pattern. */
    sort_keyed(found, nfound);
    uint64_t indices[16];
    uint8_t e[16 * 4];
    for (uint32_t i = 0; i < nfound; i++) indices[i] = found[i].key;
    svdag_result res = svdag_reader_attribute_batch(s->r, s->stream, indices, nfound, e,
                                                    (size_t)nfound * s->element_size);
    if (res) return res;
    for (uint32_t i = 0; i < nfound; i++) {
        uint32_t l = found[i].slot / 8, k = found[i].slot % 8;
        decode_color(s, e + (size_t)i * s->element_size, col->rgb[l][k]);
        col->occupied[l] |= 1u << k;
    }
    return SVDAG_OK;
}

static svdag_result sampler_init(sampler *s, const svdag_reader *r, uint32_t part,
                                 const svdag_sample_options *options) {
    if (!r) return SVDAG_ERR_INVALID_ARGUMENT;
    svdag_result res = SVDAG_STRUCT_IN(options, svdag_sample_options, &s->o);
    if (res) return res;
    if (s->o.path != SVDAG_SAMPLE_FAST && s->o.path != SVDAG_SAMPLE_NAIVE)
        return SVDAG_ERR_INVALID_ARGUMENT;
    res = svdag_walker_init(&s->walker, r, part, SVDAG_MAX_DEPTH, true);
    if (res) return res;
    s->brick.valid = false;
    s->r = r;
    s->part = part;
    s->pi = s->walker.part;
    s->stream = s->o.stream;
    svdag_attribute_stream_info si = {.struct_size = sizeof si};
    res = svdag_reader_attribute_stream(r, s->stream, &si);
    if (res) return res;
    /* [FILT-004] 3 or 4 u8 channels of a colour or generic stream. */
    if (si.channel_type != SVDAG_CHANNEL_U8 || si.channel_count < 3 || si.channel_count > 4 ||
        (si.semantic != SVDAG_SEMANTIC_COLOR_SRGB && si.semantic != SVDAG_SEMANTIC_COLOR_LINEAR &&
         si.semantic != SVDAG_SEMANTIC_GENERIC))
        return SVDAG_ERR_UNSUPPORTED_FEATURE;
    if (!si.decodable) return SVDAG_ERR_UNSUPPORTED_CODEC;
    s->element_size = si.element_size;
    s->srgb = si.semantic == SVDAG_SEMANTIC_COLOR_SRGB;
    if (s->srgb) pthread_once(&srgb_once, srgb_table_init);
    return SVDAG_OK;
}

svdag_result svdag_reader_sample_quadlinear(const svdag_reader *r, uint32_t part,
                                            const float *xyz_lod, size_t count,
                                            const svdag_sample_options *options, float *out_rgba) {
    if (count && (!xyz_lod || !out_rgba)) return SVDAG_ERR_INVALID_ARGUMENT;
    sampler s;
    svdag_result res = sampler_init(&s, r, part, options);
    if (res) return res;
    /* Every input checked before anything is written. */
    for (size_t i = 0; i < count; i++) {
        res = check_sample(&s, xyz_lod + 4 * i);
        if (res) return res;
    }
    for (size_t i = 0; i < count; i++) {
        sample_plan plan;
        sample_colors col;
        plan_sample(&s, xyz_lod + 4 * i, &plan);
        res = s.o.path == SVDAG_SAMPLE_NAIVE ? lookup_naive(&s, &plan, &col)
                                             : lookup_fast(&s, &plan, &col);
        if (res) return res;
        combine(&plan, &col, out_rgba + 4 * i);
    }
    return SVDAG_OK;
}

svdag_result svdag_reader_sample(const svdag_reader *r, uint32_t part, float x, float y, float z,
                                 float lod, const svdag_sample_options *options,
                                 float out_rgba[4]) {
    const float in[4] = {x, y, z, lod};
    return svdag_reader_sample_quadlinear(r, part, in, 1, options, out_rgba);
}
