/* Container parsing (spec sections 2-4), section decoding, the complete and
 * the streaming (prefix) open paths, and the reader's accessors. Both open
 * paths run every section through process_section, so a file fed in pieces
 * gets exactly the checks of a file opened whole. */
#include "reader_internal.h"
#include "geometry_coded.h"

#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>
#include <zstd.h>

#define KIB 1024ull
#define GIB (KIB * KIB * KIB)
/* Largest output of a zstd frame per input byte (RLE blocks). */
#define ZSTD_MAX_EXPANSION 32768u

static void apply_default_limits(svdag_read_options *l) {
    if (!l->max_file_size) l->max_file_size = 1024 * GIB;
    if (!l->max_decoded_section) l->max_decoded_section = 16 * GIB;
    if (!l->max_total_memory) l->max_total_memory = 64 * GIB;
    if (!l->max_depth || l->max_depth > SVDAG_MAX_DEPTH) l->max_depth = SVDAG_MAX_DEPTH;
    if (!l->max_sections) l->max_sections = 4096;
    if (!l->max_parts) l->max_parts = 65536;
    if (!l->max_metadata_entries) l->max_metadata_entries = 65536;
    if (!l->max_expansion) l->max_expansion = 1024;
}

svdag_result svdag_reader_new(const svdag_read_options *options, svdag_reader **out,
                              svdag_error *e) {
    svdag_read_options o;
    svdag_result res = SVDAG_STRUCT_IN(options, svdag_read_options, &o);
    if (res)
        return svdag_fail(e, res, NULL, UINT64_MAX, "read options: %s",
                          res == SVDAG_ERR_INVALID_ARGUMENT ? "struct_size not set"
                                                            : "options this library lacks");
    svdag_allocator a = svdag_allocator_or_default(&o.allocator);
    svdag_reader *r = svdag_calloc(&a, 1, sizeof *r);
    if (!r) return svdag_fail(e, SVDAG_ERR_OUT_OF_MEMORY, NULL, UINT64_MAX, "out of memory");
    r->allocator = a;
    r->limits = o;
    r->skip_checksums = o.skip_checksums;
    r->metadata_section = UINT32_MAX;
    apply_default_limits(&r->limits);
    if (pthread_mutex_init(&r->lazy_lock, NULL) != 0) {
        svdag_free(&a, r, sizeof *r);
        return svdag_fail(e, SVDAG_ERR_OUT_OF_MEMORY, NULL, UINT64_MAX, "no lock for the reader");
    }
    *out = r;
    return SVDAG_OK;
}

static bool reserve_memory(svdag_reader *r, uint64_t bytes) {
    return reader_reserve_memory(r, bytes);
}

static const char *section_type_name(uint32_t type) {
    switch (type) {
    case SVDAG_SECTION_METADATA: return "metadata";
    case SVDAG_SECTION_GEOMETRY_INFO: return "geometry-info";
    case SVDAG_SECTION_GEOMETRY_LEVEL: return "geometry-level";
    case SVDAG_SECTION_PART_TABLE: return "part-table";
    case SVDAG_SECTION_ATTRIBUTE_RAW: return "attribute-raw";
    case SVDAG_SECTION_COLOR_LEGACY_IB: return "color-legacy-ib";
    case SVDAG_SECTION_COLOR_FIXED_IA: return "color-fixed-ia";
    case SVDAG_SECTION_COLOR_NATIVE: return "color-native";
    case SVDAG_SECTION_CHUNK_INDEX: return "chunk-index";
    case SVDAG_SECTION_GEOMETRY_CODED: return "geometry-coded";
    default: return "unknown";
    }
}

/* Attribute streams share one index space (the section param), whatever
 * their codec [RAW-004]. */
static bool type_is_stream(uint32_t t) {
    return t == SVDAG_SECTION_ATTRIBUTE_RAW || t == SVDAG_SECTION_COLOR_LEGACY_IB ||
           t == SVDAG_SECTION_COLOR_FIXED_IA || t == SVDAG_SECTION_COLOR_NATIVE;
}

bool svdag_section_type_known(uint32_t t) {
    return t == SVDAG_SECTION_METADATA || t == SVDAG_SECTION_GEOMETRY_INFO ||
           t == SVDAG_SECTION_GEOMETRY_LEVEL || t == SVDAG_SECTION_PART_TABLE ||
           type_is_stream(t) || t == SVDAG_SECTION_CHUNK_INDEX || t == SVDAG_SECTION_GEOMETRY_CODED;
}

static bool type_required(uint32_t t) {
    return t == SVDAG_SECTION_GEOMETRY_INFO || t == SVDAG_SECTION_GEOMETRY_LEVEL ||
           t == SVDAG_SECTION_PART_TABLE || t == SVDAG_SECTION_GEOMETRY_CODED;
}

/* Identifier check on however many bytes there are (>= 1). */
svdag_result svdag_check_identifier(const uint8_t *p, size_t n, svdag_error *e) {
    size_t m = n < SVDAG_IDENTIFIER_SIZE ? n : SVDAG_IDENTIFIER_SIZE;
    if (memcmp(p, SVDAG_IDENTIFIER, m) == 0) {
        if (m < SVDAG_IDENTIFIER_SIZE)
            return svdag_fail(e, SVDAG_ERR_TRUNCATED, "CONT-007", n,
                              "file ends after %zu bytes, inside the identifier", n);
        return SVDAG_OK;
    }
    /* [CONT-010] text-mode transfers rewrite CR/LF and strip the high bit,
     * but leave the letters alone. */
    if (n >= 6 && memcmp(p + 1, "SVDAG", 5) == 0)
        return svdag_fail(e, SVDAG_ERR_TRANSFER_DAMAGE, "CONT-014", 0,
                          "identifier damaged (CR/LF or 8-bit translation in transfer)");
    /* Too few bytes to tell transfer damage from a foreign file: a
     * streaming reader must wait, or its verdict would depend on how the
     * bytes were split. */
    if (n < 6 && memcmp(p + 1, "SVDAG", n - 1) == 0)
        return svdag_fail(e, SVDAG_ERR_TRUNCATED, "CONT-007", n,
                          "file ends after %zu bytes, inside the identifier", n);
    return svdag_fail(e, SVDAG_ERR_NOT_SVDAG, "CONT-010", 0, "not an svdag file");
}

/* [CONT-002] the 64-byte header. [CONT-021] only the major version is
 * refused; any minor version of major 1 is read (it only adds optional
 * sections and feature bits, which are checked where they appear). */
