/*
 * render_trace.h - ray casting of an svdag file's voxels for `svdag render`.
 *
 * Rays live in the grid coordinates of the file's depth: voxel (x, y, z)
 * is the unit cube [x, x+1] x [y, y+1] x [z, z+1]. A part of smaller depth
 * d - k covers the same grid with voxels 2^k times larger (the parts of a
 * mesh voxelized at several resolutions, Dolonius et al. 2020, spec 8:
 * "parts of different resolutions"). A ray walks each part's
 * octree front to back (the parametric traversal of Revelles, Urena and
 * Lastra 2000) and stops at the first occupied cube of the requested
 * level, so empty space is skipped at every level of the DAG and a ray
 * costs a few dozen node visits, not one lookup per voxel step.
 */
#ifndef SVDAG_RENDER_TRACE_H
#define SVDAG_RENDER_TRACE_H

#include <stdint.h>

#define SVDAG_EXPERIMENTAL /* the direct traversal API */
#include "svdag.h"

typedef struct render_part {
    int empty;
    svdag_node_ref root;
    uint32_t depth;       /* part grid 2^depth */
    uint32_t brick_level; /* part-relative level of the 4x4x4 bricks */
    uint32_t stop_level;  /* part-relative level whose cubes count as hits */
    double scale;         /* edge of a part voxel in file-depth voxels */
} render_part;

typedef struct render_scene {
    const svdag_reader *reader;
    svdag_attribute_mode attribute_mode;
    uint32_t part_count;
    render_part *parts;
    /* Bounding box of the occupied voxels (grid coordinates, max exclusive). */
    double box_min[3], box_max[3];
    int has_voxels;
} render_scene;

/* Prepares every part (or only `only_part` when it is not UINT32_MAX) for
 * tracing down to level `level` (0 = the whole grid, the file depth =
 * single voxels; a part of smaller depth stops at its own voxels), and
 * finds the voxels'
 * bounding box. On failure returns the library's result; call
 * render_scene_free in either case. */
svdag_result render_scene_init(render_scene *scene, const svdag_reader *reader, uint32_t only_part,
                               uint32_t level);
void render_scene_free(render_scene *scene);

typedef struct render_hit {
    double t; /* ray parameter of the entry point (0: inside) */
    int axis; /* axis of the entered face, -1 when inside */
    uint32_t part;
    uint64_t attribute_index;
} render_hit;

/* The nearest occupied cube along origin + t * direction, t >= 0 (direction
 * need not be normalized). Returns 1 with *out filled on a hit, 0 on a
 * miss, -1 when the library refused a step (a damaged reference; cannot
 * happen for a reader that opened the file). */
int render_trace(const render_scene *scene, const double origin[3], const double direction[3],
                 render_hit *out);

#endif
