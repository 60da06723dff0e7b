/*
 * svdag_sg_pipeline.h - spherical-Gaussian light fields for voxelized meshes
 * (converters/sg, library svdag_sg; Currius et al. 2020, "Spherical Gaussian
 * light-field textures for fast precomputed global illumination", applied
 * to sparse voxel DAGs). C interface over C++17 (Embree 3, OpenEXR, stb).
 *
 * The pipeline:
 *   1. svdag_sg_env_load: a distant environment (.hdr or .exr,
 *      equirectangular).
 *   2. svdag_sg_bake: for each surface voxel of a mesh voxelized as
 *      `svdag voxelize` does (svdag_mesh_voxelize, one part), the radiance
 *      it sends toward each texel direction of an R x R octahedral map, path
 *      traced with Embree under the environment (visibility, indirect
 *      bounces, Lambert + GGX from the glTF metallic-roughness material), and
 *      its illumination-weighted environment visibility.
 *   3. svdag_sg_fit: K lobes per voxel (and per inner octree node with LOD)
 *      with free axes, sharpnesses and amplitudes, ordered consistently
 *      between neighbouring voxels so that interpolated lobes stay
 *      meaningful; or the baselines, fixed-axis SGs and spherical
 *      harmonics.
 *   4. svdag_sg_stream_eval: the radiance of an element toward a direction,
 *      from the quantized bytes (the evaluation of shaders/svdag_sg.h, which
 *      the GPU runs too).
 *   5. svdag_sg_file_*: the streams in a side file (`.svsg`), the draft of
 *      the `sg` attribute stream (spec/sg-draft.md) until files hold several
 *      streams.
 *
 * Conventions:
 *   - Directions are world-space unit vectors, +y up; the environment's
 *     image centre looks toward -z (env_map.hpp in the sources).
 *   - A voxel's light field is the radiance leaving its surface point (the
 *     surface point closest to the voxel centre) toward each direction v;
 *     for v below the surface (dot(v, n) < 0) it is the radiance toward v
 *     mirrored about the tangent plane, so that the function is continuous
 *     where views graze a voxel's cube.
 *   - Voxels come in Morton order: element i of a leaf-layout stream is
 *     voxel i, the attribute index of a one-part file that
 *     svdag_mesh_build writes for the same scene and depth. The LOD layout
 *     has one element per octree node in depth-first pre-order, the
 *     attribute index of the same file built with SVDAG_ATTRIBUTES_LOD.
 *   - The same inputs, options and seed give the same bytes for any thread
 *     count (time-limited bakes: for the same number of passes).
 *   - Options structs are growable, as svdag.h's ("Growable structs"):
 *     struct_size first, the caller's sizeof, set by the struct's *_init
 *     function with every other field at its default (zero; "0 = ..."
 *     below says what zero means). A struct_size of 0 (a struct zeroed but
 *     not sized) or below the first published size fails with
 *     SVDAG_ERR_INVALID_ARGUMENT; a larger one (a newer caller's) is
 *     accepted when its unknown trailing bytes are zero, else
 *     SVDAG_ERR_UNSUPPORTED_FEATURE. An options pointer may be NULL
 *     wherever one is taken: every default.
 *   - Enumerations are 32 bits wide (a FORCE32 member, never valid).
 */
#ifndef SVDAG_SG_PIPELINE_H
#define SVDAG_SG_PIPELINE_H

#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "svdag.h"
#include "svdag_mesh.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Lobe encodings of shaders/svdag_sg.h (stream element = K lobes). */
#define SVDAG_SG_ENCODING_RGB8 1u  /* 8 bytes: oct axis 2x11 bits, log2 sharpness 10, RGB9E5 */
#define SVDAG_SG_ENCODING_RGB12 2u /* 12 bytes: oct axis 2x16 bits, half sharpness, half RGB */
#define SVDAG_SG_ENCODING_MONO8 3u /* 8 bytes: as RGB8 with one half amplitude (visibility) */

/* ------------------------------------------------------------------ */
/* Lobe codec (the writer's side of shaders/svdag_sg.h)                 */
/* ------------------------------------------------------------------ */
/* A lobe's values. */
typedef struct svdag_sg_lobe_value {
    float axis[3];      /* unit */
    float sharpness;    /* > 0 */
    float amplitude[3]; /* MONO8: amplitude[0] */
} svdag_sg_lobe_value;

