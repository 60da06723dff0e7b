/*
 * svdag.h - the public interface of libsvdag, the reference SDK for the
 * .svdag sparse voxel DAG container (spec/svdag-format.md).
 *
 * This header is the manual. Conventions:
 *   - every function returns an svdag_result (SVDAG_OK == 0) unless it is a
 *     pure accessor; outputs come last and are named out_*;
 *   - handles are opaque; every *_destroy / *_close accepts NULL;
 *   - in-memory counts are size_t, anything stored on disk is fixed width;
 *   - a reader is immutable after open as far as its caller can tell:
 *     concurrent queries from many threads are safe (sections decoded on
 *     first use are decoded once, under a lock). svdag_reader_append
 *     (streaming) needs exclusive access;
 *   - truth values are int (0 / non-zero), except the per-point answers of
 *     svdag_reader_contains and svdag_reader_contains_batch, which are
 *     uint8_t 0/1 so that one point and a batch give the same type.
 *
 * ABI. Two tiers:
 *   - the STABLE tier is everything declared without SVDAG_EXPERIMENTAL.
 *     Within one major version (SOVERSION) its functions keep their
 *     signatures and its structs only grow at the end; the test suite
 *     compares the built library against a recorded baseline
 *     (libsvdag/abi/, `ctest -R abi`);
 *   - the EXPERIMENTAL tier (direct traversal, brick helpers, filtered
 *     sampling, colour re-encoding, the query index and accessors, coded geometry expanded
 *     into DAG levels) is declared only when SVDAG_EXPERIMENTAL is defined before
 *     this header is included. Its symbols are exported, but they may change
 *     or go in any release; new API lands there first and moves to the
 *     stable tier once it has settled.
 *
 * Growable structs. Every options struct (inputs) and every info struct
 * (outputs) starts with `uint32_t struct_size`, which the caller sets to
 * sizeof the struct as its own header declares it; the other fields
 * zeroed mean the documented defaults:
 *
 *     svdag_read_options options = {.struct_size = sizeof options};   (C)
 *     svdag_read_options options{}; options.struct_size = sizeof options; (C++)
 *
 * so that a program built against this header keeps working with a later
 * library whose structs have grown: the library reads and writes only the
 * first struct_size bytes. A struct_size of 0 (a struct zeroed but not
 * sized) or below the 1.0 size fails with SVDAG_ERR_INVALID_ARGUMENT; a
 * larger one than this library knows is accepted when the unknown trailing
 * bytes of an options struct are zero (else SVDAG_ERR_UNSUPPORTED_FEATURE:
 * an option this library cannot honour), and an info struct gets those
 * bytes zeroed. Options pointers may be NULL wherever an options struct is
 * taken: NULL means every default. The structs without struct_size
 * (svdag_allocator, svdag_attribute_format, svdag_error, svdag_node_ref)
 * are frozen value types: they never change.
 *
 * Versions. SVDAG_VERSION_* is the version of this library (SOVERSION =
 * major). The file format has its own version, SVDAG_FORMAT_VERSION_*: the
 * library writes format 1.0 and reads every minor version of format 1
 * (svdag_info.format_version_* gives a file's). The two move independently.
 *
 * Coordinates are voxel coordinates inside a part's grid, 0 <= x,y,z < 2^d
 * where d is the part's depth (svdag_part_info.depth). Morton codes
 * interleave x into bit 3k, y into bit 3k+1, z into bit 3k+2.
 *
 * Migration from the pre-1.0 header (what changed for callers):
 *
 *   before                                  now
 *   --------------------------------------  ---------------------------------------------
 *   zeroed options / info structs           .struct_size = sizeof first (see above)
 *   svdag_builder_finish(b)                 svdag_builder_build(b)
 *   svdag_reader_finish(r, &e)              svdag_reader_end_of_input(r, &e)
 *   svdag_reader_decode_attributes(...)     svdag_reader_attribute_range(...)
 *   svdag_builder_write_memory(b, o, &d, &n)  ... (b, o, &d, &n, &error)
 *   svdag_reader_contains(..., int *found)  ... (..., uint8_t *found)
 *   n = svdag_reader_metadata_count(r)      svdag_reader_metadata_count(r, &n) (a result)
 *   svdag_read_options.limits.max_X         svdag_read_options.max_X (svdag_read_limits gone)
 *   builder_options.color (a struct)        builder_options.color (a pointer, NULL = raw)
 *   reencode_options.color (a struct)       reencode_options.color (a pointer)
 *   svdag_build_stats.nodes_per_level[l]    svdag_builder_level(b, l, &level).node_count
 *   svdag_info.version_major/minor          svdag_info.format_version_major/minor
 *   SVDAG_VERSION_MAJOR/MINOR (format)      SVDAG_FORMAT_VERSION_MAJOR/MINOR;
 *                                           SVDAG_VERSION_* is now the library's
 *   SVDAG_RESULT_COUNT_ (an enumerator)     SVDAG_RESULT_COUNT (a macro of this header)
 *   traversal, brick helpers, re-encode     #define SVDAG_EXPERIMENTAL first
 *   svdag_reader_validate: first problem    svdag_validate_memory/_file: every problem
 *   attribute streams decoded at open       decoded on first use (decode_optional_at_open)
 *   no bound on decoded/file size ratio     max_expansion (default 1024, floor 64 MiB)
 */
#ifndef SVDAG_H
#define SVDAG_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#if defined(_WIN32) && defined(SVDAG_SHARED)
#ifdef SVDAG_BUILDING
#define SVDAG_API __declspec(dllexport)
#else
#define SVDAG_API __declspec(dllimport)
#endif
#elif defined(__GNUC__)
#define SVDAG_API __attribute__((visibility("default")))
#else
#define SVDAG_API
#endif

/* Enumerations are 32 bits wide whatever the compiler's enum rules: each
 * has a FORCE32 member (never a valid value) and a static assertion below. */
#define SVDAG_ENUM_FORCE32 0x7FFFFFFF

/* ------------------------------------------------------------------ */
/* Versions.                                                            */
/* ------------------------------------------------------------------ */
/* The library. */
#define SVDAG_VERSION_MAJOR 1
#define SVDAG_VERSION_MINOR 0
#define SVDAG_VERSION_PATCH 0
/* MAJOR * 10000 + MINOR * 100 + PATCH, e.g. 10000 for 1.0.0. */
#define SVDAG_VERSION_NUMBER                                                                       \
    (SVDAG_VERSION_MAJOR * 10000 + SVDAG_VERSION_MINOR * 100 + SVDAG_VERSION_PATCH)
/* The library this program runs with (compare with SVDAG_VERSION_NUMBER,
 * the one it was compiled against). */
SVDAG_API uint32_t svdag_version_number(void);
/* The same as a string, e.g. "1.0.0". */
SVDAG_API const char *svdag_version_string(void);

/* The file format: files written carry FORMAT_VERSION_MAJOR.MINOR; files of
 * major FORMAT_VERSION_MAJOR and any minor version are read. */
#define SVDAG_FORMAT_VERSION_MAJOR 1
#define SVDAG_FORMAT_VERSION_MINOR 0
/* MAJOR * 100 + MINOR of the format this library writes, e.g. 100. */
SVDAG_API uint32_t svdag_format_version_number(void);

