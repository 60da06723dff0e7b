/*
 * svdag compare - PSNR and maximum error between the colours of two files
 *
 * SYNOPSIS
 *   svdag compare A B [--stream S] [--tolerance E] [--min-psnr DB]
 *                 [--format text|json]
 *
 * DESCRIPTION
 *   Opens A and B with full validation, checks that they have the same
 *   geometry (depth, counter and attribute modes, parts, and the geometry
 *   level sections decoded byte for byte), decodes stream S of both
 *   (whatever their codecs) and prints, over all elements:
 *     elements   the number compared
 *     psnr       10 log10(255^2 / MSE), MSE over every channel (dB;
 *                "inf" when equal)
 *     max_error  the largest per-element distance, channels normalized to
 *                [0, 1] (the metric of `svdag encode --error`), and the
 *                first element that has it
 *     rms_error  root mean square of that distance
 *     differing  elements that differ at all
 *
 * OPTIONS
 *   --stream S       the stream to compare (default 0)
 *   --tolerance E    the largest max_error accepted (default 0: identical)
 *   --min-psnr DB    also require psnr >= DB
 *   --format F       text (default) or json (one object; tools/JSON.md)
 *
 * EXIT STATUS
 *   0 within the tolerance; 7 the colours differ beyond it (stderr names
 *   the limit exceeded: --tolerance or --min-psnr), or the
 *   geometry or the stream layouts (element count, channels) differ;
 *   1 usage; 2 I/O error; 3 a file is invalid; 5 a codec this build lacks.
 */
#include <inttypes.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli_commands.h"
#include "cli_common.h"
#include "cli_options.h"
#include "cli_ticker.h"
#include "svdag.h"

typedef struct compare_arguments {
    uint32_t stream;
    double tolerance, min_psnr;
    int json;
    svdag_read_options read_options; /* --max-memory */
} compare_arguments;

#define FIELD(member) CLI_FIELD(compare_arguments, member)
static const cli_option compare_rows[] = {
    {.name = "--stream",
     .kind = CLI_OPTION_UINT,
     .field = FIELD(stream),
     .metavar = "S",
     .help = "the attribute stream to compare, 0..2^32-1",
     .flags = CLI_OPTION_NO_RANGE,
     .default_text = "0"},
    {.name = "--tolerance",
     .kind = CLI_OPTION_DOUBLE,
     .field = FIELD(tolerance),
     .metavar = "E",
     .min = 0,
     .max = 1000,
     .flags = CLI_OPTION_MAX_EXCLUSIVE,
     .help = "the largest max_error accepted: a normalized RGB distance, meaningful in [0, 2] "
             "(channels scaled to [0, 1], Euclidean; the metric of `svdag encode --error`)",
     .default_text = "0, identical"},
    {.name = "--min-psnr",
     .kind = CLI_OPTION_DOUBLE,
     .field = FIELD(min_psnr),
     .metavar = "DB",
     .min = 0,
     .max = 1000,
     .flags = CLI_OPTION_MAX_EXCLUSIVE,
     .unit = "decibels",
     .help = "also require psnr >= DB",
     .default_text = "none"},
    CLI_OPTION_FORMAT(compare_arguments, json),
    CLI_OPTION_MAX_MEMORY(compare_arguments, read_options),
    {.name = "--progress",
     .kind = CLI_OPTION_FLAG,
     .parse = cli_option_parse_progress,
     .help = "elapsed time on stderr also when it is not a terminal"},
    {0},
};
#undef FIELD

static const cli_command_spec compare_spec = {
    .name = "compare",
    .arguments = "A B",
    .description =
        "PSNR and maximum error between the colours of two files with the same geometry.\n"
        "The report goes to stdout, as text or JSON.",
    .notes = "Exit 0: within the tolerances; 7: the colours differ beyond them (stderr says\n"
             "which was exceeded), or the geometry or the stream layouts differ.",
    .min_positionals = 2,
    .max_positionals = 2,
    .missing = "expected two files",
};

/* Validating both files and decoding their streams takes seconds for large
 * ones: a ticker runs meanwhile (terminal or --progress) and is stopped
 * before anything is printed. */
static cli_ticker *busy;

static void stop_busy(void) {
    cli_ticker_stop(busy);
    busy = NULL;
}

static svdag_reader *open_or_report(const char *path, const svdag_read_options *options,
                                    int *exit_code) {
    svdag_reader *reader = NULL;
    svdag_error error;
    svdag_result r = svdag_reader_open_file(path, options, &reader, &error);
    if (r != SVDAG_OK) {
        stop_busy();
        cli_error_result("compare", path, r, &error);
        *exit_code = cli_exit_code_for_result(r);
        return NULL;
    }
    return reader;
}

/* Same geometry, first by the cheap summaries: info fields, level sizes
 * and parts; then (in cmd_compare) every voxel of A must be in B with the
 * same attribute index. */
