/*
 * svdag render-sg - ray cast a file's voxels shaded with their
 * spherical-Gaussian light field, or a path-traced reference
 *
 * SYNOPSIS
 *   svdag render-sg MODEL.svdag OUTPUT.png|OUTPUT.exr --env ENV
 *                   [--mode sg|light-field|reference|mesh|visibility|environment]
 *                   [--sg FILE.svsg] [--light-field FILE.svlf] [--mesh MESH]
 *                   [--samples N] [--seed N] [--exposure E] [--background env|black]
 *                   [--compare REFERENCE.exr] [--level L]
 *                   [--size WxH] [--view NAME] [--azimuth DEG] [--elevation DEG]
 *                   [--up y|z] [--fov DEG] [--distance D] [--zoom Z]
 *                   [material and environment options] [--threads N] [--quiet]
 *
 * DESCRIPTION
 *   Casts one ray per pixel into MODEL's voxels (the traversal of `svdag
 *   render`) and shades the voxel hit, seen from direction v (toward the
 *   eye), by --mode:
 *     sg           the sum of the voxel's lobes at v (FILE.svsg's radiance
 *                  stream, whichever basis it holds); default with --sg;
 *     light-field  the baked light field at v, bilinear in its octahedral
 *                  map (FILE.svlf);
 *     reference    a path-traced estimate of the same quantity from the
 *                  voxel's surface point, with MESH and the bake's material
 *                  options (N specular paths per pixel, 16 N diffuse paths
 *                  per voxel);
 *     mesh         the mesh itself path traced (no voxels; N paths a pixel);
 *     visibility   the voxel's environment visibility at the mirror
 *                  direction of v about its normal (the stored normal of
 *                  MODEL), as grey;
 *     environment  the visibility-weighted environment term at the mirror
 *                  direction: visibility x the environment pre-convolved
 *                  with the stream's kernel (svdag_sg_env_term of
 *                  shaders/svdag_sg.h).
 *   Camera options are those of `svdag render` (grid coordinates); the
 *   world placement comes from FILE.svsg, FILE.svlf or MODEL's metadata.
 *   Pixels that hit no voxel show the environment (or black) with alpha 0.
 *   OUTPUT.exr holds linear radiance (RGBA half); OUTPUT.png the display
 *   value: sRGB of min(1, radiance x exposure). --compare prints the PSNR
 *   of this render against REFERENCE.exr on stdout (display values over the
 *   pixels both cover): "psnr DB rmse R pixels N".
 *
 * EXIT STATUS
 *   0 written; 1 usage; 2 I/O error; 3 an input is invalid or does not
 *   belong to MODEL; 4 runtime error; 5 unsupported file.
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
#include "sg_cli.h"
#include "svdag.h"
#include "svdag_sg_pipeline.h"

typedef enum sg_mode {
    MODE_SG,
    MODE_LIGHT_FIELD,
    MODE_REFERENCE,
    MODE_MESH,
    MODE_VISIBILITY,
    MODE_ENVIRONMENT
} sg_mode;

typedef struct sg_render_options {
    const char *input, *output, *env, *sg, *light_field, *mesh, *texture, *compare;
    int mode_set;
    int mode; /* an sg_mode */
    uint32_t samples, level;
    uint64_t seed;
    double exposure;
    int black_background;
    render_camera_options camera;
    svdag_sg_bake_options material;
    svdag_sg_env_options env_options;
    int quiet, json;
} sg_render_options;

static const char *const mode_names[] = {"sg",         "light-field", "reference", "mesh",
                                         "visibility", "environment", NULL};
static const char *const background_names[] = {"env", "black", NULL};

