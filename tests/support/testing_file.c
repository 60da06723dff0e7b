#include "testing_file.h"

#include <math.h>

/* xxh64 through a file the library wrote is not available here; the test
 * assembles files itself, so it needs its own. XXH64, seed 0. */
static uint64_t rotl(uint64_t x, int r) { return (x << r) | (x >> (64 - r)); }
static uint64_t rd64(const uint8_t *p) {
    uint64_t v = 0;
    for (int i = 7; i >= 0; i--) v = v << 8 | p[i];
    return v;
}
static uint32_t rd32(const uint8_t *p) {
    return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
}
#define P1 0x9E3779B185EBCA87ull
#define P2 0xC2B2AE3D27D4EB4Full
#define P3 0x165667B19E3779F9ull
#define P4 0x85EBCA77C2B2AE63ull
#define P5 0x27D4EB2F165667C5ull
static uint64_t round64(uint64_t acc, uint64_t in) { return rotl(acc + in * P2, 31) * P1; }
static uint64_t merge64(uint64_t acc, uint64_t v) { return (acc ^ round64(0, v)) * P1 + P4; }
static uint64_t xxh64(const uint8_t *p, size_t n) {
    const uint8_t *end = p + n;
    uint64_t h;
    if (n >= 32) {
        uint64_t v1 = P1 + P2, v2 = P2, v3 = 0, v4 = 0 - P1;
        while (p + 32 <= end) {
            v1 = round64(v1, rd64(p));
            v2 = round64(v2, rd64(p + 8));
            v3 = round64(v3, rd64(p + 16));
            v4 = round64(v4, rd64(p + 24));
            p += 32;
        }
        h = rotl(v1, 1) + rotl(v2, 7) + rotl(v3, 12) + rotl(v4, 18);
        h = merge64(merge64(merge64(merge64(h, v1), v2), v3), v4);
    } else {
        h = P5;
    }
    h += n;
    while (p + 8 <= end) {
        h ^= round64(0, rd64(p));
        h = rotl(h, 27) * P1 + P4;
        p += 8;
    }
    if (p + 4 <= end) {
        h ^= (uint64_t)rd32(p) * P1;
        h = rotl(h, 23) * P2 + P3;
        p += 4;
    }
    while (p < end) {
        h ^= (*p++) * P5;
        h = rotl(h, 11) * P1;
    }
    h ^= h >> 33;
    h *= P2;
    h ^= h >> 29;
    h *= P3;
    h ^= h >> 32;
    return h;
}

static void reserve(bytes *b, size_t n) {
    if (b->size + n <= b->capacity) return;
    size_t cap = b->capacity ? b->capacity : 64;
    while (cap < b->size + n) cap *= 2;
    b->data = realloc(b->data, cap);
    if (!b->data) abort();
    b->capacity = cap;
}
void bytes_u8(bytes *b, uint8_t v) {
    reserve(b, 1);
    b->data[b->size++] = v;
}
void bytes_u32(bytes *b, uint32_t v) {
    for (int i = 0; i < 4; i++) bytes_u8(b, (uint8_t)(v >> (8 * i)));
}
void bytes_u64(bytes *b, uint64_t v) {
    for (int i = 0; i < 8; i++) bytes_u8(b, (uint8_t)(v >> (8 * i)));
}
void bytes_raw(bytes *b, const void *p, size_t n) {
    if (!n) return;
    reserve(b, n);
    memcpy(b->data + b->size, p, n);
    b->size += n;
}
void bytes_pad8(bytes *b) {
    while (b->size & 7) bytes_u8(b, 0);
}
void bytes_free(bytes *b) {
    free(b->data);
    memset(b, 0, sizeof *b);
}

int test_file_parse(const uint8_t *file, size_t size, test_file *out) {
    memset(out, 0, sizeof *out);
    if (size < 64) return 0;
    uint32_t n = rd32(file + 32);
    if (n > 64) return 0;
    out->required_features = rd64(file + 40);
    for (uint32_t i = 0; i < n; i++) {
        const uint8_t *e = file + 64 + 48 * i;
        test_section *s = &out->s[i];
        s->type = rd32(e);
        s->flags = rd32(e + 4);
        uint64_t offset = rd64(e + 8), stored = rd64(e + 16);
        s->decoded_length = rd64(e + 24);
        s->codec = rd32(e + 32);
        s->param = rd32(e + 36);
        if (offset + stored > size) return 0;
        bytes_raw(&s->data, file + offset, (size_t)stored);
    }
    out->n = n;
    return 1;
}

