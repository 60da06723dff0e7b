/*
 * svdag_openvdb.h - converters between .svdag and OpenVDB (.vdb) / NanoVDB
 * (.nvdb) files. Plain C interface over a C++17 implementation (OpenVDB 10),
 * so C programs and the Python bindings can call it.
 *
 * Conventions (as in svdag.h):
 *   - every function returns an svdag_vdb_result (SVDAG_VDB_OK == 0) and, on
 *     failure, fills *out_error when it is not NULL;
 *   - options structs are valid when zero-initialised (zero means "default");
 *     a NULL options pointer means all defaults;
 *   - the functions are reentrant; OpenVDB is initialised on first use
 *     (openvdb::initialize is thread-safe and idempotent).
 *
 * Coordinates: OpenVDB index coordinates (openvdb::Coord, may be negative)
 * map to svdag grid coordinates by subtracting the origin, which is the
 * minimum of the converted voxels' bounding box; the origin goes into the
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
 * is the file order.
 */
#ifndef SVDAG_OPENVDB_H
#define SVDAG_OPENVDB_H

#include <stddef.h>
#include <stdint.h>

#include "svdag.h"

#ifdef __cplusplus
extern "C" {
#endif

/* The converter is a static library; the attribute only matters when it is
 * linked into a shared object that re-exports it. */
#if defined(__GNUC__)
#  define SVDAG_VDB_API __attribute__((visibility("default")))
#else
#  define SVDAG_VDB_API
#endif

/* ------------------------------------------------------------------ */
/* Results. Values are stable and never reused.                         */
/* ------------------------------------------------------------------ */
typedef enum svdag_vdb_result {
    SVDAG_VDB_OK = 0,
    SVDAG_VDB_ERR_INVALID_ARGUMENT = 1, /* NULL path, contradictory options      */
    SVDAG_VDB_ERR_IO = 2,               /* a file cannot be opened/read/written  */
    SVDAG_VDB_ERR_NOT_VDB = 3,          /* input is not an OpenVDB/NanoVDB file  */
    SVDAG_VDB_ERR_CORRUPT = 4,          /* truncated or damaged .vdb/.nvdb       */
    SVDAG_VDB_ERR_GRID_NOT_FOUND = 5,   /* no grid of that name / index too big  */
    SVDAG_VDB_ERR_GRID_TYPE = 6,        /* the grid's type cannot play the role
                                           asked (color grid not Vec3, scalar
                                           grid not float, surface of a non-SDF) */
    SVDAG_VDB_ERR_UNSUPPORTED_CODEC = 7, /* NanoVDB codec not built in (message
                                           names it)                             */
    SVDAG_VDB_ERR_UNSUPPORTED = 8,      /* e.g. a non-linear (frustum) transform,
                                           an unknown NanoVDB version            */
    SVDAG_VDB_ERR_TOO_LARGE = 9,        /* extent above 2^21 voxels per axis     */
    SVDAG_VDB_ERR_EMPTY = 10,           /* the selection holds no voxels         */
    SVDAG_VDB_ERR_SVDAG = 11,           /* libsvdag failed: see error.svdag      */
    SVDAG_VDB_ERR_OUT_OF_MEMORY = 12,
    SVDAG_VDB_ERR_INTERNAL = 13,        /* an unexpected OpenVDB exception       */
    SVDAG_VDB_RESULT_COUNT_
} svdag_vdb_result;

/* Short stable English name of a result, e.g. "grid not found". */
SVDAG_VDB_API const char *svdag_vdb_result_string(svdag_vdb_result result);

/* Filled on failure. svdag is the libsvdag error when result is
 * SVDAG_VDB_ERR_SVDAG (svdag.result != SVDAG_OK), otherwise svdag.result is
 * SVDAG_OK. message is a complete sentence for a human, naming the grid,
 * the codec or the type involved. */
typedef struct svdag_vdb_error {
    svdag_vdb_result result;
    svdag_error svdag;
    char message[512];
} svdag_vdb_error;

/* Exit code of the `svdag` tool for a result (tools/EXIT_CODES.md):
 * I/O 2; not a VDB, corrupt 3; grid not found, grid type, empty, too large,
 * out of memory, internal 4; unsupported codec/feature 5; invalid argument
 * 1; SVDAG_VDB_ERR_SVDAG: the mapping of the libsvdag result. */
SVDAG_VDB_API int svdag_vdb_exit_code(svdag_vdb_result result, svdag_result svdag_code);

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
    SVDAG_VDB_CLASS_OTHER = 4          /* NanoVDB point/topology/index classes */
} svdag_vdb_grid_class;

