/*
 * svdag voxelize - voxelize a textured mesh or a colored point cloud
 *
 * SYNOPSIS
 *   svdag voxelize INPUT OUTPUT [--resolution N | --depth D]
 *                  [--parts none|per-mesh|per-material] [--part-depths D,D,...]
 *                  [--samples K] [--color-query overlap|embree] [--normals]
 *                  [--no-colors] [--linear] [--texture FILE] [--counters per-node|per-pointer|none]
 *                  [--lod] [--zstd [LEVEL]] [--transport] [--threads N] [--max-memory SIZE]
 *                  [--format text|json] [--progress] [--quiet]
 *
 * DESCRIPTION
 *   Reads a mesh (glTF 2.0 .gltf/.glb, OBJ+MTL, PLY with faces, or another
 *   format Assimp reads) or a PLY point cloud (vertices with red, green,
 *   blue and no faces), voxelizes it into a grid of N voxels per axis fitted
 *   to the scene's bounding box with one uniform voxel size, and writes the
 *   sparse voxel DAG to OUTPUT atomically.
 *   Meshes are voxelized conservatively: every voxel a triangle touches is
 *   set, so closed meshes give closed shells. Each voxel's color is the
 *   average of K closest-surface-point samples inside it (base-color
 *   texture filtered at the voxel's footprint, times the material's color
 *   factor and vertex colors), stored as RGB8 sRGB (or linear with
 *   --linear). A point cloud's points are splatted into their voxels and
 *   the colors of the points in one voxel averaged.
 *   With --parts, each mesh instance or material is voxelized on its own
 *   (no color bleeds between parts where they share a voxel) and the parts
 *   are merged into one DAG that shares nodes between them.
 *   Metadata: svdag.generator, svdag.source, svdag.voxel_size,
 *   svdag.transform (index to world), svdag.color_space, mesh.parts,
 *   mesh.samples, mesh.part.N.name.
 *   Warnings (missing material libraries or textures, textures too large to
 *   decode: the material color is used) and a summary go to stderr; a
 *   progress bar too when it is a terminal.
 *   Before voxelizing, the work is estimated from the triangles' areas: a
 *   job estimated above 1 GiB prints its estimate (voxels, memory), and one
 *   above --max-memory is refused at once (exit 4) rather than run.
 *
 * OPTIONS
 *   --resolution N     grid of N voxels per axis, rounded up to a power of
 *                      2 (2..2097152; the smallest grid is 4, one brick).
 *                      Default 1024.
 *   --depth D          grid of 2^D voxels per axis, 2..21.
 *   --parts MODE       none (default), per-mesh or per-material.
 *   --part-depths LIST comma-separated depth per part (0 = the file's),
 *                      for parts at lower resolution.
 *   --samples K        color samples per voxel, 1..64 (default 4).
 *   --color-query Q    how a sample finds its closest surface point:
 *                      overlap (default) among the triangles that overlap
 *                      the voxel, or embree (Embree point query over the
 *                      whole part; same colors, slower).
 *   --normals          store the surface normal too: 6 u8 channels
 *                      r g b nx ny nz, generic semantic (one stream).
 *   --no-colors        geometry only (fastest). A mesh with nothing to colour
 *                      it (no material, texture or vertex colour, no
 *                      --texture) is stored so too, with a note: one
 *                      uniform colour per voxel would say nothing.
 *   --linear           store linear-light RGB8 instead of sRGB.
 *   --texture FILE     base-color texture for materials without one (an OBJ
 *                      without MTL, e.g. spot).
 *   --counters MODE    per-node (default), per-pointer, or none (implies
 *                      --no-colors).
 *   --lod              one attribute per octree node.
 *   --zstd [LEVEL]     compress level and attribute sections with zstd,
 *                      LEVEL 1..22 (default 3, fast; 19 for archives).
 *   --transport        store the geometry in its transport form (spec 7.5,
 *                      occupancy-coded levels): the smallest file; readers
 *                      rebuild the DAG on open.
 *   --format text|json the summary as text on stderr or JSON on stdout.
 *   --progress         progress also when stderr is not a terminal.
 *   --threads N        threads (default: all processors).
 *   --max-memory SIZE  bound on the memory of voxelizing and building, e.g.
 *                      8G or 512M (K, M, G, T: powers of 1024), or none.
 *                      Default: half of the physical memory. Decoded
 *                      textures are bounded separately (4 GiB together).
 *   --quiet, -q        no warnings summary, no progress.
 *
 * EXIT STATUS
 *   0 written; 1 usage; 2 I/O error (input missing or unreadable, output
 *   not writable); 3 invalid input (does not parse, declares more data
 *   than it holds, empty scene); 4 runtime error (above --max-memory, out
 *   of memory); 5 unsupported.
 */
