/*
 * svdag render - ray cast a view of a file's colored voxels to a PNG or JPEG
 *
 * SYNOPSIS
 *   svdag render INPUT.svdag OUTPUT.png [--size WxH]
 *                [--view front|back|left|right|top|bottom|iso]
 *                [--azimuth DEG] [--elevation DEG] [--up y|z]
 *                [--fov DEG] [--distance D] [--zoom Z]
 *                [--level L] [--part P] [--shade lambert|face|flat]
 *                [--background RRGGBB] [--threads N] [--max-memory SIZE]
 *                [--format text|json] [--progress] [--quiet]
 *
 * DESCRIPTION
 *   Casts one ray per pixel into the voxels of every part of INPUT (or of
 *   part P) and writes the image as an 8-bit RGB PNG (or JPEG, when OUTPUT
 *   ends in .jpg or .jpeg), atomically. Each ray
 *   walks the DAG front to back and skips empty space at every level, so a
 *   2048^3 model renders at 1024x1024 in about a second per core.
 *
 *   The camera orbits the bounding box of the voxels and, unless --distance
 *   or --zoom says otherwise, is placed so that the box fills the image. It
 *   works in grid coordinates: voxel (x, y, z) is the unit cube at x, y, z
 *   (the file's origin and transform only move and scale the whole grid, so
 *   they do not change the picture); a part of smaller depth than the file
 *   covers the same grid with larger voxels, as `svdag voxelize` places
 *   parts voxelized at lower resolutions. With --up y (default; glTF and OBJ
 *   models) +y is up and the front view looks at the +z side of the model;
 *   with --up z (MagicaVoxel, point clouds) +z is up and front is the -y
 *   side. The named views: front, back, left, right, top (image up is away
 *   from the front), bottom, and iso (default; from front-right-above, at
 *   equal angles to the three axes).
 *
 *   Colors come from the file's first color attribute stream, through the
 *   reader (any encoding it decodes), or from a generic stream of 3 or 6
 *   channels (color, then normal: `svdag voxelize --normals`) when the
 *   metadata key svdag.color_space is set. A file without colors is grey.
 *   With --level L the voxels are the cubes of octree level L (0 = the
 *   whole grid, the file depth = single voxels): in a file with LOD
 *   attributes (`svdag build --lod`) each cube shows its filtered color; in
 *   a file with per-voxel attributes, the color of its first voxel in Morton
 *   order.
 *
 * OPTIONS
 *   `svdag render --help` (generated from the option tables below and in
 *   render_options.c, like the man page svdag-render(1)).
 *
 * OUTPUT
 *   A one-line summary on stderr unless --quiet: size, view, the share of
 *   pixels that hit a voxel, and the time; with --format json the same as
 *   one JSON object on stdout (tools/JSON.md).
 *
 * EXIT STATUS
 *   0 written; 1 usage; 2 I/O error (input unreadable, output not
 *   writable); 3 INPUT is not a valid .svdag file; 4 runtime error (out of
 *   memory); 5 unsupported file (version, feature, codec).
 */
#include <errno.h>
#include <inttypes.h>
#include <math.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "cli_commands.h"
#include "cli_common.h"
#include "cli_options.h"
#include "render_camera.h"
#include "render_options.h"
#include "render_png.h"
#include "render_shade.h"
#include "render_trace.h"
#include "svdag.h"

#define RENDER_MAX_SIZE 16384u
#define RENDER_DEFAULT_SIZE 1024u
#define RENDER_DEFAULT_BACKGROUND 0x30343cu
/* Lighting: the share of light that does not depend on the normal, and
 * where the light sits relative to the eye (camera axes: back, up, right),
 * so that faces turned up and left read brighter than those turned right. */
#define LIGHT_AMBIENT 0.25f
#define LIGHT_BACK 1.0
#define LIGHT_UP 0.55
#define LIGHT_RIGHT -0.35

