/*
 * sg_cli.c - see sg_cli.h.
 */
#include "sg_cli.h"

#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

/* The library's option enums are stored through int fields by the table. */
_Static_assert(sizeof(svdag_sg_basis) == sizeof(int), "svdag_sg_basis is an int");
_Static_assert(sizeof(svdag_sg_ordering) == sizeof(int), "svdag_sg_ordering is an int");
_Static_assert(sizeof(svdag_sg_layout) == sizeof(int), "svdag_sg_layout is an int");

/* R,G,B: three numbers 0..1. */
static int parse_albedo(const char *command, const cli_option *option, const char *value,
                        void *base) {
    svdag_sg_bake_options *bake = base;
    float rgb[3];
    const char *p = value;
    for (int k = 0; k < 3; k++) {
        char *end;
        errno = 0;
        double v = strtod(p, &end);
        if (end == p || errno || !isfinite(v) || v < 0 || v > 1 || *end != (k < 2 ? ',' : '\0'))
            return cli_option_error(command, option,
                                    "must be three numbers R,G,B in 0..1, got '%s'", value);
        rgb[k] = (float)v;
        p = end + 1;
    }
    memcpy(bake->base_color, rgb, sizeof rgb);
    bake->override_base_color = 1;
    return 0;
}

#define BAKE(member) CLI_FIELD(svdag_sg_bake_options, member)
const cli_option sg_cli_material_rows[] = {
    {.name = "--roughness",
     .kind = CLI_OPTION_FLOAT,
     .field = BAKE(roughness),
     .seen = BAKE(override_roughness),
     .metavar = "R",
     .min = 0,
     .max = 1,
     .help = "roughness for every surface (needed for meshes without materials)",
     .default_text = "the mesh's"},
    {.name = "--metallic",
     .kind = CLI_OPTION_FLOAT,
     .field = BAKE(metallic),
     .seen = BAKE(override_metallic),
     .metavar = "M",
     .min = 0,
     .max = 1,
     .help = "metallic for every surface",
     .default_text = "the mesh's"},
    {.name = "--albedo",
     .kind = CLI_OPTION_CUSTOM,
     .metavar = "R,G,B",
     .parse = parse_albedo,
     .help = "linear base colour 0..1 for every surface",
     .default_text = "the mesh's"},
    {0},
};
#undef BAKE

#define ENV(member) CLI_FIELD(svdag_sg_env_options, member)
const cli_option sg_cli_env_rows[] = {
    {.name = "--env-rotation",
     .kind = CLI_OPTION_FLOAT,
     .field = ENV(rotation_degrees),
     .metavar = "DEG",
     .min = -3600,
     .max = 3600,
     .unit = "degrees",
     .help = "turn the environment about +y",
     .default_text = "0"},
    {.name = "--env-intensity",
     .kind = CLI_OPTION_FLOAT,
     .field = ENV(intensity),
     .metavar = "X",
     .min = 1e-6,
     .max = 1e6,
     .help = "scale the environment's radiance",
     .default_text = "1"},
    {0},
};
#undef ENV

static const char *const basis_names[] = {"free", "fixed", "sh", NULL};
static const int basis_values[] = {SVDAG_SG_BASIS_FREE, SVDAG_SG_BASIS_FIXED, SVDAG_SG_BASIS_SH};
static const char *const order_names[] = {"consistent", "independent", NULL};
static const int order_values[] = {SVDAG_SG_ORDER_CONSISTENT, SVDAG_SG_ORDER_INDEPENDENT};
static const char *const encoding_names[] = {"rgb8", "rgb12", NULL};
static const int encoding_values[] = {SVDAG_SG_ENCODING_RGB8, SVDAG_SG_ENCODING_RGB12};

/* 0 asks for no smoothing, which the library spells as negative. */
static int parse_smoothness(const char *command, const cli_option *option, const char *value,
                            void *base) {
    svdag_sg_fit_options *fit = base;
    (void)command;
    (void)option;
    (void)value;
    if (!(fit->smoothness > 0)) fit->smoothness = -1.0f;
    return 0;
}

