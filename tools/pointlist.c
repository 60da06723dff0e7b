/*
 * pointlist.c - text and binary (.svpts) point-list reading and writing.
 *
 * Both readers treat their input as untrusted: every number is range
 * checked, a binary count is checked against the file size before anything
 * is allocated, and memory grows only with data actually read.
 */
#include "pointlist.h"

#include <errno.h>
#include <limits.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

/* Longer lines are certainly not "x y z r g b" and would only let a hostile
 * file make us buffer without bound. */
#define TEXT_LINE_MAX 1024

static void set_message(char *message, size_t message_size, const char *format, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;

static void set_message(char *message, size_t message_size, const char *format, ...) {
    va_list args;
    if (!message || message_size == 0) return;
    va_start(args, format);
    vsnprintf(message, message_size, format, args);
    va_end(args);
}

void pointlist_init(pointlist *list) { memset(list, 0, sizeof *list); }

void pointlist_free(pointlist *list) {
    free(list->xyz);
    free(list->rgb);
    pointlist_init(list);
}

static pointlist_status reserve(pointlist *list, size_t capacity) {
    int32_t *xyz;
    if (capacity <= list->capacity) return POINTLIST_OK;
    if (capacity > SIZE_MAX / (3 * sizeof(int32_t))) return POINTLIST_NO_MEMORY;
    xyz = realloc(list->xyz, capacity * 3 * sizeof(int32_t));
    if (!xyz) return POINTLIST_NO_MEMORY;
    list->xyz = xyz;
    if (list->has_rgb) {
        uint8_t *rgb = realloc(list->rgb, capacity * 3);
        if (!rgb) return POINTLIST_NO_MEMORY;
        list->rgb = rgb;
    }
    list->capacity = capacity;
    return POINTLIST_OK;
}

pointlist_status pointlist_push(pointlist *list, const int32_t xyz[3], const uint8_t rgb[3]) {
    if (list->count == list->capacity) {
        size_t grown = list->capacity < 1024 ? 1024 : list->capacity * 2;
        pointlist_status status;
        if (grown < list->capacity) return POINTLIST_NO_MEMORY;
        status = reserve(list, grown);
        if (status != POINTLIST_OK) return status;
    }
    memcpy(list->xyz + 3 * list->count, xyz, 3 * sizeof(int32_t));
    if (list->has_rgb) memcpy(list->rgb + 3 * list->count, rgb, 3);
    list->count += 1;
    return POINTLIST_OK;
}

static int is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; }

/* Parses the next whitespace-separated decimal integer. Returns 1 with the
 * value, 0 at the end of the line, -1 for a token that is not an integer
 * in [min, max]. */
static int next_integer(const char **cursor, long long min, long long max, long long *out_value) {
    const char *p = *cursor;
    char *end;
    long long value;
    while (is_space(*p)) ++p;
    if (*p == '\0' || *p == '\n' || *p == '#') {
        *cursor = p;
        return 0;
    }
    if (!((*p >= '0' && *p <= '9') || *p == '-' || *p == '+')) return -1;
    errno = 0;
    value = strtoll(p, &end, 10);
    if (end == p || errno != 0 || value < min || value > max) return -1;
    if (!(is_space(*end) || *end == '\0' || *end == '\n' || *end == '#')) return -1;
    *cursor = end;
    *out_value = value;
    return 1;
}

enum {
    LINE_OK,
    LINE_END_OF_FILE,
    LINE_TOO_LONG,
    LINE_NUL
};

/* Reads one line without its newline into line (NUL-terminated). Unlike
 * fgets it notices NUL bytes, which only binary files contain. */
static int read_line(FILE *in, char *line, size_t size) {
    size_t length = 0;
    int c = getc(in);
    if (c == EOF) return LINE_END_OF_FILE;
    for (; c != EOF && c != '\n'; c = getc(in)) {
        if (c == '\0') return LINE_NUL;
        if (length + 1 >= size) return LINE_TOO_LONG;
        line[length++] = (char)c;
    }
    line[length] = '\0';
    return LINE_OK;
}