/* Bytes of one lobe of an encoding; 0 for an unknown one. */
uint32_t svdag_sg_encoding_lobe_bytes(uint32_t encoding);
/* Quantizes a lobe (spec/sg-draft.md, SG-010..SG-016): the axis to the
 * nearest of the four surrounding octahedral codes, sharpness and
 * amplitudes rounded to nearest and clamped to the encoding's range. */
void svdag_sg_encode_lobe(uint32_t encoding, const svdag_sg_lobe_value *lobe, uint8_t *out);
void svdag_sg_decode_lobe(uint32_t encoding, const uint8_t *lobe, svdag_sg_lobe_value *out);
/* The sum of an element's lobe_count lobes toward a unit direction: the
 * C build of svdag_sg_eval in shaders/svdag_sg.h. */
void svdag_sg_eval_element(uint32_t encoding, const uint8_t *element, uint32_t lobe_count,
                           const float direction[3], float out_rgb[3]);
/* IEEE binary16, round to nearest even, clamped to +-65504; and back. */
uint16_t svdag_sg_float_to_half(float value);
float svdag_sg_half_to_float(uint16_t half);

/* ------------------------------------------------------------------ */
/* Environment maps                                                     */
/* ------------------------------------------------------------------ */
typedef struct svdag_sg_env svdag_sg_env;

typedef struct svdag_sg_env_options {
    uint32_t struct_size;   /* sizeof(svdag_sg_env_options) */
    float rotation_degrees; /* turns the map about +y */
    float intensity;        /* radiance scale; 0 = 1 */
    uint64_t max_texels;    /* refuse larger maps; 0 = 2^28 */
} svdag_sg_env_options;

/* Inline, so that struct_size is the size of the caller's header. */
static inline void svdag_sg_env_options_init(svdag_sg_env_options *options) {
    memset(options, 0, sizeof *options);
    options->struct_size = (uint32_t)sizeof *options;
}

/* Loads an equirectangular (2:1) map: Radiance .hdr (stb_image) or
 * OpenEXR .exr (scanline or tiled, any compression; level 0 of a mip-mapped
 * file). Missing files fail with SVDAG_ERR_IO; files that do not decode,
 * end early (SVDAG_ERR_TRUNCATED) or hold non-finite texels with
 * SVDAG_ERR_MALFORMED; a map that is not 2:1 or is black with
 * SVDAG_ERR_INVALID_ARGUMENT; error->message says which file and why.
 * Negative texels are set to 0 and counted (svdag_sg_env_info). */
svdag_result svdag_sg_env_load(const char *path, const svdag_sg_env_options *options,
                               svdag_sg_env **out_env, svdag_error *out_error);
/* From memory: width x height linear RGB floats, width = 2 x height. */
svdag_result svdag_sg_env_create(uint32_t width, uint32_t height, const float *rgb,
                                 const svdag_sg_env_options *options, svdag_sg_env **out_env,
                                 svdag_error *out_error);
void svdag_sg_env_destroy(svdag_sg_env *env);

typedef struct svdag_sg_env_info {
    uint32_t width, height;
    uint32_t clamped_count; /* negative channel values set to 0 */
    float mean[3];          /* mean radiance over the sphere */
    float max_luminance;
} svdag_sg_env_info;
void svdag_sg_env_get_info(const svdag_sg_env *env, svdag_sg_env_info *out_info);

/* Radiance toward the unit direction (bilinear). */
void svdag_sg_env_radiance(const svdag_sg_env *env, const float direction[3], float out_rgb[3]);
/* The environment pre-convolved with the normalized kernel
 * exp(sharpness * (dot(w, direction) - 1)), sharpness clamped to [1, 64]:
 * the E of the visibility-weighted environment term (svdag_sg.h). */
void svdag_sg_env_preconvolved(const svdag_sg_env *env, const float direction[3], float sharpness,
                               float out_rgb[3]);

/* ------------------------------------------------------------------ */
/* Baking                                                               */
/* ------------------------------------------------------------------ */
typedef struct svdag_sg_light_field svdag_sg_light_field;

