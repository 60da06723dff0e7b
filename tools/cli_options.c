/*
 * cli_options.c - the table-driven option parser (see cli_options.h).
 */
#include "cli_options.h"

#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>

#include "cli_common.h"
#include "cli_limits.h"

#define HELP_WIDTH 79
#define HELP_TEXT_COLUMN 21

void *cli_option_target(const cli_option *option, void *base) {
    return option->field && base ? (char *)base + option->field - 1 : NULL;
}

int cli_option_error(const char *command, const cli_option *option, const char *format, ...) {
    va_list args;
    fprintf(stderr, "svdag %s: %s ", command, option->name);
    va_start(args, format);
    vfprintf(stderr, format, args);
    va_end(args);
    fprintf(stderr, "\nRun 'svdag %s --help' for usage.\n", command);
    return -1;
}

/* ---- ranges and choices in words ------------------------------------ */

static int has_range(const cli_option *o) { return o->range || o->min != 0 || o->max != 0; }

/* The type's own range when the row gives none. */
static void numeric_range(const cli_option *o, double *min, double *max) {
    *min = o->min;
    *max = o->max;
    if (o->min != 0 || o->max != 0) return;
    switch (o->kind) {
    case CLI_OPTION_INT:
        *min = INT_MIN;
        *max = INT_MAX;
        break;
    case CLI_OPTION_UINT: *max = UINT32_MAX; break;
    case CLI_OPTION_U64: *max = 18446744073709551615.0; break;
    default:
        *min = -HUGE_VAL;
        *max = HUGE_VAL;
        break;
    }
}

/* "in 1..256", "above 0 and at most 1e+06", or the row's own words. */
static void range_phrase(const cli_option *o, char *out, size_t size) {
    double min, max;
    if (o->range) {
        snprintf(out, size, "%s", o->range);
        return;
    }
    numeric_range(o, &min, &max);
    unsigned exclusive = o->flags & (CLI_OPTION_MIN_EXCLUSIVE | CLI_OPTION_MAX_EXCLUSIVE);
    if (exclusive == (CLI_OPTION_MIN_EXCLUSIVE | CLI_OPTION_MAX_EXCLUSIVE))
        snprintf(out, size, "between %.10g and %.10g", min, max);
    else if (exclusive == CLI_OPTION_MIN_EXCLUSIVE)
        snprintf(out, size, "above %.10g and at most %.10g", min, max);
    else if (exclusive == CLI_OPTION_MAX_EXCLUSIVE)
        snprintf(out, size, "at least %.10g and below %.10g", min, max);
    else
        snprintf(out, size, "in %.10g..%.10g", min, max);
}

/* "a, b or c" */
static void choices_phrase(const cli_option *o, char *out, size_t size) {
    size_t used = 0;
    out[0] = '\0';
    for (size_t i = 0; o->choices[i] && used < size; ++i) {
        const char *separator = i == 0 ? "" : o->choices[i + 1] ? ", " : " or ";
        int n = snprintf(out + used, size - used, "%s%s", separator, o->choices[i]);
        if (n < 0) break;
        used += (size_t)n;
    }
}

/* ---- converting one value ------------------------------------------- */

static int number_error(const char *command, const cli_option *o, const char *value) {
    char range[128];
    range_phrase(o, range, sizeof range);
    return cli_option_error(command, o, "must be %s%s%s, got '%s'", range, o->unit ? " " : "",
                            o->unit ? o->unit : "", value);
}

static int in_range(const cli_option *o, double v) {
    double min, max;
    numeric_range(o, &min, &max);
    if ((o->flags & CLI_OPTION_MIN_EXCLUSIVE) ? !(v > min) : !(v >= min)) return 0;
    if ((o->flags & CLI_OPTION_MAX_EXCLUSIVE) ? !(v < max) : !(v <= max)) return 0;
    return 1;
}

/* Whole numbers are parsed exactly (a uint64_t does not fit a double). */
static int parse_integer(const char *command, const cli_option *o, const char *value,
                         void *target) {
    int negative = value[0] == '-' && o->kind == CLI_OPTION_INT;
    const char *digits = negative ? value + 1 : value;
    if (!cli_is_decimal(digits))
        return cli_option_error(command, o, "expects a number, got '%s'", value);
    errno = 0;
    unsigned long long magnitude = strtoull(digits, NULL, 10);
    if (errno == ERANGE) return number_error(command, o, value);
    if (o->kind == CLI_OPTION_U64) {
        if ((o->min != 0 || o->max != 0) && !in_range(o, (double)magnitude))
            return number_error(command, o, value);
        if (target) *(uint64_t *)target = magnitude;
        return 0;
    }
    if (magnitude > (unsigned long long)UINT32_MAX + 1) return number_error(command, o, value);
    double v = negative ? -(double)magnitude : (double)magnitude;
    if (!in_range(o, v)) return number_error(command, o, value);
    if (!target) return 0;
    if (o->kind == CLI_OPTION_INT)
        *(int *)target = (int)v;
    else
        *(uint32_t *)target = (uint32_t)v;
    return 0;
}

