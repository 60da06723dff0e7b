/*
 * svdag demo - write a procedural demonstration scene
 *
 * SYNOPSIS
 *   svdag demo [OUTPUT] [--resolution N] [--threads N] [--zstd [LEVEL]]
 *              [--format text|json] [--progress] [--quiet]
 *
 * DESCRIPTION
 *   Generates the procedural scene of tools/scene_procedural.h (terrain,
 *   spheres, tori, a holed box, thin columns, wires and a disc, all closed
 *   voxel shells with procedural sRGB colors) at N^3 voxels, builds the
 *   sparse voxel DAG with per-node counters and an RGB8 sRGB attribute
 *   stream, writes OUTPUT atomically (creating its folder if missing),
 *   reopens it with full validation and checks a few hundred point queries
 *   against the generator: random voxels of the scene must be found with
 *   their colors (one at a time and batched), and random grid points and
 *   random neighbours of scene voxels must agree with the generator's
 *   per-voxel oracle.
 *
 *   A summary goes to stderr unless --quiet: resolution, voxel count, nodes
 *   per level, file and DAG bytes, bits per voxel of the file and of the DAG
 *   alone, and the time of each phase (generate, build, write, validate,
 *   self-check).
 *
 *   Memory: about 15 bytes per voxel for the generated scene plus what the
 *   builder needs; 2048^3 has about 25 million voxels, and each doubling of
 *   the resolution multiplies that by 4.
 *
 * OPTIONS
 *   `svdag demo --help` (generated from the option table below, like the
 *   man page svdag-demo(1)). OUTPUT defaults to out/demo.svdag. With
 *   --format json the summary is one JSON object on stdout (tools/JSON.md).
 *
 * EXIT STATUS
 *   0 written and checked; 1 usage; 2 I/O error; 3 the written file failed
 *   validation; 4 runtime error (out of memory, or a self-check query
 *   disagreed with the generator).
 */
#include <errno.h>
#include <inttypes.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "cli_commands.h"
#include "cli_common.h"
#include "cli_options.h"
#include "cli_ticker.h"
#include "scene_procedural.h"
#include "svdag.h"

#define DEMO_DEFAULT_OUTPUT "out/demo.svdag"
#define DEMO_DEFAULT_DEPTH 11u
#define DEMO_SELF_CHECK_QUERIES 256u
/* Voxels per builder call: granularity of the progress display. */
#define DEMO_ADD_BATCH ((size_t)1 << 20)

typedef struct demo_options {
    const char *output;
    uint32_t depth;
    uint32_t threads;
    uint32_t resolution; /* --resolution as given; depth follows from it */
    int zstd;
    int zstd_level;
    int quiet;
    int json;
} demo_options;

typedef struct demo_times {
    double generate, build, write, validate, self_check;
} demo_times;

static int parse_resolution(const char *command, const cli_option *option, const char *value,
                            void *base) {
    demo_options *options = base;
    uint32_t depth = 0;
    if ((options->resolution & (options->resolution - 1)) != 0)
        return cli_option_error(command, option, "must be a power of 2, got '%s'", value);
    while ((1u << depth) < options->resolution) ++depth;
    options->depth = depth;
    return 0;
}

#define FIELD(member) CLI_FIELD(demo_options, member)
static const cli_option demo_rows[] = {
    {.name = "--resolution",
     .kind = CLI_OPTION_UINT,
     .field = FIELD(resolution),
     .metavar = "N",
     .min = 1u << PROCEDURAL_SCENE_MIN_DEPTH,
     .max = 1u << PROCEDURAL_SCENE_MAX_DEPTH,
     .parse = parse_resolution,
     .help = "voxels per axis, a power of 2",
     .default_text = "2048"},
    CLI_OPTION_THREADS(demo_options, threads, PROCEDURAL_SCENE_MAX_THREADS,
                       "generator and builder threads", "2"),
    CLI_OPTION_ZSTD(demo_options, zstd_level, zstd),
    CLI_OPTION_FORMAT(demo_options, json),
    CLI_OPTION_PROGRESS,
    CLI_OPTION_QUIET(demo_options, quiet, "no summary, no progress"),
    {0},
};
#undef FIELD