typedef struct svdag_vdb_grid_info {
    uint32_t index;                  /* position in the list (see selection)  */
    uint32_t index_in_name;          /* position among grids of the same name */
    const char *name;                /* grid name (UTF-8), never NULL         */
    const char *type;                /* OpenVDB type, e.g. "Tree_float_5_4_3",
                                        "ptdataidx" for points; NanoVDB: its
                                        type name, e.g. "float", "Vec3f"      */
    const char *value_type;          /* "float", "bool", "mask", "vec3s", ... */
    svdag_vdb_grid_class grid_class;
    int can_be_color;                /* a 3-component vector grid             */
    int can_be_scalar;               /* a float or double grid                */
    uint64_t active_voxel_count;     /* tiles expanded; UINT64_MAX when the file
                                        does not say (then found on convert)  */
    int32_t bbox_min[3], bbox_max[3]; /* active voxels, inclusive, index space;
                                        min > max when unknown or empty      */
    int transform_is_linear;         /* 0: frustum or other non-affine map   */
    double voxel_size[3];
    double transform[16];            /* index-to-world, row-major, OpenVDB's
                                        row-vector convention. NanoVDB: the
                                        grid record holds only the voxel size,
                                        so this is diag(voxel size, 1); the
                                        conversion uses the grid's full map */
    const char *codec;               /* NanoVDB: "none", "zip", "blosc";
                                        OpenVDB: its file_compression
                                        metadata or ""                      */
} svdag_vdb_grid_info;

typedef struct svdag_vdb_grid_list svdag_vdb_grid_list;

/* Reads the grid descriptors and metadata (not the voxels) of a .vdb, or the
 * grid headers of a .nvdb; the format comes from the file's magic bytes. */
SVDAG_VDB_API svdag_vdb_result svdag_vdb_list_grids(const char *path,
                                                    svdag_vdb_grid_list **out_list,
                                                    svdag_vdb_error *out_error);
SVDAG_VDB_API size_t svdag_vdb_grid_list_count(const svdag_vdb_grid_list *list);
/* Valid until the list is freed; NULL when index >= count. */
SVDAG_VDB_API const svdag_vdb_grid_info *svdag_vdb_grid_list_get(const svdag_vdb_grid_list *list,
                                                                 size_t index);
SVDAG_VDB_API void svdag_vdb_grid_list_free(svdag_vdb_grid_list *list);

/* ------------------------------------------------------------------ */
/* OpenVDB / NanoVDB -> .svdag                                          */
/* ------------------------------------------------------------------ */
typedef enum svdag_vdb_voxel_mode {
    /* Level sets: the surface voxels; fog volumes: active voxels whose value
     * is above the threshold; every other grid: the active voxels. */
    SVDAG_VDB_VOXELS_AUTO = 0,
    /* Float/double grids (level sets; SVDAG_VDB_ERR_GRID_TYPE for other
     * types): the active voxels with value <= 0 that have a face neighbour
     * with value > 0 (inactive neighbours count with the background's
     * value), i.e. the inner side of the zero crossing: a closed one-voxel
     * shell. */
    SVDAG_VDB_VOXELS_SURFACE = 1,
    /* All active voxels, active tiles expanded to their voxels. */
    SVDAG_VDB_VOXELS_ACTIVE = 2,
    /* Scalar grids: active voxels whose value is above the threshold (the
     * default for fog volumes; any float/double grid). */
    SVDAG_VDB_VOXELS_THRESHOLD = 3
} svdag_vdb_voxel_mode;