typedef struct svdag_sg_bake_options {
    uint32_t struct_size; /* sizeof(svdag_sg_bake_options) */
    uint32_t depth;       /* voxel grid 2^depth per axis, 2..12; 0 = 7 */
    uint32_t directions;  /* octahedral map side R, 2..64; 0 = 16 */
    /* Per pass: specular paths per direction texel and diffuse
     * (irradiance) paths per voxel; 0 = 4 and 64. */
    uint32_t samples;
    uint32_t diffuse_samples;
    uint32_t passes; /* 0 = 1; with time_limit: at most this many */
    /* Non-zero: stop after the pass during which this many seconds passed
     * (at least one pass; passes then defaults to 1024). */
    double time_limit;
    uint32_t bounces;            /* indirect bounces after the first hit; 0 = 1 */
    int direct_only;             /* non-zero: no indirect light (bounces ignored) */
    uint32_t visibility_samples; /* sphere directions per voxel; 0 = 512 */
    int no_visibility;           /* non-zero: skip the visibility bake */
    uint64_t seed;
    uint32_t thread_count; /* 0 = the online processors */
    /* Material overrides. A mesh whose file has no material at all (an OBJ
     * without MTL) is refused unless override_roughness is set. */
    int override_roughness;
    float roughness; /* 0..1 (glTF perceptual roughness) */
    int override_metallic;
    float metallic;
    int override_base_color;
    float base_color[3]; /* linear */
    /* Called from the calling thread: stage "voxelize", "surface",
     * "light field" (done/total voxel-passes) or "visibility". */
    void (*progress)(void *user, const char *stage, uint64_t done, uint64_t total);
    void *progress_user;
} svdag_sg_bake_options;

/* Inline, so that struct_size is the size of the caller's header. */
static inline void svdag_sg_bake_options_init(svdag_sg_bake_options *options) {
    memset(options, 0, sizeof *options);
    options->struct_size = (uint32_t)sizeof *options;
}

typedef struct svdag_sg_bake_stats {
    uint64_t voxel_count;
    uint32_t passes;          /* completed */
    uint64_t paths;           /* paths traced (light field and visibility) */
    uint64_t rays;            /* Embree queries */
    uint64_t fallback_voxels; /* no surface point within the voxel (used the nearest) */
    double seconds_voxelize;
    double seconds_light_field;
    double seconds_visibility;
    double seconds_total;
} svdag_sg_bake_stats;

/* Bakes the light field of every surface voxel of scene at options->depth.
 * Fails with SVDAG_ERR_INVALID_ARGUMENT (message: why) for a point cloud,
 * a mesh without materials (see override_roughness) or bad options. */
svdag_result svdag_sg_bake(const svdag_mesh_scene *scene, const svdag_sg_env *env,
                           const svdag_sg_bake_options *options,
                           svdag_sg_light_field **out_light_field, svdag_sg_bake_stats *out_stats,
                           svdag_error *out_error);
void svdag_sg_light_field_destroy(svdag_sg_light_field *light_field);

/* A voxel's surface point (world space) and material. */
typedef struct svdag_sg_surface {
    float position[3];
    float normal[3];           /* unit shading normal */
    float geometric_normal[3]; /* unit triangle normal, on the side of normal */
    float base_color[3];       /* linear */
    float roughness, metallic;
} svdag_sg_surface;

typedef struct svdag_sg_light_field_info {
    uint32_t depth;
    uint64_t voxel_count;
    uint32_t directions; /* R: R x R texels per voxel */
    int has_visibility;
    uint32_t passes, samples, diffuse_samples, bounces, visibility_samples;
    uint64_t seed;
    double world_min[3]; /* voxel (x,y,z) centre: world_min + (x + 0.5) voxel_size */
    double voxel_size;
} svdag_sg_light_field_info;
void svdag_sg_light_field_get_info(const svdag_sg_light_field *light_field,
                                   svdag_sg_light_field_info *out_info);
/* voxel_count x 3 coordinates (Morton order). */
const uint32_t *svdag_sg_light_field_voxels(const svdag_sg_light_field *light_field);
/* voxel_count x R*R x 3 linear radiances, texel t = i + j R of the map. */
const float *svdag_sg_light_field_radiance(const svdag_sg_light_field *light_field);
/* voxel_count x R*R visibilities in [0, 1], or NULL. */
const float *svdag_sg_light_field_visibility(const svdag_sg_light_field *light_field);
svdag_result svdag_sg_light_field_surface(const svdag_sg_light_field *light_field, uint64_t voxel,
                                          svdag_sg_surface *out_surface);