#define FIT(member) CLI_FIELD(svdag_sg_fit_options, member)
const cli_option sg_cli_fit_rows[] = {
    {.name = "--lobes",
     .kind = CLI_OPTION_UINT,
     .field = FIT(lobe_count),
     .metavar = "K",
     .min = 1,
     .max = 64,
     .flags = CLI_OPTION_NO_RANGE,
     .help = "free lobes 1..16 (default 8); fixed lobes 1..64 (default 16); SH degree 1..3 "
             "(default 2)"},
    {.name = "--basis",
     .kind = CLI_OPTION_ENUM,
     .field = FIT(basis),
     .metavar = "B",
     .choices = basis_names,
     .choice_values = basis_values,
     .help = "free, fixed (baseline) or sh (baseline)",
     .default_text = "free"},
    {.name = "--order",
     .kind = CLI_OPTION_ENUM,
     .field = FIT(ordering),
     .metavar = "O",
     .choices = order_names,
     .choice_values = order_values,
     .help = "consistent or independent (per-voxel, baseline)",
     .default_text = "consistent"},
    {.name = "--smoothness",
     .kind = CLI_OPTION_FLOAT,
     .field = FIT(smoothness),
     .metavar = "B",
     .min = 0,
     .max = 100,
     .parse = parse_smoothness,
     .help = "neighbour-smoothness weight; 0 for none",
     .default_text = "0.002"},
    {.name = "--iterations",
     .kind = CLI_OPTION_UINT,
     .field = FIT(iterations),
     .metavar = "N",
     .min = 1,
     .max = 1000,
     .help = "Levenberg-Marquardt steps per node and sweep",
     .default_text = "4"},
    {.name = "--sweeps",
     .kind = CLI_OPTION_UINT,
     .field = FIT(sweeps),
     .metavar = "N",
     .min = 1,
     .max = 100,
     .help = "smoothing sweeps per octree level",
     .default_text = "3"},
    {.name = "--encoding",
     .kind = CLI_OPTION_ENUM,
     .field = FIT(encoding),
     .metavar = "E",
     .choices = encoding_names,
     .choice_values = encoding_values,
     .help = "rgb8 (8 bytes a lobe) or rgb12 (12 bytes)",
     .default_text = "rgb8"},
    {.name = "--below-weight",
     .kind = CLI_OPTION_FLOAT,
     .field = FIT(below_surface_weight),
     .metavar = "W",
     .min = 1e-6,
     .max = 1,
     .help = "weight of directions below the surface",
     .default_text = "0.1"},
    {.name = "--visibility-lobes",
     .kind = CLI_OPTION_UINT,
     .field = FIT(visibility_lobe_count),
     .metavar = "K",
     .min = 0,
     .max = 16,
     .help = "also fit K visibility lobes; 0: none",
     .default_text = "4"},
    {.name = "--lod",
     .kind = CLI_OPTION_FLAG,
     .field = FIT(layout),
     .value = SVDAG_SG_LAYOUT_LOD,
     .help = "lobes for every octree node (LOD layout, depth-first pre-order)"},
    {0},
};
#undef FIT

#define WRITE(member) CLI_FIELD(svdag_sg_write_options, member)
const cli_option sg_cli_write_rows[] = {
    {.name = "--zstd-level",
     .kind = CLI_OPTION_INT,
     .field = WRITE(zstd_level),
     .metavar = "L",
     .min = 1,
     .max = 22,
     .help = "zstd level of the chunks",
     .default_text = "3; 19 for archives"},
    {.name = "--chunk",
     .kind = CLI_OPTION_UINT,
     .field = WRITE(chunk_elements),
     .metavar = "N",
     .min = 1,
     .max = 1u << 20,
     .help = "elements per chunk",
     .default_text = "4096"},
    {.name = "--no-shuffle",
     .kind = CLI_OPTION_FLAG,
     .field = WRITE(no_shuffle),
     .help = "zstd over the bytes as stored (no byte planes)"},
    {.name = "--raw-chunks",
     .kind = CLI_OPTION_FLAG,
     .field = WRITE(raw),
     .help = "chunks stored uncompressed"},
    {0},
};
#undef WRITE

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
    svdag_mesh_load_options_init(&load);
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