static const cli_command_spec demo_spec = {
    .name = "demo",
    .arguments = "[OUTPUT]",
    .description = "Writes a procedural scene of N^3 voxels (default 2048, a power of 2 in\n"
                   "16..131072) with RGB8 colors to OUTPUT (default " DEMO_DEFAULT_OUTPUT "),\n"
                   "validates it and checks point queries against the generator.",
    .max_positionals = 1,
};

/* Returns 0 to go on, -1 after --help, or a usage exit code. */
static int parse_arguments(int argc, char **argv, demo_options *options) {
    memset(options, 0, sizeof *options);
    options->depth = DEMO_DEFAULT_DEPTH;
    options->threads = 2;
    const cli_option_group groups[] = {{demo_rows, options, NULL}};
    int status = cli_options_parse(&demo_spec, groups, 1, argc, argv, &options->output, NULL);
    if (status != 0) return status;
    if (!options->output) options->output = DEMO_DEFAULT_OUTPUT;
    return 0;
}

/* mkdir -p of the folder part of path. */
static int create_parent_folders(const char *path) {
    size_t length = strlen(path);
    char *folder = malloc(length + 1);
    int status = 0;
    if (!folder) return -1;
    memcpy(folder, path, length + 1);
    for (size_t i = 1; i < length && status == 0; ++i) {
        if (folder[i] != '/') continue;
        folder[i] = '\0';
        if (mkdir(folder, 0777) != 0 && errno != EEXIST) status = -1;
        folder[i] = '/';
    }
    free(folder);
    return status;
}

static uint64_t next_random(uint64_t *state) {
    uint64_t z = (*state += 0x9e3779b97f4a7c15u);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9u;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebu;
    return z ^ (z >> 31);
}

/* Queries the written file: scene voxels must be found with their colors
 * (one at a time and batched), random points must match the oracle.
 * Returns the number of disagreements; *out_result is set on a library
 * failure. */
static size_t self_check(const svdag_reader *reader, uint32_t depth,
                         const procedural_scene_voxels *scene, svdag_result *out_result) {
    uint32_t hits[3 * DEMO_SELF_CHECK_QUERIES];
    uint8_t found_batch[DEMO_SELF_CHECK_QUERIES];
    uint64_t state = 0x5eed5eedu;
    uint32_t mask = (1u << depth) - 1u;
    size_t disagreements = 0;
    svdag_result r = SVDAG_OK;

    for (uint32_t q = 0; q < DEMO_SELF_CHECK_QUERIES && scene->count > 0; ++q) {
        size_t pick = (size_t)(next_random(&state) % scene->count);
        const uint32_t *p = scene->xyz + 3 * pick;
        uint8_t rgb[3];
        uint64_t index;
        uint8_t found = 0;
        memcpy(hits + 3 * q, p, sizeof hits[0] * 3);
        if ((r = svdag_reader_contains(reader, 0, p[0], p[1], p[2], &found)) != SVDAG_OK) break;
        if (!found) {
            ++disagreements;
            continue;
        }
        if ((r = svdag_reader_attribute_index(reader, 0, p[0], p[1], p[2], &index)) != SVDAG_OK ||
            (r = svdag_reader_attribute(reader, 0, index, rgb, sizeof rgb)) != SVDAG_OK)
            break;
        if (memcmp(rgb, scene->rgb + 3 * pick, 3) != 0) ++disagreements;
    }
    if (r == SVDAG_OK && scene->count > 0) {
        r = svdag_reader_contains_batch(reader, 0, hits, DEMO_SELF_CHECK_QUERIES, found_batch);
        for (uint32_t q = 0; r == SVDAG_OK && q < DEMO_SELF_CHECK_QUERIES; ++q)
            disagreements += found_batch[q] != 1;
    }
    /* Half uniform grid points (nearly all empty), half neighbours of scene
     * voxels (about half of them set), so both answers are exercised. */
    for (uint32_t q = 0; r == SVDAG_OK && q < DEMO_SELF_CHECK_QUERIES; ++q) {
        uint64_t bits = next_random(&state);
        uint32_t x = (uint32_t)bits & mask, y = (uint32_t)(bits >> 21) & mask,
                 z = (uint32_t)(bits >> 42) & mask;
        uint8_t found = 0;
        if (q % 2 == 1 && scene->count > 0) {
            const uint32_t *p = scene->xyz + 3 * (size_t)(next_random(&state) % scene->count);
            /* p +- 1 per axis, wrapped into the grid by the mask. */
            x = (p[0] + (uint32_t)(bits % 3) - 1u) & mask;
            y = (p[1] + (uint32_t)((bits >> 8) % 3) - 1u) & mask;
            z = (p[2] + (uint32_t)((bits >> 16) % 3) - 1u) & mask;
        }
        if ((r = svdag_reader_contains(reader, 0, x, y, z, &found)) != SVDAG_OK) break;
        disagreements += (found != 0) != (procedural_scene_voxel(depth, x, y, z, NULL) != 0);
    }
    *out_result = r;
    return disagreements;
}

