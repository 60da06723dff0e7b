/*
 * svdag render - ray cast a view of a file's colored voxels to a PNG or JPEG
 *
 * SYNOPSIS
 *   svdag render INPUT.svdag OUTPUT.png [--size WxH]
 *                [--view front|back|left|right|top|bottom|iso]
 *                [--azimuth DEG] [--elevation DEG] [--up y|z]
 *                [--fov DEG] [--distance D] [--zoom Z]
 *                [--level L] [--part P] [--shade lambert|face|flat]
 *                [--background RRGGBB] [--threads N] [--quiet]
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
 *   --size WxH         image size in pixels, 1..16384 each; N alone means
 *                      NxN. Default 1024x1024.
 *   --view NAME        named direction (see above). Default iso.
 *   --azimuth DEG      degrees from the front towards the right, replacing
 *                      the view's.
 *   --elevation DEG    degrees above the horizon (-90..90), replacing the
 *                      view's.
 *   --up y|z           the grid axis that points up. Default: the file's
 *                      svdag.up_axis (z for MagicaVoxel builds), else y.
 *   --fov DEG          vertical field of view, 0 < DEG < 170; 0 gives an
 *                      orthographic projection. Default 30.
 *   --distance D       eye distance from the box center, in voxels
 *                      (perspective: the view angle stays, so the model
 *                      shrinks). Default: the box just fits.
 *   --zoom Z           magnification after fitting, > 0. Default 1.
 *   --level L          draw the cubes of level L, 0..depth. Default: depth.
 *   --part P           draw only part P. Default: all parts.
 *   --shade MODE       lambert (default): the stored color lit by a light
 *                      near the eye (above and left of it), with the file's
 *                      normal attribute (`svdag voxelize --normals`) or,
 *                      without one, the normal of the voxel face the ray
 *                      enters; face: always the face normal; flat: the
 *                      stored color unchanged.
 *   --background RGB   six hex digits, sRGB. Default 30343c.
 *   --threads N        render threads, 1..256. Default: the online CPUs.
 *   --quiet, -q        no summary, no warnings, no progress.
 *
 * OUTPUT
 *   A one-line summary on stderr unless --quiet: size, view, the share of
 *   pixels that hit a voxel, and the time.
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
#include "render_camera.h"
#include "render_png.h"
#include "render_shade.h"
#include "render_trace.h"
#include "svdag.h"

#define RENDER_MAX_SIZE 16384u
#define RENDER_MAX_THREADS 256u
#define RENDER_DEFAULT_SIZE 1024u
#define RENDER_DEFAULT_FOV 30.0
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
    uint32_t width, height;
    render_view view;
    uint32_t level; /* UINT32_MAX: voxels */
    uint32_t part;  /* UINT32_MAX: all */
    render_shading shading;
    uint8_t background[3];
    uint32_t threads;
    int quiet;
    int have_up;                     /* --up given: it wins over the file's svdag.up_axis */
    svdag_read_options read_options; /* --max-memory */
} render_options;