/* ------------------------------------------------------------------ */
/* Results. The numeric values are stable and never reused.            */
/* ------------------------------------------------------------------ */
typedef enum svdag_result {
    SVDAG_OK = 0,
    SVDAG_ERR_INVALID_ARGUMENT = 1,    /* caller passed something unusable      */
    SVDAG_ERR_OUT_OF_MEMORY = 2,       /* the allocator returned NULL           */
    SVDAG_ERR_IO = 3,                  /* open/read/write/rename failed, or the
                                        path is not a regular file           */
    SVDAG_ERR_NOT_SVDAG = 4,           /* identifier does not match             */
    SVDAG_ERR_TRANSFER_DAMAGE = 5,     /* identifier mangled by text transfer   */
    SVDAG_ERR_UNSUPPORTED_VERSION = 6, /* unknown major version               */
    SVDAG_ERR_UNSUPPORTED_FEATURE = 7, /* required feature bit not understood,
                                          or an option this library lacks    */
    SVDAG_ERR_UNKNOWN_REQUIRED_SECTION = 8,
    SVDAG_ERR_TRUNCATED = 9,         /* the data ends before the file does   */
    SVDAG_ERR_CHECKSUM = 10,         /* header, directory or section checksum */
    SVDAG_ERR_OUT_OF_BOUNDS = 11,    /* offset/length outside its container  */
    SVDAG_ERR_LIMIT_EXCEEDED = 12,   /* a size is above a caller/spec limit  */
    SVDAG_ERR_MALFORMED = 13,        /* structure violates the spec          */
    SVDAG_ERR_BAD_POINTER = 14,      /* child pointer not to a node start    */
    SVDAG_ERR_EMPTY_NODE = 15,       /* zero child mask or zero leaf mask    */
    SVDAG_ERR_COUNTER_MISMATCH = 16, /* counters disagree with the subtrees  */
    SVDAG_ERR_CODEC = 17,            /* a compressed section failed to decode */
    SVDAG_ERR_UNSUPPORTED_CODEC = 18,
    SVDAG_ERR_NOT_AVAILABLE = 19, /* streaming: that depth has not arrived */
    SVDAG_ERR_NOT_FOUND = 20,     /* no voxel / no such section or key     */
    SVDAG_ERR_METADATA = 21,      /* metadata section malformed           */
    SVDAG_ERR_NO_ATTRIBUTES = 22, /* file has no counters / attribute data */
    SVDAG_RESULT_FORCE32 = SVDAG_ENUM_FORCE32
} svdag_result;
/* One more than the largest result this header names. A later library may
 * return larger values; svdag_result_string names them "unknown result". */
#define SVDAG_RESULT_COUNT 23

/* Short stable English description of a result, e.g. "checksum mismatch". */
SVDAG_API const char *svdag_result_string(svdag_result r);

/* Filled on failure by every function that takes one (result equals the
 * returned value; on success the content is unspecified). rule is the spec rule id
 * ("GEOM-020") or "" when the failure is not a format violation; offset is
 * the absolute byte offset in the file of the offending item, or
 * UINT64_MAX when it has none. A frozen value type. */
typedef struct svdag_error {
    svdag_result result;
    char rule[16];
    uint64_t offset;
    char message[256];
} svdag_error;

/* ------------------------------------------------------------------ */
/* Growable structs: the one implementation of the rule.               */
/* ------------------------------------------------------------------ */
/* The rule of "Growable structs" (top of this header) for options
 * structs, inline so that libsvdag, the converters, the GPU runner and any
 * library built the same way on this header apply the same one:
 *
 *     my_options o;  // the callee's own layout of the caller's struct
 *     svdag_result r = svdag_options_copy_in(user, sizeof o, sizeof o, &o);
 *
 * (first_size becomes SVDAG_SIZE_THROUGH(my_options, last_1_0_field)
 * once my_options has grown past its first published layout.)
 *
 * Copies the caller's options `user` (a struct whose first field is
 * uint32_t struct_size) into `out`, known_size bytes of the callee's
 * layout: the fields the caller's (older) struct lacks are zeroed, which
 * means their defaults, and out's struct_size is set to known_size.
 * user NULL: all of *out zeroed but struct_size, i.e. every default.
 * SVDAG_ERR_INVALID_ARGUMENT when user->struct_size < first_size (0: a
 * struct zeroed but not sized; first_size is the size of the first
 * published layout, SVDAG_SIZE_THROUGH its last field once it has grown);
 * SVDAG_ERR_UNSUPPORTED_FEATURE when the caller's struct is larger than
 * known_size and any byte past known_size is non-zero (a newer caller set
 * an option this library cannot honour; zero bytes are its defaults and
 * are accepted). *out is all defaults on failure. */
static inline svdag_result svdag_options_copy_in(const void *user, size_t first_size,
                                                 size_t known_size, void *out) {
    /* Byte loops, so that this header needs no <string.h> (the structs are
     * small); struct_size is read and written as the uint32_t it is. */
    unsigned char *to = (unsigned char *)out;
    const unsigned char *from = (const unsigned char *)user;
    size_t i, size;
    for (i = 0; i < known_size; i++) to[i] = 0;
    *(uint32_t *)out = (uint32_t)known_size;
    if (!user) return SVDAG_OK;
    size = *(const uint32_t *)user;
    if (size < first_size) return SVDAG_ERR_INVALID_ARGUMENT;
    for (i = known_size; i < size; i++)
        if (from[i]) return SVDAG_ERR_UNSUPPORTED_FEATURE;
    for (i = sizeof(uint32_t); i < known_size && i < size; i++) to[i] = from[i];
    return SVDAG_OK;
}

/* The bytes of a struct up to and including `field`: the first published
 * size of a struct that has grown since (its 1.0 layout's last field). */
#define SVDAG_SIZE_THROUGH(type, field) (offsetof(type, field) + sizeof(((type *)0)->field))
/* Whether the caller's struct `ptr` (struct_size first) is large enough to
 * hold `field`: for code that reads a caller's struct in place. */
#define SVDAG_OPTIONS_HAS_FIELD(ptr, type, field)                                                  \
    ((size_t)(ptr)->struct_size >= SVDAG_SIZE_THROUGH(type, field))

/* ------------------------------------------------------------------ */
/* Memory.                                                             */
/* ------------------------------------------------------------------ */
/* All library allocations go through this. A zeroed allocator means
 * malloc/realloc/free. free receives the size that was allocated. realloc
 * is optional (NULL: the library allocates, copies and frees); growing the
 * builder's input arrays uses it, and a realloc that can remap pages
 * (glibc's does for large blocks) avoids copying them. A frozen value type. */
typedef struct svdag_allocator {
    void *(*alloc)(void *user, size_t size);
    void (*free)(void *user, void *ptr, size_t size);
    void *user;
    void *(*realloc)(void *user, void *ptr, size_t old_size, size_t new_size);
} svdag_allocator;

/* Frees a buffer returned by the library (svdag_builder_write_memory). A NULL
 * allocator means the default one. */
SVDAG_API void svdag_buffer_free(const svdag_allocator *allocator, void *data, size_t size);

/* ------------------------------------------------------------------ */
/* Enumerations stored in files. Each has a name function returning a  */
/* short lower-case token ("per-node"), or "unknown" for other values.  */
/* ------------------------------------------------------------------ */
/* Values are the file's counter_mode field, so zero (the default of an
 * options struct) is per-node counters. */
typedef enum svdag_counter_mode {
    SVDAG_COUNTERS_PER_NODE = 0,    /* 24-bit subtree count in node headers */
    SVDAG_COUNTERS_PER_POINTER = 1, /* a prefix count next to every pointer */
    SVDAG_COUNTERS_NONE = 2,        /* geometry only, no attribute indexing */
    SVDAG_COUNTERS_FORCE32 = SVDAG_ENUM_FORCE32
} svdag_counter_mode;
/* "per-node", "per-pointer", "none". */
SVDAG_API const char *svdag_counter_mode_name(svdag_counter_mode mode);

typedef enum svdag_attribute_mode {
    SVDAG_ATTRIBUTES_LEAF = 0, /* one attribute per voxel, Morton order */
    SVDAG_ATTRIBUTES_LOD = 1,  /* one per octree node, depth-first pre-order */
    SVDAG_ATTRIBUTES_FORCE32 = SVDAG_ENUM_FORCE32
} svdag_attribute_mode;
/* "leaf", "lod". */
SVDAG_API const char *svdag_attribute_mode_name(svdag_attribute_mode mode);

typedef enum svdag_channel_type {
    SVDAG_CHANNEL_U8 = 0,
    SVDAG_CHANNEL_U16 = 1,
    SVDAG_CHANNEL_F32 = 2,
    SVDAG_CHANNEL_FORCE32 = SVDAG_ENUM_FORCE32
} svdag_channel_type;
/* "u8", "u16", "f32". */
SVDAG_API const char *svdag_channel_type_name(svdag_channel_type type);

