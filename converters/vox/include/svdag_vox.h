/*
 * svdag_vox.h - MagicaVoxel .vox importer (converters/vox, target svdag_vox).
 *
 * Loads a .vox file (versions 150 and 200) and flattens its scene graph into
 * one list of world-space voxels with resolved colours. The input is treated
 * as untrusted: every chunk size and count is checked against the bytes that
 * remain before use, allocations are bounded by the limits in
 * svdag_vox_options, and malformed input returns an error (never crashes).
 *
 * Conventions (see converters/vox/README.md for the reasoning):
 *   - Coordinates are MagicaVoxel's own axes (z up), integers, one unit per
 *     voxel. They may be negative: shift by bbox_min before handing them to
 *     something that wants non-negative coordinates (svdag_vox_scene_pack
 *     does exactly that).
 *   - A model of size s placed by a transform (rotation R, translation t)
 *     puts voxel v at  floor(R * (v + 0.5 - floor(s / 2))) + t  per axis,
 *     i.e. MagicaVoxel rotates about the lattice corner floor(s/2). On an
 *     axis that R keeps positive this is  v - floor(s/2) + t;  on an axis
 *     that R negates it is  floor(s/2) - v - 1 + t.  Nested transforms are
 *     composed first (parent * child) and the rule applied once.
 *   - Files without scene graph chunks (nTRN/nGRP/nSHP) place every model
 *     untransformed at the origin: voxel v is at world v.
 *   - Palette: XYZI colour index i (1..255) is RGBA chunk entry i-1; index 0
 *     is empty and such voxels are dropped. Without an RGBA chunk the
 *     MagicaVoxel default palette is used. IMAP (palette display order) does
 *     not change colours and is ignored; palette_index is the raw XYZI index.
 *   - Overlaps: when several voxels land on the same world position, the one
 *     emitted last wins. Emission order is depth-first scene-graph order
 *     (group children in file order), and within a model the XYZI order.
 *     Without a scene graph, models are emitted in file order.
 *   - Hidden nodes: a nTRN node with "_hidden" = "1", or whose layer (LAYR)
 *     has "_hidden" = "1", is skipped with its whole subtree, as MagicaVoxel
 *     does not show it. Set include_hidden to keep them.
 *   - Animation: only the first frame of nTRN and nSHP nodes is used.
 *   - No global state: concurrent loads from several threads are safe.
 */
#ifndef SVDAG_VOX_H
#define SVDAG_VOX_H

