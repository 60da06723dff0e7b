/*
 * render_png.h - writes an RGB8 image as a PNG file atomically (a temporary
 * file in the same folder, then rename), for `svdag render`.
 */
#ifndef SVDAG_RENDER_PNG_H
#define SVDAG_RENDER_PNG_H

#include <stddef.h>
#include <stdint.h>

/* rgb holds width * height * 3 bytes, rows top to bottom. Returns 0, or -1
 * with errno-style text in message (size bytes) on failure. */
int render_png_write(const char *path, const uint8_t *rgb, uint32_t width, uint32_t height,
                     char *message, size_t size);

#endif
