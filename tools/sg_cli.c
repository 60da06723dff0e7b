/*
 * sg_cli.c - see sg_cli.h.
 */
#include "sg_cli.h"

#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

const char sg_cli_material_usage[] =
    "  --texture FILE      base-color texture for materials without one (OBJ without MTL)\n"
    "  --roughness R       roughness 0..1 for every surface (needed for meshes\n"
    "                      without materials); default: the mesh's\n"
    "  --metallic M        metallic 0..1 for every surface; default: the mesh's\n"
    "  --albedo R,G,B      linear base color 0..1 for every surface; default: the mesh's\n";
const char sg_cli_env_usage[] =
    "  --env-rotation DEG  turn the environment about +y\n"
    "  --env-intensity X   scale the environment's radiance (default 1)\n";
const char sg_cli_fit_usage[] =
    "  --lobes K           free lobes 1..16 (default 8); fixed lobes 1..64 (default 16);\n"
    "                      SH degree 1..3 (default 2)\n"
    "  --basis B           free (default), fixed (baseline) or sh (baseline)\n"
    "  --order O           consistent (default) or independent (per-voxel, baseline)\n"
    "  --smoothness B      neighbour-smoothness weight (default 0.002; 0 for none)\n"
    "  --iterations N      Levenberg-Marquardt steps per node and sweep (default 4)\n"
    "  --sweeps N          smoothing sweeps per octree level (default 3)\n"
    "  --encoding E        rgb8 (8 bytes a lobe, default) or rgb12 (12 bytes)\n"
    "  --below-weight W    weight 0..1 of directions below the surface (default 0.1)\n"
    "  --visibility-lobes K  also fit K 1..16 visibility lobes (default 4; 0: none)\n"
    "  --lod               lobes for every octree node (LOD layout, depth-first pre-order)\n";
const char sg_cli_write_usage[] =
    "  --zstd-level L      zstd level of the chunks, 1..22 (default 3; 19 for archives)\n"
    "  --chunk N           elements per chunk (default 4096)\n"
    "  --no-shuffle        zstd over the bytes as stored (no byte planes)\n"
    "  --raw-chunks        chunks stored uncompressed\n";

int sg_cli_parse_float(const char *command, const char *option, const char *text, double min,
                       double max, double *out) {
    char *end;
    errno = 0;
    double v = strtod(text, &end);
    if (!*text || *end || errno || !isfinite(v) || v < min || v > max) {
        cli_usage_error(command, "%s must be a number in %g..%g, got '%s'", option, min, max, text);
        return -1;
    }
    *out = v;
    return 0;
}

int sg_cli_material_option(const char *command, int argc, char **argv, int *index,
                           svdag_sg_bake_options *bake, const char **texture) {
    const char *value;
    int matched;
    double v;
    if ((matched = cli_option_value(command, argc, argv, index, "--texture", &value)) != 0) {
        if (matched < 0) return -1;
        *texture = value;
        return 1;
    }
    if ((matched = cli_option_value(command, argc, argv, index, "--roughness", &value)) != 0) {
        if (matched < 0 || sg_cli_parse_float(command, "--roughness", value, 0, 1, &v)) return -1;
        bake->override_roughness = 1;
        bake->roughness = (float)v;
        return 1;
    }
    if ((matched = cli_option_value(command, argc, argv, index, "--metallic", &value)) != 0) {
        if (matched < 0 || sg_cli_parse_float(command, "--metallic", value, 0, 1, &v)) return -1;
        bake->override_metallic = 1;
        bake->metallic = (float)v;
        return 1;
    }
    if ((matched = cli_option_value(command, argc, argv, index, "--albedo", &value)) != 0) {
        if (matched < 0) return -1;
        char buffer[128];
        if (strlen(value) >= sizeof buffer) {
            cli_usage_error(command, "--albedo must be R,G,B");
            return -1;
        }
        strcpy(buffer, value);
        char *parts[3] = {NULL, NULL, NULL};
        char *save = NULL;
        int n = 0;
        for (char *t = strtok_r(buffer, ",", &save); t; t = strtok_r(NULL, ",", &save)) {
            if (n == 3) {
                n = 4;
                break;
            }
            parts[n++] = t;
        }
        if (n != 3) {
            cli_usage_error(command, "--albedo must be three numbers R,G,B, got '%s'", value);
            return -1;
        }
        for (int k = 0; k < 3; k++) {
            if (sg_cli_parse_float(command, "--albedo", parts[k], 0, 1, &v)) return -1;
            bake->base_color[k] = (float)v;
        }
        bake->override_base_color = 1;
        return 1;
    }
    return 0;
}

