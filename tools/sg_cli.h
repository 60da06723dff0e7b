/*
 * sg_cli.h - what the spherical-Gaussian commands (bake-sg, fit-sg,
 * render-sg) share: their common options (material, environment, fit),
 * progress reports of the library's stages and exit codes.
 */
#ifndef SVDAG_SG_CLI_H
#define SVDAG_SG_CLI_H

#include <stdio.h>

#include "cli_common.h"
#include "cli_options.h"
#include "svdag_sg_pipeline.h"

/* The option rows the SG commands share (cli_options.h); each group's
 * base is the library struct named.
 *   material (svdag_sg_bake_options): --roughness --metallic --albedo
 *   environment (svdag_sg_env_options): --env-rotation --env-intensity
 *   fit (svdag_sg_fit_options): --lobes --basis --order --smoothness
 *     --iterations --sweeps --encoding --below-weight --visibility-lobes --lod
 *   side file (svdag_sg_write_options): --zstd-level --chunk --no-shuffle
 *     --raw-chunks */
extern const cli_option sg_cli_material_rows[];
extern const cli_option sg_cli_env_rows[];
extern const cli_option sg_cli_fit_rows[];
extern const cli_option sg_cli_write_rows[];

/* --texture FILE, the base-colour texture of the material group; type and
 * member name its const char * field. */
#define SG_CLI_TEXTURE_OPTION(type, member)                                                        \
    {                                                                                              \
        .name = "--texture", .kind = CLI_OPTION_STRING, .field = CLI_FIELD(type, member),          \
        .metavar = "FILE",                                                                         \
        .help = "base-colour texture for materials without one (OBJ without MTL)"                  \
    }

/* Progress of the library's stages on one bar, relabelled per stage. */
typedef struct sg_cli_progress {
    cli_progress bar;
    char label[64];
    int quiet;
} sg_cli_progress;
void sg_cli_progress_begin(sg_cli_progress *progress, int quiet);
void sg_cli_progress_stage(void *user, const char *stage, uint64_t done, uint64_t total);
void sg_cli_progress_end(sg_cli_progress *progress);

/* Library result to exit code: invalid arguments found in the inputs (a
 * mesh without materials, a map that is not 2:1) count as invalid input
 * (3), not found as 3, the rest as cli_exit_code_for_result. */
int sg_cli_exit_code(svdag_result result);

/* Loads the mesh (texture override) and the environment map, reporting
 * errors and the mesh's warnings; returns 0 or an exit code. */
int sg_cli_load_inputs(const char *command, const char *mesh_path, const char *texture,
                       const char *env_path, const svdag_sg_env_options *env_options, int quiet,
                       svdag_mesh_scene **out_scene, svdag_sg_env **out_env);

#endif
