/* Validation reports (svdag_validate_memory, svdag_validate_file): every
 * problem of a file, where an open stops at the first.
 *
 * The checks are the reader's own (reader.c, validate.c, counters.c, ...),
 * run on a reader with a sink: the header and the directory report each
 * broken field or entry and go on; every section is then checked on its
 * own, a failed section being reported once, at its first problem (past it
 * the section's bytes cannot be interpreted reliably), and whatever depends
 * on a broken section (the levels on geometry-info and the part table, the
 * pointers into a level on the level above, counters on every level, a
 * chunked stream on its index) is reported as not checked instead of
 * failing after it. Warnings cover what readers accept but a writer should
 * not produce (the SHOULD rules and the values readers ignore). */
#include "reader_internal.h"

#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <unistd.h>

typedef struct issue_sink {
    svdag_issue_callback callback;
    void *user;
    svdag_validation_summary summary;
    int stopped;
} issue_sink;

bool svdag_report(svdag_reader *r, svdag_severity severity, const svdag_error *e,
                  uint32_t section) {
    issue_sink *k = r->sink;
    if (!k || k->stopped) return false;
    svdag_issue is;
    memset(&is, 0, sizeof is);
    is.struct_size = sizeof is;
    is.severity = severity;
    is.result = e->result;
    is.section = section;
    is.offset = e->offset;
    memcpy(is.rule, e->rule, sizeof is.rule);
    is.rule[sizeof is.rule - 1] = '\0';
    memcpy(is.message, e->message, sizeof is.message);
    is.message[sizeof is.message - 1] = '\0';
    if (!is.message[0])
        snprintf(is.message, sizeof is.message, "%s", svdag_result_string(e->result));
    switch (severity) {
    case SVDAG_SEVERITY_ERROR:
        if (!k->summary.error_count++) k->summary.first_error = e->result;
        break;
    case SVDAG_SEVERITY_WARNING: k->summary.warning_count++; break;
    default: k->summary.info_count++; break;
    }
    if (k->callback && k->callback(k->user, &is)) k->stopped = 1;
    return !k->stopped;
}

/* A finding of the driver itself (not from a reader check). */
static bool note(svdag_reader *r, svdag_severity severity, svdag_result result, const char *rule,
                 uint32_t section, uint64_t offset, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 7, 8)))
#endif
    ;

static bool note(svdag_reader *r, svdag_severity severity, svdag_result result, const char *rule,
                 uint32_t section, uint64_t offset, const char *fmt, ...) {
    svdag_error e;
    svdag_error_reset(&e);
    e.result = result;
    snprintf(e.rule, sizeof e.rule, "%s", rule ? rule : "");
    e.offset = offset;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(e.message, sizeof e.message, fmt, ap);
    va_end(ap);
    return svdag_report(r, severity, &e, section);
}

static bool stopped(const svdag_reader *r) { return r->sink->stopped; }

/* ---- warnings on a structurally valid geometry ------------------------ */

typedef struct node_key {
    uint64_t hash, offset;
} node_key;

static int compare_keys(const void *a, const void *b) {
    const node_key *x = a, *y = b;
    if (x->hash != y->hash) return x->hash < y->hash ? -1 : 1;
    return x->offset < y->offset ? -1 : x->offset > y->offset;
}

static uint64_t node_words(const svdag_reader *r, uint32_t header) {
    uint64_t n = svdag_popcount32(header & 0xFFu);
    return r->counters == SVDAG_COUNTERS_PER_POINTER ? 1 + 2 * n : 1 + n;
}

/* Byte range of an item (node or leaf) of a level. */
static void item_bytes(const svdag_reader *r, uint32_t level, uint64_t offset, const uint8_t **out,
                       size_t *out_size) {
    const reader_level *lv = &r->levels[level];
    if (level + 1 == r->level_count) {
        *out = lv->payload + 8 * offset;
        *out_size = 8;
    } else {
        *out = lv->payload + 4 * offset;
        *out_size = (size_t)(4 * node_words(r, level_word(lv, offset)));
    }
}

/* [GEOM-025] identical nodes stored more than once: hashed, sorted, and
 * equal hashes compared byte for byte. Counters are part of a node's
 * bytes, so only true duplicates (same children, same counts) match. */
