/*
 * svdag_openvdb.h - converters between .svdag and OpenVDB (.vdb) / NanoVDB
 * (.nvdb) files. Plain C interface over a C++17 implementation (OpenVDB 10),
 * so C programs and the Python bindings can call it.
 *
 * Conventions (as in svdag.h and the other converters):
 *   - every function returns an svdag_result (SVDAG_OK == 0) and, on
 *     failure, fills *out_error when it is not NULL; its message is a
 *     sentence naming the file, the grid, the codec or the type involved.
 *     The codes: SVDAG_ERR_IO (a file cannot be opened, read, written),
 *     SVDAG_ERR_MALFORMED (not a VDB file, damaged), SVDAG_ERR_TRUNCATED,
 *     SVDAG_ERR_NOT_FOUND (no grid of that name or index; the selection holds
 *     no voxels), SVDAG_ERR_INVALID_ARGUMENT (contradictory options; a grid
 *     whose type cannot play the role asked), SVDAG_ERR_UNSUPPORTED_CODEC,
 *     SVDAG_ERR_UNSUPPORTED_FEATURE (a frustum transform, an unknown
 *     NanoVDB version or grid type), SVDAG_ERR_LIMIT_EXCEEDED (above 2^21
 *     voxels per axis, or above max_memory), SVDAG_ERR_OUT_OF_MEMORY, and
 *     libsvdag's own codes when it fails (error->rule then names the rule);
 *   - options structs are growable, as svdag.h's ("Growable structs"):
 *     struct_size first, the caller's sizeof, set by the struct's *_init
 *     function with every other field at its default (zero; "0 = ..."
 *     below says what zero means). A struct_size of 0 (a struct zeroed but
 *     not sized) or below the first published size fails with
 *     SVDAG_ERR_INVALID_ARGUMENT; a larger one (a newer caller's) is
 *     accepted when its unknown trailing bytes are zero, else
 *     SVDAG_ERR_UNSUPPORTED_FEATURE. A NULL options pointer means all
 *     defaults. Enumerations are 32 bits wide (a FORCE32 member);
 *   - objects are released with *_destroy, which accepts NULL;
 *   - no C++ exception leaves any function; the functions are reentrant;
 *     OpenVDB is initialised on first use (thread-safe, idempotent).
 *
 * Untrusted input. NanoVDB files are parsed here: every size is bounded by
 * the file and every node offset checked before use. OpenVDB files are
 * checked here as far as their outer layout goes (header, descriptors, grid
 * byte ranges, against the file size) and then read by OpenVDB itself, so
 * reading a damaged .vdb is only as safe as OpenVDB is: OpenVDB 10 crashes
 * on some damaged files (in its blosc decoding of node values) and can
 * allocate what a damaged size asks for. Programs that read .vdb files from
 * untrusted sources should do so in a separate process with a memory limit,
 * as `svdag convert` does (tools/cmd_convert.c).
 *
 * Nothing is dropped silently: every grid of the file that is not
 * converted, every attribute or value kind that the output cannot hold, is
 * reported through the options' report callback (and counted in the
 * stats), with a sentence saying what was dropped and how to keep it.
 *
 * Coordinates: OpenVDB index coordinates (openvdb::Coord, may be negative)
 * map to svdag grid coordinates by subtracting the origin, which is the
 * minimum of the converted voxels' bounding box (or the origin a file
 * written by svdag_vdb_from_svdag_file records); the origin goes into the
 * file's geometry-info, the grid's affine index-to-world matrix into the
 * metadata key svdag.transform and its voxel size into svdag.voxel_size
 * (spec/svdag-format.md section 5.1), so world positions survive
 * .vdb -> .svdag -> .vdb exactly.
 *
 * Grid selection: a file may hold several grids with the same name. A grid
 * is chosen by name, by index, or both:
 *   - name NULL or "": index counts all grids of the file;
 *   - name given: index counts only the grids of that name (0 = the first).
 * Grid indices are the positions in svdag_vdb_list_grids' list. For .vdb
 * files that list follows OpenVDB's own order (grid names in byte order,
 * grids sharing a name in file order; OpenVDB writes them as "name[1]",
 * "name[2]" and that spelling is accepted as a name too). For .nvdb files it
 * is the file order, every grid of a batch (a record holding several grids)
 * counted.
 */
