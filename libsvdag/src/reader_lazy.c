/* Optional sections decoded on first use (svdag_read_options
 * decode_optional_at_open): the attribute streams and their chunk indexes
 * (spec 12.4). An open verifies their checksums and the directory rules
 * they are under, keeps their stored bytes, and decodes nothing; the first
 * call that needs one decodes and checks it, so a tool that only looks at
 * the geometry never pays for the attributes, and a decompression bomb in
 * a stream costs nothing until it is asked for (then the memory budget
 * refuses it, [LIM-001]).
 *
 * Readers are shared by concurrent queries, so the decode happens once,
 * under the reader's lock; the section's state is published with release
 * order after everything it guards is written, and read with acquire
 * order, so a query that sees a section decoded sees all of it. */
#include "color_codec.h"
#include "reader_internal.h"

/* The attribute streams and their chunk indexes, which spec 12.4 lets a
 * reader check when a stream is first decoded. The metadata is not among
 * them: it is small, and checked at open (a decompression bomb in it is
 * refused there by the memory budget, before anything is allocated). */
bool svdag_section_deferrable(const svdag_reader *r, const reader_section *rs) {
    if (r->limits.decode_optional_at_open || r->sink) return false;
    switch (rs->info.type) {
    case SVDAG_SECTION_ATTRIBUTE_RAW:
    case SVDAG_SECTION_COLOR_LEGACY_IB:
    case SVDAG_SECTION_COLOR_FIXED_IA:
    case SVDAG_SECTION_COLOR_NATIVE:
    case SVDAG_SECTION_CHUNK_INDEX: return true;
    default: return false;
    }
}

svdag_result svdag_section_defer(svdag_reader *r, uint32_t index, const uint8_t *stored, int copy,
                                 svdag_error *e) {
    reader_section *rs = &r->sections[index];
    size_t n = (size_t)rs->info.stored_length;
    if (copy) {
        /* A stream's pending bytes are dropped once the section is
         * processed: the stored bytes are kept, and counted, until the
         * section is decoded. */
        if (!reader_reserve_memory(r, n))
            return svdag_fail(e, SVDAG_ERR_LIMIT_EXCEEDED, "LIM-001", rs->info.offset,
                              "keeping section %u (%llu bytes) would exceed the memory limit",
                              index, (unsigned long long)rs->info.stored_length);
        rs->stored_owned = svdag_alloc(&r->allocator, n);
        if (!rs->stored_owned) {
            r->memory_used -= n;
            return SVDAG_ERR_OUT_OF_MEMORY;
        }
        if (n) memcpy(rs->stored_owned, stored, n);
        rs->stored_owned_size = n;
        rs->stored_reserved = n;
        stored = rs->stored_owned;
    }
    rs->stored = stored;
    atomic_store_explicit(&rs->state, SECTION_DEFERRED, memory_order_release);
    return SVDAG_OK;
}

/* Undoes a decode that ran out of memory, so that a later call can try
 * again: a transient allocation failure must not break the reader for
 * good, as a broken section does. */
static void undo_decode(svdag_reader *r, uint32_t index, uint64_t memory_before) {
    reader_section *rs = &r->sections[index];
    if (rs->owned && rs->owned != rs->stored_owned)
        svdag_free(&r->allocator, rs->owned, rs->owned_size);
    rs->owned = NULL;
    rs->owned_size = 0;
    rs->data = NULL;
    uint32_t type = rs->info.type;
    if (type == SVDAG_SECTION_METADATA && r->meta) {
        svdag_free(&r->allocator, r->meta, (r->meta_count ? r->meta_count : 1) * sizeof *r->meta);
        r->meta = NULL;
        r->meta_count = 0;
    }
    bool stream = type == SVDAG_SECTION_ATTRIBUTE_RAW || type == SVDAG_SECTION_COLOR_LEGACY_IB ||
                  type == SVDAG_SECTION_COLOR_FIXED_IA || type == SVDAG_SECTION_COLOR_NATIVE;
    if (stream && r->streams && rs->info.param < r->stream_count) {
        reader_stream *st = &r->streams[rs->info.param];
        for (uint64_t c = 0; st->chunks && c < st->chunk_count; c++) {
            if (st->chunks[c].state && st->codec)
                st->codec->close(&r->allocator, st->chunks[c].state);
            svdag_free(&r->allocator, st->chunks[c].owned, st->chunks[c].owned_size);
        }
        svdag_free(&r->allocator, st->chunks,
                   (size_t)(st->chunk_count ? st->chunk_count : 1) * sizeof *st->chunks);
        uint32_t section = st->section;
        memset(st, 0, sizeof *st);
        st->section = section;
    }
    r->memory_used = memory_before;
}

