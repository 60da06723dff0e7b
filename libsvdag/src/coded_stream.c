/* The colour-codec framework, reader side: coded attribute stream sections
 * (spec 9.2) and chunk indexes (9.3) are validated here and handed to the
 * codecs chunk by chunk; decoding by index, sorted batch and range goes
 * through here, so every index is checked once, before any codec sees it
 * [ATTR-001]. */
#include "color_codec.h"
#include "reader_internal.h"

#include <zstd.h>

svdag_result svdag_streams_alloc(svdag_reader *r) {
    if (r->streams) return SVDAG_OK;
    r->streams =
        svdag_calloc(&r->allocator, r->stream_count ? r->stream_count : 1, sizeof *r->streams);
    return r->streams ? SVDAG_OK : SVDAG_ERR_OUT_OF_MEMORY;
}

void svdag_streams_free(svdag_reader *r) {
    if (!r->streams) return;
    for (uint32_t i = 0; i < r->stream_count; i++) {
        reader_stream *s = &r->streams[i];
        for (uint64_t c = 0; s->chunks && c < s->chunk_count; c++) {
            if (s->chunks[c].state && s->codec) s->codec->close(&r->allocator, s->chunks[c].state);
            svdag_free(&r->allocator, s->chunks[c].owned, s->chunks[c].owned_size);
        }
        svdag_free(&r->allocator, s->chunks,
                   (size_t)(s->chunk_count ? s->chunk_count : 1) * sizeof *s->chunks);
    }
}

/* [CHK-002] the chunk index's own structure; its entries are checked with
 * the stream section that follows it ([CHK-001]). */
svdag_result svdag_check_chunk_index(svdag_reader *r, uint32_t index, svdag_error *e) {
    const reader_section *rs = &r->sections[index];
    const svdag_section_info *s = &rs->info;
    const uint8_t *d = rs->data;
    if (s->decoded_length < SVDAG_CHUNK_INDEX_HEADER_SIZE)
        return svdag_fail(e, SVDAG_ERR_MALFORMED, "CHK-002", s->offset,
                          "chunk index shorter than its header");
    uint64_t n = svdag_load32(d);
    if (svdag_load32(d + 4) ||
        (s->decoded_length - SVDAG_CHUNK_INDEX_HEADER_SIZE) / SVDAG_CHUNK_ENTRY_SIZE != n ||
        (s->decoded_length - SVDAG_CHUNK_INDEX_HEADER_SIZE) % SVDAG_CHUNK_ENTRY_SIZE)
        return svdag_fail(e, SVDAG_ERR_MALFORMED, "CHK-002", s->offset,
                          "chunk index of %llu entries does not fill %llu bytes",
                          (unsigned long long)n, (unsigned long long)s->decoded_length);
    return SVDAG_OK;
}

static uint64_t chunk_file_offset(const svdag_section_info *s, uint64_t within) {
    return s->codec == SVDAG_CODEC_NONE ? s->offset + within : UINT64_MAX;
}

static svdag_result open_chunk(svdag_reader *r, reader_stream *st, reader_chunk *k,
                               const uint8_t *payload, uint64_t size, uint64_t file_offset,
                               uint64_t section_offset, svdag_error *e) {
    codec_open_params p = {&r->allocator, st->info.channel_count, k->count, file_offset};
    svdag_result res = st->codec->open(&p, payload, size, &k->state, e);
    if (res && e && e->offset == UINT64_MAX) e->offset = section_offset;
    return res;
}