static void print_usage(FILE *out) {
    fputs("usage: svdag render INPUT.svdag OUTPUT.png [--size WxH]\n"
          "                    [--view front|back|left|right|top|bottom|iso]\n"
          "                    [--azimuth DEG] [--elevation DEG] [--up y|z]\n"
          "                    [--fov DEG] [--distance D] [--zoom Z]\n"
          "                    [--level L] [--part P] [--shade lambert|face|flat]\n"
          "                    [--background RRGGBB] [--threads N] [--quiet]\n"
          "                    [--max-memory SIZE]\n"
          "Ray casts the coloured voxels of INPUT to OUTPUT, a PNG (.png) or a JPEG\n"
          "(.jpg, .jpeg; quality 95), as the extension says; other names are refused.\n"
          "\n"
          "options:\n"
          "  --size WxH         image size in pixels, 1..16384 each; N alone: NxN\n"
          "                     (default 1024x1024)\n"
          "  --view NAME        front, back, left, right, top, bottom or iso (default iso:\n"
          "                     from front-right-above); front looks at the +z side (y up)\n"
          "                     or the -y side (z up)\n"
          "  --azimuth DEG      degrees from the front towards the right, replacing the\n"
          "                     view's\n"
          "  --elevation DEG    degrees above the horizon, -90..90, replacing the view's\n"
          "  --up y|z           the grid axis that points up (default: the file's\n"
          "                     svdag.up_axis metadata, z for MagicaVoxel builds; else y)\n"
          "  --fov DEG          vertical field of view in degrees, 0 <= DEG < 170; 0 is an\n"
          "                     orthographic projection (default 30)\n"
          "  --distance D       eye distance from the box centre in voxels, > 0 (default:\n"
          "                     the box just fits the image)\n"
          "  --zoom Z           magnification after fitting, > 0 (default 1)\n"
          "  --level L          draw the cubes of octree level L, 0..depth (default: the\n"
          "                     depth, single voxels)\n"
          "  --part P           draw only part P, 0..parts-1 (default: all parts)\n"
          "  --shade MODE       lambert (default: lit near the eye, with the stored normals\n"
          "                     when the file has them), face (face normals) or flat\n"
          "                     (the stored colour unchanged)\n"
          "  --background RGB   six hex digits, sRGB (default 30343c)\n"
          "  --threads N        render threads, 1..256 (default: the online processors)\n"
          "  --max-memory SIZE  decoded bytes INPUT may use, K, M, G, T (powers of 1024)\n"
          "                     or none; default 1024 x its size, 64 MiB..64 GiB\n"
          "  --quiet, -q        no summary, no warnings, no progress\n",
          out);
}

/* A finite decimal number in [min, max]; prints a usage error otherwise. */
static int parse_double(const char *option, const char *text, double min, double max, double *out) {
    char *end;
    errno = 0;
    double v = strtod(text, &end);
    if (!*text || *end || errno || !isfinite(v) || v < min || v > max) {
        cli_usage_error("render", "%s must be a number in %g..%g, got '%s'", option, min, max,
                        text);
        return -1;
    }
    *out = v;
    return 0;
}

static int parse_size(const char *text, uint32_t *width, uint32_t *height) {
    char buffer[64];
    size_t n = strlen(text);
    if (n == 0 || n >= sizeof buffer) goto bad;
    memcpy(buffer, text, n + 1);
    char *x = strchr(buffer, 'x');
    if (!x) x = strchr(buffer, 'X');
    const char *w = buffer, *h = buffer;
    if (x) {
        *x = '\0';
        h = x + 1;
    }
    if (!cli_is_decimal(w) || !cli_is_decimal(h) || strlen(w) > 6 || strlen(h) > 6) goto bad;
    unsigned long wv = strtoul(w, NULL, 10), hv = strtoul(h, NULL, 10);
    if (wv < 1 || hv < 1 || wv > RENDER_MAX_SIZE || hv > RENDER_MAX_SIZE) goto bad;
    *width = (uint32_t)wv;
    *height = (uint32_t)hv;
    return 0;
bad:
    cli_usage_error("render", "--size must be WxH (or N) with 1..%u pixels each, got '%s'",
                    RENDER_MAX_SIZE, text);
    return -1;
}

static int parse_color(const char *text, uint8_t rgb[3]) {
    const char *t = text[0] == '#' ? text + 1 : text;
    if (strlen(t) != 6) goto bad;
    for (int i = 0; i < 6; i++) {
        char c = t[i];
        if (!((c >= '0' && c <= '9') || (c >= 'a' && c <= 'f') || (c >= 'A' && c <= 'F'))) goto bad;
    }
    unsigned long v = strtoul(t, NULL, 16);
    rgb[0] = (uint8_t)(v >> 16);
    rgb[1] = (uint8_t)(v >> 8);
    rgb[2] = (uint8_t)v;
    return 0;
bad:
    cli_usage_error("render", "--background must be six hex digits RRGGBB, got '%s'", text);
    return -1;
}

static uint32_t default_threads(void) {
    long n = sysconf(_SC_NPROCESSORS_ONLN);
    if (n < 1) return 1;
    return n > (long)RENDER_MAX_THREADS ? RENDER_MAX_THREADS : (uint32_t)n;
}

