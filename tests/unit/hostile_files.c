/* Small hostile .svdag files (see hostile_files.h). */
#include "hostile_files.h"

#include "file_patch.h"

#include <stdlib.h>
#include <string.h>
#include <zstd.h>

#define MIB ((uint64_t)1 << 20)

/* One zstd frame of `size` zero bytes, compressed a MiB at a time. */
static uint8_t *zstd_zeros(uint64_t size, size_t *out_size) {
    ZSTD_CCtx *z = ZSTD_createCCtx();
    ZSTD_CCtx_setParameter(z, ZSTD_c_compressionLevel, 1);
    ZSTD_CCtx_setPledgedSrcSize(z, size);
    size_t capacity = (size_t)(size / 1000 + 4096), used = 0;
    uint8_t *out = malloc(capacity);
    uint8_t *zeros = calloc(1, MIB);
    for (uint64_t done = 0;;) {
        size_t n = size - done < MIB ? (size_t)(size - done) : (size_t)MIB;
        ZSTD_inBuffer in = {zeros, n, 0};
        ZSTD_EndDirective end = done + n == size ? ZSTD_e_end : ZSTD_e_continue;
        size_t left;
        do {
            ZSTD_outBuffer o = {out + used, capacity - used, 0};
            left = ZSTD_compressStream2(z, &o, &in, end);
            if (ZSTD_isError(left)) break;
            used += o.pos;
        } while (!ZSTD_isError(left) && (in.pos < in.size || (end == ZSTD_e_end && left)));
        done += n;
        if (end == ZSTD_e_end) break;
    }
    free(zeros);
    ZSTD_freeCCtx(z);
    *out_size = used;
    return out;
}

/* A solid cube of 2^depth voxels per axis (hand-made by file_patch) with
 * `streams` one-channel u8 attribute streams of zeros, zstd-compressed:
 * valid, and each stream decodes to 2^(3 depth) bytes. */
uint8_t *hostile_cube_with_streams(uint32_t depth, int streams, size_t *out_size) {
    size_t cube_size = 0;
    uint8_t *cube = patch_solid_cube(depth, 0, &cube_size);
    patch_file f;
    if (patch_parse(&f, cube, cube_size) != 0) abort();
    free(cube);
    uint64_t elements = 1ull << (3 * depth);
    /* The stream header (one u8 channel, the element count), then the
     * zeros, as one frame compressed a MiB at a time. */
    size_t frame_size = 0;
    uint8_t *frame = NULL;
    ZSTD_CCtx *z = ZSTD_createCCtx();
    ZSTD_CCtx_setParameter(z, ZSTD_c_compressionLevel, 1);
    ZSTD_CCtx_setPledgedSrcSize(z, 32 + elements);
    size_t capacity = (size_t)(elements / 1000 + 4096), used = 0;
    frame = malloc(capacity);
    uint8_t header[32] = {0};
    patch_put32(header, 1);
    patch_put64(header + 16, elements);
    uint8_t *zeros = calloc(1, MIB);
    for (uint64_t done = 0; done < 32 + elements;) {
        const uint8_t *src = done == 0 ? header : zeros;
        size_t n = done == 0                    ? 32
                   : 32 + elements - done < MIB ? (size_t)(32 + elements - done)
                                                : (size_t)MIB;
        ZSTD_inBuffer in = {src, n, 0};
        ZSTD_EndDirective end = done + n == 32 + elements ? ZSTD_e_end : ZSTD_e_continue;
        size_t left;
        do {
            ZSTD_outBuffer o = {frame + used, capacity - used, 0};
            left = ZSTD_compressStream2(z, &o, &in, end);
            used += o.pos;
        } while (!ZSTD_isError(left) && (in.pos < in.size || (end == ZSTD_e_end && left)));
        done += n;
    }
    free(zeros);
    ZSTD_freeCCtx(z);
    frame_size = used;
    for (int s = 0; s < streams; s++) {
        patch_insert(&f, f.count, PATCH_ATTRIBUTE_RAW, 0, (uint32_t)s, frame, frame_size);
        f.sections[f.count - 1].codec = 1;
        f.sections[f.count - 1].decoded_length = 32 + elements;
    }
    free(frame);
    uint8_t *file = patch_serialize(&f, out_size);
    patch_free(&f);
    return file;
}

/* A file with one metadata section of `decoded` zero bytes, zstd: its
 * count is 0, so all but the first 8 bytes are trailing garbage
 * [META-001]. */
uint8_t *hostile_metadata_bomb(uint64_t decoded, size_t *out_size) {
    size_t cube_size = 0;
    uint8_t *cube = patch_solid_cube(4, 0, &cube_size);
    patch_file f;
    if (patch_parse(&f, cube, cube_size) != 0) abort();
    free(cube);
    size_t frame_size = 0;
    uint8_t *frame = zstd_zeros(decoded, &frame_size);
    patch_insert(&f, 0, PATCH_METADATA, 0, 0, frame, frame_size);
    f.sections[0].codec = 1;
    f.sections[0].decoded_length = decoded;
    free(frame);
    uint8_t *file = patch_serialize(&f, out_size);
    patch_free(&f);
    return file;
}
