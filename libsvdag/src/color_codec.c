/* The colour-codec framework, writer side: the codec registry, output
 * buffers, and the encoding of a whole coded attribute stream (spec 9.2,
 * 9.3): the 32-byte stream header, chunking, optional zstd per chunk, the
 * chunk index, and the threshold search for a target rate. */
#include "color_codec.h"

#include <math.h>
#include <zstd.h>

const codec_vtable *codec_for_id(svdag_color_codec id) {
    switch (id) {
    case SVDAG_COLOR_LEGACY_IB: return &svdag_codec_legacy_ib;
    case SVDAG_COLOR_FIXED_IA: return &svdag_codec_fixed_ia;
    case SVDAG_COLOR_NATIVE: return &svdag_codec_native;
    default: return NULL;
    }
}

const codec_vtable *codec_for_section_type(uint32_t type) {
    switch (type) {
    case SVDAG_SECTION_COLOR_LEGACY_IB: return &svdag_codec_legacy_ib;
    case SVDAG_SECTION_COLOR_FIXED_IA: return &svdag_codec_fixed_ia;
    case SVDAG_SECTION_COLOR_NATIVE: return &svdag_codec_native;
    default: return NULL;
    }
}

uint8_t *codec_buffer_append(codec_buffer *b, const void *bytes, size_t n) {
    if (b->failed) return NULL;
    if (n > SIZE_MAX - b->size) {
        b->failed = true;
        return NULL;
    }
    if (b->size + n > b->capacity) {
        size_t cap = b->capacity ? b->capacity : 256;
        while (cap < b->size + n) cap = cap > SIZE_MAX / 2 ? b->size + n : cap * 2;
        uint8_t *d = svdag_alloc(b->allocator, cap);
        if (!d) {
            b->failed = true;
            return NULL;
        }
        if (b->size) memcpy(d, b->data, b->size);
        svdag_free(b->allocator, b->data, b->capacity);
        b->data = d;
        b->capacity = cap;
    }
    uint8_t *p = b->data + b->size;
    if (bytes)
        memcpy(p, bytes, n);
    else
        memset(p, 0, n);
    b->size += n;
    return p;
}

void codec_buffer_pad8(codec_buffer *b) {
    size_t pad = (8 - (b->size & 7)) & 7;
    if (pad) codec_buffer_append(b, NULL, pad);
}

void codec_buffer_free(codec_buffer *b) {
    svdag_free(b->allocator, b->data, b->capacity);
    b->data = NULL;
    b->size = b->capacity = 0;
}

/* ---- stream encoding ---------------------------------------------------- */

/* One chunk's payload, compressed when asked and when that helps. */
typedef struct encoded_chunk {
    uint64_t first, count;
    codec_buffer payload;
    uint8_t *zstd;
    size_t zstd_size, zstd_capacity;
} encoded_chunk;

/* The error of a stream as decoded, summed over its chunks. */
typedef struct stream_error {
    uint64_t over_bound;
    uint32_t max2; /* largest codec_element_error2 */
    double sum2;   /* sum of codec_element_error2 */
} stream_error;

/* Decodes a payload with the codec's own decoder and measures its error
 * against the elements it was encoded from: what the caller is told comes
 * from the bytes every decoder reproduces, not from the encoder's model. An
 * encoder whose output its decoder refuses is a bug: SVDAG_ERR_CODEC. */