#define FIELD(member) CLI_FIELD(sg_render_options, member)
static const cli_option render_sg_rows[] = {
    {.name = "--env",
     .kind = CLI_OPTION_STRING,
     .field = FIELD(env),
     .metavar = "ENV",
     .flags = CLI_OPTION_REQUIRED,
     .help = "the environment map (.hdr, .exr; equirectangular, +y up)"},
    {.name = "--mode",
     .kind = CLI_OPTION_ENUM,
     .field = FIELD(mode),
     .seen = FIELD(mode_set),
     .choices = mode_names,
     .help = "sg (the voxel's lobes), light-field (the baked map, FILE.svlf), reference (path "
             "traced from the voxel's surface point, needs --mesh), mesh (the mesh itself path "
             "traced), visibility (grey) or environment (visibility x the pre-convolved "
             "environment)",
     .default_text = "sg, or what --sg, --light-field or --mesh give"},
    {.name = "--sg",
     .kind = CLI_OPTION_STRING,
     .field = FIELD(sg),
     .metavar = "FILE.svsg",
     .help = "the lobes, for --mode sg, visibility and environment"},
    {.name = "--light-field",
     .kind = CLI_OPTION_STRING,
     .field = FIELD(light_field),
     .metavar = "FILE.svlf",
     .help = "the baked light field, for --mode light-field"},
    {.name = "--mesh",
     .kind = CLI_OPTION_STRING,
     .field = FIELD(mesh),
     .metavar = "MESH",
     .help = "the mesh, for --mode reference and mesh"},
    {.name = "--samples",
     .kind = CLI_OPTION_UINT,
     .field = FIELD(samples),
     .metavar = "N",
     .min = 1,
     .max = 1u << 20,
     .help = "paths per pixel (reference: N specular per pixel, 16 N diffuse per voxel)",
     .default_text = "64"},
    {.name = "--seed",
     .kind = CLI_OPTION_U64,
     .field = FIELD(seed),
     .metavar = "N",
     .help = "random seed, a decimal number",
     .default_text = "1"},
    {.name = "--exposure",
     .kind = CLI_OPTION_DOUBLE,
     .field = FIELD(exposure),
     .metavar = "E",
     .min = 1e-6,
     .max = 1e6,
     .help = "display scale of the PNG",
     .default_text = "1"},
    {.name = "--background",
     .kind = CLI_OPTION_ENUM,
     .field = FIELD(black_background),
     .metavar = "B",
     .choices = background_names,
     .help = "env (the environment) or black, for pixels that hit no voxel (alpha 0 either way)",
     .default_text = "env"},
    {.name = "--compare",
     .kind = CLI_OPTION_STRING,
     .field = FIELD(compare),
     .metavar = "REF.exr",
     .help = "print \"psnr DB rmse R pixels N\" of this render against REF.exr on stdout "
             "(display values, pixels both cover)"},
    {.name = "--level",
     .kind = CLI_OPTION_UINT,
     .field = FIELD(level),
     .metavar = "L",
     .max = 21,
     .help = "shade the cubes of octree level L (LOD files)"},
    CLI_OPTION_FORMAT(sg_render_options, json),
    CLI_OPTION_PROGRESS,
    CLI_OPTION_QUIET(sg_render_options, quiet, "no summary, warnings or progress"),
    {0},
};
static const cli_option render_sg_texture_rows[] = {
    SG_CLI_TEXTURE_OPTION(sg_render_options, texture),
    {0},
};
#undef FIELD

static const cli_option render_sg_image_rows[] = {
    RENDER_SIZE_OPTION("1..8192", "512x512"),
    RENDER_UP_OPTION("y"),
    {0},
};

static const cli_command_spec render_sg_spec = {
    .name = "render-sg",
    .arguments = "MODEL.svdag OUTPUT.png|OUTPUT.exr",
    .description =
        "Shades MODEL's voxels with their spherical-Gaussian lobes under ENV (or with a\n"
        "path-traced reference). OUTPUT.exr holds linear radiance, OUTPUT.png the\n"
        "display value (sRGB of min(1, radiance x exposure)).",
    .min_positionals = 2,
    .max_positionals = 2,
    .missing = "needs MODEL.svdag and OUTPUT.png or OUTPUT.exr",
};

/* Which inputs each --mode needs; 0 or a usage exit code. */
static int check_mode_inputs(sg_render_options *o) {
    if (!o->mode_set)
        o->mode = o->sg            ? MODE_SG
                  : o->light_field ? MODE_LIGHT_FIELD
                  : o->mesh        ? MODE_REFERENCE
                                   : MODE_SG;
    switch ((sg_mode)o->mode) {
    case MODE_SG:
    case MODE_VISIBILITY:
    case MODE_ENVIRONMENT:
        if (!o->sg) return cli_usage_error("render-sg", "this --mode needs --sg FILE.svsg");
        break;
    case MODE_LIGHT_FIELD:
        if (!o->light_field)
            return cli_usage_error("render-sg", "--mode light-field needs --light-field FILE.svlf");
        break;
    case MODE_REFERENCE:
    case MODE_MESH:
        if (!o->mesh)
            return cli_usage_error("render-sg", "--mode reference and mesh need --mesh MESH");
        break;
    }
    return 0;
}

