/*
 * svdag convert - convert between .svdag and OpenVDB (.vdb) / NanoVDB (.nvdb)
 *
 * SYNOPSIS
 *   svdag convert IN.vdb|IN.nvdb OUT.svdag [--grid NAME] [--grid-index I]
 *               [--surface | --active | --threshold T]
 *               [--color-grid NAME [--color-grid-index I]] [--linear-color]
 *               [--scalar-grid NAME [--scalar-grid-index I]] [--no-attributes]
 *               [--depth D] [--counters per-node|per-pointer|none] [--lod]
 *               [--zstd [LEVEL]] [--threads N] [--quiet]
 *   svdag convert IN.svdag OUT.vdb [--grid NAME] [--mask] [--no-attributes]
 *               [--lod-grids N|all] [--compression default|none|zip|blosc]
 *               [--quiet]
 *   svdag convert --list IN.vdb|IN.nvdb
 *
 * DESCRIPTION
 *   The direction comes from the extensions: .vdb or .nvdb in and .svdag
 *   out, or .svdag in and .vdb out. (The VDB input's format is then taken
 *   from its magic bytes, so a NanoVDB file named .vdb works too.)
 *
 *   To .svdag: one grid is converted. --grid picks it by name, --grid-index
 *   by position (among the grids of that name when --grid is given, else
 *   among all grids, in the order of --list; OpenVDB's "name[N]" spelling
 *   works too). Without either, the first grid is taken. Which voxels:
 *     level sets        the surface voxels: active voxels <= 0 with a face
 *                       neighbour > 0 (a closed shell); --active for all
 *     fog volumes       active voxels with a value above --threshold T
 *                       (default 0); their value becomes a float scalar
 *                       attribute unless --no-attributes
 *     any other grid    the active voxels (bool, mask, int, vec3, points)
 *   Active tiles are expanded to voxels. --color-grid NAME adds the Vec3
 *   grid NAME (e.g. Cd) as an RGB8 sRGB color attribute (--linear-color: RGB
 *   float, linear); --scalar-grid NAME a float grid as a scalar attribute.
 *   The voxels' bounding-box minimum becomes the file's origin, the grid's
 *   transform svdag.transform and its voxel size svdag.voxel_size, so world
 *   positions survive the round trip (spec section 5.1).
 *
 *   To .vdb: the voxels become a BoolGrid (--mask: a MaskGrid, smaller, but
 *   pyopenvdb 10 cannot read it) with the file's transform; a color stream
 *   becomes a Vec3SGrid (sRGB decoded to linear), a one-channel stream a
 *   FloatGrid. --lod-grids N adds N coarser topology grids NAME_lod1.. (each
 *   halving the resolution), "all" down to the root.
 *
 *   --list prints one line per grid on stdout: index, name, [index among
 *   grids of that name], value type, class, active voxels, bounding box,
 *   voxel size and codec.
 *
 *   Progress goes to stderr when it is a terminal; a one-line summary too
 *   unless --quiet.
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
 *   --max-memory BYTES             decoded bytes IN.svdag may use (K, M, G, T
 *                                  suffixes; default 1024 x its size, 64 MiB
 *                                  to 64 GiB)
 *   --quiet, -q                    no summary, no progress
 *
 * EXIT STATUS
 *   0 converted; 1 usage (also: unknown extension); 2 I/O error; 3 the
 *   input is not a VDB/svdag file or is truncated/damaged; 4 runtime: no
 *   grid of that name or index, a grid type that cannot play the role
 *   asked (a color grid that is not Vec3, --surface on a non-float grid),
 *   no voxels selected, a grid too large for depth 21, out of memory; 5
 *   unsupported: NanoVDB codec or version, frustum transform.
 */
#include <errno.h>
#include <inttypes.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli_commands.h"
#include "cli_common.h"
#include "svdag.h"
#include "svdag_openvdb.h"

typedef struct convert_arguments {
    const char *input;
    const char *output;
    int list;
    int quiet;
    svdag_vdb_to_svdag_options to_svdag;
    svdag_svdag_to_vdb_options to_vdb;
    const char *grid_name;
    int have_grid_index;
    svdag_read_options read_options; /* an .svdag input: --max-memory */
} convert_arguments;

