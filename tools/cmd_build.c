/*
 * svdag build - build a .svdag file from a .vox model or a point list
 *
 * SYNOPSIS
 *   svdag build INPUT OUTPUT [--depth D | --resolution N]
 *               [--counters per-node|per-pointer|none] [--lod]
 *               [--zstd [LEVEL]] [--transport] [--threads N]
 *               [--input-format vox|xyz|xyzrgb|bin] [--format text|json]
 *               [--progress] [--quiet]
 *
 * DESCRIPTION
 *   Reads the voxels of INPUT, builds the sparse voxel DAG and writes OUTPUT
 *   atomically. The input format comes from --input-format or the extension:
 *     .vox         MagicaVoxel model or scene (all visible models, colors)
 *     .xyz, .txt   text point list, "x y z" or "x y z r g b" per line
 *     .svpts       binary point list
 *   (POINTLISTS.md describes the point lists.) Coordinates may be negative:
 *   they are shifted by the bounding-box minimum so that the grid starts at
 *   0, and the shift is recorded as the file's origin, which `svdag
 *   extract` adds back.
 *   Colors, when the input has them, are stored as an RGB8 sRGB attribute
 *   stream. Metadata svdag.generator and svdag.source are set, and
 *   svdag.up_axis z for a .vox model (MagicaVoxel's +z is up).
 *   A one-line summary goes to stderr unless --quiet.
 *
 * OPTIONS
 *   --depth D          grid of 2^D voxels per axis, 2..21. Default: the
 *                      smallest depth (at least 2) that fits the input.
 *   --resolution N     grid of N voxels per axis, rounded up to a power of 2.
 *   --counters MODE    per-node (default), per-pointer, or none (geometry
 *                      only; colors are then dropped with a warning).
 *   --lod              one attribute per octree node (level-of-detail
 *                      indexing) instead of one per voxel.
 *   --zstd [LEVEL]     compress level and attribute sections with zstd,
 *                      LEVEL 1..22 (default 3, fast; 19 for archives).
 *   --transport        store the geometry in its transport form (spec 7.5):
 *                      the octree coded level by level with context-adaptive
 *                      arithmetic coding, smaller than any general-purpose
 *                      coder; readers rebuild the DAG on open. Needs a
 *                      reader of coded geometry (required-feature bit 5).
 *   --threads N        builder threads (default 1).
 *   --input-format F   vox, xyz (text, colors ignored), xyzrgb (text, colors
 *                      required) or bin (.svpts); overrides the extension.
 *                      (--format with these values: deprecated alias.)
 *   --format text|json the summary as text on stderr or JSON on stdout.
 *   --progress         progress also when stderr is not a terminal.
 *   --quiet, -q        no summary, no progress.
 *
 * EXIT STATUS
 *   0 written; 1 usage; 2 I/O error; 3 malformed input; 4 runtime error
 *   (out of memory, coordinates that do not fit the depth); 5 unsupported
 *   input (e.g. a .vox version, or .vox in a build without the importer).
 */
#include <errno.h>
#include <inttypes.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "cli_commands.h"
#include "cli_common.h"
#include "cli_options.h"
#include "pointlist.h"
#include "svdag.h"

#ifdef SVDAG_TOOL_HAVE_VOX
#include "svdag_vox.h"
#endif

#define SVDAG_MIN_BUILD_DEPTH 2u
#define SVDAG_MAX_BUILD_DEPTH 21u

/* Voxels handed to the builder per call: bounds the temporary coordinate
 * buffer and sets the progress granularity. */
#define ADD_BATCH ((size_t)1 << 16)

typedef enum input_format {
    INPUT_UNKNOWN = 0,
    INPUT_VOX,
    INPUT_TEXT,     /* colors when the lines have them */
    INPUT_TEXT_XYZ, /* colors ignored */
    INPUT_TEXT_RGB, /* colors required */
    INPUT_BINARY
} input_format;

typedef struct build_options {
    const char *input;
    const char *output;
    input_format format;
    uint32_t depth;      /* 0: fit the input */
    uint32_t resolution; /* --resolution as given */
    int have_depth, have_resolution;
    svdag_counter_mode counters;
    svdag_attribute_mode attribute_mode;
    int zstd;
    int zstd_level;
    int transport;
    uint32_t threads;
    int quiet;
    int json;
} build_options;