static const char *geometry_difference(const svdag_reader *a, const svdag_reader *b) {
    svdag_info ia = {.struct_size = sizeof ia}, ib = {.struct_size = sizeof ib};
    svdag_reader_info(a, &ia);
    svdag_reader_info(b, &ib);
    if (ia.depth != ib.depth || ia.counters != ib.counters ||
        ia.attribute_mode != ib.attribute_mode || ia.voxel_count != ib.voxel_count ||
        ia.attribute_count != ib.attribute_count || ia.part_count != ib.part_count ||
        memcmp(ia.origin, ib.origin, sizeof ia.origin) != 0)
        return "the geometry differs (depth, modes, counts, parts or origin)";
    for (uint32_t l = 0; l < ia.level_count; ++l) {
        svdag_level_info la = {.struct_size = sizeof la}, lb = {.struct_size = sizeof lb};
        svdag_reader_level(a, l, &la);
        svdag_reader_level(b, l, &lb);
        if (la.node_count != lb.node_count || la.word_count != lb.word_count ||
            la.bytes != lb.bytes)
            return "the geometry levels differ";
    }
    for (uint32_t p = 0; p < ia.part_count; ++p) {
        svdag_part_info pa = {.struct_size = sizeof pa}, pb = {.struct_size = sizeof pb};
        svdag_reader_part(a, p, &pa);
        svdag_reader_part(b, p, &pb);
        if (memcmp(&pa, &pb, sizeof pa) != 0) return "the parts differ";
    }
    return NULL;
}

typedef struct walk {
    const svdag_reader *other;
    uint32_t part;
    int differs;
} walk;

static int check_voxels(void *user, const uint32_t *xyz, const uint64_t *index, size_t count) {
    walk *w = user;
    uint64_t *other = malloc(count * sizeof *other);
    if (!other) {
        w->differs = 1;
        return 1;
    }
    if (svdag_reader_attribute_index_batch(w->other, w->part, xyz, count, other) != SVDAG_OK)
        w->differs = 1;
    for (size_t i = 0; i < count && !w->differs; ++i)
        if (index ? other[i] != index[i] : other[i] == UINT64_MAX) w->differs = 1;
    free(other);
    return w->differs;
}

static void print_json_names(const char *const paths[2]) {
    fputs("{\"a\": ", stdout);
    cli_json_cstring(stdout, paths[0]);
    fputs(", \"b\": ", stdout);
    cli_json_cstring(stdout, paths[1]);
}

/* The JSON answer when there is nothing to measure: scripts get one object
 * on every exit 7, not an empty stdout. */
static void print_json_difference(const char *const paths[2], const char *difference) {
    print_json_names(paths);
    fputs(", \"comparable\": false, \"difference\": ", stdout);
    cli_json_cstring(stdout, difference);
    fputs(", \"within_tolerance\": false}\n", stdout);
}