#include <inttypes.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "cli_commands.h"
#include "cli_common.h"
#include "cli_options.h"
#include "cli_limits.h"
#include "cli_output.h"
#include "svdag.h"
#include "svdag_mesh.h"

#define MAX_PART_DEPTHS 4096

typedef struct voxelize_options {
    const char *input;
    const char *output;
    const char *texture;
    uint32_t depth;
    uint32_t resolution; /* --resolution as given */
    int have_depth, have_resolution;
    svdag_mesh_parts parts;
    uint32_t samples;
    svdag_mesh_color_query color_query;
    int normals;
    int no_colors;
    int linear;
    svdag_counter_mode counters;
    svdag_attribute_mode attribute_mode;
    int zstd;
    int zstd_level;
    int transport;
    uint32_t threads;
    int quiet;
    int json;
    uint64_t max_memory;
    uint32_t *part_depths;
    size_t part_depth_count;
} voxelize_options;

/* The format's smallest grid is one 4^3 brick (depth 2). */
static uint32_t depth_for_resolution(uint32_t resolution) {
    uint32_t depth = 2;
    while (depth < 21 && ((uint32_t)1 << depth) < resolution) ++depth;
    return depth;
}

static int parse_resolution(const char *command, const cli_option *option, const char *value,
                            void *base) {
    voxelize_options *options = base;
    (void)command;
    (void)option;
    (void)value;
    options->depth = depth_for_resolution(options->resolution);
    if (options->resolution != 1u << options->depth)
        fprintf(stderr,
                "svdag voxelize: note: --resolution %u rounded up to %u (the grid is a power of "
                "2, at least 4)\n",
                (unsigned)options->resolution, 1u << options->depth);
    return 0;
}

static int parse_part_depths(const char *command, const cli_option *option, const char *text,
                             void *base) {
    voxelize_options *options = base;
    const char *p = text;
    free(options->part_depths);
    options->part_depth_count = 0;
    options->part_depths = calloc(MAX_PART_DEPTHS, sizeof *options->part_depths);
    if (!options->part_depths) return cli_option_error(command, option, "needs memory");
    while (*p) {
        char *end = NULL;
        unsigned long v = strtoul(p, &end, 10);
        /* 0 is the file's depth; a part's own grid is at least one brick. */
        if (end == p || v == 1 || v > 21 || options->part_depth_count >= MAX_PART_DEPTHS)
            return cli_option_error(
                command, option, "wants depths 2..21 (0: the file's) separated by commas, got '%s'",
                text);
        options->part_depths[options->part_depth_count++] = (uint32_t)v;
        p = end;
        if (*p == ',')
            ++p;
        else if (*p)
            return cli_option_error(command, option, "has an unexpected '%c' in '%s'", *p, text);
    }
    return 0;
}

static const char *const parts_names[] = {"none", "per-mesh", "per-material", NULL};
static const int parts_values[] = {SVDAG_MESH_PARTS_NONE, SVDAG_MESH_PARTS_PER_MESH,
                                   SVDAG_MESH_PARTS_PER_MATERIAL};