static input_format format_from_name(const char *name) {
    if (strcmp(name, "vox") == 0) return INPUT_VOX;
    if (strcmp(name, "xyz") == 0) return INPUT_TEXT_XYZ;
    if (strcmp(name, "xyzrgb") == 0) return INPUT_TEXT_RGB;
    if (strcmp(name, "bin") == 0) return INPUT_BINARY;
    return INPUT_UNKNOWN;
}

static input_format format_from_extension(const char *path) {
    char extension[16];
    cli_extension(path, extension, sizeof extension);
    if (strcmp(extension, "vox") == 0) return INPUT_VOX;
    if (strcmp(extension, "xyz") == 0 || strcmp(extension, "txt") == 0) return INPUT_TEXT;
    if (strcmp(extension, "svpts") == 0) return INPUT_BINARY;
    return INPUT_UNKNOWN;
}

static uint32_t depth_for_resolution(uint32_t resolution) {
    uint32_t depth = SVDAG_MIN_BUILD_DEPTH;
    while (depth < SVDAG_MAX_BUILD_DEPTH && ((uint32_t)1 << depth) < resolution) ++depth;
    return depth;
}

static int parse_resolution(const char *command, const cli_option *option, const char *value,
                            void *base) {
    build_options *options = base;
    (void)command;
    (void)option;
    (void)value;
    options->depth = depth_for_resolution(options->resolution);
    if (options->resolution != (uint32_t)1 << options->depth)
        fprintf(stderr, "svdag build: note: --resolution %u rounded up to %u (a power of 2)\n",
                (unsigned)options->resolution, 1u << options->depth);
    return 0;
}

static int parse_input_format(const char *command, const cli_option *option, const char *value,
                              void *base) {
    build_options *options = base;
    options->format = format_from_name(value);
    if (options->format == INPUT_UNKNOWN)
        return cli_option_error(command, option, "must be vox, xyz, xyzrgb or bin, got '%s'",
                                value);
    return 0;
}

/* --format is the output format as in every command; the input formats it
 * used to take are disjoint from text|json, so they stay accepted as a
 * deprecated alias of --input-format. */
static int parse_format(const char *command, const cli_option *option, const char *value,
                        void *base) {
    build_options *options = base;
    if (strcmp(value, "json") == 0 || strcmp(value, "text") == 0)
        return cli_option_parse_format(command, option, value, base);
    options->format = format_from_name(value);
    if (options->format == INPUT_UNKNOWN)
        return cli_option_error(command, option, "must be text or json, got '%s'", value);
    fprintf(stderr, "svdag build: warning: '--format %s' is deprecated; use '--input-format %s'\n",
            value, value);
    return 0;
}

#define FIELD(member) CLI_FIELD(build_options, member)
static const cli_option build_rows[] = {
    {.name = "--depth",
     .kind = CLI_OPTION_UINT,
     .field = FIELD(depth),
     .seen = FIELD(have_depth),
     .metavar = "D",
     .min = SVDAG_MIN_BUILD_DEPTH,
     .max = SVDAG_MAX_BUILD_DEPTH,
     .help = "grid of 2^D voxels per axis",
     .default_text = "the smallest depth that fits the input's bounding box"},
    {.name = "--resolution",
     .kind = CLI_OPTION_UINT,
     .field = FIELD(resolution),
     .seen = FIELD(have_resolution),
     .metavar = "N",
     .min = 1,
     .max = (uint32_t)1 << SVDAG_MAX_BUILD_DEPTH,
     .parse = parse_resolution,
     .help = "grid of N voxels per axis, rounded up to a power of 2 (said on stderr when it "
             "rounds)"},
    CLI_OPTION_COUNTERS(
        build_options, counters,
        "per-node, per-pointer, or none (geometry only; colours are then dropped with a "
        "warning)"),
    CLI_OPTION_LOD(build_options, attribute_mode,
                   "one attribute per octree node (level of detail) instead of one per voxel"),
    CLI_OPTION_ZSTD(build_options, zstd_level, zstd),
    CLI_OPTION_TRANSPORT(
        build_options, transport,
        "store the geometry in its transport form (spec 7.5): coded level by level, "
        "smaller than zstd; readers rebuild the DAG on open (needs required-feature bit 5)"),
    CLI_OPTION_THREADS(build_options, threads, 1024, "builder threads", "1"),
    {.name = "--input-format",
     .kind = CLI_OPTION_CUSTOM,
     .metavar = "vox|xyz|xyzrgb|bin",
     .parse = parse_input_format,
     .help = "vox, xyz (text, colours ignored), xyzrgb (text, colours required) or bin "
             "(.svpts); --format F with these values is a deprecated alias",
     .default_text = "from the extension"},
    {.name = "--format",
     .kind = CLI_OPTION_CUSTOM,
     .field = FIELD(json),
     .metavar = "text|json",
     .parse = parse_format,
     .help = "the summary as one line on stderr (text, default) or as one JSON object on stdout "
             "(JSON.md)"},
    CLI_OPTION_PROGRESS,
    CLI_OPTION_QUIET(build_options, quiet, "no summary, no warnings, no progress"),
    {0},
};
#undef FIELD