/* [CHK-003] .. [CHK-006]: the chunk entries against the stream section. */
static svdag_result open_chunks(svdag_reader *r, reader_stream *st, uint32_t index,
                                uint64_t chunk_count, svdag_error *e) {
    const svdag_section_info *s = &r->sections[index].info;
    const uint8_t *d = r->sections[index].data;
    if (index == 0 || r->sections[index - 1].info.type != SVDAG_SECTION_CHUNK_INDEX ||
        r->sections[index - 1].info.param != s->param || !r->sections[index - 1].data)
        return svdag_fail(e, SVDAG_ERR_MALFORMED, "CHK-001", s->offset,
                          "chunked stream %u is not preceded by its chunk index", s->param);
    const reader_section *ci = &r->sections[index - 1];
    if (svdag_load32(ci->data) != chunk_count ||
        svdag_load64(ci->data + 8) != st->info.element_count)
        return svdag_fail(e, SVDAG_ERR_MALFORMED, "CHK-002", ci->info.offset,
                          "chunk index counts disagree with stream %u's header", s->param);
    if (s->codec != SVDAG_CODEC_NONE)
        return svdag_fail(e, SVDAG_ERR_MALFORMED, "CHK-005", s->offset,
                          "a chunked stream section must not have a section codec");
    st->chunks = svdag_calloc(&r->allocator, (size_t)chunk_count, sizeof *st->chunks);
    if (!st->chunks) return SVDAG_ERR_OUT_OF_MEMORY;
    st->chunk_count = chunk_count;
    uint64_t next_element = 0, end = SVDAG_CSTR_HEADER_SIZE;
    bool uniform = true;
    for (uint64_t c = 0; c < chunk_count; c++) {
        const uint8_t *en = ci->data + SVDAG_CHUNK_INDEX_HEADER_SIZE + c * SVDAG_CHUNK_ENTRY_SIZE;
        uint64_t at =
            ci->info.codec == SVDAG_CODEC_NONE
                ? ci->info.offset + SVDAG_CHUNK_INDEX_HEADER_SIZE + c * SVDAG_CHUNK_ENTRY_SIZE
                : ci->info.offset;
        uint64_t first = svdag_load64(en + SVDAG_CHUNK_FIRST_ELEMENT);
        uint64_t count = svdag_load64(en + SVDAG_CHUNK_ELEMENT_COUNT);
        uint64_t offset = svdag_load64(en + SVDAG_CHUNK_OFFSET);
        uint64_t stored = svdag_load64(en + SVDAG_CHUNK_STORED_LENGTH);
        uint64_t decoded = svdag_load64(en + SVDAG_CHUNK_DECODED_LENGTH);
        uint32_t codec = svdag_load32(en + SVDAG_CHUNK_CODEC);
        if (first != next_element || count == 0 || count > st->info.element_count - first)
            return svdag_fail(e, SVDAG_ERR_MALFORMED, "CHK-003", at,
                              "chunk %llu covers [%llu, +%llu), expected to start at %llu",
                              (unsigned long long)c, (unsigned long long)first,
                              (unsigned long long)count, (unsigned long long)next_element);
        uint64_t aligned = (end + 7) & ~(uint64_t)7;
        /* `aligned` may lie past a section that ends off an 8-byte
         * boundary: bound the offset before subtracting it. */
        if (offset != aligned || offset > s->decoded_length || stored > s->decoded_length - offset)
            return svdag_fail(e, SVDAG_ERR_MALFORMED, "CHK-003", at + SVDAG_CHUNK_OFFSET,
                              "chunk %llu at %llu (+%llu bytes): expected at %llu inside the "
                              "section",
                              (unsigned long long)c, (unsigned long long)offset,
                              (unsigned long long)stored, (unsigned long long)aligned);
        for (uint64_t i = end; i < offset; i++)
            if (d[i])
                return svdag_fail(e, SVDAG_ERR_MALFORMED, "CHK-003", s->offset + i,
                                  "non-zero padding before chunk %llu", (unsigned long long)c);
        if (svdag_load32(en + 44) || codec > SVDAG_CODEC_ZSTD ||
            (codec == SVDAG_CODEC_NONE && decoded != stored))
            return svdag_fail(e, SVDAG_ERR_MALFORMED, "CHK-004", at + SVDAG_CHUNK_CODEC,
                              "chunk %llu: codec %u, stored %llu, decoded %llu bytes",
                              (unsigned long long)c, codec, (unsigned long long)stored,
                              (unsigned long long)decoded);
        const uint8_t *bytes = d + offset;
        if (!r->skip_checksums &&
            svdag_xxh64(bytes, (size_t)stored) != svdag_load64(en + SVDAG_CHUNK_CHECKSUM))
            return svdag_fail(e, SVDAG_ERR_CHECKSUM, "CHK-006", s->offset + offset,
                              "chunk %llu checksum mismatch", (unsigned long long)c);
        reader_chunk *k = &st->chunks[c];
        k->first = first;
        k->count = count;
        /* Equal chunks but a shorter last one let find_chunk divide. */
        if (c > 0 &&
            (c + 1 < chunk_count ? count != st->chunks[0].count : count > st->chunks[0].count))
            uniform = false;
        const uint8_t *payload = bytes;
        uint64_t file_offset = s->offset + offset;
        if (codec == SVDAG_CODEC_ZSTD) {
            /* [CHK-008] as [DIR-003]: one frame of exactly decoded bytes,
             * bounded before anything is allocated [LIM-001]. */
            if (decoded > r->limits.max_decoded_section)
                return svdag_fail(e, SVDAG_ERR_LIMIT_EXCEEDED, "LIM-001", s->offset + offset,
                                  "chunk %llu declares %llu decoded bytes, above the limit",
                                  (unsigned long long)c, (unsigned long long)decoded);
            size_t frame = ZSTD_findFrameCompressedSize(bytes, (size_t)stored);
            if (ZSTD_isError(frame) || frame != stored || decoded / 32768u > stored)
                return svdag_fail(e, SVDAG_ERR_CODEC, "CHK-008", s->offset + offset,
                                  "chunk %llu is not one zstd frame of %llu bytes",
                                  (unsigned long long)c, (unsigned long long)decoded);
            if (!reader_reserve_memory(r, decoded))
                return svdag_fail(e, SVDAG_ERR_LIMIT_EXCEEDED, "LIM-001", s->offset + offset,
                                  "decoding chunk %llu would exceed the memory limit",
                                  (unsigned long long)c);
            k->owned_size = (size_t)decoded;
            k->owned = svdag_alloc(&r->allocator, k->owned_size);
            if (!k->owned) return SVDAG_ERR_OUT_OF_MEMORY;
            size_t got = ZSTD_decompress(k->owned, k->owned_size, bytes, (size_t)stored);
            if (ZSTD_isError(got) || got != decoded)
                return svdag_fail(e, SVDAG_ERR_CODEC, "CHK-008", s->offset + offset,
                                  "chunk %llu fails to decode", (unsigned long long)c);
            payload = k->owned;
            file_offset = UINT64_MAX;
        }
        svdag_result res =
            open_chunk(r, st, k, payload, decoded, file_offset, s->offset + offset, e);
        if (res) return res;
        next_element = first + count;
        end = offset + stored;
    }
    if (next_element != st->info.element_count || end != s->decoded_length)
        return svdag_fail(e, SVDAG_ERR_MALFORMED, "CHK-003", s->offset,
                          "the chunks cover %llu of %llu elements and end at byte %llu of "
                          "%llu",
                          (unsigned long long)next_element,
                          (unsigned long long)st->info.element_count, (unsigned long long)end,
                          (unsigned long long)s->decoded_length);
    st->chunk_size = uniform ? st->chunks[0].count : 0;
    return SVDAG_OK;
}

