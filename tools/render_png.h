/*
 * render_png.h - writes an RGB8 image as a PNG or JPEG file atomically (a temporary
 * file in the same folder, then rename), for `svdag render`.
 */
#ifndef SVDAG_RENDER_PNG_H
#define SVDAG_RENDER_PNG_H

#include <stddef.h>
#include <stdint.h>

enum {
    RENDER_IMAGE_UNKNOWN = 0,
    RENDER_IMAGE_PNG = 1,
    RENDER_IMAGE_JPEG = 2
};

/* The image kind OUTPUT's extension names (case-insensitive): .png, .jpg or
 * .jpeg; RENDER_IMAGE_UNKNOWN for anything else, which `render` refuses. */
int render_image_kind_for_path(const char *path);

/* rgb holds width * height * 3 bytes, rows top to bottom; kind is
 * RENDER_IMAGE_PNG or RENDER_IMAGE_JPEG. Returns 0, or -1 with errno-style
 * text in message (size bytes) on failure. */
int render_image_write(const char *path, int kind, const uint8_t *rgb, uint32_t width,
                       uint32_t height, char *message, size_t size);

/* render_image_write as a PNG. */
int render_png_write(const char *path, const uint8_t *rgb, uint32_t width, uint32_t height,
                     char *message, size_t size);

#endif