static const char *const query_names[] = {"overlap", "embree", NULL};
static const int query_values[] = {SVDAG_MESH_COLOR_QUERY_OVERLAP, SVDAG_MESH_COLOR_QUERY_EMBREE};
_Static_assert(sizeof(svdag_mesh_parts) == sizeof(int), "stored through an int field");
_Static_assert(sizeof(svdag_mesh_color_query) == sizeof(int), "stored through an int field");

#define FIELD(member) CLI_FIELD(voxelize_options, member)
static const cli_option voxelize_rows[] = {
    {.name = "--resolution",
     .kind = CLI_OPTION_UINT,
     .field = FIELD(resolution),
     .seen = FIELD(have_resolution),
     .metavar = "N",
     .min = 2,
     .max = 1u << 21,
     .parse = parse_resolution,
     .help = "voxels per axis over the scene's longest side, rounded up to a power of 2, at "
             "least 4 (said on stderr when it rounds)",
     .default_text = "1024"},
    {.name = "--depth",
     .kind = CLI_OPTION_UINT,
     .field = FIELD(depth),
     .seen = FIELD(have_depth),
     .metavar = "D",
     .min = 2,
     .max = 21,
     .help = "grid of 2^D voxels per axis",
     .default_text = "10"},
    {.name = "--parts",
     .kind = CLI_OPTION_ENUM,
     .field = FIELD(parts),
     .metavar = "MODE",
     .choices = parts_names,
     .choice_values = parts_values,
     .help = "none, per-mesh or per-material: voxelize each mesh instance or material on its "
             "own, merged in one DAG",
     .default_text = "none"},
    {.name = "--part-depths",
     .kind = CLI_OPTION_CUSTOM,
     .metavar = "D,D,..",
     .parse = parse_part_depths,
     .help = "comma-separated depth per part, each 0 (the file's depth) or 2..21, for parts at a "
             "lower resolution"},
    {.name = "--samples",
     .kind = CLI_OPTION_UINT,
     .field = FIELD(samples),
     .metavar = "K",
     .min = 1,
     .max = 64,
     .help = "colour samples averaged per voxel",
     .default_text = "4"},
    {.name = "--color-query",
     .kind = CLI_OPTION_ENUM,
     .field = FIELD(color_query),
     .metavar = "Q",
     .choices = query_names,
     .choice_values = query_values,
     .help = "how a colour sample finds its closest surface point: overlap (among the "
             "triangles overlapping the voxel) or embree (Embree point query, same colours, "
             "slower)",
     .default_text = "overlap"},
    {.name = "--normals",
     .kind = CLI_OPTION_FLAG,
     .field = FIELD(normals),
     .help = "also store the surface normal: 6 u8 channels r g b nx ny nz in one stream"},
    {.name = "--no-colors",
     .kind = CLI_OPTION_FLAG,
     .field = FIELD(no_colors),
     .help = "geometry only (fastest); a mesh with no material, texture or vertex colour is "
             "written so anyway (a note says so)"},
    {.name = "--geometry-only",
     .kind = CLI_OPTION_FLAG,
     .field = FIELD(no_colors),
     .flags = CLI_OPTION_ALIAS,
     .help = "the same as --no-colors"},
    {.name = "--linear",
     .kind = CLI_OPTION_FLAG,
     .field = FIELD(linear),
     .help = "store linear-light RGB8 instead of sRGB"},
    {.name = "--texture",
     .kind = CLI_OPTION_STRING,
     .field = FIELD(texture),
     .metavar = "FILE",
     .help = "base-colour image for materials without one"},
    CLI_OPTION_COUNTERS(voxelize_options, counters,
                        "per-node, per-pointer, or none (implies --no-colors)"),
    CLI_OPTION_LOD(voxelize_options, attribute_mode,
                   "one attribute per octree node (level of detail)"),
    CLI_OPTION_ZSTD(voxelize_options, zstd_level, zstd),
    CLI_OPTION_TRANSPORT(
        voxelize_options, transport,
        "store the geometry in its transport form (spec 7.5): coded level by level, the "
        "smallest file; readers rebuild the DAG on open (needs required-feature bit 5)"),
    CLI_OPTION_THREADS(voxelize_options, threads, 256, "threads", "all processors"),
    {.name = "--max-memory",
     .kind = CLI_OPTION_SIZE,
     .field = FIELD(max_memory),
     .metavar = "SIZE",
     .help = "bound on voxelizing and building, bytes with K, M, G, T (powers of 1024) or none",
     .default_text = "half the physical memory"},
    CLI_OPTION_FORMAT(voxelize_options, json),
    CLI_OPTION_PROGRESS,
    CLI_OPTION_QUIET(voxelize_options, quiet, "no warnings, summary or progress"),
    {0},
};
#undef FIELD

