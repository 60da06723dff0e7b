/*
 * svdag_mesh.h - mesh and colored point-cloud importer (converters/mesh,
 * target svdag_mesh): loads a textured mesh (glTF 2.0, OBJ+MTL, PLY, and
 * whatever else Assimp reads) or a PLY point cloud, voxelizes it
 * conservatively into a grid of 2^depth voxels per axis and transfers the
 * surface colors to the voxels (Dolonius et al. 2020). C interface over a
 * C++17 implementation (Assimp, Embree 3, stb_image).
 *
 * Conventions (converters/mesh/README.md has the reasoning):
 *   - The grid is fitted to the bounding box of the whole scene with one
 *     uniform voxel size (the longest side spans the grid), grid voxel
 *     (0,0,0) at the box minimum. Every part uses this box; a part of depth
 *     d - k has voxels 2^k times larger.
 *   - Voxelization is conservative: a voxel is set when its closed box
 *     touches a triangle, so closed meshes give closed (26-separating)
 *     shells with no holes between adjacent triangles.
 *   - Voxels reach the sink in Morton order per part, each voxel once.
 *   - Colors are computed in linear light and stored as RGB8, sRGB-encoded
 *     unless linear output is asked for. Base-color textures are sRGB (glTF
 *     declares them so; OBJ/MTL and PLY colors are taken as sRGB), glTF
 *     vertex colors and factors linear.
 *   - The same input and options give the same voxels and bytes for any
 *     thread count.
 */
#ifndef SVDAG_MESH_H
#define SVDAG_MESH_H

#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "svdag.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct svdag_mesh_scene svdag_mesh_scene;

/* Options structs are growable, as svdag.h's ("Growable structs"):
 * struct_size is the caller's sizeof, set by the struct's *_init function,
 * which also sets every other field to its default (zero; "0 = ..." below
 * says what zero means). A struct_size of 0 (a struct zeroed but not sized)
 * or below the first published size fails with SVDAG_ERR_INVALID_ARGUMENT;
 * a larger one than this library knows (a newer caller's) is accepted when
 * its unknown trailing bytes are zero, else SVDAG_ERR_UNSUPPORTED_FEATURE.
 * Every function that takes an options pointer accepts NULL: every
 * default. Enumerations are 32 bits wide (a FORCE32 member, never valid). */
typedef struct svdag_mesh_load_options {
    uint32_t struct_size; /* sizeof(svdag_mesh_load_options) */
    /* Base-color texture for materials that have none (an OBJ without an
     * MTL, such as Keenan Crane's spot); NULL: none. */
    const char *texture_override;
    /* Refuse point clouds above this many points and meshes above this many
     * triangles; 0 = 2^31. */
    uint64_t max_elements;
    /* Bytes all decoded textures may take together, mip chains included
     * (4/3 of width x height x 4 each); a texture that would pass it is not
     * decoded (a warning; the material color is used). 0 = 4 GiB. A single
     * texture above 2^28 pixels is never decoded. */
    uint64_t max_texture_memory;
} svdag_mesh_load_options;

/* Inline, so that struct_size is the size of the caller's header. */
static inline void svdag_mesh_load_options_init(svdag_mesh_load_options *options) {
    memset(options, 0, sizeof *options);
    options->struct_size = (uint32_t)sizeof *options;
}

/* Loads path. Missing or unreadable files fail with SVDAG_ERR_IO, files
 * that do not parse with SVDAG_ERR_MALFORMED, files that declare more data
 * than they hold (a PLY header's counts) with SVDAG_ERR_TRUNCATED, scenes
 * without a usable triangle or point with SVDAG_ERR_NOT_FOUND. The message
 * names the file, the element and the problem in plain words. Input is
 * untrusted: no declared count is believed before its bytes are found, so
 * memory stays proportional to the file (plus the decoded textures, see
 * max_texture_memory). Missing material libraries, undefined materials and
 * missing or undecodable textures are not errors: the material or default
 * color is used and a warning recorded (svdag_mesh_warning). No C++
 * exception leaves any function of this header. */
