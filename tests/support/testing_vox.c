#include "testing_vox.h"

#include <stdlib.h>
#include <string.h>

void vt_buf_free(vt_buf *buf) {
    free(buf->data);
    buf->data = NULL;
    buf->size = buf->capacity = 0;
}

void vt_put_bytes(vt_buf *buf, const void *bytes, size_t count) {
    if (buf->size + count > buf->capacity) {
        size_t capacity = buf->capacity ? buf->capacity : 256;
        while (capacity < buf->size + count) capacity *= 2;
        uint8_t *grown = realloc(buf->data, capacity);
        if (!grown) {
            fprintf(stderr, "test writer: out of memory\n");
            exit(2);
        }
        buf->data = grown;
        buf->capacity = capacity;
    }
    if (count) memcpy(buf->data + buf->size, bytes, count);
    buf->size += count;
}

void vt_put_u32(vt_buf *buf, uint32_t value) {
    uint8_t b[4] = {(uint8_t)value, (uint8_t)(value >> 8), (uint8_t)(value >> 16),
                    (uint8_t)(value >> 24)};
    vt_put_bytes(buf, b, 4);
}

void vt_put_i32(vt_buf *buf, int32_t value) { vt_put_u32(buf, (uint32_t)value); }

void vt_put_string(vt_buf *buf, const char *text) {
    size_t n = strlen(text);
    vt_put_u32(buf, (uint32_t)n);
    vt_put_bytes(buf, text, n);
}

void vt_put_dict(vt_buf *buf, const char *const *pairs, int pair_count) {
    vt_put_i32(buf, pair_count);
    for (int i = 0; i < 2 * pair_count; i++) vt_put_string(buf, pairs[i]);
}

static void patch_u32(vt_buf *buf, size_t at, uint32_t value) {
    uint8_t b[4] = {(uint8_t)value, (uint8_t)(value >> 8), (uint8_t)(value >> 16),
                    (uint8_t)(value >> 24)};
    memcpy(buf->data + at, b, 4);
}

void vt_begin_main(vt_buf *buf, uint32_t version) {
    vt_put_bytes(buf, "VOX ", 4);
    vt_put_u32(buf, version);
    vt_put_bytes(buf, "MAIN", 4);
    vt_put_u32(buf, 0);
    vt_put_u32(buf, 0);
}

void vt_end_main(vt_buf *buf) { patch_u32(buf, 16, (uint32_t)(buf->size - 20)); }

size_t vt_begin_chunk(vt_buf *buf, const char id[4]) {
    size_t start = buf->size;
    vt_put_bytes(buf, id, 4);
    vt_put_u32(buf, 0);
    vt_put_u32(buf, 0);
    return start;
}

void vt_end_chunk(vt_buf *buf, size_t chunk_start) {
    patch_u32(buf, chunk_start + 4, (uint32_t)(buf->size - chunk_start - 12));
}

void vt_put_model(vt_buf *buf, int32_t sx, int32_t sy, int32_t sz, const uint8_t *xyzi,
                  uint32_t count) {
    size_t c = vt_begin_chunk(buf, "SIZE");
    vt_put_i32(buf, sx);
    vt_put_i32(buf, sy);
    vt_put_i32(buf, sz);
    vt_end_chunk(buf, c);
    c = vt_begin_chunk(buf, "XYZI");
    vt_put_u32(buf, count);
    vt_put_bytes(buf, xyzi, (size_t)count * 4u);
    vt_end_chunk(buf, c);
}

void vt_put_transform(vt_buf *buf, int32_t id, int32_t child, int32_t layer, const char *rotation,
                      const char *translation, int hidden) {
    size_t c = vt_begin_chunk(buf, "nTRN");
    vt_put_i32(buf, id);
    const char *attributes[] = {"_name", "node", "_hidden", "1"};
    vt_put_dict(buf, attributes, hidden ? 2 : 1);
    vt_put_i32(buf, child);
    vt_put_i32(buf, -1);
    vt_put_i32(buf, layer);
    vt_put_i32(buf, 1);
    const char *frame[4];
    int n = 0;
    if (rotation) {
        frame[2 * n] = "_r";
        frame[2 * n + 1] = rotation;
        n++;
    }
    if (translation) {
        frame[2 * n] = "_t";
        frame[2 * n + 1] = translation;
        n++;
    }
    vt_put_dict(buf, frame, n);
    vt_end_chunk(buf, c);
}

void vt_put_group(vt_buf *buf, int32_t id, const int32_t *children, int32_t count) {
    size_t c = vt_begin_chunk(buf, "nGRP");
    vt_put_i32(buf, id);
    vt_put_dict(buf, NULL, 0);
    vt_put_i32(buf, count);
    for (int32_t i = 0; i < count; i++) vt_put_i32(buf, children[i]);
    vt_end_chunk(buf, c);
}

void vt_put_shape(vt_buf *buf, int32_t id, int32_t model) {
    size_t c = vt_begin_chunk(buf, "nSHP");
    vt_put_i32(buf, id);
    vt_put_dict(buf, NULL, 0);
    vt_put_i32(buf, 1);
    vt_put_i32(buf, model);
    vt_put_dict(buf, NULL, 0);
    vt_end_chunk(buf, c);
}

void vt_put_layer(vt_buf *buf, int32_t id, int hidden) {
    size_t c = vt_begin_chunk(buf, "LAYR");
    vt_put_i32(buf, id);
    const char *attributes[] = {"_name", "layer", "_hidden", hidden ? "1" : "0"};
    vt_put_dict(buf, attributes, 2);
    vt_put_i32(buf, -1);
    vt_end_chunk(buf, c);
}

void vt_put_rgba(vt_buf *buf, const uint8_t entries[256][4]) {
    size_t c = vt_begin_chunk(buf, "RGBA");
    vt_put_bytes(buf, entries, 1024);
    vt_end_chunk(buf, c);
}

void vt_default_palette_by_rule(uint8_t out[256][4]) {
    static const uint8_t levels[6] = {0xff, 0xcc, 0x99, 0x66, 0x33, 0x00};
    static const uint8_t ramp[10] = {0xee, 0xdd, 0xbb, 0xaa, 0x88, 0x77, 0x55, 0x44, 0x22, 0x11};
    memset(out, 0, 256 * 4);
    int i = 1;
    for (int r = 0; r < 6; r++)
        for (int g = 0; g < 6; g++)
            for (int b = 0; b < 6; b++) {
                if (r == 5 && g == 5 && b == 5) continue;
                out[i][0] = levels[r];
                out[i][1] = levels[g];
                out[i][2] = levels[b];
                out[i][3] = 255;
                i++;
            }
    /* i is 216 here: the four ramps fill 216..255. */
    for (int channel = 0; channel < 4; channel++)
        for (int k = 0; k < 10; k++, i++) {
            for (int c = 0; c < 3; c++) out[i][c] = (channel == 3 || channel == c) ? ramp[k] : 0;
            out[i][3] = 255;
        }
}
