/* A writer that builds MagicaVoxel .vox files in memory chunk by chunk
 * (the .vox importer tests and the fuzz seeds of tests/vox). */
#ifndef SVDAG_TESTING_VOX_H
#define SVDAG_TESTING_VOX_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

/* ---- in-memory .vox writer ---- */

typedef struct vt_buf {
    uint8_t *data;
    size_t size;
    size_t capacity;
} vt_buf;

void vt_buf_free(vt_buf *buf);
void vt_put_bytes(vt_buf *buf, const void *bytes, size_t count);
void vt_put_u32(vt_buf *buf, uint32_t value);
void vt_put_i32(vt_buf *buf, int32_t value);
void vt_put_string(vt_buf *buf, const char *text);
/* pairs holds 2 * pair_count strings: key, value, key, value... */
void vt_put_dict(vt_buf *buf, const char *const *pairs, int pair_count);

/* Writes "VOX ", the version and a MAIN header; vt_end_main fixes MAIN's
 * children size to everything written after it. */
void vt_begin_main(vt_buf *buf, uint32_t version);
void vt_end_main(vt_buf *buf);
/* A chunk's content is whatever is written between begin and end. */
size_t vt_begin_chunk(vt_buf *buf, const char id[4]);
void vt_end_chunk(vt_buf *buf, size_t chunk_start);

/* xyzi holds 4 * count bytes: x, y, z, colour index. */
void vt_put_model(vt_buf *buf, int32_t sx, int32_t sy, int32_t sz, const uint8_t *xyzi,
                  uint32_t count);
/* rotation and translation may be NULL (left out of the frame). */
void vt_put_transform(vt_buf *buf, int32_t id, int32_t child, int32_t layer, const char *rotation,
                      const char *translation, int hidden);
void vt_put_group(vt_buf *buf, int32_t id, const int32_t *children, int32_t count);
void vt_put_shape(vt_buf *buf, int32_t id, int32_t model);
void vt_put_layer(vt_buf *buf, int32_t id, int hidden);
/* entries: the 256 RGBA entries exactly as stored in the chunk. */
void vt_put_rgba(vt_buf *buf, const uint8_t entries[256][4]);

/* MagicaVoxel's default palette rebuilt from its rule (6-level colour cube
 * without black, red slowest from 0xff down, then red, green, blue and grey
 * ramps), independently of the library's table. */
void vt_default_palette_by_rule(uint8_t out[256][4]);

#ifdef SVDAG_TESTING_HAVE_VOX
/* The voxels of a .vox model as the importer gives them: coordinates and
 * RGB colours (malloc'd, 3 * n each) and the smallest depth (at least 2)
 * whose grid holds the scene's bounding box. Returns 0 when the file does
 * not load or has no voxels. */
int test_vox_voxels(const char *path, uint32_t **out_xyz, uint8_t **out_rgb, size_t *out_n,
                    uint32_t *out_depth);
#endif

#endif /* SVDAG_TESTING_VOX_H */
