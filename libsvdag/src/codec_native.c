/* The native colour codec (spec 9.6): payload validation and the decoders,
 * and the codec's entry in the framework's table (color_codec.h).
 *
 * A payload is a 32-byte header, a page table (one 16-byte entry per
 * 2^page_shift colours, pointing at the block that holds the page's first
 * colour), one descriptor per block (bpw and length, 1 to 3 bytes), and an
 * LSB-first bit stream with, per block, its endpoint codes and then its
 * weights. open checks every field once, so the decoders follow the
 * descriptors without any further check. */
#include "codec_native.h"
#include "color_codec.h"

/* A decoder-side refinement of the page table (not part of the format):
 * one entry per 2^fine_shift colours, built at open, so that a lookup
 * walks about 4 descriptors instead of about 16. */
typedef struct fine_entry {
    uint64_t bit;
    uint32_t descriptor;
    uint32_t back; /* colours from the block's start to the entry's */
} fine_entry;

typedef struct native_state {
    const uint8_t *pages, *descriptors, *bits;
    uint64_t count, block_count, descriptor_bytes, bit_count, page_count;
    uint32_t page_shift, fine_shift;
    fine_entry *fine;
    uint64_t fine_count;
    uint8_t endpoint_bits[3];
    /* Per descriptor bpw field (0..7; 6 never passes open): bits of the
     * endpoint record, and bits per colour after it. */
    uint32_t record_bits[NATIVE_KINDS], colour_bits[NATIVE_KINDS];
    uint64_t blocks_by_bpw[NATIVE_KINDS];
    uint64_t weight_bits, literal_colours;
} native_state;

/* Reads n <= 8 bits at bit p (bit p is bit p % 8 of byte p / 8). The
 * payload's 8 bytes of slack ([NAT-005], checked zero by [NAT-011]) keep
 * the 4-byte load inside it. */
static inline uint32_t read_bits(const uint8_t *bits, uint64_t p, uint32_t n) {
    uint32_t v = svdag_load32(bits + (p >> 3)) >> (p & 7);
    return v & ((1u << n) - 1u);
}

typedef struct descriptor {
    uint32_t bpw, length, size;
} descriptor;

static inline descriptor read_descriptor(const uint8_t *d) {
    uint32_t code = d[0] >> 3;
    descriptor r = {d[0] & 7u, code + 1, 1};
    if (code == 30) {
        r.length = NATIVE_MEDIUM_BASE + d[1];
        r.size = 2;
    } else if (code == 31) {
        r.length = NATIVE_LONG_BASE + svdag_load16(d + 1);
        r.size = 3;
    }
    return r;
}

/* A position in the block sequence. */
typedef struct block_pos {
    uint64_t start;      /* first colour of the block */
    uint64_t bit;        /* its record in the bit stream */
    uint64_t descriptor; /* its descriptor's byte offset */
    descriptor d;
} block_pos;

static inline void next_block(const native_state *s, block_pos *b) {
    b->start += b->d.length;
    b->bit += s->record_bits[b->d.bpw] + (uint64_t)b->d.length * s->colour_bits[b->d.bpw];
    b->descriptor += b->d.size;
    b->d = read_descriptor(s->descriptors + b->descriptor);
}

/* The block holding colour i: O(1) from the fine page table, then a
 * short walk. */
static inline void find_block(const native_state *s, uint64_t i, block_pos *b) {
    uint64_t k = i >> s->fine_shift;
    const fine_entry *e = &s->fine[k];
    b->bit = e->bit;
    b->descriptor = e->descriptor;
    b->start = (k << s->fine_shift) - e->back;
    b->d = read_descriptor(s->descriptors + b->descriptor);
    while (i >= b->start + b->d.length) next_block(s, b);
}

/* [NAT-023] colour i of a literal block: its stored R, G, B. */
static inline void decode_literal(const native_state *s, uint64_t p, uint8_t *out) {
    for (int k = 0; k < 3; k++) out[k] = (uint8_t)read_bits(s->bits, p + 8 * (uint64_t)k, 8);
}