static const cli_command_spec build_spec = {
    .name = "build",
    .arguments = "INPUT OUTPUT",
    .description = "Builds OUTPUT (.svdag) from INPUT: .vox (MagicaVoxel), .xyz/.txt (text point\n"
                   "list, \"x y z [r g b]\" per line) or .svpts (binary point list).",
    .min_positionals = 2,
    .max_positionals = 2,
    .missing = "needs INPUT and OUTPUT",
};

static int parse_arguments(int argc, char **argv, build_options *options) {
    memset(options, 0, sizeof *options);
    options->counters = SVDAG_COUNTERS_PER_NODE;
    options->attribute_mode = SVDAG_ATTRIBUTES_LEAF;
    options->threads = 1;
    const cli_option_group groups[] = {{build_rows, options, NULL}};
    const char *files[2];
    int status = cli_options_parse(&build_spec, groups, 1, argc, argv, files, NULL);
    if (status != 0) return status;
    options->input = files[0];
    options->output = files[1];
    if (options->have_depth && options->have_resolution)
        return cli_usage_error("build", "give --depth or --resolution, not both");
    if (options->counters == SVDAG_COUNTERS_NONE && options->attribute_mode == SVDAG_ATTRIBUTES_LOD)
        return cli_usage_error("build", "--lod needs counters (not --counters none)");
    if (options->format == INPUT_UNKNOWN) {
        options->format = format_from_extension(options->input);
        if (options->format == INPUT_UNKNOWN)
            return cli_usage_error(
                "build", "cannot tell the format of '%s' from its extension; use --input-format",
                options->input);
    }
    return 0;
}

static int exit_code_for_pointlist(pointlist_status status) {
    switch (status) {
    case POINTLIST_OK: return CLI_EXIT_OK;
    case POINTLIST_IO: return CLI_EXIT_IO;
    case POINTLIST_FORMAT: return CLI_EXIT_INVALID;
    default: return CLI_EXIT_RUNTIME;
    }
}

static int load_point_list(const build_options *options, pointlist *points) {
    svdag_error message_error;
    char *message = message_error.message;
    pointlist_status status;
    FILE *in = fopen(options->input, "rb");
    if (!in) {
        cli_error("build", options->input, "cannot open: %s", strerror(errno));
        return CLI_EXIT_IO;
    }
    if (options->format == INPUT_BINARY) {
        status = pointlist_read_binary(in, points, message, sizeof message);
    } else {
        pointlist_text_colors colors = options->format == INPUT_TEXT_XYZ ? POINTLIST_COLORS_IGNORE
                                       : options->format == INPUT_TEXT_RGB
                                           ? POINTLIST_COLORS_REQUIRE
                                           : POINTLIST_COLORS_AUTO;
        status = pointlist_read_text(in, colors, points, message, sizeof message);
    }
    fclose(in);
    if (status != POINTLIST_OK) {
        cli_error("build", options->input, "%s", message);
        return exit_code_for_pointlist(status);
    }
    return CLI_EXIT_OK;
}