/* Texel direction of the map (unit vector) and its solid angle. */
void svdag_sg_texel_direction(uint32_t directions, uint32_t texel, float out_direction[3],
                              float *out_solid_angle);
/* Radiance of a voxel toward a direction, bilinear in the baked map. */
void svdag_sg_light_field_lookup(const svdag_sg_light_field *light_field, uint64_t voxel,
                                 const float direction[3], float out_rgb[3]);

/* The baked light field as a file (`.svlf`, converters/sg/README.md):
 * kept to fit again without baking. Written atomically. */
svdag_result svdag_sg_light_field_write(const svdag_sg_light_field *light_field, const char *path,
                                        svdag_error *out_error);
svdag_result svdag_sg_light_field_read(const char *path, svdag_sg_light_field **out_light_field,
                                       svdag_error *out_error);

/* ------------------------------------------------------------------ */
/* Fitting                                                              */
/* ------------------------------------------------------------------ */
typedef enum svdag_sg_basis {
    SVDAG_SG_BASIS_FREE = 0,  /* free axis, sharpness, RGB amplitude per lobe */
    SVDAG_SG_BASIS_FIXED = 1, /* shared axes and sharpness, RGB amplitudes (baseline) */
    SVDAG_SG_BASIS_SH = 2,    /* real spherical harmonics (baseline) */
    SVDAG_SG_BASIS_FORCE32 = SVDAG_ENUM_FORCE32
} svdag_sg_basis;

typedef enum svdag_sg_ordering {
    /* Coarse to fine over the octree: each node starts from its parent's
     * lobes and is optimised jointly with its neighbours (smoothness term). */
    SVDAG_SG_ORDER_CONSISTENT = 0,
    /* Each voxel on its own from a greedy start, lobes sorted by energy:
     * the reference that filterability is measured against. */
    SVDAG_SG_ORDER_INDEPENDENT = 1,
    SVDAG_SG_ORDER_FORCE32 = SVDAG_ENUM_FORCE32
} svdag_sg_ordering;

typedef enum svdag_sg_layout {
    SVDAG_SG_LAYOUT_LEAF = 0, /* one element per voxel, Morton order */
    SVDAG_SG_LAYOUT_LOD = 1,  /* one per octree node, depth-first pre-order */
    SVDAG_SG_LAYOUT_FORCE32 = SVDAG_ENUM_FORCE32
} svdag_sg_layout;

typedef struct svdag_sg_fit_options {
    uint32_t struct_size; /* sizeof(svdag_sg_fit_options) */
    svdag_sg_basis basis;
    /* FREE: 1..16 lobes (0 = 8); FIXED: 1..64 (0 = 16); SH: the degree,
     * 1..3 ((degree + 1)^2 coefficients; 0 = 2). */
    uint32_t lobe_count;
    svdag_sg_ordering ordering;
    /* Neighbour-smoothness weight of the consistent fit (dimensionless, per
     * unit of relative squared error); 0 = 0.002; negative = none. */
    float smoothness;
    uint32_t iterations;    /* Levenberg-Marquardt steps per node and sweep; 0 = 4 */
    uint32_t sweeps;        /* Jacobi sweeps per level; 0 = 3 */
    svdag_sg_layout layout; /* LOD: lobes for the inner nodes too */
    /* Weight of the directions below a voxel's surface, relative to those
     * above (the light field holds mirrored values there, which views see
     * only at grazing angles): 0 = 0.1; at most 1. */
    float below_surface_weight;
    uint32_t encoding; /* FREE: SVDAG_SG_ENCODING_*; 0 = RGB8 */
    /* Visibility lobes (mono) from the baked visibility, 0 = none, else 1..16. */
    uint32_t visibility_lobe_count;
    uint32_t thread_count;
    void (*progress)(void *user, const char *stage, uint64_t done, uint64_t total);
    void *progress_user;
} svdag_sg_fit_options;