svdag_result svdag_check_coded_stream(svdag_reader *r, uint32_t index, svdag_error *e) {
    const reader_section *rs = &r->sections[index];
    const svdag_section_info *s = &rs->info;
    const uint8_t *d = rs->data;
    if (s->decoded_length < SVDAG_CSTR_HEADER_SIZE)
        return svdag_fail(e, SVDAG_ERR_MALFORMED, "CSTR-001", s->offset,
                          "coded stream shorter than its header");
    uint32_t channels = svdag_load32(d + SVDAG_CSTR_CHANNEL_COUNT);
    uint32_t type = svdag_load32(d + SVDAG_CSTR_CHANNEL_TYPE);
    uint32_t semantic = svdag_load32(d + SVDAG_CSTR_SEMANTIC);
    uint64_t chunk_count = svdag_load32(d + SVDAG_CSTR_CHUNK_COUNT);
    uint64_t count = svdag_load64(d + SVDAG_CSTR_ELEMENT_COUNT);
    if (channels < 1 || channels > SVDAG_RAW_MAX_CHANNELS || type != SVDAG_CHANNEL_U8 ||
        svdag_load64(d + SVDAG_CSTR_RESERVED))
        return svdag_fail(e, SVDAG_ERR_MALFORMED, "CSTR-001", s->offset,
                          "coded stream header invalid (%u channels of type %u)", channels, type);
    if (count != r->attribute_count)
        return svdag_fail(e, SVDAG_ERR_MALFORMED, "CSTR-002", s->offset + SVDAG_CSTR_ELEMENT_COUNT,
                          "coded stream has %llu elements for %llu attributes",
                          (unsigned long long)count, (unsigned long long)r->attribute_count);
    svdag_result res = svdag_streams_alloc(r);
    if (res) return res;
    reader_stream *st = &r->streams[s->param];
    svdag_attribute_stream_info *si = &st->info;
    si->stream = s->param;
    si->channel_count = channels;
    si->channel_type = SVDAG_CHANNEL_U8;
    si->semantic = semantic <= SVDAG_SEMANTIC_SCALAR ? (svdag_semantic)semantic
                                                     : SVDAG_SEMANTIC_GENERIC; /* [RAW-005] */
    si->element_count = count;
    si->element_size = channels;
    si->data = NULL;
    si->color_codec = s->type == SVDAG_SECTION_COLOR_LEGACY_IB  ? SVDAG_COLOR_LEGACY_IB
                      : s->type == SVDAG_SECTION_COLOR_FIXED_IA ? SVDAG_COLOR_FIXED_IA
                                                                : SVDAG_COLOR_NATIVE;
    si->stored_bytes = s->stored_length;
    if (chunk_count && index > 0 && r->sections[index - 1].info.type == SVDAG_SECTION_CHUNK_INDEX)
        si->stored_bytes += r->sections[index - 1].info.stored_length;
    si->chunk_count = chunk_count ? chunk_count : 1;
    st->codec = codec_for_section_type(s->type);
    /* [DIR-004] a codec this build lacks: the stream is listed, not decoded.
     * So is a chunked stream whose chunk index is skipped (an unknown
     * section codec [DIR-004]): its chunks cannot be found without it. */
    if (chunk_count && index > 0 && r->sections[index - 1].info.type == SVDAG_SECTION_CHUNK_INDEX &&
        r->sections[index - 1].info.param == s->param && r->sections[index - 1].skipped)
        st->codec = NULL;
    if (!st->codec) return SVDAG_OK;
    if (channels < st->codec->min_channels || channels > st->codec->max_channels)
        return svdag_fail(e, SVDAG_ERR_MALFORMED, "CSTR-003", s->offset,
                          "%s streams cannot have %u channels", st->codec->name, channels);
    if (!chunk_count && index > 0 && r->sections[index - 1].info.type == SVDAG_SECTION_CHUNK_INDEX)
        return svdag_fail(e, SVDAG_ERR_MALFORMED, "CHK-001", s->offset,
                          "stream %u has a chunk index but its header says unchunked", s->param);
    if (chunk_count) {
        res = open_chunks(r, st, index, chunk_count, e);
    } else {
        /* [CSTR-004] one payload for all elements, from byte 32 on. */
        st->chunks = svdag_calloc(&r->allocator, 1, sizeof *st->chunks);
        if (!st->chunks) return SVDAG_ERR_OUT_OF_MEMORY;
        st->chunk_count = 1;
        st->chunk_size = count;
        st->chunks[0].count = count;
        res = open_chunk(r, st, &st->chunks[0], d + SVDAG_CSTR_HEADER_SIZE,
                         s->decoded_length - SVDAG_CSTR_HEADER_SIZE,
                         chunk_file_offset(s, SVDAG_CSTR_HEADER_SIZE), s->offset, e);
    }
    if (res) return res;
    si->decodable = 1;
    return SVDAG_OK;
}