typedef enum svdag_semantic {
    SVDAG_SEMANTIC_GENERIC = 0,
    SVDAG_SEMANTIC_COLOR_SRGB = 1, /* 3 or 4 channels, sRGB-encoded */
    SVDAG_SEMANTIC_COLOR_LINEAR = 2,
    SVDAG_SEMANTIC_NORMAL = 3,
    SVDAG_SEMANTIC_SCALAR = 4,
    SVDAG_SEMANTIC_FORCE32 = SVDAG_ENUM_FORCE32
} svdag_semantic;
/* "generic", "color-srgb", "color-linear", "normal", "scalar". */
SVDAG_API const char *svdag_semantic_name(svdag_semantic semantic);

/* Section codec (the directory's codec field). */
typedef enum svdag_codec {
    SVDAG_CODEC_NONE = 0,
    SVDAG_CODEC_ZSTD = 1,
    SVDAG_CODEC_FORCE32 = SVDAG_ENUM_FORCE32
} svdag_codec;
/* "none", "zstd". */
SVDAG_API const char *svdag_codec_name(svdag_codec codec);

/* Block colour codecs of attribute streams (spec 9.2-9.5). RAW is the plain
 * attribute-raw section; the others are lossy block codecs for u8 channels
 * (legacy-ib and fixed-ia: exactly 3, RGB). */
typedef enum svdag_color_codec {
    SVDAG_COLOR_RAW = 0,       /* section 0x0020: elements as they are      */
    SVDAG_COLOR_LEGACY_IB = 1, /* section 0x0030: paper IB macro blocks,
                                       0-4 bits per weight, bit-exact published */
    SVDAG_COLOR_FIXED_IA = 2,  /* section 0x0031: paper IA, fixed bits per weight */
    SVDAG_COLOR_NATIVE = 3,    /* section 0x0032: this project's own profile */
    SVDAG_COLOR_FORCE32 = SVDAG_ENUM_FORCE32
} svdag_color_codec;
/* "raw", "legacy-ib", "fixed-ia", "native". */
SVDAG_API const char *svdag_color_codec_name(svdag_color_codec codec);

/* What the encoder's error bound measures. Colours are normalized to
 * [0, 1] per channel (value / 255) and compared by Euclidean distance over
 * all channels (so the largest possible error of RGB is sqrt(3)). */
typedef enum svdag_color_metric {
    SVDAG_METRIC_MAX_RGB = 0, /* every element's distance <= max_error (the
                                       published encoders' metric) */
    SVDAG_METRIC_RMS_RGB = 1, /* per block, the root mean square distance
                                       <= max_error (fewer, longer blocks) */
    SVDAG_METRIC_FORCE32 = SVDAG_ENUM_FORCE32
} svdag_color_metric;
/* "max", "rms". */
SVDAG_API const char *svdag_color_metric_name(svdag_color_metric metric);

/* What the colour encoder achieved for one attribute stream, measured on
 * the decoded colours (the bytes every conforming decoder produces). An
 * encoder never stores a stream much larger than its raw form: where its
 * format cannot reach the bound within that size (legacy-ib and fixed-ia,
 * whose colours are RGB565 lines or 10-12-10 singles), it keeps the size
 * and misses the bound, and says so here (spec [CSTR-006]). */
typedef struct svdag_color_report {
    uint32_t struct_size; /* set by the caller, in every element of the
                                       array (svdag_color_encode_options.report) */
    int encoded;          /* 1 when this call colour-coded the stream */
    svdag_color_codec codec;
    uint32_t reserved;
    uint64_t element_count;
    uint64_t stored_bytes; /* stream section and chunk index as encoded,
                                       before any section zstd */
    uint64_t raw_bytes;    /* the same elements as a raw section */
    double bound;          /* the bound worked against: max_error, or the
                                       one a target rate found */
    double max_error;      /* largest distance of one element (the unit of
                                       svdag_color_metric) */
    double rms_error;      /* root mean square distance over all elements */
    /* Elements above the bound (max metric), or in blocks whose RMS is above
     * it (rms metric); 0 when the bound was met. */
    uint64_t over_bound;
} svdag_color_report;

/* How an attribute stream is colour-coded when written. Zeroed but sized:
 * raw. */
typedef struct svdag_color_encode_options {
    uint32_t struct_size;
    svdag_color_codec codec;   /* 0 = raw */
    svdag_color_metric metric; /* 0 = max per-element distance */
    uint32_t bits_per_weight;  /* fixed-ia: 1..8, 0 = 2; ignored by the others */
    double max_error;          /* bound in the metric's unit, e.g. 0.05; 0 = as
                                       exact as the codec can be */
    /* > 0: ignore max_error and pick the smallest bound whose stream stays
     * at or below this many bits per element (bisection on the bound: about
     * 15 encodes). */
    double target_bits_per_element;
    /* > 0: store the stream as independent chunks of about this many
     * elements (rounded up to whole 2^14-element macro blocks) with a chunk
     * index section, for range requests and streaming. 0 = one chunk. */
    uint64_t chunk_elements;
    int chunk_zstd_level;  /* chunked: > 0 compresses each chunk with zstd
                                       at this level (kept raw when not smaller) */
    uint32_t thread_count; /* 0 = the builder's (1 outside a builder); the
                                       output is the same for any count */
    /* Optional output: report[s], for every stream s < report_count, is
     * filled when stream s is colour-coded (svdag_builder_write_*: stream
     * 0; svdag_reencode_*: each re-encoded stream) and zeroed otherwise
     * (struct_size kept). The caller sets struct_size in every element to
     * sizeof(svdag_color_report), the size the elements are apart
     * (SVDAG_ERR_INVALID_ARGUMENT otherwise). The array must live until
     * the call that fills it returns: a builder keeps the pointer from
     * svdag_builder_create to svdag_builder_write_*. */
    svdag_color_report *report;
    uint32_t report_count;
} svdag_color_encode_options;

/* ------------------------------------------------------------------ */
/* Builder: voxels in, a DAG out.                                       */
/* ------------------------------------------------------------------ */
typedef struct svdag_builder svdag_builder;

/* Layout of the optional per-voxel attribute given to the builder. A frozen
 * value type. */
typedef struct svdag_attribute_format {
    uint32_t channel_count; /* 0 = no attributes, else 1..16 */
    svdag_channel_type channel_type;
    svdag_semantic semantic;
} svdag_attribute_format;

typedef struct svdag_builder_options {
    uint32_t struct_size;
    uint32_t depth; /* grid is 2^depth per axis; 2..21; 0 = 10 */
    svdag_allocator allocator;
    svdag_counter_mode counters; /* 0 = per node */
    /* LOD mode stores an attribute for every octree node: the mean of the
     * voxel attributes below it, per channel, rounded to nearest. Colors
     * with semantic COLOR_SRGB (8-bit) are averaged in linear light. */
    svdag_attribute_mode attribute_mode;
    svdag_attribute_format attribute; /* zeroed: geometry only */
    uint32_t thread_count;            /* 0 = 1; more than 16 counts as 16. The output
                                        is the same for any thread count. */
    /* Optional progress report for long builds and writes, called from the
     * building thread between steps: stage is "sort", "levels",
     * "attributes", "compress" or "write"; done/total count that stage's
     * units (parts, sections, bytes). Return nothing; keep it cheap. */
    void (*progress)(void *user, const char *stage, uint64_t done, uint64_t total);
    void *progress_user;
    /* Colour coding of the attribute stream; NULL: raw. Copied by
     * svdag_builder_create. A codec other than raw needs a format it
     * supports (legacy-ib, fixed-ia: 3 x u8), else svdag_builder_create
     * fails with SVDAG_ERR_INVALID_ARGUMENT. */
    const svdag_color_encode_options *color;
} svdag_builder_options;

/* options: NULL = every default (depth 10, geometry only). Fails with
 * SVDAG_ERR_INVALID_ARGUMENT for values outside the documented ranges and
 * for what the file format could not store (see svdag_builder_set_metadata
 * and svdag_builder_add_part for the limits checked there). */
SVDAG_API svdag_result svdag_builder_create(const svdag_builder_options *options,
                                            svdag_builder **out_builder);
SVDAG_API void svdag_builder_destroy(svdag_builder *builder);

