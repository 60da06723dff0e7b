/* Bounded little-endian reads inside one chunk's content, and the STRING and
 * DICT encodings of the MagicaVoxel scene extension:
 *   STRING = int32 byte length, then that many bytes (no terminator)
 *   DICT   = int32 entry count, then count pairs of STRING key, STRING value */
#include "vox_internal.h"

#include <stdarg.h>
#include <stdio.h>
#include <string.h>

uint32_t vox_load_u32le(const uint8_t *p) {
    return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) | ((uint32_t)p[3] << 24);
}

size_t vox_cursor_remaining(const vox_cursor *cur) { return cur->end - cur->pos; }

svdag_result vox_fail_chunk(vox_context *ctx, const vox_cursor *cur, svdag_result result,
                            const char *fmt, ...) {
    if (ctx->err && ctx->err_size > 0) {
        int prefix = snprintf(ctx->err, ctx->err_size, "%s chunk at offset %zu: ", cur->chunk_id,
                              cur->chunk_offset);
        if (prefix >= 0 && (size_t)prefix < ctx->err_size) {
            va_list args;
            va_start(args, fmt);
            vsnprintf(ctx->err + prefix, ctx->err_size - (size_t)prefix, fmt, args);
            va_end(args);
        }
    }
    return result;
}

static svdag_result fail_short(vox_context *ctx, const vox_cursor *cur, const char *what,
                               size_t needed) {
    return vox_fail_chunk(ctx, cur, SVDAG_ERR_MALFORMED,
                          "%s at offset %zu needs %zu bytes, the chunk has %zu left", what,
                          cur->pos, needed, vox_cursor_remaining(cur));
}

svdag_result vox_read_u32(vox_context *ctx, vox_cursor *cur, const char *what, uint32_t *out) {
    if (vox_cursor_remaining(cur) < 4) return fail_short(ctx, cur, what, 4);
    *out = vox_load_u32le(cur->data + cur->pos);
    cur->pos += 4;
    return SVDAG_OK;
}

svdag_result vox_read_i32(vox_context *ctx, vox_cursor *cur, const char *what, int32_t *out) {
    uint32_t bits;
    svdag_result r = vox_read_u32(ctx, cur, what, &bits);
    if (r != SVDAG_OK) return r;
    /* Two's complement reinterpretation without implementation-defined
     * conversion of out-of-range unsigned values. */
    *out = bits <= (uint32_t)INT32_MAX ? (int32_t)bits : -(int32_t)(~bits) - 1;
    return SVDAG_OK;
}

svdag_result vox_read_bytes(vox_context *ctx, vox_cursor *cur, const char *what, size_t count,
                            const uint8_t **out) {
    if (vox_cursor_remaining(cur) < count) return fail_short(ctx, cur, what, count);
    *out = cur->data + cur->pos;
    cur->pos += count;
    return SVDAG_OK;
}

svdag_result vox_read_string(vox_context *ctx, vox_cursor *cur, const char *what, vox_string *out) {
    size_t at = cur->pos;
    int32_t length;
    svdag_result r = vox_read_i32(ctx, cur, what, &length);
    if (r != SVDAG_OK) return r;
    if (length < 0)
        return vox_fail_chunk(ctx, cur, SVDAG_ERR_MALFORMED,
                              "%s at offset %zu has negative length %d", what, at, (int)length);
    if ((size_t)length > vox_cursor_remaining(cur))
        return vox_fail_chunk(ctx, cur, SVDAG_ERR_MALFORMED,
                              "%s at offset %zu has length %d, the chunk has %zu bytes left", what,
                              at, (int)length, vox_cursor_remaining(cur));
    out->bytes = cur->data + cur->pos;
    out->length = (size_t)length;
    cur->pos += (size_t)length;
    return SVDAG_OK;
}

svdag_result vox_read_dict(vox_context *ctx, vox_cursor *cur, const char *what, vox_dict *out) {
    size_t at = cur->pos;
    int32_t count;
    svdag_result r = vox_read_i32(ctx, cur, what, &count);
    if (r != SVDAG_OK) return r;
    /* Each entry takes at least two 4-byte lengths: checking this first
     * rejects absurd counts before looping over them. */
    if (count < 0 || (size_t)count > vox_cursor_remaining(cur) / 8)
        return vox_fail_chunk(ctx, cur, SVDAG_ERR_MALFORMED,
                              "%s at offset %zu claims %d entries, the chunk has %zu bytes "
                              "left",
                              what, at, (int)count, vox_cursor_remaining(cur));
    size_t first = cur->pos;
    for (int32_t i = 0; i < count; i++) {
        vox_string key, value;
        r = vox_read_string(ctx, cur, what, &key);
        if (r == SVDAG_OK) r = vox_read_string(ctx, cur, what, &value);
        if (r != SVDAG_OK) return r;
    }
    out->first_entry = cur->data + first;
    out->byte_length = cur->pos - first;
    out->entry_count = (uint32_t)count;
    return SVDAG_OK;
}

void vox_string_preview(const vox_string *value, char *out, size_t out_size) {
    if (out_size == 0) return;
    size_t n = value->length < out_size - 1 ? value->length : out_size - 1;
    for (size_t i = 0; i < n; i++) {
        uint8_t c = value->bytes[i];
        out[i] = (c >= 0x20 && c < 0x7f) ? (char)c : '?';
    }
    out[n] = '\0';
}

int vox_dict_find(const vox_dict *dict, const char *key, vox_string *out_value) {
    size_t key_length = strlen(key);
    const uint8_t *p = dict->first_entry;
    /* Lengths were validated by vox_read_dict, so they are non-negative
     * and fit inside byte_length. */
    for (uint32_t i = 0; i < dict->entry_count; i++) {
        size_t k_len = vox_load_u32le(p);
        const uint8_t *k = p + 4;
        p = k + k_len;
        size_t v_len = vox_load_u32le(p);
        const uint8_t *v = p + 4;
        p = v + v_len;
        if (k_len == key_length && memcmp(k, key, key_length) == 0) {
            out_value->bytes = v;
            out_value->length = v_len;
            return 1;
        }
    }
    return 0;
}
