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
#include "cli_ticker.h"
#include "svdag.h"

static void print_usage(FILE *out) {
    fputs("usage: svdag encode IN OUT --codec native|legacy-ib|fixed-ia|raw\n"
          "                    [--error E | --rate BITS] [--metric max|rms] [--bpw N]\n"
          "                    [--chunk N [--chunk-zstd LEVEL]] [--stream S]\n"
          "                    [--zstd [LEVEL]] [--threads N] [--max-memory SIZE]\n"
          "                    [--format text|json] [--progress] [--quiet]\n"
          "Re-encodes the colour streams of IN into OUT; everything else is copied.\n"
          "\n"
          "options:\n"
          "  --codec C          legacy-ib (the paper's IB layout), fixed-ia (the paper's\n"
          "                     IA), native (this project's profile) or raw (decoded)\n"
          "  --error E          the error bound: a normalized RGB distance in [0, 2]\n"
          "                     (channels scaled to [0, 1], Euclidean over R, G, B; the\n"
          "                     largest possible is sqrt(3) = 1.73); default 0.05\n"
          "  --metric M         max (default): every colour within E; rms: each block's\n"
          "                     root mean square error within E\n"
          "  --rate BITS        instead of --error: the best quality at or below BITS\n"
          "                     bits per colour, 0.01..64\n"
          "  --bpw N            fixed-ia bits per weight, 1..8 (default 2)\n"
          "  --chunk N          independent chunks of about N colours, 1..2^32-1 (whole\n"
          "                     2^14-colour blocks), with a chunk index for range reads\n"
          "  --chunk-zstd L     zstd each chunk at level L, 1..22 (needs --chunk)\n"
          "  --stream S         re-encode only stream S, 0..63 (repeatable; default: all\n"
          "                     the codec accepts)\n"
          "  --zstd [LEVEL]     zstd the re-encoded unchunked stream sections, LEVEL\n"
          "                     1..22 (default 3, fast; 19 for archives)\n"
          "  --threads N        encoder threads, 1..64 (default 2; same output for any N)\n"
          "  --max-memory SIZE  decoded bytes IN may use, K, M, G, T (powers of 1024) or\n"
          "                     none; default 1024 x its size, 64 MiB..64 GiB\n"
          "  --format text|json the summary as text on stderr (default) or one JSON\n"
          "                     object on stdout (tools/JSON.md)\n"
          "  --progress         elapsed time on stderr also when it is not a terminal\n"
          "  --quiet, -q        no summary, no progress (a missed bound still warns)\n"
          "\n"
          "Exit 6: written, but colours are above --error (legacy-ib, fixed-ia keep\n"
          "the raw size instead; native and raw meet any bound).\n",
          out);
}

static int parse_codec(const char *text, svdag_color_codec *out) {
    static const svdag_color_codec all[] = {SVDAG_COLOR_RAW, SVDAG_COLOR_LEGACY_IB,
                                            SVDAG_COLOR_FIXED_IA, SVDAG_COLOR_NATIVE};
    for (size_t i = 0; i < sizeof all / sizeof *all; ++i)
        if (strcmp(text, svdag_color_codec_name(all[i])) == 0) {
            *out = all[i];
            return 0;
        }
    return -1;
}

static int parse_double(const char *option, const char *text, double min, double max, double *out) {
    char *end;
    double v = strtod(text, &end);
    if (end == text || *end || !(v >= min && v <= max))
        return cli_usage_error("encode", "%s expects a number in [%g, %g], not '%s'", option, min,
                               max, text);
    *out = v;
    return 0;
}

static double stream_bits(const svdag_reader *reader, uint32_t stream) {
    svdag_attribute_stream_info s = {.struct_size = sizeof s};
    if (svdag_reader_attribute_stream(reader, stream, &s) != SVDAG_OK || !s.element_count) return 0;
    return 8.0 * (double)s.stored_bytes / (double)s.element_count;
}