static void print_usage(FILE *out)
{
    fputs("usage: svdag convert IN.vdb|IN.nvdb OUT.svdag [--grid NAME] [--grid-index I]\n"
          "           [--surface|--active|--threshold T] [--color-grid NAME] [--linear-color]\n"
          "           [--scalar-grid NAME] [--no-attributes] [--depth D] [--counters MODE]\n"
          "           [--lod] [--zstd [LEVEL]] [--threads N] [--quiet]\n"
          "       svdag convert IN.svdag OUT.vdb [--grid NAME] [--mask] [--no-attributes]\n"
          "           [--lod-grids N|all] [--compression default|none|zip|blosc] [--quiet]\n"
          "           [--max-memory BYTES]\n"
          "       svdag convert --list IN.vdb|IN.nvdb\n",
          out);
}

/* Progress for both directions: one line per stage, terminal only. */
typedef struct progress_state {
    cli_progress bar;
    const char *stage;
    int quiet;
} progress_state;

static void on_progress(void *user, const char *stage, uint64_t done, uint64_t total)
{
    progress_state *p = user;
    if (p->stage != stage && (p->stage == NULL || strcmp(p->stage, stage) != 0)) {
        if (p->stage)
            cli_progress_end(&p->bar);
        cli_progress_begin(&p->bar, stage, total, p->quiet);
        p->stage = stage;
    }
    cli_progress_update(&p->bar, done);
}

static int parse_index(const char *option, const char *value, uint32_t *out)
{
    return cli_parse_u32("convert", option, value, 0, UINT32_MAX, out);
}