static svdag_result measure_chunk(const codec_vtable *codec, const codec_encode_params *p,
                                  const uint8_t *elements, const encoded_chunk *k,
                                  stream_error *err) {
    if (k->count == 0) return SVDAG_OK;
    codec_open_params op = {p->allocator, p->channel_count, k->count, UINT64_MAX};
    void *state = NULL;
    svdag_error e;
    svdag_result r = codec->open(&op, k->payload.data, k->payload.size, &state, &e);
    if (r) return r == SVDAG_ERR_OUT_OF_MEMORY ? r : SVDAG_ERR_CODEC;
    /* A slice at a time keeps the scratch small for any chunk size. */
    enum {
        SLICE = 2048
    };
    uint8_t decoded[SLICE * 16];
    uint32_t ch = p->channel_count;
    for (uint64_t first = 0; first < k->count; first += SLICE) {
        uint64_t n = k->count - first < SLICE ? k->count - first : SLICE;
        codec->decode_range(state, first, n, decoded);
        const uint8_t *o = elements + (k->first + first) * ch;
        for (uint64_t i = 0; i < n; i++) {
            uint32_t e2 = codec_element_error2(o + i * ch, decoded + i * ch, ch);
            if (e2 > err->max2) err->max2 = e2;
            err->sum2 += e2;
        }
    }
    codec->close(p->allocator, state);
    return SVDAG_OK;
}

static svdag_result encode_chunks(const codec_vtable *codec, const codec_encode_params *p,
                                  const svdag_color_encode_options *o, const uint8_t *elements,
                                  uint64_t count, encoded_chunk *chunks, uint64_t chunk_count,
                                  uint64_t chunk_size, stream_error *err) {
    for (uint64_t c = 0; c < chunk_count; c++) {
        encoded_chunk *k = &chunks[c];
        k->first = c * chunk_size;
        k->count = count - k->first < chunk_size ? count - k->first : chunk_size;
        k->payload.allocator = p->allocator;
        codec_encode_result res = {0};
        svdag_result r =
            codec->encode(p, elements + k->first * p->channel_count, k->count, &k->payload, &res);
        if (r) return r;
        if (k->payload.failed) return SVDAG_ERR_OUT_OF_MEMORY;
        err->over_bound += res.over_bound;
        if ((r = measure_chunk(codec, p, elements, k, err))) return r;
        if (o->chunk_elements && o->chunk_zstd_level > 0 && k->payload.size) {
            size_t bound = ZSTD_compressBound(k->payload.size);
            k->zstd = svdag_alloc(p->allocator, bound);
            if (!k->zstd) return SVDAG_ERR_OUT_OF_MEMORY;
            k->zstd_capacity = bound;
            size_t n = ZSTD_compress(k->zstd, bound, k->payload.data, k->payload.size,
                                     o->chunk_zstd_level);
            if (ZSTD_isError(n) || n >= k->payload.size) {
                svdag_free(p->allocator, k->zstd, bound);
                k->zstd = NULL;
                k->zstd_capacity = 0;
            } else {
                k->zstd_size = n;
            }
        }
    }
    return SVDAG_OK;
}

