/*
 * render_trace.c - front-to-back octree ray traversal over the DAG (see
 * render_trace.h).
 *
 * The traversal is parametric: a node is entered with the ray parameters
 * t0 (entry) and t1 (exit) of its three slabs, its children's slab
 * parameters are t0, the midpoint tm and t1, and the children the ray
 * crosses are visited in the order it crosses them, so the first occupied
 * cube found is the nearest. Axes along which the ray runs backwards are
 * mirrored (the child index is XORed with `mirror`) so that every
 * direction component is positive and the crossing order is simply "leave
 * through the nearest exit plane". Levels above the bricks come from
 * svdag_reader_node_children, the last three (brick, 2x2x2 cell, voxel)
 * from the brick's 64-bit mask.
 */
#include "render_trace.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* Direction components smaller than this are treated as this (positive
 * after mirroring), which keeps every slab parameter finite. */
#define TRACE_MIN_DIRECTION 1e-12

/* Bounding-box search stops this many levels below a part's root; cubes of
 * 1/256 of the grid are fine enough to frame a view. */
#define BOX_SEARCH_LEVELS 8u

typedef struct tracer {
    const render_scene *scene;
    const render_part *part;
    uint32_t part_index;
    uint32_t mirror; /* bit a set: axis a runs backwards */
    double best_t;   /* nearest hit so far (over all parts) */
    render_hit *hit;
    int failed;
} tracer;

/* What a cube of the traversal is, by part-relative level. */
typedef struct trace_node {
    svdag_node_ref ref; /* the node, or the brick of a cell or voxel */
    uint64_t mask;      /* brick mask (brick, cell and voxel levels) */
    uint32_t cell;      /* cell within the brick (cell, voxel levels) */
    uint32_t level;
} trace_node;

/* Plain comparisons, not fmax/fmin: the slab parameters are never NaN, and
 * libm's calls (which must handle NaN) cost a tenth of the traversal. */
static double max3(double a, double b, double c) {
    double m = a > b ? a : b;
    return m > c ? m : c;
}
static double min3(double a, double b, double c) {
    double m = a < b ? a : b;
    return m < c ? m : c;
}

static uint64_t node_attribute(const tracer *tr, const trace_node *n, uint32_t voxel_bit) {
    const render_part *p = tr->part;
    svdag_attribute_mode mode = tr->scene->attribute_mode;
    if (n->level <= p->brick_level) return n->ref.attribute_index;
    /* The cell and bit come from the brick's own mask, so both calls
     * succeed; 0 is never used otherwise. */
    uint64_t index = 0;
    if (n->level == p->brick_level + 1)
        (void)svdag_brick_cell_index(mode, n->ref.attribute_index, n->mask, n->cell, &index);
    else
        (void)svdag_brick_voxel_index(mode, n->ref.attribute_index, n->mask, voxel_bit, &index);
    return index;
}

/* Records a hit on the cube entered at max(t0) through the face of the
 * axis that reaches it last. */
static void record_hit(tracer *tr, const double t0[3], uint64_t attribute) {
    double t = max3(t0[0], t0[1], t0[2]);
    int axis = t0[0] >= t0[1] && t0[0] >= t0[2] ? 0 : t0[1] >= t0[2] ? 1 : 2;
    if (t < 0) {
        t = 0;
        axis = -1;
    }
    if (t >= tr->best_t) return;
    tr->best_t = t;
    tr->hit->t = t;
    tr->hit->axis = axis;
    tr->hit->part = tr->part_index;
    tr->hit->attribute_index = attribute;
}

/* Visits the cube `n` (slab parameters t0..t1, already known to be crossed
 * in front of the origin and before best_t). `bit` is the voxel's bit in
 * its brick at the voxel level. Returns 1 once a hit is recorded below it.
 * Recursion depth is the part depth (at most 21). */