/* The summary as one JSON object on stdout (JSON.md). */
static void print_json_summary(const demo_options *options, const svdag_build_stats *stats,
                               const uint64_t *level_nodes, uint64_t file_size,
                               const demo_times *times) {
    double voxels = stats->voxel_count ? (double)stats->voxel_count : 1.0;
    printf("{\"output\": ");
    cli_json_cstring(stdout, options->output);
    printf(", \"resolution\": %u, \"depth\": %u, \"voxels\": %" PRIu64 ", \"level_nodes\": [",
           1u << options->depth, options->depth, stats->voxel_count);
    for (uint32_t level = 0; level < stats->level_count && level < 32; ++level)
        printf("%s%" PRIu64, level ? ", " : "", level_nodes[level]);
    printf("], \"file_bytes\": %" PRIu64 ", \"dag_bytes\": %" PRIu64 ", \"codec\": \"%s\"",
           file_size, stats->dag_bytes, options->zstd ? "zstd" : "none");
    if (options->zstd) printf(", \"zstd_level\": %d", options->zstd_level);
    printf(", \"bits_per_voxel\": ");
    cli_json_number(stdout, 8.0 * (double)file_size / voxels, 4);
    printf(", \"dag_bits_per_voxel\": ");
    cli_json_number(stdout, 8.0 * (double)stats->dag_bytes / voxels, 4);
    printf(", \"self_check_queries\": %u, \"seconds\": {\"generate\": ",
           3 * DEMO_SELF_CHECK_QUERIES);
    cli_json_number(stdout, times->generate, 3);
    printf(", \"build\": ");
    cli_json_number(stdout, times->build, 3);
    printf(", \"write\": ");
    cli_json_number(stdout, times->write, 3);
    printf(", \"validate\": ");
    cli_json_number(stdout, times->validate, 3);
    printf(", \"self_check\": ");
    cli_json_number(stdout, times->self_check, 3);
    printf("}}\n");
}

static void print_summary(const demo_options *options, const svdag_build_stats *stats,
                          const uint64_t *level_nodes, uint64_t file_size,
                          const demo_times *times) {
    uint32_t resolution = 1u << options->depth;
    double voxels = stats->voxel_count ? (double)stats->voxel_count : 1.0;
    fprintf(stderr, "svdag demo: wrote %s\n", options->output);
    fprintf(stderr, "  resolution   %" PRIu32 "^3 (depth %" PRIu32 ")\n", resolution,
            options->depth);
    fprintf(stderr, "  voxels       %" PRIu64 "\n", stats->voxel_count);
    fprintf(stderr, "  nodes        level:unique nodes (the last level: 4^3 leaves)\n");
    for (uint32_t level = 0; level < stats->level_count; ++level)
        fprintf(stderr, "%s%" PRIu32 ":%" PRIu64 "%s", level % 6 == 0 ? "               " : "  ",
                level, level_nodes[level],
                level % 6 == 5 || level + 1 == stats->level_count ? "\n" : "");
    fprintf(stderr, "  file         %" PRIu64 " bytes, %.3f bits/voxel (%s)\n", file_size,
            8.0 * (double)file_size / voxels,
            options->zstd ? "zstd, RGB8 colors included" : "uncompressed, RGB8 colors included");
    fprintf(stderr, "  DAG          %" PRIu64 " bytes, %.3f bits/voxel (geometry levels)\n",
            stats->dag_bytes, 8.0 * (double)stats->dag_bytes / voxels);
    fprintf(stderr,
            "  time         generate %.2f s, build %.2f s, write %.2f s, "
            "validate %.2f s, self-check %.3f s\n",
            times->generate, times->build, times->write, times->validate, times->self_check);
}

