/* Small hostile .svdag files, made with file_patch: valid, or broken in
 * one optional section, and each far smaller than what it decodes to.
 * Used by the memory tests, and written out by make_hostile_files for the
 * command-line tests and the fuzz corpus. */
#ifndef SVDAG_TEST_HOSTILE_FILES_H
#define SVDAG_TEST_HOSTILE_FILES_H

#include <stddef.h>
#include <stdint.h>

/* A solid cube of 2^depth voxels per axis with `streams` one-channel u8
 * attribute streams of zeros, zstd-compressed: valid, and each stream
 * decodes to 32 + 2^(3 depth) bytes (depth 10, 4 streams: 133 KB, 4 GiB).
 * malloc'd. */
uint8_t *hostile_cube_with_streams(uint32_t depth, int streams, size_t *out_size);

/* A 16^3 cube with a zstd metadata section of `decoded` zero bytes: entry
 * count 0, then garbage [META-001] (4 GiB: 128 KB). malloc'd. */
uint8_t *hostile_metadata_bomb(uint64_t decoded, size_t *out_size);

#endif
