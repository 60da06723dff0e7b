/*
 * svdag bake-sg - bake a mesh's light field under an environment map and fit
 * spherical-Gaussian lobes to its voxels
 *
 * SYNOPSIS
 *   svdag bake-sg MESH ENV OUTPUT.svdag [--resolution N | --depth D]
 *                 [--directions R] [--samples S] [--diffuse-samples S]
 *                 [--passes P] [--time-limit SECONDS] [--bounces B] [--direct-only]
 *                 [--visibility-samples M] [--no-visibility] [--seed N]
 *                 [material, environment and fit options] [--sg FILE.svsg]
 *                 [--light-field FILE.svlf] [--zstd [LEVEL]] [--threads N]
 *                 [--format text|json] [--progress] [--quiet]
 *
 * DESCRIPTION
 *   Voxelizes MESH (glTF, OBJ, ... as `svdag voxelize` does: one part,
 *   colors and normals) into OUTPUT.svdag, path traces with Embree the
 *   radiance every surface voxel sends toward each texel direction of an
 *   R x R octahedral map under the environment ENV (.hdr or .exr,
 *   equirectangular, +y up), with visibility and B indirect bounces, Lambert
 *   and GGX from the glTF metallic-roughness material, and its
 *   illumination-weighted environment visibility; then fits K free
 *   spherical-Gaussian lobes per voxel, ordered consistently between
 *   neighbours, and writes them to the side file OUTPUT.svsg (or --sg
 *   FILE): the draft `sg` stream of spec/sg-draft.md, element i for the
 *   voxel of attribute index i (with --lod, for the node of LOD attribute
 *   index i: OUTPUT.svdag is then built with LOD attributes).
 *   The same inputs, options and seed give the same files for any thread
 *   count; with --time-limit, for the same number of passes (reported).
 *
 * OPTIONS
 *   --resolution N       grid of N voxels per axis, rounded up to a power of
 *                        2 (4..4096). Default 128.
 *   --depth D            grid of 2^D voxels per axis, 2..12.
 *   --directions R       octahedral map of R x R directions per voxel, 2..64
 *                        (default 16).
 *   --samples S          specular paths per direction and pass (default 4).
 *   --diffuse-samples S  diffuse paths per voxel and pass (default 64).
 *   --passes P           passes (default 1; with --time-limit at most P).
 *   --time-limit SEC     stop after the pass during which SEC seconds went by.
 *   --bounces B          indirect bounces (default 1).
 *   --direct-only        no indirect light.
 *   --visibility-samples M  sphere directions of the visibility bake (default 512).
 *   --no-visibility      no visibility bake (and no visibility lobes).
 *   --seed N             random seed (default 1).
 *   --sg FILE            the side file (default: OUTPUT with .svsg).
 *   --light-field FILE   also keep the baked light field (.svlf) for
 *                        `svdag fit-sg` and `svdag render-sg --mode light-field`.
 *   --zstd [LEVEL]       compress OUTPUT.svdag's sections with zstd, LEVEL
 *                        1..22 (default 3; 19 for archives).
 *   --threads N          threads (default: all processors).
 *   --quiet, -q          no summary, warnings or progress.
 *   Material, environment, fit and side-file options: see `svdag bake-sg --help`.
 *
 * EXIT STATUS
 *   0 written; 1 usage; 2 I/O error (an input missing or unreadable, an
 *   output not writable); 3 invalid input (a mesh or map that does not
 *   decode or ends early, a map that is not 2:1, a mesh without materials
 *   and no --roughness); 4 runtime error; 5 unsupported.
 */
#include <inttypes.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "cli_commands.h"
#include "cli_common.h"
#include "cli_options.h"
#include "sg_cli.h"
#include "svdag.h"
#include "svdag_mesh.h"
#include "svdag_sg_pipeline.h"

typedef struct bake_arguments {
    const char *mesh, *env, *output, *sg, *light_field, *texture;
    uint32_t depth, threads;
    svdag_sg_bake_options bake;
    svdag_sg_env_options env_options;
    svdag_sg_fit_options fit;
    svdag_sg_write_options write;
    uint32_t resolution; /* --resolution, before rounding to depth */
    int zstd, zstd_level;
    int quiet, json;
} bake_arguments;

/* --visibility-lobes not given: 4 unless --no-visibility. */
#define VISIBILITY_LOBES_UNSET UINT32_MAX

static uint32_t depth_for_resolution(uint32_t resolution) {
    uint32_t depth = 2;
    while (depth < 12 && ((uint32_t)1 << depth) < resolution) ++depth;
    return depth;
}