static int visit(tracer *tr, const trace_node *n, uint32_t bit, const double t0[3],
                 const double t1[3]) {
    const render_part *p = tr->part;
    if (n->level == p->stop_level || n->level == p->depth) {
        record_hit(tr, t0, node_attribute(tr, n, bit));
        return 1;
    }
    /* Existing children (real child index) and, above the bricks, their refs. */
    uint32_t exists;
    svdag_node_ref children[8];
    if (n->level < p->brick_level) {
        if (svdag_reader_node_children(tr->scene->reader, tr->part_index, &n->ref, children)) {
            tr->failed = 1;
            return 0;
        }
        exists = n->ref.child_mask;
    } else if (n->level == p->brick_level) {
        exists = n->ref.child_mask; /* non-empty cells */
    } else {
        exists = (uint32_t)(n->mask >> (8 * n->cell)) & 0xFFu;
    }
    double tm[3];
    for (int a = 0; a < 3; a++) tm[a] = 0.5 * (t0[a] + t1[a]);
    /* First child crossed (mirrored index): the ray enters through the
     * plane of max(t0); along the other axes it starts in the upper half
     * when that half's plane is already behind the entry point. */
    double entry = max3(t0[0], t0[1], t0[2]);
    uint32_t i = 0;
    for (int a = 0; a < 3; a++)
        if (tm[a] < entry) i |= 1u << a;
    for (;;) {
        double c0[3], c1[3];
        for (int a = 0; a < 3; a++) {
            int upper = (i >> a) & 1u;
            c0[a] = upper ? tm[a] : t0[a];
            c1[a] = upper ? t1[a] : tm[a];
        }
        double enter = max3(c0[0], c0[1], c0[2]);
        double leave = min3(c1[0], c1[1], c1[2]);
        uint32_t real = i ^ tr->mirror;
        if (enter >= tr->best_t) return 0;
        if (leave > enter && leave > 0 && ((exists >> real) & 1u)) {
            trace_node child;
            uint32_t child_bit = 0;
            if (n->level < p->brick_level) {
                child.ref = children[real];
                child.mask = 0;
                child.cell = 0;
                if (n->level + 1 == p->brick_level &&
                    svdag_reader_brick_mask(tr->scene->reader, tr->part_index, &child.ref,
                                            &child.mask)) {
                    tr->failed = 1;
                    return 0;
                }
            } else if (n->level == p->brick_level) {
                child.ref = n->ref;
                child.mask = n->mask;
                child.cell = real;
            } else {
                child.ref = n->ref;
                child.mask = n->mask;
                child.cell = n->cell;
                child_bit = n->cell << 3 | real;
            }
            child.level = n->level + 1;
            if (visit(tr, &child, child_bit, c0, c1)) return 1;
            if (tr->failed) return 0;
        }
        /* Next child: leave through the nearest exit plane; an exit
         * through the node's own far plane ends the node. */
        int a = c1[0] <= c1[1] && c1[0] <= c1[2] ? 0 : c1[1] <= c1[2] ? 1 : 2;
        if ((i >> a) & 1u) return 0;
        i |= 1u << a;
    }
}

int render_trace(const render_scene *s, const double origin[3], const double direction[3],
                 render_hit *out) {
    tracer tr;
    tr.scene = s;
    tr.best_t = INFINITY;
    tr.hit = out;
    tr.failed = 0;
    for (uint32_t p = 0; p < s->part_count; p++) {
        const render_part *part = &s->parts[p];
        if (part->empty) continue;
        double size = ldexp(1.0, (int)part->depth);
        double t0[3], t1[3];
        tr.mirror = 0;
        for (int a = 0; a < 3; a++) {
            /* Into the part's grid; scaling the direction alike keeps t
             * comparable between parts. */
            double o = origin[a] / part->scale, d = direction[a] / part->scale;
            if (d < 0) {
                /* Mirror the axis about the part cube's center. */
                o = size - o;
                d = -d;
                tr.mirror |= 1u << a;
            }
            if (d < TRACE_MIN_DIRECTION) d = TRACE_MIN_DIRECTION;
            t0[a] = (0 - o) / d;
            t1[a] = (size - o) / d;
        }
        double enter = max3(t0[0], t0[1], t0[2]), leave = min3(t1[0], t1[1], t1[2]);
        if (!(leave > enter && leave > 0 && enter < tr.best_t)) continue;
        tr.part = part;
        tr.part_index = p;
        trace_node root;
        root.ref = part->root;
        root.mask = 0;
        root.cell = 0;
        root.level = 0;
        if (part->brick_level == 0 && svdag_reader_brick_mask(s->reader, p, &root.ref, &root.mask))
            return -1;
        visit(&tr, &root, 0, t0, t1);
        if (tr.failed) return -1;
    }
    return tr.best_t < INFINITY;
}

/* ---- setup and bounding box --------------------------------------- */

/* Occupied local range [lo, hi] per axis of a brick mask. */
static void brick_bounds(uint64_t mask, uint32_t lo[3], uint32_t hi[3]) {
    for (int a = 0; a < 3; a++) {
        lo[a] = 3;
        hi[a] = 0;
    }
    for (uint32_t b = 0; b < 64; b++) {
        if (!((mask >> b) & 1u)) continue;
        uint32_t v[3] = {(b & 1u) | ((b >> 3) & 1u) << 1, ((b >> 1) & 1u) | ((b >> 4) & 1u) << 1,
                         ((b >> 2) & 1u) | ((b >> 5) & 1u) << 1};
        for (int a = 0; a < 3; a++) {
            if (v[a] < lo[a]) lo[a] = v[a];
            if (v[a] > hi[a]) hi[a] = v[a];
        }
    }
}

