/*
 * cli_common.h - what every svdag subcommand shares: exit codes, error
 * reporting, JSON string output and terminal-only progress (options:
 * cli_options.h).
 *
 * Output discipline: stdout carries only what a command is for (a report, a
 * point list written to "-"); errors, warnings, summaries and progress go to
 * stderr, so scripts never have to filter anything.
 */
#ifndef SVDAG_CLI_COMMON_H
#define SVDAG_CLI_COMMON_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include "svdag.h"

/* Exit codes, documented in EXIT_CODES.md and `svdag --help`. The values
 * follow the KTX tools so that scripts written for those read ours too. */
enum {
    CLI_EXIT_OK = 0,
    CLI_EXIT_USAGE = 1,
    CLI_EXIT_IO = 2,
    CLI_EXIT_INVALID = 3,
    CLI_EXIT_RUNTIME = 4,
    CLI_EXIT_UNSUPPORTED = 5,
    CLI_EXIT_BOUND_MISSED = 6, /* written, but colours above the requested error bound */
    CLI_EXIT_DIFFERENCE = 7,
    /* The command belongs to a part this build left out (its packages were
     * missing when it was configured: cmake/SvdagDependencies.cmake). */
    CLI_EXIT_NOT_BUILT = 8
};

/* Maps a library result to the exit code a command returns for it. */
int cli_exit_code_for_result(svdag_result result);

/* "svdag <command>: <file>: <message>\n" on stderr; file may be NULL. */
void cli_error(const char *command, const char *file, const char *format, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;

/* A library failure: "svdag <command>: <file>: <result string>[: <message>]
 * [RULE] at byte N". error may be NULL or partly empty. */
void cli_error_result(const char *command, const char *file, svdag_result result,
                      const svdag_error *error);

/* Appends " [RULE]" and " at byte N" for error, as in validator lines. */
void cli_print_rule_and_offset(FILE *out, const svdag_error *error);

/* Writes bytes as a JSON string literal, quotes included. Valid UTF-8 passes
 * through; control characters are escaped; bytes that are not valid UTF-8
 * become U+FFFD, so arbitrary file names still give valid JSON. */
void cli_json_string(FILE *out, const char *bytes, size_t length);
void cli_json_cstring(FILE *out, const char *text);

/* Writes bytes for a human: printable ASCII and UTF-8 as they are, control
 * characters as \xNN, so a metadata value cannot move the terminal cursor. */
void cli_text_escaped(FILE *out, const char *bytes, size_t length);

/* The zstd level `--zstd` without a LEVEL means in every command: a fast
 * one. `svdag demo` (2048^3, RGB8, 2 cores shared) took 6.7 s, 7.1 s,
 * 7.3 s and 79 s in all at levels 1, 2, 3 and 19, for files of 58.2, 57.2,
 * 52.8 and 41.8 MB (78.8 MB without zstd): 3 is the smallest of the fast
 * ones; archives ask for --zstd 19. */
#define CLI_ZSTD_DEFAULT_LEVEL 3

/* Writes a double as a JSON number, or null when it is not finite. */
void cli_json_number(FILE *out, double value, int decimals);

/* Non-zero when arg looks like an option ("-x", "--x"), not "-" alone. */
int cli_is_option(const char *arg);

/* Reads a whole regular file into a malloc'd buffer (*out_data, free with
 * free()). Anything else (a FIFO, a directory, a device) is refused at
 * once instead of blocking or reading without end. Returns CLI_EXIT_OK or
 * the exit code after printing the error. */
int cli_read_regular_file(const char *command, const char *path, uint8_t **out_data,
                          size_t *out_size);

/* The same check for inputs handed to a library by path: CLI_EXIT_OK for a
 * regular file (or a path that does not exist yet, which the library
 * reports), else the exit code after printing why. */
int cli_check_regular_input(const char *command, const char *path);

/* Non-zero when text is a non-empty string of decimal digits. */
int cli_is_decimal(const char *text);

/* "Run `svdag help <command>`" hint after a usage error; returns CLI_EXIT_USAGE. */
int cli_usage_error(const char *command, const char *format, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;

/* The text after the last '/' of a path. */
const char *cli_basename(const char *path);

/* Lower-case extension of path without the dot into out ("" when none). */
void cli_extension(const char *path, char *out, size_t out_size);

/* Progress on stderr for long work, shown only when stderr is a terminal
 * (never in logs or pipes) and redrawn at most a few times per second. */
typedef struct cli_progress {
    int enabled;
    const char *label;
    uint64_t total;
    double last_draw;
} cli_progress;

void cli_progress_begin(cli_progress *progress, const char *label, uint64_t total, int quiet);

/* `--progress` (cli_options.h) forces progress also when stderr is not a
 * terminal (a log that wants it); `--quiet` still wins. */
void cli_progress_force(void);
void cli_progress_update(cli_progress *progress, uint64_t done);
void cli_progress_end(cli_progress *progress);

/* The up axis the file's svdag.up_axis metadata names: 1 (y), 2 (z), or 0
 * when the key is absent or its value is not one of them (spec 5: readers
 * ignore a value they cannot parse). Viewers default to it. */
int cli_file_up_axis(const svdag_reader *reader);

/* Monotonic seconds, for summaries. */
double cli_now_seconds(void);

/* Names of stored enumerations for reports; "unknown" for other values. */
const char *cli_counter_mode_name(uint32_t mode);
const char *cli_attribute_mode_name(uint32_t mode);
const char *cli_channel_type_name(uint32_t type);
const char *cli_semantic_name(uint32_t semantic);
const char *cli_codec_name(uint32_t codec);

#endif /* SVDAG_CLI_COMMON_H */