int cmd_compare(int argc, char **argv) {
    const char *paths[2];
    compare_arguments args = {.min_psnr = -1,
                              .read_options = {.struct_size = sizeof args.read_options}};
    const cli_option_group groups[] = {{compare_rows, &args, NULL}};
    int parsed = cli_options_parse(&compare_spec, groups, 1, argc, argv, paths, NULL);
    if (parsed != 0) return parsed < 0 ? CLI_EXIT_OK : parsed;
    const uint32_t stream = args.stream;
    const double tolerance = args.tolerance, min_psnr = args.min_psnr;
    const int json = args.json;
    const svdag_read_options read_options = args.read_options;

    int exit_code = CLI_EXIT_OK;
    busy = cli_ticker_start("svdag compare: comparing", 0);
    svdag_reader *a = open_or_report(paths[0], &read_options, &exit_code);
    svdag_reader *b = a ? open_or_report(paths[1], &read_options, &exit_code) : NULL;
    if (!a || !b) {
        svdag_reader_close(a);
        return exit_code;
    }
    const char *difference = geometry_difference(a, b);
    svdag_info info = {.struct_size = sizeof info};
    svdag_reader_info(a, &info);
    if (!difference && info.counters != SVDAG_COUNTERS_NONE) {
        for (uint32_t p = 0; p < info.part_count && !difference; ++p) {
            walk w = {b, p, 0};
            svdag_reader_foreach_voxel(a, p, check_voxels, &w);
            if (w.differs) difference = "the voxels differ";
        }
    }
    svdag_attribute_stream_info sa = {.struct_size = sizeof sa}, sb = {.struct_size = sizeof sb};
    svdag_result ra = svdag_reader_attribute_stream(a, stream, &sa);
    svdag_result rb = svdag_reader_attribute_stream(b, stream, &sb);
    if (!difference && (ra != SVDAG_OK || rb != SVDAG_OK)) {
        stop_busy();
        cli_error("compare", ra != SVDAG_OK ? paths[0] : paths[1], "has no stream %u",
                  (unsigned)stream);
        if (json) print_json_difference(paths, "a file lacks the stream");
        svdag_reader_close(a);
        svdag_reader_close(b);
        return CLI_EXIT_DIFFERENCE;
    }
    if (!difference &&
        (sa.element_count != sb.element_count || sa.channel_count != sb.channel_count ||
         sa.channel_type != SVDAG_CHANNEL_U8 || sb.channel_type != SVDAG_CHANNEL_U8))
        difference = "the streams differ in element count or channels (or are not u8)";
    if (difference) {
        stop_busy();
        cli_error("compare", NULL, "%s and %s: %s", paths[0], paths[1], difference);
        if (json) print_json_difference(paths, difference);
        svdag_reader_close(a);
        svdag_reader_close(b);
        return CLI_EXIT_DIFFERENCE;
    }
    uint64_t n = sa.element_count;
    uint32_t channels = sa.channel_count;
    enum {
        BATCH = 1 << 16
    };
    uint8_t *xa = malloc((size_t)BATCH * channels), *xb = malloc((size_t)BATCH * channels);
    if (!xa || !xb) {
        free(xa);
        free(xb);
        svdag_reader_close(a);
        svdag_reader_close(b);
        stop_busy();
        cli_error("compare", NULL, "out of memory");
        return CLI_EXIT_RUNTIME;
    }
    double sum2 = 0, sum_dist2 = 0;
    uint64_t max2 = 0, max_at = 0, differing = 0;
    svdag_result r = SVDAG_OK;
    for (uint64_t at = 0; at < n && r == SVDAG_OK; at += BATCH) {
        uint64_t m = n - at < BATCH ? n - at : BATCH;
        r = svdag_reader_attribute_range(a, stream, at, m, xa, (size_t)BATCH * channels);
        if (r == SVDAG_OK)
            r = svdag_reader_attribute_range(b, stream, at, m, xb, (size_t)BATCH * channels);
        for (uint64_t i = 0; i < m && r == SVDAG_OK; ++i) {
            uint64_t d2 = 0;
            for (uint32_t c = 0; c < channels; ++c) {
                int d = (int)xa[i * channels + c] - (int)xb[i * channels + c];
                d2 += (uint64_t)(d * d);
            }
            sum2 += (double)d2;
            sum_dist2 += (double)d2;
            differing += d2 != 0;
            if (d2 > max2) {
                max2 = d2;
                max_at = at + i;
            }
        }
    }
    free(xa);
    free(xb);
    svdag_reader_close(a);
    svdag_reader_close(b);
    stop_busy();
    if (r != SVDAG_OK) {
        cli_error_result("compare", NULL, r, NULL);
        return cli_exit_code_for_result(r);
    }
    double mse = n ? sum2 / ((double)n * channels) : 0;
    double psnr = mse > 0 ? 10.0 * log10(255.0 * 255.0 / mse) : INFINITY;
    double max_error = sqrt((double)max2) / 255.0;
    double rms_error = n ? sqrt(sum_dist2 / (double)n) / 255.0 : 0;
    int over_tolerance = max_error > tolerance + 1e-12;
    int under_psnr = min_psnr >= 0 && psnr < min_psnr;
    int fails = over_tolerance || under_psnr;
    if (json) {
        print_json_names(paths);
        printf(", \"comparable\": true, \"stream\": %u, \"elements\": %" PRIu64 ", \"psnr\": ",
               (unsigned)stream, n);
        cli_json_number(stdout, psnr, 4);
        printf(", \"max_error\": %.6f, \"max_error_element\": %" PRIu64
               ", \"rms_error\": %.6f, \"differing\": %" PRIu64 ", \"tolerance\": %.6f"
               ", \"min_psnr\": ",
               max_error, max_at, rms_error, differing, tolerance);
        cli_json_number(stdout, min_psnr >= 0 ? min_psnr : NAN, 4);
        printf(", \"exceeded\": [%s%s%s], \"within_tolerance\": %s}\n",
               over_tolerance ? "\"tolerance\"" : "", over_tolerance && under_psnr ? ", " : "",
               under_psnr ? "\"min_psnr\"" : "", fails ? "false" : "true");
    } else {
        printf("elements: %" PRIu64 "\n", n);
        if (isinf(psnr))
            printf("psnr: inf\n");
        else
            printf("psnr: %.2f dB\n", psnr);
        printf("max_error: %.6f (element %" PRIu64 ")\n", max_error, max_at);
        printf("rms_error: %.6f\n", rms_error);
        printf("differing: %" PRIu64 "\n", differing);
    }
    /* Exit 7 says which limit failed, on stderr in either format. */
    if (over_tolerance)
        cli_error("compare", NULL,
                  "%s and %s: max_error %.6f exceeds --tolerance %.6f (element %" PRIu64 ")",
                  paths[0], paths[1], max_error, tolerance, max_at);
    if (under_psnr)
        cli_error("compare", NULL, "%s and %s: psnr %.2f dB is below --min-psnr %.2f dB", paths[0],
                  paths[1], psnr, min_psnr);
    return fails ? CLI_EXIT_DIFFERENCE : CLI_EXIT_OK;
}