/* Inline, so that struct_size is the size of the caller's header. */
static inline void svdag_sg_fit_options_init(svdag_sg_fit_options *options) {
    memset(options, 0, sizeof *options);
    options->struct_size = (uint32_t)sizeof *options;
}

typedef struct svdag_sg_fit_stats {
    uint64_t element_count;
    double seconds;
    /* Light-field error over every voxel and the texels above its surface
     * (solid-angle weighted), before and after quantization: RMSE / RMS of
     * the data, in percent, and the PSNR with the peak at the 99.9th
     * percentile of the data. */
    double relative_rmse, relative_rmse_quantized;
    double psnr, psnr_quantized;
} svdag_sg_fit_stats;

typedef struct svdag_sg_stream svdag_sg_stream;

/* Fits light_field. *out_stream receives the radiance stream; with
 * visibility_lobe_count, *out_visibility (may be NULL otherwise) the
 * visibility stream. */
svdag_result svdag_sg_fit(const svdag_sg_light_field *light_field,
                          const svdag_sg_fit_options *options, svdag_sg_stream **out_stream,
                          svdag_sg_stream **out_visibility, svdag_sg_fit_stats *out_stats,
                          svdag_error *out_error);
void svdag_sg_stream_destroy(svdag_sg_stream *stream);

typedef enum svdag_sg_semantic {
    SVDAG_SG_SEMANTIC_RADIANCE = 0,   /* `sg`: exitant radiance, RGB */
    SVDAG_SG_SEMANTIC_VISIBILITY = 1, /* `sg-visibility`: environment visibility, mono */
    SVDAG_SG_SEMANTIC_FORCE32 = SVDAG_ENUM_FORCE32
} svdag_sg_semantic;

typedef struct svdag_sg_stream_info {
    svdag_sg_semantic semantic;
    svdag_sg_basis basis;
    uint32_t lobe_count;        /* lobes, or SH degree for SH */
    uint32_t coefficient_count; /* SH: (degree + 1)^2; else lobe_count */
    uint32_t channel_count;     /* 3, or 1 for visibility */
    uint32_t encoding;          /* FREE: lobe encoding; else 0 (half floats) */
    svdag_sg_layout layout;
    uint64_t element_count;
    uint32_t element_bytes; /* stored bytes per element */
    uint32_t depth;         /* grid depth of the voxels */
    float fixed_sharpness;  /* FIXED: the shared sharpness */
    /* VISIBILITY: sharpness of the kernel the environment was pre-convolved
     * with (the E of the environment term: svdag_sg_env_preconvolved). */
    float kernel_sharpness;
} svdag_sg_stream_info;
void svdag_sg_stream_get_info(const svdag_sg_stream *stream, svdag_sg_stream_info *out_info);
/* element_count x element_bytes stored (quantized) bytes. */
const uint8_t *svdag_sg_stream_data(const svdag_sg_stream *stream);
/* FIXED: lobe_count x 3 shared unit axes. */
const float *svdag_sg_stream_fixed_axes(const svdag_sg_stream *stream);

/* Radiance (visibility: r = g = b) of an element toward a unit direction,
 * from the stored bytes. Element out of range: zero. Thread-safe. */
void svdag_sg_stream_eval(const svdag_sg_stream *stream, uint64_t element, const float direction[3],
                          float out_rgb[3]);
/* The same from the fitted values before quantization (measurements). */
void svdag_sg_stream_eval_unquantized(const svdag_sg_stream *stream, uint64_t element,
                                      const float direction[3], float out_rgb[3]);

/* FREE streams: the decoded lobes of an element (lobe_count of them). */
svdag_result svdag_sg_stream_lobes(const svdag_sg_stream *stream, uint64_t element,
                                   svdag_sg_lobe_value *out_lobes, size_t capacity);

/* Element of a voxel (its Morton rank) at `level` of the octree (0 = root,
 * depth = the voxels): in the LOD layout the pre-order index of the node
 * holding voxel `voxel` at that level; in the leaf layout the voxel itself
 * (level ignored). UINT64_MAX when out of range. */
uint64_t svdag_sg_stream_element_of(const svdag_sg_stream *stream, uint64_t voxel, uint32_t level);