static int parse_real(const char *command, const cli_option *o, const char *value, void *target) {
    char *end;
    errno = 0;
    double v = strtod(value, &end);
    /* strtod alone would also take "inf", "nan" and hex. */
    if (!*value || *end || errno || !isfinite(v) || strpbrk(value, "xXnN"))
        return cli_option_error(command, o, "expects a number, got '%s'", value);
    if (!in_range(o, v)) return number_error(command, o, value);
    if (!target) return 0;
    if (o->kind == CLI_OPTION_FLOAT)
        *(float *)target = (float)v;
    else
        *(double *)target = v;
    return 0;
}

static int parse_choice(const char *command, const cli_option *o, const char *value, void *target) {
    for (size_t i = 0; o->choices[i]; ++i) {
        if (strcmp(value, o->choices[i]) != 0) continue;
        if (target) *(int *)target = o->choice_values ? o->choice_values[i] : (int)i;
        return 0;
    }
    char names[256];
    choices_phrase(o, names, sizeof names);
    return cli_option_error(command, o, "must be %s, got '%s'", names, value);
}

/* Stores the value (NULL for a flag or an absent optional value) and runs
 * the row's parser. */
static int apply_option(const char *command, const cli_option *o, const char *value, void *base) {
    void *target = cli_option_target(o, base);
    int status = 0;
    switch (o->kind) {
    case CLI_OPTION_FLAG:
        if (target) *(int *)target = o->value ? o->value : 1;
        break;
    case CLI_OPTION_INT:
    case CLI_OPTION_UINT:
    case CLI_OPTION_U64:
        if (value)
            status = parse_integer(command, o, value, target);
        else if (target && o->kind == CLI_OPTION_INT)
            *(int *)target = o->value;
        else if (target && o->kind == CLI_OPTION_UINT)
            *(uint32_t *)target = (uint32_t)o->value;
        break;
    case CLI_OPTION_DOUBLE:
    case CLI_OPTION_FLOAT: status = parse_real(command, o, value, target); break;
    case CLI_OPTION_STRING:
        if (target) *(const char **)target = value;
        break;
    case CLI_OPTION_ENUM: status = parse_choice(command, o, value, target); break;
    case CLI_OPTION_SIZE: {
        uint64_t bytes;
        status = cli_parse_size(command, o->name, value, &bytes);
        if (status == 0 && target) *(uint64_t *)target = bytes;
        break;
    }
    case CLI_OPTION_CUSTOM: break;
    }
    if (status == 0 && o->parse) status = o->parse(command, o, value, base);
    if (status == 0 && o->seen && base) *(int *)((char *)base + o->seen - 1) = 1;
    return status;
}

/* ---- the argument loop ---------------------------------------------- */

typedef struct found_option {
    const cli_option *option;
    void *base;
    const char *inline_value; /* after '=' */
} found_option;

static int find_option(const cli_option_group *groups, size_t group_count, const char *arg,
                       found_option *found) {
    size_t length = strcspn(arg, "=");
    for (size_t g = 0; g < group_count; ++g)
        for (const cli_option *o = groups[g].options; o->name; ++o) {
            int long_match = strncmp(arg, o->name, length) == 0 && o->name[length] == '\0';
            int short_match =
                o->short_name && arg[0] == '-' && arg[1] == o->short_name && arg[2] == '\0';
            if (!long_match && !short_match) continue;
            found->option = o;
            found->base = groups[g].base;
            found->inline_value = long_match && arg[length] == '=' ? arg + length + 1 : NULL;
            return 1;
        }
    return 0;
}

/* The value of the option at argv[*index], advancing *index past it.
 * Returns 0 (value NULL when the option has none) or -1 after an error. */
static int option_value(const char *command, const found_option *found, int argc, char **argv,
                        int *index, const char **value) {
    const cli_option *o = found->option;
    *value = found->inline_value;
    if (o->kind == CLI_OPTION_FLAG) {
        if (*value) return cli_option_error(command, o, "takes no value, got '%s'", *value);
        return 0;
    }
    if (*value) return 0;
    if (o->flags & CLI_OPTION_OPTIONAL) {
        if (*index + 1 < argc && cli_is_decimal(argv[*index + 1])) *value = argv[++*index];
        return 0;
    }
    if (*index + 1 >= argc) {
        cli_usage_error(command, "%s needs a value", o->name);
        return -1;
    }
    *value = argv[++*index];
    return 0;
}

