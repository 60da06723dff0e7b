/*
 * svdag convert - convert between .svdag and OpenVDB (.vdb) / NanoVDB (.nvdb)
 *
 * SYNOPSIS
 *   svdag convert IN.vdb|IN.nvdb OUT.svdag [--grid NAME] [--grid-index I]
 *               [--surface | --active | --threshold T]
 *               [--color-grid NAME] [--color-grid-index I] [--linear-color]
 *               [--scalar-grid NAME] [--scalar-grid-index I] [--no-attributes]
 *               [--depth D] [--counters per-node|per-pointer|none] [--lod]
 *               [--zstd [LEVEL]] [--threads N] [--max-memory SIZE]
 *               [--format text|json] [--quiet]
 *   svdag convert IN.svdag OUT.vdb [--grid NAME] [--mask] [--no-attributes]
 *               [--lod-grids N|all] [--compression default|none|zip|blosc]
 *               [--max-memory SIZE] [--format text|json] [--quiet]
 *   svdag convert --list IN.vdb|IN.nvdb [--format text|json]
 *
 * DESCRIPTION
 *   The direction comes from the extensions: .vdb or .nvdb in and .svdag
 *   out, or .svdag in and .vdb out. (The VDB input's format is then taken
 *   from its magic bytes, so a NanoVDB file named .vdb works too.)
 *
 *   To .svdag: one grid is converted. --grid picks it by name, --grid-index
 *   by position (among the grids of that name when --grid is given, else
 *   among all grids, in the order of --list, which is how unnamed NanoVDB
 *   grids are chosen; OpenVDB's "name[N]" spelling works too). Without
 *   either: for a file this command wrote from a .svdag, the grids it wrote
 *   (voxels, colors, placement: the round trip is exact); else the first
 *   grid. Which voxels:
 *     level sets        the surface voxels: active voxels <= 0 with a face
 *                       neighbour > 0 (a closed shell); --active for all
 *     fog volumes       active voxels with a value above --threshold T
 *                       (default 0)
 *     any other grid    the active voxels (bool, mask, int, vec3, points,
 *                       NanoVDB index grids)
 *   Active tiles are expanded to voxels. Which attribute, unless
 *   --no-attributes: --color-grid NAME (or --color-grid-index I alone) adds
 *   a Vec3 grid as an RGB8 sRGB color (--linear-color: RGB float, linear);
 *   --scalar-grid NAME (or --scalar-grid-index I) a float grid as a
 *   scalar. Else a grid's own values where the output can hold them: the
 *   values of any float grid that is not a level set (fog volumes, grids
 *   of unknown class), a Vec3 grid's vectors (colors when it is named Cd,
 *   color, rgb...), a point data grid's Cd averaged per voxel, NanoVDB
 *   RGBA8 and UInt8 values.
 *   The voxels' bounding-box minimum becomes the file's origin, the grid's
 *   transform svdag.transform and its voxel size svdag.voxel_size, so world
 *   positions survive the round trip (spec section 5.1).
 *
 *   Nothing is dropped silently: each grid of the file that is not
 *   converted, values that are not kept (level-set distances, integer
 *   values, index offsets), point positions and point attributes each give
 *   a "warning:" line on stderr (also with --quiet) and an entry of
 *   "dropped" in the JSON output.
 *
 *   To .vdb: the voxels become a BoolGrid (--mask: a MaskGrid, smaller, but
 *   pyopenvdb 10 cannot read it) with the file's transform; full subtrees
 *   of the DAG become OpenVDB tiles, so a file of a few KB holding 2^63
 *   voxels is written as tiles (or refused by --max-memory). A color stream
 *   becomes a Vec3SGrid (sRGB decoded to linear), a one-channel stream a
 *   FloatGrid, other channel counts Vec3SGrids of three channels and
 *   FloatGrids. --lod-grids N adds N coarser topology grids NAME_lod1..
 *   (each halving the resolution), "all" down to the root.
 *
 *   --list prints one line per grid on stdout: index, name, [index among
 *   grids of that name], value type, class, active voxels, bounding box,
 *   voxel size and codec (--format json: an array of objects).
 *
 *   Reading a .vdb file is done by OpenVDB itself, which crashes on some
 *   damaged files; the command reads it in a child process limited to
 *   --max-memory, so a damaged file ends in an error message (exit 3), not
 *   in a crash or an exhausted machine. NanoVDB files are parsed by the
 *   converter with every size checked.
 *
 *   Progress goes to stderr when it is a terminal; a one-line summary too
 *   unless --quiet. The output appears whole or not at all (also when the
 *   command is interrupted).
 *
 * OPTIONS
 *   --grid NAME, --grid-index I    the grid to convert (see above)
 *   --surface | --active           level-set voxels (default --surface)
 *   --threshold T                  voxels with value > T (float grids)
 *   --color-grid NAME, --color-grid-index I, --linear-color
 *   --scalar-grid NAME, --scalar-grid-index I
 *   --no-attributes                geometry only
 *   --depth D                      svdag grid 2^D (default: fit, at least 2)
 *   --counters MODE, --lod, --zstd [LEVEL], --threads N   as in svdag build
 *   --grid NAME (to .vdb)          the grid's name (default: svdag.grid_name
 *                                  or "voxels")
 *   --mask, --lod-grids N|all, --compression C   (to .vdb)
 *   --max-memory SIZE              bound on the memory of the conversion,
 *                                  e.g. 8G or 512M, or none. Default: half
 *                                  of the physical memory. Checked from the
 *                                  grid's active voxel count or the DAG's
 *                                  tiles before any voxel is made. For an
 *                                  .svdag input it is also the most decoded
 *                                  bytes the reader may hold (default 1024 x
 *                                  the file's size, 64 MiB to 64 GiB)
 *   --format text|json             the summary (or --list) as text on
 *                                  stderr (stdout for --list), or one JSON
 *                                  object on stdout
 *   --quiet, -q                    no summary, no progress
 *
 * JSON
 *   A conversion prints one object on stdout: {"input", "output",
 *   "direction": "to-svdag" | "to-vdb", "voxels", "depth", "origin": [x, y,
 *   z], "attribute": "none" | "color" | "scalar" | "vectors", "grids" (to
 *   .vdb: grids written), "tiles" (to .vdb: full subtrees written as
 *   tiles), "seconds", "read_seconds", "dropped": [{"kind": "grid" |
 *   "values" | "attribute" | "points" | "parts", "name", "message"}]}; a
 *   failure {"input", "output", "error": {"result", "message"}, "dropped"}.
 *   --list prints an array of {"index", "index_in_name", "name", "type",
 *   "value_type", "class", "active_voxels" (null when the file does not
 *   say), "bbox": [[x, y, z], [x, y, z]] (when known), "voxel_size",
 *   "linear", "codec"}.
 *
 * EXIT STATUS
 *   0 converted; 1 usage (also: unknown extension); 2 I/O error; 3 the
 *   input is not a VDB/svdag file or is truncated/damaged (also: OpenVDB
 *   crashed reading it); 4 runtime: no grid of that name or index, a grid
 *   type that cannot play the role asked (a color grid that is not Vec3,
 *   --surface on a non-float grid), no voxels selected, a grid too large
 *   for depth 21, above --max-memory, out of memory; 5 unsupported:
 *   NanoVDB codec, version or grid type, frustum transform.
 */