static const cli_command_spec voxelize_spec = {
    .name = "voxelize",
    .arguments = "INPUT OUTPUT",
    .description = "Voxelizes INPUT, a mesh (.gltf, .glb, .obj, .ply, ...) or a PLY point cloud\n"
                   "(vertices with red, green, blue and no faces), into OUTPUT (.svdag).",
    .min_positionals = 2,
    .max_positionals = 2,
    .missing = "needs INPUT and OUTPUT",
};

static int parse_arguments(int argc, char **argv, voxelize_options *options) {
    memset(options, 0, sizeof *options);
    options->depth = 10;
    options->samples = 4;
    options->max_memory = cli_default_max_memory();
    const cli_option_group groups[] = {{voxelize_rows, options, NULL}};
    const char *files[2];
    int status = cli_options_parse(&voxelize_spec, groups, 1, argc, argv, files, NULL);
    if (status != 0) return status;
    options->input = files[0];
    options->output = files[1];
    if (options->have_depth && options->have_resolution)
        return cli_usage_error("voxelize", "give --depth or --resolution, not both");
    if (options->counters == SVDAG_COUNTERS_NONE) {
        if (options->attribute_mode == SVDAG_ATTRIBUTES_LOD)
            return cli_usage_error("voxelize", "--lod needs counters (not --counters none)");
        options->no_colors = 1;
    }
    if (options->no_colors && options->normals)
        return cli_usage_error("voxelize", "--normals needs colors (not --no-colors)");
    return 0;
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
        if (length == 0) {
            *s++ = '?';
            continue;
        }
        s += length;
    }
}

typedef struct progress_state {
    cli_progress bar;
    uint32_t part_count;
    uint32_t current_part;
    char label[64];
} progress_state;

static void on_progress(void *user, uint32_t part, uint64_t done, uint64_t total) {
    progress_state *p = user;
    p->current_part = part;
    if (p->part_count > 1)
        snprintf(p->label, sizeof p->label, "voxelizing part %u/%u", part + 1, p->part_count);
    p->bar.label = p->label;
    p->bar.total = total;
    cli_progress_update(&p->bar, done);
}

/* Large jobs say what they will take before they start (and svdag_mesh_build
 * refuses one above --max-memory with the same figures). */
static void announce_estimate(const svdag_mesh_scene *scene,
                              const svdag_mesh_voxelize_options *vox_options,
                              const voxelize_options *options) {
    svdag_mesh_estimate estimate;
    char memory[32];
    if (options->quiet || svdag_mesh_estimate_build(scene, vox_options, &estimate) != SVDAG_OK)
        return;
    if (estimate.memory_bytes < ((uint64_t)1 << 30)) return;
    cli_format_bytes((double)estimate.memory_bytes, memory, sizeof memory);
    fprintf(stderr, "svdag voxelize: %s: at %u^3 about %.3g voxels, about %s of memory\n",
            options->input, 1u << options->depth, (double)estimate.voxel_count, memory);
}

static uint32_t online_processors(void) {
    long n = sysconf(_SC_NPROCESSORS_ONLN);
    return n < 1 ? 1u : n > 256 ? 256u : (uint32_t)n;
}

