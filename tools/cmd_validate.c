/*
 * svdag validate - check .svdag files against the format specification
 *
 * SYNOPSIS
 *   svdag validate FILE... [--format text|json]
 *
 * DESCRIPTION
 *   Checks each FILE fully (header, directory and section checksums,
 *   structure, pointers, counters, every optional section) and reports
 *   every problem found, not only the first (svdag_validate_file):
 *     FILE: valid
 *     FILE: valid (N warnings)
 *     FILE: invalid: <result> [RULE-ID] at byte N: <message>
 *   The first line is the verdict; for an invalid file it names the first
 *   error as an open would report it. Then one indented line per finding:
 *       error|warning|info [RULE-ID] at byte N (section S): <result>: <message>
 *   Errors break a MUST rule of spec/svdag-format.md; warnings mark what
 *   readers accept but a writer should not produce (duplicate or
 *   unreachable nodes, reserved metadata values readers ignore, unknown
 *   semantics); infos say what was skipped or not checked because what it
 *   depends on is broken. A FILE that cannot be read at all is reported on
 *   stderr (text) and as an entry with "valid": false (json).
 *
 * OPTIONS
 *   --format text|json   json prints one array with an object per file:
 *                        {file, valid, result, result_code, rule, offset,
 *                        message, errors, warnings, infos, issues}; result ..
 *                        message describe the first error (rule, offset and
 *                        message are null when they do not apply) and issues
 *                        lists every finding as {severity, result,
 *                        result_code, rule, offset, section, message}, with
 *                        null for a rule, offset or section it lacks.
 *   --max-memory BYTES   the most decoded bytes a file may make the reader
 *                        hold (suffixes K, M, G, T); default: 1024 times the
 *                        file size, at least 64 MiB, at most 64 GiB
 *
 * EXIT STATUS
 *   0 every FILE is valid (warnings allowed); otherwise the code of the
 *   first failing FILE: 2 unreadable, 3 invalid, 5 unsupported
 *   version/feature/codec; 1 usage.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli_commands.h"
#include "cli_common.h"
#include "cli_options.h"
#include "cli_ticker.h"
#include "svdag.h"

typedef struct validate_options {
    int json;
    svdag_read_options read_options; /* --max-memory */
} validate_options;

static const cli_option validate_rows[] = {
    CLI_OPTION_FORMAT(validate_options, json),
    CLI_OPTION_MAX_MEMORY(validate_options, read_options),
    {.name = "--progress",
     .kind = CLI_OPTION_FLAG,
     .parse = cli_option_parse_progress,
     .help = "elapsed time on stderr also when it is not a terminal"},
    {0},
};

static const cli_command_spec validate_spec = {
    .name = "validate",
    .arguments = "FILE...",
    .description = "Fully validates each FILE and lists every problem: the verdict\n"
                   "'FILE: valid' or 'FILE: invalid: <result> [RULE-ID] at byte N: <message>',\n"
                   "then one line per error, warning or remark.",
    .min_positionals = 1,
    .missing = "missing FILE",
};

/* The findings of one file, in the order the validator reported them. */
typedef struct validation {
    svdag_result result;
    svdag_validation_summary summary;
    svdag_issue *issues;
    size_t count, capacity;
    int out_of_memory;
} validation;

static int collect_issue(void *user, const svdag_issue *issue) {
    validation *v = user;
    if (v->count == v->capacity) {
        size_t capacity = v->capacity ? 2 * v->capacity : 16;
        svdag_issue *grown = realloc(v->issues, capacity * sizeof *grown);
        if (!grown) {
            v->out_of_memory = 1;
            return 1;
        }
        v->issues = grown;
        v->capacity = capacity;
    }
    v->issues[v->count++] = *issue;
    return 0;
}

static const svdag_issue *first_error(const validation *v) {
    for (size_t i = 0; i < v->count; ++i)
        if (v->issues[i].severity == SVDAG_SEVERITY_ERROR) return &v->issues[i];
    return NULL;
}

static void validate_file(const char *path, const svdag_read_options *options, validation *v) {
    memset(v, 0, sizeof *v);
    v->summary.struct_size = sizeof v->summary;
    v->result = svdag_validate_file(path, options, collect_issue, v, &v->summary);
}

/* " [RULE] at byte N" of an issue, as cli_print_rule_and_offset does for
 * an error. */
static void print_issue_location(const svdag_issue *issue) {
    if (issue->rule[0] != '\0') printf(" [%s]", issue->rule);
    if (issue->offset != UINT64_MAX) printf(" at byte %llu", (unsigned long long)issue->offset);
    if (issue->section != UINT32_MAX) printf(" (section %u)", (unsigned)issue->section);
}

