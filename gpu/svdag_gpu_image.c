/* The decoded image of a file for the shared decoder (svdag_gpu_image.h):
 * sections decoded from zstd, and chunked coded streams whose chunks are
 * zstd frames (spec 9.3) rebuilt with plain chunks and a chunk index that
 * says so. */
/* svdag_expand_geometry_memory is in the experimental tier. */
#define SVDAG_EXPERIMENTAL
#include "svdag_gpu_image.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <zstd.h>

/* Byte offsets of the fields read or rewritten here (spec 3, 4, 9.2, 9.3). */
enum {
    HDR_DIRECTORY = 64,
    DIR_ENTRY = 48,
    DIR_TYPE = 0,
    DIR_OFFSET = 8,
    DIR_STORED_LENGTH = 16,
    DIR_DECODED_LENGTH = 24,
    DIR_CODEC = 32,
    SECTION_CHUNK_INDEX = 0x0038,
    SECTION_CODED_FIRST = 0x0030,
    SECTION_CODED_LAST = 0x0032,
    CSTR_HEADER = 32,
    CHUNK_INDEX_HEADER = 16,
    CHUNK_ENTRY = 56,
    CHUNK_OFFSET = 16,
    CHUNK_STORED_LENGTH = 24,
    CHUNK_DECODED_LENGTH = 32,
    CHUNK_CODEC = 40
};

static uint32_t load32(const uint8_t *p) {
    return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
}
static uint64_t load64(const uint8_t *p) {
    return (uint64_t)load32(p) | (uint64_t)load32(p + 4) << 32;
}
static void store32(uint8_t *p, uint32_t v) {
    for (int i = 0; i < 4; i++) p[i] = (uint8_t)(v >> (8 * i));
}
static void store64(uint8_t *p, uint64_t v) {
    for (int i = 0; i < 8; i++) p[i] = (uint8_t)(v >> (8 * i));
}

static svdag_result fail(svdag_error *e, svdag_result r, const char *message) {
    if (e) {
        memset(e, 0, sizeof *e);
        e->result = r;
        e->offset = UINT64_MAX;
        snprintf(e->message, sizeof e->message, "%s", message);
    }
    return r;
}

static uint64_t align64(uint64_t n) { return (n + 63u) & ~(uint64_t)63u; }
static uint64_t align8(uint64_t n) { return (n + 7u) & ~(uint64_t)7u; }

/* One section's bytes as the image will hold them. */
typedef struct part_bytes {
    svdag_section_info info;
    const uint8_t *data; /* NULL: not arrived (hidden in the image) */
    uint64_t size;
    uint8_t *owned;
    int rewritten; /* codec or chunk layout changed */
} part_bytes;

/* Rebuilds coded stream `stream` whose chunk index is `index` when any chunk
 * is a zstd frame: chunks decoded and packed at align8 offsets from 32, the
 * index's entries rewritten to match. The reader validated both sections
 * ([CHK-002] .. [CHK-006]) before, so the entries are trusted. */
static svdag_result unpack_chunks(part_bytes *index, part_bytes *stream, svdag_error *e) {
    uint64_t n = (index->size - CHUNK_INDEX_HEADER) / CHUNK_ENTRY;
    const uint8_t *entries = index->data + CHUNK_INDEX_HEADER;
    int any = 0;
    uint64_t total = CSTR_HEADER;
    for (uint64_t k = 0; k < n; k++) {
        const uint8_t *en = entries + k * CHUNK_ENTRY;
        if (load32(en + CHUNK_CODEC)) any = 1;
        total = align8(total) + load64(en + CHUNK_DECODED_LENGTH);
    }
    if (!any) return SVDAG_OK;
    uint8_t *new_index = malloc((size_t)index->size);
    uint8_t *new_stream = calloc(1, (size_t)total);
    if (!new_index || !new_stream) {
        free(new_index);
        free(new_stream);
        return fail(e, SVDAG_ERR_OUT_OF_MEMORY, "no memory for the unpacked chunks");
    }
    memcpy(new_index, index->data, (size_t)index->size);
    memcpy(new_stream, stream->data, CSTR_HEADER);
    uint64_t at = CSTR_HEADER;
    for (uint64_t k = 0; k < n; k++) {
        uint8_t *en = new_index + CHUNK_INDEX_HEADER + k * CHUNK_ENTRY;
        uint64_t offset = load64(en + CHUNK_OFFSET), stored = load64(en + CHUNK_STORED_LENGTH);
        uint64_t decoded = load64(en + CHUNK_DECODED_LENGTH);
        at = align8(at);
        if (load32(en + CHUNK_CODEC)) {
            size_t got = ZSTD_decompress(new_stream + at, (size_t)decoded, stream->data + offset,
                                         (size_t)stored);
            if (ZSTD_isError(got) || got != decoded) {
                free(new_index);
                free(new_stream);
                return fail(e, SVDAG_ERR_CODEC, "a zstd chunk failed to decode [CHK-004]");
            }
        } else {
            memcpy(new_stream + at, stream->data + offset, (size_t)stored);
        }
        store64(en + CHUNK_OFFSET, at);
        store64(en + CHUNK_STORED_LENGTH, decoded);
        store32(en + CHUNK_CODEC, 0);
        at += decoded;
    }
    free(index->owned);
    index->owned = new_index;
    index->data = new_index;
    index->rewritten = 1;
    free(stream->owned);
    stream->owned = new_stream;
    stream->data = new_stream;
    stream->size = total;
    stream->rewritten = 1;
    return SVDAG_OK;
}