typedef enum svdag_vdb_attribute {
    /* A color grid when color_grid_name is set; else for fog volumes the
     * geometry grid's own values (density) as a scalar; else none. */
    SVDAG_VDB_ATTRIBUTE_AUTO = 0,
    SVDAG_VDB_ATTRIBUTE_NONE = 1,
    SVDAG_VDB_ATTRIBUTE_COLOR = 2,   /* needs color_grid_name                   */
    /* The float value of scalar_grid_name, or of the geometry grid itself
     * when that is NULL. */
    SVDAG_VDB_ATTRIBUTE_SCALAR = 3
} svdag_vdb_attribute;

typedef enum svdag_vdb_color_format {
    SVDAG_VDB_COLOR_SRGB8 = 0,       /* RGB u8, sRGB-encoded (semantic COLOR_SRGB);
                                        linear input clamped to [0,1]        */
    SVDAG_VDB_COLOR_LINEAR_F32 = 1   /* RGB f32 as stored (COLOR_LINEAR)       */
} svdag_vdb_color_format;

/* Progress: stage is "read", "voxels", "attributes" or one of the builder's
 * stages ("sort", "levels", "attributes", "compress", "write"); done/total
 * count that stage's units. Called from the converting thread. */
typedef void (*svdag_vdb_progress_fn)(void *user, const char *stage, uint64_t done,
                                      uint64_t total);

typedef struct svdag_vdb_to_svdag_options {
    const char *grid_name;           /* NULL/"": by grid_index over all grids */
    uint32_t grid_index;             /* see "Grid selection" above            */
    svdag_vdb_voxel_mode voxels;
    double threshold;                /* THRESHOLD/fog: value > threshold; 0 = 0 */
    svdag_vdb_attribute attribute;
    const char *color_grid_name;     /* a Vec3 grid, looked up at the same index
                                        coordinates when its transform equals
                                        the geometry grid's, else at the voxel
                                        nearest to the world position        */
    uint32_t color_grid_index;       /* among grids named color_grid_name     */
    svdag_vdb_color_format color_format;
    const char *scalar_grid_name;    /* a float/double grid                    */
    uint32_t scalar_grid_index;
    /* svdag build settings */
    uint32_t depth;                  /* 0 = the smallest (>= 2) that fits     */
    svdag_counter_mode counters;     /* 0 = per node (NONE drops attributes)  */
    svdag_attribute_mode attribute_mode; /* 0 = per voxel, 1 = LOD            */
    svdag_write_options write;       /* codec NONE (default) or ZSTD          */
    uint32_t thread_count;           /* builder threads; 0 = 1                */
    svdag_vdb_progress_fn progress;  /* NULL: none                            */
    void *progress_user;
} svdag_vdb_to_svdag_options;

/* What a conversion did (may be NULL). */
typedef struct svdag_vdb_convert_stats {
    uint64_t voxel_count;            /* voxels written                        */
    uint64_t active_voxel_count;     /* active voxels of the source grid      */
    uint32_t depth;
    int32_t origin[3];
    int has_attribute;               /* 0 none, 1 color, 2 scalar             */
    uint32_t grid_count;             /* svdag -> vdb: grids written           */
    double read_seconds;             /* reading the source                    */
    double total_seconds;
} svdag_vdb_convert_stats;

/* .vdb or .nvdb (by magic bytes) -> .svdag, written atomically. Metadata:
 * svdag.generator, svdag.source (file name), svdag.grid_name,
 * svdag.transform, svdag.voxel_size; plus openvdb.grid_class
 * ("level set", "fog volume", ...), openvdb.voxels ("surface", "active",
 * "threshold") and openvdb.attribute_grid (the grid the attribute came
 * from), which svdag_svdag_to_vdb uses to name its grids. */