#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "svdag.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Conventions as in svdag.h and the other converters: functions return an
 * svdag_result and fill *out_error (when not NULL) on failure. The codes:
 * SVDAG_ERR_INVALID_ARGUMENT (NULL where a pointer is required),
 * SVDAG_ERR_OUT_OF_MEMORY (the allocator returned NULL), SVDAG_ERR_IO (the
 * file could not be opened or read), SVDAG_ERR_MALFORMED (no "VOX " magic,
 * no MAIN chunk, inconsistent content inside a chunk),
 * SVDAG_ERR_UNSUPPORTED_VERSION (a version other than 150 or 200),
 * SVDAG_ERR_TRUNCATED (a chunk extends past the data) and
 * SVDAG_ERR_LIMIT_EXCEEDED (above a limit in svdag_vox_options). The
 * message names the chunk and its absolute byte offset, e.g.
 * "XYZI chunk at offset 44: 1000 voxels need 4004 bytes, the chunk holds 8".
 *
 * All allocations of the importer go through options->allocator
 * (svdag.h's svdag_allocator; realloc is not used). A zeroed allocator
 * means malloc/free; free receives the size that was allocated. */

/* Growable, as svdag.h's options structs ("Growable structs"): struct_size
 * is the caller's sizeof, set by svdag_vox_options_init, which also sets
 * every other field to its default (zero, the default shown). A
 * struct_size of 0 (a struct zeroed but not sized) fails with
 * SVDAG_ERR_INVALID_ARGUMENT; a larger one than this library knows is
 * accepted when its unknown trailing bytes are zero (else
 * SVDAG_ERR_UNSUPPORTED_FEATURE). NULL options mean every default. */
typedef struct svdag_vox_options {
    uint32_t struct_size;
    svdag_allocator allocator;
    /* Bound on voxels placed by all instances together, counted before
     * overlaps are merged; checked before the output is allocated.
     * Each placed voxel costs at most 33 bytes while loading (output arrays
     * plus the overlap index). 0 = 2^26 (at most about 2.2 GB).
     * Values above 2^32 - 2 are treated as 2^32 - 2. */
    uint64_t max_voxels;
    /* Bound on shape instances placed by the scene graph (a graph that
     * shares groups can multiply them). 0 = 2^20. */
    uint64_t max_instances;
    /* svdag_vox_load_file only: larger files are refused. 0 = 1 GiB. */
    uint64_t max_file_size;
    /* Non-zero: also place hidden nodes and nodes on hidden layers. */
    int include_hidden;
} svdag_vox_options;

/* Inline, so that struct_size is the size of the caller's header. */
static inline void svdag_vox_options_init(svdag_vox_options *options) {
    memset(options, 0, sizeof *options);
    options->struct_size = (uint32_t)sizeof *options;
}

/* The flattened scene. Every field is read-only for the caller; release the
 * whole scene with svdag_vox_scene_destroy. Arrays hold voxel_count entries
 * (NULL when voxel_count is 0); entry k of each array describes voxel k.
 * Voxel order: first placement of each world position, in emission order. */
typedef struct svdag_vox_scene {
    size_t voxel_count;     /* unique world positions                     */
    int32_t *x, *y, *z;     /* world coordinates                          */
    uint8_t *r, *g, *b, *a; /* colour from the resolved palette           */
    uint8_t *palette_index; /* XYZI colour index 1..255                   */
    /* Inclusive bounding box of all voxels. When voxel_count is 0:
     * bbox_min = {0,0,0} and bbox_max = {-1,-1,-1}. */
    int32_t bbox_min[3];
    int32_t bbox_max[3];
    uint32_t model_count;        /* SIZE+XYZI models in the file               */
    uint32_t instance_count;     /* model placements that were flattened       */
    uint64_t placed_voxel_count; /* voxels placed before overlaps were merged */
    uint32_t version;            /* 150 or 200                                 */
    int has_palette_chunk;       /* 0: the default palette was used            */
    uint8_t palette[256][4];     /* RGBA per colour index; [0] is 0,0,0,0      */
} svdag_vox_scene;

/* Parses size bytes at data. On success *out_scene is a new scene and the
 * data may be released. On failure *out_scene is NULL and *out_error (when
 * not NULL) says why. opts may be NULL for defaults. */
svdag_result svdag_vox_load_memory(const void *data, size_t size, const svdag_vox_options *opts,
                                   svdag_vox_scene **out_scene, svdag_error *out_error);

/* Reads the whole file at path, then as svdag_vox_load_memory. */
svdag_result svdag_vox_load_file(const char *path, const svdag_vox_options *opts,
                                 svdag_vox_scene **out_scene, svdag_error *out_error);

/* Releases a scene. NULL is accepted. */
void svdag_vox_scene_destroy(svdag_vox_scene *scene);

/* Convenience for feeding svdag_builder_add_voxels: writes 3 * voxel_count
 * coordinates (x - bbox_min[0], y - bbox_min[1], z - bbox_min[2], ...)
 * interleaved to out_xyz and, when out_rgba is not NULL, 4 * voxel_count
 * bytes r,g,b,a interleaved to out_rgba. Both buffers are the caller's.
 * Every written coordinate is in 0 .. bbox_max - bbox_min. */
svdag_result svdag_vox_scene_pack(const svdag_vox_scene *scene, uint32_t *out_xyz,
                                  uint8_t *out_rgba);

/* MagicaVoxel's default palette, used when a file has no RGBA chunk:
 * entry i is the RGBA colour of colour index i; entry 0 is 0,0,0,0. */
extern const uint8_t svdag_vox_default_palette[256][4];

#ifdef __cplusplus
}
#endif

#endif /* SVDAG_VOX_H */