static int check_required(const cli_command_spec *spec, const cli_option_group *groups,
                          size_t group_count, const unsigned char *given) {
    size_t k = 0;
    for (size_t g = 0; g < group_count; ++g)
        for (const cli_option *o = groups[g].options; o->name; ++o, ++k)
            if ((o->flags & CLI_OPTION_REQUIRED) && !given[k])
                return cli_usage_error(spec->name, "needs %s%s%s", o->name, o->metavar ? " " : "",
                                       o->metavar ? o->metavar : "");
    return 0;
}

/* Index of a row among all groups' rows, for the record of those given. */
static size_t row_index(const cli_option_group *groups, size_t group_count, const cli_option *row) {
    size_t k = 0;
    for (size_t g = 0; g < group_count; ++g)
        for (const cli_option *o = groups[g].options; o->name; ++o, ++k)
            if (o == row) return k;
    return 0;
}

int cli_options_parse(const cli_command_spec *spec, const cli_option_group *groups,
                      size_t group_count, int argc, char **argv, const char **positionals,
                      unsigned *out_count) {
    unsigned count = 0;
    int options_done = 0;
    unsigned char given[256] = {0};
    for (unsigned p = 0; p < spec->max_positionals; ++p) positionals[p] = NULL;
    for (int i = 1; i < argc; ++i) {
        const char *arg = argv[i], *value;
        found_option found;
        if (options_done || !cli_is_option(arg)) {
            if (count == spec->max_positionals)
                return cli_usage_error(spec->name, "unexpected argument '%s'", arg);
            positionals[count++] = arg;
        } else if (strcmp(arg, "--") == 0) {
            options_done = 1;
        } else if (strcmp(arg, "--help") == 0 || strcmp(arg, "-h") == 0) {
            cli_options_print_help(spec, groups, group_count, stdout);
            return -1;
        } else if (!find_option(groups, group_count, arg, &found)) {
            return cli_usage_error(spec->name, "unknown option '%s'", arg);
        } else {
            if (option_value(spec->name, &found, argc, argv, &i, &value) != 0 ||
                apply_option(spec->name, found.option, value, found.base) != 0)
                return CLI_EXIT_USAGE;
            size_t k = row_index(groups, group_count, found.option);
            if (k < sizeof given) given[k] = 1;
        }
    }
    if (check_required(spec, groups, group_count, given) != 0) return CLI_EXIT_USAGE;
    if (count < spec->min_positionals)
        return cli_usage_error(spec->name, "%s", spec->missing ? spec->missing : "needs arguments");
    if (out_count) *out_count = count;
    return 0;
}

/* ---- --help --------------------------------------------------------- */

/* Writes words, breaking lines before HELP_WIDTH and indenting the
 * following ones to indent; '\n' in text breaks too. *column is where the
 * cursor is. */
static void write_wrapped(FILE *out, const char *text, size_t indent, size_t *column) {
    while (*text) {
        if (*text == '\n') {
            fprintf(out, "\n%*s", (int)indent, "");
            *column = indent;
            ++text;
            continue;
        }
        if (*text == ' ') {
            ++text;
            continue;
        }
        size_t word = strcspn(text, " \n");
        int first = *column == indent;
        if (!first && *column + 1 + word > HELP_WIDTH) {
            fprintf(out, "\n%*s", (int)indent, "");
            *column = indent;
            first = 1;
        }
        if (!first) {
            fputc(' ', out);
            ++*column;
        }
        fwrite(text, 1, word, out);
        *column += word;
        text += word;
    }
}

/* " METAVAR", " [METAVAR]" or " a|b|c"; the synopsis spells out the
 * choices of an ENUM row (the bash completion offers them from there), an
 * option line its metavar. */
static void metavar_text(const cli_option *o, int in_synopsis, char *out, size_t size) {
    if (o->kind == CLI_OPTION_FLAG)
        out[0] = '\0';
    else if (o->metavar && !(in_synopsis && o->choices))
        snprintf(out, size, (o->flags & CLI_OPTION_OPTIONAL) ? " [%s]" : " %s", o->metavar);
    else if (o->choices) {
        size_t used = 0;
        for (size_t i = 0; o->choices[i] && used < size; ++i) {
            int n = snprintf(out + used, size - used, "%s%s", i ? "|" : " ", o->choices[i]);
            if (n < 0) break;
            used += (size_t)n;
        }
    } else
        snprintf(out, size, " VALUE");
}