/* Adds a part of depth part_depth (<= the builder depth); its root is stored
 * at level (depth - part_depth) so all parts share the leaf level. Part 0
 * exists implicitly with the full depth if no part was added before the
 * first svdag_builder_add_voxels. Returns the part index. A file holds at
 * most 65536 parts (what every reader accepts by default): the part after
 * that fails with SVDAG_ERR_LIMIT_EXCEEDED. */
SVDAG_API svdag_result svdag_builder_add_part(svdag_builder *builder, uint32_t part_depth,
                                              uint32_t *out_part);

/* Adds count voxels to a part. xyz holds 3*count coordinates (x,y,z,x,y,z..);
 * any order, duplicates allowed: a voxel added twice keeps the attribute of
 * the last addition. attributes holds count elements of the builder's
 * attribute format, tightly packed, or NULL when the format has none.
 * Coordinates outside the part's grid fail with SVDAG_ERR_INVALID_ARGUMENT. */
SVDAG_API svdag_result svdag_builder_add_voxels(svdag_builder *builder, uint32_t part,
                                                const uint32_t *xyz, const void *attributes,
                                                size_t count);

/* Reserves room for count more voxels in a part, so that adding them in
 * batches does not grow (and copy) the input arrays repeatedly. Optional. */
SVDAG_API svdag_result svdag_builder_reserve(svdag_builder *builder, uint32_t part, size_t count);

/* Metadata entry. Setting a key again replaces it. Key and value must be
 * valid UTF-8 (strict: no overlong forms, no surrogates), the key 1..1024
 * bytes, the value at most 2^24 bytes, and a key in the reserved `svdag.`
 * namespace must be one the spec defines with a value of its syntax (spec
 * 5): otherwise SVDAG_ERR_METADATA (LIMIT_EXCEEDED for the lengths), so the
 * builder never writes metadata a reader rejects. */
SVDAG_API svdag_result svdag_builder_set_metadata(svdag_builder *builder, const char *key,
                                                  const char *value);

/* Index-space coordinate of grid voxel (0,0,0), stored in the file so that
 * sources with negative coordinates (.vox scenes, OpenVDB grids) keep their
 * positions: index = grid coordinate + origin. Default 0,0,0. */
SVDAG_API svdag_result svdag_builder_set_origin(svdag_builder *builder, int32_t x, int32_t y,
                                                int32_t z);

/* Sorts, deduplicates and builds the DAG from the voxels added so far.
 * The write functions call it if it was not called before; afterwards no
 * voxels can be added. */
SVDAG_API svdag_result svdag_builder_build(svdag_builder *builder);

/* Totals of a built DAG (svdag_builder_build). */
typedef struct svdag_build_stats {
    uint32_t struct_size;
    uint32_t depth;
    uint64_t voxel_count; /* unique voxels, all parts */
    uint64_t input_count; /* voxels given, duplicates included */
    uint64_t attribute_count;
    uint64_t dag_bytes;              /* node and leaf words of all levels */
    uint64_t counter_overflow_count; /* overflow table entries, all levels */
    uint64_t tree_nodes;             /* nodes of the equivalent octree */
    uint32_t level_count;            /* depth - 1 level sections (svdag_builder_level) */
    uint32_t part_count;
} svdag_build_stats;

SVDAG_API svdag_result svdag_builder_stats(const svdag_builder *builder,
                                           svdag_build_stats *out_stats);

typedef struct svdag_level_info svdag_level_info;
/* One level of a built DAG (0 = the root level, level_count - 1 = the leaf
 * level), as svdag_reader_level reports it for the written file. */
SVDAG_API svdag_result svdag_builder_level(const svdag_builder *builder, uint32_t level,
                                           svdag_level_info *out_level);

/* How a file stores the geometry. */
typedef enum svdag_geometry_form {
    /* The DAG's level sections (spec 7): random access straight from the
     * file or a mapping of it, uploadable to a GPU as they are. */
    SVDAG_GEOMETRY_DAG = 0,
    /* The transport form (spec 7.5): the octree coded level by level with
     * context-adaptive binary arithmetic coding, no counters; about 0.6-0.7x
     * the size of xz -9 over delta-coded Morton codes on voxelized surfaces.
     * Readers rebuild the DAG (and its counters) on open, which takes time
     * and memory for the tree's last levels; a stream prefix gives no
     * levels until the last coded level has arrived. Needs a reader that
     * implements required-feature bit 5. */
    SVDAG_GEOMETRY_TRANSPORT = 1,
    SVDAG_GEOMETRY_FORCE32 = SVDAG_ENUM_FORCE32
} svdag_geometry_form;
/* "dag", "transport". */
SVDAG_API const char *svdag_geometry_form_name(svdag_geometry_form form);

typedef struct svdag_write_options {
    uint32_t struct_size;
    svdag_codec codec;            /* codec for level and attribute sections; 0 = none */
    int zstd_level;               /* 0 = 19 */
    svdag_geometry_form geometry; /* 0 = DAG levels (SVDAG_GEOMETRY_DAG) */
} svdag_write_options;

/* Writes atomically: a temporary file in the same folder, then rename. On
 * failure the previous file at path, if any, is untouched. The file gets
 * mode 0666 as modified by the process umask, read without changing it
 * (safe while other threads create files). options: NULL = uncompressed. */
SVDAG_API svdag_result svdag_builder_write_file(svdag_builder *builder,
                                                const svdag_write_options *options,
                                                const char *path, svdag_error *out_error);
/* Writes to a buffer allocated with the builder's allocator; release it
 * with svdag_buffer_free. options: NULL = uncompressed. */
SVDAG_API svdag_result svdag_builder_write_memory(svdag_builder *builder,
                                                  const svdag_write_options *options,
                                                  void **out_data, size_t *out_size,
                                                  svdag_error *out_error);

/* ------------------------------------------------------------------ */
/* Reader.                                                              */
/* ------------------------------------------------------------------ */
typedef struct svdag_reader svdag_reader;

/* Read options and the limits that bound what a hostile file can make a
 * reader do. Zeroed but sized: every default below, which is safe for
 * files from anywhere: opening a file of S bytes holds at most
 *     min(max_total_memory, max(64 MiB, max_expansion * S))
 * decoded bytes (the whole budget, section copies and decompressions
 * included), plus the file itself for svdag_reader_open_file and the small
 * working memory spec section 10 states. */
typedef struct svdag_read_options {
    uint32_t struct_size;
    /* Non-zero: skip section checksums (structure is still validated). */
    int skip_checksums;
    svdag_allocator allocator;
    uint64_t max_file_size;        /* 0 = 1 TiB */
    uint64_t max_decoded_section;  /* 0 = 16 GiB; bound on any one section */
    uint64_t max_total_memory;     /* 0 = 64 GiB; all decoded bytes held */
    uint32_t max_depth;            /* 0 = 21 */
    uint32_t max_sections;         /* 0 = 4096 */
    uint32_t max_parts;            /* 0 = 65536 */
    uint32_t max_metadata_entries; /* 0 = 65536 */
    /* Decoded bytes held per byte of file (received so far, for a prefix
     * reader), with a floor of 64 MiB: a decompression bomb fails with
     * SVDAG_ERR_LIMIT_EXCEEDED [LIM-001] before it is decoded. 0 = 1024;
     * UINT32_MAX = no ratio bound (max_total_memory alone). Real files stay
     * far below 1024 unless a large attribute stream is constant. */
    uint32_t max_expansion;
    /* Non-zero: decode and check the attribute streams (and their chunk
     * indexes) during open, so that open fails on any problem in them.
     * Zero (default): their checksums are verified at open and each stream
     * is decoded and checked on first use (spec 12.4): the call that first
     * needs it (svdag_reader_attribute*) returns its error, and so does
     * every later one; svdag_reader_validate decodes them all. The
     * metadata is always checked at open. */
    int decode_optional_at_open;
} svdag_read_options;

/* Opens and fully validates a complete file held in memory. The memory must
 * outlive the reader and must not change while it lives (it is not copied
 * unless a section is compressed). options: NULL = defaults. */
SVDAG_API svdag_result svdag_reader_open_memory(const void *data, size_t size,
                                                const svdag_read_options *options,
                                                svdag_reader **out_reader, svdag_error *out_error);