/* ---- decoding ------------------------------------------------------------ */

static uint64_t find_chunk(const reader_stream *s, uint64_t index) {
    if (s->chunk_size) {
        uint64_t c = index / s->chunk_size;
        return c < s->chunk_count ? c : s->chunk_count - 1;
    }
    uint64_t lo = 0, hi = s->chunk_count;
    while (hi - lo > 1) {
        uint64_t mid = lo + (hi - lo) / 2;
        if (s->chunks[mid].first <= index)
            lo = mid;
        else
            hi = mid;
    }
    return lo;
}

/* [LOD-001] a node's attribute and a voxel's are decoded alike: by index. */
svdag_result svdag_stream_decode_one(const reader_stream *s, uint64_t index, uint8_t *out) {
    if (!s->info.decodable) return SVDAG_ERR_UNSUPPORTED_CODEC;
    const reader_chunk *k = &s->chunks[find_chunk(s, index)];
    s->codec->decode_one(k->state, index - k->first, out);
    return SVDAG_OK;
}

static svdag_result stream_for(const svdag_reader *r, uint32_t stream, const reader_stream **out) {
    if (!r) return SVDAG_ERR_INVALID_ARGUMENT;
    if (stream >= r->stream_count) return SVDAG_ERR_NOT_FOUND;
    svdag_result decoded = svdag_stream_ensure(r, stream, NULL); /* on first use */
    if (decoded) return decoded;
    /* Its section has not arrived; or, in a complete file, it could not be
     * read (a section codec this build lacks [DIR-004]). */
    if (!r->streams || !r->streams[stream].info.element_size)
        return reader_stream_arrived(r, stream) ? SVDAG_ERR_UNSUPPORTED_CODEC
                                                : SVDAG_ERR_NOT_AVAILABLE;
    const reader_stream *s = &r->streams[stream];
    if (s->info.color_codec != SVDAG_COLOR_RAW && !s->info.decodable)
        return SVDAG_ERR_UNSUPPORTED_CODEC;
    *out = s;
    return SVDAG_OK;
}