static inline void decode_in_block(const native_state *s, const block_pos *b, uint64_t i,
                                   uint8_t *out) {
    const uint8_t *eb = s->endpoint_bits;
    uint64_t p = b->bit;
    if (b->d.bpw == NATIVE_LITERAL) {
        decode_literal(s, p + (i - b->start) * NATIVE_LITERAL_BITS, out);
        return;
    }
    uint8_t e0[3], e1[3];
    for (int k = 0; k < 3; k++) {
        e0[k] = native_expand(read_bits(s->bits, p, eb[k]), eb[k]);
        p += eb[k];
    }
    if (b->d.bpw == 0) {
        memcpy(out, e0, 3);
        return;
    }
    for (int k = 0; k < 3; k++) {
        e1[k] = native_expand(read_bits(s->bits, p, eb[k]), eb[k]);
        p += eb[k];
    }
    uint32_t w = read_bits(s->bits, p + (i - b->start) * b->d.bpw, b->d.bpw);
    native_interpolate(e0, e1, b->d.bpw, w, out);
}

static void native_decode_one(const void *state, uint64_t index, uint8_t *out) {
    const native_state *s = state;
    block_pos b;
    find_block(s, index, &b);
    decode_in_block(s, &b, index, out);
}

/* Sorted lookups: the cursor's block, then the following blocks while the
 * index stays on the fine page where the cursor's block ends or the next
 * one, else the fine page table. The cursor keeps (bit offset + 1) in block and (start << 32 |
 * descriptor offset) in aux when both fit, else it is left unset. */
static void native_decode_sorted(const void *state, const uint64_t *indices, size_t count,
                                 uint8_t *out, codec_cursor *cursor) {
    const native_state *s = state;
    if (count == 0) return;
    block_pos b;
    bool have = false;
    if (cursor->block && (cursor->aux >> 32) < s->count) {
        b.bit = cursor->block - 1;
        b.descriptor = cursor->aux & 0xFFFFFFFFu;
        b.start = cursor->aux >> 32;
        /* A cursor from another batch of the same chunk; trust only what
         * can be checked cheaply (the framework never forges one). */
        if (b.descriptor < s->descriptor_bytes && b.bit < s->bit_count) {
            b.d = read_descriptor(s->descriptors + b.descriptor);
            have = b.start + b.d.length <= s->count;
        }
    }
    for (size_t q = 0; q < count; q++) {
        uint64_t i = indices[q];
        if (have && i >= b.start) {
            uint64_t end = b.start + b.d.length;
            if (i >= end && ((i >> s->fine_shift) <= ((end - 1) >> s->fine_shift) + 1)) {
                while (i >= b.start + b.d.length) next_block(s, &b);
            } else if (i >= end) {
                find_block(s, i, &b);
            }
        } else {
            find_block(s, i, &b);
            have = true;
        }
        decode_in_block(s, &b, i, out + 3 * q);
    }
    if (b.start <= 0xFFFFFFFFu && b.descriptor <= 0xFFFFFFFFu) {
        cursor->block = b.bit + 1;
        cursor->aux = b.start << 32 | b.descriptor;
    } else {
        cursor->block = 0;
        cursor->aux = 0;
    }
}

static void native_decode_range(const void *state, uint64_t first, uint64_t count, uint8_t *out) {
    const native_state *s = state;
    if (count == 0) return;
    block_pos b;
    find_block(s, first, &b);
    const uint8_t *eb = s->endpoint_bits;
    uint64_t i = first, last = first + count;
    for (;;) {
        uint64_t p = b.bit;
        uint64_t end = b.start + b.d.length < last ? b.start + b.d.length : last;
        if (b.d.bpw == NATIVE_LITERAL) {
            for (uint64_t q = p + (i - b.start) * NATIVE_LITERAL_BITS; i < end;
                 i++, out += 3, q += NATIVE_LITERAL_BITS)
                decode_literal(s, q, out);
            if (i >= last) break;
            next_block(s, &b);
            continue;
        }
        uint8_t e0[3], e1[3];
        for (int k = 0; k < 3; k++) {
            e0[k] = native_expand(read_bits(s->bits, p, eb[k]), eb[k]);
            p += eb[k];
        }
        if (b.d.bpw == 0) {
            for (; i < end; i++, out += 3) memcpy(out, e0, 3);
        } else {
            for (int k = 0; k < 3; k++) {
                e1[k] = native_expand(read_bits(s->bits, p, eb[k]), eb[k]);
                p += eb[k];
            }
            uint8_t palette[1u << NATIVE_MAX_BPW][3];
            uint32_t bpw = b.d.bpw;
            for (uint32_t w = 0; w < (1u << bpw); w++)
                native_interpolate(e0, e1, bpw, w, palette[w]);
            uint64_t wp = p + (i - b.start) * bpw;
            for (; i < end; i++, out += 3, wp += bpw)
                memcpy(out, palette[read_bits(s->bits, wp, bpw)], 3);
        }
        if (i >= last) break;
        next_block(s, &b);
    }
}