static svdag_result check_duplicates(svdag_reader *r, uint32_t level) {
    const reader_level *lv = &r->levels[level];
    bool leaf = level + 1 == r->level_count;
    uint64_t n = lv->node_count;
    if (n < 2) return SVDAG_OK;
    node_key *keys = svdag_alloc(&r->allocator, (size_t)n * sizeof *keys);
    if (!keys) return SVDAG_ERR_OUT_OF_MEMORY;
    uint64_t k = 0;
    for (uint64_t w = 0; w < lv->item_count && k < n;) {
        const uint8_t *bytes;
        size_t size;
        item_bytes(r, level, w, &bytes, &size);
        keys[k].hash = svdag_xxh64(bytes, size);
        keys[k++].offset = w;
        w += leaf ? 1 : size / 4;
    }
    qsort(keys, (size_t)k, sizeof *keys, compare_keys);
    uint64_t duplicates = 0, first = UINT64_MAX;
    for (uint64_t i = 1; i < k; i++) {
        if (keys[i].hash != keys[i - 1].hash) continue;
        /* Against every earlier item of the same hash (almost always one). */
        const uint8_t *a, *b;
        size_t as, bs;
        item_bytes(r, level, keys[i].offset, &a, &as);
        for (uint64_t j = i; j-- > 0 && keys[j].hash == keys[i].hash;) {
            item_bytes(r, level, keys[j].offset, &b, &bs);
            if (as == bs && memcmp(a, b, as) == 0) {
                duplicates++;
                if (keys[i].offset < first) first = keys[i].offset;
                break;
            }
        }
    }
    svdag_free(&r->allocator, keys, (size_t)n * sizeof *keys);
    if (duplicates)
        note(r, SVDAG_SEVERITY_WARNING, SVDAG_ERR_MALFORMED, "GEOM-025", UINT32_MAX, UINT64_MAX,
             "level %u stores %llu %s more than once (the first repeat at %s %llu): the file "
             "is valid but larger than its DAG",
             level, (unsigned long long)duplicates, leaf ? "leaves" : "nodes",
             leaf ? "leaf" : "word", (unsigned long long)first);
    return SVDAG_OK;
}

static bool bit(const uint64_t *bits, uint64_t i) { return (bits[i >> 6] >> (i & 63)) & 1; }

/* [GEOM-026] nodes no part root reaches, level by level from the roots. */
static svdag_result check_reachable(svdag_reader *r) {
    const svdag_allocator *a = &r->allocator;
    uint64_t *here = NULL, *below = NULL;
    size_t here_words = 0, below_words = 0;
    svdag_result res = SVDAG_OK;
    for (uint32_t l = 0; l < r->level_count && !res && !stopped(r); l++) {
        const reader_level *lv = &r->levels[l];
        bool leaf = l + 1 == r->level_count;
        /* below (marked by level l - 1) becomes here; roots join it. */
        svdag_free(a, here, here_words * 8);
        here = below;
        here_words = below_words;
        if (!here) {
            here_words = (size_t)((lv->item_count + 63) / 64) + 1;
            here = svdag_calloc(a, here_words, 8);
            if (!here) return SVDAG_ERR_OUT_OF_MEMORY;
        }
        for (uint32_t p = 0; p < r->part_count; p++) {
            const svdag_part_info *pi = &r->parts[p].info;
            if (pi->root_level == l && pi->root != SVDAG_PART_EMPTY_ROOT)
                here[pi->root >> 6] |= 1ull << (pi->root & 63);
        }
        below = NULL;
        below_words = 0;
        if (!leaf) {
            below_words = (size_t)((r->levels[l + 1].item_count + 63) / 64) + 1;
            below = svdag_calloc(a, below_words, 8);
            if (!below) {
                res = SVDAG_ERR_OUT_OF_MEMORY;
                break;
            }
        }
        uint64_t unreachable = 0, first = UINT64_MAX;
        for (uint64_t w = 0; w < lv->item_count;) {
            uint64_t words = leaf ? 1 : node_words(r, level_word(lv, w));
            if (!bit(here, w)) {
                unreachable++;
                if (first == UINT64_MAX) first = w;
            } else if (!leaf) {
                uint32_t n = svdag_popcount32(level_word(lv, w) & 0xFFu);
                for (uint32_t c = 0; c < n; c++) {
                    uint32_t child = level_word(lv, w + 1 + c);
                    below[child >> 6] |= 1ull << (child & 63);
                }
            }
            w += words;
        }
        if (unreachable)
            note(r, SVDAG_SEVERITY_WARNING, SVDAG_ERR_MALFORMED, "GEOM-026", UINT32_MAX, UINT64_MAX,
                 "level %u holds %llu %s that no part root reaches (the first at %s %llu): "
                 "valid, but dead weight",
                 l, (unsigned long long)unreachable, leaf ? "leaves" : "nodes",
                 leaf ? "leaf" : "word", (unsigned long long)first);
    }
    svdag_free(a, here, here_words * 8);
    svdag_free(a, below, below_words * 8);
    return res;
}