uint8_t *test_file_assemble(const test_file *f, size_t *out_size) {
    size_t dir_end = 64 + 48 * f->n, pos = (dir_end + 63) & ~(size_t)63, total = dir_end;
    size_t offsets[64];
    for (size_t i = 0; i < f->n; i++) {
        offsets[i] = pos;
        total = pos + f->s[i].data.size;
        pos = (total + 63) & ~(size_t)63;
    }
    uint8_t *out = calloc(1, total);
    bytes h = {0};
    bytes_raw(&h, "\x89SVDAG\r\n\x1a\n", 10);
    bytes_u8(&h, 1);
    bytes_u8(&h, 0);
    bytes_u8(&h, 0);
    bytes_u8(&h, 0);
    bytes_u8(&h, 64);
    bytes_u8(&h, 0);
    bytes_u64(&h, total);
    bytes_u64(&h, 64);
    bytes_u32(&h, (uint32_t)f->n);
    bytes_u32(&h, 48);
    bytes_u64(&h, f->required_features);
    memcpy(out, h.data, h.size);
    bytes_free(&h);
    for (size_t i = 0; i < f->n; i++) {
        const test_section *s = &f->s[i];
        bytes e = {0};
        bytes_u32(&e, s->type);
        bytes_u32(&e, s->flags);
        bytes_u64(&e, offsets[i]);
        bytes_u64(&e, s->data.size);
        bytes_u64(&e, s->codec ? s->decoded_length : s->data.size);
        bytes_u32(&e, s->codec);
        bytes_u32(&e, s->param);
        bytes_u64(&e, xxh64(s->data.data, s->data.size));
        memcpy(out + 64 + 48 * i, e.data, 48);
        bytes_free(&e);
        if (s->data.size) memcpy(out + offsets[i], s->data.data, s->data.size);
    }
    uint64_t dc = xxh64(out + 64, 48 * f->n);
    for (int i = 0; i < 8; i++) out[48 + i] = (uint8_t)(dc >> (8 * i));
    uint64_t hc = xxh64(out, 56);
    for (int i = 0; i < 8; i++) out[56 + i] = (uint8_t)(hc >> (8 * i));
    *out_size = total;
    return out;
}

void test_file_free(test_file *f) {
    for (size_t i = 0; i < f->n; i++) bytes_free(&f->s[i].data);
    f->n = 0;
}

void test_file_drop_streams(test_file *f) {
    size_t k = 0;
    for (size_t i = 0; i < f->n; i++) {
        uint32_t t = f->s[i].type;
        if (t == 0x20 || t == 0x30 || t == 0x31 || t == 0x32 || t == 0x38) {
            bytes_free(&f->s[i].data);
            continue;
        }
        f->s[k++] = f->s[i];
    }
    f->n = k;
}

void test_file_add(test_file *f, uint32_t type, uint32_t param, bytes *data) {
    test_section *s = &f->s[f->n++];
    memset(s, 0, sizeof *s);
    s->type = type;
    s->param = param;
    s->data = *data;
    memset(data, 0, sizeof *data);
}

int test_geometry_file(uint64_t n, const uint8_t *rgb, svdag_attribute_mode mode, test_file *out) {
    uint32_t depth = 2;
    while (depth < 21 && (1ull << (3 * depth)) < n) depth++;
    uint32_t *xyz = malloc((n ? n : 1) * 12);
    uint8_t *colors = calloc(n ? n : 1, 3);
    for (uint64_t i = 0; i < n; i++)
        svdag_morton_decode(i, &xyz[3 * i], &xyz[3 * i + 1], &xyz[3 * i + 2]);
    if (rgb) memcpy(colors, rgb, n * 3);
    svdag_builder_options o = {.struct_size = sizeof o};
    o.depth = depth;
    o.attribute_mode = mode;
    o.attribute = (svdag_attribute_format){3, SVDAG_CHANNEL_U8, SVDAG_SEMANTIC_COLOR_SRGB};
    size_t size = 0;
    void *file = test_build_file(&o, xyz, colors, n, &size);
    int ok = file && test_file_parse(file, size, out);
    free(file);
    free(xyz);
    free(colors);
    return ok;
}