typedef struct render_options {
    const char *input;
    const char *output;
    render_camera_options camera;
    uint32_t level; /* UINT32_MAX: voxels */
    uint32_t part;  /* UINT32_MAX: all */
    int shading;    /* a render_shading */
    uint8_t background[3];
    int quiet;
    int json;
    svdag_read_options read_options; /* --max-memory */
} render_options;

static int parse_color(const char *command, const cli_option *option, const char *value,
                       void *base) {
    render_options *o = base;
    const char *t = value[0] == '#' ? value + 1 : value;
    if (strlen(t) != 6 || strspn(t, "0123456789abcdefABCDEF") != 6)
        return cli_option_error(command, option, "must be six hex digits RRGGBB, got '%s'", value);
    unsigned long v = strtoul(t, NULL, 16);
    o->background[0] = (uint8_t)(v >> 16);
    o->background[1] = (uint8_t)(v >> 8);
    o->background[2] = (uint8_t)v;
    return 0;
}

static const char *const shade_names[] = {"lambert", "face", "flat", NULL};
static const int shade_values[] = {RENDER_SHADE_LAMBERT, RENDER_SHADE_FACE, RENDER_SHADE_FLAT};

#define FIELD(member) CLI_FIELD(render_options, member)
static const cli_option render_option_rows[] = {
    {.name = "--level",
     .kind = CLI_OPTION_UINT,
     .field = FIELD(level),
     .metavar = "L",
     .max = 21,
     .help = "draw the cubes of octree level L, up to the file's depth",
     .default_text = "the depth, single voxels"},
    {.name = "--part",
     .kind = CLI_OPTION_UINT,
     .field = FIELD(part),
     .metavar = "P",
     .max = UINT32_MAX - 1,
     .flags = CLI_OPTION_NO_RANGE,
     .help = "draw only part P, 0..parts-1",
     .default_text = "all parts"},
    {.name = "--shade",
     .kind = CLI_OPTION_ENUM,
     .field = FIELD(shading),
     .metavar = "MODE",
     .choices = shade_names,
     .choice_values = shade_values,
     .help = "lambert (lit near the eye, with the stored normals when the file has them), "
             "face (face normals) or flat (the stored colour unchanged)",
     .default_text = "lambert"},
    {.name = "--background",
     .kind = CLI_OPTION_CUSTOM,
     .metavar = "RRGGBB",
     .parse = parse_color,
     .help = "six hex digits, sRGB",
     .default_text = "30343c"},
    CLI_OPTION_MAX_MEMORY(render_options, read_options),
    CLI_OPTION_FORMAT(render_options, json),
    CLI_OPTION_PROGRESS,
    CLI_OPTION_QUIET(render_options, quiet, "no summary, no warnings, no progress"),
    {0},
};
#undef FIELD

static const cli_option render_image_rows[] = {
    RENDER_SIZE_OPTION("1..16384", "1024x1024"),
    RENDER_UP_OPTION("the file's svdag.up_axis metadata, z for MagicaVoxel builds; else y"),
    {0},
};

static const cli_command_spec render_spec = {
    .name = "render",
    .arguments = "INPUT.svdag OUTPUT.png",
    .description = "Ray casts the coloured voxels of INPUT to OUTPUT, a PNG (.png) or a JPEG\n"
                   "(.jpg, .jpeg; quality 95), as the extension says; other names are refused.",
    .min_positionals = 2,
    .max_positionals = 2,
    .missing = "needs INPUT.svdag and OUTPUT.png",
};