svdag_result svdag_reader_attribute_batch(const svdag_reader *r, uint32_t stream,
                                          const uint64_t *indices, size_t count, void *out,
                                          size_t out_size) {
    const reader_stream *s;
    svdag_result res = stream_for(r, stream, &s);
    if (res) return res;
    if (count && (!indices || !out)) return SVDAG_ERR_INVALID_ARGUMENT;
    size_t es = s->info.element_size;
    if (count > out_size / es) return SVDAG_ERR_INVALID_ARGUMENT;
    /* [ATTR-001] every index is checked before anything is written. */
    for (size_t i = 0; i < count; i++)
        if (indices[i] >= s->info.element_count) return SVDAG_ERR_OUT_OF_BOUNDS;
    uint8_t *o = out;
    if (!s->codec) {
        const uint8_t *d = s->info.data;
        /* RGB8 and RGBA8 with a constant size, so the copy is inlined
         * rather than a library call per element (short batches, as the
         * filtered sampler's, are dominated by it). */
        if (es == 3)
            for (size_t i = 0; i < count; i++) memcpy(o + i * 3, d + indices[i] * 3, 3);
        else if (es == 4)
            for (size_t i = 0; i < count; i++) memcpy(o + i * 4, d + indices[i] * 4, 4);
        else
            for (size_t i = 0; i < count; i++) memcpy(o + i * es, d + indices[i] * es, es);
        return SVDAG_OK;
    }
    /* Runs of indices inside one chunk go to the codec together with one
     * cursor, which carries the block of the previous lookup. */
    enum {
        RUN = 256
    };
    uint64_t local[RUN];
    size_t i = 0;
    while (i < count) {
        uint64_t c = find_chunk(s, indices[i]);
        const reader_chunk *k = &s->chunks[c];
        codec_cursor cursor = {0, 0};
        size_t j = i;
        while (j < count && indices[j] >= k->first && indices[j] - k->first < k->count) {
            size_t n = 0, start = j;
            while (n < RUN && j < count && indices[j] >= k->first &&
                   indices[j] - k->first < k->count)
                local[n++] = indices[j++] - k->first;
            s->codec->decode_sorted(k->state, local, n, o + start * es, &cursor);
        }
        i = j;
    }
    return SVDAG_OK;
}

svdag_result svdag_reader_attribute_range(const svdag_reader *r, uint32_t stream, uint64_t first,
                                          uint64_t count, void *out, size_t out_size) {
    const reader_stream *s;
    svdag_result res = stream_for(r, stream, &s);
    if (res) return res;
    if (count && !out) return SVDAG_ERR_INVALID_ARGUMENT;
    size_t es = s->info.element_size;
    if (count > out_size / es) return SVDAG_ERR_INVALID_ARGUMENT;
    if (first > s->info.element_count || count > s->info.element_count - first)
        return SVDAG_ERR_OUT_OF_BOUNDS; /* [ATTR-001] */
    uint8_t *o = out;
    if (!s->codec) {
        if (count) memcpy(o, (const uint8_t *)s->info.data + first * es, (size_t)count * es);
        return SVDAG_OK;
    }
    uint64_t at = first, end = first + count;
    while (at < end) {
        const reader_chunk *k = &s->chunks[find_chunk(s, at)];
        uint64_t stop = k->first + k->count < end ? k->first + k->count : end;
        s->codec->decode_range(k->state, at - k->first, stop - at, o + (at - first) * es);
        at = stop;
    }
    return SVDAG_OK;
}