static int parse_arguments(int argc, char **argv, sg_render_options *o) {
    memset(o, 0, sizeof *o);
    svdag_sg_bake_options_init(&o->material);
    svdag_sg_env_options_init(&o->env_options);
    render_camera_options_init(&o->camera, 512, 8192);
    o->samples = 64;
    o->seed = 1;
    o->exposure = 1;
    o->level = UINT32_MAX;
    const cli_option_group groups[] = {
        {render_sg_rows, o, NULL},
        {render_sg_image_rows, &o->camera, NULL},
        {render_camera_option_rows, &o->camera, NULL},
        {sg_cli_material_rows, &o->material, "Material (reference, mesh)"},
        {render_sg_texture_rows, o, NULL},
        {sg_cli_env_rows, &o->env_options, "Environment"},
    };
    const char *files[2];
    int status = cli_options_parse(&render_sg_spec, groups, sizeof groups / sizeof groups[0], argc,
                                   argv, files, NULL);
    if (status != 0) return status;
    o->input = files[0];
    o->output = files[1];
    if ((status = check_mode_inputs(o)) != 0) return status;
    char ext[16];
    cli_extension(o->output, ext, sizeof ext);
    if (strcmp(ext, "png") != 0 && strcmp(ext, "exr") != 0)
        return cli_usage_error("render-sg", "OUTPUT must end in .png or .exr");
    render_camera_options_finish(&o->camera);
    return 0;
}

/* ---- the job: inputs and the two passes ------------------------------- */

typedef struct pixel_hit {
    uint64_t attribute; /* UINT64_MAX: no voxel */
    uint32_t voxel[3];  /* file-depth grid coordinates */
    uint32_t unique;    /* index into the job's voxel list (reference) */
} pixel_hit;

typedef struct sg_job {
    const sg_render_options *o;
    render_scene scene;
    render_colors colors;
    render_camera camera;
    const svdag_sg_env *env;
    const svdag_sg_stream *radiance, *visibility;
    const svdag_sg_light_field *lf;
    const uint64_t *lf_codes; /* voxel Morton codes of lf, sorted */
    const svdag_sg_tracer *tracer;
    double world_min[3], voxel_size;
    pixel_hit *hits;
    float *rgba;
    /* reference: distinct voxels hit, their surfaces and diffuse radiance */
    uint64_t *voxel_codes;
    size_t voxel_count;
    svdag_sg_surface *surfaces;
    float *diffuse;
    uint8_t *surface_ok;
    atomic_uint next;
    atomic_uint done;
    atomic_int failed;
    cli_progress *progress;
    int pass;
} sg_job;

static void world_direction(const double d[3], float out[3]) {
    double l = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    for (int k = 0; k < 3; k++) out[k] = (float)(d[k] / l);
}

static void background(const sg_job *job, const double direction[3], float *px) {
    float d[3];
    world_direction(direction, d);
    if (job->o->black_background)
        px[0] = px[1] = px[2] = 0;
    else
        svdag_sg_env_radiance(job->env, d, px);
    px[3] = 0;
}

static uint64_t find_code(const uint64_t *codes, size_t n, uint64_t code) {
    size_t lo = 0, hi = n;
    while (lo < hi) {
        size_t mid = (lo + hi) / 2;
        if (codes[mid] < code)
            lo = mid + 1;
        else
            hi = mid;
    }
    return lo < n && codes[lo] == code ? lo : UINT64_MAX;
}

/* Pass 0: what each pixel sees. Pass 1 (reference): surfaces and diffuse
 * light of the distinct voxels. Pass 2: the shading. */