int sg_cli_env_option(const char *command, int argc, char **argv, int *index,
                      svdag_sg_env_options *env) {
    const char *value;
    int matched;
    double v;
    if ((matched = cli_option_value(command, argc, argv, index, "--env-rotation", &value)) != 0) {
        if (matched < 0 || sg_cli_parse_float(command, "--env-rotation", value, -3600, 3600, &v))
            return -1;
        env->rotation_degrees = (float)v;
        return 1;
    }
    if ((matched = cli_option_value(command, argc, argv, index, "--env-intensity", &value)) != 0) {
        if (matched < 0 || sg_cli_parse_float(command, "--env-intensity", value, 1e-6, 1e6, &v))
            return -1;
        env->intensity = (float)v;
        return 1;
    }
    return 0;
}

int sg_cli_fit_option(const char *command, int argc, char **argv, int *index,
                      svdag_sg_fit_options *fit) {
    const char *value;
    int matched;
    double v;
    if (strcmp(argv[*index], "--lod") == 0) {
        fit->layout = SVDAG_SG_LAYOUT_LOD;
        return 1;
    }
    if ((matched = cli_option_value(command, argc, argv, index, "--lobes", &value)) != 0) {
        if (matched < 0 || cli_parse_u32(command, "--lobes", value, 1, 64, &fit->lobe_count))
            return -1;
        return 1;
    }
    if ((matched = cli_option_value(command, argc, argv, index, "--visibility-lobes", &value)) !=
        0) {
        if (matched < 0 ||
            cli_parse_u32(command, "--visibility-lobes", value, 0, 16, &fit->visibility_lobe_count))
            return -1;
        return 1;
    }
    if ((matched = cli_option_value(command, argc, argv, index, "--basis", &value)) != 0) {
        if (matched < 0) return -1;
        if (strcmp(value, "free") == 0)
            fit->basis = SVDAG_SG_BASIS_FREE;
        else if (strcmp(value, "fixed") == 0)
            fit->basis = SVDAG_SG_BASIS_FIXED;
        else if (strcmp(value, "sh") == 0)
            fit->basis = SVDAG_SG_BASIS_SH;
        else {
            cli_usage_error(command, "--basis must be free, fixed or sh, got '%s'", value);
            return -1;
        }
        return 1;
    }
    if ((matched = cli_option_value(command, argc, argv, index, "--order", &value)) != 0) {
        if (matched < 0) return -1;
        if (strcmp(value, "consistent") == 0)
            fit->ordering = SVDAG_SG_ORDER_CONSISTENT;
        else if (strcmp(value, "independent") == 0)
            fit->ordering = SVDAG_SG_ORDER_INDEPENDENT;
        else {
            cli_usage_error(command, "--order must be consistent or independent, got '%s'", value);
            return -1;
        }
        return 1;
    }
    if ((matched = cli_option_value(command, argc, argv, index, "--smoothness", &value)) != 0) {
        if (matched < 0 || sg_cli_parse_float(command, "--smoothness", value, 0, 100, &v))
            return -1;
        fit->smoothness = v > 0 ? (float)v : -1.0f;
        return 1;
    }
    if ((matched = cli_option_value(command, argc, argv, index, "--below-weight", &value)) != 0) {
        if (matched < 0 || sg_cli_parse_float(command, "--below-weight", value, 1e-6, 1, &v))
            return -1;
        fit->below_surface_weight = (float)v;
        return 1;
    }
    if ((matched = cli_option_value(command, argc, argv, index, "--iterations", &value)) != 0) {
        if (matched < 0 || cli_parse_u32(command, "--iterations", value, 1, 1000, &fit->iterations))
            return -1;
        return 1;
    }
    if ((matched = cli_option_value(command, argc, argv, index, "--sweeps", &value)) != 0) {
        if (matched < 0 || cli_parse_u32(command, "--sweeps", value, 1, 100, &fit->sweeps))
            return -1;
        return 1;
    }
    if ((matched = cli_option_value(command, argc, argv, index, "--encoding", &value)) != 0) {
        if (matched < 0) return -1;
        if (strcmp(value, "rgb8") == 0)
            fit->encoding = SVDAG_SG_ENCODING_RGB8;
        else if (strcmp(value, "rgb12") == 0)
            fit->encoding = SVDAG_SG_ENCODING_RGB12;
        else {
            cli_usage_error(command, "--encoding must be rgb8 or rgb12, got '%s'", value);
            return -1;
        }
        return 1;
    }
    return 0;
}