/* ------------------------------------------------------------------ */
/* Measurements                                                         */
/* ------------------------------------------------------------------ */
typedef struct svdag_sg_error_stats {
    double relative_rmse; /* percent, solid-angle weighted over the texels
                                        above each voxel's surface */
    double psnr;          /* dB, peak = 99.9th percentile of the data */
    uint64_t samples;
} svdag_sg_error_stats;

/* The stream (leaf elements) against the light field it was fitted to. */
svdag_result svdag_sg_stream_error(const svdag_sg_stream *stream,
                                   const svdag_sg_light_field *light_field, int quantized,
                                   svdag_sg_error_stats *out_stats);

typedef struct svdag_sg_filter_stats {
    uint64_t pairs; /* face-adjacent voxel pairs measured */
    /* Against the mean of the two voxels' light fields, at the midpoint:
     * lobes interpolated parameter-wise (axis lerp + normalize, sharpness
     * and amplitude lerp), and the mean of the two voxels' evaluations. */
    double interpolated_rmse; /* percent of the data RMS */
    double blended_rmse;
    double interpolated_psnr, blended_psnr;
    /* Mean angle (degrees) between lobe k of neighbours, weighted by energy. */
    double mean_axis_angle;
} svdag_sg_filter_stats;

/* Filterability of a FREE stream over the light field's face neighbours. */
svdag_result svdag_sg_stream_filterability(const svdag_sg_stream *stream,
                                           const svdag_sg_light_field *light_field,
                                           svdag_sg_filter_stats *out_stats);

/* ------------------------------------------------------------------ */
/* Side files (`.svsg`): the draft sg streams of spec/sg-draft.md       */
/* ------------------------------------------------------------------ */
typedef struct svdag_sg_file svdag_sg_file;

typedef struct svdag_sg_write_options {
    uint32_t struct_size;    /* sizeof(svdag_sg_write_options) */
    int zstd_level;          /* 0 = 19 */
    uint32_t chunk_elements; /* elements per chunk; 0 = 4096 */
    int no_shuffle;          /* non-zero: zstd over the bytes as stored, no byte planes */
    int raw;                 /* non-zero: chunks stored uncompressed */
} svdag_sg_write_options;

/* Inline, so that struct_size is the size of the caller's header. */
static inline void svdag_sg_write_options_init(svdag_sg_write_options *options) {
    memset(options, 0, sizeof *options);
    options->struct_size = (uint32_t)sizeof *options;
}

/* Writes the streams (1..8, all with the same element count and layout)
 * and the placement of the voxels, atomically. `source` (may be NULL) is a
 * free text such as the mesh and environment names. */
svdag_result svdag_sg_file_write(const char *path, const svdag_sg_stream *const *streams,
                                 uint32_t count, const svdag_sg_light_field_info *placement,
                                 const char *source, const svdag_sg_write_options *options,
                                 uint64_t *out_bytes, svdag_error *out_error);
/* Reads and checks a side file: every size against the bytes present,
 * every chunk decoded. */
svdag_result svdag_sg_file_read(const char *path, svdag_sg_file **out_file, svdag_error *out_error);
svdag_result svdag_sg_file_read_memory(const void *data, size_t size, svdag_sg_file **out_file,
                                       svdag_error *out_error);
void svdag_sg_file_destroy(svdag_sg_file *file);
uint32_t svdag_sg_file_stream_count(const svdag_sg_file *file);
/* The file owns the stream. */
const svdag_sg_stream *svdag_sg_file_stream(const svdag_sg_file *file, uint32_t index);
/* The first stream of a semantic, or NULL. */
const svdag_sg_stream *svdag_sg_file_find(const svdag_sg_file *file, svdag_sg_semantic semantic);
void svdag_sg_file_placement(const svdag_sg_file *file, svdag_sg_light_field_info *out_placement);
const char *svdag_sg_file_source(const svdag_sg_file *file);
/* Bytes the file's streams take (chunk index and payload). */
uint64_t svdag_sg_file_stream_bytes(const svdag_sg_file *file, uint32_t index);

/* ------------------------------------------------------------------ */
/* Reference rendering                                                  */
/* ------------------------------------------------------------------ */
typedef struct svdag_sg_tracer svdag_sg_tracer;