svdag_result svdag_parse_header(svdag_reader *r, const uint8_t *h, svdag_error *e) {
    svdag_result res = svdag_check_identifier(h, SVDAG_HEADER_SIZE, e);
    if (res) return res;
    r->version_major = svdag_load16(h + SVDAG_HDR_VERSION_MAJOR);
    r->version_minor = svdag_load16(h + SVDAG_HDR_VERSION_MINOR);
    if (r->version_major != SVDAG_FORMAT_VERSION_MAJOR)
        return svdag_fail(e, SVDAG_ERR_UNSUPPORTED_VERSION, "CONT-020", SVDAG_HDR_VERSION_MAJOR,
                          "major version %u (this reader implements %d)", r->version_major,
                          SVDAG_FORMAT_VERSION_MAJOR);
    /* A validation goes on past a damaged checksum or feature bits: the
     * fields are still range-checked below, one by one. */
    if (svdag_load64(h + SVDAG_HDR_HEADER_CHECKSUM) != svdag_xxh64(h, SVDAG_HDR_HEADER_CHECKSUM))
        SVDAG_GLOBAL_FAIL(r, e,
                          svdag_fail(e, SVDAG_ERR_CHECKSUM, "CONT-011", SVDAG_HDR_HEADER_CHECKSUM,
                                     "header checksum mismatch"));
    if (svdag_load16(h + SVDAG_HDR_HEADER_SIZE) != SVDAG_HEADER_SIZE ||
        svdag_load32(h + SVDAG_HDR_ENTRY_SIZE) != SVDAG_DIR_ENTRY_SIZE)
        return svdag_fail(e, SVDAG_ERR_MALFORMED, "CONT-012", SVDAG_HDR_HEADER_SIZE,
                          "header size %u / directory entry size %u (expected 64 / 48)",
                          svdag_load16(h + SVDAG_HDR_HEADER_SIZE),
                          svdag_load32(h + SVDAG_HDR_ENTRY_SIZE));
    if (svdag_load64(h + SVDAG_HDR_DIRECTORY_OFFSET) != SVDAG_HEADER_SIZE)
        return svdag_fail(e, SVDAG_ERR_MALFORMED, "CONT-003", SVDAG_HDR_DIRECTORY_OFFSET,
                          "directory offset is not 64");
    r->file_size = svdag_load64(h + SVDAG_HDR_FILE_SIZE);
    if (r->file_size > r->limits.max_file_size)
        return svdag_fail(e, SVDAG_ERR_LIMIT_EXCEEDED, "LIM-001", SVDAG_HDR_FILE_SIZE,
                          "declared file size %llu exceeds the limit %llu",
                          (unsigned long long)r->file_size,
                          (unsigned long long)r->limits.max_file_size);
    r->section_count = svdag_load32(h + SVDAG_HDR_SECTION_COUNT);
    if (r->section_count > r->limits.max_sections)
        return svdag_fail(e, SVDAG_ERR_LIMIT_EXCEEDED, "LIM-001", SVDAG_HDR_SECTION_COUNT,
                          "%u sections exceed the limit %u", r->section_count,
                          r->limits.max_sections);
    uint64_t dir_end = SVDAG_HEADER_SIZE + (uint64_t)r->section_count * SVDAG_DIR_ENTRY_SIZE;
    if (dir_end > r->file_size)
        return svdag_fail(e, SVDAG_ERR_OUT_OF_BOUNDS, "CONT-016", SVDAG_HDR_SECTION_COUNT,
                          "directory of %u entries does not fit in the declared file size",
                          r->section_count);
    r->required_features = svdag_load64(h + SVDAG_HDR_REQUIRED_FEATURES);
    if (r->required_features & ~SVDAG_FEATURES_KNOWN)
        SVDAG_GLOBAL_FAIL(
            r, e,
            svdag_fail(e, SVDAG_ERR_UNSUPPORTED_FEATURE, "CONT-031", SVDAG_HDR_REQUIRED_FEATURES,
                       "unknown required feature bits 0x%llx",
                       (unsigned long long)(r->required_features & ~SVDAG_FEATURES_KNOWN)));
    if (!(r->required_features & SVDAG_FEATURE_GEOMETRY))
        SVDAG_GLOBAL_FAIL(r, e,
                          svdag_fail(e, SVDAG_ERR_MALFORMED, "CONT-030",
                                     SVDAG_HDR_REQUIRED_FEATURES,
                                     "the geometry feature bit is not set"));
    r->have_header = 1;
    return SVDAG_OK;
}

/* Position of a section type in the order of [DIR-010]. */
static int order_rank(uint32_t type) {
    switch (type) {
    case SVDAG_SECTION_METADATA: return 0;
    case SVDAG_SECTION_GEOMETRY_INFO: return 1;
    case SVDAG_SECTION_PART_TABLE: return 2;
    case SVDAG_SECTION_GEOMETRY_LEVEL: return 3;
    case SVDAG_SECTION_GEOMETRY_CODED: return 3;
    default: return 4;
    }
}

/* Whether a directory entry from `from` on is a geometry level with an
 * index in [lo, hi): a level that comes out of order rather than missing. */
static bool level_follows(const uint8_t *d, uint32_t from, uint32_t count, uint32_t lo,
                          uint32_t hi) {
    for (uint32_t j = from; j < count; j++) {
        const uint8_t *p = d + (size_t)j * SVDAG_DIR_ENTRY_SIZE;
        uint32_t param = svdag_load32(p + SVDAG_DIR_PARAM);
        if (svdag_load32(p + SVDAG_DIR_TYPE) == SVDAG_SECTION_GEOMETRY_LEVEL && param >= lo &&
            param < hi)
            return true;
    }
    return false;
}

/* In a validation an entry's first problem is reported and the entry
 * skipped; in an open it ends the parse. */
#define GLOBAL_FAIL(expr) SVDAG_GLOBAL_FAIL(r, e, expr)
#define ENTRY_FAIL(expr)                                                                           \
    do {                                                                                           \
        svdag_result failed_ = (expr);                                                             \
        if (!r->sink || !svdag_report(r, SVDAG_SEVERITY_ERROR, e, i)) return failed_;              \
        r->sections[i].bad = 1;                                                                    \
        goto next_entry;                                                                           \
    } while (0)

