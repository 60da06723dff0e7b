/* Taking a valid .svdag file apart and putting it back together, so that a
 * test can change one field and still get past the checksums to the check
 * it aims at. Written from spec/svdag-format.md alone (it does not use
 * libsvdag's internals), so it cannot share a misreading of the layout with
 * the library under test.
 *
 * Two levels of editing:
 *   - the model (patch_file): header, directory entries and section bytes;
 *     patch_serialize lays it out as a writer does and recomputes every
 *     offset, length and checksum. For edits that keep the file valid
 *     except for the one thing under test.
 *   - raw bytes plus patch_fix_*: for edits the layout must not undo
 *     (misaligned or overlapping sections, padding, trailing bytes). */
#ifndef SVDAG_TEST_FILE_PATCH_H
#define SVDAG_TEST_FILE_PATCH_H

#include <stddef.h>
#include <stdint.h>

/* Offsets of the header fields and directory entry fields (spec 3 and 4). */
enum {
    PATCH_HEADER_SIZE = 64,
    PATCH_ENTRY_SIZE = 48,
    PATCH_HDR_VERSION_MAJOR = 10,
    PATCH_HDR_VERSION_MINOR = 12,
    PATCH_HDR_HEADER_SIZE = 14,
    PATCH_HDR_FILE_SIZE = 16,
    PATCH_HDR_DIRECTORY_OFFSET = 24,
    PATCH_HDR_SECTION_COUNT = 32,
    PATCH_HDR_ENTRY_SIZE = 36,
    PATCH_HDR_REQUIRED_FEATURES = 40,
    PATCH_HDR_DIRECTORY_CHECKSUM = 48,
    PATCH_HDR_HEADER_CHECKSUM = 56,
    PATCH_DIR_TYPE = 0,
    PATCH_DIR_FLAGS = 4,
    PATCH_DIR_OFFSET = 8,
    PATCH_DIR_STORED_LENGTH = 16,
    PATCH_DIR_DECODED_LENGTH = 24,
    PATCH_DIR_CODEC = 32,
    PATCH_DIR_PARAM = 36,
    PATCH_DIR_CHECKSUM = 40
};

/* Section types (spec 4.1). */
enum {
    PATCH_METADATA = 0x0001,
    PATCH_GEOMETRY_INFO = 0x0010,
    PATCH_GEOMETRY_LEVEL = 0x0011,
    PATCH_PART_TABLE = 0x0012,
    PATCH_GEOMETRY_CODED = 0x0050, /* coded geometry, spec 7.5 */
    PATCH_ATTRIBUTE_RAW = 0x0020
};

uint16_t patch_get16(const uint8_t *p);
uint32_t patch_get32(const uint8_t *p);
uint64_t patch_get64(const uint8_t *p);
void patch_put16(uint8_t *p, uint16_t v);
void patch_put32(uint8_t *p, uint32_t v);
void patch_put64(uint8_t *p, uint64_t v);

/* xxh64 with seed 0, as the format uses it. */
uint64_t patch_xxh64(const void *data, size_t size);

typedef struct patch_section {
    uint32_t type, flags, codec, param;
    /* Kept equal to length by patch_serialize when codec is 0; a test that
     * edits a compressed section sets it itself. */
    uint64_t decoded_length;
    uint8_t *bytes; /* stored bytes, malloc'd, owned */
    size_t length;  /* stored length */
} patch_section;

typedef struct patch_file {
    uint8_t header[PATCH_HEADER_SIZE]; /* fields other than the computed ones survive */
    patch_section *sections;
    uint32_t count;
} patch_file;

/* Splits a valid file; returns 0 on success, -1 when the bytes are not a
 * well-formed file (the tests only take apart files the writer made). */
int patch_parse(patch_file *f, const void *data, size_t size);
void patch_free(patch_file *f);
/* Index of the section with that type and param, or -1. */
int patch_find(const patch_file *f, uint32_t type, uint32_t param);
/* Sets a section's stored length, zero-filling growth. */
void patch_resize(patch_section *s, size_t length);
/* Inserts a copy of bytes as a new section before index at. */
void patch_insert(patch_file *f, uint32_t at, uint32_t type, uint32_t flags, uint32_t param,
                  const void *bytes, size_t length);
void patch_remove(patch_file *f, uint32_t at);
void patch_swap(patch_file *f, uint32_t a, uint32_t b);

/* Lays the model out: directory at 64, each section at the next multiple
 * of 64, zero gaps, the file ending after the last section; fills
 * offsets, lengths, file_size, section_count and all checksums. Returns a
 * malloc'd buffer. */
uint8_t *patch_serialize(const patch_file *f, size_t *out_size);

/* In-place repairs after raw byte edits. Section checksums are recomputed
 * only for sections that lie inside the buffer. */
void patch_fix_header_checksum(uint8_t *data);
void patch_fix_directory_checksum(uint8_t *data, size_t size);
void patch_fix_section_checksums(uint8_t *data, size_t size);
/* All three, in the order that makes each one cover the final bytes. */
void patch_fix_checksums(uint8_t *data, size_t size);

/* Pointer to directory entry i of a serialized file. */
uint8_t *patch_entry(uint8_t *data, uint32_t i);

/* A hand-made valid file: a solid cube of 2^depth voxels (leaf attribute
 * mode, one part), one node per level. At depth 12 its counts pass both
 * escape values, which no builder-made file of reasonable size does: the
 * only cheap way to get real counter overflow tables. Returns a malloc'd
 * buffer. */
uint8_t *patch_solid_cube(uint32_t depth, int per_pointer, size_t *out_size);

#endif