/* The baker's path tracer over the mesh (its materials as the bake options
 * override them; bounces and direct_only are taken from options), for
 * path-traced reference renders. Textures are filtered to
 * texture_footprint (world units; the bake uses the voxel size, so a
 * reference of the baked quantity must too; 0 = the finest level). */
svdag_result svdag_sg_tracer_create(const svdag_mesh_scene *scene, const svdag_sg_env *env,
                                    const svdag_sg_bake_options *options, double texture_footprint,
                                    svdag_sg_tracer **out_tracer, svdag_error *out_error);
void svdag_sg_tracer_destroy(svdag_sg_tracer *tracer);
/* The surface the baker gives a voxel of this centre and size (world). */
svdag_result svdag_sg_tracer_voxel_surface(const svdag_sg_tracer *tracer, const double center[3],
                                           double voxel_size, svdag_sg_surface *out_surface);
/* Radiance leaving the surface toward the unit direction (mirrored below
 * the surface, as in the bake): the diffuse part (the same toward every
 * direction) as the mean of `samples` path estimates, the specular part
 * likewise, both keyed by seed; radiance = diffuse + specular. Thread-safe. */
void svdag_sg_tracer_diffuse(const svdag_sg_tracer *tracer, const svdag_sg_surface *surface,
                             uint32_t samples, uint64_t seed, float out_rgb[3]);
void svdag_sg_tracer_specular(const svdag_sg_tracer *tracer, const svdag_sg_surface *surface,
                              const float direction[3], uint32_t samples, uint64_t seed,
                              float out_rgb[3]);
/* A primary ray against the mesh itself: 1 and the path-traced radiance
 * back along the ray on a hit; 0 and the environment's radiance otherwise. */
int svdag_sg_tracer_trace(const svdag_sg_tracer *tracer, const double origin[3],
                          const double direction[3], uint32_t samples, uint64_t seed,
                          float out_rgb[3]);

/* ------------------------------------------------------------------ */
/* Images                                                               */
/* ------------------------------------------------------------------ */
/* RGBA32F linear (alpha: 1 where a surface was hit) to an OpenEXR file
 * (half floats, ZIP), atomically. */
svdag_result svdag_sg_image_write_exr(const char *path, const float *rgba, uint32_t width,
                                      uint32_t height, svdag_error *out_error);
/* Reads an RGBA EXR into a new buffer (free with svdag_sg_image_free). */
svdag_result svdag_sg_image_read_exr(const char *path, float **out_rgba, uint32_t *out_width,
                                     uint32_t *out_height, svdag_error *out_error);
void svdag_sg_image_free(float *rgba);

typedef struct svdag_sg_image_stats {
    double psnr; /* dB over the covered pixels, peak 1 */
    double rmse;
    uint64_t pixels; /* pixels where both images have alpha > 0 */
} svdag_sg_image_stats;
/* PSNR of b against the reference a after the display transform of
 * svdag_sg_tonemap (same exposure): sRGB-encoded values in [0, 1]. */
void svdag_sg_image_compare(const float *reference, const float *test, uint32_t width,
                            uint32_t height, float exposure, svdag_sg_image_stats *out_stats);
/* Display value of a linear channel: sRGB encoding of min(1, c * exposure). */
float svdag_sg_tonemap(float linear, float exposure);

/* The 32-bit enum promise, checked wherever the header is compiled. */
#if defined(__cplusplus)
#define SVDAG_SG_STATIC_ASSERT_(c, m) static_assert(c, m)
#else
#define SVDAG_SG_STATIC_ASSERT_(c, m) _Static_assert(c, m)
#endif
SVDAG_SG_STATIC_ASSERT_(sizeof(svdag_sg_basis) == 4, "svdag enums are 32 bits");
SVDAG_SG_STATIC_ASSERT_(sizeof(svdag_sg_ordering) == 4, "svdag enums are 32 bits");
SVDAG_SG_STATIC_ASSERT_(sizeof(svdag_sg_layout) == 4, "svdag enums are 32 bits");
SVDAG_SG_STATIC_ASSERT_(sizeof(svdag_sg_semantic) == 4, "svdag enums are 32 bits");
#undef SVDAG_SG_STATIC_ASSERT_

#ifdef __cplusplus
}
#endif
#endif /* SVDAG_SG_PIPELINE_H */
