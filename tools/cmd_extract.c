/*
 * svdag extract - write the voxels of a .svdag file as a point list
 *
 * SYNOPSIS
 *   svdag extract FILE OUTPUT [--part P] [--format xyz|xyzrgb|bin] [--grid]
 *                 [--max-voxels N] [--max-memory SIZE]
 *
 * DESCRIPTION
 *   Opens FILE with full validation and writes its voxels to OUTPUT in
 *   Morton order (part by part), one point per voxel, with its color when
 *   the file has an RGB8 attribute stream (3 u8 channels, color semantic).
 *   Coordinates are index space: grid coordinate plus the file's origin,
 *   so building from a point list and extracting gives the same points
 *   back. OUTPUT "-" writes to standard output; a file is written
 *   atomically (in a temporary folder beside it, then renamed; the folder
 *   is removed when the command fails or is interrupted by a signal).
 *   A DAG can hold far more voxels than any list: a 3.5 KB file can hold
 *   2^63. The voxel count is known before anything is written; above
 *   --max-voxels, or when the list cannot fit in the free space of the
 *   output's file system, nothing is written.
 *
 * OPTIONS
 *   --part P        only part P (default: all parts, in part order).
 *   --format F      xyz (text, no colors), xyzrgb (text with colors; an
 *                   error when FILE has none) or bin (.svpts, with colors
 *                   when FILE has them). Default from OUTPUT's extension:
 *                   .svpts bin; .xyz, .txt and "-" text, colors when present.
 *   --grid          grid coordinates, without the origin.
 *   --max-voxels N  refuse files with more voxels than N (default 2^32,
 *                   a text list of 50 GB and more).
 *   --max-memory SIZE  decoded bytes FILE may make the reader hold (K, M,
 *                   G, T suffixes, or none; default 1024 x the file size,
 *                   64 MiB to 64 GiB).
 *
 * EXIT STATUS
 *   0 written; 1 usage; 2 I/O error (also: the list does not fit on the
 *   disk); 3 FILE invalid; 4 runtime error (xyzrgb from a file without
 *   colors, more voxels than --max-voxels); 5 unsupported FILE.
 */
#include <errno.h>
#include <inttypes.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include <sys/statvfs.h>

#include "cli_commands.h"
#include "cli_common.h"
#include "cli_options.h"
#include "cli_limits.h"
#include "cli_output.h"
#include "pointlist.h"
#include "svdag.h"

typedef enum output_format {
    OUTPUT_UNKNOWN = 0,
    OUTPUT_TEXT, /* colors when the file has them */
    OUTPUT_TEXT_XYZ,
    OUTPUT_TEXT_RGB,
    OUTPUT_BINARY
} output_format;

typedef struct extract_options {
    const char *input;
    const char *output;
    int format; /* an output_format */
    int all_parts;
    int one_part; /* --part given */
    uint32_t part;
    int grid;
    uint64_t max_voxels;
    svdag_read_options read_options; /* --max-memory */
} extract_options;

/* State shared with the enumeration callback. */
typedef struct extract_context {
    FILE *out;
    int binary;
    const uint8_t *colors; /* RGB8 elements, or NULL when none are written */
    uint64_t color_count;
    int64_t origin[3];
    uint64_t written;
    int failed; /* a CLI_EXIT_* code once something went wrong */
    const char *input;
} extract_context;

static const char *const format_names[] = {"xyz", "xyzrgb", "bin", NULL};
static const int format_values[] = {OUTPUT_TEXT_XYZ, OUTPUT_TEXT_RGB, OUTPUT_BINARY};

#define FIELD(member) CLI_FIELD(extract_options, member)
static const cli_option extract_rows[] = {
    {.name = "--part",
     .kind = CLI_OPTION_UINT,
     .field = FIELD(part),
     .seen = FIELD(one_part),
     .metavar = "P",
     .flags = CLI_OPTION_NO_RANGE,
     .help = "only part P, 0..parts-1",
     .default_text = "all, in part order"},
    {.name = "--format",
     .kind = CLI_OPTION_ENUM,
     .field = FIELD(format),
     .metavar = "F",
     .choices = format_names,
     .choice_values = format_values,
     .help = "the point list written: xyz (text, no colours), xyzrgb (text with colours) or bin "
             "(.svpts)",
     .default_text = "from OUTPUT's extension: .svpts bin; .xyz, .txt, '-' text, with colours "
                     "when FILE has them"},
    {.name = "--grid",
     .kind = CLI_OPTION_FLAG,
     .field = FIELD(grid),
     .help = "grid coordinates, without the file's origin added"},
    {.name = "--max-voxels",
     .kind = CLI_OPTION_U64,
     .field = FIELD(max_voxels),
     .metavar = "N",
     .help = "refuse files with more voxels than N",
     .default_text = "2^32"},
    CLI_OPTION_MAX_MEMORY(extract_options, read_options),
    {0},
};
#undef FIELD

