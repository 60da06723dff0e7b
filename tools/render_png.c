/*
 * render_png.c - PNG and JPEG output through stb_image_write (the one translation
 * unit with its implementation), encoded in memory and then written to a
 * temporary file that is renamed over the target, so a reader never sees
 * a half-written image and a failed render leaves an old one untouched.
 */
#include <stddef.h>

#include "render_png.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/stat.h>
#include <unistd.h>

#define STB_IMAGE_WRITE_IMPLEMENTATION
#define STBI_WRITE_NO_STDIO
#include <stb/stb_image_write.h>

typedef struct png_buffer {
    uint8_t *data;
    size_t size, capacity;
    int failed;
} png_buffer;

static void append(void *context, void *bytes, int size) {
    png_buffer *b = context;
    if (b->failed || size <= 0) return;
    size_t need = b->size + (size_t)size;
    if (need > b->capacity) {
        size_t capacity = b->capacity ? b->capacity : 1 << 16;
        while (capacity < need) capacity *= 2;
        uint8_t *grown = realloc(b->data, capacity);
        if (!grown) {
            b->failed = 1;
            return;
        }
        b->data = grown;
        b->capacity = capacity;
    }
    memcpy(b->data + b->size, bytes, (size_t)size);
    b->size = need;
}

int render_image_kind_for_path(const char *path) {
    const char *dot = strrchr(path, '.');
    const char *slash = strrchr(path, '/');
    if (!dot || (slash && dot < slash)) return RENDER_IMAGE_UNKNOWN;
    if (!strcasecmp(dot, ".png")) return RENDER_IMAGE_PNG;
    if (!strcasecmp(dot, ".jpg") || !strcasecmp(dot, ".jpeg")) return RENDER_IMAGE_JPEG;
    return RENDER_IMAGE_UNKNOWN;
}

int render_image_write(const char *path, int kind, const uint8_t *rgb, uint32_t width,
                       uint32_t height, char *message, size_t size) {
    png_buffer b = {0};
    int encoded;
    if (kind == RENDER_IMAGE_JPEG) {
        /* 95: no visible blocking on flat voxel faces. */
        encoded = stbi_write_jpg_to_func(append, &b, (int)width, (int)height, 3, rgb, 95);
    } else {
        /* 9: the smallest stb produces; the render itself costs far more. */
        stbi_write_png_compression_level = 9;
        encoded =
            stbi_write_png_to_func(append, &b, (int)width, (int)height, 3, rgb, (int)width * 3);
    }
    if (!encoded || b.failed) {
        free(b.data);
        snprintf(message, size, "out of memory encoding the %s",
                 kind == RENDER_IMAGE_JPEG ? "JPEG" : "PNG");
        return -1;
    }
    size_t length = strlen(path);
    char *temp = malloc(length + 16);
    if (!temp) {
        free(b.data);
        snprintf(message, size, "out of memory");
        return -1;
    }
    memcpy(temp, path, length);
    memcpy(temp + length, ".tmp.XXXXXX", 12);
    int fd = mkstemp(temp);
    int ok = fd >= 0;
    int saved = errno;
    if (ok) {
        size_t done = 0;
        while (ok && done < b.size) {
            ssize_t n = write(fd, b.data + done, b.size - done);
            if (n < 0 && errno == EINTR) continue;
            if (n <= 0) {
                ok = 0;
                saved = errno;
            } else {
                done += (size_t)n;
            }
        }
        /* mkstemp makes the file private; an image is an ordinary output
         * and gets the permissions open(2) would give it. */
        mode_t mask = umask(0);
        umask(mask);
        if (ok && fchmod(fd, 0666 & ~mask) != 0) {
            ok = 0;
            saved = errno;
        }
        if (close(fd) != 0 && ok) {
            ok = 0;
            saved = errno;
        }
        if (ok && rename(temp, path) != 0) {
            ok = 0;
            saved = errno;
        }
        if (!ok) unlink(temp);
    }
    if (!ok) snprintf(message, size, "cannot write: %s", strerror(saved));
    free(temp);
    free(b.data);
    return ok ? 0 : -1;
}

int render_png_write(const char *path, const uint8_t *rgb, uint32_t width, uint32_t height,
                     char *message, size_t size) {
    return render_image_write(path, RENDER_IMAGE_PNG, rgb, width, height, message, size);
}