static svdag_result fail_at(svdag_error *e, const codec_open_params *p, uint64_t at,
                            const char *rule, const char *message) {
    uint64_t off = p->file_offset == UINT64_MAX ? UINT64_MAX : p->file_offset + at;
    return svdag_fail(e, SVDAG_ERR_MALFORMED, rule, off, "native colour payload: %s", message);
}

static bool all_zero(const uint8_t *p, uint64_t n) {
    for (uint64_t i = 0; i < n; i++)
        if (p[i]) return false;
    return true;
}

static svdag_result walk_blocks(const codec_open_params *params, native_state *stp,
                                uint64_t pages_at, uint64_t desc_at, svdag_error *e);

static svdag_result native_open(const codec_open_params *params, const uint8_t *payload,
                                uint64_t size, void **out_state, svdag_error *e) {
    *out_state = NULL;
    if (params->channel_count != 3)
        return fail_at(e, params, 0, "NAT-001", "only 3 channels are defined");
    if (size < NATIVE_HEADER_SIZE)
        return fail_at(e, params, 0, "NAT-005", "shorter than its header");
    native_state st;
    memset(&st, 0, sizeof st);
    st.count = params->element_count;
    for (int k = 0; k < 3; k++) {
        st.endpoint_bits[k] = payload[k];
        /* [NAT-002] endpoint precision 4..8 bits per channel. */
        if (payload[k] < NATIVE_MIN_ENDPOINT_BITS || payload[k] > NATIVE_MAX_ENDPOINT_BITS)
            return fail_at(e, params, (uint64_t)k, "NAT-002", "endpoint bits outside 4..8");
    }
    st.page_shift = payload[3];
    /* [NAT-003] page size 2^6..2^24 colours. */
    if (st.page_shift < NATIVE_MIN_PAGE_SHIFT || st.page_shift > NATIVE_MAX_PAGE_SHIFT)
        return fail_at(e, params, 3, "NAT-003", "page_shift outside 6..24");
    /* [NAT-004] reserved bytes are zero. */
    if (!all_zero(payload + 4, 4))
        return fail_at(e, params, 4, "NAT-004", "reserved bytes not zero");
    st.block_count = svdag_load64(payload + 8);
    st.descriptor_bytes = svdag_load64(payload + 16);
    st.bit_count = svdag_load64(payload + 24);
    st.page_count = st.count ? ((st.count - 1) >> st.page_shift) + 1 : 0;
    for (uint32_t b = 0; b < NATIVE_KINDS; b++) {
        st.record_bits[b] = native_endpoint_record_bits(st.endpoint_bits, b);
        st.colour_bits[b] = native_colour_bits(b);
    }

    /* [NAT-005] the payload is exactly header, pages, descriptors (padded
     * to 8), bits (padded to 8) and 8 bytes of slack. Each term is checked
     * against the size before it is added, so nothing overflows. */
    uint64_t room = size - NATIVE_HEADER_SIZE;
    if (st.page_count > room / NATIVE_PAGE_ENTRY_SIZE)
        return fail_at(e, params, 0, "NAT-005", "page table past the payload");
    room -= st.page_count * NATIVE_PAGE_ENTRY_SIZE;
    /* [NAT-008] descriptor offsets are u32. */
    if (st.descriptor_bytes > UINT32_MAX)
        return fail_at(e, params, 16, "NAT-008", "descriptor_bytes above 2^32 - 1");
    if (st.descriptor_bytes > room)
        return fail_at(e, params, 16, "NAT-005", "descriptors past the payload");
    uint64_t desc_padded = (st.descriptor_bytes + 7) & ~(uint64_t)7;
    if (desc_padded > room)
        return fail_at(e, params, 16, "NAT-005", "descriptors past the payload");
    room -= desc_padded;
    uint64_t bit_bytes = st.bit_count / 8 + (st.bit_count % 8 != 0);
    uint64_t bits_padded = (bit_bytes + 7) & ~(uint64_t)7;
    if (st.bit_count > UINT64_MAX - 7 || bits_padded > room || room - bits_padded != 8)
        return fail_at(e, params, 24, "NAT-005", "payload size does not match its header");
    uint64_t pages_at = NATIVE_HEADER_SIZE;
    uint64_t desc_at = pages_at + st.page_count * NATIVE_PAGE_ENTRY_SIZE;
    uint64_t bits_at = desc_at + desc_padded;
    st.pages = payload + pages_at;
    st.descriptors = payload + desc_at;
    st.bits = payload + bits_at;
    /* [NAT-011] padding, unused bits of the last byte and slack are zero. */
    if (!all_zero(st.descriptors + st.descriptor_bytes, desc_padded - st.descriptor_bytes))
        return fail_at(e, params, desc_at + st.descriptor_bytes, "NAT-011", "non-zero padding");
    if ((st.bit_count & 7) && (st.bits[bit_bytes - 1] >> (st.bit_count & 7)))
        return fail_at(e, params, bits_at + bit_bytes - 1, "NAT-011", "non-zero unused bits");
    if (!all_zero(st.bits + bit_bytes, bits_padded - bit_bytes + 8))
        return fail_at(e, params, bits_at + bit_bytes, "NAT-011", "non-zero padding");
    if (st.block_count > st.descriptor_bytes || st.block_count > st.count)
        return fail_at(e, params, 8, "NAT-009", "more blocks than descriptors or colours");

    /* The fine table: 8 entries a page (16 bytes each, so at most 8 times
     * the page table's size: [LIM-002] a constant times the payload). */
    st.fine_shift = st.page_shift - 3;
    st.fine_count = st.count ? ((st.count - 1) >> st.fine_shift) + 1 : 0;
    st.fine = svdag_alloc(params->allocator,
                          (size_t)(st.fine_count ? st.fine_count : 1) * sizeof *st.fine);
    if (!st.fine) return svdag_fail(e, SVDAG_ERR_OUT_OF_MEMORY, NULL, UINT64_MAX, "out of memory");
    svdag_result res = walk_blocks(params, &st, pages_at, desc_at, e);
    if (res) {
        svdag_free(params->allocator, st.fine,
                   (size_t)(st.fine_count ? st.fine_count : 1) * sizeof *st.fine);
        return res;
    }
    native_state *s = svdag_alloc(params->allocator, sizeof *s);
    if (!s) {
        svdag_free(params->allocator, st.fine,
                   (size_t)(st.fine_count ? st.fine_count : 1) * sizeof *st.fine);
        return svdag_fail(e, SVDAG_ERR_OUT_OF_MEMORY, NULL, UINT64_MAX, "out of memory");
    }
    *s = st;
    *out_state = s;
    return SVDAG_OK;
}