static void print_text(const char *path, const validation *v) {
    const svdag_issue *first = first_error(v);
    if (v->result == SVDAG_ERR_IO && v->count <= 1) {
        svdag_error error;
        memset(&error, 0, sizeof error);
        error.result = v->result;
        error.offset = UINT64_MAX;
        if (first) memcpy(error.message, first->message, sizeof error.message);
        cli_error_result("validate", path, v->result, &error);
        return;
    }
    cli_text_escaped(stdout, path, strlen(path));
    if (v->result == SVDAG_OK) {
        fputs(": valid", stdout);
        if (v->summary.warning_count)
            printf(" (%u warning%s)", (unsigned)v->summary.warning_count,
                   v->summary.warning_count == 1 ? "" : "s");
    } else {
        printf(": invalid: %s", svdag_result_string(v->result));
        if (first) {
            print_issue_location(first);
            if (first->message[0] != '\0' &&
                strcmp(first->message, svdag_result_string(v->result)) != 0) {
                fputs(": ", stdout);
                cli_text_escaped(stdout, first->message, strlen(first->message));
            }
        }
    }
    fputc('\n', stdout);
    for (size_t i = 0; i < v->count; ++i) {
        const svdag_issue *issue = &v->issues[i];
        printf("  %s", svdag_severity_name(issue->severity));
        print_issue_location(issue);
        if (issue->severity == SVDAG_SEVERITY_ERROR)
            printf(": %s", svdag_result_string(issue->result));
        fputs(": ", stdout);
        cli_text_escaped(stdout, issue->message, strlen(issue->message));
        fputc('\n', stdout);
    }
    if (v->out_of_memory) fputs("  (out of memory: the list stops here)\n", stdout);
}

static void print_json_string_or_null(const char *text) {
    if (text && text[0] != '\0')
        cli_json_cstring(stdout, text);
    else
        fputs("null", stdout);
}

static void print_json_entry(const char *path, const validation *v, int first_file) {
    const svdag_issue *first = first_error(v);
    fputs(first_file ? "\n  {\"file\": " : ",\n  {\"file\": ", stdout);
    cli_json_cstring(stdout, path);
    printf(", \"valid\": %s, \"result\": ", v->result == SVDAG_OK ? "true" : "false");
    cli_json_cstring(stdout, svdag_result_string(v->result));
    printf(", \"result_code\": %d, \"rule\": ", (int)v->result);
    print_json_string_or_null(first ? first->rule : NULL);
    if (first && first->offset != UINT64_MAX)
        printf(", \"offset\": %llu", (unsigned long long)first->offset);
    else
        fputs(", \"offset\": null", stdout);
    fputs(", \"message\": ", stdout);
    print_json_string_or_null(first ? first->message : NULL);
    printf(", \"errors\": %u, \"warnings\": %u, \"infos\": %u, \"issues\": [",
           (unsigned)v->summary.error_count, (unsigned)v->summary.warning_count,
           (unsigned)v->summary.info_count);
    for (size_t i = 0; i < v->count; ++i) {
        const svdag_issue *issue = &v->issues[i];
        fputs(i ? ", {\"severity\": " : "{\"severity\": ", stdout);
        cli_json_cstring(stdout, svdag_severity_name(issue->severity));
        fputs(", \"result\": ", stdout);
        cli_json_cstring(stdout, svdag_result_string(issue->result));
        printf(", \"result_code\": %d, \"rule\": ", (int)issue->result);
        print_json_string_or_null(issue->rule);
        if (issue->offset != UINT64_MAX)
            printf(", \"offset\": %llu", (unsigned long long)issue->offset);
        else
            fputs(", \"offset\": null", stdout);
        if (issue->section != UINT32_MAX)
            printf(", \"section\": %u", (unsigned)issue->section);
        else
            fputs(", \"section\": null", stdout);
        fputs(", \"message\": ", stdout);
        cli_json_cstring(stdout, issue->message);
        fputc('}', stdout);
    }
    fputs("]}", stdout);
}

int cmd_validate(int argc, char **argv) {
    const char **paths;
    unsigned path_count = 0;
    int status = CLI_EXIT_OK;
    validate_options options = {.read_options = {.struct_size = sizeof options.read_options}};

    paths = calloc((size_t)argc, sizeof *paths);
    if (!paths) {
        cli_error("validate", NULL, "out of memory");
        return CLI_EXIT_RUNTIME;
    }
    /* Any number of files: the limit is the command line's. */
    cli_command_spec spec = validate_spec;
    spec.max_positionals = (unsigned)argc;
    const cli_option_group groups[] = {{validate_rows, &options, NULL}};
    status = cli_options_parse(&spec, groups, 1, argc, argv, paths, &path_count);
    if (status != 0) {
        free(paths);
        return status < 0 ? CLI_EXIT_OK : status;
    }
    int json = options.json;

    if (json) fputc('[', stdout);
    for (unsigned i = 0; i < path_count; ++i) {
        validation v;
        /* Full validation of a large file takes seconds: say it is busy
         * (terminal or --progress only), erased before the verdict. */
        cli_ticker *ticker = cli_ticker_start("svdag validate: validating", 0);
        validate_file(paths[i], &options.read_options, &v);
        cli_ticker_stop(ticker);
        if (json)
            print_json_entry(paths[i], &v, i == 0);
        else
            print_text(paths[i], &v);
        if (v.result != SVDAG_OK && status == CLI_EXIT_OK)
            status = cli_exit_code_for_result(v.result);
        free(v.issues);
    }
    if (json) fputs("\n]\n", stdout);
    free(paths);
    if (fflush(stdout) != 0 || ferror(stdout)) {
        cli_error("validate", NULL, "cannot write to standard output");
        return CLI_EXIT_IO;
    }
    return status;
}