/* ---- warnings on optional content ------------------------------------ */

/* [META-004] reserved keys a writer should not have written; readers keep
 * them [META-007]. */
static svdag_result check_metadata_values(svdag_reader *r, uint32_t section) {
    const char *voxel_size = NULL, *transform = NULL;
    char *copies[2] = {NULL, NULL};
    size_t copy_sizes[2] = {0, 0};
    svdag_result res = SVDAG_OK;
    for (uint32_t i = 0; i < r->meta_count && !stopped(r); i++) {
        const reader_meta *m = &r->meta[i];
        if (m->key_length < 6 || memcmp(m->key, "svdag.", 6) != 0) continue;
        char *key = svdag_alloc(&r->allocator, m->key_length + 1);
        char *value = svdag_alloc(&r->allocator, (size_t)m->value_length + 1);
        if (!key || !value) {
            svdag_free(&r->allocator, key, m->key_length + 1);
            svdag_free(&r->allocator, value, (size_t)m->value_length + 1);
            res = SVDAG_ERR_OUT_OF_MEMORY;
            break;
        }
        memcpy(key, m->key, m->key_length);
        key[m->key_length] = '\0';
        memcpy(value, m->value, m->value_length);
        value[m->value_length] = '\0';
        bool bad_value = memchr(m->value, 0, m->value_length) != NULL;
        if (bad_value || svdag_metadata_check(key, value) != SVDAG_OK)
            note(r, SVDAG_SEVERITY_WARNING, SVDAG_ERR_METADATA, "META-004", section, UINT64_MAX,
                 "metadata key '%.64s' is reserved and its value does not have the spec's "
                 "syntax (or the key is undefined); readers ignore the entry [META-007]",
                 key);
        int slot = strcmp(key, "svdag.voxel_size") == 0  ? 0
                   : strcmp(key, "svdag.transform") == 0 ? 1
                                                         : -1;
        if (slot >= 0 && !bad_value && !copies[slot]) {
            copies[slot] = value;
            copy_sizes[slot] = (size_t)m->value_length + 1;
            value = NULL;
        }
        svdag_free(&r->allocator, key, m->key_length + 1);
        if (value) svdag_free(&r->allocator, value, (size_t)m->value_length + 1);
    }
    voxel_size = copies[0];
    transform = copies[1];
    if (!res && voxel_size && transform &&
        svdag_metadata_check("svdag.voxel_size", voxel_size) == SVDAG_OK &&
        svdag_metadata_check("svdag.transform", transform) == SVDAG_OK &&
        svdag_metadata_check_transform(voxel_size, transform) != SVDAG_OK)
        note(r, SVDAG_SEVERITY_WARNING, SVDAG_ERR_METADATA, "META-005", section, UINT64_MAX,
             "svdag.transform does not scale by svdag.voxel_size");
    for (int i = 0; i < 2; i++) svdag_free(&r->allocator, copies[i], copy_sizes[i]);
    return res;
}

