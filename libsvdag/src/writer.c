/* Serialization of a built DAG (spec sections 2-9). Sections are written in
 * directory order [STRM-004], the streaming order of [DIR-010]; each starts on a 64-byte boundary
 * [CONT-004] and the gaps are zero [CONT-006]. */
#include "builder_internal.h"
#include "color_codec.h"
#include "geometry_coded.h"

#include <stdlib.h>
#include <zstd.h>

typedef struct out_section {
    uint32_t type, flags, param, codec;
    uint8_t *data; /* decoded bytes, owned */
    size_t size;
    uint8_t *stored; /* compressed bytes when codec != none, owned */
    size_t stored_size;
    uint64_t offset;
} out_section;

typedef struct section_list {
    out_section *s;
    size_t n, capacity;
    const svdag_allocator *a;
} section_list;

static uint8_t *add_section(section_list *l, uint32_t type, uint32_t param, size_t size,
                            bool required) {
    if (!svdag_grow(l->a, (void **)&l->s, &l->capacity, l->n + 1, sizeof *l->s)) return NULL;
    uint8_t *data = svdag_calloc(l->a, 1, size);
    if (!data) return NULL;
    out_section *s = &l->s[l->n++];
    memset(s, 0, sizeof *s);
    s->type = type;
    s->param = param;
    s->flags = required ? SVDAG_SECTION_FLAG_REQUIRED : 0;
    s->data = data;
    s->size = size;
    return data;
}

static void free_sections(section_list *l) {
    for (size_t i = 0; i < l->n; i++) {
        svdag_free(l->a, l->s[i].data, l->s[i].size);
        svdag_free(l->a, l->s[i].stored, l->s[i].stored_size);
    }
    svdag_free(l->a, l->s, l->capacity * sizeof *l->s);
}

static int compare_metadata(const void *x, const void *y) {
    const metadata_entry *a = x, *b = y;
    return strcmp(a->key, b->key);
}

/* [META-003] keys sorted bytewise; strcmp on unsigned chars orders UTF-8
 * bytewise. */
static const char *metadata_value(const svdag_builder *b, const char *key) {
    for (size_t i = 0; i < b->metadata_count; i++)
        if (strcmp(b->metadata[i].key, key) == 0) return b->metadata[i].value;
    return NULL;
}

static svdag_result add_metadata(section_list *l, svdag_builder *b) {
    if (b->metadata_count == 0) return SVDAG_OK;
    const char *voxel_size = metadata_value(b, "svdag.voxel_size");
    const char *transform = metadata_value(b, "svdag.transform");
    if (voxel_size && transform &&
        svdag_metadata_check_transform(voxel_size, transform)) /* [META-005] */
        return SVDAG_ERR_METADATA;
    qsort(b->metadata, b->metadata_count, sizeof *b->metadata, compare_metadata);
    b->metadata_index_stale = 1; /* the entries moved */
    size_t size = SVDAG_META_HEADER_SIZE;
    for (size_t i = 0; i < b->metadata_count; i++)
        size += 8 + strlen(b->metadata[i].key) + strlen(b->metadata[i].value);
    uint8_t *d = add_section(l, SVDAG_SECTION_METADATA, 0, size, false);
    if (!d) return SVDAG_ERR_OUT_OF_MEMORY;
    svdag_store32(d, (uint32_t)b->metadata_count);
    uint8_t *p = d + SVDAG_META_HEADER_SIZE;
    for (size_t i = 0; i < b->metadata_count; i++) {
        size_t kl = strlen(b->metadata[i].key), vl = strlen(b->metadata[i].value);
        svdag_store32(p, (uint32_t)kl);
        svdag_store32(p + 4, (uint32_t)vl);
        memcpy(p + 8, b->metadata[i].key, kl);
        memcpy(p + 8 + kl, b->metadata[i].value, vl);
        p += 8 + kl + vl;
    }
    return SVDAG_OK;
}

