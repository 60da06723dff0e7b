/*
 * render_shade.c - attribute streams to colors and normals (see
 * render_shade.h). Colors are read one element at a time through
 * svdag_reader_attribute, so whatever stream encodings the reader decodes,
 * the renderer shows.
 */
#include "render_shade.h"

#include <math.h>
#include <string.h>

/* Color of files without a color stream: a light neutral grey (sRGB). */
#define UNCOLORED_SRGB 200u

static float srgb_decode(float v) {
    return v <= 0.04045f ? v / 12.92f : powf((v + 0.055f) / 1.055f, 2.4f);
}

float render_srgb8_to_linear(uint8_t srgb) { return srgb_decode((float)srgb / 255.0f); }

uint8_t render_linear_to_srgb8(float linear) {
    if (!(linear > 0)) return 0;
    if (linear >= 1) return 255;
    float v = linear <= 0.0031308f ? linear * 12.92f : 1.055f * powf(linear, 1 / 2.4f) - 0.055f;
    return (uint8_t)lrintf(v * 255.0f);
}

svdag_result render_colors_init(render_colors *c, const svdag_reader *reader) {
    memset(c, 0, sizeof *c);
    c->reader = reader;
    svdag_info info = {.struct_size = sizeof info};
    svdag_result res = svdag_reader_info(reader, &info);
    if (res) return res;
    for (uint32_t s = 0; s < info.attribute_stream_count; s++) {
        svdag_attribute_stream_info si = {.struct_size = sizeof si};
        res = svdag_reader_attribute_stream(reader, s, &si);
        if (res) return res;
        if (!si.decodable) {
            if (!c->undecodable_count++) c->undecodable = si;
            continue;
        }
        int color = (si.semantic == SVDAG_SEMANTIC_COLOR_SRGB ||
                     si.semantic == SVDAG_SEMANTIC_COLOR_LINEAR) &&
                    (si.channel_count == 3 || si.channel_count == 4);
        if (color && !c->has_color) {
            c->has_color = 1;
            c->color = si;
            c->color_srgb = si.semantic == SVDAG_SEMANTIC_COLOR_SRGB;
        }
        if (si.semantic == SVDAG_SEMANTIC_NORMAL && si.channel_count == 3 && !c->has_normal) {
            c->has_normal = 1;
            c->normal = si;
        }
    }
    const char *space;
    size_t space_length;
    if (c->has_color ||
        svdag_reader_metadata_get(reader, "svdag.color_space", &space, &space_length) != SVDAG_OK)
        return SVDAG_OK;
    for (uint32_t s = 0; s < info.attribute_stream_count; s++) {
        svdag_attribute_stream_info si = {.struct_size = sizeof si};
        res = svdag_reader_attribute_stream(reader, s, &si);
        if (res) return res;
        if (!si.decodable || si.semantic != SVDAG_SEMANTIC_GENERIC ||
            (si.channel_count != 3 && si.channel_count != 6))
            continue;
        c->has_color = 1;
        c->color = si;
        c->color_srgb = !(space_length == 6 && memcmp(space, "linear", 6) == 0);
        if (si.channel_count == 6 && !c->has_normal) {
            c->has_normal = 1;
            c->normal = si;
            c->normal_channel = 3;
        }
        break;
    }
    return SVDAG_OK;
}

/* Channel k of an element as a float: u8 and u16 normalized to 0..1. */
static float channel(const svdag_attribute_stream_info *si, const uint8_t *e, uint32_t k) {
    switch (si->channel_type) {
    case SVDAG_CHANNEL_U8: return (float)e[k] / 255.0f;
    case SVDAG_CHANNEL_U16: return (float)(e[2 * k] | e[2 * k + 1] << 8) / 65535.0f;
    default: {
        uint32_t bits = (uint32_t)e[4 * k] | (uint32_t)e[4 * k + 1] << 8 |
                        (uint32_t)e[4 * k + 2] << 16 | (uint32_t)e[4 * k + 3] << 24;
        float f;
        memcpy(&f, &bits, sizeof f);
        return f;
    }
    }
}

/* Largest element: 16 channels of f32. */
#define MAX_ELEMENT 64

svdag_result render_color_fetch(const render_colors *c, uint64_t index, uint8_t srgb[3],
                                float linear[3]) {
    if (!c->has_color) {
        for (int k = 0; k < 3; k++) {
            srgb[k] = UNCOLORED_SRGB;
            linear[k] = render_srgb8_to_linear(UNCOLORED_SRGB);
        }
        return SVDAG_OK;
    }
    uint8_t e[MAX_ELEMENT];
    svdag_result res = svdag_reader_attribute(c->reader, c->color.stream, index, e, sizeof e);
    if (res) return res;
    int is_srgb = c->color_srgb;
    for (uint32_t k = 0; k < 3; k++) {
        uint32_t ch = c->color_channel + k;
        if (c->color.channel_type == SVDAG_CHANNEL_U8 && is_srgb) {
            /* Exact: the stored bytes are what the PNG holds. */
            srgb[k] = e[ch];
            linear[k] = render_srgb8_to_linear(e[ch]);
            continue;
        }
        float v = channel(&c->color, e, ch);
        linear[k] = is_srgb ? srgb_decode(v) : v;
        srgb[k] = render_linear_to_srgb8(linear[k]);
    }
    return SVDAG_OK;
}

svdag_result render_normal_fetch(const render_colors *c, uint64_t index, double n[3]) {
    if (!c->has_normal) return SVDAG_ERR_NOT_FOUND;
    uint8_t e[MAX_ELEMENT];
    svdag_result res = svdag_reader_attribute(c->reader, c->normal.stream, index, e, sizeof e);
    if (res) return res;
    double length = 0;
    for (uint32_t k = 0; k < 3; k++) {
        double v = channel(&c->normal, e, c->normal_channel + k);
        /* Unsigned integer normals map 0..1 to -1..1. */
        if (c->normal.channel_type != SVDAG_CHANNEL_F32) v = 2 * v - 1;
        n[k] = v;
        length += v * v;
    }
    if (!(length > 1e-12)) return SVDAG_ERR_NOT_FOUND;
    length = sqrt(length);
    for (int k = 0; k < 3; k++) n[k] /= length;
    return SVDAG_OK;
}