SVDAG_VDB_API svdag_vdb_result svdag_vdb_to_svdag(const char *in_path, const char *out_path,
                                                  const svdag_vdb_to_svdag_options *options,
                                                  svdag_vdb_convert_stats *out_stats,
                                                  svdag_vdb_error *out_error);

/* The same for a .nvdb file only (SVDAG_VDB_ERR_NOT_VDB for anything else).
 * ZIP and BLOSC grids are decoded when svdag_vdb_nanovdb_codec_supported
 * says so, otherwise SVDAG_VDB_ERR_UNSUPPORTED_CODEC names the codec. */
SVDAG_VDB_API svdag_vdb_result svdag_nvdb_to_svdag(const char *in_path, const char *out_path,
                                                   const svdag_vdb_to_svdag_options *options,
                                                   svdag_vdb_convert_stats *out_stats,
                                                   svdag_vdb_error *out_error);

/* ------------------------------------------------------------------ */
/* .svdag -> OpenVDB                                                    */
/* ------------------------------------------------------------------ */
typedef enum svdag_vdb_topology_grid {
    SVDAG_VDB_TOPOLOGY_BOOL = 0,     /* BoolGrid, value true (pyopenvdb reads it) */
    SVDAG_VDB_TOPOLOGY_MASK = 1      /* MaskGrid (smaller; not in pyopenvdb 10)  */
} svdag_vdb_topology_grid;

typedef enum svdag_vdb_compression {
    SVDAG_VDB_COMPRESSION_DEFAULT = 0, /* OpenVDB's default (blosc + active mask) */
    SVDAG_VDB_COMPRESSION_NONE = 1,
    SVDAG_VDB_COMPRESSION_ZIP = 2,
    SVDAG_VDB_COMPRESSION_BLOSC = 3
} svdag_vdb_compression;

typedef struct svdag_svdag_to_vdb_options {
    const char *grid_name;           /* NULL: svdag.grid_name, else "voxels"  */
    svdag_vdb_topology_grid topology;
    /* Attribute grid, written unless no_attributes: colors as a Vec3SGrid
     * (8-bit sRGB decoded to linear [0,1] floats), 1-channel streams as a
     * FloatGrid, named openvdb.attribute_grid, else "Cd" / "<name>_value". */
    int no_attributes;
    /* Coarser levels: additionally one topology grid per level of detail
     * (topology only),
     * "<name>_lod1" (voxels twice as large) .. "<name>_lod<lod_levels>";
     * their transforms scale the source's so world positions agree.
     * 0 = none; UINT32_MAX = all levels down to the root. */
    uint32_t lod_levels;
    svdag_vdb_compression compression;
    svdag_vdb_progress_fn progress;
    void *progress_user;
} svdag_svdag_to_vdb_options;

/* .svdag -> .vdb, written atomically (temporary file, then rename). All
 * parts go into the one grid (they share the origin and transform). When
 * the attribute grid takes the topology grid's name (a fog volume's
 * "density" comes back as a FloatGrid "density"), the topology grid is
 * named "<name>_voxels". */
SVDAG_VDB_API svdag_vdb_result svdag_svdag_to_vdb(const char *in_path, const char *out_path,
                                                  const svdag_svdag_to_vdb_options *options,
                                                  svdag_vdb_convert_stats *out_stats,
                                                  svdag_vdb_error *out_error);

/* The same from an open, complete reader (e.g. one the caller holds). */
SVDAG_VDB_API svdag_vdb_result svdag_reader_to_vdb(const svdag_reader *reader,
                                                   const char *out_path,
                                                   const svdag_svdag_to_vdb_options *options,
                                                   svdag_vdb_convert_stats *out_stats,
                                                   svdag_vdb_error *out_error);

#ifdef __cplusplus
}
#endif
#endif /* SVDAG_OPENVDB_H */