pointlist_status pointlist_read_text(FILE *in, pointlist_text_colors colors, pointlist *out_list,
                                     char *message, size_t message_size) {
    char line[TEXT_LINE_MAX + 1];
    unsigned long long line_number = 0;
    int decided = colors != POINTLIST_COLORS_AUTO;

    out_list->has_rgb = colors == POINTLIST_COLORS_REQUIRE;
    for (;;) {
        const char *cursor = line;
        long long values[6];
        int count = 0;
        int32_t xyz[3];
        uint8_t rgb[3];
        pointlist_status status;
        int read = read_line(in, line, sizeof line);

        if (read == LINE_END_OF_FILE) break;
        ++line_number;
        if (read == LINE_TOO_LONG) {
            set_message(message, message_size, "line %llu: longer than %d characters", line_number,
                        TEXT_LINE_MAX);
            return POINTLIST_FORMAT;
        }
        if (read == LINE_NUL) {
            set_message(message, message_size, "line %llu: NUL byte (not a text point list)",
                        line_number);
            return POINTLIST_FORMAT;
        }
        for (;;) {
            /* Coordinates are i32, channels u8. */
            long long min = count < 3 ? INT32_MIN : 0;
            long long max = count < 3 ? INT32_MAX : 255;
            int got;
            if (count == 6) {
                long long extra;
                got = next_integer(&cursor, LLONG_MIN, LLONG_MAX, &extra);
                if (got != 0) {
                    set_message(message, message_size,
                                "line %llu: expected 'x y z' or 'x y z r g b', found more",
                                line_number);
                    return POINTLIST_FORMAT;
                }
                break;
            }
            got = next_integer(&cursor, min, max, &values[count]);
            if (got == 0) break;
            if (got < 0) {
                set_message(message, message_size,
                            count < 3 ? "line %llu: coordinate %d is not an integer in the "
                                        "32-bit signed range"
                                      : "line %llu: color channel %d is not an integer 0..255",
                            line_number, count < 3 ? count + 1 : count - 2);
                return POINTLIST_FORMAT;
            }
            ++count;
        }
        if (count == 0) continue; /* blank or comment */
        if (count != 3 && count != 6) {
            set_message(message, message_size,
                        "line %llu: expected 'x y z' or 'x y z r g b', found %d numbers",
                        line_number, count);
            return POINTLIST_FORMAT;
        }
        if (!decided) {
            decided = 1;
            out_list->has_rgb = count == 6;
        }
        if (colors == POINTLIST_COLORS_REQUIRE && count != 6) {
            set_message(message, message_size, "line %llu: expected 'x y z r g b'", line_number);
            return POINTLIST_FORMAT;
        }
        if (colors == POINTLIST_COLORS_AUTO && (count == 6) != (out_list->has_rgb != 0)) {
            set_message(message, message_size,
                        "line %llu: %s, but the first point %s (all lines must agree)", line_number,
                        count == 6 ? "has a color" : "has no color",
                        out_list->has_rgb ? "has one" : "has none");
            return POINTLIST_FORMAT;
        }
        for (int i = 0; i < 3; ++i) {
            xyz[i] = (int32_t)values[i];
            rgb[i] = count == 6 ? (uint8_t)values[3 + i] : 0;
        }
        status = pointlist_push(out_list, xyz, rgb);
        if (status != POINTLIST_OK) {
            set_message(message, message_size, "line %llu: out of memory", line_number);
            return status;
        }
    }
    if (ferror(in)) {
        set_message(message, message_size, "read failed after line %llu: %s", line_number,
                    strerror(errno));
        return POINTLIST_IO;
    }
    return POINTLIST_OK;
}

static uint32_t load_u32(const unsigned char *p) {
    return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) | ((uint32_t)p[3] << 24);
}

