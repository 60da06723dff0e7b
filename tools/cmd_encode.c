/*
 * svdag encode - re-encode the colour streams of a file with another codec
 *
 * SYNOPSIS
 *   svdag encode IN OUT --codec native|legacy-ib|fixed-ia|raw
 *                [--error E | --rate BITS] [--metric max|rms]
 *                [--bpw N] [--chunk N [--chunk-zstd LEVEL]]
 *                [--stream S] [--zstd [LEVEL]] [--threads N]
 *                [--format text|json] [--progress] [--quiet]
 *
 * DESCRIPTION
 *   Reads IN with full validation, decodes each colour stream the codec
 *   accepts (legacy-ib and fixed-ia: 3 x u8 streams) and writes OUT
 *   atomically with those streams encoded by --codec (spec section 9); the
 *   geometry, the metadata, the other streams and unknown optional sections
 *   are copied byte for byte. Re-encoding a lossy stream starts from its
 *   decoded colours, so the errors add up. `--codec raw` decodes coded
 *   streams back to plain attribute-raw sections.
 *
 *   A summary goes to stderr unless --quiet: per stream the codec, bits
 *   per colour before and after, the largest error against the bound, and
 *   the time.
 *
 *   No coded stream is stored much larger than its raw colours (spec
 *   [CSTR-006]). legacy-ib and fixed-ia cannot store every colour within
 *   every bound at that size (fixed-ia's RGB565 endpoints leave up to
 *   0.0235; both pay 64 bits for a colour no block shares): where they
 *   cannot, they keep the size and miss the bound. The file is then still
 *   written, a warning says how many colours are above the bound and by
 *   how much, and the exit status is 6. native (literal blocks) and raw
 *   meet any bound.
 *
 * OPTIONS
 *   --codec C        legacy-ib (paper IB, bit-exact published layout),
 *                    fixed-ia (paper IA), native (this project's profile),
 *                    or raw
 *   --error E        the bound, a normalized distance in [0, 2] (default
 *                    0.05): colours normalized to [0, 1], Euclidean distance
 *                    over R, G, B
 *   --metric M       max: every colour within E (default; the published
 *                    encoders' metric); rms: each block's root mean square
 *   --rate BITS      instead of --error: the best quality at or below BITS
 *                    bits per colour (bisection on the bound)
 *   --bpw N          fixed-ia bits per weight, 1..8 (default 2)
 *   --chunk N        store the stream as independent chunks of about N
 *                    colours (whole 2^14-colour macro blocks) with a chunk
 *                    index, for range requests and streaming
 *   --chunk-zstd L   compress each chunk with zstd at level L (1..22)
 *   --stream S       re-encode only stream S (repeatable; default: all that
 *                    the codec accepts)
 *   --zstd [LEVEL]   zstd the re-encoded unchunked stream sections, LEVEL
 *                    1..22 (default 3; 19 for archives)
 *   --format text|json  the summary as text on stderr or JSON on stdout
 *   --progress       elapsed time also when stderr is not a terminal
 *   --threads N      encoder threads, 1..64 (default 2); the output does not
 *                    depend on it
 *   --quiet, -q      no summary
 *   --max-memory BYTES  decoded bytes IN may use (K, M, G, T suffixes);
 *                    default 1024 x its size, at least 64 MiB, at most 64 GiB
 *
 * EXIT STATUS
 *   0 written; 1 usage; 2 I/O error; 3 IN is invalid; 4 runtime error;
 *   5 the codec is not in this build (native before it exists) or IN
 *   needs a feature this build lacks; 6 written, but colours of a stream
 *   are above --error (see above).
 */
#define SVDAG_EXPERIMENTAL /* svdag_reencode_file */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli_commands.h"
#include "cli_common.h"
#include "cli_options.h"
#include "cli_ticker.h"
#include "svdag.h"

typedef struct encode_arguments {
    svdag_color_encode_options color;
    svdag_read_options read_options; /* --max-memory */
    uint64_t stream_mask;
    uint32_t stream; /* the last --stream, added to stream_mask */
    uint32_t threads;
    int zstd, zstd_level;
    int have_error;
    int quiet, json;
} encode_arguments;