svdag_result svdag_parse_directory(svdag_reader *r, const uint8_t *h, const uint8_t *d,
                                   svdag_error *e) {
    uint64_t dir_size = (uint64_t)r->section_count * SVDAG_DIR_ENTRY_SIZE;
    if (svdag_load64(h + SVDAG_HDR_DIRECTORY_CHECKSUM) != svdag_xxh64(d, (size_t)dir_size))
        GLOBAL_FAIL(svdag_fail(e, SVDAG_ERR_CHECKSUM, "CONT-013", SVDAG_HDR_DIRECTORY_CHECKSUM,
                               "directory checksum mismatch"));
    r->sections =
        svdag_calloc(&r->allocator, r->section_count ? r->section_count : 1, sizeof *r->sections);
    if (!r->sections) return SVDAG_ERR_OUT_OF_MEMORY;
    uint64_t previous_end = SVDAG_HEADER_SIZE + dir_size;
    int rank = 0, seen_geometry = 0, seen_parts = 0, seen_meta = 0;
    uint32_t next_level = 0, next_stream = 0, next_coded = 0;
    bool any_required_zstd = false;
    for (uint32_t i = 0; i < r->section_count; i++) {
        const uint8_t *p = d + (size_t)i * SVDAG_DIR_ENTRY_SIZE;
        uint64_t at = SVDAG_HEADER_SIZE + (uint64_t)i * SVDAG_DIR_ENTRY_SIZE;
        svdag_section_info *s = &r->sections[i].info;
        s->type = svdag_load32(p + SVDAG_DIR_TYPE);
        s->flags = svdag_load32(p + SVDAG_DIR_FLAGS);
        s->offset = svdag_load64(p + SVDAG_DIR_OFFSET);
        s->stored_length = svdag_load64(p + SVDAG_DIR_STORED_LENGTH);
        s->decoded_length = svdag_load64(p + SVDAG_DIR_DECODED_LENGTH);
        s->codec = svdag_load32(p + SVDAG_DIR_CODEC);
        s->param = svdag_load32(p + SVDAG_DIR_PARAM);
        s->checksum = svdag_load64(p + SVDAG_DIR_CHECKSUM);
        s->type_name = section_type_name(s->type);
        if (s->flags & ~SVDAG_SECTION_FLAG_REQUIRED)
            ENTRY_FAIL(svdag_fail(e, SVDAG_ERR_MALFORMED, "DIR-001", at + SVDAG_DIR_FLAGS,
                                  "section %u: reserved flag bits set", i));
        bool known = svdag_section_type_known(s->type);
        if (!known && (s->flags & SVDAG_SECTION_FLAG_REQUIRED))
            ENTRY_FAIL(svdag_fail(e, SVDAG_ERR_UNKNOWN_REQUIRED_SECTION, "DIR-006", at,
                                  "section %u: unknown required section type 0x%04x", i, s->type));
        if (known && type_required(s->type) && !(s->flags & SVDAG_SECTION_FLAG_REQUIRED))
            ENTRY_FAIL(svdag_fail(e, SVDAG_ERR_MALFORMED, "DIR-007", at + SVDAG_DIR_FLAGS,
                                  "section %u (%s) must be flagged required", i, s->type_name));
        if (s->offset % SVDAG_SECTION_ALIGNMENT)
            ENTRY_FAIL(svdag_fail(e, SVDAG_ERR_MALFORMED, "CONT-004", at + SVDAG_DIR_OFFSET,
                                  "section %u offset %llu is not a multiple of 64", i,
                                  (unsigned long long)s->offset));
        if (s->offset < previous_end)
            ENTRY_FAIL(svdag_fail(e, SVDAG_ERR_MALFORMED, "CONT-005", at + SVDAG_DIR_OFFSET,
                                  "section %u overlaps the previous section or the directory", i));
        if (s->stored_length > r->file_size || s->offset > r->file_size - s->stored_length)
            ENTRY_FAIL(svdag_fail(e, SVDAG_ERR_OUT_OF_BOUNDS, "CONT-016", at + SVDAG_DIR_OFFSET,
                                  "section %u (offset %llu, %llu bytes) extends past the file end "
                                  "%llu",
                                  i, (unsigned long long)s->offset,
                                  (unsigned long long)s->stored_length,
                                  (unsigned long long)r->file_size));
        previous_end = s->offset + s->stored_length;
        if (s->codec == SVDAG_CODEC_NONE && s->decoded_length != s->stored_length)
            ENTRY_FAIL(svdag_fail(e, SVDAG_ERR_MALFORMED, "DIR-002", at + SVDAG_DIR_DECODED_LENGTH,
                                  "section %u: uncompressed but decoded length differs", i));
        /* [OCC-002] coded geometry is entropy-coded already. */
        if (s->type == SVDAG_SECTION_GEOMETRY_CODED && s->codec != SVDAG_CODEC_NONE)
            ENTRY_FAIL(svdag_fail(e, SVDAG_ERR_MALFORMED, "OCC-002", at + SVDAG_DIR_CODEC,
                                  "section %u (coded geometry) has section codec %u", i, s->codec));
        if (s->codec > SVDAG_CODEC_ZSTD && (s->flags & SVDAG_SECTION_FLAG_REQUIRED))
            ENTRY_FAIL(svdag_fail(e, SVDAG_ERR_UNSUPPORTED_CODEC, "DIR-004", at + SVDAG_DIR_CODEC,
                                  "section %u: unknown codec %u", i, s->codec));
        if (s->codec == SVDAG_CODEC_ZSTD && (s->flags & SVDAG_SECTION_FLAG_REQUIRED))
            any_required_zstd = true;
        if (s->codec == SVDAG_CODEC_ZSTD && (s->flags & SVDAG_SECTION_FLAG_REQUIRED) &&
            !(r->required_features & SVDAG_FEATURE_ZSTD))
            ENTRY_FAIL(svdag_fail(e, SVDAG_ERR_MALFORMED, "CONT-030", SVDAG_HDR_REQUIRED_FEATURES,
                                  "section %u is zstd-compressed but the zstd feature bit is clear",
                                  i));
        if (known && s->decoded_length > r->limits.max_decoded_section)
            ENTRY_FAIL(svdag_fail(e, SVDAG_ERR_LIMIT_EXCEEDED, "LIM-001",
                                  at + SVDAG_DIR_DECODED_LENGTH,
                                  "section %u declares %llu decoded bytes, above the limit %llu", i,
                                  (unsigned long long)s->decoded_length,
                                  (unsigned long long)r->limits.max_decoded_section));
        /* [DIR-003] no zstd frame expands more than 32768-fold (an RLE
         * block of 128 KiB takes 4 bytes), so a larger claim is refuted by
         * the stored length before anything is allocated for it, even when
         * the frame header carries no content size [LIM-001]. */
        if (known && s->codec == SVDAG_CODEC_ZSTD &&
            s->decoded_length / ZSTD_MAX_EXPANSION > s->stored_length)
            ENTRY_FAIL(svdag_fail(e, SVDAG_ERR_CODEC, "DIR-003", at + SVDAG_DIR_DECODED_LENGTH,
                                  "section %u: %llu zstd bytes cannot decode to %llu bytes", i,
                                  (unsigned long long)s->stored_length,
                                  (unsigned long long)s->decoded_length));
        /* [DIR-004] an optional section of an unknown codec is skipped; it
         * keeps its place in the order and the numbering below. */
        if (s->codec > SVDAG_CODEC_ZSTD) r->sections[i].skipped = 1;
        if (!known) { /* [DIR-006] skipped; may appear after the levels */
            r->sections[i].skipped = 1;
            continue;
        }
        int k = order_rank(s->type);
        if (k < rank || (k < 3 && k == rank &&
                         (k == 0   ? seen_meta
                          : k == 1 ? seen_geometry
                                   : seen_parts)))
            ENTRY_FAIL(svdag_fail(e, SVDAG_ERR_MALFORMED, k == rank ? "DIR-008" : "DIR-010", at,
                                  "section %u (%s) is out of order or repeated", i, s->type_name));
        rank = k;
        if (k == 0) seen_meta = 1;
        if (k == 1) seen_geometry = 1;
        if (k == 2) seen_parts = 1;
        if (k >= 1 && !seen_geometry)
            ENTRY_FAIL(svdag_fail(e, SVDAG_ERR_MALFORMED, "DIR-010", at,
                                  "section %u (%s) comes before geometry-info", i, s->type_name));
        if (k >= 3 && !seen_parts)
            ENTRY_FAIL(svdag_fail(e, SVDAG_ERR_MALFORMED, "DIR-010", at,
                                  "section %u (%s) comes before the part table", i, s->type_name));
        if (s->type == SVDAG_SECTION_GEOMETRY_LEVEL) {
            if (next_coded) /* [OCC-001] */
                ENTRY_FAIL(svdag_fail(e, SVDAG_ERR_MALFORMED, "OCC-001", at,
                                      "geometry level %u in a file with coded geometry", s->param));
            /* [DIR-010] orders the levels, [GEOM-001] wants each once;
             * the level count itself is checked with geometry-info. */
            if (s->param + 1 == next_level)
                ENTRY_FAIL(svdag_fail(e, SVDAG_ERR_MALFORMED, "DIR-008", at + SVDAG_DIR_PARAM,
                                      "geometry level %u appears twice", s->param));
            if (s->param < next_level)
                ENTRY_FAIL(svdag_fail(e, SVDAG_ERR_MALFORMED, "DIR-010", at + SVDAG_DIR_PARAM,
                                      "geometry level %u after level %u", s->param,
                                      next_level - 1));
            if (s->param > next_level) {
                bool later = level_follows(d, i + 1, r->section_count, next_level, s->param);
                ENTRY_FAIL(svdag_fail(
                    e, SVDAG_ERR_MALFORMED, later ? "DIR-010" : "GEOM-001", at + SVDAG_DIR_PARAM,
                    later ? "geometry level %u before level %u"
                          : "geometry level %u follows level %u: a level is missing",
                    s->param, later ? next_level : next_level - 1));
            }
            next_level++;
        } else if (s->type == SVDAG_SECTION_GEOMETRY_CODED) {
            /* [OCC-001] tree levels 0, 1, ... in order, never mixed with
             * geometry-level sections; [OCC-002] no section codec. */
            if (s->param != next_coded || next_level)
                ENTRY_FAIL(svdag_fail(e, SVDAG_ERR_MALFORMED, "OCC-001", at + SVDAG_DIR_PARAM,
                                      "coded geometry level %u where %s was expected", s->param,
                                      next_level ? "no coded level" : "the next level"));
            next_coded++;
        } else if (s->type == SVDAG_SECTION_CHUNK_INDEX) {
            /* [CHK-001] right before the coded stream it indexes. The
             * section after it may be one this reader skips: a stream of a
             * type it does not know (a colour codec of a later version) or
             * of an unknown section codec. Then the index is skipped with
             * it: an index of a stream that is not read serves nothing, and
             * whether it belongs there is the later version's rule. A
             * required one fails for itself below [DIR-006], [DIR-004]. */
            const uint8_t *n = p + SVDAG_DIR_ENTRY_SIZE;
            uint32_t next_type = i + 1 < r->section_count ? svdag_load32(n + SVDAG_DIR_TYPE) : 0;
            if (i + 1 < r->section_count &&
                (!svdag_section_type_known(next_type) ||
                 svdag_load32(n + SVDAG_DIR_CODEC) > SVDAG_CODEC_ZSTD)) {
                r->sections[i].skipped = 1;
            } else if (i + 1 >= r->section_count || !type_is_stream(next_type) ||
                       next_type == SVDAG_SECTION_ATTRIBUTE_RAW ||
                       svdag_load32(n + SVDAG_DIR_PARAM) != s->param)
                ENTRY_FAIL(svdag_fail(e, SVDAG_ERR_MALFORMED, "CHK-001", at,
                                      "chunk index %u is not followed by coded stream %u", i,
                                      s->param));
        } else if (type_is_stream(s->type)) {
            if (s->param != next_stream)
                ENTRY_FAIL(svdag_fail(e, SVDAG_ERR_MALFORMED, "RAW-004", at + SVDAG_DIR_PARAM,
                                      "attribute stream %u where %u was expected", s->param,
                                      next_stream));
            next_stream++;
        } else if (s->param != 0) {
            ENTRY_FAIL(svdag_fail(e, SVDAG_ERR_MALFORMED, "DIR-008", at + SVDAG_DIR_PARAM,
                                  "section %u (%s) has param %u, expected 0", i, s->type_name,
                                  s->param));
        }
    next_entry:
        /* Validation: a broken level or stream entry keeps its place in the
         * numbering, so one bad entry does not make every later one look
         * out of order. */
        if (r->sections[i].bad && s->param < r->section_count) {
            if (s->type == SVDAG_SECTION_GEOMETRY_LEVEL && s->param >= next_level)
                next_level = s->param + 1;
            if (type_is_stream(s->type) && s->param >= next_stream) next_stream = s->param + 1;
            if (s->type == SVDAG_SECTION_GEOMETRY_CODED && !next_level && s->param >= next_coded)
                next_coded = s->param + 1;
        }
    }
    /* [CONT-008] nothing after the last section: no checksum would cover it. */
    if (previous_end != r->file_size)
        GLOBAL_FAIL(svdag_fail(e, SVDAG_ERR_MALFORMED, "CONT-008", previous_end,
                               "%llu bytes after the last section",
                               (unsigned long long)(r->file_size - previous_end)));
    if (!!(r->required_features & SVDAG_FEATURE_CODED_GEOMETRY) != (next_coded != 0))
        GLOBAL_FAIL(svdag_fail(e, SVDAG_ERR_MALFORMED, "CONT-030", SVDAG_HDR_REQUIRED_FEATURES,
                               "the coded-geometry feature bit disagrees with the sections"));
    if (!!(r->required_features & SVDAG_FEATURE_ZSTD) != any_required_zstd)
        GLOBAL_FAIL(svdag_fail(e, SVDAG_ERR_MALFORMED, "CONT-030", SVDAG_HDR_REQUIRED_FEATURES,
                               "the zstd feature bit disagrees with the codecs of the required "
                               "sections"));
    if (!seen_geometry || !seen_parts)
        GLOBAL_FAIL(svdag_fail(e, SVDAG_ERR_MALFORMED, "DIR-010", SVDAG_HEADER_SIZE,
                               "the file has no %s section",
                               seen_geometry ? "part-table" : "geometry-info"));
    r->stream_count = next_stream;
    /* The streams and the metadata by index, for decoding on first use. */
    svdag_result allocated = svdag_streams_alloc(r);
    if (allocated) return allocated;
    for (uint32_t i = 0; i < r->stream_count; i++) r->streams[i].section = UINT32_MAX;
    for (uint32_t i = 0; i < r->section_count; i++) {
        const reader_section *rs = &r->sections[i];
        if (rs->bad) continue;
        if (rs->info.type == SVDAG_SECTION_METADATA)
            r->metadata_section = i;
        else if (type_is_stream(rs->info.type) && rs->info.param < r->stream_count)
            r->streams[rs->info.param].section = i;
    }
    return SVDAG_OK;
}