/* Returns 0 to render, -1 after --help, or an exit code. */
static int parse_arguments(int argc, char **argv, render_options *o) {
    memset(o, 0, sizeof *o);
    render_camera_options_init(&o->camera, RENDER_DEFAULT_SIZE, RENDER_MAX_SIZE);
    o->level = UINT32_MAX;
    o->part = UINT32_MAX;
    o->shading = RENDER_SHADE_LAMBERT;
    o->background[0] = (uint8_t)(RENDER_DEFAULT_BACKGROUND >> 16);
    o->background[1] = (uint8_t)(RENDER_DEFAULT_BACKGROUND >> 8);
    o->background[2] = (uint8_t)RENDER_DEFAULT_BACKGROUND;
    o->read_options.struct_size = sizeof o->read_options;
    const cli_option_group groups[] = {{render_image_rows, &o->camera, NULL},
                                       {render_camera_option_rows, &o->camera, NULL},
                                       {render_option_rows, o, NULL}};
    const char *files[2];
    int status = cli_options_parse(&render_spec, groups, 3, argc, argv, files, NULL);
    if (status != 0) return status;
    o->input = files[0];
    o->output = files[1];
    /* Refused before any work: an image named .jpg must not hold a PNG. */
    if (render_image_kind_for_path(o->output) == RENDER_IMAGE_UNKNOWN)
        return cli_usage_error("render",
                               "OUTPUT must end in .png, .jpg or .jpeg (the image "
                               "format), got '%s'",
                               o->output);
    render_camera_options_finish(&o->camera);
    return 0;
}

/* ---- the pixel loop ------------------------------------------------- */

typedef struct render_job {
    const render_options *options;
    const render_scene *scene;
    const render_colors *colors;
    render_camera camera;
    render_shading shading;
    double light[3]; /* unit vector towards the light */
    uint8_t *rgb;
    atomic_uint next_row;
    atomic_uint rows_done;
    atomic_ullong hits;
    atomic_int failed;      /* a library result, 0 while all is well */
    cli_progress *progress; /* updated by the calling thread only */
} render_job;

static void shade_pixel(render_job *job, const render_hit *hit, const double direction[3],
                        uint8_t out[3]) {
    uint8_t srgb[3];
    float linear[3];
    svdag_result res = render_color_fetch(job->colors, hit->attribute_index, srgb, linear);
    if (res) {
        atomic_store(&job->failed, (int)res);
        return;
    }
    if (job->shading == RENDER_SHADE_FLAT) {
        memcpy(out, srgb, 3);
        return;
    }
    double n[3] = {0, 0, 0};
    int have_normal = 0;
    if (job->shading == RENDER_SHADE_LAMBERT && job->colors->has_normal &&
        render_normal_fetch(job->colors, hit->attribute_index, n) == SVDAG_OK) {
        /* Stored normals may face either way; light the side we see. */
        double facing = n[0] * direction[0] + n[1] * direction[1] + n[2] * direction[2];
        if (facing > 0)
            for (int a = 0; a < 3; a++) n[a] = -n[a];
        have_normal = 1;
    }
    if (!have_normal) {
        if (hit->axis >= 0) {
            n[hit->axis] = direction[hit->axis] > 0 ? -1 : 1;
        } else {
            double length = sqrt(direction[0] * direction[0] + direction[1] * direction[1] +
                                 direction[2] * direction[2]);
            for (int a = 0; a < 3; a++) n[a] = -direction[a] / length;
        }
    }
    double lambert = n[0] * job->light[0] + n[1] * job->light[1] + n[2] * job->light[2];
    float f = LIGHT_AMBIENT + (1 - LIGHT_AMBIENT) * (float)(lambert > 0 ? lambert : 0);
    for (int k = 0; k < 3; k++) out[k] = render_linear_to_srgb8(linear[k] * f);
}

static void render_rows(render_job *job, int reports_progress) {
    const render_camera *c = &job->camera;
    uint64_t hits = 0;
    for (;;) {
        if (atomic_load(&job->failed)) break;
        unsigned row = atomic_fetch_add(&job->next_row, 1u);
        if (row >= c->height) break;
        uint8_t *line = job->rgb + (size_t)row * c->width * 3;
        for (uint32_t col = 0; col < c->width; col++) {
            double origin[3], direction[3];
            render_hit hit;
            render_camera_ray(c, col, row, origin, direction);
            int found = render_trace(job->scene, origin, direction, &hit);
            uint8_t *px = line + (size_t)col * 3;
            if (found < 0) {
                atomic_store(&job->failed, (int)SVDAG_ERR_MALFORMED);
                break;
            }
            if (!found) {
                memcpy(px, job->options->background, 3);
                continue;
            }
            hits++;
            shade_pixel(job, &hit, direction, px);
        }
        unsigned done = atomic_fetch_add(&job->rows_done, 1u) + 1;
        if (reports_progress) cli_progress_update(job->progress, done);
    }
    atomic_fetch_add(&job->hits, hits);
}