static void free_parts(part_bytes *parts, uint32_t n) {
    for (uint32_t i = 0; i < n; i++) free(parts[i].owned);
    free(parts);
}

#define FEATURE_CODED_GEOMETRY (1ull << 5) /* spec 3.2 */

static svdag_result image_build(const svdag_reader *reader, const void *file, size_t size,
                                svdag_gpu_image *out, svdag_error *e);

/* Coded geometry (spec 7.5) reaches the shaders as the DAG the host
 * rebuilt: the file is expanded into DAG level sections first. */
svdag_result svdag_gpu_image_build(const svdag_reader *reader, const void *file, size_t size,
                                   svdag_gpu_image *out, svdag_error *e) {
    svdag_info info = {.struct_size = sizeof info};
    memset(out, 0, sizeof *out);
    svdag_result r = svdag_reader_info(reader, &info);
    if (r || !(info.required_features & FEATURE_CODED_GEOMETRY) ||
        svdag_reader_available_levels(reader) < info.level_count)
        return image_build(reader, file, size, out, e);
    void *expanded = NULL;
    size_t expanded_size = 0;
    r = svdag_expand_geometry_memory(reader, NULL, &expanded, &expanded_size, e);
    if (r) return r;
    svdag_read_options o = {.struct_size = sizeof o};
    o.skip_checksums = 1; /* made here, from a verified reader */
    svdag_reader *dag = NULL;
    r = svdag_reader_open_memory(expanded, expanded_size, &o, &dag, e);
    if (!r) r = image_build(dag, expanded, expanded_size, out, e);
    if (!r && !out->owned) {
        /* The image borrows the expanded bytes: it takes a copy it owns. */
        out->owned = malloc(expanded_size ? expanded_size : 1);
        if (!out->owned)
            r = fail(e, SVDAG_ERR_OUT_OF_MEMORY, "no memory for the image");
        else
            memcpy(out->owned, expanded, expanded_size);
        out->data = out->owned;
    }
    svdag_reader_close(dag);
    svdag_buffer_free(NULL, expanded, expanded_size);
    if (r) svdag_gpu_image_free(out);
    return r;
}