static svdag_result add_geometry(section_list *l, const svdag_builder *b, bool transport) {
    uint8_t *g = add_section(l, SVDAG_SECTION_GEOMETRY_INFO, 0, SVDAG_GEOMETRY_INFO_SIZE, true);
    if (!g) return SVDAG_ERR_OUT_OF_MEMORY;
    uint64_t voxels = 0;
    for (uint32_t p = 0; p < b->part_count; p++) voxels += b->parts[p].voxel_count;
    svdag_store32(g + SVDAG_GI_DEPTH, b->depth);
    svdag_store32(g + SVDAG_GI_LEVEL_COUNT, b->depth - 1);
    svdag_store32(g + SVDAG_GI_COUNTER_MODE, (uint32_t)b->counters);
    svdag_store32(g + SVDAG_GI_ATTRIBUTE_MODE, (uint32_t)b->attribute_mode);
    svdag_store64(g + SVDAG_GI_VOXEL_COUNT, voxels);
    svdag_store64(g + SVDAG_GI_ATTRIBUTE_COUNT, b->attribute_count);
    for (int i = 0; i < 3; i++) svdag_store32(g + SVDAG_GI_ORIGIN + 4 * i, (uint32_t)b->origin[i]);
    svdag_store32(g + SVDAG_GI_PART_COUNT, b->part_count);

    uint8_t *t = add_section(
        l, SVDAG_SECTION_PART_TABLE, 0,
        SVDAG_PART_TABLE_HEADER_SIZE + (size_t)b->part_count * SVDAG_PART_ENTRY_SIZE, true);
    if (!t) return SVDAG_ERR_OUT_OF_MEMORY;
    svdag_store32(t, b->part_count);
    for (uint32_t p = 0; p < b->part_count; p++) {
        uint8_t *e = t + SVDAG_PART_TABLE_HEADER_SIZE + (size_t)p * SVDAG_PART_ENTRY_SIZE;
        const builder_part *bp = &b->parts[p];
        svdag_store32(e + SVDAG_PART_ROOT_LEVEL, b->depth - bp->depth);
        /* [OCC-004] with coded geometry the roots come from the tree. */
        svdag_store32(e + SVDAG_PART_ROOT,
                      transport && bp->root != SVDAG_PART_EMPTY_ROOT ? 0 : bp->root);
        svdag_store64(e + SVDAG_PART_VOXEL_COUNT, bp->voxel_count);
        svdag_store64(e + SVDAG_PART_ATTRIBUTE_BASE, bp->attribute_base);
        svdag_store64(e + SVDAG_PART_ATTRIBUTE_COUNT, bp->attribute_count);
    }
    return SVDAG_OK;
}

static svdag_result add_levels(section_list *l, const svdag_builder *b) {
    uint32_t level_count = b->depth - 1;
    for (uint32_t li = 0; li < level_count; li++) {
        const built_level *lv = &b->levels[li];
        bool leaf = li + 1 == level_count;
        size_t items = leaf ? lv->leaf_count : lv->word_count;
        size_t payload = leaf ? 8 * items : ((4 * items + 7) & ~(size_t)7);
        size_t size =
            SVDAG_LEVEL_HEADER_SIZE + payload + SVDAG_OVERFLOW_ENTRY_SIZE * lv->overflow_count;
        uint8_t *d = add_section(l, SVDAG_SECTION_GEOMETRY_LEVEL, li, size, true);
        if (!d) return SVDAG_ERR_OUT_OF_MEMORY;
        svdag_store64(d, items);
        svdag_store64(d + 8, lv->overflow_count);
        uint8_t *p = d + SVDAG_LEVEL_HEADER_SIZE;
        if (leaf) {
            for (size_t i = 0; i < items; i++) svdag_store64(p + 8 * i, lv->leaves[i]);
        } else {
            for (size_t i = 0; i < items; i++) svdag_store32(p + 4 * i, lv->words[i]);
        }
        p += payload;
        for (size_t i = 0; i < lv->overflow_count; i++) {
            svdag_store64(p + 16 * i, lv->overflow[2 * i]);
            svdag_store64(p + 16 * i + 8, lv->overflow[2 * i + 1]);
        }
    }
    return SVDAG_OK;
}

/* The transport form (spec 7.5): one occupancy-coded section per tree
 * level instead of the DAG levels; never zstd-compressed [OCC-002]. The
 * coder (occupancy.c) is the decoder's mirror [OCC-020]. */
static svdag_result add_coded_levels(section_list *l, const svdag_builder *b) {
    coded_levels c;
    svdag_result r = svdag_coded_levels_encode(b, &c);
    for (uint32_t li = 0; li < c.count && !r; li++) {
        uint8_t *d = add_section(l, SVDAG_SECTION_GEOMETRY_CODED, li, c.size[li], true);
        if (!d)
            r = SVDAG_ERR_OUT_OF_MEMORY;
        else
            memcpy(d, c.data[li], c.size[li]);
    }
    svdag_coded_levels_free(l->a, &c);
    return r;
}