#include <errno.h>
#include <inttypes.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include "cli_commands.h"
#include "cli_common.h"
#include "cli_options.h"
#include "cli_ticker.h"
#include "cli_limits.h"
#include "cli_output.h"
#include "svdag.h"
#include "svdag_openvdb.h"

typedef struct convert_arguments {
    cli_output destination; /* made before a child process is started */
    const char *input;
    const char *output;
    int list;
    int quiet;
    int json;
    int zstd; /* --zstd given */
    uint64_t max_memory;
    svdag_vdb_to_svdag_options to_svdag;
    svdag_vdb_from_svdag_options to_vdb;
    svdag_write_options write; /* to .svdag: to_svdag.write points here */
    const char *grid_name;
    int have_grid_index, have_color_index, have_scalar_index;
    svdag_read_options read_options; /* an .svdag input: --max-memory */
} convert_arguments;

/* Progress for both directions: one line per stage, terminal only. */
typedef struct progress_state {
    cli_progress bar;
    const char *stage;
    int quiet;
    cli_ticker *ticker; /* "converting N s" until the converter reports a stage */
} progress_state;

static void on_progress(void *user, const char *stage, uint64_t done, uint64_t total) {
    progress_state *p = user;
    if (p->ticker) {
        cli_ticker_stop(p->ticker);
        p->ticker = NULL;
    }
    if (p->stage != stage && (p->stage == NULL || strcmp(p->stage, stage) != 0)) {
        if (p->stage) cli_progress_end(&p->bar);
        cli_progress_begin(&p->bar, stage, total, p->quiet);
        p->stage = stage;
    }
    cli_progress_update(&p->bar, done);
}

/* What the conversion dropped: a warning line each, kept for JSON. */
#define MAX_DROPPED 256
typedef struct dropped_list {
    size_t count, shown;
    char *kind[MAX_DROPPED];
    char *name[MAX_DROPPED];
    char *message[MAX_DROPPED];
} dropped_list;