static int parse_resolution(const char *command, const cli_option *option, const char *value,
                            void *base) {
    bake_arguments *a = base;
    (void)command;
    (void)option;
    (void)value;
    a->depth = depth_for_resolution(a->resolution);
    return 0;
}

#define FIELD(member) CLI_FIELD(bake_arguments, member)
static const cli_option bake_rows[] = {
    {.name = "--resolution",
     .kind = CLI_OPTION_UINT,
     .field = FIELD(resolution),
     .metavar = "N",
     .min = 4,
     .max = 4096,
     .parse = parse_resolution,
     .help = "voxels per axis, rounded up to a power of 2",
     .default_text = "128"},
    {.name = "--depth",
     .kind = CLI_OPTION_UINT,
     .field = FIELD(depth),
     .metavar = "D",
     .min = 2,
     .max = 12,
     .help = "grid of 2^D voxels per axis"},
    {.name = "--directions",
     .kind = CLI_OPTION_UINT,
     .field = FIELD(bake.directions),
     .metavar = "R",
     .min = 2,
     .max = 64,
     .help = "an R x R octahedral map of directions per voxel",
     .default_text = "16"},
    {.name = "--samples",
     .kind = CLI_OPTION_UINT,
     .field = FIELD(bake.samples),
     .metavar = "S",
     .min = 1,
     .max = 65536,
     .help = "specular paths per direction and pass",
     .default_text = "4"},
    {.name = "--diffuse-samples",
     .kind = CLI_OPTION_UINT,
     .field = FIELD(bake.diffuse_samples),
     .metavar = "S",
     .min = 1,
     .max = 1048576,
     .help = "diffuse paths per voxel and pass",
     .default_text = "64"},
    {.name = "--passes",
     .kind = CLI_OPTION_UINT,
     .field = FIELD(bake.passes),
     .metavar = "P",
     .min = 1,
     .max = 1000000,
     .help = "passes",
     .default_text = "1; with --time-limit, at most P"},
    {.name = "--time-limit",
     .kind = CLI_OPTION_DOUBLE,
     .field = FIELD(bake.time_limit),
     .metavar = "SEC",
     .min = 0.001,
     .max = 1e7,
     .unit = "seconds",
     .help = "stop after the pass during which SEC seconds went by"},
    {.name = "--bounces",
     .kind = CLI_OPTION_UINT,
     .field = FIELD(bake.bounces),
     .metavar = "B",
     .min = 1,
     .max = 16,
     .help = "indirect bounces",
     .default_text = "1"},
    {.name = "--direct-only",
     .kind = CLI_OPTION_FLAG,
     .field = FIELD(bake.direct_only),
     .help = "no indirect light"},
    {.name = "--visibility-samples",
     .kind = CLI_OPTION_UINT,
     .field = FIELD(bake.visibility_samples),
     .metavar = "M",
     .min = 16,
     .max = 65536,
     .help = "sphere directions of the visibility bake",
     .default_text = "512"},
    {.name = "--no-visibility",
     .kind = CLI_OPTION_FLAG,
     .field = FIELD(bake.no_visibility),
     .help = "no visibility bake (and no visibility lobes)"},
    {.name = "--seed",
     .kind = CLI_OPTION_U64,
     .field = FIELD(bake.seed),
     .metavar = "N",
     .help = "random seed, a decimal number: same seed, same files for any thread count",
     .default_text = "1"},
    {.name = "--sg",
     .kind = CLI_OPTION_STRING,
     .field = FIELD(sg),
     .metavar = "FILE.svsg",
     .help = "the side file",
     .default_text = "OUTPUT with .svsg"},
    {.name = "--light-field",
     .kind = CLI_OPTION_STRING,
     .field = FIELD(light_field),
     .metavar = "FILE.svlf",
     .help = "also keep the baked light field, for fit-sg and render-sg --mode light-field"},
    CLI_OPTION_ZSTD(bake_arguments, zstd_level, zstd),
    CLI_OPTION_THREADS(bake_arguments, threads, 1024, "threads", "all processors"),
    CLI_OPTION_FORMAT(bake_arguments, json),
    CLI_OPTION_PROGRESS,
    CLI_OPTION_QUIET(bake_arguments, quiet, "no summary, warnings or progress"),
    {0},
};
static const cli_option bake_texture_rows[] = {
    SG_CLI_TEXTURE_OPTION(bake_arguments, texture),
    {0},
};
#undef FIELD

