/*
 * cli_common.c - shared helpers of the svdag tool (see cli_common.h).
 */
#include "cli_common.h"

#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

int cli_exit_code_for_result(svdag_result result) {
    switch (result) {
    case SVDAG_OK: return CLI_EXIT_OK;
    case SVDAG_ERR_IO: return CLI_EXIT_IO;
    case SVDAG_ERR_NOT_SVDAG:
    case SVDAG_ERR_TRANSFER_DAMAGE:
    case SVDAG_ERR_TRUNCATED:
    case SVDAG_ERR_CHECKSUM:
    case SVDAG_ERR_OUT_OF_BOUNDS:
    case SVDAG_ERR_LIMIT_EXCEEDED:
    case SVDAG_ERR_MALFORMED:
    case SVDAG_ERR_BAD_POINTER:
    case SVDAG_ERR_EMPTY_NODE:
    case SVDAG_ERR_COUNTER_MISMATCH:
    case SVDAG_ERR_CODEC:
    case SVDAG_ERR_METADATA: return CLI_EXIT_INVALID;
    /* An unknown required section is a feature this reader lacks, not
     * proof that the file is broken: a newer reader may accept it. */
    case SVDAG_ERR_UNSUPPORTED_VERSION:
    case SVDAG_ERR_UNSUPPORTED_FEATURE:
    case SVDAG_ERR_UNKNOWN_REQUIRED_SECTION:
    case SVDAG_ERR_UNSUPPORTED_CODEC: return CLI_EXIT_UNSUPPORTED;
    default: return CLI_EXIT_RUNTIME;
    }
}

static void print_prefix(const char *command, const char *file) {
    fprintf(stderr, "svdag %s: ", command);
    if (file) fprintf(stderr, "%s: ", file);
}

void cli_error(const char *command, const char *file, const char *format, ...) {
    va_list args;
    print_prefix(command, file);
    va_start(args, format);
    vfprintf(stderr, format, args);
    va_end(args);
    fputc('\n', stderr);
}

void cli_print_rule_and_offset(FILE *out, const svdag_error *error) {
    if (!error) return;
    if (error->rule[0] != '\0') fprintf(out, " [%.*s]", (int)sizeof error->rule, error->rule);
    if (error->offset != UINT64_MAX)
        fprintf(out, " at byte %llu", (unsigned long long)error->offset);
}

void cli_error_result(const char *command, const char *file, svdag_result result,
                      const svdag_error *error) {
    print_prefix(command, file);
    fputs(svdag_result_string(result), stderr);
    /* The library leaves the error untouched on some paths; only trust it
     * when it describes this very failure. */
    if (error && error->result == result) {
        /* Some messages only repeat the result string. */
        if (error->message[0] != '\0' &&
            strncmp(error->message, svdag_result_string(result), sizeof error->message) != 0)
            fprintf(stderr, ": %.*s", (int)sizeof error->message, error->message);
        cli_print_rule_and_offset(stderr, error);
    }
    fputc('\n', stderr);
}

/* Length of the valid UTF-8 sequence at s (1..4), or 0 when invalid. */
static size_t utf8_sequence_length(const unsigned char *s, size_t available) {
    unsigned char c = s[0];
    size_t length;
    uint32_t code;
    if (c < 0x80) return 1;
    if (c >= 0xC2 && c <= 0xDF) {
        length = 2;
        code = c & 0x1Fu;
    } else if (c >= 0xE0 && c <= 0xEF) {
        length = 3;
        code = c & 0x0Fu;
    } else if (c >= 0xF0 && c <= 0xF4) {
        length = 4;
        code = c & 0x07u;
    } else {
        return 0;
    }
    if (available < length) return 0;
    for (size_t i = 1; i < length; ++i) {
        if ((s[i] & 0xC0u) != 0x80u) return 0;
        code = (code << 6) | (s[i] & 0x3Fu);
    }
    /* Overlong forms, surrogates and values above U+10FFFF are not UTF-8. */
    if ((length == 3 && code < 0x800) || (length == 4 && code < 0x10000) ||
        (code >= 0xD800 && code <= 0xDFFF) || code > 0x10FFFF)
        return 0;
    return length;
}