static const char *dropped_kind_name(svdag_vdb_dropped_kind kind) {
    switch (kind) {
    case SVDAG_VDB_DROPPED_GRID: return "grid";
    case SVDAG_VDB_DROPPED_VALUES: return "values";
    case SVDAG_VDB_DROPPED_ATTRIBUTE: return "attribute";
    case SVDAG_VDB_DROPPED_POINTS: return "points";
    case SVDAG_VDB_DROPPED_PARTS: return "parts";
    default: return "other";
    }
}

static char *copy_text(const char *text) {
    size_t n = strlen(text) + 1;
    char *copy = malloc(n);
    if (copy) memcpy(copy, text, n);
    return copy;
}

static void on_dropped(void *user, const svdag_vdb_dropped *dropped) {
    dropped_list *list = user;
    fputs("svdag convert: warning: ", stderr);
    cli_text_escaped(stderr, dropped->message, strlen(dropped->message));
    fputc('\n', stderr);
    list->count++;
    if (list->shown < MAX_DROPPED) {
        list->kind[list->shown] = copy_text(dropped_kind_name(dropped->kind));
        list->name[list->shown] = copy_text(dropped->name);
        list->message[list->shown] = copy_text(dropped->message);
        list->shown++;
    }
}

static void free_dropped(dropped_list *list) {
    for (size_t i = 0; i < list->shown; ++i) {
        free(list->kind[i]);
        free(list->name[i]);
        free(list->message[i]);
    }
    list->shown = list->count = 0;
}

static void json_dropped(const dropped_list *list) {
    fputs("\"dropped\": [", stdout);
    for (size_t i = 0; i < list->shown; ++i) {
        fputs(i ? ", {\"kind\": " : "{\"kind\": ", stdout);
        cli_json_cstring(stdout, list->kind[i] ? list->kind[i] : "");
        fputs(", \"name\": ", stdout);
        cli_json_cstring(stdout, list->name[i] ? list->name[i] : "");
        fputs(", \"message\": ", stdout);
        cli_json_cstring(stdout, list->message[i] ? list->message[i] : "");
        fputc('}', stdout);
    }
    fputs("]", stdout);
}

/* The exit-code policy of this command (tools/EXIT_CODES.md). The CLI has
 * checked its own arguments, so an invalid argument here is a grid that
 * cannot play the role asked: a runtime failure, like a missing grid, an
 * empty selection or a limit. */
static int exit_code_for(svdag_result r) {
    switch (r) {
    case SVDAG_OK: return CLI_EXIT_OK;
    case SVDAG_ERR_INVALID_ARGUMENT:
    case SVDAG_ERR_NOT_FOUND:
    case SVDAG_ERR_LIMIT_EXCEEDED:
    case SVDAG_ERR_OUT_OF_MEMORY: return CLI_EXIT_RUNTIME;
    default: return cli_exit_code_for_result(r);
    }
}

_Static_assert(sizeof(svdag_vdb_voxel_mode) == sizeof(int), "stored through an int field");
_Static_assert(sizeof(svdag_vdb_color_format) == sizeof(int), "stored through an int field");
_Static_assert(sizeof(svdag_vdb_topology_grid) == sizeof(int), "stored through an int field");
_Static_assert(sizeof(svdag_vdb_compression) == sizeof(int), "stored through an int field");

static int parse_threshold(const char *command, const cli_option *option, const char *value,
                           void *base) {
    convert_arguments *a = base;
    (void)command;
    (void)option;
    (void)value;
    a->to_svdag.voxels = SVDAG_VDB_VOXELS_THRESHOLD;
    return 0;
}

static int parse_no_attributes(const char *command, const cli_option *option, const char *value,
                               void *base) {
    convert_arguments *a = base;
    (void)command;
    (void)option;
    (void)value;
    a->to_svdag.attribute = SVDAG_VDB_ATTRIBUTE_NONE;
    a->to_vdb.no_attributes = 1;
    return 0;
}

static int parse_lod_grids(const char *command, const cli_option *option, const char *value,
                           void *base) {
    convert_arguments *a = base;
    if (strcmp(value, "all") == 0) {
        a->to_vdb.lod_levels = UINT32_MAX;
        return 0;
    }
    if (cli_is_decimal(value) && strlen(value) <= 2 && atoi(value) <= 21) {
        a->to_vdb.lod_levels = (uint32_t)atoi(value);
        return 0;
    }
    return cli_option_error(command, option, "must be in 0..21 or all, got '%s'", value);
}

/* One bound for the converter and for the reader of an .svdag input, in
 * place of the reader's expansion bound. */
static int parse_max_memory(const char *command, const cli_option *option, const char *value,
                            void *base) {
    convert_arguments *a = base;
    (void)command;
    (void)option;
    (void)value;
    a->read_options.max_total_memory = a->max_memory;
    a->read_options.max_expansion = UINT32_MAX;
    return 0;
}

