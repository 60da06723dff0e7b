/*
 * render_shade.h - colors and shading of `svdag render`: which attribute
 * streams give a voxel its color (and normal), conversion between the
 * stored encodings and linear light, and the lighting term.
 */
#ifndef SVDAG_RENDER_SHADE_H
#define SVDAG_RENDER_SHADE_H

#include <stdint.h>

#include "svdag.h"

typedef enum render_shading {
    RENDER_SHADE_LAMBERT = 0, /* Lambert term of the stored normal, or else of
                                 the voxel face normal */
    RENDER_SHADE_FACE,        /* Lambert term of the voxel face normal */
    RENDER_SHADE_FLAT         /* the stored color unchanged */
} render_shading;

typedef struct render_colors {
    const svdag_reader *reader;
    int has_color;
    svdag_attribute_stream_info color;
    uint32_t color_channel; /* first of the three color channels */
    int color_srgb;         /* sRGB-encoded, else linear */
    int has_normal;
    svdag_attribute_stream_info normal;
    uint32_t normal_channel;
    /* Streams left out because they cannot be decoded (a codec, or the
     * codec of their chunk index, this build does not know [DIR-004]):
     * how many, and the first. The caller says so. */
    uint32_t undecodable_count;
    svdag_attribute_stream_info undecodable;
} render_colors;

/* Picks the first color stream (semantic sRGB or linear color, 3 or 4
 * channels) and the first normal stream (3 channels) of the file. Without
 * a color stream, a generic stream of 3 channels, or of 6 (color, then the
 * normal as (n + 1) / 2, as `svdag voxelize --normals` writes it), is taken
 * as color when the metadata key svdag.color_space says how it is encoded.
 * Streams that cannot be decoded are not taken, and counted. */
svdag_result render_colors_init(render_colors *colors, const svdag_reader *reader);

/* The color of attribute `index` as sRGB8 (what the PNG stores) and as
 * linear light. Files without colors give a light grey. Returns the
 * library's result. */
svdag_result render_color_fetch(const render_colors *colors, uint64_t index, uint8_t out_srgb[3],
                                float out_linear[3]);

/* The unit normal of attribute `index`; SVDAG_ERR_NOT_FOUND for a zero one. */
svdag_result render_normal_fetch(const render_colors *colors, uint64_t index, double out_normal[3]);

/* linear light 0..1 (clamped) to sRGB8, rounded to nearest. */
uint8_t render_linear_to_srgb8(float linear);
float render_srgb8_to_linear(uint8_t srgb);

#endif