static void work_item(sg_job *job, uint32_t item) {
    const sg_render_options *o = job->o;
    const render_camera *c = &job->camera;
    if (job->pass == 1) {
        uint64_t code = job->voxel_codes[item];
        uint32_t x, y, z;
        svdag_morton_decode(code, &x, &y, &z);
        double center[3] = {job->world_min[0] + (x + 0.5) * job->voxel_size,
                            job->world_min[1] + (y + 0.5) * job->voxel_size,
                            job->world_min[2] + (z + 0.5) * job->voxel_size};
        svdag_sg_surface *s = &job->surfaces[item];
        if (svdag_sg_tracer_voxel_surface(job->tracer, center, job->voxel_size, s) == SVDAG_OK) {
            job->surface_ok[item] = 1;
            svdag_sg_tracer_diffuse(job->tracer, s, 16 * o->samples, o->seed * 1000003u + code,
                                    &job->diffuse[(size_t)item * 3]);
        }
        return;
    }
    uint32_t row = item;
    for (uint32_t col = 0; col < c->width; col++) {
        size_t p = (size_t)row * c->width + col;
        double origin[3], direction[3];
        render_camera_ray(c, col, row, origin, direction);
        float *px = &job->rgba[p * 4];
        pixel_hit *h = &job->hits[p];
        if (job->pass == 0) {
            h->attribute = UINT64_MAX;
            if (o->mode == MODE_MESH) {
                double wo[3];
                for (int k = 0; k < 3; k++) wo[k] = job->world_min[k] + origin[k] * job->voxel_size;
                int hit = svdag_sg_tracer_trace(job->tracer, wo, direction, o->samples,
                                                o->seed * 1000003u + p, px);
                px[3] = hit ? 1.0f : 0.0f;
                if (!hit && o->black_background) px[0] = px[1] = px[2] = 0;
                continue;
            }
            render_hit hit;
            int found = render_trace(&job->scene, origin, direction, &hit);
            if (found < 0) {
                atomic_store(&job->failed, (int)SVDAG_ERR_MALFORMED);
                return;
            }
            if (!found) {
                background(job, direction, px);
                continue;
            }
            h->attribute = hit.attribute_index;
            double len = sqrt(direction[0] * direction[0] + direction[1] * direction[1] +
                              direction[2] * direction[2]);
            for (int k = 0; k < 3; k++) {
                /* Just past the entry point: inside the voxel hit. */
                double q = origin[k] + direction[k] * hit.t + direction[k] / len * 1e-4;
                double f = floor(q);
                h->voxel[k] = f < 0 ? 0 : (uint32_t)f;
            }
            continue;
        }
        /* pass 2 */
        if (o->mode == MODE_MESH || h->attribute == UINT64_MAX) continue;
        float v[3];
        world_direction(direction, v);
        for (int k = 0; k < 3; k++) v[k] = -v[k]; /* toward the eye */
        px[3] = 1;
        switch (o->mode) {
        case MODE_SG: svdag_sg_stream_eval(job->radiance, h->attribute, v, px); break;
        case MODE_LIGHT_FIELD: {
            uint64_t code = svdag_morton_encode(h->voxel[0], h->voxel[1], h->voxel[2]);
            svdag_sg_light_field_info info;
            svdag_sg_light_field_get_info(job->lf, &info);
            uint64_t voxel = find_code(job->lf_codes, (size_t)info.voxel_count, code);
            if (voxel == UINT64_MAX)
                px[0] = px[1] = px[2] = 0;
            else
                svdag_sg_light_field_lookup(job->lf, voxel, v, px);
            break;
        }
        case MODE_REFERENCE: {
            uint32_t u = h->unique;
            if (!job->surface_ok[u]) {
                px[0] = px[1] = px[2] = 0;
                break;
            }
            float spec[3];
            svdag_sg_tracer_specular(job->tracer, &job->surfaces[u], v, o->samples,
                                     o->seed * 1000003u + p, spec);
            for (int k = 0; k < 3; k++) px[k] = job->diffuse[(size_t)u * 3 + k] + spec[k];
            break;
        }
        case MODE_VISIBILITY:
        case MODE_ENVIRONMENT: {
            double n[3];
            if (render_normal_fetch(&job->colors, h->attribute, n) != SVDAG_OK) {
                px[0] = px[1] = px[2] = 0;
                break;
            }
            double vn = v[0] * n[0] + v[1] * n[1] + v[2] * n[2];
            if (vn < 0) { /* the stored normal may face away from the eye */
                for (int k = 0; k < 3; k++) n[k] = -n[k];
                vn = -vn;
            }
            float r[3], vis[3];
            for (int k = 0; k < 3; k++) r[k] = (float)(2 * vn * n[k] - v[k]);
            svdag_sg_stream_eval(job->visibility, h->attribute, r, vis);
            float w = vis[0] < 0 ? 0 : vis[0] > 1 ? 1 : vis[0];
            if (o->mode == MODE_VISIBILITY) {
                px[0] = px[1] = px[2] = w;
            } else {
                svdag_sg_stream_info si;
                svdag_sg_stream_get_info(job->visibility, &si);
                float e[3];
                svdag_sg_env_preconvolved(job->env, r, si.kernel_sharpness, e);
                for (int k = 0; k < 3; k++) px[k] = w * e[k];
            }
            break;
        }
        case MODE_MESH: break;
        }
    }
}

