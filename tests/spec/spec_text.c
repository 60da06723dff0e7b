#include "spec_text.h"

#include "svdag_testing.h"

#include <ctype.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

char *spec_read_text(const char *path, size_t *out_size) {
    return (char *)test_read_file(path, out_size);
}

static int hex_digit(char c) {
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return -1;
}

/* One dump line; appends its bytes. Returns 0, or -1 with error set. */
static int parse_hex_line(const char *line, size_t length, uint8_t **bytes, size_t *size,
                          size_t *capacity, char *error, size_t error_size) {
    size_t i = 0;
    unsigned long offset = 0;
    size_t digits = 0;
    while (i < length && hex_digit(line[i]) >= 0) {
        offset = offset * 16 + (unsigned long)hex_digit(line[i++]);
        digits++;
    }
    if (digits == 0 || i >= length || line[i] != ':') {
        snprintf(error, error_size, "line '%.*s' does not start with OFFSET:", (int)length, line);
        return -1;
    }
    if (offset != *size) {
        snprintf(error, error_size, "line at offset 0x%lx, expected 0x%zx", offset, *size);
        return -1;
    }
    i++;
    for (;;) {
        while (i < length && line[i] == ' ') i++;
        if (i >= length || line[i] == ';') break;
        if (i + 1 >= length || hex_digit(line[i]) < 0 || hex_digit(line[i + 1]) < 0 ||
            (i + 2 < length && line[i + 2] != ' ')) {
            snprintf(error, error_size, "bad byte at offset 0x%zx in '%.*s'", *size, (int)length,
                     line);
            return -1;
        }
        if (*size == *capacity) {
            *capacity = *capacity ? *capacity * 2 : 1024;
            uint8_t *grown = realloc(*bytes, *capacity);
            if (!grown) {
                snprintf(error, error_size, "out of memory");
                return -1;
            }
            *bytes = grown;
        }
        (*bytes)[(*size)++] = (uint8_t)(hex_digit(line[i]) * 16 + hex_digit(line[i + 1]));
        i += 2;
    }
    return 0;
}

uint8_t *spec_parse_hex_block(const char *text, size_t *out_size, char *error, size_t error_size) {
    const char *start = strstr(text, "\n```svdag-hex\n");
    if (!start) {
        snprintf(error, error_size, "no ```svdag-hex block");
        return NULL;
    }
    if (strstr(start + 1, "\n```svdag-hex\n")) {
        snprintf(error, error_size, "more than one ```svdag-hex block");
        return NULL;
    }
    const char *p = start + strlen("\n```svdag-hex\n");
    uint8_t *bytes = NULL;
    size_t size = 0, capacity = 0;
    for (;;) {
        const char *end = strchr(p, '\n');
        if (!end) {
            snprintf(error, error_size, "the svdag-hex block is not closed");
            free(bytes);
            return NULL;
        }
        size_t length = (size_t)(end - p);
        if (length && p[length - 1] == '\r') length--;
        if (length >= 3 && strncmp(p, "```", 3) == 0) break;
        if (length && p[0] != ';' &&
            parse_hex_line(p, length, &bytes, &size, &capacity, error, error_size) != 0) {
            free(bytes);
            return NULL;
        }
        p = end + 1;
    }
    *out_size = size;
    return bytes;
}

static char *trimmed_copy(const char *from, const char *to) {
    while (from < to && isspace((unsigned char)*from)) from++;
    while (to > from && isspace((unsigned char)to[-1])) to--;
    size_t n = (size_t)(to - from);
    char *s = malloc(n + 1);
    if (s) {
        memcpy(s, from, n);
        s[n] = '\0';
    }
    return s;
}

/* Splits "| a | b |" into cells; returns the count, or 0 when not a row. */
static size_t split_row(const char *line, const char *end, char **cells, size_t max) {
    if (line >= end || *line != '|') return 0;
    size_t n = 0;
    const char *cell = line + 1;
    for (const char *q = cell; q < end; q++) {
        if (*q != '|') continue;
        if (n < max) cells[n] = trimmed_copy(cell, q);
        n++;
        cell = q + 1;
    }
    return n < max ? n : max;
}

int spec_find_table(const char *text, const char *name, spec_table *out) {
    memset(out, 0, sizeof *out);
    char marker[128];
    snprintf(marker, sizeof marker, "<!-- table: %s -->", name);
    const char *p = strstr(text, marker);
    if (!p) return -1;
    p = strchr(p, '\n');
    if (!p) return -1;
    p++;
    size_t line_number = 0;
    for (; *p; line_number++) {
        const char *end = strchr(p, '\n');
        if (!end) end = p + strlen(p);
        if (*p != '|') break;
        char *cells[SPEC_TABLE_MAX_COLUMNS] = {0};
        size_t n = split_row(p, end, cells, SPEC_TABLE_MAX_COLUMNS);
        /* Line 0 is the header, line 1 the |---| separator. */
        if (line_number >= 2 && n > 0) {
            char ***grown = realloc(out->cells, (out->row_count + 1) * sizeof *out->cells);
            char **row = calloc(SPEC_TABLE_MAX_COLUMNS, sizeof *row);
            if (!grown || !row) {
                free(row);
                if (grown) out->cells = grown;
                for (size_t k = 0; k < n; k++) free(cells[k]);
                break;
            }
            out->cells = grown;
            memcpy(row, cells, n * sizeof *row);
            out->cells[out->row_count++] = row;
            if (n > out->column_count) out->column_count = n;
        } else {
            for (size_t k = 0; k < n; k++) free(cells[k]);
        }
        p = *end ? end + 1 : end;
    }
    return 0;
}

void spec_table_free(spec_table *t) {
    for (size_t r = 0; r < t->row_count; r++) {
        for (size_t c = 0; c < SPEC_TABLE_MAX_COLUMNS; c++) free(t->cells[r][c]);
        free(t->cells[r]);
    }
    free(t->cells);
    memset(t, 0, sizeof *t);
}