/* Reads the file section by section into memory the reader owns, so that
 * nothing done to the file afterwards (truncation, rewriting in place,
 * deletion) affects the reader. Compressed sections are decompressed as
 * they are read and their stored bytes are not kept: the reader holds the
 * decoded sections only, and opening peaks within a few percent of that
 * (attribute streams are held as stored until first use, which holds the
 * stored and the decoded bytes of that section for the time it takes to
 * decode it). Anything but a regular file (a FIFO, a device, a directory)
 * fails at once with SVDAG_ERR_IO instead of blocking. options: NULL =
 * defaults. This is the open to use for files the program does not own. */
SVDAG_API svdag_result svdag_reader_open_file(const char *path, const svdag_read_options *options,
                                              svdag_reader **out_reader, svdag_error *out_error);
/* Maps the file read-only (zero-copy for uncompressed sections); the
 * mapping lives as long as the reader. CONTRACT: the file must not be
 * truncated or rewritten in place while the reader lives, by this process
 * or another; replacing it by rename (as svdag_builder_write_file does) is
 * safe. A change in place can make a later query read changed bytes or
 * fault (SIGBUS), which no library check can prevent: use
 * svdag_reader_open_file for files others may modify. */
SVDAG_API svdag_result svdag_reader_open_mmap(const char *path, const svdag_read_options *options,
                                              svdag_reader **out_reader, svdag_error *out_error);

/* Streaming: a reader that starts with no bytes and is fed the file from its
 * start in pieces with svdag_reader_append (the bytes are copied). Each
 * section is validated as soon as it is complete; queries work down to
 * svdag_reader_available_levels. Once every byte has arrived the reader is
 * equivalent to one from svdag_reader_open_memory. A truncated file is never
 * accepted as complete. options: NULL = defaults. */
SVDAG_API svdag_result svdag_reader_open_prefix(const svdag_read_options *options,
                                                svdag_reader **out_reader);
/* A failed append leaves the reader failed: every later append returns the
 * same error. Bytes past the declared file size fail it too (and it is no
 * longer complete). */
SVDAG_API svdag_result svdag_reader_append(svdag_reader *reader, const void *bytes, size_t size,
                                           svdag_error *out_error);

/* Call when the input has ended: SVDAG_OK if the whole file arrived and
 * validated, SVDAG_ERR_TRUNCATED if it stopped short, or the error that
 * failed the reader earlier. */
SVDAG_API svdag_result svdag_reader_end_of_input(const svdag_reader *reader,
                                                 svdag_error *out_error);

/* Number of geometry levels (from the root) fully available, 0..level_count.
 * Queries at a level L need L < available levels; voxel queries need all. */
SVDAG_API uint32_t svdag_reader_available_levels(const svdag_reader *reader);
/* Non-zero once the whole file has arrived and validated. */
SVDAG_API int svdag_reader_is_complete(const svdag_reader *reader);

SVDAG_API void svdag_reader_close(svdag_reader *reader);

typedef struct svdag_info {
    uint32_t struct_size;
    uint16_t format_version_major; /* the file's format version */
    uint16_t format_version_minor;
    uint64_t file_size;
    uint32_t depth;       /* grid 2^depth per axis */
    uint32_t level_count; /* geometry level sections: depth - 1 */
    svdag_counter_mode counters;
    svdag_attribute_mode attribute_mode;
    uint64_t voxel_count; /* all parts */
    uint64_t attribute_count;
    int32_t origin[3]; /* index-space coordinate of grid voxel (0,0,0) */
    uint32_t part_count;
    uint32_t section_count;
    uint32_t attribute_stream_count;
    uint64_t required_features;
    uint64_t memory_used; /* decoded bytes the reader holds now */
} svdag_info;

SVDAG_API svdag_result svdag_reader_info(const svdag_reader *reader, svdag_info *out_info);

typedef struct svdag_section_info {
    uint32_t struct_size;
    uint32_t type;
    uint32_t flags; /* bit 0: required */
    uint32_t codec; /* svdag_codec, or an unknown value */
    uint64_t offset;
    uint64_t stored_length;
    uint64_t decoded_length;
    uint64_t checksum;
    uint32_t param;        /* level index, stream index, ... */
    uint32_t decoded;      /* non-zero once its bytes are decoded and checked */
    const char *type_name; /* "geometry-level", or "unknown" */
} svdag_section_info;

SVDAG_API svdag_result svdag_reader_section(const svdag_reader *reader, uint32_t index,
                                            svdag_section_info *out_section);

struct svdag_level_info {
    uint32_t struct_size;
    uint32_t reserved;
    uint64_t node_count;     /* nodes, or leaves on the leaf level */
    uint64_t word_count;     /* 32-bit words of nodes (leaf level: 2 per leaf);
                                        the DAG itself, without section framing */
    uint64_t overflow_count; /* counter overflow entries (16 bytes each) */
    uint64_t bytes;          /* decoded section size: 16-byte level header,
                                        words, padding and overflow table */
};

SVDAG_API svdag_result svdag_reader_level(const svdag_reader *reader, uint32_t level,
                                          svdag_level_info *out_level);

typedef struct svdag_part_info {
    uint32_t struct_size;
    uint32_t root_level; /* level of the root node */
    uint32_t depth;      /* part grid 2^depth; = file depth - root_level */
    uint32_t root;       /* word offset (leaf index at the leaf level) */
    uint64_t voxel_count;
    uint64_t attribute_base; /* first attribute index of the part */
    uint64_t attribute_count;
} svdag_part_info;

SVDAG_API svdag_result svdag_reader_part(const svdag_reader *reader, uint32_t part,
                                         svdag_part_info *out_part);

typedef struct svdag_attribute_stream_info {
    uint32_t struct_size;
    uint32_t stream; /* index to pass to svdag_reader_attribute */
    uint32_t channel_count;
    svdag_channel_type channel_type;
    svdag_semantic semantic;
    uint32_t element_size; /* bytes per element (decoded) */
    uint64_t element_count;
    /* element_count * element_size bytes for raw streams; NULL for coded
     * ones (decode them with svdag_reader_attribute*). */
    const void *data;
    svdag_color_codec color_codec; /* how the stream is stored */
    /* Coded streams whose codec this build lacks (native without the native
     * codec): element_count is known but decoding returns
     * SVDAG_ERR_UNSUPPORTED_CODEC. A stream whose optional section has a
     * section codec this build does not know is listed too, with
     * decodable 0 and channel_count, element_size 0 (its header is
     * unread). */
    int decodable;
    uint64_t stored_bytes; /* bytes in the file: its section(s), chunk index included */
    uint64_t chunk_count;  /* coded streams: chunks (1 when not chunked); raw: 0 */
} svdag_attribute_stream_info;

/* Decodes and checks the stream on first use (svdag_read_options). */
SVDAG_API svdag_result svdag_reader_attribute_stream(const svdag_reader *reader, uint32_t stream,
                                                     svdag_attribute_stream_info *out_stream);

/* Decodes and checks a stream if that has not happened yet, and says how
 * it went, with the detail the other attribute calls cannot return: the
 * rule and offset of the problem that makes the stream unusable (the same
 * on every call), SVDAG_OK for a usable stream, SVDAG_ERR_NOT_AVAILABLE
 * for one a streaming reader has not received yet, and
 * SVDAG_ERR_UNSUPPORTED_CODEC for one it holds but cannot decode (a codec
 * this build lacks, or a section codec of the stream or of its chunk
 * index that it does not know [DIR-004]: rule "DIR-004"), in a prefix as
 * in a complete file. */
SVDAG_API svdag_result svdag_reader_check_stream(const svdag_reader *reader, uint32_t stream,
                                                 svdag_error *out_error);

/* Metadata: entries in key order, checked at open. */
SVDAG_API svdag_result svdag_reader_metadata_count(const svdag_reader *reader, uint32_t *out_count);
SVDAG_API svdag_result svdag_reader_metadata_entry(const svdag_reader *reader, uint32_t index,
                                                   const char **out_key, size_t *out_key_length,
                                                   const char **out_value,
                                                   size_t *out_value_length);
/* Looks a key up; SVDAG_ERR_NOT_FOUND when absent. Values are not
 * NUL-terminated in the file: use out_length. */
