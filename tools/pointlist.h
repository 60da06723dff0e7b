/*
 * pointlist.h - voxel point lists, the tool's plain interchange format
 * (POINTLISTS.md): text ("x y z" or "x y z r g b" per line) and binary
 * .svpts. Coordinates are signed 32-bit; colors are RGB8.
 */
#ifndef SVDAG_CLI_POINTLIST_H
#define SVDAG_CLI_POINTLIST_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

typedef struct pointlist {
    size_t count;
    size_t capacity;
    int32_t *xyz; /* 3 * count coordinates */
    uint8_t *rgb; /* 3 * count channels, NULL when has_rgb is 0 */
    int has_rgb;
} pointlist;

typedef enum pointlist_status {
    POINTLIST_OK = 0,
    POINTLIST_IO,     /* read or write failed */
    POINTLIST_FORMAT, /* the content is not a valid point list */
    POINTLIST_NO_MEMORY
} pointlist_status;

/* How text lines with and without colors are taken. */
typedef enum pointlist_text_colors {
    POINTLIST_COLORS_AUTO = 0, /* the first point decides; all must agree */
    POINTLIST_COLORS_IGNORE,   /* "x y z" or "x y z r g b"; colors dropped */
    POINTLIST_COLORS_REQUIRE   /* every line "x y z r g b" */
} pointlist_text_colors;

#define POINTLIST_SVPTS_MAGIC "SVPTS\0\0\1"
#define POINTLIST_SVPTS_HEADER_SIZE 24u
#define POINTLIST_SVPTS_FLAG_RGB 1u

void pointlist_init(pointlist *list);
void pointlist_free(pointlist *list);

/* Appends one point; rgb is ignored unless the list has colors. */
pointlist_status pointlist_push(pointlist *list, const int32_t xyz[3], const uint8_t rgb[3]);

/* Readers fill an initialised, empty list. On failure message (at least
 * 128 bytes) describes the problem, naming the line for text input. */
pointlist_status pointlist_read_text(FILE *in, pointlist_text_colors colors, pointlist *out_list,
                                     char *message, size_t message_size);
pointlist_status pointlist_read_binary(FILE *in, pointlist *out_list, char *message,
                                       size_t message_size);
/* The pieces of pointlist_read_binary, for readers that stream a regular
 * file in batches instead of holding it (svdag build): the header, checked
 * (*out_sized: the count was checked against the size of a regular file),
 * then count records from the current position into xyz (and rgb when the
 * file has colours); first is the index of the first, for messages. */
pointlist_status pointlist_read_binary_header(FILE *in, int *out_has_rgb, uint64_t *out_count,
                                              int *out_sized, char *message, size_t message_size);
pointlist_status pointlist_read_binary_records(FILE *in, int has_rgb, size_t count, int32_t *xyz,
                                               uint8_t *rgb, uint64_t first, char *message,
                                               size_t message_size);

/* Streaming writers, so large extracts need no second copy in memory. */
pointlist_status pointlist_write_binary_header(FILE *out, int has_rgb, uint64_t count);
pointlist_status pointlist_write_binary_point(FILE *out, const int32_t xyz[3], const uint8_t *rgb);
pointlist_status pointlist_write_text_point(FILE *out, const int32_t xyz[3], const uint8_t *rgb);

#endif /* SVDAG_CLI_POINTLIST_H */
