/*
 * cli_options.h - the table-driven option parser of the svdag commands.
 *
 * A command describes its options once, in a table of cli_option rows
 * (name, kind, range, unit, help text and the field that receives the
 * value), and gets from that one table:
 *   - parsing, with one error vocabulary for every command: "unknown
 *     option '--x'", "--x needs a value", "--x must be in 1..256, got
 *     '300'", "--x must be a, b or c, got 'd'";
 *   - its `--help` text (usage synopsis and option list), so the help and
 *     the parser cannot disagree; `svdag help C`, the bash completion and
 *     the man pages are all read from that text.
 *
 * Options may appear before, between or after positional arguments; "--"
 * ends options; "-" alone is a positional (standard input or output).
 * `--name VALUE` and `--name=VALUE` are the same.
 *
 * Tables are static: a row names its field by offset (CLI_FIELD) in the
 * struct the group's base points to, so one table serves every call, and
 * a group of options shared by several commands (the camera of the
 * renderers, the common file options) is one table with its own base.
 */
#ifndef SVDAG_CLI_OPTIONS_H
#define SVDAG_CLI_OPTIONS_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include "cli_common.h"

typedef enum cli_option_kind {
    CLI_OPTION_FLAG,   /* int: set to the row's value (1 when 0); takes no value */
    CLI_OPTION_INT,    /* int in [min, max] */
    CLI_OPTION_UINT,   /* uint32_t in [min, max] */
    CLI_OPTION_U64,    /* uint64_t, any decimal count that fits, or [min, max] */
    CLI_OPTION_DOUBLE, /* double in [min, max] (see the EXCLUSIVE flags) */
    CLI_OPTION_FLOAT,  /* float in [min, max] */
    CLI_OPTION_STRING, /* const char *: the argument itself */
    CLI_OPTION_ENUM,   /* int: choice_values[i] (or i) for the i-th name of choices */
    CLI_OPTION_SIZE,   /* uint64_t: bytes, "512M", "1.5G" or none (cli_parse_size) */
    CLI_OPTION_CUSTOM  /* only the row's parse function */
} cli_option_kind;

/* Row flags. */
#define CLI_OPTION_MIN_EXCLUSIVE 0x1u /* the value must be above min */
#define CLI_OPTION_MAX_EXCLUSIVE 0x2u /* the value must be below max */
#define CLI_OPTION_OPTIONAL 0x4u      /* `--zstd [LEVEL]`: only a following number is its value */
#define CLI_OPTION_REQUIRED 0x8u      /* must be given; shown without brackets */
#define CLI_OPTION_ALIAS 0x10u        /* accepted and listed, left out of the synopsis */
#define CLI_OPTION_NO_RANGE 0x20u     /* the help text states the range itself */

/* Where a value goes: the offset of member in type, plus one so that 0
 * means "nowhere". */
#define CLI_FIELD(type, member) (offsetof(type, member) + 1)

typedef struct cli_option cli_option;

/* A row's own conversion, called after (or, for CUSTOM rows, instead of)
 * the kind's: value is NULL for flags and for an absent optional value.
 * Returns 0, or -1 after printing a usage error (cli_option_error). */
typedef int (*cli_option_parser)(const char *command, const cli_option *option, const char *value,
                                 void *base);

struct cli_option {
    const char *name; /* "--size" */
    char short_name;  /* 'q' for -q, or 0 */
    cli_option_kind kind;
    size_t field;             /* CLI_FIELD of the value, 0 for none */
    size_t seen;              /* CLI_FIELD of an int set to 1 when the option is given, 0 none */
    const char *metavar;      /* "WxH"; ENUM rows default to the choices joined by '|' */
    const char *help;         /* what it does; '\n' starts a new line in --help */
    const char *unit;         /* after the range in --help: "pixels", "degrees" */
    const char *default_text; /* "(default X)" in --help; NULL: none said */
    double min, max;          /* numeric kinds; min == max == 0: the type's range */
    unsigned flags;
    const char *range;          /* the range in words ("above 0"), instead of "in MIN..MAX" */
    const char *const *choices; /* ENUM: NULL-terminated names */
    const int *choice_values;   /* ENUM: what each name stores; NULL: its index */
    int value;                  /* FLAG: what it stores (0: 1); OPTIONAL: the value when absent */
    cli_option_parser parse;
};

/* A table (ended by a row whose name is NULL) and the struct its fields
 * live in. title, when set, heads the group in --help. */
typedef struct cli_option_group {
    const cli_option *options;
    void *base;
    const char *title;
} cli_option_group;

/* What --help says besides the options, and the positional arguments. */
typedef struct cli_command_spec {
    const char *name;        /* "render", "gpu render" */
    const char *arguments;   /* synopsis of the positionals: "INPUT.svdag OUTPUT.png" */
    const char *description; /* after the synopsis; '\n' separated lines */
    const char *notes;       /* after the options, or NULL */
    unsigned min_positionals, max_positionals;
    const char *missing; /* message when fewer positionals: "needs INPUT and OUTPUT" */
} cli_command_spec;

/* Parses argv[1..argc-1] (argv[0] is the command name). The positionals
 * go to positionals[0..max_positionals-1] (NULL when absent) and their
 * count to *out_count (may be NULL). Returns 0 to run, -1 after printing
 * --help on stdout (the command exits 0), or CLI_EXIT_USAGE after a usage
 * error on stderr. */