svdag_result svdag_mesh_load(const char *path, const svdag_mesh_load_options *options,
                             svdag_mesh_scene **out_scene, svdag_error *out_error);
void svdag_mesh_scene_destroy(svdag_mesh_scene *scene);

typedef struct svdag_mesh_scene_info {
    int is_point_cloud;
    uint64_t point_count;
    uint64_t triangle_count;   /* usable triangles, all mesh instances */
    uint64_t degenerate_count; /* zero-area or non-finite triangles, skipped */
    uint32_t mesh_count;       /* mesh instances (node x mesh) */
    uint32_t material_count;
    uint32_t texture_count; /* decoded base-color textures */
    uint32_t missing_texture_count;
    double bounds_min[3], bounds_max[3];
} svdag_mesh_scene_info;

void svdag_mesh_scene_get_info(const svdag_mesh_scene *scene, svdag_mesh_scene_info *out_info);

/* Warnings collected while loading (missing textures, skipped primitives). */
uint32_t svdag_mesh_warning_count(const svdag_mesh_scene *scene);
const char *svdag_mesh_warning(const svdag_mesh_scene *scene, uint32_t index);

typedef enum svdag_mesh_parts {
    SVDAG_MESH_PARTS_NONE = 0,         /* one part for everything */
    SVDAG_MESH_PARTS_PER_MESH = 1,     /* one part per mesh instance */
    SVDAG_MESH_PARTS_PER_MATERIAL = 2, /* one part per material */
    SVDAG_MESH_PARTS_FORCE32 = SVDAG_ENUM_FORCE32
} svdag_mesh_parts;

/* How each color sample finds its closest surface point. */
typedef enum svdag_mesh_color_query {
    /* Among the triangles that overlap the voxel, collected while
     * rasterizing: exactly "the surface inside the voxel", no BVH. */
    SVDAG_MESH_COLOR_QUERY_OVERLAP = 0,
    /* Embree rtcPointQuery over the whole part (closest-point-on-triangle
     * callback), then points outside the voxel are dropped. Same colors
     * up to ties, about 2-4x slower. */
    SVDAG_MESH_COLOR_QUERY_EMBREE = 1,
    SVDAG_MESH_COLOR_QUERY_FORCE32 = SVDAG_ENUM_FORCE32
} svdag_mesh_color_query;

typedef struct svdag_mesh_voxelize_options {
    uint32_t struct_size; /* sizeof(svdag_mesh_voxelize_options) */
    uint32_t depth;       /* grid 2^depth per axis, 1..21; 0 = 10 */
    svdag_mesh_parts parts;
    /* Optional per-part depths (part_depths[i] for part i, 0 = depth); each
     * must be <= depth. NULL: every part at depth. */
    const uint32_t *part_depths;
    size_t part_depth_count;
    uint32_t samples; /* color samples per voxel, 1..64; 0 = 4 */
    svdag_mesh_color_query color_query;
    int geometry_only;     /* non-zero: no colors, no attribute */
    int normals;           /* non-zero: 3 more u8 channels, the unit
                                    surface normal as (n + 1) / 2 * 255 */
    int linear_colors;     /* non-zero: store linear RGB8, not sRGB */
    uint32_t thread_count; /* 0 = all online processors */
    /* Called from the calling thread: stage "voxelize" (done/total bricks
     * of the current part, part index in part). */
    void (*progress)(void *user, uint32_t part, uint64_t done, uint64_t total);
    void *progress_user;
    /* Bound on the memory of voxelizing and of the builder's input, in
     * bytes; 0 = half of the machine's physical memory, UINT64_MAX = none. Checked against svdag_mesh_estimate_build before any
     * work (SVDAG_ERR_LIMIT_EXCEEDED, the message gives the estimate) and
     * again while the work runs, so a wrong estimate cannot pass it either.
     * The scene itself (svdag_mesh_load) is not counted. */
    uint64_t max_memory;
} svdag_mesh_voxelize_options;

