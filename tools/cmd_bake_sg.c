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
 *                 [--light-field FILE.svlf] [--zstd [LEVEL]] [--threads N] [--quiet]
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
    int visibility_lobes_set;
    int zstd, zstd_level;
    int quiet;
} bake_arguments;

static void print_usage(FILE *out) {
    fputs("usage: svdag bake-sg MESH ENV OUTPUT.svdag [--resolution N | --depth D]\n"
          "                     [--directions R] [--samples S] [--diffuse-samples S]\n"
          "                     [--passes P] [--time-limit SEC] [--bounces B] [--direct-only]\n"
          "                     [--visibility-samples M] [--no-visibility] [--seed N]\n"
          "                     [--sg FILE.svsg] [--light-field FILE.svlf] [--zstd [LEVEL]]\n"
          "                     [--threads N] [--quiet] [options below]\n"
          "Voxelizes MESH into OUTPUT.svdag, path traces each voxel's light field under the\n"
          "environment map ENV (.hdr, .exr) and writes its spherical-Gaussian lobes to\n"
          "OUTPUT.svsg.\n"
          "  --resolution N       voxels per axis, 4..4096, rounded up to a power of 2\n"
          "                       (default 128)\n"
          "  --depth D            grid of 2^D voxels per axis, D in 2..12\n"
          "  --directions R       an R x R octahedral map of directions per voxel, 2..64\n"
          "                       (default 16)\n"
          "  --samples S          specular paths per direction and pass, 1..65536\n"
          "                       (default 4)\n"
          "  --diffuse-samples S  diffuse paths per voxel and pass, 1..1048576 (default 64)\n"
          "  --passes P           passes, 1..1000000 (default 1; with --time-limit, at most P)\n"
          "  --time-limit SEC     stop after the pass during which SEC seconds went by,\n"
          "                       0.001..1e7\n"
          "  --bounces B          indirect bounces, 1..16 (default 1)\n"
          "  --direct-only        no indirect light\n"
          "  --visibility-samples M  sphere directions of the visibility bake, 16..65536\n"
          "                       (default 512)\n"
          "  --no-visibility      no visibility bake (and no visibility lobes)\n"
          "  --seed N             random seed, 0..2^32-1 (default 1): same seed, same files\n"
          "                       for any thread count\n"
          "  --sg FILE.svsg       the side file (default: OUTPUT with .svsg)\n"
          "  --light-field FILE.svlf  also keep the baked light field, for fit-sg and\n"
          "                       render-sg --mode light-field\n"
          "  --zstd [LEVEL]       compress OUTPUT.svdag's sections with zstd, LEVEL 1..22\n"
          "                       (default 3, fast; 19 for archives)\n"
          "  --threads N          threads, 1..1024 (default: all processors)\n"
          "  --quiet, -q          no summary, warnings or progress\n"
          "Material:\n",
          out);
    fputs(sg_cli_material_usage, out);
    fputs("Environment:\n", out);
    fputs(sg_cli_env_usage, out);
    fputs("Fit:\n", out);
    fputs(sg_cli_fit_usage, out);
    fputs("Side file:\n", out);
    fputs(sg_cli_write_usage, out);
}

static uint32_t depth_for_resolution(uint32_t resolution) {
    uint32_t depth = 2;
    while (depth < 12 && ((uint32_t)1 << depth) < resolution) ++depth;
    return depth;
}