static const cli_command_spec bake_spec = {
    .name = "bake-sg",
    .arguments = "MESH ENV OUTPUT.svdag",
    .description =
        "Voxelizes MESH into OUTPUT.svdag, path traces each voxel's light field under the\n"
        "environment map ENV (.hdr, .exr) and writes its spherical-Gaussian lobes to\n"
        "OUTPUT.svsg.",
    .min_positionals = 3,
    .max_positionals = 3,
    .missing = "needs MESH, ENV and OUTPUT.svdag",
};

/* What the options mean together; 0 or a usage exit code. */
static int check_arguments(bake_arguments *a) {
    if (a->fit.basis == SVDAG_SG_BASIS_FREE && a->fit.lobe_count > 16)
        return cli_usage_error("bake-sg", "--lobes: at most 16 free lobes");
    if (a->fit.basis == SVDAG_SG_BASIS_SH && a->fit.lobe_count > 3)
        return cli_usage_error("bake-sg", "--lobes: SH degree at most 3");
    if (a->bake.no_visibility) {
        if (a->fit.visibility_lobe_count != VISIBILITY_LOBES_UNSET && a->fit.visibility_lobe_count)
            return cli_usage_error("bake-sg", "--visibility-lobes needs the visibility bake");
        a->fit.visibility_lobe_count = 0;
    } else if (a->fit.visibility_lobe_count == VISIBILITY_LOBES_UNSET) {
        a->fit.visibility_lobe_count = 4;
    }
    a->bake.depth = a->depth;
    a->bake.thread_count = a->threads;
    a->fit.thread_count = a->threads;
    return 0;
}

static int parse_arguments(int argc, char **argv, bake_arguments *a) {
    memset(a, 0, sizeof *a);
    svdag_sg_bake_options_init(&a->bake);
    svdag_sg_env_options_init(&a->env_options);
    svdag_sg_fit_options_init(&a->fit);
    svdag_sg_write_options_init(&a->write);
    a->write.zstd_level = CLI_ZSTD_DEFAULT_LEVEL;
    a->depth = 7;
    a->bake.seed = 1;
    a->fit.visibility_lobe_count = VISIBILITY_LOBES_UNSET;
    const cli_option_group groups[] = {
        {bake_rows, a, NULL},
        {sg_cli_material_rows, &a->bake, "Material"},
        {bake_texture_rows, a, NULL},
        {sg_cli_env_rows, &a->env_options, "Environment"},
        {sg_cli_fit_rows, &a->fit, "Fit"},
        {sg_cli_write_rows, &a->write, "Side file"},
    };
    const char *files[3];
    int status = cli_options_parse(&bake_spec, groups, sizeof groups / sizeof groups[0], argc, argv,
                                   files, NULL);
    if (status != 0) return status;
    a->mesh = files[0];
    a->env = files[1];
    a->output = files[2];
    return check_arguments(a);
}

/* OUTPUT with its .svdag extension (if any) replaced by .svsg. */
static char *side_file_name(const char *output) {
    size_t n = strlen(output);
    const char *dot = strrchr(output, '.'), *slash = strrchr(output, '/');
    if (dot && (!slash || dot > slash)) n = (size_t)(dot - output);
    char *name = malloc(n + 6);
    if (name) {
        memcpy(name, output, n);
        memcpy(name + n, ".svsg", 6);
    }
    return name;
}

/* What print_summary reports. */
typedef struct bake_summary {
    const svdag_sg_bake_stats *bake;
    const svdag_sg_fit_stats *fit;
    const svdag_sg_light_field_info *placement;
    const svdag_sg_stream *stream;
    const char *side;
    uint64_t side_bytes;
    double seconds;
} bake_summary;

static const char *basis_name(uint32_t basis) {
    return basis == SVDAG_SG_BASIS_FREE ? "free" : basis == SVDAG_SG_BASIS_FIXED ? "fixed" : "sh";
}

