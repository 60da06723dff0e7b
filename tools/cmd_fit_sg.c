/*
 * svdag fit-sg - fit spherical-Gaussian lobes (or a baseline basis) to a
 * baked light field
 *
 * SYNOPSIS
 *   svdag fit-sg LIGHT_FIELD.svlf OUTPUT.svsg [--lobes K] [--basis free|fixed|sh]
 *                [--order consistent|independent] [--smoothness B] [--iterations N]
 *                [--sweeps N] [--encoding rgb8|rgb12] [--visibility-lobes K] [--lod]
 *                [--zstd-level L] [--chunk N] [--no-shuffle] [--raw-chunks]
 *                [--threads N] [--format text|json] [--progress] [--quiet]
 *
 * DESCRIPTION
 *   Fits the light field that `svdag bake-sg --light-field` kept, without
 *   baking again, and writes the side file OUTPUT.svsg (spec/sg-draft.md).
 *   The baselines of the measurements are here too: fixed-axis SGs (shared
 *   axes and sharpness, non-negative amplitudes per voxel) and spherical
 *   harmonics of degree 1..3 (`--basis sh --lobes 2` is the 9-coefficient
 *   basis). A summary on stderr gives the light-field error before and
 *   after quantization and, for free lobes, the filterability: the error of
 *   lobes interpolated between face neighbours against blending the two
 *   voxels' radiances, and the mean angle between lobe k of neighbours.
 *
 * OPTIONS
 *   See `svdag fit-sg --help`; --visibility-lobes defaults to 4 when the
 *   light field has visibility.
 *
 * EXIT STATUS
 *   0 written; 1 usage; 2 I/O error; 3 invalid light-field file; 4 runtime
 *   error.
 */
#include <inttypes.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli_commands.h"
#include "cli_common.h"
#include "cli_options.h"
#include "sg_cli.h"
#include "svdag_sg_pipeline.h"

typedef struct fit_arguments {
    const char *input, *output;
    svdag_sg_fit_options fit;
    svdag_sg_write_options write;
    uint32_t threads;
    int quiet, json;
} fit_arguments;

/* --visibility-lobes not given: 4 when the light field has visibility. */
#define VISIBILITY_LOBES_UNSET UINT32_MAX

#define FIELD(member) CLI_FIELD(fit_arguments, member)
static const cli_option fit_rows[] = {
    CLI_OPTION_THREADS(fit_arguments, threads, 1024, "fitting threads", "all processors"),
    CLI_OPTION_FORMAT(fit_arguments, json),
    CLI_OPTION_PROGRESS,
    CLI_OPTION_QUIET(fit_arguments, quiet, "no summary, no progress"),
    {0},
};
#undef FIELD

static const cli_command_spec fit_spec = {
    .name = "fit-sg",
    .arguments = "LIGHT_FIELD.svlf OUTPUT.svsg",
    .description =
        "Fits a baked light field (svdag bake-sg --light-field) and writes the side file.",
    .min_positionals = 2,
    .max_positionals = 2,
    .missing = "needs LIGHT_FIELD.svlf and OUTPUT.svsg",
};

/* Returns 0 to fit, -1 after --help, or a usage exit code. */
static int parse_arguments(int argc, char **argv, fit_arguments *a) {
    memset(a, 0, sizeof *a);
    svdag_sg_fit_options_init(&a->fit);
    svdag_sg_write_options_init(&a->write);
    a->write.zstd_level = CLI_ZSTD_DEFAULT_LEVEL;
    a->fit.visibility_lobe_count = VISIBILITY_LOBES_UNSET;
    const cli_option_group groups[] = {{fit_rows, a, NULL},
                                       {sg_cli_fit_rows, &a->fit, "Fit"},
                                       {sg_cli_write_rows, &a->write, "Side file"}};
    const char *files[2];
    int status = cli_options_parse(&fit_spec, groups, 3, argc, argv, files, NULL);
    if (status != 0) return status;
    a->input = files[0];
    a->output = files[1];
    if (a->fit.basis == SVDAG_SG_BASIS_FREE && a->fit.lobe_count > 16)
        return cli_usage_error("fit-sg", "--lobes: at most 16 free lobes");
    if (a->fit.basis == SVDAG_SG_BASIS_SH && a->fit.lobe_count > 3)
        return cli_usage_error("fit-sg", "--lobes: SH degree at most 3");
    a->fit.thread_count = a->threads;
    return 0;
}