static void *render_thread(void *arg) {
    render_rows(arg, 0);
    return NULL;
}

/* Renders on `threads` threads (the caller's included). */
static void run_render(render_job *job, uint32_t threads) {
    pthread_t *ids = NULL;
    uint32_t started = 0;
    if (threads > 1) {
        ids = malloc((threads - 1) * sizeof *ids);
        for (; ids && started < threads - 1; started++)
            if (pthread_create(&ids[started], NULL, render_thread, job) != 0) break;
    }
    render_rows(job, 1);
    for (uint32_t i = 0; i < started; i++) pthread_join(ids[i], NULL);
    free(ids);
}

/* The result: one line on stderr, or one JSON object on stdout (JSON.md). */
static void print_summary(const render_options *o, double hit_share, double seconds) {
    const render_camera_options *c = &o->camera;
    if (o->json) {
        printf("{\"input\": ");
        cli_json_cstring(stdout, o->input);
        printf(", \"output\": ");
        cli_json_cstring(stdout, o->output);
        printf(", \"image_format\": \"%s\", \"width\": %u, \"height\": %u, \"azimuth\": ",
               render_image_kind_for_path(o->output) == RENDER_IMAGE_JPEG ? "jpeg" : "png",
               c->width, c->height);
        cli_json_number(stdout, c->view.azimuth_deg, 3);
        printf(", \"elevation\": ");
        cli_json_number(stdout, c->view.elevation_deg, 3);
        printf(", \"hit_fraction\": ");
        cli_json_number(stdout, hit_share, 6);
        printf(", \"seconds\": ");
        cli_json_number(stdout, seconds, 3);
        printf(", \"threads\": %u}\n", c->threads);
        return;
    }
    if (o->quiet) return;
    fprintf(stderr,
            "svdag render: %s: %ux%u, azimuth %g elevation %g, %.1f%% of pixels hit, "
            "%.2f s on %u thread%s\n",
            o->output, c->width, c->height, c->view.azimuth_deg, c->view.elevation_deg,
            100.0 * hit_share, seconds, c->threads, c->threads == 1 ? "" : "s");
}