void cli_json_string(FILE *out, const char *bytes, size_t length) {
    const unsigned char *s = (const unsigned char *)bytes;
    size_t i = 0;
    fputc('"', out);
    while (i < length) {
        unsigned char c = s[i];
        size_t n;
        switch (c) {
        case '"':
            fputs("\\\"", out);
            ++i;
            continue;
        case '\\':
            fputs("\\\\", out);
            ++i;
            continue;
        case '\n':
            fputs("\\n", out);
            ++i;
            continue;
        case '\r':
            fputs("\\r", out);
            ++i;
            continue;
        case '\t':
            fputs("\\t", out);
            ++i;
            continue;
        default: break;
        }
        if (c < 0x20 || c == 0x7F) {
            fprintf(out, "\\u%04x", (unsigned)c);
            ++i;
            continue;
        }
        n = utf8_sequence_length(s + i, length - i);
        if (n == 0) {
            fputs("\\ufffd", out);
            ++i;
            continue;
        }
        fwrite(s + i, 1, n, out);
        i += n;
    }
    fputc('"', out);
}

void cli_json_cstring(FILE *out, const char *text) {
    cli_json_string(out, text ? text : "", text ? strlen(text) : 0);
}

void cli_text_escaped(FILE *out, const char *bytes, size_t length) {
    const unsigned char *s = (const unsigned char *)bytes;
    size_t i = 0;
    while (i < length) {
        size_t n = utf8_sequence_length(s + i, length - i);
        if (n == 0 || s[i] < 0x20 || s[i] == 0x7F || s[i] == '\\') {
            fprintf(out, "\\x%02x", (unsigned)s[i]);
            ++i;
            continue;
        }
        fwrite(s + i, 1, n, out);
        i += n;
    }
}

int cli_is_option(const char *arg) { return arg[0] == '-' && arg[1] != '\0'; }

int cli_is_decimal(const char *text) {
    if (*text == '\0') return 0;
    for (; *text; ++text)
        if (*text < '0' || *text > '9') return 0;
    return 1;
}

int cli_usage_error(const char *command, const char *format, ...) {
    va_list args;
    fprintf(stderr, "svdag %s: ", command);
    va_start(args, format);
    vfprintf(stderr, format, args);
    va_end(args);
    fprintf(stderr, "\nRun 'svdag %s --help' for usage.\n", command);
    return CLI_EXIT_USAGE;
}

const char *cli_basename(const char *path) {
    const char *slash = strrchr(path, '/');
    return slash ? slash + 1 : path;
}

void cli_extension(const char *path, char *out, size_t out_size) {
    const char *base = cli_basename(path);
    const char *dot = strrchr(base, '.');
    size_t i = 0;
    if (out_size == 0) return;
    if (dot && dot != base) {
        for (const char *p = dot + 1; *p && i + 1 < out_size; ++p, ++i) {
            char c = *p;
            out[i] = (c >= 'A' && c <= 'Z') ? (char)(c - 'A' + 'a') : c;
        }
    }
    out[i] = '\0';
}

double cli_now_seconds(void) {
    struct timespec now;
    clock_gettime(CLOCK_MONOTONIC, &now);
    return (double)now.tv_sec + (double)now.tv_nsec * 1e-9;
}

int cli_file_up_axis(const svdag_reader *reader) {
    const char *value = NULL;
    size_t length = 0;
    if (svdag_reader_metadata_get(reader, "svdag.up_axis", &value, &length) != SVDAG_OK ||
        length != 1)
        return 0;
    return value[0] == 'y' ? 1 : value[0] == 'z' ? 2 : 0;
}

static int progress_forced;

void cli_progress_force(void) { progress_forced = 1; }

void cli_progress_begin(cli_progress *progress, const char *label, uint64_t total, int quiet) {
    progress->enabled = !quiet && (progress_forced || isatty(STDERR_FILENO));
    progress->label = label;
    progress->total = total;
    progress->last_draw = 0.0;
}

void cli_progress_update(cli_progress *progress, uint64_t done) {
    double now;
    if (!progress->enabled) return;
    now = cli_now_seconds();
    if (now - progress->last_draw < 0.2) return;
    progress->last_draw = now;
    if (progress->total > 0)
        fprintf(stderr, "\r%s %3.0f%%", progress->label,
                100.0 * (double)done / (double)progress->total);
    else
        fprintf(stderr, "\r%s %llu", progress->label, (unsigned long long)done);
    fflush(stderr);
}

