/* Re-encoding the attribute streams of an open file with another colour
 * codec (svdag encode, the Python bindings): every other section is copied
 * as stored, so geometry, metadata and unknown optional sections survive
 * byte for byte [DIR-006]; the file is reassembled in directory order with
 * the canonical layout of [CONT-009]. */
#include "color_codec.h"
#include "geometry_coded.h"
#include "reader_internal.h"

#include <zstd.h>

typedef struct out_part {
    uint32_t type, flags, param, codec;
    const uint8_t *stored; /* bytes to write */
    uint64_t stored_length, decoded_length, checksum;
    uint8_t *owned; /* non-NULL when stored points into it */
    size_t owned_size;
} out_part;

typedef struct part_list {
    out_part *p;
    size_t n, capacity;
    const svdag_allocator *a;
} part_list;

static out_part *add_part(part_list *l) {
    if (!svdag_grow(l->a, (void **)&l->p, &l->capacity, l->n + 1, sizeof *l->p)) return NULL;
    out_part *p = &l->p[l->n++];
    memset(p, 0, sizeof *p);
    return p;
}

static void free_parts(part_list *l) {
    for (size_t i = 0; i < l->n; i++) svdag_free(l->a, l->p[i].owned, l->p[i].owned_size);
    svdag_free(l->a, l->p, l->capacity * sizeof *l->p);
}

static svdag_result compress_part(part_list *l, out_part *p, int zstd_level);

/* Takes ownership of b's bytes as an uncompressed (or, when asked and
 * smaller, zstd) section. */
static svdag_result add_buffer(part_list *l, uint32_t type, uint32_t param, codec_buffer *b,
                               int zstd_level) {
    out_part *p = add_part(l);
    if (!p) return SVDAG_ERR_OUT_OF_MEMORY;
    p->type = type;
    p->param = param;
    p->decoded_length = b->size;
    p->owned = b->data;
    p->owned_size = b->capacity;
    p->stored = b->data;
    p->stored_length = b->size;
    b->data = NULL;
    b->size = b->capacity = 0;
    return compress_part(l, p, zstd_level);
}

/* Replaces an uncompressed part's stored bytes by zstd's, when asked and
 * smaller, and sets its checksum. */
static svdag_result compress_part(part_list *l, out_part *p, int zstd_level) {
    if (zstd_level > 0 && p->stored_length) {
        size_t bound = ZSTD_compressBound((size_t)p->stored_length);
        uint8_t *c = svdag_alloc(l->a, bound);
        if (!c) return SVDAG_ERR_OUT_OF_MEMORY;
        size_t n = ZSTD_compress(c, bound, p->stored, (size_t)p->stored_length, zstd_level);
        if (!ZSTD_isError(n) && n < p->stored_length) {
            svdag_free(l->a, p->owned, p->owned_size);
            p->owned = c;
            p->owned_size = bound;
            p->stored = c;
            p->stored_length = n;
            p->codec = SVDAG_CODEC_ZSTD;
        } else {
            svdag_free(l->a, c, bound);
        }
    }
    p->checksum = svdag_xxh64(p->stored, (size_t)p->stored_length);
    return SVDAG_OK;
}

/* The level re-encoded and re-compressed sections get (0 = 19). */
static int zstd_level_of(const svdag_reencode_options *o) {
    return o->zstd_level ? o->zstd_level : 19;
}

static bool selected(const svdag_reencode_options *o, const reader_stream *s, uint32_t index) {
    if (o->stream_mask) return index < 64 && (o->stream_mask >> index & 1);
    if (o->color->codec == SVDAG_COLOR_RAW) return s->info.color_codec != SVDAG_COLOR_RAW;
    const codec_vtable *c = codec_for_id(o->color->codec);
    return c && s->info.channel_type == SVDAG_CHANNEL_U8 &&
           s->info.channel_count >= c->min_channels && s->info.channel_count <= c->max_channels;
}

