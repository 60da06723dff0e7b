#include "file_patch.h"

#include <stdlib.h>
#include <string.h>

#define XXH_INLINE_ALL
#include <xxhash.h>

uint16_t patch_get16(const uint8_t *p) { return (uint16_t)(p[0] | p[1] << 8); }

uint32_t patch_get32(const uint8_t *p) {
    return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
}

uint64_t patch_get64(const uint8_t *p) {
    return (uint64_t)patch_get32(p) | (uint64_t)patch_get32(p + 4) << 32;
}

void patch_put16(uint8_t *p, uint16_t v) {
    p[0] = (uint8_t)v;
    p[1] = (uint8_t)(v >> 8);
}

void patch_put32(uint8_t *p, uint32_t v) {
    for (int i = 0; i < 4; i++) p[i] = (uint8_t)(v >> (8 * i));
}

void patch_put64(uint8_t *p, uint64_t v) {
    patch_put32(p, (uint32_t)v);
    patch_put32(p + 4, (uint32_t)(v >> 32));
}

uint64_t patch_xxh64(const void *data, size_t size) { return (uint64_t)XXH64(data, size, 0); }

uint8_t *patch_entry(uint8_t *data, uint32_t i) {
    return data + PATCH_HEADER_SIZE + (size_t)i * PATCH_ENTRY_SIZE;
}

static void *xmalloc(size_t n) {
    void *p = malloc(n ? n : 1);
    if (!p) abort();
    return p;
}

int patch_parse(patch_file *f, const void *data, size_t size) {
    const uint8_t *d = data;
    memset(f, 0, sizeof *f);
    if (size < PATCH_HEADER_SIZE) return -1;
    memcpy(f->header, d, PATCH_HEADER_SIZE);
    uint32_t count = patch_get32(d + PATCH_HDR_SECTION_COUNT);
    if (count > (size - PATCH_HEADER_SIZE) / PATCH_ENTRY_SIZE) return -1;
    f->sections = xmalloc(count * sizeof *f->sections);
    f->count = count;
    for (uint32_t i = 0; i < count; i++) {
        const uint8_t *e = d + PATCH_HEADER_SIZE + (size_t)i * PATCH_ENTRY_SIZE;
        patch_section *s = &f->sections[i];
        s->type = patch_get32(e + PATCH_DIR_TYPE);
        s->flags = patch_get32(e + PATCH_DIR_FLAGS);
        s->codec = patch_get32(e + PATCH_DIR_CODEC);
        s->param = patch_get32(e + PATCH_DIR_PARAM);
        s->decoded_length = patch_get64(e + PATCH_DIR_DECODED_LENGTH);
        uint64_t offset = patch_get64(e + PATCH_DIR_OFFSET);
        uint64_t length = patch_get64(e + PATCH_DIR_STORED_LENGTH);
        if (offset > size || length > size - offset) {
            f->count = i;
            patch_free(f);
            return -1;
        }
        s->length = (size_t)length;
        s->bytes = xmalloc(s->length);
        memcpy(s->bytes, d + offset, s->length);
    }
    return 0;
}

void patch_free(patch_file *f) {
    for (uint32_t i = 0; i < f->count; i++) free(f->sections[i].bytes);
    free(f->sections);
    memset(f, 0, sizeof *f);
}

int patch_find(const patch_file *f, uint32_t type, uint32_t param) {
    for (uint32_t i = 0; i < f->count; i++)
        if (f->sections[i].type == type && f->sections[i].param == param) return (int)i;
    return -1;
}

void patch_resize(patch_section *s, size_t length) {
    uint8_t *b = xmalloc(length);
    size_t keep = length < s->length ? length : s->length;
    memcpy(b, s->bytes, keep);
    memset(b + keep, 0, length - keep);
    free(s->bytes);
    s->bytes = b;
    s->length = length;
}