/* A coded stream: its chunk index (when chunked) right before it
 * [CHK-001], both optional [DIR-009], params = the stream index. */
static svdag_result add_coded_attributes(section_list *l, const svdag_builder *b) {
    codec_buffer section = {0}, index = {0};
    uint32_t type = 0;
    svdag_result r = svdag_color_encode_stream(
        l->a, &b->color, b->thread_count, b->attribute.channel_count,
        (uint32_t)b->attribute.semantic, b->attributes, b->attribute_count, &section, &index, &type,
        svdag_color_report_slot(&b->color, 0));
    if (!r && index.size) {
        uint8_t *d = add_section(l, SVDAG_SECTION_CHUNK_INDEX, 0, index.size, false);
        if (d)
            memcpy(d, index.data, index.size);
        else
            r = SVDAG_ERR_OUT_OF_MEMORY;
    }
    if (!r) {
        uint8_t *d = add_section(l, type, 0, section.size, false);
        if (d)
            memcpy(d, section.data, section.size);
        else
            r = SVDAG_ERR_OUT_OF_MEMORY;
    }
    codec_buffer_free(&section);
    codec_buffer_free(&index);
    return r;
}

static svdag_result add_attributes(section_list *l, const svdag_builder *b) {
    if (!b->element_size) return SVDAG_OK;
    if (b->color.codec != SVDAG_COLOR_RAW) return add_coded_attributes(l, b);
    size_t bytes = (size_t)b->attribute_count * b->element_size;
    uint8_t *d =
        add_section(l, SVDAG_SECTION_ATTRIBUTE_RAW, 0, SVDAG_RAW_HEADER_SIZE + bytes, false);
    if (!d) return SVDAG_ERR_OUT_OF_MEMORY;
    svdag_store32(d, b->attribute.channel_count);
    svdag_store32(d + 4, (uint32_t)b->attribute.channel_type);
    svdag_store32(d + 8, (uint32_t)b->attribute.semantic);
    svdag_store64(d + 16, b->attribute_count);
    /* Elements are stored as given: the caller's channels are little-endian
     * on the hosts we support, and the builder copied them verbatim. */
    if (bytes) memcpy(d + SVDAG_RAW_HEADER_SIZE, b->attributes, bytes);
    return SVDAG_OK;
}

/* Compresses the bulky sections; keeps a section raw when zstd does not
 * make it smaller, so a reader pays for decompression only where it helps. */
static svdag_result compress_sections(const svdag_builder *b, section_list *l,
                                      const svdag_write_options *o, bool *out_required_zstd) {
    *out_required_zstd = false;
    if (o->codec != SVDAG_CODEC_ZSTD) return SVDAG_OK;
    int level = o->zstd_level ? o->zstd_level : 19;
    for (size_t i = 0; i < l->n; i++) {
        out_section *s = &l->s[i];
        builder_progress(b, "compress", i, l->n);
        /* A chunked stream keeps codec none so that its chunks stay
         * addressable in the file [CHK-005]; its chunks carry their own. */
        bool coded = s->type == SVDAG_SECTION_COLOR_LEGACY_IB ||
                     s->type == SVDAG_SECTION_COLOR_FIXED_IA ||
                     s->type == SVDAG_SECTION_COLOR_NATIVE;
        if (coded && svdag_load32(s->data + SVDAG_CSTR_CHUNK_COUNT)) continue;
        if (s->type != SVDAG_SECTION_GEOMETRY_LEVEL && s->type != SVDAG_SECTION_ATTRIBUTE_RAW &&
            !coded)
            continue;
        size_t bound = ZSTD_compressBound(s->size);
        uint8_t *c = svdag_alloc(l->a, bound);
        if (!c) return SVDAG_ERR_OUT_OF_MEMORY;
        size_t n = ZSTD_compress(c, bound, s->data, s->size, level);
        if (ZSTD_isError(n) || n >= s->size) {
            svdag_free(l->a, c, bound);
            continue;
        }
        /* Shrink to the exact size so the stored buffer's size is known. */
        uint8_t *exact = svdag_alloc(l->a, n);
        if (!exact) {
            svdag_free(l->a, c, bound);
            return SVDAG_ERR_OUT_OF_MEMORY;
        }
        memcpy(exact, c, n);
        svdag_free(l->a, c, bound);
        s->stored = exact;
        s->stored_size = n;
        s->codec = SVDAG_CODEC_ZSTD;
        if (s->flags & SVDAG_SECTION_FLAG_REQUIRED) *out_required_zstd = true;
    }
    return SVDAG_OK;
}