static void print_json_summary(const bake_arguments *a, const bake_summary *s,
                               const svdag_sg_stream_info *si) {
    printf("{\"mesh\": ");
    cli_json_cstring(stdout, a->mesh);
    printf(", \"env\": ");
    cli_json_cstring(stdout, a->env);
    printf(", \"output\": ");
    cli_json_cstring(stdout, a->output);
    printf(", \"side_file\": ");
    cli_json_cstring(stdout, s->side);
    printf(", \"light_field\": ");
    if (a->light_field)
        cli_json_cstring(stdout, a->light_field);
    else
        fputs("null", stdout);
    printf(", \"voxels\": %" PRIu64 ", \"resolution\": %u, \"directions\": %u, \"passes\": %u"
           ", \"rays\": %" PRIu64 ", \"fallback_voxels\": %" PRIu64 ", \"basis\": \"%s\""
           ", \"elements\": %" PRIu64 ", \"element_bytes\": %u, \"side_file_bytes\": %" PRIu64,
           s->bake->voxel_count, 1u << a->depth, s->placement->directions, s->bake->passes,
           s->bake->rays, s->bake->fallback_voxels, basis_name(si->basis), si->element_count,
           si->element_bytes, s->side_bytes);
    printf(", \"relative_rmse\": ");
    cli_json_number(stdout, s->fit->relative_rmse, 4);
    printf(", \"relative_rmse_quantized\": ");
    cli_json_number(stdout, s->fit->relative_rmse_quantized, 4);
    printf(", \"psnr_quantized\": ");
    cli_json_number(stdout, s->fit->psnr_quantized, 3);
    printf(", \"seconds\": {\"bake\": ");
    cli_json_number(stdout, s->bake->seconds_total, 3);
    printf(", \"light_field\": ");
    cli_json_number(stdout, s->bake->seconds_light_field, 3);
    printf(", \"visibility\": ");
    cli_json_number(stdout, s->bake->seconds_visibility, 3);
    printf(", \"fit\": ");
    cli_json_number(stdout, s->fit->seconds, 3);
    printf(", \"total\": ");
    cli_json_number(stdout, s->seconds, 3);
    printf("}}\n");
}

/* One JSON object on stdout (JSON.md), or the lines on stderr. */
static void print_summary(const bake_arguments *a, const bake_summary *s) {
    svdag_sg_stream_info si;
    svdag_sg_stream_get_info(s->stream, &si);
    if (a->json) {
        print_json_summary(a, s, &si);
        return;
    }
    if (a->quiet) return;
    fprintf(stderr,
            "svdag bake-sg: %s: %" PRIu64 " voxels at %u^3, %ux%u directions, %u pass%s, "
            "bake %.2f s (light field %.2f s, visibility %.2f s, %" PRIu64 " rays)\n",
            a->output, s->bake->voxel_count, 1u << a->depth, s->placement->directions,
            s->placement->directions, s->bake->passes, s->bake->passes == 1 ? "" : "es",
            s->bake->seconds_total, s->bake->seconds_light_field, s->bake->seconds_visibility,
            s->bake->rays);
    fprintf(stderr,
            "svdag bake-sg: %s: %" PRIu64 " elements x %u bytes (%s), %" PRIu64
            " bytes on disk; fit %.2f s, light-field error %.2f%% (quantized %.2f%%), PSNR "
            "%.2f dB\n",
            s->side, si.element_count, si.element_bytes,
            si.basis == SVDAG_SG_BASIS_FREE    ? "free lobes"
            : si.basis == SVDAG_SG_BASIS_FIXED ? "fixed lobes"
                                               : "SH",
            s->side_bytes, s->fit->seconds, s->fit->relative_rmse, s->fit->relative_rmse_quantized,
            s->fit->psnr_quantized);
    if (s->bake->fallback_voxels)
        fprintf(stderr,
                "svdag bake-sg: note: %" PRIu64 " voxels took the nearest surface outside them\n",
                s->bake->fallback_voxels);
    fprintf(stderr, "svdag bake-sg: total %.2f s\n", s->seconds);
}

