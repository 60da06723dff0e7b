/* What the component programs of the consumer project share: a small
 * colored grid to convert, error reports and a scratch folder. Header-only,
 * so that each program builds from its one source file and the package. */
#ifndef SVDAG_CONSUMER_UTIL_H
#define SVDAG_CONSUMER_UTIL_H

#define _POSIX_C_SOURCE 200809L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <svdag.h>

static const uint32_t consumer_xyz[] = {0, 0, 0, 1, 2, 3, 15, 15, 15, 8, 0, 4};
static const uint8_t consumer_rgb[] = {255, 0, 0, 0, 255, 0, 0, 0, 255, 10, 20, 30};
#define CONSUMER_VOXELS 4u

static inline int consumer_report(const char *what, svdag_result result, const svdag_error *error) {
    fprintf(stderr, "%s: %s", what, svdag_result_string(result));
    if (error && error->message[0]) { fprintf(stderr, " [%s] %s", error->rule, error->message); }
    fputc('\n', stderr);
    return 1;
}

/* The four voxels above with their colors in a 16^3 grid. */
static inline svdag_result consumer_builder(svdag_builder **out_builder) {
    svdag_builder_options options = {.struct_size = sizeof options};
    options.depth = 4;
    options.attribute.channel_count = 3;
    options.attribute.channel_type = SVDAG_CHANNEL_U8;
    options.attribute.semantic = SVDAG_SEMANTIC_COLOR_SRGB;
    svdag_result result = svdag_builder_create(&options, out_builder);
    if (result == SVDAG_OK) {
        result =
            svdag_builder_add_voxels(*out_builder, 0, consumer_xyz, consumer_rgb, CONSUMER_VOXELS);
    }
    return result;
}

/* A fresh folder under $TMPDIR (or /tmp) into `path`; 0 on success. */
static inline int consumer_scratch(char *path, size_t size) {
    const char *base = getenv("TMPDIR");
    snprintf(path, size, "%s/svdag-consumer-XXXXXX", base && base[0] ? base : "/tmp");
    return mkdtemp(path) ? 0 : 1;
}

/* The number of voxels of an .svdag file, or -1 (reported) when it does
 * not open. */
static inline long long consumer_file_voxels(const char *path) {
    svdag_reader *reader = NULL;
    svdag_error error;
    svdag_result result = svdag_reader_open_file(path, NULL, &reader, &error);
    if (result != SVDAG_OK) {
        consumer_report(path, result, &error);
        return -1;
    }
    svdag_info info = {.struct_size = sizeof info};
    long long count =
        svdag_reader_info(reader, &info) == SVDAG_OK ? (long long)info.voxel_count : -1;
    svdag_reader_close(reader);
    return count;
}

#endif
