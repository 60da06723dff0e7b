/*
 * svdag_gpu_image.h - the byte image that shaders/svdag_decode.h reads: a
 * validated .svdag file with its compressed sections decoded in place.
 *
 * For a file whose sections are all stored with codec 0 and whose size is a
 * multiple of 8 the image is the file itself (no copy); the decoder reads
 * whole aligned u32 words, so an image always ends on such a multiple. Otherwise it is the header and directory followed
 * by every section's decoded bytes, each at a multiple of 64, and the
 * directory entries of decoded sections rewritten to point at them (codec
 * 0, stored_length = decoded_length). Checksums are not recomputed: the
 * file was verified before the image was made, and the decoders do not
 * read them.
 */
#ifndef SVDAG_GPU_IMAGE_H
#define SVDAG_GPU_IMAGE_H

#include <stddef.h>
#include <stdint.h>

#include "svdag.h"

typedef struct svdag_gpu_image {
    const uint8_t *data;
    size_t size;
    uint8_t *owned; /* non-NULL when data was built, not borrowed */
} svdag_gpu_image;

/* Builds the image of `file` (size bytes), which `reader` opened from the
 * same bytes: a complete reader (svdag_reader_open_memory), or a streaming
 * one holding the first `size` bytes of the file, in which case sections
 * that have not fully arrived are left out (their directory entries get
 * type 0, so the decoders see a prefix: svdag_dag.levels_available).
 * The file must outlive the image when nothing was decoded. */
svdag_result svdag_gpu_image_build(const svdag_reader *reader, const void *file, size_t size,
                                   svdag_gpu_image *out_image, svdag_error *out_error);

void svdag_gpu_image_free(svdag_gpu_image *image);

#endif