/* Inline, so that struct_size is the size of the caller's header. */
static inline void svdag_mesh_voxelize_options_init(svdag_mesh_voxelize_options *options) {
    memset(options, 0, sizeof *options);
    options->struct_size = (uint32_t)sizeof *options;
}

/* What a voxelization will take, computed from the triangles' areas and
 * edge lengths (conservative voxelization sets about area x (|nx| + |ny| +
 * |nz|) voxels of a triangle, plus its edges) in a pass over the scene, no
 * voxel is made. voxel_count is typically within 30% of the result and not
 * below it on closed meshes; memory_bytes is the expected peak of
 * svdag_mesh_build (brick pairs, voxelizer output, builder input), without
 * the scene. */
typedef struct svdag_mesh_estimate {
    uint64_t voxel_count;
    uint64_t memory_bytes;
} svdag_mesh_estimate;

svdag_result svdag_mesh_estimate_build(const svdag_mesh_scene *scene,
                                       const svdag_mesh_voxelize_options *options,
                                       svdag_mesh_estimate *out_estimate);

/* Bytes per voxel attribute for these options: 0, 3 or 6 (NULL: the
 * defaults, 3). 0 as well for options whose struct_size is refused. */
uint32_t svdag_mesh_attribute_size(const svdag_mesh_voxelize_options *options);

/* Parts for a mode, their names ("" when the source has none) and depths. */
uint32_t svdag_mesh_part_count(const svdag_mesh_scene *scene, svdag_mesh_parts mode);
const char *svdag_mesh_part_name(const svdag_mesh_scene *scene, svdag_mesh_parts mode,
                                 uint32_t part);

/* Receives a part's voxels in Morton order in batches; attributes holds
 * count elements of svdag_mesh_attribute_size bytes, or NULL. Returns
 * non-zero to stop (the voxelization then fails with
 * SVDAG_ERR_INVALID_ARGUMENT, "stopped by the sink"). */
typedef int (*svdag_mesh_voxel_sink)(void *user, uint32_t part, const uint32_t *xyz,
                                     const uint8_t *attributes, size_t count);

typedef struct svdag_mesh_stats {
    uint64_t voxel_count; /* all parts */
    uint32_t part_count;
    uint64_t triangle_brick_pairs;
    uint64_t color_queries;   /* closest-point queries (samples) */
    uint64_t color_fallbacks; /* voxels colored from the overlapping triangle
                                    because no query found a point inside */
    double seconds_voxelize;  /* binning and rasterization (wall) */
    double seconds_color;     /* wall time of the brick phase when colors are
                                    on (rasterization and color interleave) */
    double seconds_total;
    /* World placement: voxel (x,y,z) of a depth-d part has its center at
     * world_min + (x + 0.5) * voxel_size * 2^(depth - d). */
    double world_min[3];
    double voxel_size;
} svdag_mesh_stats;

/* Voxelizes every part in order and hands the voxels to sink. */
svdag_result svdag_mesh_voxelize(const svdag_mesh_scene *scene,
                                 const svdag_mesh_voxelize_options *options,
                                 svdag_mesh_voxel_sink sink, void *sink_user,
                                 svdag_mesh_stats *out_stats, svdag_error *out_error);

/* Voxelizes into a new builder: its depth, parts, attribute format (RGB8
 * sRGB or linear; 6 generic u8 channels with normals) and metadata
 * (svdag.source, svdag.voxel_size, svdag.transform, svdag.color_space,
 * mesh.*) are set here; the rest of builder_options (counters, attribute
 * mode, threads, allocator, progress) is taken from base, which may be
 * NULL (the defaults) and is sized as svdag.h's options structs are (a
 * base without struct_size fails with SVDAG_ERR_INVALID_ARGUMENT). source_name goes to svdag.source (NULL: none). The caller writes
 * and destroys the builder. */