static const char *const compression_names[] = {"default", "none", "zip", "blosc", NULL};

#define FIELD(member) CLI_FIELD(convert_arguments, member)
static const cli_option to_svdag_rows[] = {
    {.name = "--grid",
     .kind = CLI_OPTION_STRING,
     .field = FIELD(grid_name),
     .metavar = "NAME",
     .help = "the grid to convert, by name (default: the grids this command wrote from a "
             ".svdag, else the first grid); to .vdb: the written grid's name (default: "
             "svdag.grid_name, else \"voxels\")"},
    {.name = "--grid-index",
     .kind = CLI_OPTION_UINT,
     .field = FIELD(to_svdag.grid_index),
     .seen = FIELD(have_grid_index),
     .metavar = "I",
     .help = "the grid by position (among those named NAME with --grid, else among all, in "
             "--list order), 0..2^32-1",
     .flags = CLI_OPTION_NO_RANGE},
    {.name = "--surface",
     .kind = CLI_OPTION_FLAG,
     .field = FIELD(to_svdag.voxels),
     .value = SVDAG_VDB_VOXELS_SURFACE,
     .help = "level sets: the surface voxels, <= 0 with a face neighbour > 0 (the default)"},
    {.name = "--active",
     .kind = CLI_OPTION_FLAG,
     .field = FIELD(to_svdag.voxels),
     .value = SVDAG_VDB_VOXELS_ACTIVE,
     .help = "level sets: every active voxel"},
    {.name = "--threshold",
     .kind = CLI_OPTION_DOUBLE,
     .field = FIELD(to_svdag.threshold),
     .metavar = "T",
     .parse = parse_threshold,
     .help = "fog volumes: voxels with a value above T, a number in the grid's unit",
     .default_text = "0"},
    {.name = "--color-grid",
     .kind = CLI_OPTION_STRING,
     .field = FIELD(to_svdag.color_grid_name),
     .metavar = "NAME",
     .help = "a Vec3 grid added as RGB8 sRGB colour"},
    {.name = "--color-grid-index",
     .kind = CLI_OPTION_UINT,
     .field = FIELD(to_svdag.color_grid_index),
     .seen = FIELD(have_color_index),
     .metavar = "I",
     .help = "the colour grid by position, 0..2^32-1",
     .flags = CLI_OPTION_NO_RANGE},
    {.name = "--linear-color",
     .kind = CLI_OPTION_FLAG,
     .field = FIELD(to_svdag.color_format),
     .value = SVDAG_VDB_COLOR_LINEAR_F32,
     .help = "the colour as linear RGB float instead of sRGB8"},
    {.name = "--scalar-grid",
     .kind = CLI_OPTION_STRING,
     .field = FIELD(to_svdag.scalar_grid_name),
     .metavar = "NAME",
     .help = "a float grid added as a scalar attribute"},
    {.name = "--scalar-grid-index",
     .kind = CLI_OPTION_UINT,
     .field = FIELD(to_svdag.scalar_grid_index),
     .seen = FIELD(have_scalar_index),
     .metavar = "I",
     .help = "the scalar grid by position, 0..2^32-1",
     .flags = CLI_OPTION_NO_RANGE},
    {.name = "--no-attributes",
     .kind = CLI_OPTION_FLAG,
     .parse = parse_no_attributes,
     .help = "geometry only (also to .vdb: no value grids)"},
    {.name = "--depth",
     .kind = CLI_OPTION_UINT,
     .field = FIELD(to_svdag.depth),
     .metavar = "D",
     .min = 2,
     .max = 21,
     .help = "grid of 2^D voxels per axis",
     .default_text = "the smallest that fits, at least 2"},
    CLI_OPTION_COUNTERS(convert_arguments, to_svdag.counters, "per-node, per-pointer or none"),
    CLI_OPTION_LOD(convert_arguments, to_svdag.attribute_mode,
                   "one attribute per octree node (level of detail)"),
    CLI_OPTION_ZSTD(convert_arguments, write.zstd_level, zstd),
    CLI_OPTION_THREADS(convert_arguments, to_svdag.thread_count, 1024, "builder threads", NULL),
    {0},
};
static const cli_option to_vdb_rows[] = {
    {.name = "--mask",
     .kind = CLI_OPTION_FLAG,
     .field = FIELD(to_vdb.topology),
     .value = SVDAG_VDB_TOPOLOGY_MASK,
     .help = "a MaskGrid instead of a BoolGrid (smaller; pyopenvdb 10 cannot read it)"},
    {.name = "--lod-grids",
     .kind = CLI_OPTION_CUSTOM,
     .metavar = "N|all",
     .parse = parse_lod_grids,
     .help = "also N coarser topology grids NAME_lod1.., N in 0..21, each halving the "
             "resolution; all: down to the root"},
    {.name = "--compression",
     .kind = CLI_OPTION_ENUM,
     .field = FIELD(to_vdb.compression),
     .metavar = "C",
     .choices = compression_names,
     .help = "default, none, zip or blosc (OpenVDB's stream codecs)"},
    {0},
};
static const cli_option both_rows[] = {
    {.name = "--max-memory",
     .kind = CLI_OPTION_SIZE,
     .field = FIELD(max_memory),
     .metavar = "SIZE",
     .parse = parse_max_memory,
     .help = "bound on the conversion's memory, bytes with K, M, G, T (powers of 1024) or none "
             "(an .svdag input: also the reader's bound)",
     .default_text = "half the physical memory"},
    {.name = "--format",
     .kind = CLI_OPTION_CUSTOM,
     .field = FIELD(json),
     .metavar = "text|json",
     .parse = cli_option_parse_format,
     .help = "the summary (or --list) as text, or one JSON document on stdout (JSON.md)"},
    CLI_OPTION_PROGRESS,
    CLI_OPTION_QUIET(convert_arguments, quiet,
                     "no summary, no progress (dropped data still warns)"),
    {.name = "--list",
     .kind = CLI_OPTION_FLAG,
     .field = FIELD(list),
     .help = "list IN's grids on stdout instead of converting"},
    {0},
};
#undef FIELD