static void run_items(sg_job *job, int reports) {
    uint32_t count = job->pass == 1 ? (uint32_t)job->voxel_count : job->camera.height;
    for (;;) {
        if (atomic_load(&job->failed)) return;
        unsigned item = atomic_fetch_add(&job->next, 1u);
        if (item >= count) return;
        work_item(job, item);
        unsigned done = atomic_fetch_add(&job->done, 1u) + 1;
        if (reports) cli_progress_update(job->progress, done);
    }
}

static void *worker(void *arg) {
    run_items(arg, 0);
    return NULL;
}

static void run_pass(sg_job *job, int pass, const char *label) {
    job->pass = pass;
    atomic_store(&job->next, 0u);
    atomic_store(&job->done, 0u);
    cli_progress progress;
    cli_progress_begin(&progress, label, pass == 1 ? job->voxel_count : job->camera.height,
                       job->o->quiet);
    job->progress = &progress;
    uint32_t threads = job->o->camera.threads;
    pthread_t *ids = threads > 1 ? malloc((threads - 1) * sizeof *ids) : NULL;
    uint32_t started = 0;
    for (; ids && started < threads - 1; started++)
        if (pthread_create(&ids[started], NULL, worker, job) != 0) break;
    run_items(job, 1);
    for (uint32_t i = 0; i < started; i++) pthread_join(ids[i], NULL);
    free(ids);
    cli_progress_end(&progress);
}

static int compare_u64(const void *a, const void *b) {
    uint64_t x = *(const uint64_t *)a, y = *(const uint64_t *)b;
    return x < y ? -1 : x > y;
}

/* The distinct voxels the pixels hit, and each pixel's index among them. */
static int collect_voxels(sg_job *job) {
    size_t pixels = (size_t)job->camera.width * job->camera.height, n = 0;
    job->voxel_codes = malloc((pixels + 1) * sizeof *job->voxel_codes);
    if (!job->voxel_codes) return -1;
    for (size_t p = 0; p < pixels; p++)
        if (job->hits[p].attribute != UINT64_MAX)
            job->voxel_codes[n++] = svdag_morton_encode(
                job->hits[p].voxel[0], job->hits[p].voxel[1], job->hits[p].voxel[2]);
    qsort(job->voxel_codes, n, sizeof *job->voxel_codes, compare_u64);
    size_t unique = 0;
    for (size_t i = 0; i < n; i++)
        if (unique == 0 || job->voxel_codes[unique - 1] != job->voxel_codes[i])
            job->voxel_codes[unique++] = job->voxel_codes[i];
    job->voxel_count = unique;
    for (size_t p = 0; p < pixels; p++)
        if (job->hits[p].attribute != UINT64_MAX)
            job->hits[p].unique = (uint32_t)find_code(job->voxel_codes, unique,
                                                      svdag_morton_encode(job->hits[p].voxel[0],
                                                                          job->hits[p].voxel[1],
                                                                          job->hits[p].voxel[2]));
    job->surfaces = calloc(unique + 1, sizeof *job->surfaces);
    job->diffuse = calloc((unique + 1) * 3, sizeof *job->diffuse);
    job->surface_ok = calloc(unique + 1, 1);
    return job->surfaces && job->diffuse && job->surface_ok ? 0 : -1;
}

/* Placement of the grid in the world from MODEL's metadata (svdag.transform:
 * index to world, the voxel centre at its index). */
static int placement_from_metadata(const svdag_reader *reader, double world_min[3],
                                   double *voxel_size) {
    const char *value;
    size_t length;
    if (svdag_reader_metadata_get(reader, "svdag.transform", &value, &length) != SVDAG_OK ||
        length > 1000)
        return -1;
    char text[1024];
    memcpy(text, value, length);
    text[length] = '\0';
    double m[16];
    char *p = text;
    for (int k = 0; k < 16; k++) {
        char *end;
        m[k] = strtod(p, &end);
        if (end == p) return -1;
        p = end;
    }
    if (!(m[0] > 0)) return -1;
    *voxel_size = m[0];
    for (int k = 0; k < 3; k++) world_min[k] = m[12 + k] - 0.5 * m[0];
    return 0;
}