SVDAG_API svdag_result svdag_reader_metadata_get(const svdag_reader *reader, const char *key,
                                                 const char **out_value, size_t *out_length);

/* ---- queries (thread-safe) ---------------------------------------- */

/* *out_found = 1 when the voxel is set, else 0. Needs all levels. */
SVDAG_API svdag_result svdag_reader_contains(const svdag_reader *reader, uint32_t part, uint32_t x,
                                             uint32_t y, uint32_t z, uint8_t *out_found);

/* Attribute index of a voxel (leaf mode: its rank in Morton order within
 * the file's attribute array; LOD mode: its pre-order index). An empty
 * voxel gives SVDAG_ERR_NOT_FOUND. */
SVDAG_API svdag_result svdag_reader_attribute_index(const svdag_reader *reader, uint32_t part,
                                                    uint32_t x, uint32_t y, uint32_t z,
                                                    uint64_t *out_index);

/* The node at level (0 = the part's root, part depth = voxel) that contains
 * the voxel (x,y,z). A frozen value type (also the node handle of the
 * experimental traversal API). */
typedef struct svdag_node_ref {
    uint32_t level;           /* level relative to the part root */
    uint32_t file_level;      /* level section it lives in (leaf level for
                                        the last two levels) */
    uint64_t offset;          /* word offset / leaf index in file_level */
    uint32_t child_mask;      /* 8 bits; for a voxel 1 */
    uint64_t attribute_index; /* LOD: the node's own index; leaf mode: the
                                        first voxel of the subtree */
    uint64_t attribute_count; /* attributes in the subtree (incl. itself) */
} svdag_node_ref;

SVDAG_API svdag_result svdag_reader_node_at(const svdag_reader *reader, uint32_t part, uint32_t x,
                                            uint32_t y, uint32_t z, uint32_t level,
                                            svdag_node_ref *out_node);

/* Attribute element `index` of a stream copied into out (size bytes, at
 * least the element size). Coded streams are decoded transparently (the
 * same bytes every conforming decoder produces, spec 9). */
SVDAG_API svdag_result svdag_reader_attribute(const svdag_reader *reader, uint32_t stream,
                                              uint64_t index, void *out, size_t size);

/* Elements at count indices into out (count * element_size bytes, packed;
 * out_size is checked). Any order is correct; non-decreasing indices (e.g.
 * from svdag_reader_attribute_index_batch on Morton-sorted points) take the
 * fast path: each lookup first tries the block of the previous index and
 * the one after it. An index >= element_count fails with
 * SVDAG_ERR_OUT_OF_BOUNDS before anything is written. Thread-safe. */
SVDAG_API svdag_result svdag_reader_attribute_batch(const svdag_reader *reader, uint32_t stream,
                                                    const uint64_t *indices, size_t count,
                                                    void *out, size_t out_size);

/* The consecutive elements [first, first + count) into out (count *
 * element_size bytes): the whole stream with first = 0, count =
 * element_count. */
SVDAG_API svdag_result svdag_reader_attribute_range(const svdag_reader *reader, uint32_t stream,
                                                    uint64_t first, uint64_t count, void *out,
                                                    size_t out_size);

/* Batched queries over count points (xyz as in the builder). They are much
 * faster on Morton-sorted input: each query restarts from the deepest node
 * it shares with the previous one. out_found: 0/1 bytes; out_index:
 * UINT64_MAX for empty voxels. */
SVDAG_API svdag_result svdag_reader_contains_batch(const svdag_reader *reader, uint32_t part,
                                                   const uint32_t *xyz, size_t count,
                                                   uint8_t *out_found);
SVDAG_API svdag_result svdag_reader_attribute_index_batch(const svdag_reader *reader, uint32_t part,
                                                          const uint32_t *xyz, size_t count,
                                                          uint64_t *out_index);

/* Enumerates the voxels of a part in Morton order. The callback gets
 * batches (xyz: 3*count coordinates, index: attribute indices or NULL when
 * the file has no counters) and returns non-zero to stop early. */
typedef int (*svdag_voxel_callback)(void *user, const uint32_t *xyz, const uint64_t *index,
                                    size_t count);
SVDAG_API svdag_result svdag_reader_foreach_voxel(const svdag_reader *reader, uint32_t part,
                                                  svdag_voxel_callback callback, void *user);

/* Re-runs every check of open (checksums where the stored bytes are still
 * held, pointers, counters) on an open reader, decodes and checks the
 * attribute streams not used yet, and reports the first failure; for tools
 * that open with skip_checksums and validate later. */
SVDAG_API svdag_result svdag_reader_validate(const svdag_reader *reader, svdag_error *out_error);

/* ------------------------------------------------------------------ */
/* Validation reports: every problem of a file, not only the first.     */
/* ------------------------------------------------------------------ */
typedef enum svdag_severity {
    SVDAG_SEVERITY_ERROR = 0,   /* breaks a MUST rule: readers reject the file */
    SVDAG_SEVERITY_WARNING = 1, /* valid, but a SHOULD rule is not met or a value
                                        is ignored (readers accept the file) */
    SVDAG_SEVERITY_INFO = 2,    /* a remark: something skipped, or not checked
                                        because what it depends on is broken */
    SVDAG_SEVERITY_FORCE32 = SVDAG_ENUM_FORCE32
} svdag_severity;
/* "error", "warning", "info". */
SVDAG_API const char *svdag_severity_name(svdag_severity severity);

/* One finding, filled by the library and valid during the callback only.
 * struct_size is set by the library: fields at or past it are absent (a
 * later library may add fields at the end). */
typedef struct svdag_issue {
    uint32_t struct_size;
    svdag_severity severity;
    svdag_result result; /* the error class (errors); for warnings and
                                        remarks the class the problem resembles */
    uint32_t section;    /* directory index, or UINT32_MAX */
    uint64_t offset;     /* absolute file offset, or UINT64_MAX */
    char rule[16];       /* spec rule id, or "" */
    char message[256];
} svdag_issue;

/* Called for each finding in file order; return non-zero to stop. */
typedef int (*svdag_issue_callback)(void *user, const svdag_issue *issue);

typedef struct svdag_validation_summary {
    uint32_t struct_size;
    uint32_t error_count;
    uint32_t warning_count;
    uint32_t info_count;
    svdag_result first_error; /* SVDAG_OK when error_count is 0 */
    uint32_t reserved;
} svdag_validation_summary;

/* Checks a whole file against the specification and reports every problem
 * it can find through callback (may be NULL) and out_summary (may be NULL):
 * the header and directory entry by entry, every section on its own (a
 * section that fails is reported once, at its first problem, and what
 * depends on it is reported as not checked), counters and part totals,
 * plus warnings for what readers accept but should not be there
 * (duplicate or unreachable nodes, metadata values readers ignore, unknown
 * optional sections and codecs). options (limits, allocator; NULL =
 * defaults) apply as in open; attribute streams are always decoded.
 * Returns SVDAG_OK when there is no error, else the class of the first
 * error (SVDAG_ERR_IO when the file cannot be read; SVDAG_ERR_OUT_OF_MEMORY
 * ends validation early). */
SVDAG_API svdag_result svdag_validate_memory(const void *data, size_t size,
                                             const svdag_read_options *options,
                                             svdag_issue_callback callback, void *user,
                                             svdag_validation_summary *out_summary);
/* The same for a file, read as svdag_reader_open_file reads it. */
SVDAG_API svdag_result svdag_validate_file(const char *path, const svdag_read_options *options,
                                           svdag_issue_callback callback, void *user,
                                           svdag_validation_summary *out_summary);

/* Helpers. */
SVDAG_API uint64_t svdag_morton_encode(uint32_t x, uint32_t y, uint32_t z);
SVDAG_API void svdag_morton_decode(uint64_t code, uint32_t *out_x, uint32_t *out_y,
                                   uint32_t *out_z);

#ifdef SVDAG_EXPERIMENTAL
/* ================================================================== */
/* EXPERIMENTAL tier: may change in any release (see the top).         */
/* ================================================================== */

