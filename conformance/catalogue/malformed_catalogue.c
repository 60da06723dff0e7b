/* The malicious-file catalogue (malformed_catalogue.h): the base files,
 * the cases that need code to make, and the table of all cases. */
#define _POSIX_C_SOURCE 200809L

#include "malformed_catalogue.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "file_patch.h"

#define MIB (1024u * 1024u)

/* Deterministic PRNG (splitmix64), so the files are the same every run. */
static uint64_t malformed_rand(uint64_t *state) {
    uint64_t z = (*state += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

/* ---- valid base files -------------------------------------------------- */

static const char *const base_names[MALFORMED_BASE_COUNT] = {
    "rgb", "zstd", "lod", "parts", "plain", "small", "cube-node", "cube-pointer", "coded"};

const char *svdag_malformed_base_name(svdag_malformed_base base) {
    return (unsigned)base < MALFORMED_BASE_COUNT ? base_names[base] : "unknown";
}


/* Blobs of nearby voxels make shared subtrees and nodes of every fill. */
static void make_voxels(uint64_t seed, uint32_t depth, size_t n, uint32_t *xyz, uint8_t *rgb) {
    uint32_t size = 1u << depth, cx = 0, cy = 0, cz = 0;
    for (size_t i = 0; i < n; i++) {
        if (i % 128 == 0) {
            cx = (uint32_t)(malformed_rand(&seed) % size);
            cy = (uint32_t)(malformed_rand(&seed) % size);
            cz = (uint32_t)(malformed_rand(&seed) % size);
        }
        xyz[3 * i] = (cx + (uint32_t)(malformed_rand(&seed) % 8)) % size;
        xyz[3 * i + 1] = (cy + (uint32_t)(malformed_rand(&seed) % 8)) % size;
        xyz[3 * i + 2] = (cz + (uint32_t)(malformed_rand(&seed) % 8)) % size;
        uint64_t c = malformed_rand(&seed);
        memcpy(rgb + 3 * i, &c, 3);
    }
}

static uint8_t *build_as(const svdag_builder_options *o, svdag_codec codec,
                         svdag_geometry_form geometry, size_t n, int parts, int metadata,
                         size_t *out_size) {
    svdag_builder *b = NULL;
    if (svdag_builder_create(o, &b) != SVDAG_OK) return NULL;
    uint32_t *xyz = malloc(n * 12);
    uint8_t *rgb = malloc(n * 3);
    make_voxels(42, o->depth, n, xyz, rgb);
    const void *attributes = o->attribute.channel_count ? rgb : NULL;
    svdag_result res = SVDAG_OK;
    if (parts) {
        uint32_t p0 = 0, p1 = 0;
        res = svdag_builder_add_part(b, o->depth, &p0);
        if (!res) res = svdag_builder_add_part(b, o->depth - 2, &p1);
        if (!res) res = svdag_builder_add_voxels(b, p0, xyz, attributes, n / 2);
        /* The small part reuses coordinates folded into its grid. */
        for (size_t i = n / 2; i < n; i++)
            for (int a = 0; a < 3; a++) xyz[3 * i + a] &= (1u << (o->depth - 2)) - 1;
        if (!res)
            res = svdag_builder_add_voxels(b, p1, xyz + 3 * (n / 2),
                                           attributes ? rgb + 3 * (n / 2) : NULL, n - n / 2);
    } else {
        res = svdag_builder_add_voxels(b, 0, xyz, attributes, n);
    }
    if (!res && metadata) {
        res = svdag_builder_set_metadata(b, "svdag.generator", "test_malformed");
        if (!res) res = svdag_builder_set_metadata(b, "svdag.units", "m");
        if (!res) res = svdag_builder_set_metadata(b, "svdag.voxel_size", "0.5 0.5 0.5");
    }
    void *data = NULL;
    size_t size = 0;
    svdag_write_options w = {.struct_size = sizeof w};
    w.codec = codec;
    w.geometry = geometry;
    if (!res) res = svdag_builder_write_memory(b, &w, &data, &size, NULL);
    free(xyz);
    free(rgb);
    uint8_t *copy = NULL;
    if (!res) {
        copy = malloc(size);
        memcpy(copy, data, size);
        *out_size = size;
    }
    svdag_buffer_free(NULL, data, size);
    svdag_builder_destroy(b);
    return copy;
}

static uint8_t *build(const svdag_builder_options *o, svdag_codec codec, size_t n, int parts,
                      int metadata, size_t *out_size) {
    return build_as(o, codec, SVDAG_GEOMETRY_DAG, n, parts, metadata, out_size);
}

uint8_t *svdag_malformed_base_file(svdag_malformed_base kind, size_t *out_size) {
    svdag_builder_options o = {.struct_size = sizeof o};
    o.depth = 8;
    o.attribute.channel_count = 3;
    o.attribute.channel_type = SVDAG_CHANNEL_U8;
    o.attribute.semantic = SVDAG_SEMANTIC_COLOR_SRGB;
    switch (kind) {
    case MALFORMED_BASE_RGB: return build(&o, SVDAG_CODEC_NONE, 2000, 0, 1, out_size);
    case MALFORMED_BASE_ZSTD: return build(&o, SVDAG_CODEC_ZSTD, 2000, 0, 1, out_size);
    case MALFORMED_BASE_LOD:
        o.counters = SVDAG_COUNTERS_PER_POINTER;
        o.attribute_mode = SVDAG_ATTRIBUTES_LOD;
        return build(&o, SVDAG_CODEC_NONE, 1000, 0, 0, out_size);
    case MALFORMED_BASE_PARTS: return build(&o, SVDAG_CODEC_NONE, 1200, 1, 0, out_size);
    case MALFORMED_BASE_PLAIN:
        o.counters = SVDAG_COUNTERS_NONE;
        memset(&o.attribute, 0, sizeof o.attribute);
        return build(&o, SVDAG_CODEC_NONE, 1000, 0, 0, out_size);
    case MALFORMED_BASE_SMALL: o.depth = 6; return build(&o, SVDAG_CODEC_NONE, 200, 0, 1, out_size);
    case MALFORMED_BASE_CUBE_NODE: return patch_solid_cube(12, 0, out_size);
    case MALFORMED_BASE_CUBE_POINTER: return patch_solid_cube(12, 1, out_size);
    case MALFORMED_BASE_CODED:
        return build_as(&o, SVDAG_CODEC_NONE, SVDAG_GEOMETRY_TRANSPORT, 2000, 0, 1, out_size);
    }
    return NULL;
}

/* ---- navigating a model ------------------------------------------------ */

typedef struct base {
    patch_file f;
    int per_pointer, no_counters;
    uint32_t depth, level_count;
} base;

static base open_base(svdag_malformed_base kind) {
    base b;
    memset(&b, 0, sizeof b);
    size_t size = 0;
    uint8_t *d = svdag_malformed_base_file(kind, &size);
    if (!d || patch_parse(&b.f, d, size) != 0) {
        fprintf(stderr, "cannot make base file %d\n", (int)kind);
        abort();
    }
    free(d);
    int gi = patch_find(&b.f, PATCH_GEOMETRY_INFO, 0);
    const uint8_t *g = b.f.sections[gi].bytes;
    b.depth = patch_get32(g);
    b.level_count = patch_get32(g + 4);
    b.per_pointer = patch_get32(g + 8) == 1;
    b.no_counters = patch_get32(g + 8) == 2;
    return b;
}

static uint8_t *close_base(base *b, size_t *out_size) {
    uint8_t *d = patch_serialize(&b->f, out_size);
    patch_free(&b->f);
    return d;
}

static patch_section *section(base *b, uint32_t type, uint32_t param) {
    int i = patch_find(&b->f, type, param);
    if (i < 0) {
        fprintf(stderr, "base file has no section 0x%04x/%u\n", type, param);
        abort();
    }
    return &b->f.sections[i];
}

static patch_section *level(base *b, uint32_t l) { return section(b, PATCH_GEOMETRY_LEVEL, l); }
static uint64_t item_count(const patch_section *s) { return patch_get64(s->bytes); }
static uint32_t word(const patch_section *s, uint64_t w) {
    return patch_get32(s->bytes + 16 + 4 * w);
}
static void set_word(patch_section *s, uint64_t w, uint32_t v) {
    patch_put32(s->bytes + 16 + 4 * w, v);
}
static uint64_t node_words(const base *b, uint32_t header) {
    uint32_t n = (uint32_t)__builtin_popcount(header & 0xFFu);
    return b->per_pointer ? 1 + 2 * (uint64_t)n : 1 + (uint64_t)n;
}
/* Word offset of the k-th node of a node level, or of its last node when
 * the level has fewer. */
static uint64_t nth_node(const base *b, const patch_section *s, uint64_t k) {
    uint64_t w = 0;
    for (uint64_t i = 0; i < k; i++) {
        uint64_t next = w + node_words(b, word(s, w));
        if (next >= item_count(s)) break;
        w = next;
    }
    return w;
}
/* First node with exactly n children (n = 0: any), or UINT64_MAX. */
static uint64_t node_with_children(const base *b, const patch_section *s, uint32_t n) {
    for (uint64_t w = 0; w < item_count(s); w += node_words(b, word(s, w)))
        if (!n || (uint32_t)__builtin_popcount(word(s, w) & 0xFFu) == n) return w;
    return UINT64_MAX;
}

/* What a raw edit repairs afterwards. A header-only edit must not rerun
 * the section checksums: with a damaged section count those would be
 * written into whatever bytes follow the real directory. */

typedef void (*raw_edit)(uint8_t *data, size_t size);
static uint8_t *raw_patched(svdag_malformed_base kind, raw_edit edit, svdag_malformed_fix fix,
                            size_t *out_size) {
    uint8_t *d = svdag_malformed_base_file(kind, out_size);
    edit(d, *out_size);
    if (fix == MALFORMED_FIX_ALL) patch_fix_checksums(d, *out_size);
    if (fix == MALFORMED_FIX_DIRECTORY) patch_fix_directory_checksum(d, *out_size);
    if (fix == MALFORMED_FIX_HEADER || fix == MALFORMED_FIX_DIRECTORY) patch_fix_header_checksum(d);
    return d;
}

/* -- container and header -- */

static uint8_t *png_file_is_not_svdag_bytes(size_t *size) {
    static const uint8_t png[] = {
        0x89, 'P', 'N', 'G', 0x0D, 0x0A, 0x1A, 0x0A, 0,    0, 0, 0x0D, 'I',  'H',  'D',  'R', 0, 0,
        0,    1,   0,   0,   0,    1,    8,    2,    0,    0, 0, 0x90, 0x77, 0x53, 0xDE, 0,   0, 0,
        0,    'I', 'E', 'N', 'D',  0xAE, 0x42, 0x60, 0x82, 0, 0, 0,    0,    0,    0,    0,   0, 0,
        0,    0,   0,   0,   0,    0,    0,    0,    0,    0, 0, 0,    0,    0,    0,    0};
    *size = sizeof png;
    uint8_t *d = malloc(sizeof png);
    memcpy(d, png, sizeof png);
    return d;
}

static uint8_t *crlf_translated_identifier_is_transfer_damage_bytes(size_t *size) {
    uint8_t *d = svdag_malformed_base_file(MALFORMED_BASE_RGB, size);
    /* A text-mode transfer turns "\r\n" at bytes 6-7 into "\n". */
    memmove(d + 6, d + 7, *size - 7);
    (*size)--;
    return d;
}

static void strip_high_bit(uint8_t *d, size_t n) {
    for (size_t i = 0; i < n; i++) d[i] &= 0x7F;
}
static uint8_t *seven_bit_identifier_is_transfer_damage_bytes(size_t *size) {
    return raw_patched(MALFORMED_BASE_RGB, strip_high_bit, MALFORMED_FIX_NONE, size);
}

static uint8_t *trailing_bytes_after_file_size_are_malformed_bytes(size_t *size) {
    uint8_t *d = svdag_malformed_base_file(MALFORMED_BASE_RGB, size);
    d = realloc(d, *size + 1);
    d[(*size)++] = 0;
    return d;
}

/* Zero bytes after the last section, counted in file_size: covered by no
 * checksum, so they must not exist at all. */
static uint8_t *bytes_after_the_last_section_are_malformed_bytes(size_t *size) {
    uint8_t *d = svdag_malformed_base_file(MALFORMED_BASE_RGB, size);
    d = realloc(d, *size + 64);
    memset(d + *size, 0, 64);
    *size += 64;
    patch_put64(d + PATCH_HDR_FILE_SIZE, *size);
    patch_fix_header_checksum(d);
    return d;
}

static void flip_directory_byte(uint8_t *d, size_t n) {
    (void)n;
    patch_entry(d, 1)[PATCH_DIR_PARAM] ^= 0x01;
}
static uint8_t *directory_checksum_mismatch_is_detected_bytes(size_t *size) {
    uint8_t *d = svdag_malformed_base_file(MALFORMED_BASE_RGB, size);
    flip_directory_byte(d, *size);
    patch_fix_header_checksum(d); /* only the directory checksum is left wrong */
    return d;
}

/* -- directory -- */

static uint8_t *reserved_section_flag_bits_are_malformed_bytes(size_t *size) {
    base b = open_base(MALFORMED_BASE_RGB);
    section(&b, PATCH_GEOMETRY_INFO, 0)->flags |= 2;
    return close_base(&b, size);
}

static uint8_t *required_section_flagged_optional_is_malformed_bytes(size_t *size) {
    base b = open_base(MALFORMED_BASE_RGB);
    level(&b, 0)->flags = 0;
    return close_base(&b, size);
}

static void misalign_level_0(uint8_t *d, size_t n) {
    (void)n;
    uint32_t count = patch_get32(d + PATCH_HDR_SECTION_COUNT);
    for (uint32_t i = 0; i < count; i++) {
        uint8_t *e = patch_entry(d, i);
        if (patch_get32(e + PATCH_DIR_TYPE) == PATCH_GEOMETRY_LEVEL) {
            patch_put64(e + PATCH_DIR_OFFSET, patch_get64(e + PATCH_DIR_OFFSET) + 8);
            return;
        }
    }
}
static uint8_t *misaligned_section_is_malformed_bytes(size_t *size) {
    return raw_patched(MALFORMED_BASE_RGB, misalign_level_0, MALFORMED_FIX_DIRECTORY, size);
}

/* The part table starts where geometry-info starts. */
static void overlap_part_table(uint8_t *d, size_t n) {
    (void)n;
    uint32_t count = patch_get32(d + PATCH_HDR_SECTION_COUNT);
    uint64_t geometry_offset = 0;
    for (uint32_t i = 0; i < count; i++) {
        uint8_t *e = patch_entry(d, i);
        uint32_t type = patch_get32(e + PATCH_DIR_TYPE);
        if (type == PATCH_GEOMETRY_INFO) geometry_offset = patch_get64(e + PATCH_DIR_OFFSET);
        if (type == PATCH_PART_TABLE) patch_put64(e + PATCH_DIR_OFFSET, geometry_offset);
    }
}
static uint8_t *overlapping_sections_are_malformed_bytes(size_t *size) {
    return raw_patched(MALFORMED_BASE_RGB, overlap_part_table, MALFORMED_FIX_DIRECTORY, size);
}

static void last_section_terabyte(uint8_t *d, size_t n) {
    (void)n;
    uint8_t *e = patch_entry(d, patch_get32(d + PATCH_HDR_SECTION_COUNT) - 1);
    patch_put64(e + PATCH_DIR_STORED_LENGTH, 1ull << 40);
    patch_put64(e + PATCH_DIR_DECODED_LENGTH, 1ull << 40);
}
static uint8_t *section_length_of_a_terabyte_is_out_of_bounds_bytes(size_t *size) {
    return raw_patched(MALFORMED_BASE_RGB, last_section_terabyte, MALFORMED_FIX_DIRECTORY, size);
}

static uint8_t *uncompressed_section_with_other_decoded_length_is_malformed_bytes(size_t *size) {
    base b = open_base(MALFORMED_BASE_RGB);
    patch_section *s = level(&b, 2);
    s->codec = 0;
    uint8_t *d = close_base(&b, size);
    uint32_t count = patch_get32(d + PATCH_HDR_SECTION_COUNT);
    for (uint32_t i = 0; i < count; i++) {
        uint8_t *e = patch_entry(d, i);
        if (patch_get32(e + PATCH_DIR_TYPE) == PATCH_GEOMETRY_LEVEL &&
            patch_get32(e + PATCH_DIR_PARAM) == 2)
            patch_put64(e + PATCH_DIR_DECODED_LENGTH, patch_get64(e + PATCH_DIR_STORED_LENGTH) * 2);
    }
    patch_fix_checksums(d, *size);
    return d;
}

static uint8_t *unknown_codec_in_a_required_section_is_unsupported_bytes(size_t *size) {
    base b = open_base(MALFORMED_BASE_RGB);
    patch_section *s = level(&b, 1);
    s->codec = 7;
    s->decoded_length = s->length;
    return close_base(&b, size);
}

static uint8_t *unknown_codec_in_an_optional_section_is_skipped_bytes(size_t *size) {
    base b = open_base(MALFORMED_BASE_RGB);
    patch_section *s = section(&b, PATCH_METADATA, 0);
    s->codec = 7;
    s->decoded_length = 3 * s->length;
    return close_base(&b, size);
}

/* First zstd-coded section of a model, for the codec cases. */
static patch_section *zstd_section(base *b) {
    for (uint32_t i = 0; i < b->f.count; i++)
        if (b->f.sections[i].codec == 1) return &b->f.sections[i];
    fprintf(stderr, "the zstd base file has no compressed section\n");
    abort();
}

static uint8_t *zstd_decoded_length_of_a_terabyte_is_refused_bytes(size_t *size) {
    base b = open_base(MALFORMED_BASE_ZSTD);
    zstd_section(&b)->decoded_length = 1ull << 40;
    return close_base(&b, size);
}

static uint8_t *zstd_decoded_length_other_than_the_frame_is_a_codec_error_bytes(size_t *size) {
    base b = open_base(MALFORMED_BASE_ZSTD);
    zstd_section(&b)->decoded_length += 1;
    return close_base(&b, size);
}

/* A hand-written zstd frame with no content size in its header and a
 * single 8-byte RLE block, in a section that claims 8 GiB of decoded data:
 * below the default 16 GiB limit, and nothing in the frame header
 * contradicts it. No zstd frame can expand more than 32768-fold (an RLE
 * block of 128 KiB takes 4 bytes), so the claim is refutable from the
 * stored length alone, before any allocation. */
static uint8_t *zstd_frame_without_content_size_cannot_claim_gigabytes_bytes(size_t *size) {
    base b = open_base(MALFORMED_BASE_ZSTD);
    patch_section *s = zstd_section(&b);
    static const uint8_t frame[] = {
        0x28, 0xB5, 0x2F, 0xFD, /* magic */
        0x00,                   /* frame header: no content size, not single segment */
        0x50,                   /* window descriptor: 1 MiB */
        0x43, 0x00, 0x00,       /* last block, RLE, 8 bytes */
        0x00                    /* the byte repeated */
    };
    patch_resize(s, sizeof frame);
    memcpy(s->bytes, frame, sizeof frame);
    s->decoded_length = 8ull << 30;
    return close_base(&b, size);
}

static uint8_t *zstd_garbage_is_a_codec_error_bytes(size_t *size) {
    base b = open_base(MALFORMED_BASE_ZSTD);
    patch_section *s = zstd_section(&b);
    uint64_t seed = 7;
    for (size_t i = 4; i < s->length; i++) s->bytes[i] = (uint8_t)malformed_rand(&seed);
    return close_base(&b, size);
}

static uint8_t *section_checksum_mismatch_is_detected_bytes(size_t *size) {
    uint8_t *d = svdag_malformed_base_file(MALFORMED_BASE_RGB, size);
    uint8_t *e = patch_entry(d, 3);
    d[patch_get64(e + PATCH_DIR_OFFSET) + 20] ^= 0x04;
    return d;
}

static uint8_t *unknown_required_section_is_refused_bytes(size_t *size) {
    base b = open_base(MALFORMED_BASE_RGB);
    static const uint8_t payload[40] = {1, 2, 3};
    patch_insert(&b.f, b.f.count, 0x8001, 1, 0, payload, sizeof payload);
    return close_base(&b, size);
}

static uint8_t *unknown_optional_section_is_skipped_bytes(size_t *size) {
    base b = open_base(MALFORMED_BASE_RGB);
    static const uint8_t payload[40] = {1, 2, 3};
    patch_insert(&b.f, b.f.count, 0x8001, 0, 0, payload, sizeof payload);
    return close_base(&b, size);
}

/* ---- chunk indexes of streams a reader skips [CHK-001] ---------------- */

#define CHUNK_INDEX_TYPE 0x0038u
#define COLOR_NATIVE_TYPE 0x0032u
/* Not defined by this version: where a later one could put a colour
 * codec, whose stream would come with a chunk index as 0x0030-0x0032 do. */
#define LATER_STREAM_TYPE 0x0033u

/* The voxels of MALFORMED_BASE_RGB with their colours in a chunked
 * native stream: a chunk index section (0x0038), then the stream. */
static base open_chunked(void) {
    svdag_builder_options o = {.struct_size = sizeof o};
    o.depth = 8;
    o.attribute.channel_count = 3;
    o.attribute.channel_type = SVDAG_CHANNEL_U8;
    o.attribute.semantic = SVDAG_SEMANTIC_COLOR_SRGB;
    svdag_color_encode_options color = {.struct_size = sizeof color};
    color.codec = SVDAG_COLOR_NATIVE;
    color.chunk_elements = 1;
    o.color = &color;
    base b;
    memset(&b, 0, sizeof b);
    size_t size = 0;
    uint8_t *d = build(&o, SVDAG_CODEC_NONE, 2000, 0, 1, &size);
    if (!d || patch_parse(&b.f, d, size) != 0 || patch_find(&b.f, CHUNK_INDEX_TYPE, 0) < 0 ||
        patch_find(&b.f, COLOR_NATIVE_TYPE, 0) < 0) {
        fprintf(stderr, "cannot make the chunked base file\n");
        abort();
    }
    free(d);
    return b;
}

/* A stream of a type this version does not define, optional, after its
 * chunk index: both are skipped [DIR-006], the rest of the file read. */
static uint8_t *chunk_index_of_an_unknown_optional_section_is_skipped_bytes(size_t *size) {
    base b = open_chunked();
    section(&b, COLOR_NATIVE_TYPE, 0)->type = LATER_STREAM_TYPE;
    return close_base(&b, size);
}

/* The same stream flagged required: refused for the stream [DIR-006],
 * not for its index [CHK-001]. */
static uint8_t *chunk_index_of_an_unknown_required_section_is_refused_bytes(size_t *size) {
    base b = open_chunked();
    patch_section *s = section(&b, COLOR_NATIVE_TYPE, 0);
    s->type = LATER_STREAM_TYPE;
    s->flags = 1;
    return close_base(&b, size);
}

/* A chunk index with a section codec this version does not define: it is
 * skipped [DIR-004], and with it the stream it indexes, which cannot be
 * decoded without it (listed, not decodable); the geometry is read. */
static uint8_t *chunk_index_with_an_unknown_codec_is_skipped_with_its_stream_bytes(size_t *size) {
    base b = open_chunked();
    patch_section *s = section(&b, CHUNK_INDEX_TYPE, 0);
    s->codec = 7;
    s->decoded_length = s->length;
    return close_base(&b, size);
}

/* A chunked stream whose own section codec is unknown: skipped [DIR-004],
 * and its chunk index with it. */
static uint8_t *chunked_stream_with_an_unknown_codec_is_skipped_with_its_index_bytes(size_t *size) {
    base b = open_chunked();
    patch_section *s = section(&b, COLOR_NATIVE_TYPE, 0);
    s->codec = 7;
    s->decoded_length = s->length;
    /* Its index is no longer right for it: what a reader that skips the
     * stream must not check. */
    patch_section *ci = section(&b, CHUNK_INDEX_TYPE, 0);
    patch_put64(ci->bytes + 8, patch_get64(ci->bytes + 8) + 1);
    return close_base(&b, size);
}

static uint8_t *second_geometry_info_is_malformed_bytes(size_t *size) {
    base b = open_base(MALFORMED_BASE_RGB);
    int gi = patch_find(&b.f, PATCH_GEOMETRY_INFO, 0);
    patch_section copy = b.f.sections[gi];
    patch_insert(&b.f, (uint32_t)gi + 1, copy.type, copy.flags, copy.param, copy.bytes,
                 copy.length);
    return close_base(&b, size);
}

static uint8_t *part_table_before_geometry_info_is_out_of_order_bytes(size_t *size) {
    base b = open_base(MALFORMED_BASE_RGB);
    patch_swap(&b.f, (uint32_t)patch_find(&b.f, PATCH_GEOMETRY_INFO, 0),
               (uint32_t)patch_find(&b.f, PATCH_PART_TABLE, 0));
    return close_base(&b, size);
}

static uint8_t *levels_out_of_order_are_malformed_bytes(size_t *size) {
    base b = open_base(MALFORMED_BASE_RGB);
    patch_swap(&b.f, (uint32_t)patch_find(&b.f, PATCH_GEOMETRY_LEVEL, 1),
               (uint32_t)patch_find(&b.f, PATCH_GEOMETRY_LEVEL, 2));
    return close_base(&b, size);
}

static uint8_t *missing_part_table_is_malformed_bytes(size_t *size) {
    base b = open_base(MALFORMED_BASE_RGB);
    patch_remove(&b.f, (uint32_t)patch_find(&b.f, PATCH_PART_TABLE, 0));
    return close_base(&b, size);
}

/* Byte `which` of the gaps (0: the first gap byte after the directory). */
static int poke_gap(uint8_t *d, size_t n, int between_sections) {
    uint32_t count = patch_get32(d + PATCH_HDR_SECTION_COUNT);
    uint64_t end = PATCH_HEADER_SIZE + (uint64_t)count * PATCH_ENTRY_SIZE;
    for (uint32_t i = 0; i < count; i++) {
        uint8_t *e = patch_entry(d, i);
        uint64_t offset = patch_get64(e + PATCH_DIR_OFFSET);
        if (offset > end && (i > 0) == between_sections && end < n) {
            d[end + (offset - end) / 2] = 0x20;
            return 1;
        }
        end = offset + patch_get64(e + PATCH_DIR_STORED_LENGTH);
    }
    return 0;
}
static uint8_t *non_zero_padding_before_the_first_section_is_malformed_bytes(size_t *size) {
    uint8_t *d = svdag_malformed_base_file(MALFORMED_BASE_RGB, size);
    if (!poke_gap(d, *size, 0)) fprintf(stderr, "base file has no gap after its directory\n");
    return d;
}
static uint8_t *non_zero_padding_between_sections_is_malformed_bytes(size_t *size) {
    uint8_t *d = svdag_malformed_base_file(MALFORMED_BASE_RGB, size);
    if (!poke_gap(d, *size, 1)) fprintf(stderr, "base file has no gap between sections\n");
    return d;
}

/* -- metadata -- */

static patch_section *metadata(base *b) { return section(b, PATCH_METADATA, 0); }
/* Byte offset of entry i's key inside the metadata section. */
static size_t metadata_key(const patch_section *s, uint32_t i) {
    size_t pos = 8;
    for (uint32_t k = 0; k < i; k++)
        pos += 8 + patch_get32(s->bytes + pos) + patch_get32(s->bytes + pos + 4);
    return pos + 8;
}

static uint8_t *metadata_value_past_the_section_is_refused_bytes(size_t *size) {
    base b = open_base(MALFORMED_BASE_RGB);
    patch_section *s = metadata(&b);
    patch_put32(s->bytes + metadata_key(s, 2) - 4, 1000000);
    return close_base(&b, size);
}

static uint8_t *metadata_trailing_bytes_are_refused_bytes(size_t *size) {
    base b = open_base(MALFORMED_BASE_RGB);
    patch_section *s = metadata(&b);
    patch_resize(s, s->length + 5);
    return close_base(&b, size);
}

static uint8_t *metadata_invalid_utf8_is_refused_bytes(size_t *size) {
    base b = open_base(MALFORMED_BASE_RGB);
    patch_section *s = metadata(&b);
    size_t key = metadata_key(s, 0);
    s->bytes[key + patch_get32(s->bytes + key - 8)] = 0xFF; /* first value byte */
    return close_base(&b, size);
}

/* "svdag.generator" -> "svdag\xC0\xAEgenerator": an overlong '.', the
 * classic way to smuggle a character past a filter. */
static uint8_t *metadata_overlong_utf8_is_refused_bytes(size_t *size) {
    base b = open_base(MALFORMED_BASE_RGB);
    patch_section *s = metadata(&b);
    size_t key = metadata_key(s, 0);
    uint32_t kl = patch_get32(s->bytes + key - 8);
    patch_resize(s, s->length + 1);
    memmove(s->bytes + key + 6, s->bytes + key + 5, s->length - key - 6);
    s->bytes[key + 5] = 0xC0;
    s->bytes[key + 6] = 0xAE;
    patch_put32(s->bytes + key - 8, kl + 1);
    return close_base(&b, size);
}

static uint8_t *metadata_key_with_nul_is_refused_bytes(size_t *size) {
    base b = open_base(MALFORMED_BASE_RGB);
    patch_section *s = metadata(&b);
    s->bytes[metadata_key(s, 1) + 2] = 0;
    return close_base(&b, size);
}

static uint8_t *metadata_keys_out_of_order_are_refused_bytes(size_t *size) {
    base b = open_base(MALFORMED_BASE_RGB);
    patch_section *s = metadata(&b);
    /* "svdag.units" -> "svdag.aaits", now below "svdag.generator". */
    memcpy(s->bytes + metadata_key(s, 1) + 6, "aa", 2);
    return close_base(&b, size);
}

static uint8_t *metadata_duplicate_keys_are_refused_bytes(size_t *size) {
    base b = open_base(MALFORMED_BASE_RGB);
    patch_section *s = metadata(&b);
    /* "svdag.units" (11 bytes) is followed by "svdag.voxel_size"; give the
     * latter's first 11 bytes with a key length of 11. */
    size_t second = metadata_key(s, 2);
    uint32_t kl = patch_get32(s->bytes + second - 8), vl = patch_get32(s->bytes + second - 4);
    memcpy(s->bytes + second, "svdag.units", 11);
    patch_put32(s->bytes + second - 8, 11);
    patch_put32(s->bytes + second - 4, vl + kl - 11);
    return close_base(&b, size);
}

/* -- geometry-info -- */

/* -- part table -- */

static uint8_t *part_field(base *b, uint32_t part) {
    return section(b, PATCH_PART_TABLE, 0)->bytes + 8 + 40 * (size_t)part;
}

static uint8_t *part_attribute_count_other_than_its_root_is_a_mismatch_bytes(size_t *size) {
    base b = open_base(MALFORMED_BASE_PARTS);
    /* Move one attribute from part 0 to part 1: totals, ranges and the
     * stream still agree, only the roots' counts contradict the table. */
    uint8_t *p0 = part_field(&b, 0), *p1 = part_field(&b, 1);
    patch_put64(p0 + 24, patch_get64(p0 + 24) - 1);
    patch_put64(p1 + 16, patch_get64(p1 + 16) - 1);
    patch_put64(p1 + 24, patch_get64(p1 + 24) + 1);
    return close_base(&b, size);
}

/* -- geometry levels -- */

static uint8_t *level_padding_not_zero_is_malformed_bytes(size_t *size) {
    base b = open_base(MALFORMED_BASE_RGB);
    for (uint32_t l = 0; l + 1 < b.level_count; l++) {
        patch_section *s = level(&b, l);
        if (item_count(s) % 2) {
            set_word(s, item_count(s), 0x55);
            return close_base(&b, size);
        }
    }
    fprintf(stderr, "no node level with an odd word count: padding untested\n");
    return close_base(&b, size);
}

static uint8_t *leaf_level_with_overflow_entries_is_malformed_bytes(size_t *size) {
    base b = open_base(MALFORMED_BASE_RGB);
    patch_section *s = level(&b, b.level_count - 1);
    patch_resize(s, s->length + 16);
    patch_put64(s->bytes + 8, 1);
    patch_put64(s->bytes + s->length - 8, 0xFFFFFFFFull);
    return close_base(&b, size);
}

static uint8_t *zero_child_mask_is_an_empty_node_bytes(size_t *size) {
    base b = open_base(MALFORMED_BASE_RGB);
    patch_section *s = level(&b, 2);
    uint64_t w = nth_node(&b, s, 1);
    set_word(s, w, word(s, w) & ~0xFFu);
    return close_base(&b, size);
}

/* The last node of a level gains a child: its pointer would be the word
 * after the level. */
static uint8_t *node_running_past_its_level_is_malformed_bytes(size_t *size) {
    base b = open_base(MALFORMED_BASE_RGB);
    for (uint32_t l = 1; l + 1 < b.level_count; l++) {
        patch_section *s = level(&b, l);
        uint64_t last = 0;
        for (uint64_t w = 0; w < item_count(s); w += node_words(&b, word(s, w))) last = w;
        uint32_t h = word(s, last);
        if ((h & 0xFFu) == 0xFFu) continue;
        uint32_t missing = ~h & 0xFFu;
        set_word(s, last, h | (missing & (0u - missing)));
        return close_base(&b, size);
    }
    fprintf(stderr, "every last node is full: overrun untested\n");
    return close_base(&b, size);
}

static uint8_t *pointer_to_a_node_start_of_a_deeper_level_is_a_bad_pointer_bytes(size_t *size) {
    base b = open_base(MALFORMED_BASE_RGB);
    for (uint32_t l = 0; l + 3 < b.level_count; l++) {
        patch_section *child = level(&b, l + 1), *deeper = level(&b, l + 2);
        for (uint64_t w = 0; w < item_count(deeper); w += node_words(&b, word(deeper, w))) {
            if (w < item_count(child)) continue;
            set_word(level(&b, l), 1, (uint32_t)w);
            return close_base(&b, size);
        }
    }
    fprintf(stderr, "no level larger than its parent level: case untested\n");
    return close_base(&b, size);
}

static uint8_t *pointer_past_the_leaf_level_is_a_bad_pointer_bytes(size_t *size) {
    base b = open_base(MALFORMED_BASE_RGB);
    patch_section *leaves = level(&b, b.level_count - 1);
    set_word(level(&b, b.level_count - 2), 1, (uint32_t)item_count(leaves));
    return close_base(&b, size);
}

static uint8_t *zero_leaf_mask_is_an_empty_node_bytes(size_t *size) {
    base b = open_base(MALFORMED_BASE_RGB);
    patch_section *s = level(&b, b.level_count - 1);
    patch_put64(s->bytes + 16 + 8 * (item_count(s) / 2), 0);
    return close_base(&b, size);
}

static uint8_t *wrong_node_counter_is_a_mismatch_bytes(size_t *size) {
    base b = open_base(MALFORMED_BASE_RGB);
    patch_section *s = level(&b, 3);
    uint64_t w = nth_node(&b, s, 2);
    set_word(s, w, word(s, w) + (1u << 8));
    return close_base(&b, size);
}

/* Redirects a pointer to another node start with a different subtree: the
 * structure stays valid, only the counters can tell. */
static uint8_t *pointer_to_another_valid_node_is_caught_by_the_counters_bytes(size_t *size) {
    base b = open_base(MALFORMED_BASE_RGB);
    patch_section *parent = level(&b, 2), *child = level(&b, 3);
    uint32_t target = word(parent, 1);
    uint32_t count = word(child, target) >> 8;
    for (uint64_t w = 0; w < item_count(child); w += node_words(&b, word(child, w))) {
        if (word(child, w) >> 8 != count) {
            set_word(parent, 1, (uint32_t)w);
            return close_base(&b, size);
        }
    }
    fprintf(stderr, "level 3 nodes all have the same count: case untested\n");
    return close_base(&b, size);
}

static uint8_t *wrong_prefix_counter_is_a_mismatch_bytes(size_t *size) {
    base b = open_base(MALFORMED_BASE_LOD);
    patch_section *s = level(&b, 2);
    uint64_t w = node_with_children(&b, s, 2);
    if (w == UINT64_MAX)
        fprintf(stderr, "no node with two children: case untested\n");
    else
        set_word(s, w + 4, word(s, w + 4) + 1); /* prefix of the second child */
    return close_base(&b, size);
}

static uint8_t *per_pointer_prefix_not_starting_at_0_is_refused_bytes(size_t *size) {
    base b = open_base(MALFORMED_BASE_LOD);
    patch_section *s = level(&b, 1);
    uint32_t n = (uint32_t)__builtin_popcount(word(s, 0) & 0xFFu);
    set_word(s, 1 + n, 1);
    return close_base(&b, size);
}

static uint8_t *decreasing_per_pointer_prefixes_are_refused_bytes(size_t *size) {
    base b = open_base(MALFORMED_BASE_LOD);
    for (uint32_t l = 0; l + 1 < b.level_count; l++) {
        patch_section *s = level(&b, l);
        for (uint64_t w = 0; w < item_count(s); w += node_words(&b, word(s, w))) {
            uint32_t n = (uint32_t)__builtin_popcount(word(s, w) & 0xFFu);
            if (n < 3) continue;
            set_word(s, w + 1 + n + 1, 0xFFFFFFF0u); /* above the prefix after it */
            return close_base(&b, size);
        }
    }
    fprintf(stderr, "no node with three children: case untested\n");
    return close_base(&b, size);
}

/* Adds an overflow entry to a level that has none. */
static void add_overflow_entry(patch_section *s, uint64_t key, uint64_t value) {
    uint64_t count = patch_get64(s->bytes + 8);
    patch_resize(s, s->length + 16);
    patch_put64(s->bytes + 8, count + 1);
    patch_put64(s->bytes + s->length - 16, key);
    patch_put64(s->bytes + s->length - 8, value);
}

static uint8_t *overflow_entry_without_escape_is_malformed_bytes(size_t *size) {
    base b = open_base(MALFORMED_BASE_RGB);
    add_overflow_entry(level(&b, 1), 0, 0x1000000);
    return close_base(&b, size);
}

/* Overflow entry i of a node level. */
static uint8_t *overflow_entry(patch_section *s, uint64_t i) {
    uint64_t items = item_count(s);
    return s->bytes + 16 + ((4 * items + 7) & ~7ull) + 16 * i;
}

static uint8_t *overflow_table_unsorted_is_malformed_bytes(size_t *size) {
    base b = open_base(MALFORMED_BASE_CUBE_POINTER);
    patch_section *s = level(&b, 0);
    uint8_t *e0 = overflow_entry(s, 0), *e1 = overflow_entry(s, 1), t[16];
    memcpy(t, e0, 16);
    memcpy(e0, e1, 16);
    memcpy(e1, t, 16);
    return close_base(&b, size);
}

static uint8_t *overflow_entry_past_its_level_is_malformed_bytes(size_t *size) {
    base b = open_base(MALFORMED_BASE_CUBE_NODE);
    patch_section *s = level(&b, 0);
    patch_put64(overflow_entry(s, 0), item_count(s));
    return close_base(&b, size);
}

static uint8_t *missing_prefix_overflow_entry_is_malformed_bytes(size_t *size) {
    base b = open_base(MALFORMED_BASE_CUBE_POINTER);
    patch_section *s = level(&b, 0);
    patch_put64(s->bytes + 8, patch_get64(s->bytes + 8) - 1);
    patch_resize(s, s->length - 16);
    return close_base(&b, size);
}

static uint8_t *overflow_value_small_enough_to_be_inline_is_malformed_bytes(size_t *size) {
    base b = open_base(MALFORMED_BASE_CUBE_NODE);
    patch_put64(overflow_entry(level(&b, 0), 0) + 8, 5);
    return close_base(&b, size);
}

static uint8_t *wrong_overflow_value_is_a_mismatch_bytes(size_t *size) {
    base b = open_base(MALFORMED_BASE_CUBE_NODE);
    uint8_t *e = overflow_entry(level(&b, 1), 0);
    patch_put64(e + 8, patch_get64(e + 8) + 1);
    return close_base(&b, size);
}

/* -- attribute streams -- */

static uint8_t *
raw_stream_element_count_other_than_the_attributes_is_malformed_bytes(size_t *size) {
    base b = open_base(MALFORMED_BASE_RGB);
    patch_section *s = section(&b, PATCH_ATTRIBUTE_RAW, 0);
    uint64_t count = patch_get64(s->bytes + 16);
    uint32_t element = patch_get32(s->bytes); /* u8 channels */
    patch_put64(s->bytes + 16, count - 1);
    patch_resize(s, s->length - element);
    return close_base(&b, size);
}

static uint8_t *raw_stream_longer_than_its_elements_is_malformed_bytes(size_t *size) {
    base b = open_base(MALFORMED_BASE_RGB);
    patch_section *s = section(&b, PATCH_ATTRIBUTE_RAW, 0);
    patch_resize(s, s->length + 3);
    return close_base(&b, size);
}

static uint8_t *attribute_stream_without_counters_is_malformed_bytes(size_t *size) {
    base b = open_base(MALFORMED_BASE_PLAIN);
    uint8_t stream[32] = {0};
    patch_put32(stream, 1);
    patch_insert(&b.f, b.f.count, PATCH_ATTRIBUTE_RAW, 0, 0, stream, sizeof stream);
    return close_base(&b, size);
}

static uint8_t *attribute_stream_params_out_of_sequence_are_malformed_bytes(size_t *size) {
    base b = open_base(MALFORMED_BASE_RGB);
    section(&b, PATCH_ATTRIBUTE_RAW, 0)->param = 1;
    return close_base(&b, size);
}

/* -- coded geometry (spec 7.5); the base has depth 8, so tree levels 0..7 -- */

static patch_section *coded(base *b, uint32_t l) { return section(b, PATCH_GEOMETRY_CODED, l); }

static uint8_t *coded_levels_out_of_order_are_malformed_bytes(size_t *size) {
    base b = open_base(MALFORMED_BASE_CODED);
    int last = patch_find(&b.f, PATCH_GEOMETRY_CODED, b.depth - 1);
    patch_swap(&b.f, (uint32_t)last, (uint32_t)last - 1);
    return close_base(&b, size);
}

/* A (well-formed) geometry-level section after the coded levels. */
static uint8_t *coded_and_dag_levels_mixed_are_malformed_bytes(size_t *size) {
    base b = open_base(MALFORMED_BASE_CODED);
    int last = patch_find(&b.f, PATCH_GEOMETRY_CODED, b.depth - 1);
    uint8_t level[24] = {0};
    patch_put64(level, 1);
    patch_put64(level + 16, 1);
    patch_insert(&b.f, (uint32_t)last + 1, PATCH_GEOMETRY_LEVEL, 1, 0, level, sizeof level);
    return close_base(&b, size);
}

static uint8_t *coded_level_with_a_section_codec_is_malformed_bytes(size_t *size) {
    base b = open_base(MALFORMED_BASE_CODED);
    patch_section *s = coded(&b, b.depth - 1);
    s->codec = 1;
    s->decoded_length = s->length;
    return close_base(&b, size);
}

/* The stream cut to its first five bytes (the decoder's initial read). */
static uint8_t *coded_stream_ending_early_is_a_codec_error_bytes(size_t *size) {
    base b = open_base(MALFORMED_BASE_CODED);
    patch_section *s = coded(&b, b.depth - 1);
    patch_resize(s, 16 + 5);
    patch_put64(s->bytes + 8, 5);
    return close_base(&b, size);
}

uint8_t *svdag_malformed_base_reserialized(svdag_malformed_base kind, size_t *out_size) {
    base b = open_base(kind);
    return close_base(&b, out_size);
}

/* -- inputs too short to hold a header, and a cut file -- */

static uint8_t *prefix_of_base(size_t n, size_t *size) {
    size_t full = 0;
    uint8_t *d = svdag_malformed_base_file(MALFORMED_BASE_RGB, &full);
    if (d && n > full) n = full;
    *size = n;
    return d;
}
static uint8_t *empty_input_bytes(size_t *size) { return prefix_of_base(0, size); }
static uint8_t *identifier_only_bytes(size_t *size) { return prefix_of_base(10, size); }
static uint8_t *header_cut_after_40_bytes_bytes(size_t *size) { return prefix_of_base(40, size); }
/* The last section loses its last 10 bytes: nothing else is wrong with
 * what is there. */
static uint8_t *file_ends_inside_the_last_section_bytes(size_t *size) {
    size_t full = 0;
    uint8_t *d = svdag_malformed_base_file(MALFORMED_BASE_RGB, &full);
    *size = full - 10;
    return d;
}
/* Three bytes that are not the start of any identifier. */
static uint8_t *short_foreign_input_bytes(size_t *size) {
    uint8_t *d = malloc(3);
    if (d) memcpy(d, "GIF", 3);
    *size = 3;
    return d;
}

/* ---- the catalogue ---------------------------------------------------- */

#define HEADER(offset, width, op, value)                                                           \
    { 0, 0, (offset), (width), MALFORMED_##op, (value) }
#define FIELD(type, param, offset, width, op, value)                                               \
    { (type), (param), (offset), (width), MALFORMED_##op, (value) }
/* A u32 field of geometry-info, of part-table entry p, or word w of level l. */
#define GEOMETRY(offset, op, value) FIELD(PATCH_GEOMETRY_INFO, 0, (offset), 4, op, (value))
#define PART(p, offset, width, op, value)                                                          \
    FIELD(PATCH_PART_TABLE, 0, 8 + 40 * (p) + (offset), (width), op, (value))
#define WORD(l, w, op, value) FIELD(PATCH_GEOMETRY_LEVEL, (l), 16 + 4 * (w), 4, op, (value))
/* A field of the geometry-coded section of tree level l. */
#define CODED(l, offset, width, op, value)                                                         \
    FIELD(PATCH_GEOMETRY_CODED, (l), (offset), (width), op, (value))

static const svdag_malformed_case cases[] = {
    {.name = "empty_input",
     .rule = "CONT-007",
     .result = SVDAG_ERR_TRUNCATED,
     .make = empty_input_bytes},
    {.name = "identifier_only",
     .rule = "CONT-007",
     .result = SVDAG_ERR_TRUNCATED,
     .make = identifier_only_bytes},
    {.name = "header_cut_after_40_bytes",
     .rule = "CONT-007",
     .result = SVDAG_ERR_TRUNCATED,
     .make = header_cut_after_40_bytes_bytes},
    {.name = "short_foreign_input",
     .rule = "CONT-010",
     .result = SVDAG_ERR_NOT_SVDAG,
     .make = short_foreign_input_bytes},
    {.name = "file_ends_inside_the_last_section",
     .rule = "CONT-007",
     .result = SVDAG_ERR_TRUNCATED,
     .stream_rule = "STRM-003",
     .stream_result = SVDAG_ERR_TRUNCATED,
     .make = file_ends_inside_the_last_section_bytes},
    {.name = "png_file_is_not_svdag",
     .rule = "CONT-010",
     .result = SVDAG_ERR_NOT_SVDAG,
     .make = png_file_is_not_svdag_bytes},
    {.name = "crlf_translated_identifier",
     .rule = "CONT-014",
     .result = SVDAG_ERR_TRANSFER_DAMAGE,
     .make = crlf_translated_identifier_is_transfer_damage_bytes},
    {.name = "seven_bit_identifier",
     .rule = "CONT-014",
     .result = SVDAG_ERR_TRANSFER_DAMAGE,
     .make = seven_bit_identifier_is_transfer_damage_bytes},
    {.name = "unknown_major_version_is_unsupported",
     .rule = "CONT-020",
     .result = SVDAG_ERR_UNSUPPORTED_VERSION,
     .base = MALFORMED_BASE_RGB,
     .edits = {HEADER(PATCH_HDR_VERSION_MAJOR, 2, SET, 2)},
     .fix = MALFORMED_FIX_HEADER},
    {.name = "unknown_major_version_is_refused_before_the_checksum",
     .rule = "CONT-020",
     .result = SVDAG_ERR_UNSUPPORTED_VERSION,
     .base = MALFORMED_BASE_RGB,
     .edits = {HEADER(PATCH_HDR_VERSION_MAJOR, 2, SET, 2)},
     .fix = MALFORMED_FIX_NONE},
    {.name = "higher_minor_version_opens",
     .rule = "",
     .result = SVDAG_OK,
     .base = MALFORMED_BASE_RGB,
     .edits = {HEADER(PATCH_HDR_VERSION_MINOR, 2, SET, 7)},
     .fix = MALFORMED_FIX_HEADER},
    {.name = "header_checksum_mismatch_is_detected",
     .rule = "CONT-011",
     .result = SVDAG_ERR_CHECKSUM,
     .base = MALFORMED_BASE_RGB,
     .edits = {HEADER(PATCH_HDR_FILE_SIZE + 1, 1, XOR, 0x10)},
     .fix = MALFORMED_FIX_NONE},
    {.name = "header_size_other_than_64_is_malformed",
     .rule = "CONT-012",
     .result = SVDAG_ERR_MALFORMED,
     .base = MALFORMED_BASE_RGB,
     .edits = {HEADER(PATCH_HDR_HEADER_SIZE, 2, SET, 32)},
     .fix = MALFORMED_FIX_HEADER},
    {.name = "directory_offset_other_than_64_is_malformed",
     .rule = "CONT-003",
     .result = SVDAG_ERR_MALFORMED,
     .base = MALFORMED_BASE_RGB,
     .edits = {HEADER(PATCH_HDR_DIRECTORY_OFFSET, 8, SET, 128)},
     .fix = MALFORMED_FIX_HEADER},
    {.name = "unknown_required_feature_bit_is_unsupported",
     .rule = "CONT-031",
     .result = SVDAG_ERR_UNSUPPORTED_FEATURE,
     .base = MALFORMED_BASE_RGB,
     .edits = {HEADER(PATCH_HDR_REQUIRED_FEATURES, 1, OR, 1u << 6)}, /* bit 5: coded geometry */
     .fix = MALFORMED_FIX_HEADER},
    {.name = "missing_geometry_feature_bit_is_malformed",
     .rule = "CONT-030",
     .result = SVDAG_ERR_MALFORMED,
     .base = MALFORMED_BASE_RGB,
     .edits = {HEADER(PATCH_HDR_REQUIRED_FEATURES, 1, CLEAR, 1)},
     .fix = MALFORMED_FIX_HEADER},
    {.name = "file_size_of_a_terabyte",
     .rule = "CONT-007",
     .result = SVDAG_ERR_TRUNCATED,
     .stream_rule = "CONT-008",
     .stream_result = SVDAG_ERR_MALFORMED,
     .base = MALFORMED_BASE_RGB,
     .edits = {HEADER(PATCH_HDR_FILE_SIZE, 8, SET, 1ull << 40)},
     .fix = MALFORMED_FIX_HEADER},
    {.name = "file_size_above_the_limit_is_refused",
     .rule = "LIM-001",
     .result = SVDAG_ERR_LIMIT_EXCEEDED,
     .max_file_size = 1000,
     .base = MALFORMED_BASE_RGB},
    {.name = "section_count_above_the_limit",
     .rule = "LIM-001",
     .result = SVDAG_ERR_LIMIT_EXCEEDED,
     .max_sections = 2,
     .base = MALFORMED_BASE_RGB},
    {.name = "decoded_section_above_the_limit",
     .rule = "LIM-001",
     .result = SVDAG_ERR_LIMIT_EXCEEDED,
     .max_decoded_section = 1000,
     .base = MALFORMED_BASE_ZSTD},
    {.name = "metadata_entries_above_the_limit",
     .rule = "LIM-001",
     .result = SVDAG_ERR_LIMIT_EXCEEDED,
     .max_metadata_entries = 2,
     .base = MALFORMED_BASE_RGB},
    {.name = "part_count_above_the_limit",
     .rule = "LIM-001",
     .result = SVDAG_ERR_LIMIT_EXCEEDED,
     .max_parts = 1,
     .base = MALFORMED_BASE_PARTS},
    {.name = "file_size_smaller_than_the_data",
     .rule = "CONT-015",
     .result = SVDAG_ERR_MALFORMED,
     .stream_rule = "CONT-016",
     .stream_result = SVDAG_ERR_OUT_OF_BOUNDS,
     .base = MALFORMED_BASE_RGB,
     .edits = {HEADER(PATCH_HDR_FILE_SIZE, 8, ADD, UINT64_MAX)},
     .fix = MALFORMED_FIX_HEADER},
    {.name = "trailing_bytes_after_file_size_are_malformed",
     .rule = "CONT-015",
     .result = SVDAG_ERR_MALFORMED,
     .make = trailing_bytes_after_file_size_are_malformed_bytes},
    {.name = "bytes_after_the_last_section_are_malformed",
     .rule = "CONT-008",
     .result = SVDAG_ERR_MALFORMED,
     .make = bytes_after_the_last_section_are_malformed_bytes},
    {.name = "section_count_of_a_million",
     .rule = "LIM-001",
     .result = SVDAG_ERR_LIMIT_EXCEEDED,
     .base = MALFORMED_BASE_RGB,
     .edits = {HEADER(PATCH_HDR_SECTION_COUNT, 4, SET, 1000000)},
     .fix = MALFORMED_FIX_HEADER},
    {.name = "directory_larger_than_the_file_is_out_of_bounds",
     .rule = "CONT-016",
     .result = SVDAG_ERR_OUT_OF_BOUNDS,
     .base = MALFORMED_BASE_RGB,
     .edits = {HEADER(PATCH_HDR_SECTION_COUNT, 4, SET, 4000)},
     .fix = MALFORMED_FIX_HEADER},
    {.name = "directory_checksum_mismatch_is_detected",
     .rule = "CONT-013",
     .result = SVDAG_ERR_CHECKSUM,
     .make = directory_checksum_mismatch_is_detected_bytes},
    {.name = "reserved_section_flag_bits_are_malformed",
     .rule = "DIR-001",
     .result = SVDAG_ERR_MALFORMED,
     .make = reserved_section_flag_bits_are_malformed_bytes},
    {.name = "required_section_flagged_optional_is_malformed",
     .rule = "DIR-007",
     .result = SVDAG_ERR_MALFORMED,
     .make = required_section_flagged_optional_is_malformed_bytes},
    {.name = "misaligned_section",
     .rule = "CONT-004",
     .result = SVDAG_ERR_MALFORMED,
     .make = misaligned_section_is_malformed_bytes},
    {.name = "overlapping_sections",
     .rule = "CONT-005",
     .result = SVDAG_ERR_MALFORMED,
     .make = overlapping_sections_are_malformed_bytes},
    {.name = "section_length_of_a_terabyte",
     .rule = "CONT-016",
     .result = SVDAG_ERR_OUT_OF_BOUNDS,
     .make = section_length_of_a_terabyte_is_out_of_bounds_bytes},
    {.name = "uncompressed_section_with_other_decoded_length_is_malformed",
     .rule = "DIR-002",
     .result = SVDAG_ERR_MALFORMED,
     .make = uncompressed_section_with_other_decoded_length_is_malformed_bytes},
    {.name = "unknown_codec_in_a_required_section_is_unsupported",
     .rule = "DIR-004",
     .result = SVDAG_ERR_UNSUPPORTED_CODEC,
     .make = unknown_codec_in_a_required_section_is_unsupported_bytes},
    {.name = "unknown_codec_in_an_optional_section_is_skipped",
     .rule = "",
     .result = SVDAG_OK,
     .make = unknown_codec_in_an_optional_section_is_skipped_bytes},
    {.name = "zstd_section_without_the_zstd_feature_bit_is_malformed",
     .rule = "CONT-030",
     .result = SVDAG_ERR_MALFORMED,
     .base = MALFORMED_BASE_ZSTD,
     .edits = {HEADER(PATCH_HDR_REQUIRED_FEATURES, 1, CLEAR, 1u << 3)},
     .fix = MALFORMED_FIX_HEADER},
    {.name = "zstd_feature_bit_without_zstd_sections_is_malformed",
     .rule = "CONT-030",
     .result = SVDAG_ERR_MALFORMED,
     .base = MALFORMED_BASE_RGB,
     .edits = {HEADER(PATCH_HDR_REQUIRED_FEATURES, 1, OR, 1u << 3)},
     .fix = MALFORMED_FIX_HEADER},
    {.name = "zstd_decoded_length_of_a_terabyte",
     .rule = "LIM-001",
     .result = SVDAG_ERR_LIMIT_EXCEEDED,
     .make = zstd_decoded_length_of_a_terabyte_is_refused_bytes},
    {.name = "zstd_decoded_length_other_than_the_frame_is_a_codec_error",
     .rule = "DIR-003",
     .result = SVDAG_ERR_CODEC,
     .make = zstd_decoded_length_other_than_the_frame_is_a_codec_error_bytes},
    {.name = "zstd_frame_without_content_size_cannot_claim_gigabytes",
     .rule = "DIR-003",
     .result = SVDAG_ERR_CODEC,
     .make = zstd_frame_without_content_size_cannot_claim_gigabytes_bytes},
    {.name = "zstd_garbage_is_a_codec_error",
     .rule = "DIR-003",
     .result = SVDAG_ERR_CODEC,
     .make = zstd_garbage_is_a_codec_error_bytes},
    {.name = "section_checksum_mismatch_is_detected",
     .rule = "DIR-005",
     .result = SVDAG_ERR_CHECKSUM,
     .make = section_checksum_mismatch_is_detected_bytes},
    {.name = "unknown_required_section_is_refused",
     .rule = "DIR-006",
     .result = SVDAG_ERR_UNKNOWN_REQUIRED_SECTION,
     .make = unknown_required_section_is_refused_bytes},
    {.name = "unknown_optional_section_is_skipped",
     .rule = "",
     .result = SVDAG_OK,
     .make = unknown_optional_section_is_skipped_bytes},
    {.name = "chunk_index_of_an_unknown_optional_section_is_skipped",
     .rule = "",
     .result = SVDAG_OK,
     .make = chunk_index_of_an_unknown_optional_section_is_skipped_bytes},
    {.name = "chunk_index_of_an_unknown_required_section_is_refused",
     .rule = "DIR-006",
     .result = SVDAG_ERR_UNKNOWN_REQUIRED_SECTION,
     .make = chunk_index_of_an_unknown_required_section_is_refused_bytes},
    {.name = "chunk_index_with_an_unknown_codec_is_skipped_with_its_stream",
     .rule = "",
     .result = SVDAG_OK,
     .make = chunk_index_with_an_unknown_codec_is_skipped_with_its_stream_bytes},
    {.name = "chunked_stream_with_an_unknown_codec_is_skipped_with_its_index",
     .rule = "",
     .result = SVDAG_OK,
     .make = chunked_stream_with_an_unknown_codec_is_skipped_with_its_index_bytes},
    {.name = "second_geometry_info_is_malformed",
     .rule = "DIR-008",
     .result = SVDAG_ERR_MALFORMED,
     .make = second_geometry_info_is_malformed_bytes},
    {.name = "part_table_before_geometry_info_is_out_of_order",
     .rule = "DIR-010",
     .result = SVDAG_ERR_MALFORMED,
     .make = part_table_before_geometry_info_is_out_of_order_bytes},
    {.name = "levels_out_of_order_are_malformed",
     .rule = "DIR-010",
     .result = SVDAG_ERR_MALFORMED,
     .make = levels_out_of_order_are_malformed_bytes},
    {.name = "missing_part_table_is_malformed",
     .rule = "DIR-010",
     .result = SVDAG_ERR_MALFORMED,
     .make = missing_part_table_is_malformed_bytes},
    {.name = "non_zero_padding_before_the_first_section_is_malformed",
     .rule = "CONT-006",
     .result = SVDAG_ERR_MALFORMED,
     .make = non_zero_padding_before_the_first_section_is_malformed_bytes},
    {.name = "non_zero_padding_between_sections_is_malformed",
     .rule = "CONT-006",
     .result = SVDAG_ERR_MALFORMED,
     .make = non_zero_padding_between_sections_is_malformed_bytes},
    {.name = "metadata_entry_count_of_2_31",
     .rule = "LIM-001",
     .result = SVDAG_ERR_LIMIT_EXCEEDED,
     .base = MALFORMED_BASE_RGB,
     .edits = {FIELD(PATCH_METADATA, 0, 0, 4, SET, 1u << 31)}},
    {.name = "metadata_entry_count_of_2_31_does_not_fit_the_section",
     .rule = "META-001",
     .result = SVDAG_ERR_METADATA,
     .max_metadata_entries = UINT32_MAX,
     .base = MALFORMED_BASE_RGB,
     .edits = {FIELD(PATCH_METADATA, 0, 0, 4, SET, 1u << 31)}},
    {.name = "metadata_value_past_the_section_is_refused",
     .rule = "META-001",
     .result = SVDAG_ERR_METADATA,
     .make = metadata_value_past_the_section_is_refused_bytes},
    {.name = "metadata_trailing_bytes_are_refused",
     .rule = "META-001",
     .result = SVDAG_ERR_METADATA,
     .make = metadata_trailing_bytes_are_refused_bytes},
    {.name = "metadata_invalid_utf8_is_refused",
     .rule = "META-002",
     .result = SVDAG_ERR_METADATA,
     .make = metadata_invalid_utf8_is_refused_bytes},
    {.name = "metadata_overlong_utf8_is_refused",
     .rule = "META-002",
     .result = SVDAG_ERR_METADATA,
     .make = metadata_overlong_utf8_is_refused_bytes},
    {.name = "metadata_key_with_nul_is_refused",
     .rule = "META-002",
     .result = SVDAG_ERR_METADATA,
     .make = metadata_key_with_nul_is_refused_bytes},
    {.name = "metadata_reserved_field_not_zero_is_refused",
     .rule = "META-006",
     .result = SVDAG_ERR_METADATA,
     .base = MALFORMED_BASE_RGB,
     .edits = {FIELD(PATCH_METADATA, 0, 4, 4, SET, 1)}},
    {.name = "metadata_keys_out_of_order_are_refused",
     .rule = "META-003",
     .result = SVDAG_ERR_METADATA,
     .make = metadata_keys_out_of_order_are_refused_bytes},
    {.name = "metadata_duplicate_keys_are_refused",
     .rule = "META-003",
     .result = SVDAG_ERR_METADATA,
     .make = metadata_duplicate_keys_are_refused_bytes},
    {.name = "depth_22",
     .rule = "GEOM-001",
     .result = SVDAG_ERR_MALFORMED,
     .base = MALFORMED_BASE_RGB,
     .edits = {GEOMETRY(0, SET, 22), GEOMETRY(4, SET, 21)}},
    {.name = "depth_above_the_limit_is_refused",
     .rule = "LIM-001",
     .result = SVDAG_ERR_LIMIT_EXCEEDED,
     .max_depth = 6,
     .base = MALFORMED_BASE_RGB},
    {.name = "level_count_other_than_depth_minus_one_is_malformed",
     .rule = "GEOM-001",
     .result = SVDAG_ERR_MALFORMED,
     .base = MALFORMED_BASE_RGB,
     .edits = {GEOMETRY(4, SET, 6)}},
    {.name = "counter_mode_3_is_malformed",
     .rule = "GEOM-002",
     .result = SVDAG_ERR_MALFORMED,
     .base = MALFORMED_BASE_RGB,
     .edits = {GEOMETRY(8, SET, 3)}},
    {.name = "geometry_info_reserved_bytes_are_malformed",
     .rule = "GEOM-003",
     .result = SVDAG_ERR_MALFORMED,
     .base = MALFORMED_BASE_RGB,
     .edits = {GEOMETRY(60, SET, 1)}},
    {.name = "origin_overflowing_i32_is_malformed",
     .rule = "GEOM-005",
     .result = SVDAG_ERR_MALFORMED,
     .base = MALFORMED_BASE_RGB,
     .edits = {GEOMETRY(36, SET, INT32_MAX - 100)}},
    {.name = "per_pointer_geometry_without_its_feature_bit",
     .rule = "CONT-030",
     .result = SVDAG_ERR_MALFORMED,
     .base = MALFORMED_BASE_RGB,
     .edits = {GEOMETRY(8, SET, 1)}},
    {.name = "voxel_total_other_than_the_parts_is_a_mismatch",
     .rule = "GEOM-004",
     .result = SVDAG_ERR_COUNTER_MISMATCH,
     .base = MALFORMED_BASE_RGB,
     .edits = {FIELD(PATCH_GEOMETRY_INFO, 0, 16, 8, ADD, 1)}},
    {.name = "part_count_of_2_30",
     .rule = "LIM-001",
     .result = SVDAG_ERR_LIMIT_EXCEEDED,
     .base = MALFORMED_BASE_RGB,
     .edits = {GEOMETRY(44, SET, 1u << 30)}},
    {.name = "part_count_of_2_30_does_not_match_the_part_table",
     .rule = "PART-001",
     .result = SVDAG_ERR_MALFORMED,
     .max_parts = UINT32_MAX,
     .base = MALFORMED_BASE_RGB,
     .edits = {GEOMETRY(44, SET, 1u << 30)}},
    {.name = "part_count_zero_is_malformed",
     .rule = "PART-001",
     .result = SVDAG_ERR_MALFORMED,
     .base = MALFORMED_BASE_RGB,
     .edits = {GEOMETRY(44, SET, 0)}},
    {.name = "part_root_not_a_node_start_is_a_bad_pointer",
     .rule = "PART-002",
     .result = SVDAG_ERR_BAD_POINTER,
     .base = MALFORMED_BASE_RGB,
     .edits = {PART(0, 4, 4, SET, 1)}},
    {.name = "part_root_past_its_level_is_a_bad_pointer",
     .rule = "PART-002",
     .result = SVDAG_ERR_BAD_POINTER,
     .base = MALFORMED_BASE_RGB,
     .edits = {PART(0, 4, 4, SET, 0x7FFFFFFF)}},
    {.name = "part_root_level_below_the_leaf_level_is_malformed",
     .rule = "PART-006",
     .result = SVDAG_ERR_MALFORMED,
     .base = MALFORMED_BASE_RGB,
     .edits = {PART(0, 0, 4, SET, 7)}},
    {.name = "empty_part_with_voxels_is_malformed",
     .rule = "PART-006",
     .result = SVDAG_ERR_MALFORMED,
     .base = MALFORMED_BASE_RGB,
     .edits = {PART(0, 4, 4, SET, 0xFFFFFFFF)}},
    {.name = "part_attribute_range_not_starting_at_0_is_malformed",
     .rule = "PART-003",
     .result = SVDAG_ERR_MALFORMED,
     .base = MALFORMED_BASE_RGB,
     .edits = {PART(0, 16, 8, SET, 1)}},
    {.name = "part_attribute_ranges_not_contiguous_are_malformed",
     .rule = "PART-003",
     .result = SVDAG_ERR_MALFORMED,
     .base = MALFORMED_BASE_PARTS,
     .edits = {PART(1, 16, 8, ADD, 1)}},
    {.name = "part_attribute_count_other_than_its_root_is_a_mismatch",
     .rule = "PART-004",
     .result = SVDAG_ERR_COUNTER_MISMATCH,
     .make = part_attribute_count_other_than_its_root_is_a_mismatch_bytes},
    {.name = "part_flags_are_malformed",
     .rule = "PART-005",
     .result = SVDAG_ERR_MALFORMED,
     .base = MALFORMED_BASE_RGB,
     .edits = {PART(0, 32, 4, SET, 1)}},
    {.name = "parts_feature_bit_missing_is_malformed",
     .rule = "CONT-030",
     .result = SVDAG_ERR_MALFORMED,
     .base = MALFORMED_BASE_PARTS,
     .edits = {HEADER(PATCH_HDR_REQUIRED_FEATURES, 1, CLEAR, 1u << 4)},
     .fix = MALFORMED_FIX_HEADER},
    {.name = "level_item_count_of_2_40_is_malformed",
     .rule = "GEOM-010",
     .result = SVDAG_ERR_MALFORMED,
     .base = MALFORMED_BASE_RGB,
     .edits = {FIELD(PATCH_GEOMETRY_LEVEL, 1, 0, 8, SET, 1ull << 40)}},
    {.name = "level_overflow_count_of_2_60_is_malformed",
     .rule = "GEOM-010",
     .result = SVDAG_ERR_MALFORMED,
     .base = MALFORMED_BASE_RGB,
     .edits = {FIELD(PATCH_GEOMETRY_LEVEL, 1, 8, 8, SET, 1ull << 60)}},
    {.name = "level_padding_not_zero_is_malformed",
     .rule = "GEOM-010",
     .result = SVDAG_ERR_MALFORMED,
     .make = level_padding_not_zero_is_malformed_bytes},
    {.name = "leaf_level_with_overflow_entries_is_malformed",
     .rule = "GEOM-011",
     .result = SVDAG_ERR_MALFORMED,
     .make = leaf_level_with_overflow_entries_is_malformed_bytes},
    {.name = "zero_child_mask",
     .rule = "GEOM-020",
     .result = SVDAG_ERR_EMPTY_NODE,
     .make = zero_child_mask_is_an_empty_node_bytes},
    {.name = "node_running_past_its_level_is_malformed",
     .rule = "GEOM-021",
     .result = SVDAG_ERR_MALFORMED,
     .make = node_running_past_its_level_is_malformed_bytes},
    {.name = "pointer_past_the_child_level_is_a_bad_pointer",
     .rule = "GEOM-022",
     .result = SVDAG_ERR_BAD_POINTER,
     .base = MALFORMED_BASE_RGB,
     .edits = {WORD(1, 1, SET, 0xFFFFFFF0u)}},
    {.name = "pointer_into_the_middle_of_a_node_is_a_bad_pointer",
     .rule = "GEOM-022",
     .result = SVDAG_ERR_BAD_POINTER,
     .base = MALFORMED_BASE_RGB,
     .edits = {WORD(1, 1, SET, 1)}},
    {.name = "pointer_to_a_node_start_of_a_deeper_level_is_a_bad_pointer",
     .rule = "GEOM-022",
     .result = SVDAG_ERR_BAD_POINTER,
     .make = pointer_to_a_node_start_of_a_deeper_level_is_a_bad_pointer_bytes},
    {.name = "pointer_past_the_leaf_level_is_a_bad_pointer",
     .rule = "GEOM-022",
     .result = SVDAG_ERR_BAD_POINTER,
     .make = pointer_past_the_leaf_level_is_a_bad_pointer_bytes},
    {.name = "header_counter_bits_without_per_node_counters_are_malformed",
     .rule = "GEOM-023",
     .result = SVDAG_ERR_MALFORMED,
     .base = MALFORMED_BASE_LOD,
     .edits = {WORD(1, 0, OR, 1u << 8)}},
    {.name = "zero_leaf_mask_is_an_empty_node",
     .rule = "GEOM-024",
     .result = SVDAG_ERR_EMPTY_NODE,
     .make = zero_leaf_mask_is_an_empty_node_bytes},
    {.name = "wrong_node_counter_is_a_mismatch",
     .rule = "CNT-003",
     .result = SVDAG_ERR_COUNTER_MISMATCH,
     .make = wrong_node_counter_is_a_mismatch_bytes},
    {.name = "pointer_to_another_valid_node_is_caught_by_the_counters",
     .rule = "CNT-003",
     .result = SVDAG_ERR_COUNTER_MISMATCH,
     .make = pointer_to_another_valid_node_is_caught_by_the_counters_bytes},
    {.name = "wrong_prefix_counter_is_a_mismatch",
     .rule = "CNT-003",
     .result = SVDAG_ERR_COUNTER_MISMATCH,
     .make = wrong_prefix_counter_is_a_mismatch_bytes},
    {.name = "per_pointer_prefix_not_starting_at_0_is_refused",
     .rule = "CNT-004",
     .result = SVDAG_ERR_COUNTER_MISMATCH,
     .make = per_pointer_prefix_not_starting_at_0_is_refused_bytes},
    {.name = "decreasing_per_pointer_prefixes_are_refused",
     .rule = "CNT-004",
     .result = SVDAG_ERR_COUNTER_MISMATCH,
     .make = decreasing_per_pointer_prefixes_are_refused_bytes},
    {.name = "escape_without_overflow_entry_is_malformed",
     .rule = "CNT-001",
     .result = SVDAG_ERR_MALFORMED,
     .base = MALFORMED_BASE_RGB,
     .edits = {WORD(1, 0, OR, 0xFFFFFFu << 8)}},
    {.name = "overflow_entry_without_escape_is_malformed",
     .rule = "CNT-001",
     .result = SVDAG_ERR_MALFORMED,
     .make = overflow_entry_without_escape_is_malformed_bytes},
    {.name = "overflow_table_unsorted_is_malformed",
     .rule = "CNT-001",
     .result = SVDAG_ERR_MALFORMED,
     .make = overflow_table_unsorted_is_malformed_bytes},
    {.name = "overflow_entry_past_its_level_is_malformed",
     .rule = "CNT-001",
     .result = SVDAG_ERR_MALFORMED,
     .make = overflow_entry_past_its_level_is_malformed_bytes},
    {.name = "missing_prefix_overflow_entry_is_malformed",
     .rule = "CNT-001",
     .result = SVDAG_ERR_MALFORMED,
     .make = missing_prefix_overflow_entry_is_malformed_bytes},
    {.name = "overflow_value_small_enough_to_be_inline",
     .rule = "CNT-002",
     .result = SVDAG_ERR_MALFORMED,
     .make = overflow_value_small_enough_to_be_inline_is_malformed_bytes},
    {.name = "wrong_overflow_value_is_a_mismatch",
     .rule = "CNT-003",
     .result = SVDAG_ERR_COUNTER_MISMATCH,
     .make = wrong_overflow_value_is_a_mismatch_bytes},
    {.name = "raw_stream_element_count_other_than_the_attributes_is_malformed",
     .rule = "RAW-002",
     .result = SVDAG_ERR_MALFORMED,
     .make = raw_stream_element_count_other_than_the_attributes_is_malformed_bytes},
    {.name = "raw_stream_with_zero_channels_is_malformed",
     .rule = "RAW-001",
     .result = SVDAG_ERR_MALFORMED,
     .base = MALFORMED_BASE_RGB,
     .edits = {FIELD(PATCH_ATTRIBUTE_RAW, 0, 0, 4, SET, 0)}},
    {.name = "raw_stream_longer_than_its_elements_is_malformed",
     .rule = "RAW-001",
     .result = SVDAG_ERR_MALFORMED,
     .make = raw_stream_longer_than_its_elements_is_malformed_bytes},
    {.name = "attribute_stream_without_counters_is_malformed",
     .rule = "RAW-003",
     .result = SVDAG_ERR_MALFORMED,
     .make = attribute_stream_without_counters_is_malformed_bytes},
    {.name = "attribute_stream_params_out_of_sequence_are_malformed",
     .rule = "RAW-004",
     .result = SVDAG_ERR_MALFORMED,
     .make = attribute_stream_params_out_of_sequence_are_malformed_bytes},
    {.name = "coded_levels_out_of_order_are_malformed",
     .rule = "OCC-001",
     .result = SVDAG_ERR_MALFORMED,
     .make = coded_levels_out_of_order_are_malformed_bytes},
    {.name = "coded_and_dag_levels_mixed_are_malformed",
     .rule = "OCC-001",
     .result = SVDAG_ERR_MALFORMED,
     .make = coded_and_dag_levels_mixed_are_malformed_bytes},
    {.name = "coded_level_with_a_section_codec_is_malformed",
     .rule = "OCC-002",
     .result = SVDAG_ERR_MALFORMED,
     .make = coded_level_with_a_section_codec_is_malformed_bytes},
    {.name = "coded_level_length_mismatch_is_malformed",
     .rule = "OCC-003",
     .result = SVDAG_ERR_MALFORMED,
     .base = MALFORMED_BASE_CODED,
     .edits = {CODED(3, 8, 8, ADD, 1)}},
    {.name = "coded_part_root_not_zero_is_malformed",
     .rule = "OCC-004",
     .result = SVDAG_ERR_MALFORMED,
     .base = MALFORMED_BASE_CODED,
     .edits = {PART(0, 4, 4, SET, 7)}},
    {.name = "coded_node_count_off_by_one_is_malformed",
     .rule = "OCC-005",
     .result = SVDAG_ERR_MALFORMED,
     .base = MALFORMED_BASE_CODED,
     .edits = {CODED(6, 0, 8, ADD, 1)}},
    /* A count no level can hold: refused before the level is allocated. */
    {.name = "coded_node_count_above_the_voxels_is_refused",
     .rule = "OCC-005",
     .result = SVDAG_ERR_MALFORMED,
     .base = MALFORMED_BASE_CODED,
     .edits = {CODED(7, 0, 8, SET, 1ull << 60)}},
    /* The part table and geometry-info agree, the tree has one voxel more. */
    {.name = "coded_voxel_count_mismatch_is_a_counter_mismatch",
     .rule = "OCC-006",
     .result = SVDAG_ERR_COUNTER_MISMATCH,
     .base = MALFORMED_BASE_CODED,
     .edits = {PART(0, 8, 8, ADD, UINT64_MAX),
               FIELD(PATCH_GEOMETRY_INFO, 0, 16, 8, ADD, UINT64_MAX)}},
    {.name = "coded_stream_with_a_nonzero_first_byte_is_a_codec_error",
     .rule = "OCC-012",
     .result = SVDAG_ERR_CODEC,
     .base = MALFORMED_BASE_CODED,
     .edits = {CODED(2, 16, 1, SET, 1)}},
    {.name = "coded_stream_ending_early_is_a_codec_error",
     .rule = "OCC-012",
     .result = SVDAG_ERR_CODEC,
     .make = coded_stream_ending_early_is_a_codec_error_bytes},
    {.name = "coded_geometry_without_its_feature_bit_is_malformed",
     .rule = "CONT-030",
     .result = SVDAG_ERR_MALFORMED,
     .base = MALFORMED_BASE_CODED,
     .edits = {HEADER(PATCH_HDR_REQUIRED_FEATURES, 1, CLEAR, 1u << 5)},
     .fix = MALFORMED_FIX_HEADER},
    /* A valid file whose last levels cost more than a section may decode
     * to: a coded level counts as 64 bytes a node [OCC-014], while every
     * stored section stays within the limit. */
    {.name = "coded_level_above_the_decoded_section_limit_is_refused",
     .rule = "OCC-014",
     .result = SVDAG_ERR_LIMIT_EXCEEDED,
     .max_decoded_section = 8192,
     .base = MALFORMED_BASE_CODED},
};

#define CASE_COUNT (sizeof cases / sizeof cases[0])

size_t svdag_malformed_count(void) { return CASE_COUNT; }

const svdag_malformed_case *svdag_malformed_at(size_t index) {
    return index < CASE_COUNT ? &cases[index] : NULL;
}

const svdag_malformed_case *svdag_malformed_find(const char *name) {
    for (size_t i = 0; i < CASE_COUNT; i++)
        if (!strcmp(cases[i].name, name)) return &cases[i];
    return NULL;
}

static uint64_t get_le(const uint8_t *p, uint32_t width) {
    uint64_t v = 0;
    for (uint32_t i = 0; i < width; i++) v |= (uint64_t)p[i] << (8 * i);
    return v;
}

static void put_le(uint8_t *p, uint32_t width, uint64_t v) {
    for (uint32_t i = 0; i < width; i++) p[i] = (uint8_t)(v >> (8 * i));
}

/* Applies one edit to the field at p; false when it does not fit. */
static int apply(uint8_t *p, size_t room, const svdag_malformed_edit *ed) {
    if (ed->width > 8 || ed->offset > room || ed->width > room - ed->offset) return 0;
    uint8_t *f = p + ed->offset;
    uint64_t v = get_le(f, ed->width);
    switch (ed->op) {
    case MALFORMED_SET: v = ed->value; break;
    case MALFORMED_ADD: v += ed->value; break;
    case MALFORMED_OR: v |= ed->value; break;
    case MALFORMED_CLEAR: v &= ~ed->value; break;
    case MALFORMED_XOR: v ^= ed->value; break;
    }
    put_le(f, ed->width, v);
    return 1;
}

static uint8_t *make_from_data(const svdag_malformed_case *c, size_t *out_size) {
    const svdag_malformed_edit *edits = c->edits;
    size_t count = sizeof c->edits / sizeof c->edits[0];
    int header = edits[0].width && edits[0].section_type == 0;
    if (header) {
        /* Raw bytes: the layout must not undo the edit. */
        uint8_t *d = svdag_malformed_base_file(c->base, out_size);
        for (size_t i = 0; d && i < count && edits[i].width; i++)
            if (!apply(d, *out_size < PATCH_HEADER_SIZE ? *out_size : PATCH_HEADER_SIZE,
                       &edits[i])) {
                free(d);
                return NULL;
            }
        if (!d) return NULL;
        if (c->fix == MALFORMED_FIX_ALL) patch_fix_checksums(d, *out_size);
        if (c->fix == MALFORMED_FIX_DIRECTORY) patch_fix_directory_checksum(d, *out_size);
        if (c->fix == MALFORMED_FIX_HEADER || c->fix == MALFORMED_FIX_DIRECTORY)
            patch_fix_header_checksum(d);
        return d;
    }
    /* Section fields: edited in the model, laid out again with every
     * offset, length and checksum repaired. */
    base b = open_base(c->base);
    for (size_t i = 0; i < count && edits[i].width; i++) {
        patch_section *s = section(&b, edits[i].section_type, edits[i].param);
        if (!apply(s->bytes, s->length, &edits[i])) {
            fprintf(stderr, "%s: edit %zu does not fit its section\n", c->name, i);
            patch_free(&b.f);
            return NULL;
        }
    }
    return close_base(&b, out_size);
}

uint8_t *svdag_malformed_make(const svdag_malformed_case *c, size_t *out_size,
                              svdag_read_options *limits) {
    memset(limits, 0, sizeof *limits);
    limits->struct_size = sizeof *limits;
    limits->max_file_size = c->max_file_size;
    limits->max_decoded_section = c->max_decoded_section;
    limits->max_depth = c->max_depth;
    limits->max_sections = c->max_sections;
    limits->max_parts = c->max_parts;
    limits->max_metadata_entries = c->max_metadata_entries;
    *out_size = 0;
    return c->make ? c->make(out_size) : make_from_data(c, out_size);
}