/* Walks every descriptor once: lengths, bpw, bit usage, page entries; fills
 * the fine table. */
static svdag_result walk_blocks(const codec_open_params *params, native_state *stp,
                                uint64_t pages_at, uint64_t desc_at, svdag_error *e) {
    native_state st = *stp;
    uint64_t position = 0, bit = 0, d = 0, next_page = 0, next_fine = 0;
    for (uint64_t k = 0; k < st.block_count; k++) {
        if (d >= st.descriptor_bytes)
            return fail_at(e, params, 8, "NAT-009", "fewer descriptors than blocks");
        uint32_t code = st.descriptors[d] >> 3;
        uint32_t need = code == 31 ? 3 : (code == 30 ? 2 : 1);
        /* [NAT-006] a descriptor lies inside the descriptor bytes. */
        if (need > st.descriptor_bytes - d)
            return fail_at(e, params, desc_at + d, "NAT-006",
                           "descriptor past the descriptor bytes");
        descriptor ds = read_descriptor(st.descriptors + d);
        /* [NAT-007] bpw 0..5, or 7 for a literal block [NAT-012]. */
        if (ds.bpw > NATIVE_MAX_BPW && ds.bpw != NATIVE_LITERAL)
            return fail_at(e, params, desc_at + d, "NAT-007",
                           "bits per weight field 6 (0..5, or 7 for a literal block)");
        /* [NAT-009] the blocks cover exactly the chunk's colours. */
        if (ds.length > st.count - position)
            return fail_at(e, params, desc_at + d, "NAT-009", "blocks past the colour count");
        uint64_t used = st.record_bits[ds.bpw] + (uint64_t)ds.length * st.colour_bits[ds.bpw];
        if (used > st.bit_count - bit)
            return fail_at(e, params, desc_at + d, "NAT-009", "block records past bit_count");
        while (next_page < st.page_count && (next_page << st.page_shift) < position + ds.length) {
            const uint8_t *pe = st.pages + next_page * NATIVE_PAGE_ENTRY_SIZE;
            /* [NAT-010] a page entry names the block that holds the
             * page's first colour. */
            if (svdag_load64(pe) != bit || svdag_load32(pe + 8) != d ||
                svdag_load32(pe + 12) != (next_page << st.page_shift) - position)
                return fail_at(e, params, pages_at + next_page * NATIVE_PAGE_ENTRY_SIZE, "NAT-010",
                               "page entry does not match the blocks");
            next_page++;
        }
        while (next_fine < st.fine_count && (next_fine << st.fine_shift) < position + ds.length) {
            st.fine[next_fine].bit = bit;
            st.fine[next_fine].descriptor = (uint32_t)d;
            st.fine[next_fine].back = (uint32_t)((next_fine << st.fine_shift) - position);
            next_fine++;
        }
        st.blocks_by_bpw[ds.bpw]++;
        if (ds.bpw == NATIVE_LITERAL)
            st.literal_colours += ds.length;
        else
            st.weight_bits += (uint64_t)ds.length * ds.bpw;
        position += ds.length;
        bit += used;
        d += ds.size;
    }
    if (position != st.count || d != st.descriptor_bytes || bit != st.bit_count)
        return fail_at(e, params, 8, "NAT-009",
                       "blocks, descriptor bytes or bit count disagree with the header");
    *stp = st;
    return SVDAG_OK;
}