static void check_streams(svdag_reader *r) {
    for (uint32_t i = 0; i < r->section_count && !stopped(r); i++) {
        const reader_section *rs = &r->sections[i];
        const svdag_section_info *s = &rs->info;
        bool stream =
            s->type == SVDAG_SECTION_ATTRIBUTE_RAW || s->type == SVDAG_SECTION_COLOR_LEGACY_IB ||
            s->type == SVDAG_SECTION_COLOR_FIXED_IA || s->type == SVDAG_SECTION_COLOR_NATIVE;
        if ((s->type == SVDAG_SECTION_METADATA || s->type == SVDAG_SECTION_ATTRIBUTE_RAW) &&
            (s->flags & SVDAG_SECTION_FLAG_REQUIRED))
            note(r, SVDAG_SEVERITY_WARNING, SVDAG_ERR_MALFORMED, "DIR-009", i,
                 SVDAG_HEADER_SIZE + (uint64_t)i * SVDAG_DIR_ENTRY_SIZE + SVDAG_DIR_FLAGS,
                 "section %u (%s) is flagged required: readers that lack it could still "
                 "decode the rest",
                 i, s->type_name);
        if (!stream || !rs->data || rs->bad || rs->failed || !r->streams ||
            s->param >= r->stream_count)
            continue;
        const reader_stream *st = &r->streams[s->param];
        if (!st->info.element_size) continue;
        /* Raw and coded stream headers both hold the semantic at byte 8. */
        uint32_t semantic = svdag_load32(rs->data + 8);
        if (semantic > SVDAG_SEMANTIC_SCALAR)
            note(r, SVDAG_SEVERITY_WARNING, SVDAG_ERR_MALFORMED, "RAW-005", i,
                 s->codec == SVDAG_CODEC_NONE ? s->offset + 8 : s->offset,
                 "stream %u has semantic %u, unknown to this version: read as generic", s->param,
                 semantic);
        bool index_skipped = i > 0 && r->sections[i - 1].skipped &&
                             r->sections[i - 1].info.type == SVDAG_SECTION_CHUNK_INDEX;
        if (!st->info.decodable && index_skipped)
            note(r, SVDAG_SEVERITY_INFO, SVDAG_ERR_UNSUPPORTED_CODEC, "DIR-004", i, s->offset,
                 "stream %u (%s): its chunk index has a section codec readers do not know, so "
                 "the stream cannot be decoded and its payload was not checked",
                 s->param, svdag_color_codec_name(st->info.color_codec));
        else if (!st->info.decodable)
            note(r, SVDAG_SEVERITY_INFO, SVDAG_ERR_UNSUPPORTED_CODEC, "", i, s->offset,
                 "stream %u (%s): this build cannot decode the codec, so its payload was not "
                 "checked",
                 s->param, svdag_color_codec_name(st->info.color_codec));
    }
}

/* ---- the driver ------------------------------------------------------- */

static bool is_stream(uint32_t t) {
    return t == SVDAG_SECTION_ATTRIBUTE_RAW || t == SVDAG_SECTION_COLOR_LEGACY_IB ||
           t == SVDAG_SECTION_COLOR_FIXED_IA || t == SVDAG_SECTION_COLOR_NATIVE;
}

/* Why section i cannot be checked yet, or NULL when it can. */
static const char *blocked_by(const svdag_reader *r, uint32_t i) {
    const reader_section *rs = &r->sections[i];
    uint32_t t = rs->info.type;
    if (t == SVDAG_SECTION_PART_TABLE && !r->have_geometry) return "geometry-info";
    if (t == SVDAG_SECTION_GEOMETRY_LEVEL) {
        if (!r->have_geometry) return "geometry-info";
        if (!r->parts) return "the part table";
        if (rs->info.param >= r->level_count) return "geometry-info (level count)";
    }
    /* [OCC-004] a coded tree level needs the part table's roots, and tree
     * level L+1 is read under level L (spec 12.3). */
    if (t == SVDAG_SECTION_GEOMETRY_CODED) {
        if (!r->have_geometry) return "geometry-info";
        if (!r->parts) return "the part table";
        if (i > 0 && r->sections[i - 1].info.type == SVDAG_SECTION_GEOMETRY_CODED &&
            (r->sections[i - 1].bad || r->sections[i - 1].failed))
            return "the coded level above it";
    }
    if (is_stream(t) && !r->have_geometry) return "geometry-info";
    if (is_stream(t) && t != SVDAG_SECTION_ATTRIBUTE_RAW && i > 0 &&
        r->sections[i - 1].info.type == SVDAG_SECTION_CHUNK_INDEX &&
        (r->sections[i - 1].bad || r->sections[i - 1].failed))
        return "its chunk index";
    return NULL;
}

