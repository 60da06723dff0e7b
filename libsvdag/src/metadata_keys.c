/* The reserved `svdag.` metadata keys (spec 5, [META-004], [META-005]):
 * which keys exist and the syntax of their values. The writer refuses to
 * emit anything else under the prefix, so files from libsvdag only carry
 * keys that every reader of this version understands. */
#include "internal.h"

#include <math.h>
#include <stdlib.h>

typedef enum value_syntax {
    FREE_TEXT,
    NUMBERS3,
    NUMBERS16,
    COLOR_SPACE,
    UP_AXIS
} value_syntax;

static const struct {
    const char *key;
    value_syntax syntax;
} known_keys[] = {
    {"svdag.color_space", COLOR_SPACE}, {"svdag.generator", FREE_TEXT},
    {"svdag.grid_name", FREE_TEXT},     {"svdag.source", FREE_TEXT},
    {"svdag.transform", NUMBERS16},     {"svdag.units", FREE_TEXT},
    {"svdag.up_axis", UP_AXIS},         {"svdag.voxel_size", NUMBERS3},
};

/* One JSON number (RFC 8259 section 6) at *p; advances past it. */
static bool json_number(const char **p) {
    const char *s = *p;
    if (*s == '-') s++;
    if (*s == '0')
        s++;
    else if (*s >= '1' && *s <= '9')
        while (*s >= '0' && *s <= '9') s++;
    else
        return false;
    if (*s == '.') {
        s++;
        if (!(*s >= '0' && *s <= '9')) return false;
        while (*s >= '0' && *s <= '9') s++;
    }
    if (*s == 'e' || *s == 'E') {
        s++;
        if (*s == '+' || *s == '-') s++;
        if (!(*s >= '0' && *s <= '9')) return false;
        while (*s >= '0' && *s <= '9') s++;
    }
    *p = s;
    return true;
}

/* Parses exactly `count` single-space-separated numbers. */
static bool parse_numbers(const char *value, double *out, int count) {
    const char *p = value;
    for (int i = 0; i < count; i++) {
        if (i > 0 && *p++ != ' ') return false;
        const char *start = p;
        if (!json_number(&p)) return false;
        out[i] = strtod(start, NULL);
        if (!isfinite(out[i])) return false;
    }
    return *p == '\0';
}

svdag_result svdag_metadata_check(const char *key, const char *value) {
    if (strncmp(key, "svdag.", 6) != 0) return SVDAG_OK;
    for (size_t i = 0; i < sizeof known_keys / sizeof *known_keys; i++) {
        if (strcmp(key, known_keys[i].key) != 0) continue;
        double v[16];
        switch (known_keys[i].syntax) {
        case FREE_TEXT: return SVDAG_OK;
        case COLOR_SPACE:
            return strcmp(value, "srgb") == 0 || strcmp(value, "linear") == 0 ? SVDAG_OK
                                                                              : SVDAG_ERR_METADATA;
        case UP_AXIS:
            return strcmp(value, "y") == 0 || strcmp(value, "z") == 0 ? SVDAG_OK
                                                                      : SVDAG_ERR_METADATA;
        case NUMBERS3:
            if (!parse_numbers(value, v, 3) || v[0] <= 0 || v[1] <= 0 || v[2] <= 0)
                return SVDAG_ERR_METADATA;
            return SVDAG_OK;
        case NUMBERS16:
            /* The last column of an affine index-to-world map is 0 0 0 1. */
            if (!parse_numbers(value, v, 16) || v[3] != 0 || v[7] != 0 || v[11] != 0 || v[15] != 1)
                return SVDAG_ERR_METADATA;
            return SVDAG_OK;
        }
    }
    return SVDAG_ERR_METADATA; /* [META-004] an undefined reserved key */
}

svdag_result svdag_metadata_check_transform(const char *voxel_size, const char *transform) {
    double s[3], m[16];
    if (!parse_numbers(voxel_size, s, 3) || !parse_numbers(transform, m, 16))
        return SVDAG_ERR_METADATA;
    for (int r = 0; r < 3; r++) {
        double len =
            sqrt(m[4 * r] * m[4 * r] + m[4 * r + 1] * m[4 * r + 1] + m[4 * r + 2] * m[4 * r + 2]);
        if (fabs(len - s[r]) > 1e-6 * fabs(s[r])) return SVDAG_ERR_METADATA;
    }
    return SVDAG_OK;
}