static int render_file(const render_options *o) {
    svdag_reader *reader = NULL;
    svdag_error error;
    /* Read, not mapped: the file may be changed by another program while
     * the image renders, which must not crash the renderer (svdag.h,
     * svdag_reader_open_mmap). */
    svdag_result res = svdag_reader_open_file(o->input, &o->read_options, &reader, &error);
    if (res) {
        cli_error_result("render", o->input, res, &error);
        return cli_exit_code_for_result(res);
    }
    int code = CLI_EXIT_OK;
    render_scene scene;
    render_colors colors;
    uint8_t *rgb = NULL;
    svdag_info info = {.struct_size = sizeof info};
    memset(&scene, 0, sizeof scene);
    res = svdag_reader_info(reader, &info);
    if (res) goto library_failure;
    /* Without --up, the axis the file says its source had up. */
    render_view view = o->camera.view;
    if (!o->camera.have_up) view.up = cli_file_up_axis(reader) == 2 ? RENDER_UP_Z : RENDER_UP_Y;
    if (o->part != UINT32_MAX && o->part >= info.part_count) {
        cli_error("render", o->input, "--part %u: the file has %u part%s", o->part, info.part_count,
                  info.part_count == 1 ? "" : "s");
        code = CLI_EXIT_USAGE;
        goto done;
    }
    if (o->level != UINT32_MAX && o->level > info.depth) {
        cli_error("render", o->input, "--level %u: the file's depth is %u", o->level, info.depth);
        code = CLI_EXIT_USAGE;
        goto done;
    }
    res =
        render_scene_init(&scene, reader, o->part, o->level == UINT32_MAX ? info.depth : o->level);
    if (res) goto library_failure;
    res = render_colors_init(&colors, reader);
    if (res) goto library_failure;
    render_shading shading = (render_shading)o->shading;
    if (!o->quiet) {
        if (!scene.has_voxels) cli_error("render", o->input, "warning: no voxels to draw");
        if (colors.undecodable_count)
            cli_error("render", o->input,
                      "warning: attribute stream %u (%s) cannot be decoded (a codec this build "
                      "does not know), so it is not drawn%s",
                      colors.undecodable.stream,
                      svdag_color_codec_name(colors.undecodable.color_codec),
                      colors.undecodable_count > 1 ? ", nor the other undecodable ones" : "");
        else if (scene.has_voxels && !colors.has_color)
            cli_error("render", o->input, "note: no color attribute; drawing grey");
        if (o->level != UINT32_MAX && o->level < info.depth && colors.has_color &&
            info.attribute_mode != SVDAG_ATTRIBUTES_LOD)
            cli_error("render", o->input,
                      "note: no LOD attributes; level %u cubes show their first voxel's color",
                      o->level);
    }

    size_t bytes = (size_t)o->camera.width * o->camera.height * 3;
    rgb = malloc(bytes);
    if (!rgb) {
        cli_error("render", o->output, "out of memory for a %ux%u image", o->camera.width,
                  o->camera.height);
        code = CLI_EXIT_RUNTIME;
        goto done;
    }
    render_job *job = calloc(1, sizeof *job);
    if (!job) {
        cli_error("render", o->output, "out of memory");
        code = CLI_EXIT_RUNTIME;
        goto done;
    }
    job->options = o;
    job->scene = &scene;
    job->colors = &colors;
    job->shading = shading;
    job->rgb = rgb;
    render_camera_setup(&job->camera, &view, scene.box_min, scene.box_max, o->camera.width,
                        o->camera.height);
    double length = 0;
    for (int a = 0; a < 3; a++) {
        job->light[a] = -job->camera.forward[a] * LIGHT_BACK + job->camera.up[a] * LIGHT_UP +
                        job->camera.right[a] * LIGHT_RIGHT;
        length += job->light[a] * job->light[a];
    }
    for (int a = 0; a < 3; a++) job->light[a] /= sqrt(length);
    atomic_init(&job->next_row, 0u);
    atomic_init(&job->rows_done, 0u);
    atomic_init(&job->hits, 0ull);
    atomic_init(&job->failed, 0);
    cli_progress progress;
    cli_progress_begin(&progress, "render", o->camera.height, o->quiet);
    job->progress = &progress;
    double start = cli_now_seconds();
    run_render(job, o->camera.threads);
    double seconds = cli_now_seconds() - start;
    cli_progress_end(&progress);
    int failed = atomic_load(&job->failed);
    uint64_t hits = atomic_load(&job->hits);
    free(job);
    if (failed) {
        res = (svdag_result)failed;
        goto library_failure;
    }
    char message[256];
    if (render_image_write(o->output, render_image_kind_for_path(o->output), rgb, o->camera.width,
                           o->camera.height, message, sizeof message) != 0) {
        cli_error("render", o->output, "%s", message);
        code = CLI_EXIT_IO;
        goto done;
    }
    print_summary(o, (double)hits / ((double)o->camera.width * o->camera.height), seconds);
    goto done;

library_failure:
    cli_error_result("render", o->input, res, NULL);
    code = cli_exit_code_for_result(res);
done:
    free(rgb);
    render_scene_free(&scene);
    svdag_reader_close(reader);
    return code;
}

int cmd_render(int argc, char **argv) {
    render_options options;
    int status = parse_arguments(argc, argv, &options);
    if (status < 0) return CLI_EXIT_OK;
    if (status > 0) return status;
    return render_file(&options);
}