static uint64_t load_u64(const unsigned char *p) {
    return (uint64_t)load_u32(p) | ((uint64_t)load_u32(p + 4) << 32);
}

static void store_u32(unsigned char *p, uint32_t v) {
    p[0] = (unsigned char)v;
    p[1] = (unsigned char)(v >> 8);
    p[2] = (unsigned char)(v >> 16);
    p[3] = (unsigned char)(v >> 24);
}

static void store_u64(unsigned char *p, uint64_t v) {
    store_u32(p, (uint32_t)v);
    store_u32(p + 4, (uint32_t)(v >> 32));
}

pointlist_status pointlist_read_binary_header(FILE *in, int *out_has_rgb, uint64_t *out_count,
                                              int *out_sized, char *message, size_t message_size) {
    unsigned char header[POINTLIST_SVPTS_HEADER_SIZE];
    uint32_t flags, reserved;
    uint64_t count;
    size_t record_size;
    struct stat st;
    size_t got = fread(header, 1, sizeof header, in);

    if (got != sizeof header) {
        if (ferror(in)) {
            set_message(message, message_size, "read failed: %s", strerror(errno));
            return POINTLIST_IO;
        }
        set_message(message, message_size, "too short for the %u-byte .svpts header (%zu bytes)",
                    POINTLIST_SVPTS_HEADER_SIZE, got);
        return POINTLIST_FORMAT;
    }
    if (memcmp(header, POINTLIST_SVPTS_MAGIC, 8) != 0) {
        set_message(message, message_size, "not a .svpts file (bad magic)");
        return POINTLIST_FORMAT;
    }
    flags = load_u32(header + 8);
    reserved = load_u32(header + 12);
    count = load_u64(header + 16);
    if ((flags & ~POINTLIST_SVPTS_FLAG_RGB) != 0) {
        set_message(message, message_size, "unknown flags 0x%08x at byte 8", (unsigned)flags);
        return POINTLIST_FORMAT;
    }
    if (reserved != 0) {
        set_message(message, message_size, "reserved field at byte 12 is not zero");
        return POINTLIST_FORMAT;
    }
    *out_has_rgb = (flags & POINTLIST_SVPTS_FLAG_RGB) != 0;
    *out_count = count;
    *out_sized = 0;
    record_size = *out_has_rgb ? 15 : 12;
    /* A regular file tells its size: the count must match it exactly.
     * Pipes are checked as they are read. */
    if (fstat(fileno(in), &st) == 0 && S_ISREG(st.st_mode)) {
        uint64_t payload = (uint64_t)st.st_size >= POINTLIST_SVPTS_HEADER_SIZE
                               ? (uint64_t)st.st_size - POINTLIST_SVPTS_HEADER_SIZE
                               : 0;
        if (count > payload / record_size || count * record_size != payload) {
            set_message(message, message_size,
                        "header count %llu does not match the %llu bytes of points in the file "
                        "(%zu per point)",
                        (unsigned long long)count, (unsigned long long)payload, record_size);
            return POINTLIST_FORMAT;
        }
        *out_sized = 1;
    }
    return POINTLIST_OK;
}

pointlist_status pointlist_read_binary_records(FILE *in, int has_rgb, size_t count, int32_t *xyz,
                                               uint8_t *rgb, uint64_t first, char *message,
                                               size_t message_size) {
    size_t record_size = has_rgb ? 15 : 12;
    unsigned char buffer[15 * 1024];
    size_t per_read = sizeof buffer / record_size;
    for (size_t done = 0; done < count;) {
        size_t n = count - done < per_read ? count - done : per_read;
        size_t got = fread(buffer, record_size, n, in);
        for (size_t i = 0; i < got; ++i) {
            const unsigned char *record = buffer + i * record_size;
            for (int axis = 0; axis < 3; ++axis)
                xyz[3 * (done + i) + (size_t)axis] = (int32_t)load_u32(record + 4 * axis);
            if (has_rgb && rgb) memcpy(rgb + 3 * (done + i), record + 12, 3);
        }
        if (got != n) {
            if (ferror(in)) {
                set_message(message, message_size, "read failed: %s", strerror(errno));
                return POINTLIST_IO;
            }
            set_message(message, message_size, "ends after %llu points",
                        (unsigned long long)(first + done + got));
            return POINTLIST_FORMAT;
        }
        done += n;
    }
    return POINTLIST_OK;
}