static const cli_command_spec convert_spec = {
    .name = "convert",
    .arguments = "IN OUT",
    .description = "       svdag convert --list IN.vdb|IN.nvdb [--format text|json]\n"
                   "Converts one grid of an OpenVDB (.vdb) or NanoVDB (.nvdb) file IN to an\n"
                   ".svdag file OUT, or an .svdag file to OpenVDB; --list lists the grids of a\n"
                   "VDB file.",
    .max_positionals = 2,
};

static int parse_arguments(int argc, char **argv, convert_arguments *a) {
    const cli_option_group groups[] = {
        {to_svdag_rows, a, "to .svdag"}, {to_vdb_rows, a, "to .vdb"}, {both_rows, a, "both"}};
    const char *files[2];
    int status = cli_options_parse(&convert_spec, groups, 3, argc, argv, files, NULL);
    if (status != 0) return status;
    a->input = files[0];
    a->output = files[1];
    if (a->zstd) a->write.codec = SVDAG_CODEC_ZSTD;
    return 0;
}

static int report_failure(const convert_arguments *a, svdag_result r, const svdag_error *error,
                          const dropped_list *dropped) {
    const char *message =
        error->result == r && error->message[0] ? error->message : svdag_result_string(r);
    if (a->json) {
        fputs("{\"input\": ", stdout);
        cli_json_cstring(stdout, a->input ? a->input : "");
        fputs(", \"output\": ", stdout);
        cli_json_cstring(stdout, a->output ? a->output : "");
        fputs(", \"error\": {\"result\": ", stdout);
        cli_json_cstring(stdout, svdag_result_string(r));
        fputs(", \"message\": ", stdout);
        cli_json_cstring(stdout, message);
        fputs("}, ", stdout);
        if (dropped)
            json_dropped(dropped);
        else
            fputs("\"dropped\": []", stdout);
        fputs("}\n", stdout);
    }
    {
        /* The rule and offset of a format violation, as the other commands
         * print them (cli_print_rule_and_offset). */
        char where[64] = "";
        if (error->result == r && error->rule[0] != '\0')
            snprintf(where, sizeof where, " [%.*s]", (int)sizeof error->rule, error->rule);
        if (error->result == r && error->offset != UINT64_MAX)
            snprintf(where + strlen(where), sizeof where - strlen(where), " at byte %" PRIu64,
                     error->offset);
        cli_error("convert", NULL, "%s%s", message, where);
    }
    return exit_code_for(r);
}

static const char *class_name(svdag_vdb_grid_class c) {
    switch (c) {
    case SVDAG_VDB_CLASS_LEVEL_SET: return "level-set";
    case SVDAG_VDB_CLASS_FOG_VOLUME: return "fog-volume";
    case SVDAG_VDB_CLASS_STAGGERED: return "staggered";
    case SVDAG_VDB_CLASS_OTHER: return "other";
    case SVDAG_VDB_CLASS_POINTS: return "points";
    case SVDAG_VDB_CLASS_INDEX: return "index";
    default: return "unknown";
    }
}