static size_t align64(size_t n) { return (n + 63) & ~(size_t)63; }

static svdag_result serialize(svdag_builder *b, const svdag_write_options *o, void **out_data,
                              size_t *out_size) {
    section_list l = {0};
    l.a = &b->allocator;
    svdag_color_reports_clear(&b->color);
    bool transport = o->geometry == SVDAG_GEOMETRY_TRANSPORT;
    svdag_result r = add_metadata(&l, b);
    if (!r) r = add_geometry(&l, b, transport);
    if (!r) r = transport ? add_coded_levels(&l, b) : add_levels(&l, b);
    if (!r) r = add_attributes(&l, b);
    bool zstd_required = false;
    if (!r) r = compress_sections(b, &l, o, &zstd_required);
    if (r) {
        free_sections(&l);
        return r;
    }
    size_t dir_end = SVDAG_HEADER_SIZE + l.n * SVDAG_DIR_ENTRY_SIZE;
    size_t pos = align64(dir_end);
    for (size_t i = 0; i < l.n; i++) {
        l.s[i].offset = pos;
        pos = align64(pos + (l.s[i].stored ? l.s[i].stored_size : l.s[i].size));
    }
    /* The file ends right after the last section, not at its alignment. */
    size_t total = l.n ? (size_t)l.s[l.n - 1].offset +
                             (l.s[l.n - 1].stored ? l.s[l.n - 1].stored_size : l.s[l.n - 1].size)
                       : dir_end;
    uint8_t *f = svdag_calloc(l.a, 1, total);
    if (!f) {
        free_sections(&l);
        return SVDAG_ERR_OUT_OF_MEMORY;
    }
    uint64_t features = SVDAG_FEATURE_GEOMETRY; /* [CONT-030] */
    if (b->counters == SVDAG_COUNTERS_PER_POINTER) features |= SVDAG_FEATURE_PER_POINTER_COUNTERS;
    if (b->attribute_mode == SVDAG_ATTRIBUTES_LOD) features |= SVDAG_FEATURE_LOD_ATTRIBUTES;
    if (zstd_required) features |= SVDAG_FEATURE_ZSTD;
    bool parts = b->part_count > 1;
    for (uint32_t p = 0; p < b->part_count; p++) parts |= b->parts[p].depth != b->depth;
    if (parts) features |= SVDAG_FEATURE_PARTS;
    if (transport) features |= SVDAG_FEATURE_CODED_GEOMETRY;

    for (size_t i = 0; i < l.n; i++) {
        const out_section *s = &l.s[i];
        const uint8_t *stored = s->stored ? s->stored : s->data;
        size_t stored_size = s->stored ? s->stored_size : s->size;
        memcpy(f + s->offset, stored, stored_size);
        uint8_t *e = f + SVDAG_HEADER_SIZE + i * SVDAG_DIR_ENTRY_SIZE;
        svdag_store32(e + SVDAG_DIR_TYPE, s->type);
        svdag_store32(e + SVDAG_DIR_FLAGS, s->flags);
        svdag_store64(e + SVDAG_DIR_OFFSET, s->offset);
        svdag_store64(e + SVDAG_DIR_STORED_LENGTH, stored_size);
        svdag_store64(e + SVDAG_DIR_DECODED_LENGTH, s->size);
        svdag_store32(e + SVDAG_DIR_CODEC, s->codec);
        svdag_store32(e + SVDAG_DIR_PARAM, s->param);
        svdag_store64(e + SVDAG_DIR_CHECKSUM, svdag_xxh64(stored, stored_size));
    }
    memcpy(f, SVDAG_IDENTIFIER, SVDAG_IDENTIFIER_SIZE);
    svdag_store16(f + SVDAG_HDR_VERSION_MAJOR, SVDAG_FORMAT_VERSION_MAJOR);
    /* [CONT-022] 1.0 has no optional features, so the minor version is 0. */
    svdag_store16(f + SVDAG_HDR_VERSION_MINOR, SVDAG_FORMAT_VERSION_MINOR);
    svdag_store16(f + SVDAG_HDR_HEADER_SIZE, SVDAG_HEADER_SIZE);
    svdag_store64(f + SVDAG_HDR_FILE_SIZE, total);
    svdag_store64(f + SVDAG_HDR_DIRECTORY_OFFSET, SVDAG_HEADER_SIZE);
    svdag_store32(f + SVDAG_HDR_SECTION_COUNT, (uint32_t)l.n);
    svdag_store32(f + SVDAG_HDR_ENTRY_SIZE, SVDAG_DIR_ENTRY_SIZE);
    svdag_store64(f + SVDAG_HDR_REQUIRED_FEATURES, features);
    svdag_store64(f + SVDAG_HDR_DIRECTORY_CHECKSUM,
                  svdag_xxh64(f + SVDAG_HEADER_SIZE, l.n * SVDAG_DIR_ENTRY_SIZE));
    svdag_store64(f + SVDAG_HDR_HEADER_CHECKSUM, svdag_xxh64(f, SVDAG_HDR_HEADER_CHECKSUM));
    free_sections(&l);
    *out_data = f;
    *out_size = total;
    return SVDAG_OK;
}