#ifndef SVDAG_OPENVDB_H
#define SVDAG_OPENVDB_H

#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "svdag.h"

#ifdef __cplusplus
extern "C" {
#endif

/* The converter is a static library; the attribute only matters when it is
 * linked into a shared object that re-exports it. */
#if defined(__GNUC__)
#define SVDAG_VDB_API __attribute__((visibility("default")))
#else
#define SVDAG_VDB_API
#endif

/* ------------------------------------------------------------------ */
/* Capabilities.                                                        */
/* ------------------------------------------------------------------ */
/* Non-zero when NanoVDB input in codec `name` ("none", "zip", "blosc") is
 * supported by this build. */
SVDAG_VDB_API int svdag_vdb_nanovdb_codec_supported(const char *name);
/* OpenVDB library version string, e.g. "10.0.1". */
SVDAG_VDB_API const char *svdag_vdb_openvdb_version(void);

/* ------------------------------------------------------------------ */
/* Listing the grids of a .vdb or .nvdb file.                           */
/* ------------------------------------------------------------------ */
typedef enum svdag_vdb_grid_class {
    SVDAG_VDB_CLASS_UNKNOWN = 0,
    SVDAG_VDB_CLASS_LEVEL_SET = 1,
    SVDAG_VDB_CLASS_FOG_VOLUME = 2,
    SVDAG_VDB_CLASS_STAGGERED = 3,
    SVDAG_VDB_CLASS_OTHER = 4,  /* NanoVDB topology, voxel-volume, tensor... */
    SVDAG_VDB_CLASS_POINTS = 5, /* OpenVDB point data / point index grids,
                                          NanoVDB point classes */
    SVDAG_VDB_CLASS_INDEX = 6,  /* NanoVDB index grids (values are offsets
                                          into an external array) */
    SVDAG_VDB_CLASS_FORCE32 = SVDAG_ENUM_FORCE32
} svdag_vdb_grid_class;

typedef struct svdag_vdb_grid_info {
    uint32_t index;         /* position in the list (see selection)  */
    uint32_t index_in_name; /* position among grids of the same name */
    const char *name;       /* grid name (UTF-8), never NULL; NanoVDB
                                        grids may be unnamed ("")             */
    const char *type;       /* OpenVDB type, e.g. "Tree_float_5_4_3",
                                        "ptdataidx" for points; NanoVDB: its
                                        type name, e.g. "float", "OnIndex"    */
    const char *value_type; /* "float", "bool", "mask", "vec3s", ... */
    svdag_vdb_grid_class grid_class;
    int can_be_color;                 /* a 3-component vector grid             */
    int can_be_scalar;                /* a float or double grid                */
    uint64_t active_voxel_count;      /* tiles expanded; UINT64_MAX when the file
                                        does not say (then found on convert)  */
    int32_t bbox_min[3], bbox_max[3]; /* active voxels, inclusive, index space;
                                        min > max when unknown or empty      */
    int transform_is_linear;          /* 0: frustum or other non-affine map   */
    double voxel_size[3];
    double transform[16]; /* index-to-world, row-major, OpenVDB's
                                        row-vector convention. NanoVDB: the
                                        grid record holds only the voxel size,
                                        so this is diag(voxel size, 1); the
                                        conversion uses the grid's full map */
    const char *codec;    /* NanoVDB: "none", "zip", "blosc";
                                        OpenVDB: its file_compression
                                        metadata or ""                      */
    uint64_t point_count; /* point grids: points, when known; else 0 */
} svdag_vdb_grid_info;

typedef struct svdag_vdb_grid_list svdag_vdb_grid_list;

/* Reads the grid descriptors and metadata (not the voxels) of a .vdb, or the
 * grid headers of a .nvdb (a compressed NanoVDB record is decoded to find
 * the grids of a batch); the format comes from the file's magic bytes. */
SVDAG_VDB_API svdag_result svdag_vdb_list_grids(const char *path, svdag_vdb_grid_list **out_list,
                                                svdag_error *out_error);
SVDAG_VDB_API size_t svdag_vdb_grid_list_count(const svdag_vdb_grid_list *list);
/* Valid until the list is destroyed; NULL when index >= count. */
SVDAG_VDB_API const svdag_vdb_grid_info *svdag_vdb_grid_list_get(const svdag_vdb_grid_list *list,
                                                                 size_t index);
SVDAG_VDB_API void svdag_vdb_grid_list_destroy(svdag_vdb_grid_list *list);

/* ------------------------------------------------------------------ */
/* What a conversion could not keep.                                    */
/* ------------------------------------------------------------------ */
typedef enum svdag_vdb_dropped_kind {
    SVDAG_VDB_DROPPED_GRID = 0,      /* a grid of the file not converted        */
    SVDAG_VDB_DROPPED_VALUES = 1,    /* the values of a converted grid (level-set
                                         distances, integer values, ...)         */
    SVDAG_VDB_DROPPED_ATTRIBUTE = 2, /* a point attribute, an attribute stream or
                                         some of its channels                   */
    SVDAG_VDB_DROPPED_POINTS = 3,    /* point positions inside their voxels     */
    SVDAG_VDB_DROPPED_PARTS = 4,     /* svdag parts merged into one grid        */
    SVDAG_VDB_DROPPED_FORCE32 = SVDAG_ENUM_FORCE32
} svdag_vdb_dropped_kind;

typedef struct svdag_vdb_dropped {
    svdag_vdb_dropped_kind kind;
    const char *name;    /* the grid, attribute or stream ("" if none) */
    const char *message; /* a sentence: what was dropped, how to keep it */
} svdag_vdb_dropped;

/* Called from the converting thread; the strings live until it returns. */
typedef void (*svdag_vdb_report_fn)(void *user, const svdag_vdb_dropped *dropped);

/* Progress: stage is "read", "voxels", "attributes" or one of the builder's
 * stages ("sort", "levels", "attributes", "compress", "write"); done/total
 * count that stage's units. Called from the converting thread. */
typedef void (*svdag_vdb_progress_fn)(void *user, const char *stage, uint64_t done, uint64_t total);

/* ------------------------------------------------------------------ */
/* OpenVDB / NanoVDB -> .svdag                                          */
/* ------------------------------------------------------------------ */
typedef enum svdag_vdb_voxel_mode {
    /* Level sets: the surface voxels; fog volumes: active voxels whose value
     * is above the threshold; every other grid: the active voxels. */
    SVDAG_VDB_VOXELS_AUTO = 0,
    /* Float/double grids (level sets; SVDAG_ERR_INVALID_ARGUMENT for other
     * types): the active voxels with value <= 0 that have a face neighbour
     * with value > 0 (inactive neighbours count with the background's
     * value), i.e. the inner side of the zero crossing: a closed one-voxel
     * shell. */
    SVDAG_VDB_VOXELS_SURFACE = 1,
    /* All active voxels, active tiles expanded to their voxels. */
    SVDAG_VDB_VOXELS_ACTIVE = 2,
    /* Scalar grids: active voxels whose value is above the threshold (the
     * default for fog volumes; any float/double grid). */
    SVDAG_VDB_VOXELS_THRESHOLD = 3,
    SVDAG_VDB_VOXELS_FORCE32 = SVDAG_ENUM_FORCE32
} svdag_vdb_voxel_mode;

typedef enum svdag_vdb_attribute {
    /* A color grid when one is chosen; else a grid's own values when the
     * output can hold them: the density of a fog volume or of any float
     * grid that is not a level set, as a scalar; a Vec3 grid's vectors
     * (colors when it is named like one: Cd, color, rgb...); the averaged
     * Cd of a point data grid's points; and for a file written by
     * svdag_vdb_from_svdag_file the attribute grid it names. Else none. */
    SVDAG_VDB_ATTRIBUTE_AUTO = 0,
    SVDAG_VDB_ATTRIBUTE_NONE = 1,
    SVDAG_VDB_ATTRIBUTE_COLOR = 2, /* needs a color grid (name or by index)  */
    /* The float value of the scalar grid, or of the geometry grid itself
     * when none is chosen. */
    SVDAG_VDB_ATTRIBUTE_SCALAR = 3,
    SVDAG_VDB_ATTRIBUTE_FORCE32 = SVDAG_ENUM_FORCE32
} svdag_vdb_attribute;

typedef enum svdag_vdb_color_format {
    SVDAG_VDB_COLOR_SRGB8 = 0,      /* RGB u8, sRGB-encoded (semantic COLOR_SRGB);
                                        linear input clamped to [0,1]        */
    SVDAG_VDB_COLOR_LINEAR_F32 = 1, /* RGB f32 as stored (COLOR_LINEAR)       */
    SVDAG_VDB_COLOR_FORCE32 = SVDAG_ENUM_FORCE32
} svdag_vdb_color_format;

typedef struct svdag_vdb_to_svdag_options {
    uint32_t struct_size; /* sizeof(svdag_vdb_to_svdag_options) */
    /* The geometry grid. Zeroed (NULL name, index 0, grid_by_index 0): the
     * file's own choice, the geometry grid a file written by
     * svdag_vdb_from_svdag_file names, else the first grid. */
    const char *grid_name; /* see "Grid selection" above            */
    uint32_t grid_index;
    int grid_by_index; /* non-zero: grid_index over all grids, the
                                        name ignored (unnamed NanoVDB grids)  */
    svdag_vdb_voxel_mode voxels;
    double threshold; /* THRESHOLD/fog: value > threshold; 0 = 0 */
    svdag_vdb_attribute attribute;
    const char *color_grid_name; /* a Vec3 grid, looked up at the same index
                                        coordinates when its transform equals
                                        the geometry grid's, else at the voxel
                                        nearest to the world position        */
    uint32_t color_grid_index;   /* among grids named color_grid_name     */
    int color_grid_by_index;     /* non-zero: color_grid_index over all grids */
    svdag_vdb_color_format color_format;
    const char *scalar_grid_name; /* a float/double grid                    */
    uint32_t scalar_grid_index;
    int scalar_grid_by_index; /* non-zero: scalar_grid_index over all grids */
    /* svdag build settings */
    uint32_t depth;                      /* 0 = the smallest (>= 2) that fits     */
    svdag_counter_mode counters;         /* 0 = per node (NONE drops attributes)  */
    svdag_attribute_mode attribute_mode; /* 0 = per voxel, 1 = LOD            */
    /* How the .svdag file is written (codec NONE by default, or ZSTD; the
     * colour codec), sized by svdag.h's rule; NULL: libsvdag's defaults. A
     * pointer and not an embedded struct: svdag_write_options grows with
     * libsvdag, and embedded it would move every field after it, so this
     * struct could not keep its layout across libsvdag versions. */
    const svdag_write_options *write;
    uint32_t thread_count; /* builder threads; 0 = 1                */
    /* Bound on the voxels expanded for the builder, in bytes at about 24 per
     * voxel plus its attribute: a grid whose active voxels (tiles expanded)
     * need more is refused with SVDAG_ERR_LIMIT_EXCEEDED before any voxel
     * is made. 0 = half of the machine's physical memory; UINT64_MAX = no
     * limit. OpenVDB's own reading of a .vdb is not counted (see "Untrusted
     * input"). */
    uint64_t max_memory;
    svdag_vdb_progress_fn progress; /* NULL: none                            */
    void *progress_user;
    svdag_vdb_report_fn report; /* NULL: dropped items are only counted   */
    void *report_user;
} svdag_vdb_to_svdag_options;

/* Inline, so that struct_size is the size of the caller's header. */
static inline void svdag_vdb_to_svdag_options_init(svdag_vdb_to_svdag_options *options) {
    memset(options, 0, sizeof *options);
    options->struct_size = (uint32_t)sizeof *options;
}

/* What a conversion did (may be NULL). */
typedef struct svdag_vdb_convert_stats {
    uint64_t voxel_count;        /* voxels written                        */
    uint64_t active_voxel_count; /* active voxels of the source grid      */
    uint32_t depth;
    int32_t origin[3];
    int has_attribute;      /* 0 none, 1 color, 2 scalar, 3 other    */
    uint32_t grid_count;    /* svdag -> vdb: grids written           */
    uint32_t dropped_count; /* items reported as dropped             */
    uint64_t tile_count;    /* svdag -> vdb: solid subtrees written as
                                        OpenVDB tiles                          */
    double read_seconds;    /* reading the source                    */
    double total_seconds;
} svdag_vdb_convert_stats;

/* .vdb or .nvdb (by magic bytes) -> .svdag, written atomically. Metadata:
 * svdag.generator, svdag.source (file name), svdag.grid_name,
 * svdag.transform, svdag.voxel_size; plus openvdb.grid_class
 * ("level set", "fog volume", ...), openvdb.voxels ("surface", "active",
 * "threshold") and openvdb.attribute_grid (the grid the attribute came
 * from), which svdag_vdb_from_svdag_file uses to name its grids. */
SVDAG_VDB_API svdag_result svdag_vdb_to_svdag(const char *in_path, const char *out_path,
                                              const svdag_vdb_to_svdag_options *options,
                                              svdag_vdb_convert_stats *out_stats,
                                              svdag_error *out_error);

/* The same for a .nvdb file only (SVDAG_ERR_MALFORMED for anything else).
 * ZIP and BLOSC grids are decoded when svdag_vdb_nanovdb_codec_supported
 * says so, otherwise SVDAG_ERR_UNSUPPORTED_CODEC names the codec. NanoVDB
 * 32.3 to 32.9 files read, segmented or raw grid buffers; index grids
 * (Index, OnIndex, ...) and other types without values this converter can
 * store convert as topology (the active voxels). */
SVDAG_VDB_API svdag_result svdag_vdb_nanovdb_to_svdag(const char *in_path, const char *out_path,
                                                      const svdag_vdb_to_svdag_options *options,
                                                      svdag_vdb_convert_stats *out_stats,
                                                      svdag_error *out_error);

/* ------------------------------------------------------------------ */
/* .svdag -> OpenVDB                                                    */
/* ------------------------------------------------------------------ */
typedef enum svdag_vdb_topology_grid {
    SVDAG_VDB_TOPOLOGY_BOOL = 0, /* BoolGrid, value true (pyopenvdb reads it) */
    SVDAG_VDB_TOPOLOGY_MASK = 1, /* MaskGrid (smaller; not in pyopenvdb 10)  */
    SVDAG_VDB_TOPOLOGY_FORCE32 = SVDAG_ENUM_FORCE32
} svdag_vdb_topology_grid;

typedef enum svdag_vdb_compression {
    SVDAG_VDB_COMPRESSION_DEFAULT = 0, /* OpenVDB's default (blosc + active mask) */
    SVDAG_VDB_COMPRESSION_NONE = 1,
    SVDAG_VDB_COMPRESSION_ZIP = 2,
    SVDAG_VDB_COMPRESSION_BLOSC = 3,
    SVDAG_VDB_COMPRESSION_FORCE32 = SVDAG_ENUM_FORCE32
} svdag_vdb_compression;

typedef struct svdag_vdb_from_svdag_options {
    uint32_t struct_size;  /* sizeof(svdag_vdb_from_svdag_options) */
    const char *grid_name; /* NULL: svdag.grid_name, else "voxels"  */
    svdag_vdb_topology_grid topology;
    /* Attribute grids, written unless no_attributes: colors as a Vec3SGrid
     * (8-bit sRGB decoded to linear [0,1] floats), 1-channel streams as a
     * FloatGrid, named openvdb.attribute_grid, else "Cd" / "<name>_value";
     * other channel counts as Vec3SGrids of three channels each and
     * FloatGrids for the rest ("<name>_c0_2", "<name>_c3"...). */
    int no_attributes;
    /* Coarser levels: additionally one topology grid per level of detail
     * (topology only),
     * "<name>_lod1" (voxels twice as large) .. "<name>_lod<lod_levels>";
     * their transforms scale the source's so world positions agree.
     * 0 = none; UINT32_MAX = all levels down to the root. */
    uint32_t lod_levels;
    svdag_vdb_compression compression;
    /* Bound on the OpenVDB trees built, in bytes, estimated from the DAG
     * before any is built (solid subtrees become tiles, which cost a few
     * dozen bytes each, leaves about 100 bytes, attribute leaves their
     * values): above it, SVDAG_ERR_LIMIT_EXCEEDED with the estimate.
     * 0 = half of the machine's physical memory; UINT64_MAX = no limit. */
    uint64_t max_memory;
    svdag_vdb_progress_fn progress;
    void *progress_user;
    svdag_vdb_report_fn report;
    void *report_user;
} svdag_vdb_from_svdag_options;

/* Inline, so that struct_size is the size of the caller's header. */
static inline void svdag_vdb_from_svdag_options_init(svdag_vdb_from_svdag_options *options) {
    memset(options, 0, sizeof *options);
    options->struct_size = (uint32_t)sizeof *options;
}

/* .svdag -> .vdb, written atomically (temporary file, then rename). All
 * parts go into the one grid (they share the origin and transform; a file
 * of several parts reports them merged). Subtrees that are full become
 * OpenVDB tiles, so a file of a few KB holding 2^63 voxels costs what its
 * tiles cost, not its voxels (and is refused by max_memory when even that
 * is too much). When the attribute grid takes the topology grid's name (a
 * fog volume's "density" comes back as a FloatGrid "density"), the
 * topology grid is named "<name>_voxels". The grids carry metadata
 * ("svdag_role", "svdag_origin", "svdag_depth", "svdag_semantic") with which
 * svdag_vdb_to_svdag converts the file back to the same voxels,
 * attribute and placement by default. */
SVDAG_VDB_API svdag_result svdag_vdb_from_svdag_file(const char *in_path, const char *out_path,
                                                     const svdag_vdb_from_svdag_options *options,
                                                     svdag_vdb_convert_stats *out_stats,
                                                     svdag_error *out_error);

/* The same from an open, complete reader (e.g. one the caller holds). */
SVDAG_VDB_API svdag_result svdag_vdb_from_reader(const svdag_reader *reader, const char *out_path,
                                                 const svdag_vdb_from_svdag_options *options,
                                                 svdag_vdb_convert_stats *out_stats,
                                                 svdag_error *out_error);

/* The 32-bit enum promise, checked wherever the header is compiled. */
#if defined(__cplusplus)
#define SVDAG_VDB_STATIC_ASSERT_(c, m) static_assert(c, m)
#else
#define SVDAG_VDB_STATIC_ASSERT_(c, m) _Static_assert(c, m)
#endif
SVDAG_VDB_STATIC_ASSERT_(sizeof(svdag_vdb_grid_class) == 4, "svdag enums are 32 bits");
SVDAG_VDB_STATIC_ASSERT_(sizeof(svdag_vdb_dropped_kind) == 4, "svdag enums are 32 bits");
SVDAG_VDB_STATIC_ASSERT_(sizeof(svdag_vdb_voxel_mode) == 4, "svdag enums are 32 bits");
SVDAG_VDB_STATIC_ASSERT_(sizeof(svdag_vdb_attribute) == 4, "svdag enums are 32 bits");
SVDAG_VDB_STATIC_ASSERT_(sizeof(svdag_vdb_color_format) == 4, "svdag enums are 32 bits");
SVDAG_VDB_STATIC_ASSERT_(sizeof(svdag_vdb_topology_grid) == 4, "svdag enums are 32 bits");
SVDAG_VDB_STATIC_ASSERT_(sizeof(svdag_vdb_compression) == 4, "svdag enums are 32 bits");
#undef SVDAG_VDB_STATIC_ASSERT_

#ifdef __cplusplus
}
#endif
#endif /* SVDAG_OPENVDB_H */