int sg_cli_write_option(const char *command, int argc, char **argv, int *index,
                        svdag_sg_write_options *write) {
    const char *value;
    int matched;
    if (strcmp(argv[*index], "--no-shuffle") == 0) {
        write->no_shuffle = 1;
        return 1;
    }
    if (strcmp(argv[*index], "--raw-chunks") == 0) {
        write->raw = 1;
        return 1;
    }
    if ((matched = cli_option_value(command, argc, argv, index, "--zstd-level", &value)) != 0) {
        uint32_t level;
        if (matched < 0 || cli_parse_u32(command, "--zstd-level", value, 1, 22, &level)) return -1;
        write->zstd_level = (int)level;
        return 1;
    }
    if ((matched = cli_option_value(command, argc, argv, index, "--chunk", &value)) != 0) {
        if (matched < 0 ||
            cli_parse_u32(command, "--chunk", value, 1, 1u << 20, &write->chunk_elements))
            return -1;
        return 1;
    }
    return 0;
}

void sg_cli_progress_begin(sg_cli_progress *p, int quiet) {
    memset(p, 0, sizeof *p);
    p->quiet = quiet;
}

void sg_cli_progress_stage(void *user, const char *stage, uint64_t done, uint64_t total) {
    sg_cli_progress *p = user;
    if (strcmp(p->label, stage) != 0) {
        if (p->label[0]) cli_progress_end(&p->bar);
        snprintf(p->label, sizeof p->label, "%s", stage);
        cli_progress_begin(&p->bar, p->label, total, p->quiet);
    }
    cli_progress_update(&p->bar, done);
}

void sg_cli_progress_end(sg_cli_progress *p) {
    if (p->label[0]) cli_progress_end(&p->bar);
    p->label[0] = '\0';
}

int sg_cli_exit_code(svdag_result result) {
    switch (result) {
    case SVDAG_ERR_INVALID_ARGUMENT:
    case SVDAG_ERR_NOT_FOUND: return CLI_EXIT_INVALID;
    default: return cli_exit_code_for_result(result);
    }
}

int sg_cli_load_inputs(const char *command, const char *mesh_path, const char *texture,
                       const char *env_path, const svdag_sg_env_options *env_options, int quiet,
                       svdag_mesh_scene **out_scene, svdag_sg_env **out_env) {
    svdag_error error;
    memset(&error, 0, sizeof error);
    *out_scene = NULL;
    if (out_env) *out_env = NULL;
    if (env_path && out_env) {
        svdag_result r = svdag_sg_env_load(env_path, env_options, out_env, &error);
        if (r) {
            cli_error(command, NULL, "%s",
                      error.message[0] ? error.message : svdag_result_string(r));
            return sg_cli_exit_code(r);
        }
        svdag_sg_env_info info;
        svdag_sg_env_get_info(*out_env, &info);
        if (!quiet && info.clamped_count)
            fprintf(stderr, "svdag %s: %s: warning: %u negative channel values set to 0\n", command,
                    env_path, info.clamped_count);
    }
    if (!mesh_path) return 0;
    svdag_mesh_load_options load;
    memset(&load, 0, sizeof load);
    load.texture_override = texture;
    svdag_result r = svdag_mesh_load(mesh_path, &load, out_scene, &error);
    if (r) {
        cli_error(command, NULL, "%s", error.message[0] ? error.message : svdag_result_string(r));
        if (out_env) {
            svdag_sg_env_destroy(*out_env);
            *out_env = NULL;
        }
        return r == SVDAG_ERR_NOT_FOUND ? CLI_EXIT_INVALID : sg_cli_exit_code(r);
    }
    if (!quiet)
        for (uint32_t i = 0; i < svdag_mesh_warning_count(*out_scene); ++i)
            fprintf(stderr, "svdag %s: %s: warning: %s\n", command, mesh_path,
                    svdag_mesh_warning(*out_scene, i));
    return 0;
}