static const cli_command_spec extract_spec = {
    .name = "extract",
    .arguments = "FILE OUTPUT",
    .description = "Writes FILE's voxels in Morton order, with colors when FILE has RGB8 ones.\n"
                   "OUTPUT '-' is standard output.",
    .min_positionals = 2,
    .max_positionals = 2,
    .missing = "needs FILE and OUTPUT",
};

/* The format OUTPUT's name implies; 0 or a usage exit code. */
static int format_from_output(extract_options *options) {
    char extension[16];
    cli_extension(options->output, extension, sizeof extension);
    if (strcmp(options->output, "-") == 0 || strcmp(extension, "xyz") == 0 ||
        strcmp(extension, "txt") == 0)
        options->format = OUTPUT_TEXT;
    else if (strcmp(extension, "svpts") == 0)
        options->format = OUTPUT_BINARY;
    else
        return cli_usage_error("extract",
                               "cannot tell the format of '%s' from its extension; use --format",
                               options->output);
    return 0;
}

static int parse_arguments(int argc, char **argv, extract_options *options) {
    memset(options, 0, sizeof *options);
    options->read_options.struct_size = sizeof options->read_options;
    options->max_voxels = (uint64_t)1 << 32;
    const cli_option_group groups[] = {{extract_rows, options, NULL}};
    const char *files[2];
    int status = cli_options_parse(&extract_spec, groups, 1, argc, argv, files, NULL);
    if (status != 0) return status;
    options->input = files[0];
    options->output = files[1];
    options->all_parts = !options->one_part;
    if (options->format == OUTPUT_UNKNOWN) return format_from_output(options);
    return 0;
}

/* The first RGB8 color stream, or NULL. Raw streams are read in place;
 * coded ones (legacy-ib, fixed-ia, native) are decoded once into *owned,
 * which the caller frees. Returns NULL with *result set when decoding
 * fails. A stream that cannot be decoded at all (a codec, or the codec of
 * its chunk index, this build does not know [DIR-004]) is passed over and
 * counted in *undecodable (the first in *first_undecodable): the caller
 * says that its colours are left out. */
static const uint8_t *find_colors(const svdag_reader *reader, const svdag_info *info,
                                  uint64_t *out_count, uint8_t **owned, svdag_result *result,
                                  uint32_t *undecodable,
                                  svdag_attribute_stream_info *first_undecodable) {
    *owned = NULL;
    *result = SVDAG_OK;
    *undecodable = 0;
    for (uint32_t s = 0; s < info->attribute_stream_count; ++s) {
        svdag_attribute_stream_info stream = {.struct_size = sizeof stream};
        uint8_t *decoded;
        if (svdag_reader_attribute_stream(reader, s, &stream) != SVDAG_OK) continue;
        if (!stream.decodable) {
            if (!(*undecodable)++) *first_undecodable = stream;
            continue;
        }
        if (!(stream.channel_count == 3 && stream.channel_type == SVDAG_CHANNEL_U8 &&
              stream.element_size == 3 &&
              (stream.semantic == SVDAG_SEMANTIC_COLOR_SRGB ||
               stream.semantic == SVDAG_SEMANTIC_COLOR_LINEAR)))
            continue;
        *out_count = stream.element_count;
        if (stream.data || stream.element_count == 0) return stream.data;
        if (stream.element_count > SIZE_MAX / 3) {
            *result = SVDAG_ERR_OUT_OF_MEMORY;
            return NULL;
        }
        decoded = malloc((size_t)stream.element_count * 3);
        if (!decoded) {
            *result = SVDAG_ERR_OUT_OF_MEMORY;
            return NULL;
        }
        *result = svdag_reader_attribute_range(reader, s, 0, stream.element_count, decoded,
                                               (size_t)stream.element_count * 3);
        if (*result != SVDAG_OK) {
            free(decoded);
            return NULL;
        }
        *owned = decoded;
        return decoded;
    }
    return NULL;
}