static svdag_result write_memory_checked(svdag_builder *b, const svdag_write_options *options,
                                         void **out_data, size_t *out_size, svdag_error *e) {
    svdag_write_options o;
    svdag_result r = SVDAG_STRUCT_IN(options, svdag_write_options, &o);
    if (r)
        return svdag_fail(e, r, NULL, UINT64_MAX, "write options: %s",
                          r == SVDAG_ERR_INVALID_ARGUMENT ? "struct_size not set"
                                                          : "options this library lacks");
    /* [DIR-004] only codecs every reader knows are written. */
    if ((unsigned)o.codec > SVDAG_CODEC_ZSTD)
        return svdag_fail(e, SVDAG_ERR_INVALID_ARGUMENT, "DIR-004", UINT64_MAX,
                          "unknown section codec %u", (unsigned)o.codec);
    if ((unsigned)o.geometry > SVDAG_GEOMETRY_TRANSPORT)
        return svdag_fail(e, SVDAG_ERR_INVALID_ARGUMENT, NULL, UINT64_MAX,
                          "unknown geometry form %u", (unsigned)o.geometry);
    r = svdag_builder_build(b);
    if (r)
        return svdag_fail(e, r, NULL, UINT64_MAX, "building the DAG: %s", svdag_result_string(r));
    r = serialize(b, &o, out_data, out_size);
    if (r == SVDAG_ERR_METADATA)
        return svdag_fail(e, r, "META-005", UINT64_MAX,
                          "svdag.transform does not scale by svdag.voxel_size");
    if (r) return svdag_fail(e, r, NULL, UINT64_MAX, "writing: %s", svdag_result_string(r));
    return SVDAG_OK;
}

svdag_result svdag_builder_write_memory(svdag_builder *b, const svdag_write_options *options,
                                        void **out_data, size_t *out_size, svdag_error *out_error) {
    svdag_error_reset(out_error);
    if (!b || !out_data || !out_size)
        return svdag_fail(out_error, SVDAG_ERR_INVALID_ARGUMENT, NULL, UINT64_MAX,
                          "no builder or output");
    *out_data = NULL;
    *out_size = 0;
    return svdag_error_finish(out_error,
                              write_memory_checked(b, options, out_data, out_size, out_error));
}

svdag_result svdag_builder_write_file(svdag_builder *b, const svdag_write_options *options,
                                      const char *path, svdag_error *out_error) {
    svdag_error_reset(out_error);
    if (!b || !path)
        return svdag_fail(out_error, SVDAG_ERR_INVALID_ARGUMENT, NULL, UINT64_MAX,
                          "no builder or path");
    void *data = NULL;
    size_t size = 0;
    svdag_result r = svdag_builder_write_memory(b, options, &data, &size, out_error);
    if (r) return r;
    builder_progress(b, "write", 0, size);
    r = svdag_write_file_atomic(path, data, size, out_error);
    builder_progress(b, "write", size, size);
    svdag_free(&b->allocator, data, size);
    return r;
}