static svdag_result validate_checked(svdag_reader *r, const uint8_t *data, size_t size) {
    svdag_error e;
    svdag_error_reset(&e);
    if (size == 0) {
        note(r, SVDAG_SEVERITY_ERROR, SVDAG_ERR_TRUNCATED, "CONT-007", UINT32_MAX, 0,
             "the file is empty");
        return SVDAG_OK;
    }
    svdag_result res = svdag_check_identifier(data, size, &e);
    if (!res && size < SVDAG_HEADER_SIZE)
        res = svdag_fail(&e, SVDAG_ERR_TRUNCATED, "CONT-007", size,
                         "file ends after %zu bytes, inside the header", size);
    if (!res) res = svdag_parse_header(r, data, &e);
    /* Past a broken frame (identifier, header fields, sizes) no offset can
     * be trusted: the report ends there. */
    if (res) {
        svdag_report(r, SVDAG_SEVERITY_ERROR, &e, UINT32_MAX);
        return res == SVDAG_ERR_OUT_OF_MEMORY ? res : SVDAG_OK;
    }
    if (stopped(r)) return SVDAG_OK;
    if (r->version_minor > SVDAG_FORMAT_VERSION_MINOR)
        note(r, SVDAG_SEVERITY_INFO, SVDAG_OK, "CONT-021", UINT32_MAX, SVDAG_HDR_VERSION_MINOR,
             "format version 1.%u is newer than this validator (1.%u): what it adds is not "
             "checked",
             r->version_minor, SVDAG_FORMAT_VERSION_MINOR);
    if (size < r->file_size) {
        note(r, SVDAG_SEVERITY_ERROR, SVDAG_ERR_TRUNCATED, "CONT-007", UINT32_MAX, size,
             "file has %zu bytes, the header declares %llu", size,
             (unsigned long long)r->file_size);
        return SVDAG_OK;
    }
    if (size > r->file_size &&
        !note(r, SVDAG_SEVERITY_ERROR, SVDAG_ERR_MALFORMED, "CONT-015", UINT32_MAX, r->file_size,
              "file has %zu bytes, %llu more than the header declares", size,
              (unsigned long long)(size - r->file_size)))
        return SVDAG_OK;
    r->base = data;
    r->received = r->file_size;
    svdag_error_reset(&e);
    res = svdag_parse_directory(r, data, data + SVDAG_HEADER_SIZE, &e);
    if (res) {
        svdag_report(r, SVDAG_SEVERITY_ERROR, &e, UINT32_MAX);
        return res == SVDAG_ERR_OUT_OF_MEMORY ? res : SVDAG_OK;
    }
    /* The end of the last section whose entry is sound: the padding check
     * needs it (after a broken entry, the gap is unknown). */
    uint64_t gap = SVDAG_HEADER_SIZE + (uint64_t)r->section_count * SVDAG_DIR_ENTRY_SIZE;
    bool levels_blocked_reported = false;
    for (uint32_t i = 0; i < r->section_count && !stopped(r); i++) {
        reader_section *rs = &r->sections[i];
        const svdag_section_info *s = &rs->info;
        if (rs->bad) {
            gap = UINT64_MAX;
            continue;
        }
        svdag_error_reset(&e);
        if (gap != UINT64_MAX && gap <= s->offset &&
            svdag_check_gap(data + gap, gap, s->offset, &e) &&
            !svdag_report(r, SVDAG_SEVERITY_ERROR, &e, i))
            break;
        gap = s->offset + s->stored_length;
        if (!svdag_section_type_known(s->type)) {
            note(r, SVDAG_SEVERITY_INFO, SVDAG_OK, "DIR-006", i, s->offset,
                 "section %u: optional section of unknown type 0x%04x, skipped by readers", i,
                 s->type);
            continue;
        }
        if (s->codec > SVDAG_CODEC_ZSTD) {
            note(r, SVDAG_SEVERITY_WARNING, SVDAG_ERR_UNSUPPORTED_CODEC, "DIR-004", i,
                 SVDAG_HEADER_SIZE + (uint64_t)i * SVDAG_DIR_ENTRY_SIZE + SVDAG_DIR_CODEC,
                 "section %u (%s): unknown codec %u, so readers skip it", i, s->type_name,
                 s->codec);
            continue;
        }
        if (rs->skipped) {
            note(r, SVDAG_SEVERITY_INFO, SVDAG_OK, "CHK-001", i, s->offset,
                 "section %u (chunk index): the section it indexes is skipped, so it is too", i);
            continue;
        }
        const char *blocker = blocked_by(r, i);
        if (blocker) {
            rs->failed = 1;
            if (s->type == SVDAG_SECTION_GEOMETRY_LEVEL) {
                if (levels_blocked_reported) continue;
                levels_blocked_reported = true;
                note(r, SVDAG_SEVERITY_INFO, SVDAG_OK, "", i, s->offset,
                     "geometry levels not checked: %s is broken", blocker);
                continue;
            }
            note(r, SVDAG_SEVERITY_INFO, SVDAG_OK, "", i, s->offset,
                 "section %u (%s) not checked: %s is broken", i, s->type_name, blocker);
            continue;
        }
        svdag_error_reset(&e);
        res = svdag_process_section(r, i, data + s->offset, 0, &e);
        if (res) {
            rs->failed = 1;
            svdag_error_finish(&e, res);
            if (!svdag_report(r, SVDAG_SEVERITY_ERROR, &e, i)) break;
            if (res == SVDAG_ERR_OUT_OF_MEMORY) return res;
        }
    }
    if (stopped(r)) return SVDAG_OK;
    /* The pointers of a level are checked against the next one, so a
     * broken level leaves the pointers into the level below it unchecked. */
    for (uint32_t l = 1; r->have_geometry && r->parts && l < r->level_count; l++) {
        if (r->levels_ready >= l) continue;
        bool above_failed = false;
        for (uint32_t i = 0; i < r->section_count; i++)
            if (r->sections[i].info.type == SVDAG_SECTION_GEOMETRY_LEVEL &&
                r->sections[i].info.param == l - 1 && (r->sections[i].failed || r->sections[i].bad))
                above_failed = true;
        if (above_failed)
            note(r, SVDAG_SEVERITY_INFO, SVDAG_OK, "GEOM-022", UINT32_MAX, UINT64_MAX,
                 "the pointers of level %u into level %u are not checked: level %u is broken",
                 l - 1, l, l - 1);
        break;
    }
    if (!r->have_geometry || !r->parts || r->levels_ready != r->level_count) {
        note(r, SVDAG_SEVERITY_INFO, SVDAG_OK, "", UINT32_MAX, UINT64_MAX,
             "counters and part totals not checked: the geometry is broken");
        return SVDAG_OK;
    }
    svdag_error_reset(&e);
    res = svdag_check_counters(r, &e);
    if (res) {
        svdag_error_finish(&e, res);
        svdag_report(r, SVDAG_SEVERITY_ERROR, &e, UINT32_MAX);
        if (res == SVDAG_ERR_OUT_OF_MEMORY) return res;
    }
    for (uint32_t l = 0; l < r->level_count && !stopped(r) && !res; l++)
        res = check_duplicates(r, l);
    if (!res && !stopped(r)) res = check_reachable(r);
    for (uint32_t i = 0; i < r->section_count && !res && !stopped(r); i++)
        if (r->sections[i].info.type == SVDAG_SECTION_METADATA && r->meta &&
            !r->sections[i].failed && !r->sections[i].bad)
            res = check_metadata_values(r, i);
    if (!stopped(r)) check_streams(r);
    return res;
}