static int parse_arguments(int argc, char **argv, convert_arguments *a)
{
    int options_done = 0;
    for (int i = 1; i < argc; ++i) {
        const char *arg = argv[i];
        const char *value;
        int matched;
        if (options_done || !cli_is_option(arg)) {
            if (!a->input)
                a->input = arg;
            else if (!a->output)
                a->output = arg;
            else
                return cli_usage_error("convert", "unexpected argument '%s'", arg);
            continue;
        }
        if (strcmp(arg, "--") == 0) {
            options_done = 1;
        } else if (strcmp(arg, "--help") == 0 || strcmp(arg, "-h") == 0) {
            print_usage(stdout);
            return -1;
        } else if (strcmp(arg, "--quiet") == 0 || strcmp(arg, "-q") == 0) {
            a->quiet = 1;
        } else if (strcmp(arg, "--list") == 0) {
            a->list = 1;
        } else if (strcmp(arg, "--surface") == 0) {
            a->to_svdag.voxels = SVDAG_VDB_VOXELS_SURFACE;
        } else if (strcmp(arg, "--active") == 0) {
            a->to_svdag.voxels = SVDAG_VDB_VOXELS_ACTIVE;
        } else if (strcmp(arg, "--linear-color") == 0) {
            a->to_svdag.color_format = SVDAG_VDB_COLOR_LINEAR_F32;
        } else if (strcmp(arg, "--no-attributes") == 0) {
            a->to_svdag.attribute = SVDAG_VDB_ATTRIBUTE_NONE;
            a->to_vdb.no_attributes = 1;
        } else if (strcmp(arg, "--lod") == 0) {
            a->to_svdag.attribute_mode = SVDAG_ATTRIBUTES_LOD;
        } else if (strcmp(arg, "--mask") == 0) {
            a->to_vdb.topology = SVDAG_VDB_TOPOLOGY_MASK;
        } else if ((matched = cli_max_memory_option("convert", argc, argv, &i,
                                                    &a->read_options)) != 0) {
            if (matched < 0)
                return CLI_EXIT_USAGE;
        } else if ((matched = cli_zstd_option("convert", argc, argv, &i,
                                              &a->to_svdag.write.zstd_level)) != 0) {
            if (matched < 0)
                return CLI_EXIT_USAGE;
            a->to_svdag.write.codec = SVDAG_CODEC_ZSTD;
        } else if ((matched = cli_option_value("convert", argc, argv, &i, "--grid", &value)) != 0) {
            if (matched < 0)
                return CLI_EXIT_USAGE;
            a->grid_name = value;
        } else if ((matched = cli_option_value("convert", argc, argv, &i, "--grid-index",
                                               &value)) != 0) {
            if (matched < 0 || parse_index("--grid-index", value, &a->to_svdag.grid_index) != 0)
                return CLI_EXIT_USAGE;
            a->have_grid_index = 1;
        } else if ((matched = cli_option_value("convert", argc, argv, &i, "--color-grid",
                                               &value)) != 0) {
            if (matched < 0)
                return CLI_EXIT_USAGE;
            a->to_svdag.color_grid_name = value;
        } else if ((matched = cli_option_value("convert", argc, argv, &i, "--color-grid-index",
                                               &value)) != 0) {
            if (matched < 0 ||
                parse_index("--color-grid-index", value, &a->to_svdag.color_grid_index) != 0)
                return CLI_EXIT_USAGE;
        } else if ((matched = cli_option_value("convert", argc, argv, &i, "--scalar-grid",
                                               &value)) != 0) {
            if (matched < 0)
                return CLI_EXIT_USAGE;
            a->to_svdag.scalar_grid_name = value;
        } else if ((matched = cli_option_value("convert", argc, argv, &i, "--scalar-grid-index",
                                               &value)) != 0) {
            if (matched < 0 ||
                parse_index("--scalar-grid-index", value, &a->to_svdag.scalar_grid_index) != 0)
                return CLI_EXIT_USAGE;
        } else if ((matched = cli_option_value("convert", argc, argv, &i, "--threshold",
                                               &value)) != 0) {
            char *end = NULL;
            if (matched < 0)
                return CLI_EXIT_USAGE;
            errno = 0;
            a->to_svdag.threshold = strtod(value, &end);
            if (end == value || *end != '\0' || errno == ERANGE)
                return cli_usage_error("convert", "--threshold needs a number, not '%s'", value);
            a->to_svdag.voxels = SVDAG_VDB_VOXELS_THRESHOLD;
        } else if ((matched = cli_option_value("convert", argc, argv, &i, "--depth", &value)) != 0) {
            if (matched < 0 || cli_parse_u32("convert", "--depth", value, 2, 21,
                                             &a->to_svdag.depth) != 0)
                return CLI_EXIT_USAGE;
        } else if ((matched = cli_option_value("convert", argc, argv, &i, "--threads",
                                               &value)) != 0) {
            if (matched < 0 || cli_parse_u32("convert", "--threads", value, 1, 1024,
                                             &a->to_svdag.thread_count) != 0)
                return CLI_EXIT_USAGE;
        } else if ((matched = cli_option_value("convert", argc, argv, &i, "--counters",
                                               &value)) != 0) {
            if (matched < 0)
                return CLI_EXIT_USAGE;
            if (strcmp(value, "per-node") == 0)
                a->to_svdag.counters = SVDAG_COUNTERS_PER_NODE;
            else if (strcmp(value, "per-pointer") == 0)
                a->to_svdag.counters = SVDAG_COUNTERS_PER_POINTER;
            else if (strcmp(value, "none") == 0)
                a->to_svdag.counters = SVDAG_COUNTERS_NONE;
            else
                return cli_usage_error("convert", "unknown --counters mode '%s'", value);
        } else if ((matched = cli_option_value("convert", argc, argv, &i, "--lod-grids",
                                               &value)) != 0) {
            if (matched < 0)
                return CLI_EXIT_USAGE;
            if (strcmp(value, "all") == 0)
                a->to_vdb.lod_levels = UINT32_MAX;
            else if (cli_parse_u32("convert", "--lod-grids", value, 0, 21, &a->to_vdb.lod_levels) != 0)
                return CLI_EXIT_USAGE;
        } else if ((matched = cli_option_value("convert", argc, argv, &i, "--compression",
                                               &value)) != 0) {
            if (matched < 0)
                return CLI_EXIT_USAGE;
            if (strcmp(value, "default") == 0)
                a->to_vdb.compression = SVDAG_VDB_COMPRESSION_DEFAULT;
            else if (strcmp(value, "none") == 0)
                a->to_vdb.compression = SVDAG_VDB_COMPRESSION_NONE;
            else if (strcmp(value, "zip") == 0)
                a->to_vdb.compression = SVDAG_VDB_COMPRESSION_ZIP;
            else if (strcmp(value, "blosc") == 0)
                a->to_vdb.compression = SVDAG_VDB_COMPRESSION_BLOSC;
            else
                return cli_usage_error("convert", "unknown --compression '%s'", value);
        } else {
            return cli_usage_error("convert", "unknown option '%s'", arg);
        }
    }
    return 0;
}

static int report_failure(svdag_vdb_result r, const svdag_vdb_error *error)
{
    cli_error("convert", NULL, "%s", error->message[0] ? error->message : svdag_vdb_result_string(r));
    return svdag_vdb_exit_code(r, error->svdag.result);
}

static const char *class_name(svdag_vdb_grid_class c)
{
    switch (c) {
    case SVDAG_VDB_CLASS_LEVEL_SET: return "level-set";
    case SVDAG_VDB_CLASS_FOG_VOLUME: return "fog-volume";
    case SVDAG_VDB_CLASS_STAGGERED: return "staggered";
    case SVDAG_VDB_CLASS_OTHER: return "other";
    default: return "unknown";
    }
}