/* The new sections of one stream. */
static svdag_result reencode_stream(const svdag_reader *r, const svdag_reencode_options *o,
                                    uint32_t stream, part_list *l, svdag_error *e) {
    const reader_stream *s = &r->streams[stream];
    const svdag_attribute_stream_info *si = &s->info;
    if (!si->decodable)
        return svdag_fail(e, SVDAG_ERR_UNSUPPORTED_CODEC, NULL, UINT64_MAX,
                          "stream %u (%s) cannot be decoded by this build", stream,
                          svdag_color_codec_name(si->color_codec));
    const svdag_allocator *a = l->a;
    size_t bytes = (size_t)si->element_count * si->element_size;
    uint8_t *elements = svdag_alloc(a, bytes);
    if (!elements) return svdag_fail(e, SVDAG_ERR_OUT_OF_MEMORY, NULL, UINT64_MAX, "out of memory");
    svdag_result res =
        svdag_reader_attribute_range(r, stream, 0, si->element_count, elements, bytes);
    int level = o->zstd ? zstd_level_of(o) : 0;
    if (!res && o->color->codec == SVDAG_COLOR_RAW) {
        codec_buffer b = {a, NULL, 0, 0, false};
        uint8_t *h = codec_buffer_append(&b, NULL, SVDAG_RAW_HEADER_SIZE);
        if (h) {
            svdag_store32(h, si->channel_count);
            svdag_store32(h + 4, (uint32_t)si->channel_type);
            svdag_store32(h + 8, (uint32_t)si->semantic);
            svdag_store64(h + 16, si->element_count);
        }
        if (bytes) codec_buffer_append(&b, elements, bytes);
        res = b.failed ? SVDAG_ERR_OUT_OF_MEMORY
                       : add_buffer(l, SVDAG_SECTION_ATTRIBUTE_RAW, stream, &b, level);
        codec_buffer_free(&b);
    } else if (!res) {
        if (si->channel_type != SVDAG_CHANNEL_U8) {
            res = SVDAG_ERR_INVALID_ARGUMENT;
        } else {
            codec_buffer section = {0}, index = {0};
            uint32_t type = 0;
            svdag_color_report *rep = svdag_color_report_slot(o->color, stream);
            res = svdag_color_encode_stream(a, o->color, 1, si->channel_count,
                                            (uint32_t)si->semantic, elements, si->element_count,
                                            &section, &index, &type, rep);
            if (!res && index.size)
                res = add_buffer(l, SVDAG_SECTION_CHUNK_INDEX, stream, &index, 0);
            if (!res) res = add_buffer(l, type, stream, &section, index.size ? 0 : level);
            codec_buffer_free(&section);
            codec_buffer_free(&index);
        }
    }
    svdag_free(a, elements, bytes);
    if (res && e && !e->message[0])
        svdag_fail(e, res, NULL, UINT64_MAX, "re-encoding stream %u: %s", stream,
                   svdag_result_string(res));
    return res;
}

static bool is_stream_type(uint32_t t) {
    return t == SVDAG_SECTION_ATTRIBUTE_RAW || t == SVDAG_SECTION_COLOR_LEGACY_IB ||
           t == SVDAG_SECTION_COLOR_FIXED_IA || t == SVDAG_SECTION_COLOR_NATIVE;
}