static svdag_result build_scene(const demo_options *options, const procedural_scene_voxels *scene,
                                svdag_builder **out_builder) {
    svdag_builder_options builder_options = {.struct_size = sizeof builder_options};
    svdag_builder *builder = NULL;
    cli_progress progress;
    char generator[64];
    svdag_result r;

    memset(&builder_options, 0, sizeof builder_options);

    builder_options.struct_size = sizeof builder_options;
    builder_options.depth = options->depth;
    builder_options.counters = SVDAG_COUNTERS_PER_NODE;
    builder_options.attribute_mode = SVDAG_ATTRIBUTES_LEAF;
    builder_options.attribute.channel_count = 3;
    builder_options.attribute.channel_type = SVDAG_CHANNEL_U8;
    builder_options.attribute.semantic = SVDAG_SEMANTIC_COLOR_SRGB;
    builder_options.thread_count = options->threads;
    if ((r = svdag_builder_create(&builder_options, &builder)) != SVDAG_OK) return r;
    snprintf(generator, sizeof generator, "svdag demo %s", svdag_version_string());
    if ((r = svdag_builder_set_metadata(builder, "svdag.generator", generator)) != SVDAG_OK ||
        (r = svdag_builder_set_metadata(builder, "svdag.source", "procedural scene")) != SVDAG_OK ||
        (r = svdag_builder_set_metadata(builder, "svdag.color_space", "srgb")) != SVDAG_OK) {
        svdag_builder_destroy(builder);
        return r;
    }
    if ((r = svdag_builder_reserve(builder, 0, scene->count)) != SVDAG_OK) {
        svdag_builder_destroy(builder);
        return r;
    }
    cli_progress_begin(&progress, "building", scene->count, options->quiet);
    for (size_t done = 0; done < scene->count && r == SVDAG_OK; done += DEMO_ADD_BATCH) {
        size_t n = scene->count - done < DEMO_ADD_BATCH ? scene->count - done : DEMO_ADD_BATCH;
        r = svdag_builder_add_voxels(builder, 0, scene->xyz + 3 * done, scene->rgb + 3 * done, n);
        cli_progress_update(&progress, done + n);
    }
    cli_progress_end(&progress);
    if (r == SVDAG_OK) r = svdag_builder_build(builder);
    if (r != SVDAG_OK) {
        svdag_builder_destroy(builder);
        return r;
    }
    *out_builder = builder;
    return SVDAG_OK;
}