static int parse_arguments(int argc, char **argv, bake_arguments *a) {
    memset(a, 0, sizeof *a);
    a->write.zstd_level = CLI_ZSTD_DEFAULT_LEVEL;
    a->depth = 7;
    a->bake.seed = 1;
    a->fit.visibility_lobe_count = 4;
    int options_done = 0;
    for (int i = 1; i < argc; i++) {
        const char *arg = argv[i], *value;
        int matched, status;
        uint32_t u;
        if (options_done || !cli_is_option(arg)) {
            if (!a->mesh)
                a->mesh = arg;
            else if (!a->env)
                a->env = arg;
            else if (!a->output)
                a->output = arg;
            else
                return cli_usage_error("bake-sg", "unexpected argument '%s'", arg);
            continue;
        }
        if (strcmp(arg, "--") == 0) {
            options_done = 1;
            continue;
        }
        if (strcmp(arg, "--help") == 0 || strcmp(arg, "-h") == 0) {
            print_usage(stdout);
            return -1;
        }
        if (strcmp(arg, "--quiet") == 0 || strcmp(arg, "-q") == 0) {
            a->quiet = 1;
            continue;
        }
        if (strcmp(arg, "--direct-only") == 0) {
            a->bake.direct_only = 1;
            continue;
        }
        if (strcmp(arg, "--no-visibility") == 0) {
            a->bake.no_visibility = 1;
            continue;
        }
        if ((status = sg_cli_material_option("bake-sg", argc, argv, &i, &a->bake, &a->texture)) ||
            (status = sg_cli_env_option("bake-sg", argc, argv, &i, &a->env_options)) ||
            (status = sg_cli_write_option("bake-sg", argc, argv, &i, &a->write))) {
            if (status < 0) return CLI_EXIT_USAGE;
            continue;
        }
        if (strncmp(arg, "--visibility-lobes", 18) == 0) a->visibility_lobes_set = 1;
        if ((status = sg_cli_fit_option("bake-sg", argc, argv, &i, &a->fit))) {
            if (status < 0) return CLI_EXIT_USAGE;
            continue;
        }
        if ((matched = cli_zstd_option("bake-sg", argc, argv, &i, &a->zstd_level)) != 0) {
            if (matched < 0) return CLI_EXIT_USAGE;
            a->zstd = 1;
            continue;
        }
        if ((matched = cli_option_value("bake-sg", argc, argv, &i, "--resolution", &value)) != 0) {
            if (matched < 0 || cli_parse_u32("bake-sg", "--resolution", value, 4, 4096, &u))
                return CLI_EXIT_USAGE;
            a->depth = depth_for_resolution(u);
            continue;
        }
        if ((matched = cli_option_value("bake-sg", argc, argv, &i, "--depth", &value)) != 0) {
            if (matched < 0 || cli_parse_u32("bake-sg", "--depth", value, 2, 12, &a->depth))
                return CLI_EXIT_USAGE;
            continue;
        }
        struct {
            const char *name;
            uint32_t min, max;
            uint32_t *target;
        } numbers[] = {
            {"--directions", 2, 64, &a->bake.directions},
            {"--samples", 1, 65536, &a->bake.samples},
            {"--diffuse-samples", 1, 1048576, &a->bake.diffuse_samples},
            {"--passes", 1, 1000000, &a->bake.passes},
            {"--bounces", 1, 16, &a->bake.bounces},
            {"--visibility-samples", 16, 65536, &a->bake.visibility_samples},
            {"--threads", 1, 1024, &a->threads},
        };
        int taken = 0;
        for (size_t k = 0; k < sizeof numbers / sizeof numbers[0] && !taken; k++) {
            if ((matched = cli_option_value("bake-sg", argc, argv, &i, numbers[k].name, &value)) !=
                0) {
                if (matched < 0 || cli_parse_u32("bake-sg", numbers[k].name, value, numbers[k].min,
                                                 numbers[k].max, numbers[k].target))
                    return CLI_EXIT_USAGE;
                taken = 1;
            }
        }
        if (taken) continue;
        if ((matched = cli_option_value("bake-sg", argc, argv, &i, "--time-limit", &value)) != 0) {
            double v;
            if (matched < 0 || sg_cli_parse_float("bake-sg", "--time-limit", value, 0.001, 1e7, &v))
                return CLI_EXIT_USAGE;
            a->bake.time_limit = v;
            continue;
        }
        if ((matched = cli_option_value("bake-sg", argc, argv, &i, "--seed", &value)) != 0) {
            if (matched < 0 || !cli_is_decimal(value) || strlen(value) > 19)
                return cli_usage_error("bake-sg", "--seed must be a decimal number");
            a->bake.seed = strtoull(value, NULL, 10);
            continue;
        }
        if ((matched = cli_option_value("bake-sg", argc, argv, &i, "--sg", &value)) != 0) {
            if (matched < 0) return CLI_EXIT_USAGE;
            a->sg = value;
            continue;
        }
        if ((matched = cli_option_value("bake-sg", argc, argv, &i, "--light-field", &value)) != 0) {
            if (matched < 0) return CLI_EXIT_USAGE;
            a->light_field = value;
            continue;
        }
        return cli_usage_error("bake-sg", "unknown option '%s'", arg);
    }
    if (!a->mesh || !a->env || !a->output)
        return cli_usage_error("bake-sg", "needs MESH, ENV and OUTPUT.svdag");
    if (a->fit.basis == SVDAG_SG_BASIS_FREE && a->fit.lobe_count > 16)
        return cli_usage_error("bake-sg", "--lobes: at most 16 free lobes");
    if (a->fit.basis == SVDAG_SG_BASIS_SH && a->fit.lobe_count > 3)
        return cli_usage_error("bake-sg", "--lobes: SH degree at most 3");
    if (a->bake.no_visibility) {
        if (a->visibility_lobes_set && a->fit.visibility_lobe_count)
            return cli_usage_error("bake-sg", "--visibility-lobes needs the visibility bake");
        a->fit.visibility_lobe_count = 0;
    }
    a->bake.depth = a->depth;
    a->bake.thread_count = a->threads;
    a->fit.thread_count = a->threads;
    return 0;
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
    memset(&vo, 0, sizeof vo);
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
    if (!a.quiet) {
        svdag_sg_stream_info si;
        svdag_sg_stream_get_info(streams[0], &si);
        fprintf(stderr,
                "svdag bake-sg: %s: %" PRIu64 " voxels at %u^3, %ux%u directions, %u pass%s, "
                "bake %.2f s (light field %.2f s, visibility %.2f s, %" PRIu64 " rays)\n",
                a.output, bake_stats.voxel_count, 1u << a.depth, placement.directions,
                placement.directions, bake_stats.passes, bake_stats.passes == 1 ? "" : "es",
                bake_stats.seconds_total, bake_stats.seconds_light_field,
                bake_stats.seconds_visibility, bake_stats.rays);
        fprintf(stderr,
                "svdag bake-sg: %s: %" PRIu64 " elements x %u bytes (%s), %" PRIu64
                " bytes on disk; fit %.2f s, light-field error %.2f%% (quantized %.2f%%), PSNR "
                "%.2f dB\n",
                side, si.element_count, si.element_bytes,
                si.basis == SVDAG_SG_BASIS_FREE    ? "free lobes"
                : si.basis == SVDAG_SG_BASIS_FIXED ? "fixed lobes"
                                                   : "SH",
                side_bytes, fit_stats.seconds, fit_stats.relative_rmse,
                fit_stats.relative_rmse_quantized, fit_stats.psnr_quantized);
        if (bake_stats.fallback_voxels)
            fprintf(stderr,
                    "svdag bake-sg: note: %" PRIu64
                    " voxels took the nearest surface outside them\n",
                    bake_stats.fallback_voxels);
        fprintf(stderr, "svdag bake-sg: total %.2f s\n", cli_now_seconds() - start);
    }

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