/* The result: one line on stderr (and --compare's on stdout), or one JSON
 * object on stdout (JSON.md). */
static void print_summary(const sg_render_options *o, double covered, double seconds,
                          const svdag_sg_image_stats *compared) {
    const render_camera_options *c = &o->camera;
    if (o->json) {
        printf("{\"input\": ");
        cli_json_cstring(stdout, o->input);
        printf(", \"output\": ");
        cli_json_cstring(stdout, o->output);
        printf(", \"mode\": \"%s\", \"width\": %u, \"height\": %u, \"azimuth\": ",
               mode_names[o->mode], c->width, c->height);
        cli_json_number(stdout, c->view.azimuth_deg, 3);
        printf(", \"elevation\": ");
        cli_json_number(stdout, c->view.elevation_deg, 3);
        printf(", \"covered_fraction\": ");
        cli_json_number(stdout, covered, 6);
        printf(", \"seconds\": ");
        cli_json_number(stdout, seconds, 3);
        printf(", \"compare\": ");
        if (compared) {
            printf("{\"reference\": ");
            cli_json_cstring(stdout, o->compare);
            printf(", \"psnr\": ");
            cli_json_number(stdout, compared->psnr, 3);
            printf(", \"rmse\": ");
            cli_json_number(stdout, compared->rmse, 6);
            printf(", \"pixels\": %" PRIu64 "}}\n", compared->pixels);
        } else {
            printf("null}\n");
        }
        return;
    }
    if (o->quiet) return;
    fprintf(stderr, "svdag render-sg: %s: %ux%u, azimuth %g elevation %g, %.1f%% covered, %.2f s\n",
            o->output, c->width, c->height, c->view.azimuth_deg, c->view.elevation_deg,
            100.0 * covered, seconds);
}

