/* nTRN frame transforms: the packed rotation "_r", the translation "_t" and
 * their composition. A rotation is a signed permutation matrix stored by rows:
 *   bits 0-1: column of the non-zero entry in row 0
 *   bits 2-3: column of the non-zero entry in row 1
 *   (row 2 takes the remaining column)
 *   bits 4, 5, 6: the entry of row 0, 1, 2 is -1 when set, else +1
 * so world[i] = sign[i] * local[axis[i]]. Mirroring rotations (determinant
 * -1) are valid; MagicaVoxel writes them for flips. Bit 7 is unused. */
#include "vox_internal.h"

void vox_transform_identity(vox_transform *out) {
    for (int i = 0; i < 3; i++) {
        out->axis[i] = (uint8_t)i;
        out->sign[i] = 1;
        out->translation[i] = 0;
    }
}

void vox_transform_compose(const vox_transform *parent, const vox_transform *child,
                           vox_transform *out) {
    /* parent(child(v)): row i of parent picks child row axis[i], so the
     * permutation chains and the signs multiply; the child's translation
     * is rotated by the parent before the parent's is added. */
    for (int i = 0; i < 3; i++) {
        int via = parent->axis[i];
        out->axis[i] = child->axis[via];
        out->sign[i] = (int8_t)(parent->sign[i] * child->sign[via]);
        out->translation[i] = parent->sign[i] * child->translation[via] + parent->translation[i];
    }
}

/* Parses an optionally signed decimal integer at text[*pos] after skipping
 * spaces. Returns 0 without digits or beyond [min, max]. */
static int parse_integer(const vox_string *text, size_t *pos, int allow_sign, int64_t min,
                         int64_t max, int64_t *out) {
    size_t i = *pos;
    while (i < text->length && text->bytes[i] == ' ') i++;
    int negative = 0;
    if (allow_sign && i < text->length && (text->bytes[i] == '-' || text->bytes[i] == '+')) {
        negative = text->bytes[i] == '-';
        i++;
    }
    size_t digits_start = i;
    int64_t magnitude = 0;
    while (i < text->length && text->bytes[i] >= '0' && text->bytes[i] <= '9') {
        magnitude = magnitude * 10 + (text->bytes[i] - '0');
        /* Stop early so the magnitude cannot overflow int64. */
        if (magnitude > (int64_t)1 << 40) return 0;
        i++;
    }
    if (i == digits_start) return 0;
    int64_t value = negative ? -magnitude : magnitude;
    if (value < min || value > max) return 0;
    *pos = i;
    *out = value;
    return 1;
}

static int only_spaces_left(const vox_string *text, size_t pos) {
    for (; pos < text->length; pos++)
        if (text->bytes[pos] != ' ') return 0;
    return 1;
}

int vox_parse_rotation(const vox_string *value, vox_transform *inout) {
    size_t pos = 0;
    int64_t bits;
    if (!parse_integer(value, &pos, 0, 0, 255, &bits) || !only_spaces_left(value, pos)) return 0;
    int row0 = (int)(bits & 3);
    int row1 = (int)((bits >> 2) & 3);
    if (row0 > 2 || row1 > 2 || row0 == row1) return 0;
    inout->axis[0] = (uint8_t)row0;
    inout->axis[1] = (uint8_t)row1;
    inout->axis[2] = (uint8_t)(3 - row0 - row1);
    for (int i = 0; i < 3; i++) inout->sign[i] = (int8_t)((bits >> (4 + i)) & 1 ? -1 : 1);
    return 1;
}

int vox_parse_translation(const vox_string *value, vox_transform *inout) {
    size_t pos = 0;
    int64_t t[3];
    for (int i = 0; i < 3; i++) {
        if (i > 0 && (pos >= value->length || value->bytes[pos] != ' ')) return 0;
        if (!parse_integer(value, &pos, 1, INT32_MIN, INT32_MAX, &t[i])) return 0;
    }
    if (!only_spaces_left(value, pos)) return 0;
    for (int i = 0; i < 3; i++) inout->translation[i] = t[i];
    return 1;
}