/* [CONT-006] alignment gaps are zero. They are outside every checksum, so
 * this is what catches a damaged byte there. */
svdag_result svdag_check_gap(const uint8_t *p, uint64_t from, uint64_t to, svdag_error *e) {
    for (uint64_t i = from; i < to; i++)
        if (p[i - from])
            return svdag_fail(e, SVDAG_ERR_MALFORMED, "CONT-006", i,
                              "non-zero byte in the padding before a section");
    return SVDAG_OK;
}

/* [LIM-001] a decode the memory budget cannot hold: refused before
 * anything is allocated, with what to raise. */
static svdag_result memory_refused(const svdag_reader *r, uint32_t index, uint64_t bytes,
                                   svdag_error *e) {
    const svdag_section_info *s = &r->sections[index].info;
    return svdag_fail(e, SVDAG_ERR_LIMIT_EXCEEDED, "LIM-001", s->offset,
                      "section %u (%s) would decode to %llu bytes, beyond the %llu the reader "
                      "may hold for a %llu-byte file (max_total_memory, max_expansion; "
                      "--max-memory in the svdag tool)",
                      index, s->type_name, (unsigned long long)bytes,
                      (unsigned long long)(reader_memory_budget(r) - r->memory_used),
                      (unsigned long long)(r->streaming ? r->received : r->file_size));
}