svdag_result svdag_mesh_build(const svdag_mesh_scene *scene,
                              const svdag_mesh_voxelize_options *options,
                              const svdag_builder_options *base, const char *source_name,
                              svdag_builder **out_builder, svdag_mesh_stats *out_stats,
                              svdag_error *out_error);

/* ---- Surfaces: the loaded triangles and their materials ------------------
 * For consumers that shade the mesh itself, such as the light-field baker
 * of converters/sg: the world-space triangles of each mesh instance
 * (svdag_mesh_scene_info.mesh_count of them; none for a point cloud) and
 * the material at a point of a triangle. Pointers stay valid until
 * svdag_mesh_scene_destroy; the functions are thread-safe. */
typedef struct svdag_mesh_geometry {
    const float *positions;  /* 3 floats per vertex, world space */
    const float *normals;    /* 3 per vertex (unit, world space), or NULL */
    const uint32_t *indices; /* 3 per triangle; usable triangles only */
    uint32_t vertex_count;
    uint32_t triangle_count;
    uint32_t material; /* for svdag_mesh_get_material */
} svdag_mesh_geometry;

/* SVDAG_ERR_OUT_OF_BOUNDS for a mesh index >= mesh_count. */
svdag_result svdag_mesh_get_geometry(const svdag_mesh_scene *scene, uint32_t mesh,
                                     svdag_mesh_geometry *out_geometry);

typedef struct svdag_mesh_material_info {
    const char *name;           /* "" when the source has none */
    float base_color[4];        /* the factor, linear RGBA */
    float roughness, metallic;  /* factors, 0..1 */
    int has_base_color_texture; /* decoded and used */
    int has_metal_rough_texture;
    int pbr;         /* roughness and metallic come from the
                                        source (glTF); else 1 and 0 */
    int from_source; /* 0: the placeholder of a file without
                                        any material (an OBJ without MTL) */
} svdag_mesh_material_info;

/* SVDAG_ERR_OUT_OF_BOUNDS for a material index >= material_count. */
svdag_result svdag_mesh_get_material(const svdag_mesh_scene *scene, uint32_t material,
                                     svdag_mesh_material_info *out_material);

typedef struct svdag_mesh_surface {
    float base_color[4];       /* linear RGBA: factor x texture x vertex color */
    float roughness, metallic; /* factor x metallic-roughness texture (G, B) */
    float normal[3];           /* unit shading normal: interpolated vertex
                                        normals, else the face normal */
    float face_normal[3];      /* unit, from the winding (counter-clockwise) */
} svdag_mesh_surface;

/* The surface of triangle `triangle` of mesh instance `mesh` at barycentric
 * coordinates (b1, b2), the weights of its second and third vertex.
 * Textures are filtered to `footprint`, the world-space width of the area
 * the value stands for (0: the finest level). SVDAG_ERR_OUT_OF_BOUNDS for
 * an index out of range. */
svdag_result svdag_mesh_surface_at(const svdag_mesh_scene *scene, uint32_t mesh, uint32_t triangle,
                                   float b1, float b2, float footprint,
                                   svdag_mesh_surface *out_surface);

/* The 32-bit enum promise, checked wherever the header is compiled. */
#if defined(__cplusplus)
#define SVDAG_MESH_STATIC_ASSERT_(c, m) static_assert(c, m)
#else
#define SVDAG_MESH_STATIC_ASSERT_(c, m) _Static_assert(c, m)
#endif
SVDAG_MESH_STATIC_ASSERT_(sizeof(svdag_mesh_parts) == 4, "svdag enums are 32 bits");
SVDAG_MESH_STATIC_ASSERT_(sizeof(svdag_mesh_color_query) == 4, "svdag enums are 32 bits");
#undef SVDAG_MESH_STATIC_ASSERT_

#ifdef __cplusplus
}
#endif
#endif /* SVDAG_MESH_H */
