/* Metadata key/value section (spec 5). */
#include "reader_internal.h"

/* Strict UTF-8: no overlong forms, no surrogates, nothing above U+10FFFF.
 * The builder checks its input with the same function. */
bool svdag_utf8_valid(const uint8_t *s, size_t n) {
    size_t i = 0;
    while (i < n) {
        uint8_t c = s[i];
        size_t len;
        uint32_t cp;
        if (c < 0x80) {
            i++;
            continue;
        } else if ((c & 0xE0) == 0xC0) {
            len = 2;
            cp = c & 0x1F;
        } else if ((c & 0xF0) == 0xE0) {
            len = 3;
            cp = c & 0x0F;
        } else if ((c & 0xF8) == 0xF0) {
            len = 4;
            cp = c & 0x07;
        } else {
            return false;
        }
        if (len > n - i) return false;
        for (size_t k = 1; k < len; k++) {
            if ((s[i + k] & 0xC0) != 0x80) return false;
            cp = cp << 6 | (s[i + k] & 0x3F);
        }
        if ((len == 2 && cp < 0x80) || (len == 3 && cp < 0x800) || (len == 4 && cp < 0x10000) ||
            cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF))
            return false;
        i += len;
    }
    return true;
}

static int key_compare(const uint8_t *a, size_t an, const uint8_t *b, size_t bn) {
    int c = memcmp(a, b, an < bn ? an : bn);
    if (c) return c;
    return an < bn ? -1 : an > bn;
}

/* Values are kept as they are: [META-007] an unknown key, or a known key
 * whose value does not parse, is the application's business, not a reason
 * to reject the file. */
svdag_result svdag_parse_metadata(svdag_reader *r, const reader_section *s, svdag_error *e) {
    const uint8_t *d = s->data;
    uint64_t len = s->info.decoded_length;
    uint64_t base = s->info.offset;
    if (len < SVDAG_META_HEADER_SIZE)
        return svdag_fail(e, SVDAG_ERR_METADATA, "META-001", base, "metadata section too short");
    uint32_t count = svdag_load32(d);
    if (svdag_load32(d + 4) != 0)
        return svdag_fail(e, SVDAG_ERR_METADATA, "META-006", base + 4,
                          "metadata reserved field is not zero");
    if (count > r->limits.max_metadata_entries)
        return svdag_fail(e, SVDAG_ERR_LIMIT_EXCEEDED, "LIM-001", base,
                          "%u metadata entries exceed the limit %u", count,
                          r->limits.max_metadata_entries);
    /* Each entry takes at least 9 bytes, so the count is bounded by the
     * section before anything is allocated [LIM-001]. */
    if (count > (len - SVDAG_META_HEADER_SIZE) / 9)
        return svdag_fail(e, SVDAG_ERR_METADATA, "META-001", base,
                          "%u metadata entries cannot fit in %llu bytes", count,
                          (unsigned long long)len);
    reader_meta *m = svdag_calloc(&r->allocator, count ? count : 1, sizeof *m);
    if (!m) return SVDAG_ERR_OUT_OF_MEMORY;
    r->meta = m;
    r->meta_count = count;
    uint64_t pos = SVDAG_META_HEADER_SIZE;
    for (uint32_t i = 0; i < count; i++) {
        if (len - pos < 8)
            return svdag_fail(e, SVDAG_ERR_METADATA, "META-001", base + pos,
                              "metadata entry %u truncated", i);
        uint32_t kl = svdag_load32(d + pos), vl = svdag_load32(d + pos + 4);
        if (kl == 0 || kl > SVDAG_META_MAX_KEY || vl > SVDAG_META_MAX_VALUE)
            return svdag_fail(e, SVDAG_ERR_METADATA, "META-002", base + pos,
                              "metadata entry %u: key length %u / value length %u invalid", i, kl,
                              vl);
        if ((uint64_t)kl + vl > len - pos - 8)
            return svdag_fail(e, SVDAG_ERR_METADATA, "META-001", base + pos,
                              "metadata entry %u runs past the section", i);
        const uint8_t *key = d + pos + 8, *value = key + kl;
        if (memchr(key, 0, kl) || !svdag_utf8_valid(key, kl) || !svdag_utf8_valid(value, vl))
            return svdag_fail(e, SVDAG_ERR_METADATA, "META-002", base + pos + 8,
                              "metadata entry %u is not valid UTF-8 (or its key holds NUL)", i);
        if (i > 0 && key_compare((const uint8_t *)m[i - 1].key, m[i - 1].key_length, key, kl) >= 0)
            return svdag_fail(e, SVDAG_ERR_METADATA, "META-003", base + pos + 8,
                              "metadata keys not in strictly increasing order at entry %u", i);
        m[i].key = (const char *)key;
        m[i].key_length = kl;
        m[i].value = (const char *)value;
        m[i].value_length = vl;
        pos += 8 + (uint64_t)kl + vl;
    }
    if (pos != len)
        return svdag_fail(e, SVDAG_ERR_METADATA, "META-001", base + pos,
                          "%llu bytes after the last metadata entry",
                          (unsigned long long)(len - pos));
    return SVDAG_OK;
}

svdag_result svdag_reader_metadata_count(const svdag_reader *r, uint32_t *out_count) {
    if (!r || !out_count) return SVDAG_ERR_INVALID_ARGUMENT;
    svdag_result res = svdag_metadata_ensure(r, NULL);
    if (res) return res;
    *out_count = r->meta_count;
    return SVDAG_OK;
}

svdag_result svdag_reader_metadata_entry(const svdag_reader *r, uint32_t index,
                                         const char **out_key, size_t *out_key_length,
                                         const char **out_value, size_t *out_value_length) {
    if (!r) return SVDAG_ERR_INVALID_ARGUMENT;
    svdag_result res = svdag_metadata_ensure(r, NULL);
    if (res) return res;
    if (index >= r->meta_count) return SVDAG_ERR_NOT_FOUND;
    if (out_key) *out_key = r->meta[index].key;
    if (out_key_length) *out_key_length = r->meta[index].key_length;
    if (out_value) *out_value = r->meta[index].value;
    if (out_value_length) *out_value_length = r->meta[index].value_length;
    return SVDAG_OK;
}

svdag_result svdag_reader_metadata_get(const svdag_reader *r, const char *key,
                                       const char **out_value, size_t *out_length) {
    if (!r || !key) return SVDAG_ERR_INVALID_ARGUMENT;
    svdag_result res = svdag_metadata_ensure(r, NULL);
    if (res) return res;
    size_t kl = strlen(key);
    uint32_t lo = 0, hi = r->meta_count;
    while (lo < hi) {
        uint32_t mid = lo + (hi - lo) / 2;
        int c = key_compare((const uint8_t *)r->meta[mid].key, r->meta[mid].key_length,
                            (const uint8_t *)key, kl);
        if (c == 0) {
            if (out_value) *out_value = r->meta[mid].value;
            if (out_length) *out_length = r->meta[mid].value_length;
            return SVDAG_OK;
        }
        if (c < 0)
            lo = mid + 1;
        else
            hi = mid;
    }
    return SVDAG_ERR_NOT_FOUND;
}