static int list_grids(const convert_arguments *a) {
    svdag_vdb_grid_list *list = NULL;
    svdag_error error;
    const svdag_result r = svdag_vdb_list_grids(a->input, &list, &error);
    if (r != SVDAG_OK) return report_failure(a, r, &error, NULL);
    if (a->json) fputc('[', stdout);
    for (size_t g = 0; g < svdag_vdb_grid_list_count(list); ++g) {
        const svdag_vdb_grid_info *info = svdag_vdb_grid_list_get(list, g);
        if (a->json) {
            printf("%s{\"index\": %" PRIu32 ", \"index_in_name\": %" PRIu32 ", \"name\": ",
                   g ? ", " : "", info->index, info->index_in_name);
            cli_json_cstring(stdout, info->name);
            fputs(", \"type\": ", stdout);
            cli_json_cstring(stdout, info->type);
            fputs(", \"value_type\": ", stdout);
            cli_json_cstring(stdout, info->value_type);
            printf(", \"class\": \"%s\", \"active_voxels\": ", class_name(info->grid_class));
            if (info->active_voxel_count != UINT64_MAX)
                printf("%" PRIu64, info->active_voxel_count);
            else
                fputs("null", stdout);
            if (info->bbox_min[0] <= info->bbox_max[0])
                printf(", \"bbox\": [[%d, %d, %d], [%d, %d, %d]]", info->bbox_min[0],
                       info->bbox_min[1], info->bbox_min[2], info->bbox_max[0], info->bbox_max[1],
                       info->bbox_max[2]);
            printf(", \"voxel_size\": [%.17g, %.17g, %.17g], \"linear\": %s, \"codec\": ",
                   info->voxel_size[0], info->voxel_size[1], info->voxel_size[2],
                   info->transform_is_linear ? "true" : "false");
            cli_json_cstring(stdout, info->codec);
            fputc('}', stdout);
            continue;
        }
        printf("%" PRIu32 " ", info->index);
        if (info->name[0])
            cli_text_escaped(stdout, info->name, strlen(info->name));
        else
            fputs("(unnamed)", stdout);
        printf(" [%" PRIu32 "] %s %s", info->index_in_name, info->value_type,
               class_name(info->grid_class));
        if (info->active_voxel_count != UINT64_MAX)
            printf(" voxels=%" PRIu64, info->active_voxel_count);
        else
            printf(" voxels=?");
        if (info->bbox_min[0] <= info->bbox_max[0])
            printf(" bbox=%d,%d,%d..%d,%d,%d", info->bbox_min[0], info->bbox_min[1],
                   info->bbox_min[2], info->bbox_max[0], info->bbox_max[1], info->bbox_max[2]);
        printf(" voxel_size=%.9g,%.9g,%.9g%s", info->voxel_size[0], info->voxel_size[1],
               info->voxel_size[2], info->transform_is_linear ? "" : " frustum");
        if (info->codec[0]) printf(" codec=%s", info->codec);
        putchar('\n');
    }
    if (a->json) fputs("]\n", stdout);
    svdag_vdb_grid_list_destroy(list);
    return CLI_EXIT_OK;
}

/* Non-zero when the file starts with OpenVDB's magic number (OpenVDB reads
 * it; NanoVDB files are parsed by the converter). */
static int is_openvdb_file(const char *path) {
    static const unsigned char magic[8] = {0x20, 0x42, 0x44, 0x56, 0, 0, 0, 0};
    unsigned char head[8];
    FILE *f = fopen(path, "rb");
    size_t n = f ? fread(head, 1, sizeof head, f) : 0;
    if (f) fclose(f);
    return n == 8 && memcmp(head, magic, 8) == 0;
}

#if defined(__SANITIZE_ADDRESS__)
#define CONVERT_UNDER_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define CONVERT_UNDER_ASAN 1
#endif
#endif

/* Runs work() in a child process with its address space bounded by the
 * memory limit (and some room for the program itself), so that OpenVDB
 * crashing or allocating without bound on a damaged .vdb ends the child,
 * not this command. The child writes the output and the messages itself;
 * if it dies by a signal, the output folder is removed here and the crash
 * reported. */