/* ---- re-encoding colour streams ------------------------------------ */
typedef struct svdag_reencode_options {
    uint32_t struct_size;
    /* Non-zero: sections copied unchanged keep their codec; a re-encoded
     * stream section is additionally zstd-compressed (level zstd_level,
     * 0 = 19) when it is not chunked and that makes it smaller. */
    int zstd;
    int zstd_level;
    uint32_t reserved;
    svdag_allocator allocator; /* for the output buffer and temporaries */
    /* The new coding; NULL = raw. */
    const svdag_color_encode_options *color;
    /* Which streams to re-encode: bit s for stream s; 0 = every stream the
     * codec accepts (legacy-ib, fixed-ia: 3 x u8 colour or generic). The
     * others, the geometry, the metadata and unknown optional sections are
     * copied unchanged (stored bytes, codec and checksum as they are, when
     * the reader still holds them: a reader from svdag_reader_open_memory
     * or _mmap; from _open_file or a prefix, a section that was
     * zstd-compressed is compressed again at zstd_level). */
    uint64_t stream_mask;
} svdag_reencode_options;

/* Writes a new file, in memory, with the reader's colour streams re-encoded
 * with options->color (decoding coded streams first: re-encoding a lossy
 * stream adds its error to the first one). The reader must be complete.
 * Release *out_data with svdag_buffer_free and the same allocator.
 * options: NULL = raw streams, default allocator. */
SVDAG_API svdag_result svdag_reencode_memory(const svdag_reader *reader,
                                             const svdag_reencode_options *options, void **out_data,
                                             size_t *out_size, svdag_error *out_error);
/* The same, written atomically to path. */
SVDAG_API svdag_result svdag_reencode_file(const svdag_reader *reader,
                                           const svdag_reencode_options *options, const char *path,
                                           svdag_error *out_error);

/* ---- direct traversal (traverse.c) ---------------------------------- */
/* Read-only steps through a part's octree, one node at a time, for
 * consumers that visit many nodes in an order of their own (a ray caster,
 * an exporter): each call reads one node, where svdag_reader_node_at
 * descends from the root every time. Nodes are svdag_node_ref values with
 * the meaning given there; level counts from the part root (0) to the leaf
 * bricks (part depth - 2), the 4x4x4 bricks whose cells and voxels are bits
 * of a 64-bit mask (spec 7.2). Attribute fields are 0 when the file has no
 * counters. References are checked against the file (a forged one fails
 * with SVDAG_ERR_INVALID_ARGUMENT, never reads outside a level);
 * thread-safe like every query. */

/* The part's root node. SVDAG_ERR_NOT_FOUND for an empty part. */
SVDAG_API svdag_result svdag_reader_root_node(const svdag_reader *reader, uint32_t part,
                                              svdag_node_ref *out_root);

/* The children of a node above the bricks (node->level < part depth - 2):
 * out_children[c] is filled for every bit c of node->child_mask, the other
 * entries are left as they were. A child that is a brick has its non-empty
 * cells as child_mask. */
SVDAG_API svdag_result svdag_reader_node_children(const svdag_reader *reader, uint32_t part,
                                                  const svdag_node_ref *node,
                                                  svdag_node_ref out_children[8]);

/* The 64-bit mask of a brick (brick->level == part depth - 2): bit
 * morton(x, y, z) of the local coordinates 0..3 is voxel (x, y, z). */
SVDAG_API svdag_result svdag_reader_brick_mask(const svdag_reader *reader, uint32_t part,
                                               const svdag_node_ref *brick, uint64_t *out_mask);

/* Attribute index of a brick's cell (0..7, a non-empty byte of mask) or
 * voxel (bit 0..63, a set bit of mask), from the brick's attribute_index
 * (spec 7.4; in leaf mode a cell's index is that of its first voxel).
 * A cell above 7, a bit above 63, an empty cell or a clear bit fails with
 * SVDAG_ERR_INVALID_ARGUMENT; out_index is written on success only. */
SVDAG_API svdag_result svdag_brick_cell_index(svdag_attribute_mode mode, uint64_t brick_index,
                                              uint64_t mask, uint32_t cell, uint64_t *out_index);
SVDAG_API svdag_result svdag_brick_voxel_index(svdag_attribute_mode mode, uint64_t brick_index,
                                               uint64_t mask, uint32_t bit, uint64_t *out_index);

/* ---- filtered sampling (filter.c, spec 9.8) -------------------------- */
/* How the 16 attributes of a quad-linear sample are found. Both give the
 * same bits (they feed the same arithmetic); NAIVE exists to compare. */
typedef enum svdag_sample_path {
    /* The 8 corners of a level visited in increasing Morton order, each
     * descent restarted from the deepest node it shares with the previous
     * one, the colours decoded in increasing index order. */
    SVDAG_SAMPLE_FAST = 0,
    /* 16 independent lookups: each corner from the part root
     * (svdag_reader_node_at), each colour decoded on its own. */
    SVDAG_SAMPLE_NAIVE = 1,
    SVDAG_SAMPLE_PATH_FORCE32 = SVDAG_ENUM_FORCE32
} svdag_sample_path;

typedef struct svdag_sample_options {
    uint32_t struct_size;
    uint32_t stream; /* the colour stream to sample; default 0 */
    svdag_sample_path path;
    /* Non-zero: in a file without LOD attributes (leaf mode) a sample
     * with lod > 0 is taken at lod 0 instead of failing (spec [FILT-005]). */
    int clamp_lod;
} svdag_sample_options;

/* Quad-linear samples of a colour stream (spec 9.8): for each i,
 * xyz_lod[4i..4i+2] is a position in the part's voxel coordinates (voxel
 * (x,y,z) spans [x, x+1), its centre at x + 0.5) and xyz_lod[4i+3] the
 * level of detail (0 = voxels, 1 = 2x2x2 cells, ... the part depth = the
 * root; clamped to [0, part depth]). out_rgba[4i..4i+3] receives linear
 * RGB in [0, 1] (sRGB streams are linearized before filtering) and the
 * coverage: the summed weight of the occupied corners, 0 exactly when the
 * sample is empty, which gives (0, 0, 0, 0). Needs a file with LOD
 * attributes for lod > 0 (svdag build --lod; see clamp_lod) and a stream
 * of 3 or 4 u8 channels, colour or generic (else
 * SVDAG_ERR_UNSUPPORTED_FEATURE); a non-finite value fails with
 * SVDAG_ERR_INVALID_ARGUMENT. Every input is checked before anything is
 * written. Thread-safe; samples close together in a batch are faster.
 * options: NULL = stream 0, the fast path, no clamping. */
SVDAG_API svdag_result svdag_reader_sample_quadlinear(const svdag_reader *reader, uint32_t part,
                                                      const float *xyz_lod, size_t count,
                                                      const svdag_sample_options *options,
                                                      float *out_rgba);
/* One sample: the same as a batch of one. */
SVDAG_API svdag_result svdag_reader_sample(const svdag_reader *reader, uint32_t part, float x,
                                           float y, float z, float lod,
                                           const svdag_sample_options *options, float out_rgba[4]);
#endif /* SVDAG_EXPERIMENTAL */

/* The 32-bit enum promise, checked wherever the header is compiled. */
#if defined(__cplusplus)
#define SVDAG_STATIC_ASSERT_(c, m) static_assert(c, m)
#else
#define SVDAG_STATIC_ASSERT_(c, m) _Static_assert(c, m)
#endif
SVDAG_STATIC_ASSERT_(sizeof(svdag_result) == 4, "svdag enums are 32 bits");
SVDAG_STATIC_ASSERT_(sizeof(svdag_counter_mode) == 4, "svdag enums are 32 bits");
SVDAG_STATIC_ASSERT_(sizeof(svdag_attribute_mode) == 4, "svdag enums are 32 bits");
SVDAG_STATIC_ASSERT_(sizeof(svdag_channel_type) == 4, "svdag enums are 32 bits");
SVDAG_STATIC_ASSERT_(sizeof(svdag_semantic) == 4, "svdag enums are 32 bits");
SVDAG_STATIC_ASSERT_(sizeof(svdag_codec) == 4, "svdag enums are 32 bits");
SVDAG_STATIC_ASSERT_(sizeof(svdag_color_codec) == 4, "svdag enums are 32 bits");
SVDAG_STATIC_ASSERT_(sizeof(svdag_color_metric) == 4, "svdag enums are 32 bits");
SVDAG_STATIC_ASSERT_(sizeof(svdag_severity) == 4, "svdag enums are 32 bits");
SVDAG_STATIC_ASSERT_(sizeof(svdag_geometry_form) == 4, "svdag enums are 32 bits");
#undef SVDAG_STATIC_ASSERT_