static svdag_result encode_once(const codec_vtable *codec, const codec_encode_params *p,
                                const svdag_color_encode_options *o, uint32_t semantic,
                                const uint8_t *elements, uint64_t count, codec_buffer *section,
                                codec_buffer *chunk_index, stream_error *err) {
    /* An empty stream is one empty payload: chunks hold at least one
     * element [CHK-003]. */
    bool chunked = o->chunk_elements > 0 && count > 0;
    uint64_t chunk_size = count ? count : 1;
    if (chunked) {
        /* Whole macro blocks per chunk: chunk boundaries then fall on the
         * legacy profile's macro-block boundaries [CHK-007]. */
        uint64_t m = SVDAG_LEGACY_MACRO_SIZE;
        chunk_size = o->chunk_elements > UINT64_MAX - m ? UINT64_MAX / m * m
                                                        : (o->chunk_elements + m - 1) / m * m;
    }
    uint64_t chunk_count = chunked ? (count - 1) / chunk_size + 1 : 1;
    const svdag_allocator *a = p->allocator;
    encoded_chunk *chunks = svdag_calloc(a, chunk_count ? chunk_count : 1, sizeof *chunks);
    if (!chunks) return SVDAG_ERR_OUT_OF_MEMORY;
    svdag_result r =
        encode_chunks(codec, p, o, elements, count, chunks, chunk_count, chunk_size, err);
    if (!r) {
        /* [CSTR-001] the stream header. */
        uint8_t *h = codec_buffer_append(section, NULL, SVDAG_CSTR_HEADER_SIZE);
        if (h) {
            svdag_store32(h + SVDAG_CSTR_CHANNEL_COUNT, p->channel_count);
            svdag_store32(h + SVDAG_CSTR_CHANNEL_TYPE, SVDAG_CHANNEL_U8);
            svdag_store32(h + SVDAG_CSTR_SEMANTIC, semantic);
            svdag_store32(h + SVDAG_CSTR_CHUNK_COUNT, chunked ? (uint32_t)chunk_count : 0);
            svdag_store64(h + SVDAG_CSTR_ELEMENT_COUNT, count);
        }
        if (chunked && chunk_count > UINT32_MAX) r = SVDAG_ERR_LIMIT_EXCEEDED;
        if (chunked) {
            uint8_t *ih = codec_buffer_append(chunk_index, NULL, SVDAG_CHUNK_INDEX_HEADER_SIZE);
            if (ih) {
                svdag_store32(ih, (uint32_t)chunk_count);
                svdag_store64(ih + 8, count);
            }
        }
        for (uint64_t c = 0; c < chunk_count && !r; c++) {
            encoded_chunk *k = &chunks[c];
            const uint8_t *stored = k->zstd ? k->zstd : k->payload.data;
            size_t stored_size = k->zstd ? k->zstd_size : k->payload.size;
            if (chunked) codec_buffer_pad8(section); /* [CHK-003] chunks start at align8 */
            uint64_t offset = section->size;
            if (stored_size) codec_buffer_append(section, stored, stored_size);
            if (chunked) {
                uint8_t *e = codec_buffer_append(chunk_index, NULL, SVDAG_CHUNK_ENTRY_SIZE);
                if (e) {
                    svdag_store64(e + SVDAG_CHUNK_FIRST_ELEMENT, k->first);
                    svdag_store64(e + SVDAG_CHUNK_ELEMENT_COUNT, k->count);
                    svdag_store64(e + SVDAG_CHUNK_OFFSET, offset);
                    svdag_store64(e + SVDAG_CHUNK_STORED_LENGTH, stored_size);
                    svdag_store64(e + SVDAG_CHUNK_DECODED_LENGTH, k->payload.size);
                    svdag_store32(e + SVDAG_CHUNK_CODEC, k->zstd ? SVDAG_CODEC_ZSTD : 0);
                    svdag_store64(e + SVDAG_CHUNK_CHECKSUM, svdag_xxh64(stored, stored_size));
                }
            }
        }
        if (!r && (section->failed || chunk_index->failed)) r = SVDAG_ERR_OUT_OF_MEMORY;
    }
    for (uint64_t c = 0; c < chunk_count; c++) {
        codec_buffer_free(&chunks[c].payload);
        svdag_free(a, chunks[c].zstd, chunks[c].zstd_capacity);
    }
    svdag_free(a, chunks, (chunk_count ? chunk_count : 1) * sizeof *chunks);
    return r;
}

/* ---- reports (svdag_color_encode_options.report) ---------------------- */

static uint32_t report_stride(const svdag_color_encode_options *o) {
    uint32_t size;
    memcpy(&size, o->report, sizeof size);
    return size;
}

bool svdag_color_reports_valid(const svdag_color_encode_options *o) {
    if (!o->report || !o->report_count) return true;
    uint32_t stride = report_stride(o);
    if (stride < SVDAG_V1_SIZE(svdag_color_report)) return false;
    const uint8_t *base = (const uint8_t *)o->report;
    for (uint32_t s = 1; s < o->report_count; s++) {
        uint32_t size;
        memcpy(&size, base + (size_t)s * stride, sizeof size);
        if (size != stride) return false;
    }
    return true;
}

svdag_color_report *svdag_color_report_slot(const svdag_color_encode_options *o, uint32_t stream) {
    if (!o->report || stream >= o->report_count) return NULL;
    return (svdag_color_report *)(void *)((uint8_t *)o->report + (size_t)stream * report_stride(o));
}

