/*
 * svdag fit-sg - fit spherical-Gaussian lobes (or a baseline basis) to a
 * baked light field
 *
 * SYNOPSIS
 *   svdag fit-sg LIGHT_FIELD.svlf OUTPUT.svsg [--lobes K] [--basis free|fixed|sh]
 *                [--order consistent|independent] [--smoothness B] [--iterations N]
 *                [--sweeps N] [--encoding rgb8|rgb12] [--visibility-lobes K] [--lod]
 *                [--zstd-level L] [--chunk N] [--no-shuffle] [--raw-chunks]
 *                [--threads N] [--quiet]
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
#include "sg_cli.h"
#include "svdag_sg_pipeline.h"

static void print_usage(FILE *out) {
    fputs("usage: svdag fit-sg LIGHT_FIELD.svlf OUTPUT.svsg [options] [--threads N] [--quiet]\n"
          "Fits a baked light field (svdag bake-sg --light-field) and writes the side file.\n"
          "  --threads N         fitting threads, 1..1024 (default: all processors)\n"
          "  --quiet, -q         no summary, no progress\n"
          "Fit:\n",
          out);
    fputs(sg_cli_fit_usage, out);
    fputs("Side file:\n", out);
    fputs(sg_cli_write_usage, out);
}

int cmd_fit_sg(int argc, char **argv) {
    const char *input = NULL, *output = NULL, *value;
    svdag_sg_fit_options fit;
    svdag_sg_write_options write;
    int quiet = 0, options_done = 0, visibility_set = 0, matched, status;
    uint32_t threads = 0;
    memset(&fit, 0, sizeof fit);
    memset(&write, 0, sizeof write);
    write.zstd_level = CLI_ZSTD_DEFAULT_LEVEL;
    fit.visibility_lobe_count = 4;
    for (int i = 1; i < argc; i++) {
        const char *arg = argv[i];
        status =
            cli_input_output_argument("fit-sg", arg, &options_done, &input, &output, print_usage);
        if (status == CLI_ARGUMENT_TAKEN) continue;
        if (status != CLI_ARGUMENT_OPTION) return status < 0 ? CLI_EXIT_OK : status;
        if (strcmp(arg, "--quiet") == 0 || strcmp(arg, "-q") == 0) {
            quiet = 1;
            continue;
        }
        if (strncmp(arg, "--visibility-lobes", 18) == 0) visibility_set = 1;
        if ((status = sg_cli_fit_option("fit-sg", argc, argv, &i, &fit)) ||
            (status = sg_cli_write_option("fit-sg", argc, argv, &i, &write))) {
            if (status < 0) return CLI_EXIT_USAGE;
            continue;
        }
        if ((matched = cli_option_value("fit-sg", argc, argv, &i, "--threads", &value)) != 0) {
            if (matched < 0 || cli_parse_u32("fit-sg", "--threads", value, 1, 1024, &threads))
                return CLI_EXIT_USAGE;
            continue;
        }
        return cli_usage_error("fit-sg", "unknown option '%s'", arg);
    }
    if (!input || !output)
        return cli_usage_error("fit-sg", "needs LIGHT_FIELD.svlf and OUTPUT.svsg");
    if (fit.basis == SVDAG_SG_BASIS_FREE && fit.lobe_count > 16)
        return cli_usage_error("fit-sg", "--lobes: at most 16 free lobes");
    if (fit.basis == SVDAG_SG_BASIS_SH && fit.lobe_count > 3)
        return cli_usage_error("fit-sg", "--lobes: SH degree at most 3");
    fit.thread_count = threads;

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
        if (visibility_set && fit.visibility_lobe_count) {
            svdag_sg_light_field_destroy(lf);
            return cli_usage_error("fit-sg", "--visibility-lobes: %s was baked without visibility",
                                   input);
        }
        fit.visibility_lobe_count = 0;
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
    r = svdag_sg_file_write(output, to_write, streams[1] ? 2 : 1, &placement, source, &write,
                            &bytes, &error);
    if (r) {
        cli_error_result("fit-sg", output, r, &error);
        code = cli_exit_code_for_result(r);
        goto done;
    }
    if (!quiet) {
        svdag_sg_stream_info si;
        svdag_sg_stream_get_info(streams[0], &si);
        fprintf(stderr,
                "svdag fit-sg: %s: %" PRIu64 " elements x %u bytes, %" PRIu64
                " bytes on disk; fit %.2f s; "
                "light-field error %.2f%% (quantized %.2f%%), PSNR %.2f dB (quantized %.2f dB)\n",
                output, si.element_count, si.element_bytes, bytes, stats.seconds,
                stats.relative_rmse, stats.relative_rmse_quantized, stats.psnr,
                stats.psnr_quantized);
        if (si.basis == SVDAG_SG_BASIS_FREE) {
            svdag_sg_filter_stats f;
            if (svdag_sg_stream_filterability(streams[0], lf, &f) == SVDAG_OK && f.pairs)
                fprintf(stderr,
                        "svdag fit-sg: filterability over %" PRIu64
                        " neighbour pairs: interpolated lobes "
                        "%.2f%%, blended radiance %.2f%%, lobe axes %.1f degrees apart\n",
                        f.pairs, f.interpolated_rmse, f.blended_rmse, f.mean_axis_angle);
        }
    }
done:
    svdag_sg_stream_destroy(streams[0]);
    svdag_sg_stream_destroy(streams[1]);
    svdag_sg_light_field_destroy(lf);
    return code;
}