/* Decodes section index under the lock. */
static svdag_result decode_deferred(svdag_reader *r, uint32_t index) {
    reader_section *rs = &r->sections[index];
    svdag_error e;
    svdag_error_reset(&e);
    svdag_result res = SVDAG_OK;
    /* A chunked stream's entries live in the index section before it
     * [CHK-001]: that one first. */
    bool coded = rs->info.type == SVDAG_SECTION_COLOR_LEGACY_IB ||
                 rs->info.type == SVDAG_SECTION_COLOR_FIXED_IA ||
                 rs->info.type == SVDAG_SECTION_COLOR_NATIVE;
    if (coded && index > 0 && r->sections[index - 1].info.type == SVDAG_SECTION_CHUNK_INDEX) {
        reader_section *ci = &r->sections[index - 1];
        int ci_state = atomic_load_explicit(&ci->state, memory_order_acquire);
        if (ci_state == SECTION_DEFERRED) {
            if (decode_deferred(r, index - 1) == SVDAG_ERR_OUT_OF_MEMORY)
                return SVDAG_ERR_OUT_OF_MEMORY; /* both stay deferred */
            ci_state = atomic_load_explicit(&ci->state, memory_order_acquire);
        }
        if (ci_state == SECTION_FAILED) {
            e = ci->error;
            res = e.result;
        }
    }
    /* Taken after the chunk index: that one stays decoded (and counted)
     * when this section runs out of memory and is undone. */
    uint64_t memory_before = r->memory_used;
    /* The stored bytes are ours (a copy) or the source's; decoding a zstd
     * section replaces them by the decoded bytes, a raw one keeps them. */
    if (!res) res = svdag_error_finish(&e, svdag_decode_section(r, index, rs->stored, 0, &e));
    if (res == SVDAG_ERR_OUT_OF_MEMORY) {
        undo_decode(r, index, memory_before);
        return res;
    }
    if (res) {
        rs->error = e;
        atomic_store_explicit(&rs->state, SECTION_FAILED, memory_order_release);
        return res;
    }
    if (rs->info.codec == SVDAG_CODEC_ZSTD && rs->stored_owned) {
        svdag_free(&r->allocator, rs->stored_owned, rs->stored_owned_size);
        r->memory_used -= rs->stored_reserved;
        rs->stored_owned = NULL;
        rs->stored_owned_size = 0;
        rs->stored_reserved = 0;
    } else if (rs->stored_owned) {
        /* rs->data points into it: it now holds the decoded bytes. */
        rs->owned = rs->stored_owned;
        rs->owned_size = rs->stored_owned_size;
        rs->stored_owned = NULL;
        rs->stored_owned_size = 0;
    }
    rs->stored = NULL;
    atomic_store_explicit(&rs->state, SECTION_DECODED, memory_order_release);
    return SVDAG_OK;
}