static int exit_code_for(svdag_result r) {
    switch (r) {
    case SVDAG_OK: return CLI_EXIT_OK;
    case SVDAG_ERR_IO: return CLI_EXIT_IO;
    case SVDAG_ERR_MALFORMED:
    case SVDAG_ERR_TRUNCATED:
    case SVDAG_ERR_NOT_FOUND: return CLI_EXIT_INVALID;
    case SVDAG_ERR_INVALID_ARGUMENT: return CLI_EXIT_USAGE;
    /* The data does not fit the memory the user allows: not a bad file. */
    case SVDAG_ERR_LIMIT_EXCEEDED: return CLI_EXIT_RUNTIME;
    default: return cli_exit_code_for_result(r);
    }
}

/* Non-zero when nothing in the scene gives it colour: no texture, only the
 * placeholder material of a file without materials, and no vertex colour
 * (the surface at each triangle's first vertex is the material's colour). */
static int mesh_is_colorless(const svdag_mesh_scene *scene, const svdag_mesh_scene_info *info) {
    if (info->is_point_cloud || info->texture_count || info->missing_texture_count) return 0;
    for (uint32_t m = 0; m < info->material_count; ++m) {
        svdag_mesh_material_info material;
        memset(&material, 0, sizeof material);
        if (svdag_mesh_get_material(scene, m, &material) != SVDAG_OK || material.from_source)
            return 0;
    }
    for (uint32_t mesh = 0; mesh < info->mesh_count; ++mesh) {
        svdag_mesh_geometry geometry;
        svdag_mesh_material_info material;
        memset(&material, 0, sizeof material);
        if (svdag_mesh_get_geometry(scene, mesh, &geometry) != SVDAG_OK ||
            svdag_mesh_get_material(scene, geometry.material, &material) != SVDAG_OK)
            return 0;
        for (uint32_t t = 0; t < geometry.triangle_count; ++t) {
            svdag_mesh_surface surface;
            if (svdag_mesh_surface_at(scene, mesh, t, 0.0f, 0.0f, 0.0f, &surface) != SVDAG_OK)
                return 0;
            for (int c = 0; c < 4; ++c)
                if (surface.base_color[c] != material.base_color[c]) return 0;
        }
    }
    return 1;
}