#ifdef SVDAG_TOOL_HAVE_VOX
static int exit_code_for_vox(svdag_result result) {
    switch (result) {
    case SVDAG_OK: return CLI_EXIT_OK;
    case SVDAG_ERR_IO: return CLI_EXIT_IO;
    case SVDAG_ERR_MALFORMED:
    case SVDAG_ERR_TRUNCATED: return CLI_EXIT_INVALID;
    case SVDAG_ERR_UNSUPPORTED_VERSION: return CLI_EXIT_UNSUPPORTED;
    default: return CLI_EXIT_RUNTIME;
    }
}

static int load_vox(const build_options *options, pointlist *points) {
    svdag_error message_error;
    char *message = message_error.message;
    svdag_vox_scene *scene = NULL;
    svdag_result result = svdag_vox_load_file(options->input, NULL, &scene, &message_error);
    if (result != SVDAG_OK) {
        cli_error("build", options->input, "%s%s%s", svdag_result_string(result),
                  message[0] ? ": " : "", message);
        return exit_code_for_vox(result);
    }
    points->has_rgb = 1;
    for (size_t i = 0; i < scene->voxel_count; ++i) {
        const int32_t xyz[3] = {scene->x[i], scene->y[i], scene->z[i]};
        const uint8_t rgb[3] = {scene->r[i], scene->g[i], scene->b[i]};
        if (pointlist_push(points, xyz, rgb) != POINTLIST_OK) {
            svdag_vox_scene_destroy(scene);
            cli_error("build", options->input, "out of memory");
            return CLI_EXIT_RUNTIME;
        }
    }
    svdag_vox_scene_destroy(scene);
    return CLI_EXIT_OK;
}
#else
static int load_vox(const build_options *options, pointlist *points) {
    (void)points;
    cli_error("build", options->input,
              ".vox input is not available in this build "
              "(the svdag_vox importer was not found)");
    return CLI_EXIT_UNSUPPORTED;
}
#endif

/* The grid placement of the input: where grid voxel 0 sits in the input's
 * coordinates, and the depth. */
typedef struct placement {
    int64_t origin[3];
    uint32_t depth;
} placement;

/* Grows the bounding box low..high (empty while *seen is 0) by points. */
static void bound_points(const int32_t *xyz, size_t count, int *seen, int64_t low[3],
                         int64_t high[3]) {
    for (size_t i = 0; i < count; ++i) {
        for (int axis = 0; axis < 3; ++axis) {
            int64_t v = xyz[3 * i + axis];
            if (!*seen || v < low[axis]) low[axis] = v;
            if (!*seen || v > high[axis]) high[axis] = v;
        }
        *seen = 1;
    }
}

static int place_bounds(const build_options *options, const int64_t low[3], const int64_t high[3],
                        placement *out_placement) {
    int64_t extent = 0;
    uint32_t needed = SVDAG_MIN_BUILD_DEPTH;
    int64_t side;
    for (int axis = 0; axis < 3; ++axis)
        if (high[axis] - low[axis] > extent) extent = high[axis] - low[axis];
    while (needed <= SVDAG_MAX_BUILD_DEPTH && ((int64_t)1 << needed) <= extent) ++needed;
    if (needed > SVDAG_MAX_BUILD_DEPTH) {
        cli_error("build", options->input,
                  "the voxels span %" PRId64 " positions on one axis; at most 2^%u fit", extent + 1,
                  SVDAG_MAX_BUILD_DEPTH);
        return CLI_EXIT_RUNTIME;
    }
    if (options->depth != 0 && options->depth < needed) {
        cli_error("build", options->input,
                  "the voxels span %" PRId64 " positions on one axis, which needs depth %u "
                  "(grid %" PRId64 "), more than the requested depth %u",
                  extent + 1, needed, (int64_t)1 << needed, options->depth);
        return CLI_EXIT_RUNTIME;
    }
    out_placement->depth = options->depth ? options->depth : needed;
    side = (int64_t)1 << out_placement->depth;
    /* The grid must not run past INT32_MAX ([GEOM-005]); a box near the top
     * of the range starts its grid lower instead, which still contains it. */
    for (int axis = 0; axis < 3; ++axis) {
        int64_t origin = low[axis];
        if (origin + side - 1 > INT32_MAX) origin = (int64_t)INT32_MAX - (side - 1);
        out_placement->origin[axis] = origin;
    }
    return CLI_EXIT_OK;
}