static int add_stream(const char *command, const cli_option *option, const char *value,
                      void *base) {
    encode_arguments *a = base;
    (void)command;
    (void)option;
    (void)value;
    a->stream_mask |= 1ull << a->stream;
    return 0;
}

static const char *const codec_names[] = {"native", "legacy-ib", "fixed-ia", "raw", NULL};
static const int codec_values[] = {SVDAG_COLOR_NATIVE, SVDAG_COLOR_LEGACY_IB, SVDAG_COLOR_FIXED_IA,
                                   SVDAG_COLOR_RAW};
static const char *const metric_names[] = {"max", "rms", NULL};
static const int metric_values[] = {SVDAG_METRIC_MAX_RGB, SVDAG_METRIC_RMS_RGB};
_Static_assert(sizeof(svdag_color_codec) == sizeof(int), "stored through an int field");
_Static_assert(sizeof(svdag_color_metric) == sizeof(int), "stored through an int field");

#define FIELD(member) CLI_FIELD(encode_arguments, member)
static const cli_option encode_rows[] = {
    {.name = "--codec",
     .kind = CLI_OPTION_ENUM,
     .field = FIELD(color.codec),
     .metavar = "C",
     .flags = CLI_OPTION_REQUIRED,
     .choices = codec_names,
     .choice_values = codec_values,
     .help = "legacy-ib (the paper's IB layout), fixed-ia (the paper's IA), native (this "
             "project's profile) or raw (decoded)"},
    {.name = "--error",
     .kind = CLI_OPTION_DOUBLE,
     .field = FIELD(color.max_error),
     .seen = FIELD(have_error),
     .metavar = "E",
     .min = 0,
     .max = 2,
     .help = "the error bound: a normalized RGB distance (channels scaled to [0, 1], Euclidean "
             "over R, G, B; the largest possible is sqrt(3) = 1.73)",
     .default_text = "0.05"},
    {.name = "--rate",
     .kind = CLI_OPTION_DOUBLE,
     .field = FIELD(color.target_bits_per_element),
     .metavar = "BITS",
     .min = 0.01,
     .max = 64,
     .unit = "bits per colour",
     .help = "instead of --error: the best quality at or below BITS"},
    {.name = "--metric",
     .kind = CLI_OPTION_ENUM,
     .field = FIELD(color.metric),
     .metavar = "M",
     .choices = metric_names,
     .choice_values = metric_values,
     .help = "max: every colour within E; rms: each block's root mean square error within E",
     .default_text = "max"},
    {.name = "--bpw",
     .kind = CLI_OPTION_UINT,
     .field = FIELD(color.bits_per_weight),
     .metavar = "N",
     .min = 1,
     .max = 8,
     .help = "fixed-ia bits per weight",
     .default_text = "2"},
    {.name = "--chunk",
     .kind = CLI_OPTION_U64,
     .field = FIELD(color.chunk_elements),
     .metavar = "N",
     .min = 1,
     .max = UINT32_MAX,
     .help = "independent chunks of about N colours (whole 2^14-colour blocks), with a chunk "
             "index for range reads"},
    {.name = "--chunk-zstd",
     .kind = CLI_OPTION_INT,
     .field = FIELD(color.chunk_zstd_level),
     .metavar = "L",
     .min = 1,
     .max = 22,
     .help = "zstd each chunk at level L (needs --chunk)"},
    {.name = "--stream",
     .kind = CLI_OPTION_UINT,
     .field = FIELD(stream),
     .metavar = "S",
     .min = 0,
     .max = 63,
     .parse = add_stream,
     .help = "re-encode only stream S (repeatable)",
     .default_text = "all the codec accepts"},
    CLI_OPTION_ZSTD(encode_arguments, zstd_level, zstd),
    CLI_OPTION_THREADS(encode_arguments, threads, 64, "encoder threads",
                       "2; same output for any N"),
    CLI_OPTION_MAX_MEMORY(encode_arguments, read_options),
    CLI_OPTION_FORMAT(encode_arguments, json),
    {.name = "--progress",
     .kind = CLI_OPTION_FLAG,
     .parse = cli_option_parse_progress,
     .help = "elapsed time on stderr also when it is not a terminal"},
    CLI_OPTION_QUIET(encode_arguments, quiet,
                     "no summary, no progress (a missed bound still warns)"),
    {0},
};
#undef FIELD