static svdag_result validate_memory_checked(const void *data, size_t size,
                                            const svdag_read_options *options,
                                            svdag_issue_callback callback, void *user,
                                            svdag_validation_summary *out_summary) {
    if ((!data && size) ||
        (out_summary && SVDAG_STRUCT_OUT_CHECK(out_summary, svdag_validation_summary)))
        return SVDAG_ERR_INVALID_ARGUMENT;
    issue_sink sink;
    memset(&sink, 0, sizeof sink);
    sink.callback = callback;
    sink.user = user;
    sink.summary.struct_size = sizeof sink.summary;
    svdag_reader *r = NULL;
    svdag_error e;
    svdag_result res = svdag_reader_new(options, &r, &e);
    if (res) return res;
    r->sink = &sink;
    r->limits.decode_optional_at_open = 1;
    res = validate_checked(r, data, size);
    r->sink = NULL;
    svdag_reader_close(r);
    if (res == SVDAG_ERR_OUT_OF_MEMORY && !sink.summary.error_count++)
        sink.summary.first_error = res;
    if (out_summary) svdag_struct_out(out_summary, &sink.summary, sizeof sink.summary);
    return sink.summary.first_error;
}

svdag_result svdag_validate_memory(const void *data, size_t size, const svdag_read_options *options,
                                   svdag_issue_callback callback, void *user,
                                   svdag_validation_summary *out_summary) {
    return validate_memory_checked(data, size, options, callback, user, out_summary);
}