static int list_grids(const char *path)
{
    svdag_vdb_grid_list *list = NULL;
    svdag_vdb_error error;
    const svdag_vdb_result r = svdag_vdb_list_grids(path, &list, &error);
    if (r != SVDAG_VDB_OK)
        return report_failure(r, &error);
    for (size_t g = 0; g < svdag_vdb_grid_list_count(list); ++g) {
        const svdag_vdb_grid_info *info = svdag_vdb_grid_list_get(list, g);
        printf("%" PRIu32 " ", info->index);
        cli_text_escaped(stdout, info->name, strlen(info->name));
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
        if (info->codec[0])
            printf(" codec=%s", info->codec);
        putchar('\n');
    }
    svdag_vdb_grid_list_free(list);
    return CLI_EXIT_OK;
}

int cmd_convert(int argc, char **argv)
{
    convert_arguments a;
    char in_ext[16], out_ext[16];
    progress_state progress;
    svdag_vdb_convert_stats stats;
    svdag_vdb_error error;
    svdag_vdb_result r;
    double start;
    int code;

    memset(&a, 0, sizeof a);
    a.read_options.struct_size = sizeof a.read_options;
    code = parse_arguments(argc, argv, &a);
    if (code < 0)
        return CLI_EXIT_OK;
    if (code != 0)
        return code;
    if (a.list) {
        if (!a.input || a.output)
            return cli_usage_error("convert", "--list takes one VDB file");
        return list_grids(a.input);
    }
    if (!a.input || !a.output)
        return cli_usage_error("convert", "an input and an output file are required");
    /* A FIFO given as input would block the readers; refused first. */
    if ((code = cli_check_regular_input("convert", a.input)) != CLI_EXIT_OK)
        return code;

    memset(&progress, 0, sizeof progress);
    progress.quiet = a.quiet;
    cli_extension(a.input, in_ext, sizeof in_ext);
    cli_extension(a.output, out_ext, sizeof out_ext);
    start = cli_now_seconds();
    if ((strcmp(in_ext, "vdb") == 0 || strcmp(in_ext, "nvdb") == 0) &&
        strcmp(out_ext, "svdag") == 0) {
        a.to_svdag.grid_name = a.grid_name;
        a.to_svdag.progress = on_progress;
        a.to_svdag.progress_user = &progress;
        r = svdag_vdb_to_svdag(a.input, a.output, &a.to_svdag, &stats, &error);
    } else if (strcmp(in_ext, "svdag") == 0 && strcmp(out_ext, "vdb") == 0) {
        if (a.have_grid_index || a.to_svdag.color_grid_name || a.to_svdag.scalar_grid_name)
            return cli_usage_error("convert", "grid selection options apply to VDB input only");
        a.to_vdb.grid_name = a.grid_name;
        a.to_vdb.progress = on_progress;
        a.to_vdb.progress_user = &progress;
        /* The reader is opened here, with the command's read options. */
        svdag_reader *reader = NULL;
        svdag_error read_error;
        svdag_result opened = svdag_reader_open_file(a.input, &a.read_options, &reader, &read_error);
        if (opened != SVDAG_OK) {
            cli_error_result("convert", a.input, opened, &read_error);
            return cli_exit_code_for_result(opened);
        }
        stats.read_seconds = cli_now_seconds() - start;
        r = svdag_reader_to_vdb(reader, a.output, &a.to_vdb, &stats, &error);
        svdag_reader_close(reader);
    } else {
        return cli_usage_error("convert",
                               "cannot tell the direction from '%s' -> '%s': use .vdb or .nvdb "
                               "-> .svdag, or .svdag -> .vdb",
                               a.input, a.output);
    }
    if (progress.stage)
        cli_progress_end(&progress.bar);
    if (r != SVDAG_VDB_OK)
        return report_failure(r, &error);
    if (!a.quiet) {
        static const char *const attribute_names[] = {"none", "color", "scalar"};
        fprintf(stderr,
                "svdag convert: %s -> %s: %" PRIu64 " voxels, depth %" PRIu32
                ", origin %d %d %d, attribute %s",
                cli_basename(a.input), cli_basename(a.output), stats.voxel_count, stats.depth,
                stats.origin[0], stats.origin[1], stats.origin[2],
                attribute_names[stats.has_attribute >= 0 && stats.has_attribute <= 2
                                    ? stats.has_attribute
                                    : 0]);
        if (stats.grid_count)
            fprintf(stderr, ", %" PRIu32 " grid%s", stats.grid_count, stats.grid_count == 1 ? "" : "s");
        fprintf(stderr, ", %.2f s (reading %.2f s)\n", cli_now_seconds() - start,
                stats.read_seconds);
    }
    return CLI_EXIT_OK;
}