int cmd_voxelize(int argc, char **argv) {
    voxelize_options options;
    svdag_mesh_load_options load_options;
    svdag_mesh_voxelize_options vox_options;
    svdag_builder_options builder_options = {.struct_size = sizeof builder_options};
    svdag_write_options write_options = {.struct_size = sizeof write_options};
    svdag_mesh_scene_info info;
    svdag_mesh_stats stats;
    svdag_build_stats build_stats = {.struct_size = sizeof build_stats};
    svdag_mesh_scene *scene = NULL;
    svdag_builder *builder = NULL;
    svdag_error error;
    svdag_result r;
    progress_state progress;
    cli_output output;
    char generator[64];
    char *source;
    struct stat st;
    uint64_t file_size = 0;
    double start = cli_now_seconds(), loaded, built;
    int status = parse_arguments(argc, argv, &options);
    if (status != 0) {
        free(options.part_depths);
        return status < 0 ? CLI_EXIT_OK : status;
    }
    /* A FIFO as input would block the importers; refused first. */
    if ((status = cli_check_regular_input("voxelize", options.input)) != CLI_EXIT_OK) {
        free(options.part_depths);
        return status;
    }

    memset(&error, 0, sizeof error);
    svdag_mesh_load_options_init(&load_options);
    load_options.texture_override = options.texture;
    r = svdag_mesh_load(options.input, &load_options, &scene, &error);
    if (r != SVDAG_OK) {
        cli_error("voxelize", NULL, "%s",
                  error.message[0] ? error.message : svdag_result_string(r));
        free(options.part_depths);
        return exit_code_for(r);
    }
    loaded = cli_now_seconds();
    svdag_mesh_scene_get_info(scene, &info);
    if (!options.quiet) {
        for (uint32_t i = 0; i < svdag_mesh_warning_count(scene); ++i)
            fprintf(stderr, "svdag voxelize: %s: warning: %s\n", options.input,
                    svdag_mesh_warning(scene, i));
        if (info.degenerate_count)
            fprintf(stderr,
                    "svdag voxelize: %s: warning: skipped %" PRIu64
                    " degenerate %s (zero area or non-finite)\n",
                    options.input, info.degenerate_count,
                    info.is_point_cloud ? "points" : "triangles");
    }

    /* A mesh with nothing to colour it would get one uniform colour for
     * every voxel: bytes that say nothing. It is stored as geometry only. */
    if (!options.no_colors && !options.normals && !options.texture &&
        mesh_is_colorless(scene, &info)) {
        options.no_colors = 1;
        if (!options.quiet)
            fprintf(stderr,
                    "svdag voxelize: %s: note: the mesh has no colours (no material, "
                    "texture or vertex colour): written without a colour stream "
                    "(--texture FILE gives it one)\n",
                    options.input);
    }

    svdag_mesh_voxelize_options_init(&vox_options);
    vox_options.depth = options.depth;
    vox_options.parts = options.parts;
    vox_options.part_depths = options.part_depths;
    vox_options.part_depth_count = options.part_depth_count;
    vox_options.samples = options.samples;
    vox_options.color_query = options.color_query;
    vox_options.geometry_only = options.no_colors;
    vox_options.normals = options.normals;
    vox_options.linear_colors = options.linear;
    vox_options.thread_count = options.threads;
    vox_options.max_memory = options.max_memory;
    announce_estimate(scene, &vox_options, &options);
    memset(&progress, 0, sizeof progress);
    progress.part_count = svdag_mesh_part_count(scene, options.parts);
    snprintf(progress.label, sizeof progress.label, "voxelizing");
    cli_progress_begin(&progress.bar, progress.label, 0, options.quiet);
    vox_options.progress = on_progress;
    vox_options.progress_user = &progress;

    memset(&builder_options, 0, sizeof builder_options);

    builder_options.struct_size = sizeof builder_options;
    builder_options.counters = options.counters;
    builder_options.attribute_mode = options.attribute_mode;
    builder_options.thread_count = options.threads ? options.threads : online_processors();
    source = malloc(strlen(cli_basename(options.input)) + 1);
    if (!source) {
        svdag_mesh_scene_destroy(scene);
        free(options.part_depths);
        cli_error("voxelize", NULL, "out of memory");
        return CLI_EXIT_RUNTIME;
    }
    strcpy(source, cli_basename(options.input));
    sanitize_utf8(source);
    r = svdag_mesh_build(scene, &vox_options, &builder_options, source, &builder, &stats, &error);
    free(source);
    cli_progress_end(&progress.bar);
    free(options.part_depths);
    if (r != SVDAG_OK) {
        cli_error("voxelize", options.input, "%s",
                  error.message[0] ? error.message : svdag_result_string(r));
        svdag_mesh_scene_destroy(scene);
        return exit_code_for(r);
    }
    snprintf(generator, sizeof generator, "svdag %s voxelize", svdag_version_string());
    r = svdag_builder_set_metadata(builder, "svdag.generator", generator);
    if (r == SVDAG_OK) r = svdag_builder_build(builder);
    built = cli_now_seconds();
    memset(&write_options, 0, sizeof write_options);
    write_options.struct_size = sizeof write_options;
    write_options.geometry = options.transport ? SVDAG_GEOMETRY_TRANSPORT : SVDAG_GEOMETRY_DAG;
    if (options.zstd) {
        write_options.codec = SVDAG_CODEC_ZSTD;
        write_options.zstd_level = options.zstd_level;
    }
    if (r == SVDAG_OK) {
        status = cli_output_begin("voxelize", options.output, &output);
        if (status != 0) {
            svdag_builder_destroy(builder);
            svdag_mesh_scene_destroy(scene);
            return status;
        }
        r = svdag_builder_write_file(builder, &write_options, output.path, &error);
        if (r != SVDAG_OK) cli_output_abort(&output);
    }
    if (r != SVDAG_OK) {
        cli_error_result("voxelize", options.output, r, &error);
        svdag_builder_destroy(builder);
        svdag_mesh_scene_destroy(scene);
        return cli_exit_code_for_result(r);
    }
    status = cli_output_commit("voxelize", &output);
    if (status != 0) {
        svdag_builder_destroy(builder);
        svdag_mesh_scene_destroy(scene);
        return status;
    }
    if (options.json) {
        memset(&build_stats, 0, sizeof build_stats);
        build_stats.struct_size = sizeof build_stats;
        svdag_builder_stats(builder, &build_stats);
        if (stat(options.output, &st) == 0) file_size = (uint64_t)st.st_size;
        double now = cli_now_seconds();
        fputs("{\"input\": ", stdout);
        cli_json_cstring(stdout, options.input);
        fputs(", \"output\": ", stdout);
        cli_json_cstring(stdout, options.output);
        printf(", \"input_kind\": \"%s\", \"triangles\": %" PRIu64 ", \"points\": %" PRIu64
               ", \"textures\": %u, \"voxels\": %" PRIu64 ", \"depth\": %u, \"resolution\": %u"
               ", \"parts\": %u, \"file_bytes\": %" PRIu64 ", \"geometry_decoded_bytes\": %" PRIu64
               ", \"bits_per_voxel\": ",
               info.is_point_cloud ? "point-cloud" : "mesh",
               info.is_point_cloud ? (uint64_t)0 : (uint64_t)info.triangle_count,
               info.is_point_cloud ? (uint64_t)info.point_count : (uint64_t)0,
               (unsigned)info.texture_count, build_stats.voxel_count, (unsigned)options.depth,
               1u << options.depth, (unsigned)stats.part_count, file_size, build_stats.dag_bytes);
        cli_json_number(stdout,
                        build_stats.voxel_count
                            ? 8.0 * (double)file_size / (double)build_stats.voxel_count
                            : NAN,
                        6);
        printf(", \"geometry\": \"%s\"", options.transport ? "transport" : "dag");
        printf(", \"color_queries\": %" PRIu64 ", \"color_fallbacks\": %" PRIu64
               ", \"seconds\": {\"load\": %.3f, \"voxelize\": %.3f, \"total\": %.3f}}\n",
               stats.color_queries, stats.color_fallbacks, loaded - start, stats.seconds_total,
               now - start);
    } else if (!options.quiet) {
        memset(&build_stats, 0, sizeof build_stats);
        build_stats.struct_size = sizeof build_stats;
        svdag_builder_stats(builder, &build_stats);
        if (stat(options.output, &st) == 0) file_size = (uint64_t)st.st_size;
        fprintf(stderr,
                "svdag voxelize: %s: %" PRIu64 " %s, %u texture%s -> %" PRIu64
                " voxels at %u^3 in %u part%s, "
                "%" PRIu64
                " bytes (geometry decoded %.3f bits/voxel); load %.2f s, voxelize %.2f s",
                options.output, info.is_point_cloud ? info.point_count : info.triangle_count,
                info.is_point_cloud ? "points" : "triangles", info.texture_count,
                info.texture_count == 1 ? "" : "s", build_stats.voxel_count, 1u << options.depth,
                stats.part_count, stats.part_count == 1 ? "" : "s", file_size,
                build_stats.voxel_count
                    ? 8.0 * (double)build_stats.dag_bytes / (double)build_stats.voxel_count
                    : 0.0,
                loaded - start, stats.seconds_total);
        if (!options.no_colors && !info.is_point_cloud)
            fprintf(stderr, " (%" PRIu64 " color queries, %" PRIu64 " fallbacks)",
                    stats.color_queries, stats.color_fallbacks);
        fprintf(stderr, ", build+write %.2f s, total %.2f s\n",
                cli_now_seconds() - built + (built - loaded - stats.seconds_total),
                cli_now_seconds() - start);
    }
    svdag_builder_destroy(builder);
    svdag_mesh_scene_destroy(scene);
    return CLI_EXIT_OK;
}