svdag_result svdag_section_ensure(const svdag_reader *cr, uint32_t index, svdag_error *e) {
    if (!cr->sections || index >= cr->section_count) return SVDAG_OK;
    /* The reader is logically const: decoding on first use changes how it
     * holds a section, not what it answers. */
    svdag_reader *r = (svdag_reader *)cr;
    reader_section *rs = &r->sections[index];
    int state = atomic_load_explicit(&rs->state, memory_order_acquire);
    if (state == SECTION_AS_OPENED || state == SECTION_DECODED) return SVDAG_OK;
    if (state == SECTION_DEFERRED) {
        pthread_mutex_lock(&r->lazy_lock);
        state = atomic_load_explicit(&rs->state, memory_order_acquire);
        if (state == SECTION_DEFERRED) decode_deferred(r, index);
        pthread_mutex_unlock(&r->lazy_lock);
        state = atomic_load_explicit(&rs->state, memory_order_acquire);
    }
    if (state == SECTION_DEFERRED)
        return svdag_fail(e, SVDAG_ERR_OUT_OF_MEMORY, NULL, rs->info.offset,
                          "out of memory decoding section %u (%s)", index, rs->info.type_name);
    if (state != SECTION_FAILED) return SVDAG_OK;
    if (e) *e = rs->error;
    return rs->error.result;
}

svdag_result svdag_stream_ensure(const svdag_reader *r, uint32_t stream, svdag_error *e) {
    if (!r->streams || stream >= r->stream_count) return SVDAG_OK;
    uint32_t section = r->streams[stream].section;
    return section == UINT32_MAX ? SVDAG_OK : svdag_section_ensure(r, section, e);
}

svdag_result svdag_reader_check_stream(const svdag_reader *r, uint32_t stream,
                                       svdag_error *out_error) {
    svdag_error_reset(out_error);
    if (!r) return svdag_fail(out_error, SVDAG_ERR_INVALID_ARGUMENT, NULL, UINT64_MAX, "no reader");
    if (stream >= r->stream_count)
        return svdag_fail(out_error, SVDAG_ERR_NOT_FOUND, NULL, UINT64_MAX,
                          "the file has %u attribute streams", r->stream_count);
    svdag_result res = svdag_stream_ensure(r, stream, out_error);
    if (res) return svdag_error_finish(out_error, res);
    if (!r->streams || !r->streams[stream].info.element_size)
        return reader_stream_arrived(r, stream)
                   ? svdag_fail(out_error, SVDAG_ERR_UNSUPPORTED_CODEC, "DIR-004", UINT64_MAX,
                                "stream %u has a section codec this build does not know", stream)
                   : svdag_fail(out_error, SVDAG_ERR_NOT_AVAILABLE, NULL, UINT64_MAX,
                                "stream %u has not arrived", stream);
    /* Listed but not decodable: its decodes fail, so it is not usable. */
    const reader_stream *st = &r->streams[stream];
    if (st->info.color_codec != SVDAG_COLOR_RAW && !st->info.decodable) {
        uint32_t section = st->section;
        bool index_skipped = section != UINT32_MAX && section > 0 &&
                             r->sections[section - 1].skipped &&
                             r->sections[section - 1].info.type == SVDAG_SECTION_CHUNK_INDEX;
        return index_skipped
                   ? svdag_fail(out_error, SVDAG_ERR_UNSUPPORTED_CODEC, "DIR-004", UINT64_MAX,
                                "stream %u: its chunk index has a section codec this build does "
                                "not know",
                                stream)
                   : svdag_fail(out_error, SVDAG_ERR_UNSUPPORTED_CODEC, NULL, UINT64_MAX,
                                "stream %u: this build has no %s decoder", stream,
                                svdag_color_codec_name(st->info.color_codec));
    }
    return SVDAG_OK;
}

svdag_result svdag_metadata_ensure(const svdag_reader *r, svdag_error *e) {
    return r->metadata_section == UINT32_MAX ? SVDAG_OK
                                             : svdag_section_ensure(r, r->metadata_section, e);
}

svdag_result svdag_sections_ensure_all(const svdag_reader *r, svdag_error *e) {
    for (uint32_t i = 0; r->sections && i < r->section_count; i++) {
        svdag_result res = svdag_section_ensure(r, i, e);
        if (res) return res;
    }
    return SVDAG_OK;
}