void test_coded_stream(bytes *out, uint32_t channels, uint32_t semantic, uint32_t chunk_count,
                       uint64_t element_count, const bytes *payload) {
    bytes_u32(out, channels);
    bytes_u32(out, 0); /* u8 */
    bytes_u32(out, semantic);
    bytes_u32(out, chunk_count);
    bytes_u64(out, element_count);
    bytes_u64(out, 0);
    if (payload) bytes_raw(out, payload->data, payload->size);
}

svdag_reader *test_open(const uint8_t *file, size_t size, svdag_error *out_error) {
    svdag_reader *r = NULL;
    if (svdag_reader_open_memory(file, size, NULL, &r, out_error) != SVDAG_OK) return NULL;
    /* The streams are decoded and checked on first use: validate uses them
     * all, so a broken one fails here as it would in a query. */
    if (svdag_reader_validate(r, out_error) != SVDAG_OK) {
        svdag_reader_close(r);
        return NULL;
    }
    return r;
}

uint32_t test_rgb565_error2(const uint8_t *c) {
    uint32_t r = (uint32_t)floor(c[0] * 31.0 / 255.0 + 0.5),
             g = (uint32_t)floor(c[1] * 63.0 / 255.0 + 0.5),
             b = (uint32_t)floor(c[2] * 31.0 / 255.0 + 0.5);
    uint8_t d[3] = {(uint8_t)(r << 3 | r >> 2), (uint8_t)(g << 2 | g >> 4),
                    (uint8_t)(b << 3 | b >> 2)};
    return test_error2(c, d);
}

void test_colors(uint8_t *rgb, size_t n, uint64_t seed) {
    size_t i = 0;
    while (i < n) {
        uint64_t kind = test_rand(&seed) % 4;
        size_t len = 1 + test_rand(&seed) % 200;
        uint8_t base[3], step[3];
        for (int c = 0; c < 3; c++) {
            base[c] = (uint8_t)test_rand(&seed);
            step[c] = (uint8_t)(test_rand(&seed) % 5);
        }
        for (size_t k = 0; k < len && i < n; k++, i++) {
            for (int c = 0; c < 3; c++) {
                int v;
                if (kind == 0)
                    v = base[c]; /* constant run */
                else if (kind == 1)
                    v = base[c] + (int)(k * step[c]) % 64; /* ramp */
                else if (kind == 2)
                    v = base[c] + (int)(test_rand(&seed) % 9) - 4; /* noisy */
                else
                    v = (int)(test_rand(&seed) & 255); /* noise */
                rgb[3 * i + c] = (uint8_t)(v < 0 ? 0 : v > 255 ? 255 : v);
            }
        }
    }
}

static void *fa_alloc(void *user, size_t size) {
    failing_allocator *f = user;
    if (f->allocations++ == f->fail_at) return NULL;
    void *p = malloc(size);
    if (p) f->live++;
    return p;
}
static void fa_free(void *user, void *p, size_t size) {
    failing_allocator *f = user;
    (void)size;
    if (p) f->live--;
    free(p);
}
svdag_allocator failing_allocator_make(failing_allocator *state) {
    svdag_allocator a = {fa_alloc, fa_free, state, NULL};
    return a;
}

test_color_errors test_measure_colors(const uint8_t *want, const uint8_t *got, uint64_t n,
                                      double limit2) {
    test_color_errors m = {0, 0, 0};
    for (uint64_t i = 0; i < n; i++) {
        uint32_t e2 = test_error2(want + 3 * i, got + 3 * i);
        m.sum2 += e2;
        if (e2 > m.worst2) m.worst2 = e2;
        m.over += e2 > limit2;
    }
    return m;
}