static int place_points(const build_options *options, const pointlist *points,
                        placement *out_placement) {
    int64_t low[3] = {0, 0, 0}, high[3] = {0, 0, 0};
    int seen = 0;
    bound_points(points->xyz, points->count, &seen, low, high);
    return place_bounds(options, low, high, out_placement);
}

/* A regular .svpts file is read in batches, twice (its bounding box, then
 * the voxels, rebased as they are read), instead of held whole: the
 * builder then needs no copy of the input, and Morton-ordered input (what
 * `svdag extract` writes) streams into the DAG with memory bounded by it. */
typedef struct svpts_stream {
    FILE *in;
    uint64_t count;
    int has_rgb;
} svpts_stream;

static int svpts_open(const build_options *options, svpts_stream *s) {
    char message[256] = "";
    int sized = 0;
    pointlist_status status;
    memset(s, 0, sizeof *s);
    s->in = fopen(options->input, "rb");
    if (!s->in) {
        cli_error("build", options->input, "cannot open: %s", strerror(errno));
        return CLI_EXIT_IO;
    }
    status = pointlist_read_binary_header(s->in, &s->has_rgb, &s->count, &sized, message,
                                          sizeof message);
    if (status == POINTLIST_OK && !sized) {
        status = POINTLIST_FORMAT;
        snprintf(message, sizeof message, "not a regular file");
    }
    if (status != POINTLIST_OK) {
        cli_error("build", options->input, "%s", message);
        fclose(s->in);
        s->in = NULL;
        return exit_code_for_pointlist(status);
    }
    return CLI_EXIT_OK;
}

/* Reads count records from the current position; rgb may be NULL. */
static int svpts_batch(const build_options *options, svpts_stream *s, uint64_t first, size_t count,
                       int32_t *xyz, uint8_t *rgb) {
    char message[256] = "";
    pointlist_status status = pointlist_read_binary_records(s->in, s->has_rgb, count, xyz, rgb,
                                                            first, message, sizeof message);
    if (status != POINTLIST_OK) {
        cli_error("build", options->input, "%s", message);
        return exit_code_for_pointlist(status);
    }
    return CLI_EXIT_OK;
}

static int svpts_place(const build_options *options, svpts_stream *s, placement *place) {
    int64_t low[3] = {0, 0, 0}, high[3] = {0, 0, 0};
    int seen = 0;
    int32_t *xyz = malloc(ADD_BATCH * 3 * sizeof *xyz);
    int status = xyz ? CLI_EXIT_OK : CLI_EXIT_RUNTIME;
    if (!xyz) cli_error("build", options->input, "out of memory");
    for (uint64_t start = 0; start < s->count && status == CLI_EXIT_OK; start += ADD_BATCH) {
        size_t count = s->count - start < ADD_BATCH ? (size_t)(s->count - start) : ADD_BATCH;
        status = svpts_batch(options, s, start, count, xyz, NULL);
        if (status == CLI_EXIT_OK) bound_points(xyz, count, &seen, low, high);
    }
    free(xyz);
    if (status == CLI_EXIT_OK) status = place_bounds(options, low, high, place);
    return status;
}