static void print_synopsis(const cli_command_spec *spec, const cli_option_group *groups,
                           size_t group_count, FILE *out) {
    char head[128], item[256], meta[200];
    int n = snprintf(head, sizeof head, "usage: svdag %s ", spec->name);
    size_t indent = n > 0 && (size_t)n < 40 ? (size_t)n : 8, column = indent;
    fputs(head, out);
    if (spec->arguments) write_wrapped(out, spec->arguments, indent, &column);
    for (size_t g = 0; g < group_count; ++g)
        for (const cli_option *o = groups[g].options; o->name; ++o) {
            if (o->flags & CLI_OPTION_ALIAS) continue;
            metavar_text(o, 1, meta, sizeof meta);
            snprintf(item, sizeof item, (o->flags & CLI_OPTION_REQUIRED) ? "%s%s" : "[%s%s]",
                     o->name, meta);
            /* An item is one word: it never breaks inside. */
            size_t length = strlen(item);
            if (column > indent && column + 1 + length > HELP_WIDTH) {
                fprintf(out, "\n%*s", (int)indent, "");
                column = indent;
            }
            fprintf(out, column > indent ? " %s" : "%s", item);
            column += length + (column > indent);
        }
    fputc('\n', out);
}

static void print_option(const cli_option *o, FILE *out) {
    char left[256], meta[200], range[160], text[1024];
    metavar_text(o, 0, meta, sizeof meta);
    snprintf(left, sizeof left, "  %s%s%s%c", o->name, meta, o->short_name ? ", -" : "",
             o->short_name ? o->short_name : '\0');
    size_t column = strlen(left);
    fputs(left, out);
    if (column < HELP_TEXT_COLUMN) {
        fprintf(out, "%*s", (int)(HELP_TEXT_COLUMN - column), "");
        column = HELP_TEXT_COLUMN;
    } else {
        fputc(' ', out);
        ++column;
    }
    size_t used = (size_t)snprintf(text, sizeof text, "%s", o->help ? o->help : "");
    int numeric = o->kind == CLI_OPTION_INT || o->kind == CLI_OPTION_UINT ||
                  o->kind == CLI_OPTION_U64 || o->kind == CLI_OPTION_DOUBLE ||
                  o->kind == CLI_OPTION_FLOAT;
    if (numeric && has_range(o) && !(o->flags & CLI_OPTION_NO_RANGE) && used < sizeof text) {
        range_phrase(o, range, sizeof range);
        const char *words = strncmp(range, "in ", 3) == 0 ? range + 3 : range;
        used += (size_t)snprintf(text + used, sizeof text - used, ", %s%s%s", words,
                                 o->unit ? " " : "", o->unit ? o->unit : "");
    }
    if (o->default_text && used < sizeof text)
        snprintf(text + used, sizeof text - used,
                 o->default_text[0] >= '0' && o->default_text[0] <= '9' ? " (default %s)"
                                                                        : " (default: %s)",
                 o->default_text);
    /* Continuation lines line up with the text column. */
    size_t indent = HELP_TEXT_COLUMN;
    write_wrapped(out, text, indent, &column);
    fputc('\n', out);
}

void cli_options_print_help(const cli_command_spec *spec, const cli_option_group *groups,
                            size_t group_count, FILE *out) {
    print_synopsis(spec, groups, group_count, out);
    if (spec->description) fprintf(out, "%s\n", spec->description);
    fputs("\noptions:\n", out);
    for (size_t g = 0; g < group_count; ++g) {
        if (groups[g].title) fprintf(out, "%s:\n", groups[g].title);
        for (const cli_option *o = groups[g].options; o->name; ++o) print_option(o, out);
    }
    if (spec->notes) fprintf(out, "\n%s\n", spec->notes);
}

/* ---- the shared rows ------------------------------------------------ */

const char *const cli_counter_names[] = {"per-node", "per-pointer", "none", NULL};
const int cli_counter_values[] = {SVDAG_COUNTERS_PER_NODE, SVDAG_COUNTERS_PER_POINTER,
                                  SVDAG_COUNTERS_NONE};

int cli_option_parse_progress(const char *command, const cli_option *option, const char *value,
                              void *base) {
    (void)command;
    (void)option;
    (void)value;
    (void)base;
    cli_progress_force();
    return 0;
}

int cli_option_parse_format(const char *command, const cli_option *option, const char *value,
                            void *base) {
    int *json = cli_option_target(option, base);
    if (strcmp(value, "json") != 0 && strcmp(value, "text") != 0)
        return cli_option_error(command, option, "must be text or json, got '%s'", value);
    if (json) *json = value[0] == 'j';
    return 0;
}

int cli_option_parse_max_memory(const char *command, const cli_option *option, const char *value,
                                void *base) {
    svdag_read_options *read = cli_option_target(option, base);
    uint64_t bytes = 0;
    if (cli_parse_size(command, option->name, value, &bytes) != 0) return -1;
    if (read) {
        read->max_total_memory = bytes;
        read->max_expansion = UINT32_MAX;
    }
    return 0;
}