static svdag_result assemble(const svdag_reader *r, part_list *l, bool expanded, void **out_data,
                             size_t *out_size) {
    uint64_t dir_end = SVDAG_HEADER_SIZE + (uint64_t)l->n * SVDAG_DIR_ENTRY_SIZE;
    uint64_t pos = (dir_end + 63) & ~(uint64_t)63, total = dir_end;
    for (size_t i = 0; i < l->n; i++) {
        total = pos + l->p[i].stored_length;
        pos = (total + 63) & ~(uint64_t)63;
    }
    if (total > SIZE_MAX) return SVDAG_ERR_LIMIT_EXCEEDED;
    uint8_t *f = svdag_calloc(l->a, 1, (size_t)total);
    if (!f) return SVDAG_ERR_OUT_OF_MEMORY;
    pos = (dir_end + 63) & ~(uint64_t)63;
    bool zstd_required = false;
    for (size_t i = 0; i < l->n; i++) {
        const out_part *p = &l->p[i];
        if (p->stored_length) memcpy(f + pos, p->stored, (size_t)p->stored_length);
        uint8_t *en = f + SVDAG_HEADER_SIZE + i * SVDAG_DIR_ENTRY_SIZE;
        svdag_store32(en + SVDAG_DIR_TYPE, p->type);
        svdag_store32(en + SVDAG_DIR_FLAGS, p->flags);
        svdag_store64(en + SVDAG_DIR_OFFSET, pos);
        svdag_store64(en + SVDAG_DIR_STORED_LENGTH, p->stored_length);
        svdag_store64(en + SVDAG_DIR_DECODED_LENGTH, p->decoded_length);
        svdag_store32(en + SVDAG_DIR_CODEC, p->codec);
        svdag_store32(en + SVDAG_DIR_PARAM, p->param);
        svdag_store64(en + SVDAG_DIR_CHECKSUM, p->checksum);
        if (p->codec == SVDAG_CODEC_ZSTD && (p->flags & SVDAG_SECTION_FLAG_REQUIRED))
            zstd_required = true;
        pos = (pos + p->stored_length + 63) & ~(uint64_t)63;
    }
    /* [CONT-030] the zstd bit follows the required sections' codecs; the
     * other feature bits describe the geometry, which is unchanged. */
    uint64_t features = r->required_features & ~SVDAG_FEATURE_ZSTD;
    if (zstd_required) features |= SVDAG_FEATURE_ZSTD;
    if (expanded) features &= ~SVDAG_FEATURE_CODED_GEOMETRY;
    memcpy(f, SVDAG_IDENTIFIER, SVDAG_IDENTIFIER_SIZE);
    svdag_store16(f + SVDAG_HDR_VERSION_MAJOR, SVDAG_FORMAT_VERSION_MAJOR);
    svdag_store16(f + SVDAG_HDR_VERSION_MINOR, r->version_minor);
    svdag_store16(f + SVDAG_HDR_HEADER_SIZE, SVDAG_HEADER_SIZE);
    svdag_store64(f + SVDAG_HDR_FILE_SIZE, total);
    svdag_store64(f + SVDAG_HDR_DIRECTORY_OFFSET, SVDAG_HEADER_SIZE);
    svdag_store32(f + SVDAG_HDR_SECTION_COUNT, (uint32_t)l->n);
    svdag_store32(f + SVDAG_HDR_ENTRY_SIZE, SVDAG_DIR_ENTRY_SIZE);
    svdag_store64(f + SVDAG_HDR_REQUIRED_FEATURES, features);
    svdag_store64(f + SVDAG_HDR_DIRECTORY_CHECKSUM,
                  svdag_xxh64(f + SVDAG_HEADER_SIZE, l->n * SVDAG_DIR_ENTRY_SIZE));
    svdag_store64(f + SVDAG_HDR_HEADER_CHECKSUM, svdag_xxh64(f, SVDAG_HDR_HEADER_CHECKSUM));
    *out_data = f;
    *out_size = (size_t)total;
    return SVDAG_OK;
}

/* Expanding coded geometry: the DAG levels the reader rebuilt, and a part
 * table with their roots ([OCC-004] gives 0 in the coded file). */
static svdag_result add_expanded_levels(const svdag_reader *r, part_list *l) {
    for (uint32_t level = 0; level < r->level_count; level++) {
        const uint8_t *d = NULL;
        size_t n = 0;
        if (!svdag_coded_level_bytes(r, level, &d, &n)) return SVDAG_ERR_NOT_AVAILABLE;
        out_part *p = add_part(l);
        if (!p) return SVDAG_ERR_OUT_OF_MEMORY;
        p->type = SVDAG_SECTION_GEOMETRY_LEVEL;
        p->flags = SVDAG_SECTION_FLAG_REQUIRED;
        p->param = level;
        p->stored = d;
        p->stored_length = p->decoded_length = n;
        p->checksum = svdag_xxh64(d, n);
    }
    return SVDAG_OK;
}

static svdag_result add_rooted_part_table(const svdag_reader *r, part_list *l,
                                          const reader_section *rs) {
    size_t n = (size_t)rs->info.decoded_length;
    out_part *p = add_part(l);
    if (!p) return SVDAG_ERR_OUT_OF_MEMORY;
    p->owned = svdag_alloc(l->a, n);
    if (!p->owned) return SVDAG_ERR_OUT_OF_MEMORY;
    p->owned_size = n;
    memcpy(p->owned, rs->data, n);
    for (uint32_t i = 0; i < r->part_count; i++)
        svdag_store32(p->owned + SVDAG_PART_TABLE_HEADER_SIZE + (size_t)i * SVDAG_PART_ENTRY_SIZE +
                          SVDAG_PART_ROOT,
                      r->parts[i].info.root);
    p->type = rs->info.type;
    p->flags = rs->info.flags;
    p->stored = p->owned;
    p->stored_length = p->decoded_length = n;
    p->checksum = svdag_xxh64(p->owned, n);
    return SVDAG_OK;
}