static int svpts_add(svdag_builder *builder, const build_options *options, svpts_stream *s,
                     const placement *place, int colors_stored) {
    int32_t *raw = malloc(ADD_BATCH * 3 * sizeof *raw);
    uint32_t *xyz = malloc(ADD_BATCH * 3 * sizeof *xyz);
    uint8_t *rgb = s->has_rgb ? malloc(ADD_BATCH * 3) : NULL;
    cli_progress progress;
    int status = CLI_EXIT_OK;
    if (!raw || !xyz || (s->has_rgb && !rgb)) {
        free(raw);
        free(xyz);
        free(rgb);
        cli_error("build", options->input, "out of memory");
        return CLI_EXIT_RUNTIME;
    }
    if (fseek(s->in, (long)POINTLIST_SVPTS_HEADER_SIZE, SEEK_SET) != 0) {
        cli_error("build", options->input, "cannot seek: %s", strerror(errno));
        status = CLI_EXIT_IO;
    }
    cli_progress_begin(&progress, "adding voxels", s->count, options->quiet);
    /* An empty input still makes a file (part 0 with an empty root). */
    if (status == CLI_EXIT_OK && s->count == 0) {
        svdag_result r = svdag_builder_add_voxels(builder, 0, NULL, NULL, 0);
        if (r != SVDAG_OK) {
            cli_error_result("build", options->input, r, NULL);
            status = cli_exit_code_for_result(r);
        }
    }
    for (uint64_t start = 0; start < s->count && status == CLI_EXIT_OK; start += ADD_BATCH) {
        size_t count = s->count - start < ADD_BATCH ? (size_t)(s->count - start) : ADD_BATCH;
        svdag_result r;
        status = svpts_batch(options, s, start, count, raw, rgb);
        if (status != CLI_EXIT_OK) break;
        for (size_t i = 0; i < count; ++i)
            for (int axis = 0; axis < 3; ++axis)
                xyz[3 * i + axis] = (uint32_t)((int64_t)raw[3 * i + axis] - place->origin[axis]);
        r = svdag_builder_add_voxels(builder, 0, xyz, colors_stored ? rgb : NULL, count);
        if (r != SVDAG_OK) {
            cli_error_result("build", options->input, r, NULL);
            status = cli_exit_code_for_result(r);
            break;
        }
        cli_progress_update(&progress, start + count);
    }
    cli_progress_end(&progress);
    free(raw);
    free(xyz);
    free(rgb);
    return status;
}

/* Metadata values must be UTF-8 ([META-002]); a file name need not be. */
static void sanitize_utf8(char *text) {
    unsigned char *s = (unsigned char *)text;
    while (*s) {
        size_t length = 0;
        if (*s < 0x80)
            length = 1;
        else if (*s >= 0xC2 && *s <= 0xDF)
            length = 2;
        else if (*s >= 0xE0 && *s <= 0xEF)
            length = 3;
        else if (*s >= 0xF0 && *s <= 0xF4)
            length = 4;
        for (size_t k = 1; k < length; ++k)
            if ((s[k] & 0xC0u) != 0x80u) length = 0;
        /* Overlong and surrogate forms are rare enough in file names that
         * replacing only structurally broken bytes is enough here. */
        if (length == 0) {
            *s++ = '?';
            continue;
        }
        s += length;
    }
}

/* Metadata and the origin: what the file records about where it came from. */
static int record_provenance(svdag_builder *builder, const build_options *options,
                             const placement *place, int colors_stored) {
    char generator[64];
    char *source;
    svdag_result r;
    size_t length;

    snprintf(generator, sizeof generator, "svdag %s", svdag_version_string());
    r = svdag_builder_set_metadata(builder, "svdag.generator", generator);
    /* The file name only, so that the output does not depend on where the
     * build ran. */
    length = strlen(cli_basename(options->input));
    source = malloc(length + 1);
    if (r == SVDAG_OK && !source) r = SVDAG_ERR_OUT_OF_MEMORY;
    if (r == SVDAG_OK) {
        memcpy(source, cli_basename(options->input), length + 1);
        sanitize_utf8(source);
        r = svdag_builder_set_metadata(builder, "svdag.source", source);
    }
    free(source);
    if (r == SVDAG_OK)
        r = svdag_builder_set_origin(builder, (int32_t)place->origin[0], (int32_t)place->origin[1],
                                     (int32_t)place->origin[2]);
    if (r == SVDAG_OK && colors_stored)
        r = svdag_builder_set_metadata(builder, "svdag.color_space", "srgb");
    /* MagicaVoxel's +z is up; viewers (svdag render) read it from here.
     * Point lists carry no convention, so they get no key. */
    if (r == SVDAG_OK && options->format == INPUT_VOX)
        r = svdag_builder_set_metadata(builder, "svdag.up_axis", "z");
    if (r != SVDAG_OK) {
        cli_error_result("build", options->output, r, NULL);
        return cli_exit_code_for_result(r);
    }
    return CLI_EXIT_OK;
}