pointlist_status pointlist_read_binary(FILE *in, pointlist *out_list, char *message,
                                       size_t message_size) {
    unsigned char record[15];
    uint64_t count;
    int has_rgb, sized;
    size_t record_size;
    pointlist_status status =
        pointlist_read_binary_header(in, &has_rgb, &count, &sized, message, message_size);
    if (status != POINTLIST_OK) return status;
    out_list->has_rgb = has_rgb;
    record_size = has_rgb ? 15 : 12;
    /* Only a size-checked count is allocated at once. Pipes grow as they go. */
    if (sized && (count > SIZE_MAX || reserve(out_list, (size_t)count) != POINTLIST_OK)) {
        set_message(message, message_size, "out of memory for %llu points",
                    (unsigned long long)count);
        return POINTLIST_NO_MEMORY;
    }
    for (uint64_t i = 0; i < count; ++i) {
        int32_t xyz[3];
        if (fread(record, 1, record_size, in) != record_size) {
            if (ferror(in)) {
                set_message(message, message_size, "read failed: %s", strerror(errno));
                return POINTLIST_IO;
            }
            set_message(message, message_size, "ends after %llu of %llu points",
                        (unsigned long long)i, (unsigned long long)count);
            return POINTLIST_FORMAT;
        }
        for (int axis = 0; axis < 3; ++axis) xyz[axis] = (int32_t)load_u32(record + 4 * axis);
        status = pointlist_push(out_list, xyz, record + 12);
        if (status != POINTLIST_OK) {
            set_message(message, message_size, "out of memory after %llu points",
                        (unsigned long long)i);
            return status;
        }
    }
    if (fgetc(in) != EOF) {
        set_message(message, message_size, "data after the last of %llu points",
                    (unsigned long long)count);
        return POINTLIST_FORMAT;
    }
    return POINTLIST_OK;
}

pointlist_status pointlist_write_binary_header(FILE *out, int has_rgb, uint64_t count) {
    unsigned char header[POINTLIST_SVPTS_HEADER_SIZE];
    memcpy(header, POINTLIST_SVPTS_MAGIC, 8);
    store_u32(header + 8, has_rgb ? POINTLIST_SVPTS_FLAG_RGB : 0u);
    store_u32(header + 12, 0);
    store_u64(header + 16, count);
    return fwrite(header, 1, sizeof header, out) == sizeof header ? POINTLIST_OK : POINTLIST_IO;
}

pointlist_status pointlist_write_binary_point(FILE *out, const int32_t xyz[3], const uint8_t *rgb) {
    unsigned char record[15];
    size_t size = rgb ? 15 : 12;
    for (int axis = 0; axis < 3; ++axis) store_u32(record + 4 * axis, (uint32_t)xyz[axis]);
    if (rgb) memcpy(record + 12, rgb, 3);
    return fwrite(record, 1, size, out) == size ? POINTLIST_OK : POINTLIST_IO;
}

pointlist_status pointlist_write_text_point(FILE *out, const int32_t xyz[3], const uint8_t *rgb) {
    int written;
    if (rgb)
        written = fprintf(out, "%ld %ld %ld %u %u %u\n", (long)xyz[0], (long)xyz[1], (long)xyz[2],
                          (unsigned)rgb[0], (unsigned)rgb[1], (unsigned)rgb[2]);
    else
        written = fprintf(out, "%ld %ld %ld\n", (long)xyz[0], (long)xyz[1], (long)xyz[2]);
    return written > 0 ? POINTLIST_OK : POINTLIST_IO;
}