/* A chunk index of a prefix that holds it but not its stream. */
static bool index_before_a_missing_stream(const svdag_reader *r, uint32_t i) {
    return r->sections[i].info.type == SVDAG_SECTION_CHUNK_INDEX && i + 1 < r->section_count &&
           !r->sections[i + 1].processed;
}

static svdag_result reencode_checked(const svdag_reader *r, const svdag_reencode_options *o,
                                     const svdag_allocator *a, bool expand, void **out_data,
                                     size_t *out_size, svdag_error *e) {
    /* Expanding needs the geometry only: sections of a stream prefix that
     * have not arrived stay in the directory as empty entries of type 0. */
    if (!r->complete && !(expand && r->levels_ready == r->level_count && r->level_count))
        return svdag_fail(e, SVDAG_ERR_NOT_AVAILABLE, "STRM-003", UINT64_MAX,
                          "the file has not fully arrived");
    svdag_result decoded = svdag_sections_ensure_all(r, e);
    if (decoded) return decoded;
    if ((unsigned)o->color->codec > SVDAG_COLOR_NATIVE)
        return svdag_fail(e, SVDAG_ERR_INVALID_ARGUMENT, NULL, UINT64_MAX, "unknown codec %d",
                          (int)o->color->codec);
    if (o->color->codec != SVDAG_COLOR_RAW && !codec_for_id(o->color->codec))
        return svdag_fail(e, SVDAG_ERR_UNSUPPORTED_CODEC, NULL, UINT64_MAX,
                          "this build has no %s codec", svdag_color_codec_name(o->color->codec));
    if (!svdag_color_reports_valid(o->color))
        return svdag_fail(e, SVDAG_ERR_INVALID_ARGUMENT, NULL, UINT64_MAX,
                          "colour reports: struct_size not set in every element");
    svdag_color_reports_clear(o->color);
    part_list l = {NULL, 0, 0, a};
    svdag_result res = SVDAG_OK;
    for (uint32_t i = 0; i < r->section_count && !res; i++) {
        const reader_section *rs = &r->sections[i];
        const svdag_section_info *s = &rs->info;
        if (expand && s->type == SVDAG_SECTION_GEOMETRY_CODED) {
            if (s->param == 0) res = add_expanded_levels(r, &l);
            continue;
        }
        if (expand && s->type == SVDAG_SECTION_PART_TABLE) {
            res = add_rooted_part_table(r, &l, rs);
            continue;
        }
        bool stream = is_stream_type(s->type) && s->param < r->stream_count && r->streams;
        bool redo = !expand && stream && selected(o, &r->streams[s->param], s->param);
        if (!expand && s->type == SVDAG_SECTION_CHUNK_INDEX && s->param < r->stream_count &&
            r->streams && selected(o, &r->streams[s->param], s->param))
            continue; /* replaced with its stream */
        if (redo) {
            res = reencode_stream(r, o, s->param, &l, e);
            continue;
        }
        out_part *p = add_part(&l);
        if (!p) {
            res = SVDAG_ERR_OUT_OF_MEMORY;
            break;
        }
        p->type = s->type;
        p->flags = s->flags;
        p->param = s->param;
        if (expand && index_before_a_missing_stream(r, i)) {
            /* A chunk index whose stream has not arrived: a placeholder as
             * well, since kept it would index a placeholder [CHK-001]. */
            p->type = 0;
            p->flags = 0;
            p->param = 0;
            p->checksum = svdag_xxh64(NULL, 0);
        } else if (r->base) {
            p->stored = r->base + s->offset;
            p->codec = s->codec;
            p->stored_length = s->stored_length;
            p->decoded_length = s->decoded_length;
            p->checksum = s->checksum;
        } else if (rs->stored) {
            /* Stored bytes the reader kept (an unknown section of a file
             * read by svdag_reader_open_file): byte for byte. */
            p->stored = rs->stored;
            p->codec = s->codec;
            p->stored_length = s->stored_length;
            p->decoded_length = s->decoded_length;
            p->checksum = s->checksum;
        } else if (rs->data) {
            /* Decoded bytes only (a file or stream reader): a section that
             * was zstd-compressed is compressed again. */
            p->stored = rs->data;
            p->stored_length = p->decoded_length = s->decoded_length;
            res = compress_part(&l, p, s->codec == SVDAG_CODEC_ZSTD ? zstd_level_of(o) : 0);
        } else if (expand && !rs->processed) {
            /* Not arrived yet: an empty placeholder readers skip [DIR-006]. */
            p->type = 0;
            p->flags = 0;
            p->param = 0;
            p->checksum = svdag_xxh64(NULL, 0);
        } else {
            l.n--; /* an unknown section a streaming reader did not keep */
        }
    }
    if (!res) res = assemble(r, &l, expand, out_data, out_size);
    free_parts(&l);
    if (res && e && !e->message[0])
        svdag_fail(e, res, NULL, UINT64_MAX, "%s", svdag_result_string(res));
    return res;
}