static int add_points(svdag_builder *builder, const build_options *options, const pointlist *points,
                      const placement *place, int colors_stored) {
    uint32_t *xyz = malloc(ADD_BATCH * 3 * sizeof *xyz);
    cli_progress progress;
    if (!xyz) {
        cli_error("build", options->input, "out of memory");
        return CLI_EXIT_RUNTIME;
    }
    cli_progress_begin(&progress, "adding voxels", points->count, options->quiet);
    /* An empty input still makes a file (part 0 with an empty root), and
     * the builder creates part 0 on the first call. */
    if (points->count == 0) {
        svdag_result r = svdag_builder_add_voxels(builder, 0, NULL, NULL, 0);
        if (r != SVDAG_OK) {
            free(xyz);
            cli_error_result("build", options->input, r, NULL);
            return cli_exit_code_for_result(r);
        }
    }
    for (size_t start = 0; start < points->count; start += ADD_BATCH) {
        size_t count = points->count - start < ADD_BATCH ? points->count - start : ADD_BATCH;
        svdag_result r;
        for (size_t i = 0; i < count; ++i)
            for (int axis = 0; axis < 3; ++axis)
                xyz[3 * i + axis] =
                    (uint32_t)((int64_t)points->xyz[3 * (start + i) + axis] - place->origin[axis]);
        r = svdag_builder_add_voxels(builder, 0, xyz,
                                     colors_stored ? points->rgb + 3 * start : NULL, count);
        if (r != SVDAG_OK) {
            cli_progress_end(&progress);
            free(xyz);
            cli_error_result("build", options->input, r, NULL);
            return cli_exit_code_for_result(r);
        }
        cli_progress_update(&progress, start + count);
    }
    cli_progress_end(&progress);
    free(xyz);
    return CLI_EXIT_OK;
}

static void print_summary(const build_options *options, svdag_builder *builder,
                          const placement *place, double seconds) {
    svdag_build_stats stats = {.struct_size = sizeof stats};
    struct stat st;
    uint64_t file_size = 0;
    memset(&stats, 0, sizeof stats);
    stats.struct_size = sizeof stats;
    if (svdag_builder_stats(builder, &stats) != SVDAG_OK) return;
    if (stat(options->output, &st) == 0) file_size = (uint64_t)st.st_size;
    double voxels = (double)stats.voxel_count;
    double file_bpv = voxels > 0 ? 8.0 * (double)file_size / voxels : NAN;
    double dag_bpv = voxels > 0 ? 8.0 * (double)stats.dag_bytes / voxels : NAN;
    if (options->json) {
        fputs("{\"input\": ", stdout);
        cli_json_cstring(stdout, options->input);
        fputs(", \"output\": ", stdout);
        cli_json_cstring(stdout, options->output);
        printf(", \"voxels\": %" PRIu64 ", \"input_points\": %" PRIu64
               ", \"depth\": %u, \"resolution\": %u, \"file_bytes\": %" PRIu64
               ", \"geometry_decoded_bytes\": %" PRIu64 ", \"bits_per_voxel\": ",
               stats.voxel_count, stats.input_count, place->depth, 1u << place->depth, file_size,
               stats.dag_bytes);
        cli_json_number(stdout, file_bpv, 6);
        fputs(", \"geometry_decoded_bits_per_voxel\": ", stdout);
        cli_json_number(stdout, dag_bpv, 6);
        printf(
            ", \"geometry\": \"%s\", \"codec\": \"%s\", \"zstd_level\": %d, \"seconds\": %.3f}\n",
            options->transport ? "transport" : "dag", options->zstd ? "zstd" : "none",
            options->zstd ? options->zstd_level : 0, seconds);
        return;
    }
    fprintf(stderr,
            "svdag build: %s: %" PRIu64 " voxels (%" PRIu64 " given), depth %u, %" PRIu64 " bytes",
            options->output, stats.voxel_count, stats.input_count, place->depth, file_size);
    /* The geometry's size decoded, not as stored: with zstd it can exceed
     * the file's, so the label says which it is. */
    if (stats.voxel_count > 0)
        fprintf(stderr, ", %.3f bits/voxel (file; geometry decoded %.3f)", file_bpv, dag_bpv);
    fprintf(stderr, ", %.2f s\n", seconds);
}