typedef struct box_search {
    const svdag_reader *reader;
    uint32_t part;
    const render_part *p;
    uint32_t stop; /* part-relative level of the search */
    double scale;  /* part voxel edge in file-depth voxels */
    double lo[3], hi[3];
    int any;
    svdag_result result;
} box_search;

static void grow_box(box_search *b, const double lo[3], const double hi[3]) {
    for (int a = 0; a < 3; a++) {
        double l = lo[a] * b->scale, h = hi[a] * b->scale;
        if (!b->any || l < b->lo[a]) b->lo[a] = l;
        if (!b->any || h > b->hi[a]) b->hi[a] = h;
    }
    b->any = 1;
}

/* Walks the tree (not the DAG: a shared node counts at each place it is
 * used) down to the search level. Recursion depth <= BOX_SEARCH_LEVELS. */
static void search_box(box_search *b, const svdag_node_ref *node, uint32_t x, uint32_t y,
                       uint32_t z) {
    if (b->result) return;
    const render_part *p = b->p;
    double size = ldexp(1.0, (int)(p->depth - node->level));
    if (node->level == p->brick_level) {
        uint64_t mask;
        b->result = svdag_reader_brick_mask(b->reader, b->part, node, &mask);
        if (b->result) return;
        uint32_t lo[3], hi[3];
        brick_bounds(mask, lo, hi);
        double base[3] = {x * size, y * size, z * size}, l[3], h[3];
        for (int a = 0; a < 3; a++) {
            l[a] = base[a] + lo[a];
            h[a] = base[a] + hi[a] + 1;
        }
        grow_box(b, l, h);
        return;
    }
    if (node->level == b->stop) {
        double l[3] = {x * size, y * size, z * size};
        double h[3] = {l[0] + size, l[1] + size, l[2] + size};
        grow_box(b, l, h);
        return;
    }
    svdag_node_ref children[8];
    b->result = svdag_reader_node_children(b->reader, b->part, node, children);
    if (b->result) return;
    for (uint32_t c = 0; c < 8; c++)
        if ((node->child_mask >> c) & 1u)
            search_box(b, &children[c], 2 * x + (c & 1u), 2 * y + ((c >> 1) & 1u),
                       2 * z + ((c >> 2) & 1u));
}

svdag_result render_scene_init(render_scene *s, const svdag_reader *reader, uint32_t only_part,
                               uint32_t level) {
    memset(s, 0, sizeof *s);
    svdag_info info = {.struct_size = sizeof info};
    svdag_result res = svdag_reader_info(reader, &info);
    if (res) return res;
    s->reader = reader;
    s->attribute_mode = info.attribute_mode;
    s->part_count = info.part_count;
    s->parts = calloc(info.part_count ? info.part_count : 1, sizeof *s->parts);
    if (!s->parts) return SVDAG_ERR_OUT_OF_MEMORY;
    box_search box;
    memset(&box, 0, sizeof box);
    box.reader = reader;
    for (uint32_t p = 0; p < info.part_count; p++) {
        render_part *rp = &s->parts[p];
        svdag_part_info pi = {.struct_size = sizeof pi};
        res = svdag_reader_part(reader, p, &pi);
        if (res) return res;
        rp->depth = pi.depth;
        rp->brick_level = pi.depth - 2;
        rp->scale = ldexp(1.0, (int)(info.depth - pi.depth));
        /* A part's root covers the whole grid whatever its depth, so file
         * level L is its level L too; a coarser part stops at its voxels. */
        rp->stop_level = level < pi.depth ? level : pi.depth;
        rp->empty = (only_part != UINT32_MAX && p != only_part) || pi.voxel_count == 0;
        if (rp->empty) continue;
        res = svdag_reader_root_node(reader, p, &rp->root);
        if (res == SVDAG_ERR_NOT_FOUND) {
            rp->empty = 1;
            continue;
        }
        if (res) return res;
        box.part = p;
        box.p = rp;
        box.stop = rp->brick_level < BOX_SEARCH_LEVELS ? rp->brick_level : BOX_SEARCH_LEVELS;
        box.scale = rp->scale;
        search_box(&box, &rp->root, 0, 0, 0);
        if (box.result) return box.result;
    }
    s->has_voxels = box.any;
    for (int a = 0; a < 3; a++) {
        s->box_min[a] = box.any ? box.lo[a] : 0;
        s->box_max[a] = box.any ? box.hi[a] : 1;
    }
    return SVDAG_OK;
}

void render_scene_free(render_scene *s) {
    free(s->parts);
    s->parts = NULL;
}