void cli_progress_end(cli_progress *progress) {
    if (!progress->enabled || progress->last_draw == 0.0) return;
    /* Erase the line so the summary that follows starts clean. */
    fprintf(stderr, "\r\033[K");
    fflush(stderr);
}

const char *cli_counter_mode_name(uint32_t mode) {
    switch (mode) {
    case SVDAG_COUNTERS_NONE: return "none";
    case SVDAG_COUNTERS_PER_NODE: return "per-node";
    case SVDAG_COUNTERS_PER_POINTER: return "per-pointer";
    default: return "unknown";
    }
}

const char *cli_attribute_mode_name(uint32_t mode) {
    switch (mode) {
    case SVDAG_ATTRIBUTES_LEAF: return "leaf";
    case SVDAG_ATTRIBUTES_LOD: return "lod";
    default: return "unknown";
    }
}

const char *cli_channel_type_name(uint32_t type) {
    switch (type) {
    case SVDAG_CHANNEL_U8: return "u8";
    case SVDAG_CHANNEL_U16: return "u16";
    case SVDAG_CHANNEL_F32: return "f32";
    default: return "unknown";
    }
}

const char *cli_semantic_name(uint32_t semantic) {
    switch (semantic) {
    case SVDAG_SEMANTIC_GENERIC: return "generic";
    case SVDAG_SEMANTIC_COLOR_SRGB: return "color-srgb";
    case SVDAG_SEMANTIC_COLOR_LINEAR: return "color-linear";
    case SVDAG_SEMANTIC_NORMAL: return "normal";
    case SVDAG_SEMANTIC_SCALAR: return "scalar";
    default: return "unknown";
    }
}

const char *cli_codec_name(uint32_t codec) {
    switch (codec) {
    case SVDAG_CODEC_NONE: return "none";
    case SVDAG_CODEC_ZSTD: return "zstd";
    default: return "unknown";
    }
}

void cli_json_number(FILE *out, double value, int decimals) {
    if (isfinite(value))
        fprintf(out, "%.*f", decimals, value);
    else
        fputs("null", out);
}

static const char *file_kind(mode_t mode) {
    if (S_ISDIR(mode)) return "a directory";
    if (S_ISFIFO(mode)) return "a FIFO (named pipe)";
    if (S_ISSOCK(mode)) return "a socket";
    if (S_ISCHR(mode) || S_ISBLK(mode)) return "a device";
    return "not a regular file";
}

int cli_check_regular_input(const char *command, const char *path) {
    struct stat st;
    /* stat does not open, so a FIFO cannot block it. */
    if (stat(path, &st) != 0 || S_ISREG(st.st_mode)) return CLI_EXIT_OK;
    cli_error(command, path, "is %s; only regular files are read", file_kind(st.st_mode));
    return CLI_EXIT_IO;
}

int cli_read_regular_file(const char *command, const char *path, uint8_t **out_data,
                          size_t *out_size) {
    *out_data = NULL;
    *out_size = 0;
    int fd = open(path, O_RDONLY | O_NONBLOCK | O_CLOEXEC);
    if (fd < 0) {
        cli_error(command, path, "cannot open: %s", strerror(errno));
        return CLI_EXIT_IO;
    }
    struct stat st;
    if (fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
        if (fstat(fd, &st) == 0)
            cli_error(command, path, "is %s; only regular files are read", file_kind(st.st_mode));
        else
            cli_error(command, path, "cannot stat: %s", strerror(errno));
        close(fd);
        return CLI_EXIT_IO;
    }
    size_t size = (size_t)st.st_size;
    uint8_t *data = malloc(size ? size : 1);
    if (!data) {
        close(fd);
        cli_error(command, path, "out of memory for %zu bytes", size);
        return CLI_EXIT_RUNTIME;
    }
    size_t done = 0;
    while (done < size) {
        ssize_t n = pread(fd, data + done, size - done, (off_t)done);
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0) {
            cli_error(command, path, n < 0 ? "cannot read: %s" : "became shorter while read%s",
                      n < 0 ? strerror(errno) : "");
            free(data);
            close(fd);
            return CLI_EXIT_IO;
        }
        done += (size_t)n;
    }
    close(fd);
    *out_data = data;
    *out_size = size;
    return CLI_EXIT_OK;
}