void patch_insert(patch_file *f, uint32_t at, uint32_t type, uint32_t flags, uint32_t param,
                  const void *bytes, size_t length) {
    patch_section *n = xmalloc((f->count + 1) * sizeof *n);
    /* An empty model has no sections array, and memcpy from NULL is
     * undefined even for zero bytes. */
    if (at) memcpy(n, f->sections, at * sizeof *n);
    if (f->count > at) memcpy(n + at + 1, f->sections + at, (f->count - at) * sizeof *n);
    patch_section *s = &n[at];
    memset(s, 0, sizeof *s);
    s->type = type;
    s->flags = flags;
    s->param = param;
    s->bytes = xmalloc(length);
    if (length) memcpy(s->bytes, bytes, length);
    s->length = length;
    s->decoded_length = length;
    free(f->sections);
    f->sections = n;
    f->count++;
}

void patch_remove(patch_file *f, uint32_t at) {
    free(f->sections[at].bytes);
    memmove(f->sections + at, f->sections + at + 1, (f->count - at - 1) * sizeof *f->sections);
    f->count--;
}

void patch_swap(patch_file *f, uint32_t a, uint32_t b) {
    patch_section t = f->sections[a];
    f->sections[a] = f->sections[b];
    f->sections[b] = t;
}

static size_t align64(size_t n) { return (n + 63) & ~(size_t)63; }

uint8_t *patch_serialize(const patch_file *f, size_t *out_size) {
    size_t pos = align64(PATCH_HEADER_SIZE + (size_t)f->count * PATCH_ENTRY_SIZE);
    size_t total = PATCH_HEADER_SIZE + (size_t)f->count * PATCH_ENTRY_SIZE;
    size_t *offsets = xmalloc(f->count * sizeof *offsets);
    for (uint32_t i = 0; i < f->count; i++) {
        offsets[i] = pos;
        total = pos + f->sections[i].length;
        pos = align64(total);
    }
    uint8_t *d = xmalloc(total);
    memset(d, 0, total);
    memcpy(d, f->header, PATCH_HEADER_SIZE);
    for (uint32_t i = 0; i < f->count; i++) {
        const patch_section *s = &f->sections[i];
        uint8_t *e = patch_entry(d, i);
        patch_put32(e + PATCH_DIR_TYPE, s->type);
        patch_put32(e + PATCH_DIR_FLAGS, s->flags);
        patch_put64(e + PATCH_DIR_OFFSET, offsets[i]);
        patch_put64(e + PATCH_DIR_STORED_LENGTH, s->length);
        patch_put64(e + PATCH_DIR_DECODED_LENGTH, s->codec == 0 ? s->length : s->decoded_length);
        patch_put32(e + PATCH_DIR_CODEC, s->codec);
        patch_put32(e + PATCH_DIR_PARAM, s->param);
        if (s->length) memcpy(d + offsets[i], s->bytes, s->length);
    }
    free(offsets);
    patch_put64(d + PATCH_HDR_FILE_SIZE, total);
    patch_put32(d + PATCH_HDR_SECTION_COUNT, f->count);
    patch_fix_checksums(d, total);
    *out_size = total;
    return d;
}

void patch_fix_header_checksum(uint8_t *data) {
    patch_put64(data + PATCH_HDR_HEADER_CHECKSUM, patch_xxh64(data, PATCH_HDR_HEADER_CHECKSUM));
}

/* The directory length comes from the header's section count, clipped to
 * the buffer so a test may fix a deliberately oversized directory. */
static size_t directory_length(const uint8_t *data, size_t size) {
    uint64_t n = (uint64_t)patch_get32(data + PATCH_HDR_SECTION_COUNT) * PATCH_ENTRY_SIZE;
    uint64_t room = size > PATCH_HEADER_SIZE ? size - PATCH_HEADER_SIZE : 0;
    return (size_t)(n < room ? n : room);
}

void patch_fix_directory_checksum(uint8_t *data, size_t size) {
    size_t n = directory_length(data, size);
    patch_put64(data + PATCH_HDR_DIRECTORY_CHECKSUM, patch_xxh64(data + PATCH_HEADER_SIZE, n));
}

void patch_fix_section_checksums(uint8_t *data, size_t size) {
    uint32_t count = (uint32_t)(directory_length(data, size) / PATCH_ENTRY_SIZE);
    for (uint32_t i = 0; i < count; i++) {
        uint8_t *e = patch_entry(data, i);
        uint64_t offset = patch_get64(e + PATCH_DIR_OFFSET);
        uint64_t length = patch_get64(e + PATCH_DIR_STORED_LENGTH);
        if (offset > size || length > size - offset) continue;
        patch_put64(e + PATCH_DIR_CHECKSUM, patch_xxh64(data + offset, (size_t)length));
    }
}