/* Checks a section's stored bytes, then decodes it now or, when it is
 * optional, on first use. stored points at its stored bytes; copy says
 * that the source does not keep them (streaming). */
svdag_result svdag_process_section(svdag_reader *r, uint32_t index, const uint8_t *stored, int copy,
                                   svdag_error *e) {
    reader_section *rs = &r->sections[index];
    const svdag_section_info *s = &rs->info;
    rs->processed = 1;
    if (rs->skipped) return SVDAG_OK; /* [DIR-004], [DIR-006], [CHK-001] */
    /* A validation reports a damaged section and still checks its
     * structure, which may say what the damage is. */
    if (!r->skip_checksums && svdag_xxh64(stored, (size_t)s->stored_length) != s->checksum) {
        svdag_result failed = svdag_fail(e, SVDAG_ERR_CHECKSUM, "DIR-005", s->offset,
                                         "section %u (%s) checksum mismatch", index, s->type_name);
        if (!r->sink || !svdag_report(r, SVDAG_SEVERITY_ERROR, e, index)) return failed;
        svdag_error_reset(e);
    }
    if (svdag_section_deferrable(r, rs)) return svdag_section_defer(r, index, stored, copy, e);
    return svdag_decode_section(r, index, stored, copy, e);
}

svdag_result svdag_decode_section(svdag_reader *r, uint32_t index, const uint8_t *stored, int copy,
                                  svdag_error *e) {
    reader_section *rs = &r->sections[index];
    const svdag_section_info *s = &rs->info;
    if (s->codec == SVDAG_CODEC_ZSTD) {
        /* [DIR-003] exactly one frame of exactly decoded_length bytes. */
        size_t frame = ZSTD_findFrameCompressedSize(stored, (size_t)s->stored_length);
        unsigned long long content = ZSTD_getFrameContentSize(stored, (size_t)s->stored_length);
        if (ZSTD_isError(frame) || frame != s->stored_length ||
            (content != ZSTD_CONTENTSIZE_UNKNOWN && content != s->decoded_length))
            return svdag_fail(e, SVDAG_ERR_CODEC, "DIR-003", s->offset,
                              "section %u (%s): not one zstd frame of %llu bytes", index,
                              s->type_name, (unsigned long long)s->decoded_length);
        if (!reserve_memory(r, s->decoded_length))
            return memory_refused(r, index, s->decoded_length, e);
        rs->owned_size = (size_t)s->decoded_length;
        rs->owned = svdag_alloc(&r->allocator, rs->owned_size);
        if (!rs->owned) return SVDAG_ERR_OUT_OF_MEMORY;
        size_t n = ZSTD_decompress(rs->owned, rs->owned_size, stored, (size_t)s->stored_length);
        if (ZSTD_isError(n) || n != s->decoded_length)
            return svdag_fail(e, SVDAG_ERR_CODEC, "DIR-003", s->offset,
                              "section %u (%s) fails to decode: %s", index, s->type_name,
                              ZSTD_isError(n) ? ZSTD_getErrorName(n) : "wrong size");
        rs->data = rs->owned;
    } else if (copy) {
        if (!reserve_memory(r, s->stored_length))
            return memory_refused(r, index, s->stored_length, e);
        rs->owned_size = (size_t)s->stored_length;
        rs->owned = svdag_alloc(&r->allocator, rs->owned_size);
        if (!rs->owned) return SVDAG_ERR_OUT_OF_MEMORY;
        memcpy(rs->owned, stored, rs->owned_size);
        rs->data = rs->owned;
    } else {
        rs->data = stored;
    }
    return svdag_interpret_section(r, index, e);
}

svdag_result svdag_interpret_section(svdag_reader *r, uint32_t index, svdag_error *e) {
    reader_section *rs = &r->sections[index];
    switch (rs->info.type) {
    case SVDAG_SECTION_METADATA: return svdag_parse_metadata(r, rs, e);
    case SVDAG_SECTION_GEOMETRY_INFO: return svdag_check_geometry_info(r, rs, e);
    case SVDAG_SECTION_PART_TABLE: return svdag_check_part_table(r, rs, e);
    case SVDAG_SECTION_GEOMETRY_LEVEL: return svdag_check_level(r, rs, e);
    case SVDAG_SECTION_GEOMETRY_CODED: return svdag_check_coded_level(r, rs, e);
    case SVDAG_SECTION_ATTRIBUTE_RAW: return svdag_check_raw_stream(r, rs, e);
    case SVDAG_SECTION_CHUNK_INDEX: return svdag_check_chunk_index(r, index, e);
    case SVDAG_SECTION_COLOR_LEGACY_IB:
    case SVDAG_SECTION_COLOR_FIXED_IA:
    case SVDAG_SECTION_COLOR_NATIVE: return svdag_check_coded_stream(r, index, e);
    }
    return SVDAG_OK;
}