int cli_options_parse(const cli_command_spec *spec, const cli_option_group *groups,
                      size_t group_count, int argc, char **argv, const char **positionals,
                      unsigned *out_count);

/* The --help text of a command. */
void cli_options_print_help(const cli_command_spec *spec, const cli_option_group *groups,
                            size_t group_count, FILE *out);

/* "svdag C: --x must be ..., got 'v'" and the help hint; returns -1. For
 * row parsers, so that their messages read like the table's. */
int cli_option_error(const char *command, const cli_option *option, const char *format, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;

/* The field a row names in base, or NULL when it names none. */
void *cli_option_target(const cli_option *option, void *base);

/* Row parsers behind the shared rows below. */
int cli_option_parse_progress(const char *command, const cli_option *option, const char *value,
                              void *base);
int cli_option_parse_format(const char *command, const cli_option *option, const char *value,
                            void *base);
int cli_option_parse_max_memory(const char *command, const cli_option *option, const char *value,
                                void *base);

/* Rows that several commands share, with one spelling and one help text.
 * type and member name the field: an int for QUIET and FORMAT (1 for
 * json), an svdag_read_options for MAX_MEMORY, the level (an int) and an
 * int set when given for ZSTD. */
#define CLI_OPTION_QUIET(type, member, text)                                                       \
    {                                                                                              \
        .name = "--quiet", .short_name = 'q', .kind = CLI_OPTION_FLAG,                             \
        .field = CLI_FIELD(type, member), .help = text                                             \
    }
#define CLI_OPTION_FORMAT(type, member)                                                            \
    {                                                                                              \
        .name = "--format", .kind = CLI_OPTION_CUSTOM, .field = CLI_FIELD(type, member),           \
        .metavar = "text|json",                                                                    \
        .help = "the result as text (default) or as one JSON document on stdout (JSON.md)",        \
        .parse = cli_option_parse_format                                                           \
    }
#define CLI_OPTION_PROGRESS                                                                        \
    {                                                                                              \
        .name = "--progress", .kind = CLI_OPTION_FLAG,                                             \
        .help = "progress on stderr also when it is not a terminal",                               \
        .parse = cli_option_parse_progress                                                         \
    }
#define CLI_OPTION_ZSTD(type, level_member, seen_member)                                           \
    {                                                                                              \
        .name = "--zstd", .kind = CLI_OPTION_INT, .field = CLI_FIELD(type, level_member),          \
        .seen = CLI_FIELD(type, seen_member), .metavar = "LEVEL", .flags = CLI_OPTION_OPTIONAL,    \
        .min = 1, .max = 22, .value = CLI_ZSTD_DEFAULT_LEVEL,                                      \
        .help = "compress the sections with zstd at LEVEL",                                        \
        .default_text = "3, fast; 19 for archives: smaller, about ten times slower"                \
    }
#define CLI_OPTION_MAX_MEMORY(type, member)                                                        \
    {                                                                                              \
        .name = "--max-memory", .kind = CLI_OPTION_CUSTOM, .field = CLI_FIELD(type, member),       \
        .metavar = "SIZE",                                                                         \
        .help = "decoded bytes an input file may make the reader hold: a size with K, M, G or T "  \
                "(powers of 1024), or none",                                                       \
        .default_text = "1024 x the file size, 64 MiB to 64 GiB",                                  \
        .parse = cli_option_parse_max_memory                                                       \
    }

/* Rows several commands share, spelled once: the same name, metavar,
 * choices and range everywhere; text says what the option does for the
 * command at hand (and maximum/default_text the thread limits it has). */
#define CLI_OPTION_THREADS(type, member, maximum, text, default_value)                             \
    {                                                                                              \
        .name = "--threads", .kind = CLI_OPTION_UINT, .field = CLI_FIELD(type, member),            \
        .metavar = "N", .min = 1, .max = maximum, .help = text, .default_text = default_value      \
    }

/* The per-node counter modes of the commands that build a file (build,
 * voxelize, convert), stored through an int field. */
extern const char *const cli_counter_names[];
extern const int cli_counter_values[];
_Static_assert(sizeof(svdag_counter_mode) == sizeof(int), "stored through an int field");
_Static_assert(sizeof(svdag_attribute_mode) == sizeof(int), "stored through an int field");
#define CLI_OPTION_COUNTERS(type, member, text)                                                    \
    {                                                                                              \
        .name = "--counters", .kind = CLI_OPTION_ENUM, .field = CLI_FIELD(type, member),           \
        .metavar = "MODE", .choices = cli_counter_names, .choice_values = cli_counter_values,      \
        .help = text, .default_text = "per-node"                                                   \
    }
#define CLI_OPTION_LOD(type, member, text)                                                         \
    {                                                                                              \
        .name = "--lod", .kind = CLI_OPTION_FLAG, .field = CLI_FIELD(type, member),                \
        .value = SVDAG_ATTRIBUTES_LOD, .help = text                                                \
    }
#define CLI_OPTION_TRANSPORT(type, member, text)                                                   \
    {                                                                                              \
        .name = "--transport", .kind = CLI_OPTION_FLAG, .field = CLI_FIELD(type, member),          \
        .help = text                                                                               \
    }

#endif /* SVDAG_CLI_OPTIONS_H */