static svdag_result image_build(const svdag_reader *reader, const void *file, size_t size,
                                svdag_gpu_image *out, svdag_error *e) {
    memset(out, 0, sizeof *out);
    svdag_info info = {.struct_size = sizeof info};
    svdag_result r = svdag_reader_info(reader, &info);
    if (r) return fail(e, r, "the reader has no geometry-info yet");
    const uint8_t *bytes = file;
    uint64_t directory_end = HDR_DIRECTORY + (uint64_t)DIR_ENTRY * info.section_count;
    if (directory_end > size) return fail(e, SVDAG_ERR_TRUNCATED, "the directory has not arrived");
    part_bytes *parts = calloc(info.section_count ? info.section_count : 1, sizeof *parts);
    if (!parts) return fail(e, SVDAG_ERR_OUT_OF_MEMORY, "no memory");
    int rewrite = !svdag_reader_is_complete(reader);
    /* The image hands stream bytes to decoders that trust them: each
     * stream the reader holds is decoded and checked first (the reader
     * does that on first use). A prefix reader lacks the later ones. */
    for (uint32_t s = 0; s < info.attribute_stream_count && !r; s++) {
        svdag_attribute_stream_info si = {.struct_size = sizeof si};
        svdag_result sr = svdag_reader_attribute_stream(reader, s, &si);
        if (sr != SVDAG_OK && sr != SVDAG_ERR_NOT_AVAILABLE) {
            /* The rule and offset of the problem, where the reader has them. */
            if (!e || svdag_reader_validate(reader, e) != sr)
                fail(e, sr, "an attribute stream is broken");
            r = sr;
        }
    }
    for (uint32_t i = 0; i < info.section_count && !r; i++) {
        part_bytes *pb = &parts[i];
        pb->info.struct_size = sizeof pb->info;
        if ((r = svdag_reader_section(reader, i, &pb->info))) break;
        const svdag_section_info *s = &pb->info;
        if (s->offset + s->stored_length > size) continue; /* not arrived yet (a prefix) */
        if (s->codec == SVDAG_CODEC_ZSTD) {
            pb->owned = malloc(s->decoded_length ? (size_t)s->decoded_length : 1);
            if (!pb->owned) {
                r = fail(e, SVDAG_ERR_OUT_OF_MEMORY, "no memory for a decoded section");
                break;
            }
            size_t got = ZSTD_decompress(pb->owned, (size_t)s->decoded_length, bytes + s->offset,
                                         (size_t)s->stored_length);
            if (ZSTD_isError(got) || got != s->decoded_length) {
                r = fail(e, SVDAG_ERR_CODEC, "a zstd section failed to decode [DIR-003]");
                break;
            }
            pb->data = pb->owned;
            pb->size = s->decoded_length;
            pb->rewritten = 1;
        } else {
            /* Unknown codecs are copied as they are: the decoders see the
             * codec field and treat the section as absent. */
            pb->data = bytes + s->offset;
            pb->size = s->stored_length;
        }
    }
    /* Chunk indexes come right before their stream [CHK-001]; one of an
     * unknown codec, or of a stream of one, is skipped with its stream
     * [DIR-004], as the reader skips them. */
    for (uint32_t i = 0; i + 1 < info.section_count && !r; i++) {
        part_bytes *ix = &parts[i], *st = &parts[i + 1];
        if (ix->info.type != SECTION_CHUNK_INDEX || !ix->data || !st->data ||
            ix->info.codec > SVDAG_CODEC_ZSTD || st->info.codec > SVDAG_CODEC_ZSTD ||
            st->info.type < SECTION_CODED_FIRST || st->info.type > SECTION_CODED_LAST ||
            ix->info.param != st->info.param || ix->size < CHUNK_INDEX_HEADER)
            continue;
        r = unpack_chunks(ix, st, e);
    }
    for (uint32_t i = 0; i < info.section_count && !r; i++)
        if (parts[i].rewritten || !parts[i].data) rewrite = 1;
    /* The decoder reads whole aligned words, also for the last bytes of a
     * stream that ends the file unaligned: such a file is copied so that
     * its image ends on a multiple of 64 bytes. */
    if (size % 8 != 0) rewrite = 1;
    if (r) {
        free_parts(parts, info.section_count);
        return r;
    }
    if (!rewrite) {
        free_parts(parts, info.section_count);
        out->data = file;
        out->size = size;
        return SVDAG_OK;
    }
    uint64_t total = align64(directory_end);
    for (uint32_t i = 0; i < info.section_count; i++) total = align64(total + parts[i].size);
    uint8_t *img = total <= SIZE_MAX ? calloc(1, (size_t)total) : NULL;
    if (!img) {
        free_parts(parts, info.section_count);
        return fail(e, SVDAG_ERR_OUT_OF_MEMORY, "no memory for the decoded image");
    }
    memcpy(img, file, (size_t)directory_end);
    uint64_t at = align64(directory_end);
    for (uint32_t i = 0; i < info.section_count; i++) {
        part_bytes *pb = &parts[i];
        uint8_t *entry = img + HDR_DIRECTORY + (size_t)DIR_ENTRY * i;
        if (!pb->data) {
            store32(entry + DIR_TYPE, 0);
            continue;
        }
        memcpy(img + at, pb->data, (size_t)pb->size);
        store64(entry + DIR_OFFSET, at);
        if (pb->rewritten) {
            store32(entry + DIR_CODEC, SVDAG_CODEC_NONE);
            store64(entry + DIR_STORED_LENGTH, pb->size);
            store64(entry + DIR_DECODED_LENGTH, pb->size);
        }
        at = align64(at + pb->size);
    }
    free_parts(parts, info.section_count);
    out->data = img;
    out->size = (size_t)total;
    out->owned = img;
    return SVDAG_OK;
}

void svdag_gpu_image_free(svdag_gpu_image *image) {
    if (!image) return;
    free(image->owned);
    memset(image, 0, sizeof *image);
}