int cmd_build(int argc, char **argv) {
    build_options options;
    pointlist points;
    placement place;
    svdag_builder_options builder_options = {.struct_size = sizeof builder_options};
    svdag_write_options write_options = {.struct_size = sizeof write_options};
    svdag_builder *builder = NULL;
    svpts_stream stream;
    struct stat input_stat;
    svdag_error error;
    svdag_result r;
    int colors_stored;
    int status = parse_arguments(argc, argv, &options);
    double start_time = cli_now_seconds();

    if (status < 0) return CLI_EXIT_OK; /* --help */
    if (status != 0) return status;
    /* A FIFO as input would block the readers; refused first. */
    if ((status = cli_check_regular_input("build", options.input)) != CLI_EXIT_OK) return status;

    pointlist_init(&points);
    memset(&stream, 0, sizeof stream);
    if (options.format == INPUT_BINARY && stat(options.input, &input_stat) == 0 &&
        S_ISREG(input_stat.st_mode)) {
        status = svpts_open(&options, &stream);
        if (status == CLI_EXIT_OK) status = svpts_place(&options, &stream, &place);
        points.has_rgb = stream.has_rgb;
    } else {
        status = options.format == INPUT_VOX ? load_vox(&options, &points)
                                             : load_point_list(&options, &points);
        if (status == CLI_EXIT_OK) status = place_points(&options, &points, &place);
    }
    if (status != CLI_EXIT_OK) {
        pointlist_free(&points);
        if (stream.in) fclose(stream.in);
        return status;
    }

    colors_stored = points.has_rgb && options.counters != SVDAG_COUNTERS_NONE;
    if (points.has_rgb && !colors_stored && !options.quiet)
        fprintf(stderr,
                "svdag build: %s: warning: --counters none stores no attributes; "
                "colors dropped\n",
                options.input);

    memset(&builder_options, 0, sizeof builder_options);

    builder_options.struct_size = sizeof builder_options;
    builder_options.depth = place.depth;
    builder_options.counters = options.counters;
    builder_options.attribute_mode = options.attribute_mode;
    builder_options.thread_count = options.threads;
    if (colors_stored) {
        builder_options.attribute.channel_count = 3;
        builder_options.attribute.channel_type = SVDAG_CHANNEL_U8;
        builder_options.attribute.semantic = SVDAG_SEMANTIC_COLOR_SRGB;
    }
    r = svdag_builder_create(&builder_options, &builder);
    if (r != SVDAG_OK) {
        pointlist_free(&points);
        if (stream.in) fclose(stream.in);
        cli_error_result("build", options.output, r, NULL);
        return cli_exit_code_for_result(r);
    }
    if (stream.in) {
        status = svpts_add(builder, &options, &stream, &place, colors_stored);
        fclose(stream.in);
    } else {
        status = add_points(builder, &options, &points, &place, colors_stored);
    }
    pointlist_free(&points);
    if (status == CLI_EXIT_OK) status = record_provenance(builder, &options, &place, colors_stored);
    if (status != CLI_EXIT_OK) {
        svdag_builder_destroy(builder);
        return status;
    }

    memset(&write_options, 0, sizeof write_options);

    write_options.struct_size = sizeof write_options;
    write_options.codec = options.zstd ? SVDAG_CODEC_ZSTD : SVDAG_CODEC_NONE;
    write_options.zstd_level = options.zstd_level;
    write_options.geometry = options.transport ? SVDAG_GEOMETRY_TRANSPORT : SVDAG_GEOMETRY_DAG;
    memset(&error, 0, sizeof error);
    error.offset = UINT64_MAX;
    r = svdag_builder_write_file(builder, &write_options, options.output, &error);
    if (r != SVDAG_OK) {
        cli_error_result("build", options.output, r, &error);
        svdag_builder_destroy(builder);
        return cli_exit_code_for_result(r);
    }
    if (!options.quiet || options.json)
        print_summary(&options, builder, &place, cli_now_seconds() - start_time);
    svdag_builder_destroy(builder);
    return CLI_EXIT_OK;
}