int cmd_render_sg(int argc, char **argv) {
    sg_render_options o;
    int status = parse_arguments(argc, argv, &o);
    if (status) return status < 0 ? CLI_EXIT_OK : status;
    sg_job job;
    memset(&job, 0, sizeof job);
    job.o = &o;
    svdag_reader *reader = NULL;
    svdag_sg_env *env = NULL;
    svdag_sg_file *sg = NULL;
    svdag_sg_light_field *lf = NULL;
    svdag_mesh_scene *scene = NULL;
    svdag_sg_tracer *tracer = NULL;
    uint64_t *lf_codes = NULL;
    uint8_t *rgb8 = NULL;
    svdag_error error;
    memset(&error, 0, sizeof error);
    int code = CLI_EXIT_OK;
    double start = cli_now_seconds();

    svdag_result r = svdag_reader_open_mmap(o.input, NULL, &reader, &error);
    if (r) {
        cli_error_result("render-sg", o.input, r, &error);
        return cli_exit_code_for_result(r);
    }
    svdag_info info;
    memset(&info, 0, sizeof info);
    info.struct_size = sizeof info;
    r = svdag_reader_info(reader, &info);
    if (!r && o.level != UINT32_MAX && o.level > info.depth) {
        cli_error("render-sg", o.input, "--level %u: the file's depth is %u", o.level, info.depth);
        code = CLI_EXIT_USAGE;
        goto done;
    }
    if (!r)
        r = render_scene_init(&job.scene, reader, UINT32_MAX,
                              o.level == UINT32_MAX ? info.depth : o.level);
    if (!r) r = render_colors_init(&job.colors, reader);
    if (r) {
        cli_error_result("render-sg", o.input, r, NULL);
        code = cli_exit_code_for_result(r);
        goto done;
    }
    svdag_part_info part;
    memset(&part, 0, sizeof part);
    part.struct_size = sizeof part;
    uint64_t attribute_count = 0;
    for (uint32_t p = 0; p < info.part_count; p++)
        if (svdag_reader_part(reader, p, &part) == SVDAG_OK)
            attribute_count += part.attribute_count;

    code = sg_cli_load_inputs("render-sg",
                              o.mode == MODE_REFERENCE || o.mode == MODE_MESH ? o.mesh : NULL,
                              o.texture, o.env, &o.env_options, o.quiet, &scene, &env);
    if (code) goto done;
    job.env = env;
    int placed = 0;
    if (o.sg) {
        r = svdag_sg_file_read(o.sg, &sg, &error);
        if (r) {
            cli_error("render-sg", NULL, "%s", error.message);
            code = cli_exit_code_for_result(r);
            goto done;
        }
        job.radiance = svdag_sg_file_find(sg, SVDAG_SG_SEMANTIC_RADIANCE);
        job.visibility = svdag_sg_file_find(sg, SVDAG_SG_SEMANTIC_VISIBILITY);
        svdag_sg_stream_info si;
        const svdag_sg_stream *any = job.radiance ? job.radiance : job.visibility;
        svdag_sg_stream_get_info(any, &si);
        int lod = si.layout == SVDAG_SG_LAYOUT_LOD;
        if ((lod != (info.attribute_mode == SVDAG_ATTRIBUTES_LOD)) ||
            si.element_count != attribute_count || si.depth != info.depth) {
            cli_error("render-sg", o.sg,
                      "its %" PRIu64 " %s elements at depth %u do not match %s (%" PRIu64
                      " %s attributes, depth %u)",
                      si.element_count, lod ? "LOD" : "voxel", si.depth, o.input, attribute_count,
                      info.attribute_mode == SVDAG_ATTRIBUTES_LOD ? "LOD" : "voxel", info.depth);
            code = CLI_EXIT_INVALID;
            goto done;
        }
        if ((o.mode == MODE_SG && !job.radiance) ||
            ((o.mode == MODE_VISIBILITY || o.mode == MODE_ENVIRONMENT) && !job.visibility)) {
            cli_error("render-sg", o.sg, "has no %s stream",
                      o.mode == MODE_SG ? "radiance" : "visibility");
            code = CLI_EXIT_INVALID;
            goto done;
        }
        if ((o.mode == MODE_VISIBILITY || o.mode == MODE_ENVIRONMENT) && !job.colors.has_normal) {
            cli_error("render-sg", o.input,
                      "has no normals (bake-sg writes them) for the mirror direction");
            code = CLI_EXIT_INVALID;
            goto done;
        }
        svdag_sg_light_field_info pl;
        svdag_sg_file_placement(sg, &pl);
        memcpy(job.world_min, pl.world_min, sizeof job.world_min);
        job.voxel_size = pl.voxel_size;
        placed = 1;
    }
    if (o.light_field) {
        r = svdag_sg_light_field_read(o.light_field, &lf, &error);
        if (r) {
            cli_error("render-sg", NULL, "%s", error.message);
            code = sg_cli_exit_code(r);
            goto done;
        }
        svdag_sg_light_field_info li;
        svdag_sg_light_field_get_info(lf, &li);
        if (li.depth != info.depth) {
            cli_error("render-sg", o.light_field, "depth %u, but %s has depth %u", li.depth,
                      o.input, info.depth);
            code = CLI_EXIT_INVALID;
            goto done;
        }
        lf_codes = malloc((size_t)li.voxel_count * sizeof *lf_codes);
        if (!lf_codes) {
            code = CLI_EXIT_RUNTIME;
            goto done;
        }
        const uint32_t *xyz = svdag_sg_light_field_voxels(lf);
        for (uint64_t v = 0; v < li.voxel_count; v++)
            lf_codes[v] = svdag_morton_encode(xyz[v * 3], xyz[v * 3 + 1], xyz[v * 3 + 2]);
        job.lf = lf;
        job.lf_codes = lf_codes;
        if (!placed) {
            memcpy(job.world_min, li.world_min, sizeof job.world_min);
            job.voxel_size = li.voxel_size;
            placed = 1;
        }
    }
    if (!placed && placement_from_metadata(reader, job.world_min, &job.voxel_size) != 0) {
        cli_error("render-sg", o.input,
                  "no placement (svdag.transform) to put the voxels in the world");
        code = CLI_EXIT_INVALID;
        goto done;
    }
    if (scene) {
        svdag_sg_bake_options bo = o.material;
        /* The reference shades the voxel's surface as the bake did (textures
         * filtered to the voxel); the mesh render at full detail. */
        r = svdag_sg_tracer_create(scene, env, &bo, o.mode == MODE_REFERENCE ? job.voxel_size : 0.0,
                                   &tracer, &error);
        if (r) {
            cli_error("render-sg", o.mesh, "%s", error.message);
            code = sg_cli_exit_code(r);
            goto done;
        }
        job.tracer = tracer;
    }

    render_camera_setup(&job.camera, &o.camera.view, job.scene.box_min, job.scene.box_max,
                        o.camera.width, o.camera.height);
    size_t pixels = (size_t)o.camera.width * o.camera.height;
    job.hits = calloc(pixels, sizeof *job.hits);
    job.rgba = calloc(pixels * 4, sizeof *job.rgba);
    if (!job.hits || !job.rgba) {
        cli_error("render-sg", o.output, "out of memory for a %ux%u image", o.camera.width,
                  o.camera.height);
        code = CLI_EXIT_RUNTIME;
        goto done;
    }
    atomic_init(&job.failed, 0);
    run_pass(&job, 0, o.mode == MODE_MESH ? "path tracing" : "casting");
    if (o.mode == MODE_REFERENCE) {
        if (collect_voxels(&job) != 0) {
            cli_error("render-sg", o.output, "out of memory");
            code = CLI_EXIT_RUNTIME;
            goto done;
        }
        run_pass(&job, 1, "diffuse");
    }
    if (o.mode != MODE_MESH)
        run_pass(&job, 2, o.mode == MODE_REFERENCE ? "path tracing" : "shading");
    if (atomic_load(&job.failed)) {
        cli_error_result("render-sg", o.input, (svdag_result)atomic_load(&job.failed), NULL);
        code = CLI_EXIT_INVALID;
        goto done;
    }
    double seconds = cli_now_seconds() - start;

    char ext[16];
    cli_extension(o.output, ext, sizeof ext);
    if (strcmp(ext, "exr") == 0) {
        r = svdag_sg_image_write_exr(o.output, job.rgba, o.camera.width, o.camera.height, &error);
        if (r) {
            cli_error("render-sg", NULL, "%s", error.message);
            code = CLI_EXIT_IO;
            goto done;
        }
    } else {
        rgb8 = malloc(pixels * 3);
        if (!rgb8) {
            code = CLI_EXIT_RUNTIME;
            goto done;
        }
        for (size_t p = 0; p < pixels; p++)
            for (int k = 0; k < 3; k++)
                rgb8[p * 3 + k] = (uint8_t)lrintf(
                    svdag_sg_tonemap(job.rgba[p * 4 + k], (float)o.exposure) * 255.0f);
        char message[256];
        if (render_png_write(o.output, rgb8, o.camera.width, o.camera.height, message,
                             sizeof message) != 0) {
            cli_error("render-sg", o.output, "%s", message);
            code = CLI_EXIT_IO;
            goto done;
        }
    }
    svdag_sg_image_stats compared;
    if (o.compare) {
        float *ref = NULL;
        uint32_t rw, rh;
        r = svdag_sg_image_read_exr(o.compare, &ref, &rw, &rh, &error);
        if (r) {
            cli_error("render-sg", NULL, "%s", error.message);
            code = sg_cli_exit_code(r);
            goto done;
        }
        if (rw != o.camera.width || rh != o.camera.height) {
            cli_error("render-sg", o.compare, "is %ux%u, the render %ux%u", rw, rh, o.camera.width,
                      o.camera.height);
            svdag_sg_image_free(ref);
            code = CLI_EXIT_USAGE;
            goto done;
        }
        svdag_sg_image_compare(ref, job.rgba, o.camera.width, o.camera.height, (float)o.exposure,
                               &compared);
        svdag_sg_image_free(ref);
        if (!o.json)
            printf("psnr %.3f rmse %.6f pixels %" PRIu64 "\n", compared.psnr, compared.rmse,
                   compared.pixels);
    }
    uint64_t covered = 0;
    for (size_t p = 0; p < pixels; p++) covered += job.rgba[p * 4 + 3] > 0;
    print_summary(&o, (double)covered / (double)pixels, seconds, o.compare ? &compared : NULL);
done:
    free(rgb8);
    free(job.hits);
    free(job.rgba);
    free(job.voxel_codes);
    free(job.surfaces);
    free(job.diffuse);
    free(job.surface_ok);
    free(lf_codes);
    svdag_sg_tracer_destroy(tracer);
    svdag_mesh_scene_destroy(scene);
    svdag_sg_light_field_destroy(lf);
    svdag_sg_file_destroy(sg);
    svdag_sg_env_destroy(env);
    render_scene_free(&job.scene);
    svdag_reader_close(reader);
    return code;
}