void svdag_color_reports_clear(const svdag_color_encode_options *o) {
    for (uint32_t s = 0; o->report && s < o->report_count; s++) {
        svdag_color_report empty = {0};
        empty.struct_size = sizeof empty;
        svdag_struct_out(svdag_color_report_slot(o, s), &empty, sizeof empty);
    }
}

/* The report of a stream that was encoded, into the caller's slot. */
static void fill_report(svdag_color_report *slot, const codec_vtable *codec,
                        const codec_encode_params *p, uint64_t count, const codec_buffer *section,
                        const codec_buffer *chunk_index, const stream_error *err) {
    svdag_color_report rep = {0};
    rep.struct_size = sizeof rep;
    rep.encoded = 1;
    rep.codec = codec->id;
    rep.element_count = count;
    rep.stored_bytes = section->size + chunk_index->size;
    rep.raw_bytes = SVDAG_RAW_HEADER_SIZE + count * p->channel_count;
    rep.bound = p->max_error;
    rep.max_error = sqrt((double)err->max2) / 255.0;
    rep.rms_error = count ? sqrt(err->sum2 / (double)count) / 255.0 : 0.0;
    rep.over_bound = err->over_bound;
    svdag_struct_out(slot, &rep, sizeof rep);
}

svdag_result svdag_color_encode_stream(const svdag_allocator *allocator,
                                       const svdag_color_encode_options *o,
                                       uint32_t default_threads, uint32_t channel_count,
                                       uint32_t semantic, const uint8_t *elements, uint64_t count,
                                       codec_buffer *section, codec_buffer *chunk_index,
                                       uint32_t *out_type, svdag_color_report *out_report) {
    const codec_vtable *codec = codec_for_id(o->codec);
    if (!codec)
        return o->codec == SVDAG_COLOR_NATIVE ? SVDAG_ERR_UNSUPPORTED_CODEC
                                              : SVDAG_ERR_INVALID_ARGUMENT;
    if (channel_count < codec->min_channels || channel_count > codec->max_channels ||
        (unsigned)o->metric > SVDAG_METRIC_RMS_RGB || !(o->max_error >= 0) ||
        !(o->target_bits_per_element >= 0))
        return SVDAG_ERR_INVALID_ARGUMENT;
    *out_type = codec->section_type;
    section->allocator = chunk_index->allocator = allocator;
    codec_encode_params p = {
        allocator,    channel_count,      o->metric,
        o->max_error, o->bits_per_weight, o->thread_count ? o->thread_count : default_threads};
    if (p.thread_count < 1) p.thread_count = 1;
    if (p.thread_count > SVDAG_MAX_THREADS) p.thread_count = SVDAG_MAX_THREADS;
    stream_error err = {0, 0, 0.0};
    svdag_result r;
    if (!(o->target_bits_per_element > 0) || count == 0) {
        r = encode_once(codec, &p, o, semantic, elements, count, section, chunk_index, &err);
    } else {
        /* Target rate: the smallest bound (the best quality) whose stream
         * fits, by bisection on the bound (the rate falls as the bound
         * grows). The rate counts the stream section and its chunk index. */
        double lo = 0, hi = sqrt((double)channel_count);
        double target_bits = o->target_bits_per_element * (double)count;
        for (int it = 0; it < 14; it++) {
            double mid = 0.5 * (lo + hi);
            codec_buffer s = {allocator, NULL, 0, 0, false}, c = {allocator, NULL, 0, 0, false};
            stream_error scratch = {0, 0, 0.0};
            p.max_error = mid;
            r = encode_once(codec, &p, o, semantic, elements, count, &s, &c, &scratch);
            double bits = 8.0 * (double)(s.size + c.size);
            codec_buffer_free(&s);
            codec_buffer_free(&c);
            if (r) return r;
            if (bits <= target_bits)
                hi = mid;
            else
                lo = mid;
        }
        p.max_error = hi;
        r = encode_once(codec, &p, o, semantic, elements, count, section, chunk_index, &err);
    }
    if (!r && out_report) fill_report(out_report, codec, &p, count, section, chunk_index, &err);
    return r;
}