static const cli_command_spec encode_spec = {
    .name = "encode",
    .arguments = "IN OUT",
    .description = "Re-encodes the colour streams of IN into OUT; everything else is copied.",
    .notes = "Exit 6: written, but colours are above --error (legacy-ib, fixed-ia keep\n"
             "the raw size instead; native and raw meet any bound).",
    .min_positionals = 2,
    .max_positionals = 2,
    .missing = "expected IN and OUT",
};

/* Returns 0 to encode, -1 after --help, or a usage exit code. */
static int parse_arguments(int argc, char **argv, encode_arguments *a, const char **files) {
    memset(a, 0, sizeof *a);
    a->color.struct_size = sizeof a->color;
    a->color.max_error = 0.05;
    a->read_options.struct_size = sizeof a->read_options;
    a->threads = 2;
    const cli_option_group groups[] = {{encode_rows, a, NULL}};
    int status = cli_options_parse(&encode_spec, groups, 1, argc, argv, files, NULL);
    if (status != 0) return status;
    if (a->have_error && a->color.target_bits_per_element > 0)
        return cli_usage_error("encode", "--error and --rate exclude each other");
    if (a->color.chunk_zstd_level && !a->color.chunk_elements)
        return cli_usage_error("encode", "--chunk-zstd needs --chunk");
    a->color.thread_count = a->threads;
    return 0;
}

static double stream_bits(const svdag_reader *reader, uint32_t stream) {
    svdag_attribute_stream_info s = {.struct_size = sizeof s};
    if (svdag_reader_attribute_stream(reader, stream, &s) != SVDAG_OK || !s.element_count) return 0;
    return 8.0 * (double)s.stored_bytes / (double)s.element_count;
}