/* ------------------------------------------------------------------ */
/* Experimental tier: fast point queries (query_index.c, accessor.c).   */
/* Declared only when SVDAG_EXPERIMENTAL is defined before this header; */
/* names, structs and behaviour may change in a minor release.          */
/* ------------------------------------------------------------------ */
#ifdef SVDAG_EXPERIMENTAL

/* A query index over one part of a reader: the plain queries above walk
 * from the root every time (one dependent load per level, 11 at 4096^3);
 * the index resolves the top levels through a direct table and walks
 * batches with several queries in flight. Build it once per part after
 * open; it reads the reader's sections, so the reader must outlive it and
 * hold every level (SVDAG_ERR_NOT_AVAILABLE for a stream prefix). Read-only
 * after creation: any number of threads may query one index. Answers equal
 * the plain queries' in every counter and attribute mode. */
typedef struct svdag_query_index svdag_query_index;

typedef struct svdag_query_index_options {
    uint32_t struct_size; /* sizeof(svdag_query_index_options) ("Growable structs") */
    uint32_t part;        /* the part to index */
    /* Memory for the direct table, in bytes; 0 = 8 MiB. The table covers
     * the first T part levels, T the largest with 8^T entries of 4 bytes
     * (20 with counters, for the attribute index and count) within the
     * budget, and stops at the nodes above the bricks (part level depth - 3).
 * A budget under 32 bytes: no table.
     * Building it visits each of the table's non-empty cells once. */
    uint64_t table_budget;
    svdag_allocator allocator; /* for the index and its accessors */
} svdag_query_index_options;

SVDAG_API svdag_result svdag_query_index_create(const svdag_reader *reader,
                                                const svdag_query_index_options *options,
                                                svdag_query_index **out_index);
SVDAG_API void svdag_query_index_destroy(svdag_query_index *index);
/* The levels the table resolves (0: no table) and its size in bytes. */
SVDAG_API svdag_result svdag_query_index_info(const svdag_query_index *index,
                                              uint32_t *out_table_levels,
                                              uint64_t *out_table_bytes);

/* Single queries through the table; outside the part grid is "not found". */
SVDAG_API svdag_result svdag_query_contains(const svdag_query_index *index, uint32_t x, uint32_t y,
                                            uint32_t z, uint8_t *out_found);
SVDAG_API svdag_result svdag_query_attribute_index(const svdag_query_index *index, uint32_t x,
                                                   uint32_t y, uint32_t z, uint64_t *out_index);
/* Batches for random query sets: 16 traversals advance together, level by
 * level, each prefetching its next node, so cache misses overlap. For
 * coherent or sorted sets an accessor is faster. Outputs as in
 * svdag_reader_contains_batch / svdag_reader_attribute_index_batch
 * (UINT64_MAX where there is no voxel). */
SVDAG_API svdag_result svdag_query_contains_batch(const svdag_query_index *index,
                                                  const uint32_t *xyz, size_t count,
                                                  uint8_t *out_found);
SVDAG_API svdag_result svdag_query_attribute_index_batch(const svdag_query_index *index,
                                                         const uint32_t *xyz, size_t count,
                                                         uint64_t *out_index);

/* An accessor caches the last path it walked (as NanoVDB's ReadAccessor
 * caches its last nodes) and the up to eight brick masks of the last 8^3
 * region entered: a query in that region is a mask test, one nearby
 * restarts from the deepest node both share. One accessor per thread (it
 * is mutable); many per index. */
typedef struct svdag_accessor svdag_accessor;

SVDAG_API svdag_result svdag_accessor_create(const svdag_query_index *index,
                                             svdag_accessor **out_accessor);
SVDAG_API void svdag_accessor_destroy(svdag_accessor *accessor);
/* 1 when the voxel is set, 0 otherwise (also outside the part grid). */
SVDAG_API int svdag_accessor_contains(svdag_accessor *accessor, uint32_t x, uint32_t y, uint32_t z);
SVDAG_API svdag_result svdag_accessor_attribute_index(svdag_accessor *accessor, uint32_t x,
                                                      uint32_t y, uint32_t z, uint64_t *out_index);
/* The inline fast path. An accessor starts with two of these structs and
 * a uint32_t (the layout is part of this experimental tier): the last two
 * 8^3 regions it entered, each as brick masks by child digit, which
 * together are one 512-bit mask indexed by the Morton code of the voxel's
 * coordinates in the region, and the slot (0 or 1) of the last query
 * answered, which the next region entered does not replace.
 * svdag_accessor_contains_inline answers a query inside either region
 * without a call, as NanoVDB's header-only accessor does for its last
 * leaf, and calls svdag_accessor_contains for any other. rx is UINT32_MAX
 * (no voxel's x >> 3) in a slot that holds no region. */
typedef struct svdag_accessor_region {
    uint32_t rx, ry, rz; /* the region: voxel coordinates >> 3 */
    uint32_t valid;      /* non-zero once a region is cached */
    uint64_t masks[8];   /* brick masks by child digit (0: no brick) */
} svdag_accessor_region;

static inline int svdag_accessor_contains_inline(svdag_accessor *accessor, uint32_t x, uint32_t y,
                                                 uint32_t z) {
    /* Morton spread of 3 bits (0bcba -> 0b00c00b00a), per axis. */
    static const uint16_t spread_x[8] = {0, 1, 8, 9, 64, 65, 72, 73};
    static const uint16_t spread_y[8] = {0, 2, 16, 18, 128, 130, 144, 146};
    static const uint16_t spread_z[8] = {0, 4, 32, 36, 256, 260, 288, 292};
    const svdag_accessor_region *r = (const svdag_accessor_region *)(const void *)accessor;
    uint32_t rx = x >> 3, ry = y >> 3, rz = z >> 3;
    uint32_t i = (uint32_t)spread_x[x & 7u] | spread_y[y & 7u] | spread_z[z & 7u];
    uint32_t *last_hit = (uint32_t *)(void *)((char *)accessor + 2 * sizeof *r);
    if (((rx ^ r[0].rx) | (ry ^ r[0].ry) | (rz ^ r[0].rz)) == 0) {
        *last_hit = 0;
        return (int)((r[0].masks[i >> 6] >> (i & 63u)) & 1u);
    }
    if (((rx ^ r[1].rx) | (ry ^ r[1].ry) | (rz ^ r[1].rz)) == 0) {
        *last_hit = 1;
        return (int)((r[1].masks[i >> 6] >> (i & 63u)) & 1u);
    }
    return svdag_accessor_contains(accessor, x, y, z);
}

/* svdag_accessor_contains over a list, in order. */
SVDAG_API svdag_result svdag_accessor_contains_batch(svdag_accessor *accessor, const uint32_t *xyz,
                                                     size_t count, uint8_t *out_found);

/* A copy of an open file in which coded geometry (spec 7.5, the transport
 * form) is replaced by the DAG level sections the reader rebuilt, with the
 * part roots filled in and feature bit 5 cleared; every other section is
 * copied as stored. For consumers that need the random-access form as
 * bytes (a GPU upload, a file to map). A file without coded geometry comes
 * back as a canonical copy. The reader must be complete, or a stream
 * prefix holding every level (else SVDAG_ERR_NOT_AVAILABLE, [STRM-003]):
 * the sections of a prefix that have not arrived, and the chunk index of
 * a stream that has not, become empty entries of type 0 that readers skip
 * (spec 11), so the copy is a valid file without those streams. Release
 * *out_data with svdag_buffer_free and the same allocator. */
SVDAG_API svdag_result svdag_expand_geometry_memory(const svdag_reader *reader,
                                                    const svdag_allocator *allocator,
                                                    void **out_data, size_t *out_size,
                                                    svdag_error *out_error);

#endif /* SVDAG_EXPERIMENTAL */

#ifdef __cplusplus
}
#endif
#endif /* SVDAG_H */