/* Checks that need the whole file [STRM-002]: counters and part totals. */
svdag_result svdag_finish_file(svdag_reader *r, svdag_error *e) {
    /* The directory checks make this hold; the counter pass below walks
     * every level unchecked, so it stays as a guard. */
    if (r->levels_ready != r->level_count)
        return svdag_fail(e, SVDAG_ERR_MALFORMED, "GEOM-001", SVDAG_HEADER_SIZE,
                          "%u geometry level sections for %u levels", r->levels_ready,
                          r->level_count);
    svdag_result res = svdag_check_counters(r, e);
    if (res) return res;
    /* The node-start bitmaps served the pointer checks and, in the other
     * counter layouts, rank nodes for the counter pass (which
     * svdag_reader_validate repeats); the default layout needs them no
     * more. */
    if (r->counters == SVDAG_COUNTERS_PER_NODE && r->attribute_mode == SVDAG_ATTRIBUTES_LEAF &&
        !r->sink) {
        for (uint32_t l = 0; l < r->level_count; l++) {
            svdag_free(&r->allocator, r->levels[l].starts, r->levels[l].starts_words * 8);
            r->levels[l].starts = NULL;
            r->levels[l].starts_words = 0;
        }
    }
    r->complete = 1;
    return SVDAG_OK;
}

static svdag_result open_complete_checked(svdag_reader *r, const uint8_t *data, size_t size,
                                          svdag_error *e);

static svdag_result open_complete(svdag_reader *r, const uint8_t *data, size_t size,
                                  svdag_error *e) {
    svdag_error_reset(e);
    return svdag_error_finish(e, open_complete_checked(r, data, size, e));
}

static svdag_result open_complete_checked(svdag_reader *r, const uint8_t *data, size_t size,
                                          svdag_error *e) {
    if (size == 0) return svdag_fail(e, SVDAG_ERR_TRUNCATED, "CONT-007", 0, "the file is empty");
    svdag_result res = svdag_check_identifier(data, size, e);
    if (res) return res;
    if (size < SVDAG_HEADER_SIZE)
        return svdag_fail(e, SVDAG_ERR_TRUNCATED, "CONT-007", size,
                          "file ends after %zu bytes, inside the header", size);
    res = svdag_parse_header(r, data, e);
    if (res) return res;
    if (size < r->file_size)
        return svdag_fail(e, SVDAG_ERR_TRUNCATED, "CONT-007", size,
                          "file has %zu bytes, the header declares %llu", size,
                          (unsigned long long)r->file_size);
    if (size > r->file_size)
        return svdag_fail(e, SVDAG_ERR_MALFORMED, "CONT-015", r->file_size,
                          "file has %zu bytes, %llu more than the header declares", size,
                          (unsigned long long)(size - r->file_size));
    r->base = data;
    r->received = size;
    res = svdag_parse_directory(r, data, data + SVDAG_HEADER_SIZE, e);
    uint64_t gap = SVDAG_HEADER_SIZE + (uint64_t)r->section_count * SVDAG_DIR_ENTRY_SIZE;
    for (uint32_t i = 0; i < r->section_count && !res; i++) {
        const svdag_section_info *s = &r->sections[i].info;
        res = svdag_check_gap(data + gap, gap, s->offset, e);
        if (!res) res = svdag_process_section(r, i, data + s->offset, 0, e);
        gap = s->offset + s->stored_length;
    }
    r->next_section = r->section_count;
    if (!res) res = svdag_finish_file(r, e);
    return res;
}

svdag_result svdag_reader_open_memory(const void *data, size_t size,
                                      const svdag_read_options *options, svdag_reader **out_reader,
                                      svdag_error *out_error) {
    if (!out_reader || (!data && size))
        return svdag_fail(out_error, SVDAG_ERR_INVALID_ARGUMENT, NULL, UINT64_MAX,
                          "no data or output");
    *out_reader = NULL;
    svdag_reader *r = NULL;
    svdag_result res = svdag_reader_new(options, &r, out_error);
    if (res) return res;
    res = open_complete(r, data, size, out_error);
    if (res) {
        svdag_reader_close(r);
        return res;
    }
    *out_reader = r;
    return SVDAG_OK;
}

svdag_result svdag_reader_open_mmap(const char *path, const svdag_read_options *options,
                                    svdag_reader **out_reader, svdag_error *out_error) {
    if (!path || !out_reader)
        return svdag_fail(out_error, SVDAG_ERR_INVALID_ARGUMENT, NULL, UINT64_MAX, "no path");
    *out_reader = NULL;
    svdag_reader *r = NULL;
    svdag_result res = svdag_reader_new(options, &r, out_error);
    if (res) return res;
    /* A FIFO or device would block open or fail to map: refused first. */
    int fd = -1;
    uint64_t file_size = 0;
    res = svdag_file_open_regular(path, &fd, &file_size, out_error);
    if (!res && (file_size > r->limits.max_file_size || file_size > SIZE_MAX))
        res = svdag_fail(out_error, SVDAG_ERR_LIMIT_EXCEEDED, "LIM-001", UINT64_MAX,
                         "%s is larger than the file size limit", path);
    if (res) {
        if (fd >= 0) close(fd);
        svdag_reader_close(r);
        return res;
    }
    size_t size = (size_t)file_size;
    const uint8_t *data = (const uint8_t *)"";
    if (size > 0) {
        void *m = mmap(NULL, size, PROT_READ, MAP_PRIVATE, fd, 0);
        if (m == MAP_FAILED) {
            close(fd);
            svdag_reader_close(r);
            return svdag_fail(out_error, SVDAG_ERR_IO, NULL, UINT64_MAX, "cannot map %s: %s", path,
                              strerror(errno));
        }
        r->map = m;
        r->map_size = size;
        data = m;
    }
    close(fd);
    res = open_complete(r, data, size, out_error);
    if (res) {
        svdag_reader_close(r);
        return res;
    }
    *out_reader = r;
    return SVDAG_OK;
}

/* ---- streaming ----------------------------------------------------- */

svdag_result svdag_reader_open_prefix(const svdag_read_options *options,
                                      svdag_reader **out_reader) {
    if (!out_reader) return SVDAG_ERR_INVALID_ARGUMENT;
    *out_reader = NULL;
    svdag_reader *r = NULL;
    svdag_result res = svdag_reader_new(options, &r, NULL);
    if (res) return res;
    r->streaming = 1;
    *out_reader = r;
    return SVDAG_OK;
}

/* Drops pending bytes before file offset keep_from. */
static void consume_pending(svdag_reader *r, uint64_t keep_from) {
    if (keep_from <= r->pending_offset) return;
    uint64_t drop = keep_from - r->pending_offset;
    if (drop > r->pending_length) drop = r->pending_length;
    memmove(r->pending, r->pending + drop, r->pending_length - (size_t)drop);
    r->pending_length -= (size_t)drop;
    r->pending_offset += drop;
}

/* [STRM-001] each section is checked as soon as its last byte arrives, so
 * node queries work on the levels received so far. */