static int run_isolated(const convert_arguments *a, int (*work)(convert_arguments *),
                        convert_arguments *args) {
    pid_t child;
    int status = 0;
    fflush(stdout);
    fflush(stderr);
    child = fork();
    if (child < 0) /* no process to spare: run here, as a library caller would */
        return work(args);
    if (child == 0) {
#ifndef CONVERT_UNDER_ASAN
        if (a->max_memory != UINT64_MAX) {
            /* Address space, not resident memory: the program, its threads'
             * stacks and allocator arenas need room beyond the data. */
            struct rlimit cap;
            uint64_t bound = a->max_memory + a->max_memory / 2 + ((uint64_t)2 << 30);
            cap.rlim_cur = cap.rlim_max = (rlim_t)bound;
            setrlimit(RLIMIT_AS, &cap);
        }
#endif
        status = work(args);
        fflush(stdout);
        fflush(stderr);
        _exit(status);
    }
    while (waitpid(child, &status, 0) < 0) {
        if (errno != EINTR) {
            cli_error("convert", a->input, "cannot wait for the reading process: %s",
                      strerror(errno));
            return CLI_EXIT_RUNTIME;
        }
    }
    if (WIFEXITED(status)) return WEXITSTATUS(status);
    cli_output_abort_all();
    if (a->json) {
        fputs("{\"input\": ", stdout);
        cli_json_cstring(stdout, a->input);
        printf(", \"error\": {\"result\": \"malformed\", \"message\": \"OpenVDB stopped on signal "
               "%d while "
               "reading the file\"}, \"dropped\": []}\n",
               WTERMSIG(status));
    }
    cli_error("convert", a->input,
              "OpenVDB stopped on signal %d (%s) while reading this file: it is damaged or "
              "hostile. Reading "
              ".vdb files is only as safe as OpenVDB; nothing was written",
              WTERMSIG(status), strsignal(WTERMSIG(status)));
    return CLI_EXIT_INVALID;
}

static int list_work(convert_arguments *a) { return list_grids(a); }

static void print_summary(const convert_arguments *a, const svdag_vdb_convert_stats *stats,
                          double seconds, int to_vdb, const dropped_list *dropped) {
    static const char *const attribute_names[] = {"none", "color", "scalar", "vectors"};
    const char *attribute = attribute_names[stats->has_attribute >= 0 && stats->has_attribute <= 3
                                                ? stats->has_attribute
                                                : 0];
    if (a->json) {
        fputs("{\"input\": ", stdout);
        cli_json_cstring(stdout, a->input);
        fputs(", \"output\": ", stdout);
        cli_json_cstring(stdout, a->output);
        printf(", \"direction\": \"%s\", \"voxels\": %" PRIu64 ", \"depth\": %" PRIu32
               ", \"origin\": [%d, %d, %d], \"attribute\": \"%s\", \"grids\": %" PRIu32
               ", \"tiles\": %" PRIu64 ", \"seconds\": %.3f, \"read_seconds\": %.3f, ",
               to_vdb ? "to-vdb" : "to-svdag", stats->voxel_count, stats->depth, stats->origin[0],
               stats->origin[1], stats->origin[2], attribute, stats->grid_count, stats->tile_count,
               seconds, stats->read_seconds);
        json_dropped(dropped);
        fputs("}\n", stdout);
        return;
    }
    if (a->quiet) return;
    fprintf(stderr,
            "svdag convert: %s -> %s: %" PRIu64 " voxels, depth %" PRIu32
            ", origin %d %d %d, attribute %s",
            cli_basename(a->input), cli_basename(a->output), stats->voxel_count, stats->depth,
            stats->origin[0], stats->origin[1], stats->origin[2], attribute);
    if (stats->grid_count)
        fprintf(stderr, ", %" PRIu32 " grid%s", stats->grid_count,
                stats->grid_count == 1 ? "" : "s");
    if (stats->tile_count) fprintf(stderr, ", %" PRIu64 " tiles", stats->tile_count);
    if (dropped->count)
        fprintf(stderr, ", %zu item%s dropped (warnings above)", dropped->count,
                dropped->count == 1 ? "" : "s");
    fprintf(stderr, ", %.2f s (reading %.2f s)\n", seconds, stats->read_seconds);
}

