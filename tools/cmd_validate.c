/*
 * svdag validate - check .svdag files against the format specification
 *
 * SYNOPSIS
 *   svdag validate FILE... [--format text|json]
 *
 * DESCRIPTION
 *   Opens each FILE with full validation (header, directory and section
 *   checksums, structure, pointers, counters) and reports one result per
 *   file:
 *     FILE: valid
 *     FILE: invalid: <result> [RULE-ID] at byte N: <message>
 *   The rule id and byte offset appear when the failure has them; the rule
 *   ids are those of spec/svdag-format.md. A FILE that cannot be read at all
 *   is reported on stderr (text) and as an entry with "valid": false (json).
 *
 * OPTIONS
 *   --format text|json   json prints one array with an object per file:
 *                        {file, valid, result, result_code, rule, offset,
 *                        message}; rule, offset and message are null when
 *                        they do not apply.
 *
 * EXIT STATUS
 *   0 every FILE is valid; otherwise the code of the first failing FILE:
 *   2 unreadable, 3 invalid, 5 unsupported version/feature/codec; 1 usage.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli_commands.h"
#include "cli_common.h"
#include "svdag.h"

static void print_usage(FILE *out)
{
    fputs("usage: svdag validate FILE... [--format text|json]\n"
          "Fully validates each FILE; prints 'FILE: valid' or\n"
          "'FILE: invalid: <result> [RULE-ID] at byte N: <message>'.\n",
          out);
}

/* The outcome of one file, with the library's error normalised so that
 * callers need not know which fields a failing path filled in. */
typedef struct validation {
    svdag_result result;
    svdag_error error;
} validation;

static validation validate_file(const char *path)
{
    validation v;
    svdag_reader *reader = NULL;
    memset(&v, 0, sizeof v);
    v.error.offset = UINT64_MAX;
    v.result = svdag_reader_open_file(path, NULL, &reader, &v.error);
    svdag_reader_close(reader);
    if (v.error.result != v.result) {
        memset(&v.error, 0, sizeof v.error);
        v.error.result = v.result;
        v.error.offset = UINT64_MAX;
    }
    v.error.rule[sizeof v.error.rule - 1] = '\0';
    v.error.message[sizeof v.error.message - 1] = '\0';
    return v;
}

static void print_text_line(const char *path, const validation *v)
{
    if (v->result == SVDAG_OK) {
        cli_text_escaped(stdout, path, strlen(path));
        fputs(": valid\n", stdout);
        return;
    }
    if (v->result == SVDAG_ERR_IO) {
        cli_error_result("validate", path, v->result, &v->error);
        return;
    }
    cli_text_escaped(stdout, path, strlen(path));
    printf(": invalid: %s", svdag_result_string(v->result));
    cli_print_rule_and_offset(stdout, &v->error);
    if (v->error.message[0] != '\0' &&
        strcmp(v->error.message, svdag_result_string(v->result)) != 0) {
        fputs(": ", stdout);
        cli_text_escaped(stdout, v->error.message, strlen(v->error.message));
    }
    fputc('\n', stdout);
}

static void print_json_entry(const char *path, const validation *v, int first)
{
    fputs(first ? "\n  {\"file\": " : ",\n  {\"file\": ", stdout);
    cli_json_cstring(stdout, path);
    printf(", \"valid\": %s, \"result\": ", v->result == SVDAG_OK ? "true" : "false");
    cli_json_cstring(stdout, svdag_result_string(v->result));
    printf(", \"result_code\": %d, \"rule\": ", (int)v->result);
    if (v->error.rule[0] != '\0')
        cli_json_cstring(stdout, v->error.rule);
    else
        fputs("null", stdout);
    if (v->error.offset != UINT64_MAX)
        printf(", \"offset\": %llu", (unsigned long long)v->error.offset);
    else
        fputs(", \"offset\": null", stdout);
    fputs(", \"message\": ", stdout);
    if (v->result != SVDAG_OK && v->error.message[0] != '\0')
        cli_json_cstring(stdout, v->error.message);
    else
        fputs("null", stdout);
    fputc('}', stdout);
}

int cmd_validate(int argc, char **argv)
{
    const char **paths;
    size_t path_count = 0;
    int json = 0;
    int options_done = 0;
    int status = CLI_EXIT_OK;

    paths = calloc((size_t)argc, sizeof *paths);
    if (!paths) {
        cli_error("validate", NULL, "out of memory");
        return CLI_EXIT_RUNTIME;
    }
    for (int i = 1; i < argc; ++i) {
        const char *value;
        int matched;
        if (!options_done && cli_is_option(argv[i])) {
            if (strcmp(argv[i], "--") == 0) {
                options_done = 1;
                continue;
            }
            if (strcmp(argv[i], "--help") == 0 || strcmp(argv[i], "-h") == 0) {
                print_usage(stdout);
                free(paths);
                return CLI_EXIT_OK;
            }
            matched = cli_option_value("validate", argc, argv, &i, "--format", &value);
            if (matched < 0) {
                free(paths);
                return CLI_EXIT_USAGE;
            }
            if (matched && (strcmp(value, "text") == 0 || strcmp(value, "json") == 0)) {
                json = strcmp(value, "json") == 0;
                continue;
            }
            free(paths);
            if (matched)
                return cli_usage_error("validate", "--format must be text or json, got '%s'",
                                       value);
            return cli_usage_error("validate", "unknown option '%s'", argv[i]);
        }
        paths[path_count++] = argv[i];
    }
    if (path_count == 0) {
        free(paths);
        return cli_usage_error("validate", "missing FILE");
    }

    if (json)
        fputc('[', stdout);
    for (size_t i = 0; i < path_count; ++i) {
        validation v = validate_file(paths[i]);
        if (json)
            print_json_entry(paths[i], &v, i == 0);
        else
            print_text_line(paths[i], &v);
        if (v.result != SVDAG_OK && status == CLI_EXIT_OK)
            status = cli_exit_code_for_result(v.result);
    }
    if (json)
        fputs("\n]\n", stdout);
    free(paths);
    if (fflush(stdout) != 0 || ferror(stdout)) {
        cli_error("validate", NULL, "cannot write to standard output");
        return CLI_EXIT_IO;
    }
    return status;
}