static svdag_result stream_progress(svdag_reader *r, svdag_error *e) {
    if (!r->have_header) {
        if (r->pending_length == 0) return SVDAG_OK;
        size_t n = r->pending_length;
        svdag_result res = svdag_check_identifier(r->pending, n, e);
        if (res && res != SVDAG_ERR_TRUNCATED) return res;
        if (n < SVDAG_HEADER_SIZE) return SVDAG_OK;
        res = svdag_parse_header(r, r->pending, e);
        if (res) return res;
    }
    if (!r->sections) {
        uint64_t dir_end = SVDAG_HEADER_SIZE + (uint64_t)r->section_count * SVDAG_DIR_ENTRY_SIZE;
        if (r->received < dir_end) return SVDAG_OK;
        svdag_result res = svdag_parse_directory(r, r->pending, r->pending + SVDAG_HEADER_SIZE, e);
        if (res) return res;
    }
    while (r->next_section < r->section_count) {
        const svdag_section_info *s = &r->sections[r->next_section].info;
        if (r->received < s->offset + s->stored_length) break;
        uint64_t gap = r->next_section
                           ? r->sections[r->next_section - 1].info.offset +
                                 r->sections[r->next_section - 1].info.stored_length
                           : SVDAG_HEADER_SIZE + (uint64_t)r->section_count * SVDAG_DIR_ENTRY_SIZE;
        svdag_result res =
            svdag_check_gap(r->pending + (size_t)(gap - r->pending_offset), gap, s->offset, e);
        if (res) return res;
        res = svdag_process_section(r, r->next_section,
                                    r->pending + (size_t)(s->offset - r->pending_offset), 1, e);
        if (res) return res;
        r->next_section++;
        consume_pending(r, s->offset + s->stored_length);
    }
    if (r->received > r->file_size)
        return svdag_fail(e, SVDAG_ERR_MALFORMED, "CONT-015", r->file_size,
                          "data continues past the declared file size %llu",
                          (unsigned long long)r->file_size);
    if (r->next_section == r->section_count && r->received == r->file_size) {
        consume_pending(r, r->file_size);
        return svdag_finish_file(r, e);
    }
    return SVDAG_OK;
}

svdag_result svdag_reader_append(svdag_reader *r, const void *bytes, size_t size,
                                 svdag_error *out_error) {
    if (!r || !r->streaming || (size && !bytes))
        return svdag_fail(out_error, SVDAG_ERR_INVALID_ARGUMENT, NULL, UINT64_MAX,
                          "not a streaming reader");
    if (r->failure) {
        if (out_error) *out_error = r->failure_error;
        return r->failure;
    }
    if (r->complete) {
        if (size == 0) return SVDAG_OK;
        /* A longer file is malformed [CONT-015], however its bytes were
         * split: the reader no longer holds a valid complete file. */
        r->complete = 0;
        r->failure = svdag_fail(&r->failure_error, SVDAG_ERR_MALFORMED, "CONT-015", r->file_size,
                                "data continues past the declared file size");
        if (out_error) *out_error = r->failure_error;
        return r->failure;
    }
    if (r->have_header && size > r->file_size - r->received + 1) {
        /* Accept one byte too many so stream_progress reports it as such. */
        size = (size_t)(r->file_size - r->received + 1);
    }
    if (!svdag_grow(&r->allocator, (void **)&r->pending, &r->pending_capacity,
                    r->pending_length + size, 1))
        return svdag_fail(out_error, SVDAG_ERR_OUT_OF_MEMORY, NULL, UINT64_MAX, "out of memory");
    /* Before the first byte pending is NULL, and NULL + 0 is undefined. */
    if (size) memcpy(r->pending + r->pending_length, bytes, size);
    r->pending_length += size;
    r->received += size;
    svdag_error local;
    svdag_error *e = out_error ? out_error : &local;
    svdag_error_reset(e);
    svdag_result res = svdag_error_finish(e, stream_progress(r, e));
    if (res) {
        r->failure = res;
        r->failure_error = *e;
    }
    return res;
}

uint32_t svdag_reader_available_levels(const svdag_reader *r) { return r ? r->levels_ready : 0; }

int svdag_reader_is_complete(const svdag_reader *r) { return r && r->complete; }

svdag_result svdag_reader_end_of_input(const svdag_reader *r, svdag_error *out_error) {
    svdag_error_reset(out_error);
    if (!r || !r->streaming)
        return svdag_fail(out_error, SVDAG_ERR_INVALID_ARGUMENT, NULL, UINT64_MAX,
                          "not a streaming reader");
    if (r->failure) {
        if (out_error) *out_error = r->failure_error;
        return r->failure;
    }
    if (r->complete) return SVDAG_OK;
    /* [STRM-003] the input ended before the file did. */
    return svdag_fail(out_error, SVDAG_ERR_TRUNCATED, "STRM-003", r->received,
                      "the input ended after %llu bytes%s", (unsigned long long)r->received,
                      r->have_header ? ", before the declared file size" : "");
}

void svdag_reader_close(svdag_reader *r) {
    if (!r) return;
    svdag_allocator a = r->allocator;
    for (uint32_t i = 0; r->sections && i < r->section_count; i++) {
        svdag_free(&a, r->sections[i].owned, r->sections[i].owned_size);
        svdag_free(&a, r->sections[i].stored_owned, r->sections[i].stored_owned_size);
    }
    svdag_free(&a, r->sections, (r->section_count ? r->section_count : 1) * sizeof *r->sections);
    if (r->levels) {
        for (uint32_t l = 0; l < r->level_count; l++)
            svdag_free(&a, r->levels[l].starts, r->levels[l].starts_words * 8);
        svdag_free(&a, r->levels, r->level_count * sizeof *r->levels);
    }
    svdag_coded_geometry_free(r);
    svdag_free(&a, r->parts, r->part_count * sizeof *r->parts);
    /* metadata.c allocates one entry for an empty table. */
    svdag_free(&a, r->meta, (r->meta_count ? r->meta_count : 1) * sizeof *r->meta);
    svdag_streams_free(r);
    svdag_free(&a, r->streams, (r->stream_count ? r->stream_count : 1) * sizeof *r->streams);
    svdag_free(&a, r->pending, r->pending_capacity);
    svdag_free(&a, r->file_copy, r->file_copy_size);
    if (r->map) munmap(r->map, r->map_size);
    pthread_mutex_destroy(&r->lazy_lock);
    svdag_free(&a, r, sizeof *r);
}

/* ---- accessors ------------------------------------------------------ */

