/* Raw attribute streams (spec 9). */
#include "reader_internal.h"

static uint32_t channel_bytes(uint32_t type) {
    return type == SVDAG_CHANNEL_U8    ? 1
           : type == SVDAG_CHANNEL_U16 ? 2
           : type == SVDAG_CHANNEL_F32 ? 4
                                       : 0;
}

svdag_result svdag_check_raw_stream(svdag_reader *r, const reader_section *s, svdag_error *e) {
    const uint8_t *d = s->data;
    uint64_t len = s->info.decoded_length;
    if (len < SVDAG_RAW_HEADER_SIZE)
        return svdag_fail(e, SVDAG_ERR_MALFORMED, "RAW-001", s->info.offset,
                          "attribute stream shorter than its header");
    uint32_t channels = svdag_load32(d), type = svdag_load32(d + 4);
    uint32_t semantic = svdag_load32(d + 8);
    uint64_t count = svdag_load64(d + 16);
    uint32_t cb = channel_bytes(type);
    if (channels < 1 || channels > SVDAG_RAW_MAX_CHANNELS || !cb || svdag_load32(d + 12) ||
        svdag_load64(d + 24))
        return svdag_fail(e, SVDAG_ERR_MALFORMED, "RAW-001", s->info.offset,
                          "attribute stream header invalid (%u channels of type %u)", channels,
                          type);
    uint64_t element = (uint64_t)channels * cb;
    if (count > (len - SVDAG_RAW_HEADER_SIZE) / element ||
        count * element != len - SVDAG_RAW_HEADER_SIZE)
        return svdag_fail(e, SVDAG_ERR_MALFORMED, "RAW-001", s->info.offset,
                          "attribute stream of %llu elements does not fill %llu bytes",
                          (unsigned long long)count, (unsigned long long)len);
    if (count != r->attribute_count)
        return svdag_fail(e, SVDAG_ERR_MALFORMED, "RAW-002", s->info.offset,
                          "attribute stream has %llu elements for %llu attributes",
                          (unsigned long long)count, (unsigned long long)r->attribute_count);
    svdag_result res = svdag_streams_alloc(r);
    if (res) return res;
    svdag_attribute_stream_info *si = &r->streams[s->info.param].info;
    si->stream = s->info.param;
    si->channel_count = channels;
    si->channel_type = (svdag_channel_type)type;
    /* [RAW-005] unknown semantics from later minor versions read as generic. */
    si->semantic =
        semantic <= SVDAG_SEMANTIC_SCALAR ? (svdag_semantic)semantic : SVDAG_SEMANTIC_GENERIC;
    si->element_count = count;
    si->element_size = (uint32_t)element;
    si->data = d + SVDAG_RAW_HEADER_SIZE;
    si->color_codec = SVDAG_COLOR_RAW;
    si->stored_bytes = s->info.stored_length;
    si->decodable = 1;
    return SVDAG_OK;
}