void patch_fix_checksums(uint8_t *data, size_t size) {
    patch_fix_section_checksums(data, size);
    patch_fix_directory_checksum(data, size);
    patch_fix_header_checksum(data);
}

uint8_t *patch_solid_cube(uint32_t depth, int per_pointer, size_t *out_size) {
    patch_file f;
    memset(&f, 0, sizeof f);
    uint8_t *h = f.header;
    memcpy(h, "\x89SVDAG\r\n\x1a\n", 10);
    patch_put16(h + PATCH_HDR_VERSION_MAJOR, 1);
    patch_put16(h + PATCH_HDR_VERSION_MINOR, 0);
    patch_put16(h + PATCH_HDR_HEADER_SIZE, 64);
    patch_put64(h + PATCH_HDR_DIRECTORY_OFFSET, 64);
    patch_put32(h + PATCH_HDR_ENTRY_SIZE, 48);
    patch_put64(h + PATCH_HDR_REQUIRED_FEATURES, per_pointer ? 3 : 1);
    uint64_t voxels = 1ull << (3 * depth);

    uint8_t gi[64] = {0};
    patch_put32(gi + 0, depth);
    patch_put32(gi + 4, depth - 1);
    patch_put32(gi + 8, per_pointer ? 1 : 0);
    patch_put64(gi + 16, voxels);
    patch_put64(gi + 24, voxels);
    patch_put32(gi + 44, 1);
    patch_insert(&f, 0, PATCH_GEOMETRY_INFO, 1, 0, gi, sizeof gi);

    uint8_t pt[48] = {0};
    patch_put32(pt, 1);
    patch_put64(pt + 8 + 8, voxels);
    patch_put64(pt + 8 + 24, voxels);
    patch_insert(&f, 1, PATCH_PART_TABLE, 1, 0, pt, sizeof pt);

    for (uint32_t level = 0; level + 2 < depth; level++) {
        uint64_t child = 1ull << (3 * (depth - level - 1));
        uint32_t words = per_pointer ? 17 : 9;
        uint64_t overflow[8][2];
        uint32_t ov = 0;
        uint32_t w[17] = {0};
        w[0] = 0xFF;
        if (per_pointer) {
            for (uint32_t k = 0; k < 8; k++) {
                uint64_t prefix = k * child;
                w[9 + k] = prefix >= 0xFFFFFFFFu ? 0xFFFFFFFFu : (uint32_t)prefix;
                if (prefix >= 0xFFFFFFFFu) {
                    overflow[ov][0] = 9 + k;
                    overflow[ov++][1] = prefix;
                }
            }
        } else {
            uint64_t count = 8 * child;
            w[0] |= (count >= 0xFFFFFFu ? 0xFFFFFFu : (uint32_t)count) << 8;
            if (count >= 0xFFFFFFu) {
                overflow[ov][0] = 0;
                overflow[ov++][1] = count;
            }
        }
        size_t payload = (4 * words + 7) & ~(size_t)7;
        size_t length = 16 + payload + 16 * ov;
        uint8_t *s = calloc(1, length);
        patch_put64(s, words);
        patch_put64(s + 8, ov);
        for (uint32_t i = 0; i < words; i++) patch_put32(s + 16 + 4 * i, w[i]);
        for (uint32_t i = 0; i < ov; i++) {
            patch_put64(s + 16 + payload + 16 * i, overflow[i][0]);
            patch_put64(s + 16 + payload + 16 * i + 8, overflow[i][1]);
        }
        patch_insert(&f, f.count, PATCH_GEOMETRY_LEVEL, 1, level, s, length);
        free(s);
    }
    uint8_t leaves[24] = {0};
    patch_put64(leaves, 1);
    patch_put64(leaves + 16, UINT64_MAX);
    patch_insert(&f, f.count, PATCH_GEOMETRY_LEVEL, 1, depth - 2, leaves, sizeof leaves);
    uint8_t *d = patch_serialize(&f, out_size);
    patch_free(&f);
    return d;
}