/* A failure before any check: reported as the only issue. */
static svdag_result report_alone(const svdag_error *e, svdag_issue_callback callback, void *user,
                                 svdag_validation_summary *out_summary) {
    svdag_issue is;
    memset(&is, 0, sizeof is);
    is.struct_size = sizeof is;
    is.severity = SVDAG_SEVERITY_ERROR;
    is.result = e->result;
    is.section = UINT32_MAX;
    is.offset = e->offset;
    memcpy(is.rule, e->rule, sizeof is.rule);
    memcpy(is.message, e->message, sizeof is.message);
    is.rule[sizeof is.rule - 1] = is.message[sizeof is.message - 1] = '\0';
    if (callback) callback(user, &is);
    if (out_summary) {
        svdag_validation_summary s;
        memset(&s, 0, sizeof s);
        s.struct_size = sizeof s;
        s.error_count = 1;
        s.first_error = e->result;
        svdag_struct_out(out_summary, &s, sizeof s);
    }
    return e->result;
}

svdag_result svdag_validate_file(const char *path, const svdag_read_options *options,
                                 svdag_issue_callback callback, void *user,
                                 svdag_validation_summary *out_summary) {
    if (!path || (out_summary && SVDAG_STRUCT_OUT_CHECK(out_summary, svdag_validation_summary)))
        return SVDAG_ERR_INVALID_ARGUMENT;
    svdag_read_options o;
    svdag_result res = SVDAG_STRUCT_IN(options, svdag_read_options, &o);
    if (res) return res;
    svdag_error e;
    svdag_error_reset(&e);
    int fd = -1;
    uint64_t size = 0;
    res = svdag_file_open_regular(path, &fd, &size, &e);
    if (res) return report_alone(&e, callback, user, out_summary);
    uint64_t max_file = o.max_file_size ? o.max_file_size : 1ull << 40;
    if (size > max_file || size > SIZE_MAX) {
        close(fd);
        svdag_fail(&e, SVDAG_ERR_LIMIT_EXCEEDED, "LIM-001", UINT64_MAX,
                   "%s (%llu bytes) is larger than the file size limit", path,
                   (unsigned long long)size);
        return report_alone(&e, callback, user, out_summary);
    }
    svdag_allocator a = svdag_allocator_or_default(&o.allocator);
    uint8_t *data = svdag_alloc(&a, (size_t)size);
    if (!data) {
        close(fd);
        svdag_fail(&e, SVDAG_ERR_OUT_OF_MEMORY, NULL, UINT64_MAX, "out of memory reading %s", path);
        return report_alone(&e, callback, user, out_summary);
    }
    res = svdag_file_read_at(fd, 0, data, (size_t)size, path, &e);
    close(fd);
    if (res) {
        svdag_free(&a, data, (size_t)size);
        return report_alone(&e, callback, user, out_summary);
    }
    res = validate_memory_checked(data, (size_t)size, options, callback, user, out_summary);
    svdag_free(&a, data, (size_t)size);
    return res;
}