svdag_result svdag_reencode_memory(const svdag_reader *reader,
                                   const svdag_reencode_options *options, void **out_data,
                                   size_t *out_size, svdag_error *out_error) {
    svdag_error_reset(out_error);
    if (!reader || !out_data || !out_size)
        return svdag_fail(out_error, SVDAG_ERR_INVALID_ARGUMENT, NULL, UINT64_MAX,
                          "no reader or output");
    *out_data = NULL;
    *out_size = 0;
    /* Normalized copies: the library's layout, and a colour struct that is
     * always there (NULL = raw). */
    svdag_reencode_options o;
    svdag_color_encode_options color;
    svdag_result in = SVDAG_STRUCT_IN(options, svdag_reencode_options, &o);
    if (!in) in = SVDAG_STRUCT_IN(o.color, svdag_color_encode_options, &color);
    if (in)
        return svdag_fail(out_error, in, NULL, UINT64_MAX, "re-encode options: %s",
                          in == SVDAG_ERR_INVALID_ARGUMENT ? "struct_size not set"
                                                           : "options this library lacks");
    o.color = &color;
    svdag_allocator a = svdag_allocator_or_default(&o.allocator);
    svdag_error local;
    svdag_error *e = out_error ? out_error : &local;
    svdag_error_reset(e);
    return svdag_error_finish(out_error,
                              reencode_checked(reader, &o, &a, false, out_data, out_size, e));
}

svdag_result svdag_expand_geometry_memory(const svdag_reader *reader,
                                          const svdag_allocator *allocator, void **out_data,
                                          size_t *out_size, svdag_error *out_error) {
    svdag_error_reset(out_error);
    if (!reader || !out_data || !out_size)
        return svdag_fail(out_error, SVDAG_ERR_INVALID_ARGUMENT, NULL, UINT64_MAX,
                          "no reader or output");
    *out_data = NULL;
    *out_size = 0;
    /* Every section is copied as stored: the default options, raw colour. */
    svdag_reencode_options o;
    svdag_color_encode_options color;
    memset(&o, 0, sizeof o);
    memset(&color, 0, sizeof color);
    o.color = &color;
    svdag_allocator a = svdag_allocator_or_default(allocator);
    svdag_error local;
    svdag_error *e = out_error ? out_error : &local;
    svdag_error_reset(e);
    bool coded = reader->coded != NULL;
    return svdag_error_finish(out_error,
                              reencode_checked(reader, &o, &a, coded, out_data, out_size, e));
}

svdag_result svdag_reencode_file(const svdag_reader *reader, const svdag_reencode_options *options,
                                 const char *path, svdag_error *out_error) {
    if (!path)
        return svdag_fail(out_error, SVDAG_ERR_INVALID_ARGUMENT, NULL, UINT64_MAX, "no path");
    void *data = NULL;
    size_t size = 0;
    svdag_result r = svdag_reencode_memory(reader, options, &data, &size, out_error);
    if (r) return r;
    r = svdag_write_file_atomic(path, data, size, out_error);
    /* The buffer came from the options' allocator (svdag_buffer_free
     * applies the same default for NULL). */
    svdag_buffer_free(options && options->struct_size ? &options->allocator : NULL, data, size);
    return r;
}
