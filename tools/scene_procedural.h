/*
 * scene_procedural.h - a deterministic, colored procedural test scene at any
 * resolution 2^depth (depth 4..17), for `svdag demo` and the benchmarks.
 *
 * The scene lives in the unit cube [0,1]^3 (y is up) and is a union of
 * closed surfaces given by signed distance functions whose Lipschitz
 * constant is at most 1: a terrain block with a rolling heightfield top,
 * a large striped sphere, two tori, a box with a round hole, a colonnade of
 * thin columns with a wire along their tops, a thin disc, a thin diagonal
 * wire and a 5x5 grid of small spheres whose centers lie on multiples of
 * 1/8 (so that, as in real scenes, some subtrees repeat exactly).
 *
 * Which voxels are set. With h = 2^-depth the voxel size and c the center of
 * voxel (x,y,z), c = ((x,y,z) + 0.5) h, a voxel is set exactly when
 *
 *     |sdf(c)| <= (sqrt(3)/2) h,
 *
 * sdf being the minimum over the shapes. Because |sdf| is at most the
 * distance to the surface, this is a superset of the voxels whose closed
 * cubes touch the surface (the surface's "supercover"). Hence the shell is
 * watertight in the strongest voxel sense: no 26-connected path of empty
 * voxels leads from inside a shape to outside it, because the straight
 * segments between the centers of such a path would have to cross the
 * surface inside one of its (empty) voxels' cubes. Every shape is at least
 * 0.03 from the cube's faces, so no shell is clipped by the grid.
 *
 * Work is proportional to the surface: the grid is subdivided as an octree
 * and a cell is skipped when |sdf(center)| > (sqrt(3)/2) * cell size, which
 * by the Lipschitz bound means no voxel center inside it can pass the test
 * above. Cells also drop the shapes that cannot matter inside them, so the
 * voxels near a surface evaluate one or two shapes, not all of them.
 *
 * Colors are sRGB8, computed from the position and the shape: checkered
 * terrain with strata on its sides, latitude stripes, hue rings, a 3D
 * checker, per-voxel hash noise of a few levels. They depend only on the
 * voxel coordinate and depth, so the output is fully deterministic and does
 * not depend on the thread count.
 *
 * Output order is Morton order (x in bit 3k, y in 3k+1, z in 3k+2), without
 * duplicates.
 */
#ifndef SVDAG_SCENE_PROCEDURAL_H
#define SVDAG_SCENE_PROCEDURAL_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

enum {
    PROCEDURAL_SCENE_MIN_DEPTH = 4,
    PROCEDURAL_SCENE_MAX_DEPTH = 17,
    PROCEDURAL_SCENE_MAX_THREADS = 64
};

typedef enum procedural_scene_result {
    PROCEDURAL_SCENE_OK = 0,
    PROCEDURAL_SCENE_INVALID_ARGUMENT = 1,
    PROCEDURAL_SCENE_OUT_OF_MEMORY = 2,
    PROCEDURAL_SCENE_STOPPED = 3, /* the batch callback returned non-zero */
    PROCEDURAL_SCENE_THREAD_ERROR = 4
} procedural_scene_result;

const char *procedural_scene_result_string(procedural_scene_result result);

typedef struct procedural_scene_options {
    uint32_t depth;        /* grid 2^depth per axis, 4..17; 0 = 11 (2048^3) */
    uint32_t thread_count; /* 0 = 1; at most PROCEDURAL_SCENE_MAX_THREADS */
    int geometry_only;     /* non-zero: no colors are computed (rgb NULL) */
} procedural_scene_options;

/* Receives consecutive batches in Morton order: xyz holds 3*count
 * coordinates, rgb 3*count bytes (NULL when geometry_only). Calls never
 * overlap but may come from a worker thread. Returning non-zero stops the
 * generation, which then returns PROCEDURAL_SCENE_STOPPED. The pointers are
 * valid only during the call. */
typedef int (*procedural_scene_batch_callback)(void *user, const uint32_t *xyz, const uint8_t *rgb,
                                               size_t count);

/* Streams the scene through callback. Memory stays proportional to a few
 * top-level cells per thread, not to the whole scene, so any depth works. */
procedural_scene_result procedural_scene_generate_batches(const procedural_scene_options *options,
                                                          procedural_scene_batch_callback callback,
                                                          void *user);

/* A growable voxel array owned by the caller; zero-initialise it before the
 * first use and release it with procedural_scene_voxels_free. */
typedef struct procedural_scene_voxels {
    uint32_t *xyz; /* 3 * count coordinates */
    uint8_t *rgb;  /* 3 * count bytes; NULL when geometry only */
    size_t count;
    size_t capacity; /* in voxels */
} procedural_scene_voxels;

/* Appends the scene to voxels (growing it with realloc). On failure the
 * voxels already appended stay valid. */
procedural_scene_result procedural_scene_generate(const procedural_scene_options *options,
                                                  procedural_scene_voxels *voxels);

void procedural_scene_voxels_free(procedural_scene_voxels *voxels);

/* The same decision for a single voxel, evaluated from scratch against all
 * shapes: returns 1 when voxel (x,y,z) of the 2^depth grid is set and then
 * writes its color to out_rgb (may be NULL); 0 when it is empty or outside.
 * An oracle for self-checks, independent of the octree traversal. */
int procedural_scene_voxel(uint32_t depth, uint32_t x, uint32_t y, uint32_t z, uint8_t out_rgb[3]);

/* Signed distance of the scene at a point of the unit cube (negative inside
 * a shape); Lipschitz constant at most 1. */
double procedural_scene_distance(double x, double y, double z);

/* A point strictly inside each closed shape, for watertightness checks:
 * returns the number of points (at most max_points) written to
 * out_points as x,y,z triples in the unit cube. */
size_t procedural_scene_interior_points(double *out_points, size_t max_points);

#ifdef __cplusplus
}
#endif
#endif /* SVDAG_SCENE_PROCEDURAL_H */