/* One conversion, output through a private folder (cli_output.h). */
static int convert_work(convert_arguments *a) {
    char in_ext[16], out_ext[16];
    progress_state progress;
    svdag_vdb_convert_stats stats;
    svdag_error error;
    dropped_list dropped;
    cli_output *output = &a->destination;
    svdag_result r;
    double start = cli_now_seconds();
    int to_vdb, code;

    memset(&progress, 0, sizeof progress);
    memset(&dropped, 0, sizeof dropped);
    memset(&stats, 0, sizeof stats);
    memset(&error, 0, sizeof error);
    progress.quiet = a->quiet;
    /* Opening and reading a large VDB reports nothing for seconds. */
    progress.ticker = cli_ticker_start("svdag convert: converting", a->quiet);
    cli_extension(a->input, in_ext, sizeof in_ext);
    cli_extension(a->output, out_ext, sizeof out_ext);
    to_vdb = strcmp(in_ext, "svdag") == 0;
    if (!to_vdb) {
        a->to_svdag.grid_name = a->grid_name;
        a->to_svdag.grid_by_index = a->have_grid_index && !a->grid_name;
        a->to_svdag.color_grid_by_index = a->have_color_index && !a->to_svdag.color_grid_name;
        a->to_svdag.scalar_grid_by_index = a->have_scalar_index && !a->to_svdag.scalar_grid_name;
        a->to_svdag.max_memory = a->max_memory;
        a->to_svdag.progress = on_progress;
        a->to_svdag.progress_user = &progress;
        a->to_svdag.report = on_dropped;
        a->to_svdag.report_user = &dropped;
        r = svdag_vdb_to_svdag(a->input, output->path, &a->to_svdag, &stats, &error);
    } else {
        a->to_vdb.grid_name = a->grid_name;
        a->to_vdb.max_memory = a->max_memory;
        a->to_vdb.progress = on_progress;
        a->to_vdb.progress_user = &progress;
        a->to_vdb.report = on_dropped;
        a->to_vdb.report_user = &dropped;
        /* The reader is opened here, with the command's read options
         * (--max-memory bounds what it decodes). */
        svdag_reader *reader = NULL;
        r = svdag_reader_open_file(a->input, &a->read_options, &reader, &error);
        if (r == SVDAG_OK) {
            double read_seconds = cli_now_seconds() - start;
            r = svdag_vdb_from_reader(reader, output->path, &a->to_vdb, &stats, &error);
            stats.read_seconds += read_seconds;
            svdag_reader_close(reader);
        } else {
            /* Worded as the converter words its own failures: the file first. */
            char text[2 * sizeof error.message];
            const char *detail = error.result == r ? error.message : "";
            size_t length;
            if (detail[0] && strcmp(detail, svdag_result_string(r)) != 0)
                snprintf(text, sizeof text, "%s: %s: %.255s", a->input, svdag_result_string(r),
                         detail);
            else
                snprintf(text, sizeof text, "%s: %s", a->input, svdag_result_string(r));
            /* A long path truncates the message; that is fine. */
            length = strlen(text);
            if (length >= sizeof error.message) length = sizeof error.message - 1;
            memcpy(error.message, text, length);
            error.message[length] = '\0';
            error.result = r;
        }
    }
    cli_ticker_stop(progress.ticker);
    if (progress.stage) cli_progress_end(&progress.bar);
    if (r != SVDAG_OK) {
        cli_output_abort(output);
        code = report_failure(a, r, &error, &dropped);
        free_dropped(&dropped);
        return code;
    }
    code = cli_output_commit("convert", output);
    if (code == 0) print_summary(a, &stats, cli_now_seconds() - start, to_vdb, &dropped);
    free_dropped(&dropped);
    return code;
}

int cmd_convert(int argc, char **argv) {
    convert_arguments a;
    char in_ext[16], out_ext[16];
    int code;

    memset(&a, 0, sizeof a);
    a.max_memory = cli_default_max_memory();
    a.read_options.struct_size = sizeof a.read_options;
    svdag_vdb_to_svdag_options_init(&a.to_svdag);
    svdag_vdb_from_svdag_options_init(&a.to_vdb);
    a.write.struct_size = sizeof a.write;
    a.to_svdag.write = &a.write;
    code = parse_arguments(argc, argv, &a);
    if (code < 0) return CLI_EXIT_OK;
    if (code != 0) return code;
    if (a.list) {
        if (!a.input || a.output) return cli_usage_error("convert", "--list takes one VDB file");
        return is_openvdb_file(a.input) ? run_isolated(&a, list_work, &a) : list_grids(&a);
    }
    if (!a.input || !a.output)
        return cli_usage_error("convert", "an input and an output file are required");
    /* A FIFO given as input would block the readers; refused first. */
    if ((code = cli_check_regular_input("convert", a.input)) != CLI_EXIT_OK) return code;
    cli_extension(a.input, in_ext, sizeof in_ext);
    cli_extension(a.output, out_ext, sizeof out_ext);
    if ((strcmp(in_ext, "vdb") == 0 || strcmp(in_ext, "nvdb") == 0) &&
        strcmp(out_ext, "svdag") == 0) {
        code = cli_output_begin("convert", a.output, &a.destination);
        if (code != 0) return code;
        if (!is_openvdb_file(a.input)) return convert_work(&a);
        code = run_isolated(&a, convert_work, &a);
        /* Whatever the child left (it commits or removes the folder
         * itself unless it was killed) goes. */
        cli_output_abort(&a.destination);
        return code;
    }
    if (strcmp(in_ext, "svdag") == 0 && strcmp(out_ext, "vdb") == 0) {
        if (a.have_grid_index || a.to_svdag.color_grid_name || a.to_svdag.scalar_grid_name ||
            a.have_color_index || a.have_scalar_index)
            return cli_usage_error("convert", "grid selection options apply to VDB input only");
        code = cli_output_begin("convert", a.output, &a.destination);
        return code ? code : convert_work(&a);
    }
    return cli_usage_error("convert",
                           "cannot tell the direction from '%s' -> '%s': use .vdb or .nvdb "
                           "-> .svdag, or .svdag -> .vdb",
                           a.input, a.output);
}