int cmd_bake_sg(int argc, char **argv) {
    bake_arguments a;
    int status = parse_arguments(argc, argv, &a);
    if (status) return status < 0 ? CLI_EXIT_OK : status;
    double start = cli_now_seconds();
    svdag_mesh_scene *scene = NULL;
    svdag_sg_env *env = NULL;
    svdag_sg_light_field *lf = NULL;
    svdag_sg_stream *streams[2] = {NULL, NULL};
    svdag_builder *builder = NULL;
    char *sg_path = NULL;
    svdag_error error;
    memset(&error, 0, sizeof error);
    int code = sg_cli_load_inputs("bake-sg", a.mesh, a.texture, a.env, &a.env_options, a.quiet,
                                  &scene, &env);
    if (code) return code;
    sg_path = a.sg ? NULL : side_file_name(a.output);
    const char *side = a.sg ? a.sg : sg_path;
    if (!side) {
        cli_error("bake-sg", NULL, "out of memory");
        code = CLI_EXIT_RUNTIME;
        goto done;
    }

    sg_cli_progress progress;
    sg_cli_progress_begin(&progress, a.quiet);
    a.bake.progress = sg_cli_progress_stage;
    a.bake.progress_user = &progress;
    svdag_sg_bake_stats bake_stats;
    svdag_result r = svdag_sg_bake(scene, env, &a.bake, &lf, &bake_stats, &error);
    sg_cli_progress_end(&progress);
    if (r) {
        cli_error("bake-sg", a.mesh, "%s",
                  error.message[0] ? error.message : svdag_result_string(r));
        if (r == SVDAG_ERR_INVALID_ARGUMENT && !a.bake.override_roughness &&
            strstr(error.message, "no materials"))
            fprintf(stderr,
                    "svdag bake-sg: hint: --roughness R (with --texture FILE or --albedo R,G,B, "
                    "--metallic M) gives every surface a material\n");
        code = sg_cli_exit_code(r);
        goto done;
    }
    if (a.light_field) {
        r = svdag_sg_light_field_write(lf, a.light_field, &error);
        if (r) {
            cli_error_result("bake-sg", a.light_field, r, &error);
            code = cli_exit_code_for_result(r);
            goto done;
        }
    }

    a.fit.progress = sg_cli_progress_stage;
    a.fit.progress_user = &progress;
    svdag_sg_fit_stats fit_stats;
    r = svdag_sg_fit(lf, &a.fit, &streams[0], &streams[1], &fit_stats, &error);
    sg_cli_progress_end(&progress);
    if (r) {
        cli_error("bake-sg", NULL, "%s", error.message[0] ? error.message : svdag_result_string(r));
        code = sg_cli_exit_code(r);
        goto done;
    }

    /* The geometry, exactly the voxels baked: one part, colors and normals. */
    svdag_mesh_voxelize_options vo;
    svdag_mesh_voxelize_options_init(&vo);
    vo.depth = a.depth;
    vo.normals = 1;
    vo.thread_count = a.threads;
    svdag_builder_options bo;
    memset(&bo, 0, sizeof bo);
    bo.struct_size = sizeof bo;
    bo.attribute_mode =
        a.fit.layout == SVDAG_SG_LAYOUT_LOD ? SVDAG_ATTRIBUTES_LOD : SVDAG_ATTRIBUTES_LEAF;
    bo.thread_count = a.threads ? a.threads : 2;
    svdag_mesh_stats mesh_stats;
    r = svdag_mesh_build(scene, &vo, &bo, cli_basename(a.mesh), &builder, &mesh_stats, &error);
    if (r == SVDAG_OK && mesh_stats.voxel_count != bake_stats.voxel_count)
        r = SVDAG_ERR_INVALID_ARGUMENT; /* cannot happen: same voxelization */
    if (r == SVDAG_OK) r = svdag_builder_set_metadata(builder, "sg.side_file", cli_basename(side));
    if (r) {
        cli_error("bake-sg", a.mesh, "%s",
                  error.message[0] ? error.message : svdag_result_string(r));
        code = sg_cli_exit_code(r);
        goto done;
    }
    svdag_write_options wo;
    memset(&wo, 0, sizeof wo);
    wo.struct_size = sizeof wo;
    if (a.zstd) {
        wo.codec = SVDAG_CODEC_ZSTD;
        wo.zstd_level = a.zstd_level;
    }
    r = svdag_builder_write_file(builder, &wo, a.output, &error);
    if (r) {
        cli_error_result("bake-sg", a.output, r, &error);
        code = cli_exit_code_for_result(r);
        goto done;
    }

    svdag_sg_light_field_info placement;
    svdag_sg_light_field_get_info(lf, &placement);
    char source[1024];
    snprintf(source, sizeof source,
             "mesh=%s env=%s directions=%u passes=%u samples=%u diffuse_samples=%u bounces=%u "
             "seed=%" PRIu64,
             cli_basename(a.mesh), cli_basename(a.env), placement.directions, placement.passes,
             placement.samples, placement.diffuse_samples, placement.bounces, placement.seed);
    uint64_t side_bytes = 0;
    const svdag_sg_stream *to_write[2] = {streams[0], streams[1]};
    r = svdag_sg_file_write(side, to_write, streams[1] ? 2 : 1, &placement, source, &a.write,
                            &side_bytes, &error);
    if (r) {
        cli_error_result("bake-sg", side, r, &error);
        code = cli_exit_code_for_result(r);
        goto done;
    }
    bake_summary summary = {&bake_stats,
                            &fit_stats,
                            &placement,
                            streams[0],
                            side,
                            side_bytes,
                            cli_now_seconds() - start};
    print_summary(&a, &summary);

done:
    svdag_builder_destroy(builder);
    svdag_sg_stream_destroy(streams[0]);
    svdag_sg_stream_destroy(streams[1]);
    svdag_sg_light_field_destroy(lf);
    svdag_sg_env_destroy(env);
    svdag_mesh_scene_destroy(scene);
    free(sg_path);
    return code;
}