static void native_close(const svdag_allocator *allocator, void *state) {
    if (!state) return;
    native_state *s = state;
    svdag_free(allocator, s->fine, (size_t)(s->fine_count ? s->fine_count : 1) * sizeof *s->fine);
    svdag_free(allocator, state, sizeof(native_state));
}

static void native_stats(const void *state, codec_stats *out) {
    const native_state *s = state;
    memset(out, 0, sizeof *out);
    out->block_count = s->block_count;
    for (uint32_t b = 0; b <= NATIVE_MAX_BPW; b++) out->blocks_by_bpw[b] = s->blocks_by_bpw[b];
    out->weight_bits = s->weight_bits;
    out->literal_blocks = s->blocks_by_bpw[NATIVE_LITERAL];
    out->literal_bits = s->literal_colours * NATIVE_LITERAL_BITS;
    uint64_t total =
        8 * (NATIVE_HEADER_SIZE + s->page_count * NATIVE_PAGE_ENTRY_SIZE + s->descriptor_bytes) +
        s->bit_count;
    out->header_bits = total - s->weight_bits - out->literal_bits;
}

const codec_vtable svdag_codec_native = {
    SVDAG_COLOR_NATIVE,
    SVDAG_SECTION_COLOR_NATIVE,
    "native",
    3,
    3,
    native_encode_payload,
    native_open,
    native_decode_one,
    native_decode_sorted,
    native_decode_range,
    native_close,
    native_stats,
};