svdag_result svdag_reader_info(const svdag_reader *r, svdag_info *out_info) {
    if (!r || SVDAG_STRUCT_OUT_CHECK(out_info, svdag_info)) return SVDAG_ERR_INVALID_ARGUMENT;
    if (!r->have_geometry) return SVDAG_ERR_NOT_AVAILABLE;
    svdag_info out;
    memset(&out, 0, sizeof out);
    out.format_version_major = r->version_major;
    out.format_version_minor = r->version_minor;
    out.file_size = r->file_size;
    out.depth = r->depth;
    out.level_count = r->level_count;
    out.counters = r->counters;
    out.attribute_mode = r->attribute_mode;
    out.voxel_count = r->voxel_count;
    out.attribute_count = r->attribute_count;
    memcpy(out.origin, r->origin, sizeof out.origin);
    out.part_count = r->parts ? r->part_count : 0;
    out.section_count = r->section_count;
    out.attribute_stream_count = r->stream_count;
    out.required_features = r->required_features;
    /* Lazy decodes on other threads change it under their lock. */
    pthread_mutex_lock(&((svdag_reader *)r)->lazy_lock);
    out.memory_used = r->memory_used;
    pthread_mutex_unlock(&((svdag_reader *)r)->lazy_lock);
    svdag_struct_out(out_info, &out, sizeof out);
    return SVDAG_OK;
}

svdag_result svdag_reader_section(const svdag_reader *r, uint32_t index,
                                  svdag_section_info *out_section) {
    if (!r || SVDAG_STRUCT_OUT_CHECK(out_section, svdag_section_info))
        return SVDAG_ERR_INVALID_ARGUMENT;
    if (!r->sections) return SVDAG_ERR_NOT_AVAILABLE;
    if (index >= r->section_count) return SVDAG_ERR_NOT_FOUND;
    svdag_section_info out = r->sections[index].info;
    out.struct_size = sizeof out;
    /* The state is published after the data (release): read it first. */
    int state = atomic_load_explicit(&r->sections[index].state, memory_order_acquire);
    out.decoded =
        state != SECTION_DEFERRED && state != SECTION_FAILED && r->sections[index].data != NULL;
    svdag_struct_out(out_section, &out, sizeof out);
    return SVDAG_OK;
}

svdag_result svdag_reader_level(const svdag_reader *r, uint32_t level,
                                svdag_level_info *out_level) {
    if (!r || SVDAG_STRUCT_OUT_CHECK(out_level, svdag_level_info))
        return SVDAG_ERR_INVALID_ARGUMENT;
    if (!r->levels || level >= r->level_count) return SVDAG_ERR_NOT_FOUND;
    if (level >= r->levels_ready) return SVDAG_ERR_NOT_AVAILABLE;
    const reader_level *lv = &r->levels[level];
    svdag_level_info out;
    memset(&out, 0, sizeof out);
    out.node_count = lv->node_count;
    out.word_count = level + 1 == r->level_count ? 2 * lv->item_count : lv->item_count;
    out.overflow_count = lv->overflow_count;
    out.bytes = lv->bytes;
    svdag_struct_out(out_level, &out, sizeof out);
    return SVDAG_OK;
}

svdag_result svdag_reader_part(const svdag_reader *r, uint32_t part, svdag_part_info *out_part) {
    if (!r || SVDAG_STRUCT_OUT_CHECK(out_part, svdag_part_info)) return SVDAG_ERR_INVALID_ARGUMENT;
    if (!r->parts) return SVDAG_ERR_NOT_AVAILABLE;
    if (part >= r->part_count) return SVDAG_ERR_NOT_FOUND;
    svdag_part_info out = r->parts[part].info;
    out.struct_size = sizeof out;
    svdag_struct_out(out_part, &out, sizeof out);
    return SVDAG_OK;
}

/* A stream whose section has arrived but could not even be read: an
 * optional section with a section codec this build does not know, skipped
 * as [DIR-004] says (in a prefix too: it will not become readable). What
 * its directory entry tells is all there is. */
static bool stream_unreadable(const svdag_reader *r, uint32_t stream,
                              svdag_attribute_stream_info *out) {
    if (!reader_stream_arrived(r, stream) || (r->streams && r->streams[stream].info.element_size))
        return false;
    memset(out, 0, sizeof *out);
    out->struct_size = sizeof *out;
    out->stream = stream;
    out->element_count = r->attribute_count;
    for (uint32_t i = 0; i < r->section_count; i++) {
        const svdag_section_info *si = &r->sections[i].info;
        if (si->param != stream) continue;
        if (si->type == SVDAG_SECTION_CHUNK_INDEX) out->stored_bytes += si->stored_length;
        if (!type_is_stream(si->type)) continue;
        out->stored_bytes += si->stored_length;
        out->color_codec = si->type == SVDAG_SECTION_COLOR_LEGACY_IB  ? SVDAG_COLOR_LEGACY_IB
                           : si->type == SVDAG_SECTION_COLOR_FIXED_IA ? SVDAG_COLOR_FIXED_IA
                           : si->type == SVDAG_SECTION_COLOR_NATIVE   ? SVDAG_COLOR_NATIVE
                                                                      : SVDAG_COLOR_RAW;
    }
    return true;
}

svdag_result svdag_reader_attribute_stream(const svdag_reader *r, uint32_t stream,
                                           svdag_attribute_stream_info *out_stream) {
    if (!r || SVDAG_STRUCT_OUT_CHECK(out_stream, svdag_attribute_stream_info))
        return SVDAG_ERR_INVALID_ARGUMENT;
    if (stream >= r->stream_count) return SVDAG_ERR_NOT_FOUND;
    svdag_result res = svdag_stream_ensure(r, stream, NULL);
    if (res) return res;
    svdag_attribute_stream_info out;
    if (stream_unreadable(r, stream, &out)) { /* decodable 0 */
        svdag_struct_out(out_stream, &out, sizeof out);
        return SVDAG_OK;
    }
    if (!r->streams || !r->streams[stream].info.element_size) return SVDAG_ERR_NOT_AVAILABLE;
    out = r->streams[stream].info;
    out.struct_size = sizeof out;
    svdag_struct_out(out_stream, &out, sizeof out);
    return SVDAG_OK;
}

svdag_result svdag_reader_attribute(const svdag_reader *r, uint32_t stream, uint64_t index,
                                    void *out, size_t size) {
    if (!r || !out) return SVDAG_ERR_INVALID_ARGUMENT;
    if (stream >= r->stream_count) return SVDAG_ERR_NOT_FOUND;
    svdag_result res = svdag_stream_ensure(r, stream, NULL);
    if (res) return res;
    if (!r->streams || !r->streams[stream].info.element_size)
        return reader_stream_arrived(r, stream) ? SVDAG_ERR_UNSUPPORTED_CODEC
                                                : SVDAG_ERR_NOT_AVAILABLE;
    const svdag_attribute_stream_info *s = &r->streams[stream].info;
    if (size < s->element_size) return SVDAG_ERR_INVALID_ARGUMENT;
    /* [ATTR-001] indices are checked before they address data. */
    if (index >= s->element_count) return SVDAG_ERR_OUT_OF_BOUNDS;
    if (s->color_codec != SVDAG_COLOR_RAW)
        return svdag_stream_decode_one(&r->streams[stream], index, out);
    memcpy(out, (const uint8_t *)s->data + index * s->element_size, s->element_size);
    return SVDAG_OK;
}