int cmd_encode(int argc, char **argv) {
    const char *positional[2];
    encode_arguments a;
    int parsed = parse_arguments(argc, argv, &a, positional);
    if (parsed != 0) return parsed < 0 ? CLI_EXIT_OK : parsed;
    svdag_reencode_options options = {.struct_size = sizeof options};
    svdag_color_encode_options color = a.color;
    options.color = &color;
    options.stream_mask = a.stream_mask;
    if (a.zstd) {
        options.zstd = 1;
        options.zstd_level = a.zstd_level;
    }
    int quiet = a.quiet, json = a.json;
    svdag_read_options read_options = a.read_options;

    /* The file is read whole, so that the sections copied unchanged keep
     * their stored bytes (a file reader keeps decoded bytes only). */
    uint8_t *bytes = NULL;
    size_t size = 0;
    int status = cli_read_regular_file("encode", positional[0], &bytes, &size);
    if (status != CLI_EXIT_OK) return status;
    svdag_reader *reader = NULL;
    svdag_error error;
    svdag_result r = svdag_reader_open_memory(bytes, size, &read_options, &reader, &error);
    if (r != SVDAG_OK) {
        cli_error_result("encode", positional[0], r, &error);
        free(bytes);
        return cli_exit_code_for_result(r);
    }
    svdag_info info = {.struct_size = sizeof info};
    svdag_reader_info(reader, &info);
    double before[64];
    for (uint32_t s = 0; s < info.attribute_stream_count && s < 64; ++s)
        before[s] = stream_bits(reader, s);
    svdag_color_report reports[64];
    for (uint32_t s = 0; s < 64; ++s)
        reports[s] = (svdag_color_report){.struct_size = sizeof reports[s]};
    color.report = reports;
    color.report_count = 64;
    double t0 = cli_now_seconds();
    /* The re-encoder reports no progress; a ticker says it is working. */
    cli_ticker *ticker = cli_ticker_start("svdag encode: encoding", quiet);
    r = svdag_reencode_file(reader, &options, positional[1], &error);
    cli_ticker_stop(ticker);
    double seconds = cli_now_seconds() - t0;
    svdag_reader_close(reader);
    free(bytes);
    if (r != SVDAG_OK) {
        cli_error_result("encode", r == SVDAG_ERR_IO ? positional[1] : positional[0], r, &error);
        return cli_exit_code_for_result(r);
    }
    if (!quiet || json) {
        svdag_reader *out = NULL;
        if (svdag_reader_open_file(positional[1], &read_options, &out, &error) != SVDAG_OK) {
            cli_error_result("encode", positional[1], error.result, &error);
            return CLI_EXIT_INVALID;
        }
        if (json) {
            fputs("{\"input\": ", stdout);
            cli_json_cstring(stdout, positional[0]);
            fputs(", \"output\": ", stdout);
            cli_json_cstring(stdout, positional[1]);
            printf(", \"seconds\": %.3f, \"streams\": [", seconds);
        }
        int first = 1;
        for (uint32_t s = 0; s < info.attribute_stream_count && s < 64; ++s) {
            svdag_attribute_stream_info si = {.struct_size = sizeof si};
            if (svdag_reader_attribute_stream(out, s, &si) != SVDAG_OK) continue;
            if (json) {
                const svdag_color_report *rep = &reports[s];
                printf("%s{\"stream\": %u, \"codec\": \"%s\", \"reencoded\": %s"
                       ", \"bits_per_element_before\": ",
                       first ? "" : ", ", (unsigned)s, svdag_color_codec_name(si.color_codec),
                       rep->encoded ? "true" : "false");
                cli_json_number(stdout, before[s], 6);
                fputs(", \"bits_per_element_after\": ", stdout);
                cli_json_number(stdout, stream_bits(out, s), 6);
                if (rep->encoded) {
                    fputs(", \"max_error\": ", stdout);
                    cli_json_number(stdout, rep->max_error, 6);
                    fputs(", \"rms_error\": ", stdout);
                    cli_json_number(stdout, rep->rms_error, 6);
                    fputs(", \"bound\": ", stdout);
                    cli_json_number(stdout, rep->bound, 6);
                    printf(", \"over_bound\": %llu", (unsigned long long)rep->over_bound);
                }
                fputc('}', stdout);
                first = 0;
                continue;
            }
            fprintf(stderr, "svdag encode: stream %u: %s, %.3f -> %.3f bits per colour",
                    (unsigned)s, svdag_color_codec_name(si.color_codec), before[s],
                    stream_bits(out, s));
            if (reports[s].encoded)
                fprintf(stderr, ", max error %.4f (bound %.4f), rms %.4f", reports[s].max_error,
                        reports[s].bound, reports[s].rms_error);
            fputc('\n', stderr);
        }
        if (json) {
            int missed_any = 0;
            for (uint32_t s = 0; s < info.attribute_stream_count && s < 64; ++s)
                missed_any |= reports[s].encoded && reports[s].over_bound != 0;
            printf("], \"bound_missed\": %s}\n", missed_any ? "true" : "false");
        } else
            fprintf(stderr, "svdag encode: %s written in %.2f s\n", positional[1], seconds);
        svdag_reader_close(out);
    }
    /* A missed bound is a warning and a distinct exit status, never silent
     * (also with --quiet: the file is not what was asked for). */
    int missed = 0;
    for (uint32_t s = 0; s < info.attribute_stream_count && s < 64; ++s) {
        const svdag_color_report *rep = &reports[s];
        if (!rep->encoded || rep->over_bound == 0) continue;
        missed = 1;
        fprintf(stderr,
                "svdag encode: warning: stream %u: %llu of %llu colours (%.1f%%) are above the "
                "bound %.4f (largest error %.4f): %s cannot store them closer within the raw "
                "colours' size; written anyway. --codec native or raw meets any bound.\n",
                (unsigned)s, (unsigned long long)rep->over_bound,
                (unsigned long long)rep->element_count,
                100.0 * (double)rep->over_bound / (double)rep->element_count, rep->bound,
                rep->max_error, svdag_color_codec_name(rep->codec));
    }
    return missed ? CLI_EXIT_BOUND_MISSED : CLI_EXIT_OK;
}