static void print_summary(const fit_arguments *a, const svdag_sg_stream *stream,
                          const svdag_sg_light_field *lf, const svdag_sg_fit_stats *stats,
                          uint64_t bytes) {
    svdag_sg_stream_info si;
    svdag_sg_filter_stats f;
    svdag_sg_stream_get_info(stream, &si);
    int filter = si.basis == SVDAG_SG_BASIS_FREE &&
                 svdag_sg_stream_filterability(stream, lf, &f) == SVDAG_OK && f.pairs;
    if (a->json) {
        printf("{\"input\": ");
        cli_json_cstring(stdout, a->input);
        printf(", \"output\": ");
        cli_json_cstring(stdout, a->output);
        printf(", \"elements\": %" PRIu64 ", \"element_bytes\": %u, \"file_bytes\": %" PRIu64
               ", \"seconds\": ",
               si.element_count, si.element_bytes, bytes);
        cli_json_number(stdout, stats->seconds, 3);
        printf(", \"relative_rmse\": ");
        cli_json_number(stdout, stats->relative_rmse, 4);
        printf(", \"relative_rmse_quantized\": ");
        cli_json_number(stdout, stats->relative_rmse_quantized, 4);
        printf(", \"psnr\": ");
        cli_json_number(stdout, stats->psnr, 3);
        printf(", \"psnr_quantized\": ");
        cli_json_number(stdout, stats->psnr_quantized, 3);
        printf(", \"filterability\": ");
        if (filter) {
            printf("{\"pairs\": %" PRIu64 ", \"interpolated_rmse\": ", f.pairs);
            cli_json_number(stdout, f.interpolated_rmse, 4);
            printf(", \"blended_rmse\": ");
            cli_json_number(stdout, f.blended_rmse, 4);
            printf(", \"mean_axis_angle\": ");
            cli_json_number(stdout, f.mean_axis_angle, 3);
            printf("}}\n");
        } else {
            printf("null}\n");
        }
        return;
    }
    if (a->quiet) return;
    fprintf(
        stderr,
        "svdag fit-sg: %s: %" PRIu64 " elements x %u bytes, %" PRIu64 " bytes on disk; fit %.2f s; "
        "light-field error %.2f%% (quantized %.2f%%), PSNR %.2f dB (quantized %.2f dB)\n",
        a->output, si.element_count, si.element_bytes, bytes, stats->seconds, stats->relative_rmse,
        stats->relative_rmse_quantized, stats->psnr, stats->psnr_quantized);
    if (filter)
        fprintf(stderr,
                "svdag fit-sg: filterability over %" PRIu64 " neighbour pairs: interpolated lobes "
                "%.2f%%, blended radiance %.2f%%, lobe axes %.1f degrees apart\n",
                f.pairs, f.interpolated_rmse, f.blended_rmse, f.mean_axis_angle);
}

int cmd_fit_sg(int argc, char **argv) {
    fit_arguments a;
    int status = parse_arguments(argc, argv, &a);
    if (status != 0) return status < 0 ? CLI_EXIT_OK : status;
    const char *input = a.input, *output = a.output;
    int quiet = a.quiet;
    svdag_sg_fit_options fit = a.fit;
    svdag_error error;
    memset(&error, 0, sizeof error);
    svdag_sg_light_field *lf = NULL;
    svdag_result r = svdag_sg_light_field_read(input, &lf, &error);
    if (r) {
        cli_error("fit-sg", NULL, "%s", error.message[0] ? error.message : svdag_result_string(r));
        return sg_cli_exit_code(r);
    }
    svdag_sg_light_field_info placement;
    svdag_sg_light_field_get_info(lf, &placement);
    if (!placement.has_visibility) {
        if (fit.visibility_lobe_count != VISIBILITY_LOBES_UNSET && fit.visibility_lobe_count) {
            svdag_sg_light_field_destroy(lf);
            return cli_usage_error("fit-sg", "--visibility-lobes: %s was baked without visibility",
                                   input);
        }
        fit.visibility_lobe_count = 0;
    } else if (fit.visibility_lobe_count == VISIBILITY_LOBES_UNSET) {
        fit.visibility_lobe_count = 4;
    }
    sg_cli_progress progress;
    sg_cli_progress_begin(&progress, quiet);
    fit.progress = sg_cli_progress_stage;
    fit.progress_user = &progress;
    svdag_sg_stream *streams[2] = {NULL, NULL};
    svdag_sg_fit_stats stats;
    r = svdag_sg_fit(lf, &fit, &streams[0], &streams[1], &stats, &error);
    sg_cli_progress_end(&progress);
    int code = CLI_EXIT_OK;
    if (r) {
        cli_error("fit-sg", input, "%s", error.message[0] ? error.message : svdag_result_string(r));
        code = sg_cli_exit_code(r);
        goto done;
    }
    char source[256];
    snprintf(source, sizeof source, "fit of %s", cli_basename(input));
    uint64_t bytes = 0;
    const svdag_sg_stream *to_write[2] = {streams[0], streams[1]};
    r = svdag_sg_file_write(output, to_write, streams[1] ? 2 : 1, &placement, source, &a.write,
                            &bytes, &error);
    if (r) {
        cli_error_result("fit-sg", output, r, &error);
        code = cli_exit_code_for_result(r);
        goto done;
    }
    print_summary(&a, streams[0], lf, &stats, bytes);
done:
    svdag_sg_stream_destroy(streams[0]);
    svdag_sg_stream_destroy(streams[1]);
    svdag_sg_light_field_destroy(lf);
    return code;
}