int cmd_encode(int argc, char **argv) {
    const char *positional[2] = {NULL, NULL};
    int positional_count = 0, quiet = 0, json = 0, have_codec = 0, have_error = 0, zstd_level = -1;
    svdag_reencode_options options = {.struct_size = sizeof options};
    svdag_color_encode_options color = {.struct_size = sizeof color};
    options.color = &color;
    color.max_error = 0.05;
    uint32_t threads = 2;
    svdag_read_options read_options = {.struct_size = sizeof read_options};
    for (int i = 1; i < argc; ++i) {
        const char *arg = argv[i], *value = NULL;
        int got;
        if (strcmp(arg, "--help") == 0 || strcmp(arg, "-h") == 0) {
            print_usage(stdout);
            return CLI_EXIT_OK;
        }
        if (strcmp(arg, "--quiet") == 0 || strcmp(arg, "-q") == 0) {
            quiet = 1;
            continue;
        }
        if (cli_progress_option(arg)) continue;
        if ((got = cli_format_option("encode", argc, argv, &i, &json)) != 0) {
            if (got < 0) return CLI_EXIT_USAGE;
            continue;
        }
        if ((got = cli_max_memory_option("encode", argc, argv, &i, &read_options)) != 0) {
            if (got < 0) return CLI_EXIT_USAGE;
            continue;
        }
        if ((got = cli_zstd_option("encode", argc, argv, &i, &zstd_level)) != 0) {
            if (got < 0) return CLI_EXIT_USAGE;
            continue;
        }
        if ((got = cli_option_value("encode", argc, argv, &i, "--codec", &value)) != 0) {
            if (got < 0) return CLI_EXIT_USAGE;
            if (parse_codec(value, &color.codec) != 0)
                return cli_usage_error("encode",
                                       "unknown codec '%s' (native, legacy-ib, "
                                       "fixed-ia or raw)",
                                       value);
            have_codec = 1;
            continue;
        }
        if ((got = cli_option_value("encode", argc, argv, &i, "--error", &value)) != 0) {
            if (got < 0 || parse_double("--error", value, 0, 2, &color.max_error))
                return CLI_EXIT_USAGE;
            have_error = 1;
            continue;
        }
        if ((got = cli_option_value("encode", argc, argv, &i, "--rate", &value)) != 0) {
            if (got < 0 || parse_double("--rate", value, 0.01, 64, &color.target_bits_per_element))
                return CLI_EXIT_USAGE;
            continue;
        }
        if ((got = cli_option_value("encode", argc, argv, &i, "--metric", &value)) != 0) {
            if (got < 0) return CLI_EXIT_USAGE;
            if (strcmp(value, "max") == 0)
                color.metric = SVDAG_METRIC_MAX_RGB;
            else if (strcmp(value, "rms") == 0)
                color.metric = SVDAG_METRIC_RMS_RGB;
            else
                return cli_usage_error("encode", "unknown metric '%s' (max or rms)", value);
            continue;
        }
        if ((got = cli_option_value("encode", argc, argv, &i, "--bpw", &value)) != 0) {
            if (got < 0 || cli_parse_u32("encode", "--bpw", value, 1, 8, &color.bits_per_weight))
                return CLI_EXIT_USAGE;
            continue;
        }
        if ((got = cli_option_value("encode", argc, argv, &i, "--chunk", &value)) != 0) {
            uint32_t n;
            if (got < 0 || cli_parse_u32("encode", "--chunk", value, 1, UINT32_MAX, &n))
                return CLI_EXIT_USAGE;
            color.chunk_elements = n;
            continue;
        }
        if ((got = cli_option_value("encode", argc, argv, &i, "--chunk-zstd", &value)) != 0) {
            uint32_t n;
            if (got < 0 || cli_parse_u32("encode", "--chunk-zstd", value, 1, 22, &n))
                return CLI_EXIT_USAGE;
            color.chunk_zstd_level = (int)n;
            continue;
        }
        if ((got = cli_option_value("encode", argc, argv, &i, "--stream", &value)) != 0) {
            uint32_t s;
            if (got < 0 || cli_parse_u32("encode", "--stream", value, 0, 63, &s))
                return CLI_EXIT_USAGE;
            options.stream_mask |= 1ull << s;
            continue;
        }
        if ((got = cli_option_value("encode", argc, argv, &i, "--threads", &value)) != 0) {
            if (got < 0 || cli_parse_u32("encode", "--threads", value, 1, 64, &threads))
                return CLI_EXIT_USAGE;
            continue;
        }
        if (strcmp(arg, "--") == 0) {
            for (++i; i < argc; ++i) {
                if (positional_count == 2)
                    return cli_usage_error("encode", "unexpected argument '%s'", argv[i]);
                positional[positional_count++] = argv[i];
            }
            break;
        }
        if (cli_is_option(arg)) return cli_usage_error("encode", "unknown option '%s'", arg);
        if (positional_count == 2)
            return cli_usage_error("encode", "unexpected argument '%s'", arg);
        positional[positional_count++] = arg;
    }
    if (positional_count != 2) return cli_usage_error("encode", "expected IN and OUT");
    if (!have_codec) return cli_usage_error("encode", "--codec is required");
    if (have_error && color.target_bits_per_element > 0)
        return cli_usage_error("encode", "--error and --rate exclude each other");
    if (color.chunk_zstd_level && !color.chunk_elements)
        return cli_usage_error("encode", "--chunk-zstd needs --chunk");
    color.thread_count = threads;
    if (zstd_level >= 0) {
        options.zstd = 1;
        options.zstd_level = zstd_level;
    }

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