int cmd_demo(int argc, char **argv) {
    demo_options options;
    procedural_scene_options scene_options;
    procedural_scene_voxels scene = {0};
    procedural_scene_result generated;
    svdag_builder *builder = NULL;
    svdag_reader *reader = NULL;
    svdag_build_stats stats = {.struct_size = sizeof stats};
    svdag_write_options write_options = {.struct_size = sizeof write_options};
    svdag_info info = {.struct_size = sizeof info};
    svdag_error error;
    demo_times times;
    svdag_result r;
    size_t disagreements;
    double t;
    int status = parse_arguments(argc, argv, &options);

    if (status < 0) return CLI_EXIT_OK; /* --help */
    if (status != 0) return status;
    memset(&times, 0, sizeof times);
    memset(&error, 0, sizeof error);
    /* Before the long work, so that a bad path fails at once. */
    if (create_parent_folders(options.output) != 0) {
        cli_error("demo", options.output, "cannot create its folder: %s", strerror(errno));
        return CLI_EXIT_IO;
    }

    t = cli_now_seconds();
    memset(&scene_options, 0, sizeof scene_options);
    scene_options.depth = options.depth;
    scene_options.thread_count = options.threads;
    cli_ticker *ticker = cli_ticker_start("svdag demo: generating", options.quiet);
    generated = procedural_scene_generate(&scene_options, &scene);
    cli_ticker_stop(ticker);
    times.generate = cli_now_seconds() - t;
    if (generated != PROCEDURAL_SCENE_OK) {
        cli_error("demo", NULL, "generating the scene: %s",
                  procedural_scene_result_string(generated));
        procedural_scene_voxels_free(&scene);
        return CLI_EXIT_RUNTIME;
    }

    t = cli_now_seconds();
    r = build_scene(&options, &scene, &builder);
    times.build = cli_now_seconds() - t;
    if (r == SVDAG_OK) r = svdag_builder_stats(builder, &stats);
    /* Kept for the summary: the builder is gone by then. */
    uint64_t level_nodes[32] = {0};
    for (uint32_t level = 0; r == SVDAG_OK && level < stats.level_count && level < 32; ++level) {
        svdag_level_info li = {.struct_size = sizeof li};
        r = svdag_builder_level(builder, level, &li);
        level_nodes[level] = li.node_count;
    }
    if (r != SVDAG_OK) {
        cli_error_result("demo", NULL, r, NULL);
        svdag_builder_destroy(builder);
        procedural_scene_voxels_free(&scene);
        return cli_exit_code_for_result(r);
    }

    memset(&write_options, 0, sizeof write_options);

    write_options.struct_size = sizeof write_options;
    write_options.codec = options.zstd ? SVDAG_CODEC_ZSTD : SVDAG_CODEC_NONE;
    write_options.zstd_level = options.zstd_level;
    t = cli_now_seconds();
    ticker = cli_ticker_start("svdag demo: writing", options.quiet);
    r = svdag_builder_write_file(builder, &write_options, options.output, &error);
    cli_ticker_stop(ticker);
    times.write = cli_now_seconds() - t;
    svdag_builder_destroy(builder);
    if (r != SVDAG_OK) {
        cli_error_result("demo", options.output, r, &error);
        procedural_scene_voxels_free(&scene);
        return cli_exit_code_for_result(r);
    }

    t = cli_now_seconds();
    ticker = cli_ticker_start("svdag demo: validating", options.quiet);
    r = svdag_reader_open_file(options.output, NULL, &reader, &error);
    cli_ticker_stop(ticker);
    if (r == SVDAG_OK) r = svdag_reader_info(reader, &info);
    times.validate = cli_now_seconds() - t;
    if (r != SVDAG_OK) {
        cli_error_result("demo", options.output, r, &error);
        svdag_reader_close(reader);
        procedural_scene_voxels_free(&scene);
        return r == SVDAG_ERR_IO ? CLI_EXIT_IO : CLI_EXIT_INVALID;
    }
    if (info.voxel_count != scene.count || info.attribute_count != scene.count ||
        info.depth != options.depth) {
        cli_error("demo", options.output,
                  "the file holds %" PRIu64 " voxels at depth %" PRIu32
                  ", the scene %zu at depth %" PRIu32,
                  info.voxel_count, info.depth, scene.count, options.depth);
        svdag_reader_close(reader);
        procedural_scene_voxels_free(&scene);
        return CLI_EXIT_RUNTIME;
    }

    t = cli_now_seconds();
    disagreements = self_check(reader, options.depth, &scene, &r);
    times.self_check = cli_now_seconds() - t;
    svdag_reader_close(reader);
    procedural_scene_voxels_free(&scene);
    if (r != SVDAG_OK) {
        cli_error_result("demo", options.output, r, NULL);
        return CLI_EXIT_RUNTIME;
    }
    if (disagreements != 0) {
        cli_error("demo", options.output,
                  "self-check: %zu of %u queries disagree with the generator", disagreements,
                  3 * DEMO_SELF_CHECK_QUERIES);
        return CLI_EXIT_RUNTIME;
    }
    if (options.json)
        print_json_summary(&options, &stats, level_nodes, info.file_size, &times);
    else if (!options.quiet)
        print_summary(&options, &stats, level_nodes, info.file_size, &times);
    return CLI_EXIT_OK;
}
