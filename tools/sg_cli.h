/*
 * sg_cli.h - what the spherical-Gaussian commands (bake-sg, fit-sg,
 * render-sg) share: their common options (material, environment, fit),
 * progress reports of the library's stages and exit codes.
 */
#ifndef SVDAG_SG_CLI_H
#define SVDAG_SG_CLI_H

#include <stdio.h>

#include "cli_common.h"
#include "svdag_sg_pipeline.h"

/* Each parser looks at argv[*index]: 0 when it is not one of its options,
 * 1 when it took it (and its value, advancing *index), -1 after a usage
 * error it printed. */

/* --texture FILE --roughness R --metallic M --albedo R,G,B (linear 0..1) */
int sg_cli_material_option(const char *command, int argc, char **argv, int *index,
                           svdag_sg_bake_options *bake, const char **texture);
/* --env-rotation DEG --env-intensity X */
int sg_cli_env_option(const char *command, int argc, char **argv, int *index,
                      svdag_sg_env_options *env);
/* --lobes K --visibility-lobes K --basis free|fixed|sh --order
 * consistent|independent --smoothness B --iterations N --sweeps N
 * --encoding rgb8|rgb12 --lod */
int sg_cli_fit_option(const char *command, int argc, char **argv, int *index,
                      svdag_sg_fit_options *fit);
/* --zstd-level L --chunk N --no-shuffle --raw-chunks */
int sg_cli_write_option(const char *command, int argc, char **argv, int *index,
                        svdag_sg_write_options *write);

/* Usage lines of the options above, for the commands' help. */
extern const char sg_cli_material_usage[];
extern const char sg_cli_env_usage[];
extern const char sg_cli_fit_usage[];
extern const char sg_cli_write_usage[];

/* A finite number in [min, max]; prints a usage error otherwise. */
int sg_cli_parse_float(const char *command, const char *option, const char *text, double min,
                       double max, double *out);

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