static int write_voxels(void *user, const uint32_t *xyz, const uint64_t *index, size_t count) {
    extract_context *context = user;
    for (size_t i = 0; i < count; ++i) {
        int32_t point[3];
        const uint8_t *rgb = NULL;
        pointlist_status status;
        for (int axis = 0; axis < 3; ++axis) {
            int64_t v = (int64_t)xyz[3 * i + axis] + context->origin[axis];
            /* [GEOM-005] rules this out in a validated file; checked anyway
             * because the cast below would otherwise be undefined. */
            if (v < INT32_MIN || v > INT32_MAX) {
                cli_error("extract", context->input,
                          "voxel coordinate %" PRId64 " plus the origin leaves the 32-bit range",
                          (int64_t)xyz[3 * i + axis]);
                context->failed = CLI_EXIT_INVALID;
                return 1;
            }
            point[axis] = (int32_t)v;
        }
        if (context->colors) {
            /* [ATTR-001]: never trust an index before checking it. */
            if (!index || index[i] >= context->color_count) {
                cli_error("extract", context->input,
                          "attribute index of voxel (%" PRIu32 ", %" PRIu32 ", %" PRIu32
                          ") is outside the color stream [ATTR-001]",
                          xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]);
                context->failed = CLI_EXIT_INVALID;
                return 1;
            }
            rgb = context->colors + 3 * index[i];
        }
        status = context->binary ? pointlist_write_binary_point(context->out, point, rgb)
                                 : pointlist_write_text_point(context->out, point, rgb);
        if (status != POINTLIST_OK) {
            context->failed = CLI_EXIT_IO;
            return 1;
        }
        context->written += 1;
    }
    return 0;
}

/* Refuses a list larger than the limit or than the free space of the
 * output's file system, before anything is written: the smallest possible
 * point line (text "0 0 0\n", binary 12 bytes; more with colors). */
static int check_room(const extract_options *options, const cli_output *output, uint64_t voxels,
                      int binary, int colors) {
    struct statvfs fs;
    const double per_point = binary ? (colors ? 15.0 : 12.0) : (colors ? 12.0 : 6.0);
    const double least = (double)voxels * per_point;
    char need[32], room[32];
    if (voxels > options->max_voxels) {
        cli_format_bytes(least, need, sizeof need);
        cli_error("extract", options->input,
                  "holds %" PRIu64 " voxels, more than --max-voxels %" PRIu64
                  " (the list would take at least %s); "
                  "nothing written",
                  voxels, options->max_voxels, need);
        return CLI_EXIT_RUNTIME;
    }
    if (output && statvfs(output->directory, &fs) == 0) {
        const double free_bytes = (double)fs.f_bavail * (double)fs.f_frsize;
        if (least > free_bytes) {
            cli_format_bytes(least, need, sizeof need);
            cli_format_bytes(free_bytes, room, sizeof room);
            cli_error("extract", options->output,
                      "%" PRIu64
                      " voxels need at least %s, but the file system has %s free; nothing written",
                      voxels, need, room);
            return CLI_EXIT_IO;
        }
    }
    return 0;
}