/* Returns 0 to render, -1 after --help, or an exit code. */
static int parse_arguments(int argc, char **argv, render_options *o) {
    int options_done = 0;
    const char *view_name = "iso";
    int have_azimuth = 0, have_elevation = 0;
    double azimuth = 0, elevation = 0;
    memset(o, 0, sizeof *o);
    o->width = o->height = RENDER_DEFAULT_SIZE;
    o->view.fov_deg = RENDER_DEFAULT_FOV;
    o->view.zoom = 1;
    o->level = UINT32_MAX;
    o->part = UINT32_MAX;
    o->shading = RENDER_SHADE_LAMBERT;
    o->background[0] = (uint8_t)(RENDER_DEFAULT_BACKGROUND >> 16);
    o->background[1] = (uint8_t)(RENDER_DEFAULT_BACKGROUND >> 8);
    o->background[2] = (uint8_t)RENDER_DEFAULT_BACKGROUND;
    o->threads = default_threads();
    o->read_options.struct_size = sizeof o->read_options;

    for (int i = 1; i < argc; ++i) {
        const char *arg = argv[i];
        const char *value;
        int matched;
        int status;
        status = cli_input_output_argument("render", arg, &options_done, &o->input, &o->output,
                                           print_usage);
        if (status == CLI_ARGUMENT_TAKEN) continue;
        if (status != CLI_ARGUMENT_OPTION) return status;
        if (strcmp(arg, "--quiet") == 0 || strcmp(arg, "-q") == 0) {
            o->quiet = 1;
            continue;
        }
        if ((matched = cli_max_memory_option("render", argc, argv, &i, &o->read_options)) != 0) {
            if (matched < 0) return CLI_EXIT_USAGE;
            continue;
        }
        if ((matched = cli_option_value("render", argc, argv, &i, "--size", &value)) != 0) {
            if (matched < 0 || parse_size(value, &o->width, &o->height) != 0) return CLI_EXIT_USAGE;
            continue;
        }
        if ((matched = cli_option_value("render", argc, argv, &i, "--view", &value)) != 0) {
            double a, e;
            if (matched < 0) return CLI_EXIT_USAGE;
            if (render_view_named(value, &a, &e) != 0)
                return cli_usage_error(
                    "render",
                    "--view must be front, back, left, right, top, bottom or iso, got '%s'", value);
            view_name = value;
            continue;
        }
        if ((matched = cli_option_value("render", argc, argv, &i, "--azimuth", &value)) != 0) {
            if (matched < 0 || parse_double("--azimuth", value, -3600, 3600, &azimuth) != 0)
                return CLI_EXIT_USAGE;
            have_azimuth = 1;
            continue;
        }
        if ((matched = cli_option_value("render", argc, argv, &i, "--elevation", &value)) != 0) {
            if (matched < 0 || parse_double("--elevation", value, -90, 90, &elevation) != 0)
                return CLI_EXIT_USAGE;
            have_elevation = 1;
            continue;
        }
        if ((matched = cli_option_value("render", argc, argv, &i, "--up", &value)) != 0) {
            if (matched < 0) return CLI_EXIT_USAGE;
            if (strcmp(value, "y") == 0)
                o->view.up = RENDER_UP_Y;
            else if (strcmp(value, "z") == 0)
                o->view.up = RENDER_UP_Z;
            else
                return cli_usage_error("render", "--up must be y or z, got '%s'", value);
            o->have_up = 1;
            continue;
        }
        if ((matched = cli_option_value("render", argc, argv, &i, "--fov", &value)) != 0) {
            if (matched < 0 || parse_double("--fov", value, 0, 170, &o->view.fov_deg) != 0)
                return CLI_EXIT_USAGE;
            if (o->view.fov_deg >= 170)
                return cli_usage_error("render", "--fov must be below 170 degrees");
            continue;
        }
        if ((matched = cli_option_value("render", argc, argv, &i, "--distance", &value)) != 0) {
            if (matched < 0 || parse_double("--distance", value, 0, 1e9, &o->view.distance) != 0)
                return CLI_EXIT_USAGE;
            if (!(o->view.distance > 0))
                return cli_usage_error("render", "--distance must be above 0");
            continue;
        }
        if ((matched = cli_option_value("render", argc, argv, &i, "--zoom", &value)) != 0) {
            if (matched < 0 || parse_double("--zoom", value, 0, 1e6, &o->view.zoom) != 0)
                return CLI_EXIT_USAGE;
            if (!(o->view.zoom > 0)) return cli_usage_error("render", "--zoom must be above 0");
            continue;
        }
        if ((matched = cli_option_value("render", argc, argv, &i, "--level", &value)) != 0) {
            if (matched < 0 || cli_parse_u32("render", "--level", value, 0, 21, &o->level) != 0)
                return CLI_EXIT_USAGE;
            continue;
        }
        if ((matched = cli_option_value("render", argc, argv, &i, "--part", &value)) != 0) {
            if (matched < 0 ||
                cli_parse_u32("render", "--part", value, 0, UINT32_MAX - 1, &o->part) != 0)
                return CLI_EXIT_USAGE;
            continue;
        }
        if ((matched = cli_option_value("render", argc, argv, &i, "--shade", &value)) != 0) {
            if (matched < 0) return CLI_EXIT_USAGE;
            if (strcmp(value, "lambert") == 0)
                o->shading = RENDER_SHADE_LAMBERT;
            else if (strcmp(value, "face") == 0)
                o->shading = RENDER_SHADE_FACE;
            else if (strcmp(value, "flat") == 0)
                o->shading = RENDER_SHADE_FLAT;
            else
                return cli_usage_error("render", "--shade must be lambert, face or flat, got '%s'",
                                       value);
            continue;
        }
        if ((matched = cli_option_value("render", argc, argv, &i, "--background", &value)) != 0) {
            if (matched < 0 || parse_color(value, o->background) != 0) return CLI_EXIT_USAGE;
            continue;
        }
        if ((matched = cli_option_value("render", argc, argv, &i, "--threads", &value)) != 0) {
            if (matched < 0 || cli_parse_u32("render", "--threads", value, 1, RENDER_MAX_THREADS,
                                             &o->threads) != 0)
                return CLI_EXIT_USAGE;
            continue;
        }
        return cli_usage_error("render", "unknown option '%s'", arg);
    }
    if (!o->input || !o->output)
        return cli_usage_error("render", "needs INPUT.svdag and OUTPUT.png");
    /* Refused before any work: an image named .jpg must not hold a PNG. */
    if (render_image_kind_for_path(o->output) == RENDER_IMAGE_UNKNOWN)
        return cli_usage_error("render",
                               "OUTPUT must end in .png, .jpg or .jpeg (the image "
                               "format), got '%s'",
                               o->output);
    render_view_named(view_name, &o->view.azimuth_deg, &o->view.elevation_deg);
    if (have_azimuth) o->view.azimuth_deg = azimuth;
    if (have_elevation) o->view.elevation_deg = elevation;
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
    render_view view = o->view;
    if (!o->have_up) view.up = cli_file_up_axis(reader) == 2 ? RENDER_UP_Z : RENDER_UP_Y;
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
    render_shading shading = o->shading;
    if (!o->quiet) {
        if (!scene.has_voxels)
            cli_error("render", o->input, "warning: no voxels to draw");
        else if (!colors.has_color)
            cli_error("render", o->input, "note: no color attribute; drawing grey");
        if (o->level != UINT32_MAX && o->level < info.depth && colors.has_color &&
            info.attribute_mode != SVDAG_ATTRIBUTES_LOD)
            cli_error("render", o->input,
                      "note: no LOD attributes; level %u cubes show their first voxel's color",
                      o->level);
    }

    size_t bytes = (size_t)o->width * o->height * 3;
    rgb = malloc(bytes);
    if (!rgb) {
        cli_error("render", o->output, "out of memory for a %ux%u image", o->width, o->height);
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
    render_camera_setup(&job->camera, &view, scene.box_min, scene.box_max, o->width, o->height);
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
    cli_progress_begin(&progress, "render", o->height, o->quiet);
    job->progress = &progress;
    double start = cli_now_seconds();
    run_render(job, o->threads);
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
    if (render_image_write(o->output, render_image_kind_for_path(o->output), rgb, o->width,
                           o->height, message, sizeof message) != 0) {
        cli_error("render", o->output, "%s", message);
        code = CLI_EXIT_IO;
        goto done;
    }
    if (!o->quiet)
        fprintf(stderr,
                "svdag render: %s: %ux%u, azimuth %g elevation %g, %.1f%% of pixels hit, "
                "%.2f s on %u thread%s\n",
                o->output, o->width, o->height, o->view.azimuth_deg, o->view.elevation_deg,
                100.0 * (double)hits / ((double)o->width * o->height), seconds, o->threads,
                o->threads == 1 ? "" : "s");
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