int cmd_extract(int argc, char **argv) {
    extract_options options;
    extract_context context;
    svdag_reader *reader = NULL;
    svdag_info info = {.struct_size = sizeof info};
    svdag_error error;
    svdag_result r;
    uint32_t first_part, end_part;
    uint64_t expected = 0;
    uint64_t color_count = 0;
    const uint8_t *colors;
    uint8_t *owned_colors = NULL;
    cli_output output;
    int to_stdout;
    int status = parse_arguments(argc, argv, &options);

    if (status < 0) return CLI_EXIT_OK; /* --help */
    if (status != 0) return status;

    memset(&error, 0, sizeof error);
    error.offset = UINT64_MAX;
    r = svdag_reader_open_file(options.input, &options.read_options, &reader, &error);
    if (r == SVDAG_OK) r = svdag_reader_info(reader, &info);
    if (r != SVDAG_OK) {
        cli_error_result("extract", options.input, r, &error);
        svdag_reader_close(reader);
        return cli_exit_code_for_result(r);
    }
    if (!options.all_parts && options.part >= info.part_count) {
        cli_error("extract", options.input, "has %u part(s); there is no part %u",
                  (unsigned)info.part_count, (unsigned)options.part);
        svdag_reader_close(reader);
        return CLI_EXIT_USAGE;
    }
    first_part = options.all_parts ? 0 : options.part;
    end_part = options.all_parts ? info.part_count : options.part + 1;
    for (uint32_t p = first_part; p < end_part; ++p) {
        svdag_part_info part = {.struct_size = sizeof part};
        r = svdag_reader_part(reader, p, &part);
        if (r != SVDAG_OK) {
            cli_error_result("extract", options.input, r, NULL);
            svdag_reader_close(reader);
            return cli_exit_code_for_result(r);
        }
        expected += part.voxel_count;
    }

    colors = NULL;
    uint32_t undecodable = 0;
    svdag_attribute_stream_info first_undecodable = {.struct_size = sizeof first_undecodable};
    if (info.counters != SVDAG_COUNTERS_NONE) {
        colors = find_colors(reader, &info, &color_count, &owned_colors, &r, &undecodable,
                             &first_undecodable);
        if (r != SVDAG_OK) {
            cli_error_result("extract", options.input, r, NULL);
            svdag_reader_close(reader);
            return cli_exit_code_for_result(r);
        }
    }
    if (options.format == OUTPUT_TEXT_RGB && !colors) {
        if (undecodable) {
            cli_error("extract", options.input,
                      "attribute stream %u (%s) cannot be decoded (a codec this build does not "
                      "know) for --format xyzrgb",
                      first_undecodable.stream,
                      svdag_color_codec_name(first_undecodable.color_codec));
            svdag_reader_close(reader);
            return CLI_EXIT_UNSUPPORTED;
        }
        cli_error("extract", options.input, "has no RGB8 color stream for --format xyzrgb");
        svdag_reader_close(reader);
        return CLI_EXIT_RUNTIME;
    }
    if (!colors && undecodable && options.format != OUTPUT_TEXT_XYZ)
        cli_error("extract", options.input,
                  "warning: attribute stream %u (%s) cannot be decoded (a codec this build does "
                  "not know): the voxels are written without its colors",
                  first_undecodable.stream, svdag_color_codec_name(first_undecodable.color_codec));
    memset(&context, 0, sizeof context);
    context.input = options.input;
    context.binary = options.format == OUTPUT_BINARY;
    context.colors = options.format == OUTPUT_TEXT_XYZ ? NULL : colors;
    context.color_count = color_count;
    if (!options.grid)
        for (int axis = 0; axis < 3; ++axis) context.origin[axis] = info.origin[axis];

    to_stdout = strcmp(options.output, "-") == 0;
    if (!to_stdout) {
        status = cli_output_begin("extract", options.output, &output);
        if (status != 0) {
            free(owned_colors);
            svdag_reader_close(reader);
            return status;
        }
    }
    status = check_room(&options, to_stdout ? NULL : &output, expected, context.binary,
                        context.colors != NULL);
    context.out = status ? NULL : to_stdout ? stdout : fopen(output.path, "wb");
    if (!context.out) {
        if (!status) {
            cli_error("extract", options.output, "cannot create: %s", strerror(errno));
            status = CLI_EXIT_IO;
        }
        if (!to_stdout) cli_output_abort(&output);
        free(owned_colors);
        svdag_reader_close(reader);
        return status;
    }
    if (context.binary && pointlist_write_binary_header(context.out, context.colors != NULL,
                                                        expected) != POINTLIST_OK)
        context.failed = CLI_EXIT_IO;
    for (uint32_t p = first_part; p < end_part && !context.failed; ++p) {
        r = svdag_reader_foreach_voxel(reader, p, write_voxels, &context);
        if (r != SVDAG_OK && !context.failed) {
            cli_error_result("extract", options.input, r, NULL);
            context.failed = cli_exit_code_for_result(r);
        }
    }
    /* The binary header promised `expected` points; a validated file keeps
     * that promise, so a difference is a library defect worth reporting. */
    if (!context.failed && context.written != expected) {
        cli_error("extract", options.input,
                  "enumerated %" PRIu64 " voxels but the parts hold %" PRIu64, context.written,
                  expected);
        context.failed = CLI_EXIT_RUNTIME;
    }
    free(owned_colors);
    svdag_reader_close(reader);
    if (context.failed == CLI_EXIT_IO)
        cli_error("extract", options.output, "cannot write: %s", strerror(errno));
    if (to_stdout) {
        if (fflush(stdout) != 0 || ferror(stdout)) {
            if (!context.failed) cli_error("extract", "-", "cannot write: %s", strerror(errno));
            return context.failed ? context.failed : CLI_EXIT_IO;
        }
        return context.failed;
    }
    if (fclose(context.out) != 0 && !context.failed) {
        cli_error("extract", options.output, "cannot write: %s", strerror(errno));
        context.failed = CLI_EXIT_IO;
    }
    if (context.failed) {
        cli_output_abort(&output);
        return context.failed;
    }
    return cli_output_commit("extract", &output);
}
