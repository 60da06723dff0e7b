// texture.cpp - texture decode (stb_image), mip chain, trilinear sampling.
#include "texture.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>

#include <stb/stb_image.h>

namespace svdag_mesh_impl {

// Textures larger than this many texels are refused rather than allocated
// (a 16K x 16K RGBA texture is 1 GiB, 1.33 GiB with its mip chain).
static const uint64_t kMaxTexels = uint64_t(1) << 28;

uint64_t texture_bytes(uint64_t width, uint64_t height) {
    // The chain adds a third; rounded up level by level.
    uint64_t total = 0;
    for (;;) {
        total += width * height * 4;
        if (width <= 1 && height <= 1) return total;
        width = width > 1 ? width / 2 : 1;
        height = height > 1 ? height / 2 : 1;
    }
}

float srgb_to_linear(float c) {
    return c <= 0.04045f ? c / 12.92f : std::pow((c + 0.055f) / 1.055f, 2.4f);
}

float linear_to_srgb(float c) {
    return c <= 0.0031308f ? c * 12.92f : 1.055f * std::pow(c, 1.0f / 2.4f) - 0.055f;
}

const float *srgb_decode_table() {
    static const struct Table {
        float v[256];
        Table() {
            for (int i = 0; i < 256; i++) v[i] = srgb_to_linear(float(i) / 255.0f);
        }
    } table;
    return table.v;
}

static const float *linear_decode_table() {
    static const struct Table {
        float v[256];
        Table() {
            for (int i = 0; i < 256; i++) v[i] = float(i) / 255.0f;
        }
    } table;
    return table.v;
}

// Rounding to the nearest 8-bit sRGB code: code i + 1 starts at the linear
// value halfway between codes i and i + 1. A 4096-bin table gives the code
// at each bin's start; no bin holds two such thresholds (their spacing is at
// least 1/3295), so one comparison finishes it. Exact, and no pow per voxel.
uint8_t encode_srgb8(float linear) {
    static const struct Table {
        float threshold[256]; // threshold[i]: first linear value of code i + 1
        uint8_t code[4097];
        Table() {
            for (int i = 0; i < 255; i++) threshold[i] = srgb_to_linear((float(i) + 0.5f) / 255.0f);
            threshold[255] = INFINITY;
            int c = 0;
            for (int b = 0; b <= 4096; b++) {
                float start = float(b) / 4096.0f;
                while (c < 255 && start >= threshold[c]) c++;
                code[b] = uint8_t(c);
            }
        }
    } table;
    if (!(linear > 0)) return 0;
    if (linear >= 1) return 255;
    uint8_t c = table.code[int(linear * 4096.0f)];
    return linear >= table.threshold[c] ? uint8_t(c + 1) : c;
}

uint8_t encode_linear8(float linear) {
    float c = std::min(std::max(linear, 0.0f), 1.0f);
    return uint8_t(std::lround(c * 255.0f));
}

static uint32_t be32(const uint8_t *p) {
    return uint32_t(p[0]) << 24 | uint32_t(p[1]) << 16 | uint32_t(p[2]) << 8 | p[3];
}

bool probe_image(const uint8_t *b, size_t n, ImageHeader *out) {
    static const uint8_t png[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
    if (n >= 24 && std::memcmp(b, png, 8) == 0 && std::memcmp(b + 12, "IHDR", 4) == 0) {
        out->format = "PNG";
        out->width = be32(b + 16);
        out->height = be32(b + 20);
        return true;
    }
    if (n >= 4 && b[0] == 0xFF && b[1] == 0xD8) {
        // JPEG: walk the marker segments to the first start-of-frame.
        size_t at = 2;
        while (at + 9 <= n) {
            if (b[at] != 0xFF) return false;
            uint8_t marker = b[at + 1];
            if (marker == 0xFF) {
                at++;
                continue;
            }
            size_t length = size_t(b[at + 2]) << 8 | b[at + 3];
            bool sof = marker >= 0xC0 && marker <= 0xCF && marker != 0xC4 && marker != 0xC8 &&
                       marker != 0xCC;
            if (sof) {
                out->format = "JPEG";
                out->height = uint64_t(b[at + 5]) << 8 | b[at + 6];
                out->width = uint64_t(b[at + 7]) << 8 | b[at + 8];
                return true;
            }
            if (length < 2) return false;
            at += 2 + length;
        }
        return false;
    }
    if (n >= 26 && b[0] == 'B' && b[1] == 'M') {
        int32_t w, h;
        std::memcpy(&w, b + 18, 4);
        std::memcpy(&h, b + 22, 4);
        out->format = "BMP";
        out->width = uint64_t(w < 0 ? -int64_t(w) : w);
        out->height = uint64_t(h < 0 ? -int64_t(h) : h);
        return true;
    }
    return false;
}

static std::string mib(uint64_t bytes) {
    char text[32];
    if (bytes >= (uint64_t(1) << 30))
        std::snprintf(text, sizeof text, "%.1f GiB", double(bytes) / double(1u << 30));
    else
        std::snprintf(text, sizeof text, "%.1f MiB", double(bytes) / double(1u << 20));
    return text;
}

// The reason an image of this size is not decoded, or "" when it may be.
// max_bytes is what the scene's texture budget has left.
static std::string refusal(const char *format, uint64_t w, uint64_t h, size_t file_bytes,
                           uint64_t max_bytes) {
    char text[256];
    char from[64] = "";
    if (file_bytes) std::snprintf(from, sizeof from, " in a %zu-byte file", file_bytes);
    if (w == 0 || h == 0) {
        std::snprintf(text, sizeof text, "a %s image%s declaring %llu x %llu pixels", format, from,
                      (unsigned long long)w, (unsigned long long)h);
        return text;
    }
    if (w > kMaxTexels || h > kMaxTexels || w * h > kMaxTexels) {
        std::snprintf(text, sizeof text,
                      "a %llu x %llu %s image%s: above the limit of %llu pixels per texture",
                      (unsigned long long)w, (unsigned long long)h, format, from,
                      (unsigned long long)kMaxTexels);
        return text;
    }
    if (texture_bytes(w, h) > max_bytes) {
        std::snprintf(text, sizeof text,
                      "a %llu x %llu %s image%s would take %s decoded, more than the %s of texture "
                      "memory left",
                      (unsigned long long)w, (unsigned long long)h, format, from,
                      mib(texture_bytes(w, h)).c_str(), mib(max_bytes).c_str());
        return text;
    }
    return std::string();
}

bool Texture::decode(const uint8_t *bytes, size_t size, uint64_t max_bytes, std::string *reason) {
    ImageHeader header;
    const bool known = probe_image(bytes, size, &header);
    if (known) {
        *reason = refusal(header.format, header.width, header.height, size, max_bytes);
        if (!reason->empty()) return false;
    }
    if (size > size_t(INT32_MAX)) {
        *reason = "the image file is larger than 2 GiB";
        return false;
    }
    int w = 0, h = 0, n = 0;
    if (!stbi_info_from_memory(bytes, int(size), &w, &h, &n)) {
        // stb_image names only its last attempt ("not of any known type");
        // say what the bytes are when we know.
        *reason = known ? std::string("a damaged or unsupported ") + header.format + " image"
                        : "not a PNG, JPEG, BMP or TGA image";
        return false;
    }
    *reason = refusal(known ? header.format : "TGA", uint64_t(w), uint64_t(h), size, max_bytes);
    if (!reason->empty()) return false;
    unsigned char *pixels = stbi_load_from_memory(bytes, int(size), &w, &h, &n, 4);
    if (!pixels) {
        const char *why = stbi_failure_reason();
        *reason = std::string("a damaged ") + (known ? header.format : "TGA") + " image" +
                  (why ? std::string(" (") + why + ")" : std::string());
        return false;
    }
    bool ok = set_rgba(uint32_t(w), uint32_t(h), pixels, max_bytes, reason);
    stbi_image_free(pixels);
    return ok;
}

bool Texture::set_rgba(uint32_t width, uint32_t height, const uint8_t *rgba, uint64_t max_bytes,
                       std::string *reason) {
    *reason = refusal("raw", width, height, 0, max_bytes);
    if (!reason->empty()) return false;
    levels.clear();
    levels.emplace_back();
    levels[0].width = width;
    levels[0].height = height;
    levels[0].rgba.assign(rgba, rgba + size_t(width) * height * 4);
    build_mips();
    return true;
}

uint64_t Texture::memory_bytes() const {
    uint64_t total = 0;
    for (const Level &l : levels) total += l.rgba.size();
    return total;
}

void Texture::build_mips() {
    levels.resize(1);
    const float *decode_table = srgb ? srgb_decode_table() : linear_decode_table();
    while (levels.back().width > 1 || levels.back().height > 1) {
        const Level &src = levels.back();
        Level dst;
        dst.width = std::max(1u, src.width / 2);
        dst.height = std::max(1u, src.height / 2);
        dst.rgba.resize(size_t(dst.width) * dst.height * 4);
        for (uint32_t y = 0; y < dst.height; y++) {
            uint32_t y0 = std::min(2 * y, src.height - 1), y1 = std::min(2 * y + 1, src.height - 1);
            for (uint32_t x = 0; x < dst.width; x++) {
                uint32_t x0 = std::min(2 * x, src.width - 1),
                         x1 = std::min(2 * x + 1, src.width - 1);
                const uint8_t *t[4] = {&src.rgba[(size_t(y0) * src.width + x0) * 4],
                                       &src.rgba[(size_t(y0) * src.width + x1) * 4],
                                       &src.rgba[(size_t(y1) * src.width + x0) * 4],
                                       &src.rgba[(size_t(y1) * src.width + x1) * 4]};
                uint8_t *d = &dst.rgba[(size_t(y) * dst.width + x) * 4];
                for (int c = 0; c < 3; c++) {
                    float s = 0.25f * (decode_table[t[0][c]] + decode_table[t[1][c]] +
                                       decode_table[t[2][c]] + decode_table[t[3][c]]);
                    d[c] = srgb ? encode_srgb8(s) : encode_linear8(s);
                }
                d[3] = uint8_t((t[0][3] + t[1][3] + t[2][3] + t[3][3] + 2) / 4);
            }
        }
        levels.push_back(std::move(dst));
    }
}

// floor without a libm call (the x86-64 baseline has no SSE4.1 round);
// exact for |x| < 2^31, which the callers guarantee or clamp to.
static inline float fast_floor(float x) {
    if (!(std::fabs(x) < 2147483520.0f)) return std::floor(x);
    float t = float(int32_t(x));
    return t > x ? t - 1.0f : t;
}

// Texel index along one axis for integer coordinate i in a size-n image.
static inline uint32_t wrap_index(int64_t i, uint32_t n, WrapMode mode) {
    int64_t m = int64_t(n);
    if (i >= 0 && i < m) return uint32_t(i); // the common case, no division
    switch (mode) {
    case WrapMode::Clamp: return uint32_t(std::min(std::max(i, int64_t(0)), m - 1));
    case WrapMode::Mirror: {
        int64_t period = 2 * m;
        int64_t r = ((i % period) + period) % period;
        return uint32_t(r < m ? r : period - 1 - r);
    }
    case WrapMode::Repeat:
    default: return uint32_t(((i % m) + m) % m);
    }
}

void Texture::sample_level(uint32_t level, float u, float v, WrapMode wrap_u, WrapMode wrap_v,
                           float out[4]) const {
    const Level &l = levels[std::min<size_t>(level, levels.size() - 1)];
    const float *decode_table = srgb ? srgb_decode_table() : linear_decode_table();
    if (!std::isfinite(u)) u = 0;
    if (!std::isfinite(v)) v = 0;
    // Keep the coordinate in a range where float still resolves texels:
    // shifting by whole periods does not change repeat or mirror lookups.
    if (wrap_u != WrapMode::Clamp && (u < 0 || u >= 2)) u -= 2.0f * fast_floor(u * 0.5f);
    if (wrap_v != WrapMode::Clamp && (v < 0 || v >= 2)) v -= 2.0f * fast_floor(v * 0.5f);
    u = std::min(std::max(u, -4.0f), 4.0f);
    v = std::min(std::max(v, -4.0f), 4.0f);
    float x = u * float(l.width) - 0.5f, y = v * float(l.height) - 0.5f;
    float fx = fast_floor(x), fy = fast_floor(y);
    float ax = x - fx, ay = y - fy;
    int64_t ix = int64_t(fx), iy = int64_t(fy);
    uint32_t x0 = wrap_index(ix, l.width, wrap_u), x1 = wrap_index(ix + 1, l.width, wrap_u);
    uint32_t y0 = wrap_index(iy, l.height, wrap_v), y1 = wrap_index(iy + 1, l.height, wrap_v);
    const uint8_t *t00 = &l.rgba[(size_t(y0) * l.width + x0) * 4];
    const uint8_t *t10 = &l.rgba[(size_t(y0) * l.width + x1) * 4];
    const uint8_t *t01 = &l.rgba[(size_t(y1) * l.width + x0) * 4];
    const uint8_t *t11 = &l.rgba[(size_t(y1) * l.width + x1) * 4];
    float w00 = (1 - ax) * (1 - ay), w10 = ax * (1 - ay), w01 = (1 - ax) * ay, w11 = ax * ay;
    for (int c = 0; c < 3; c++)
        out[c] = w00 * decode_table[t00[c]] + w10 * decode_table[t10[c]] +
                 w01 * decode_table[t01[c]] + w11 * decode_table[t11[c]];
    out[3] = (w00 * t00[3] + w10 * t10[3] + w01 * t01[3] + w11 * t11[3]) / 255.0f;
}

void Texture::sample(float u, float v, float lod, WrapMode wrap_u, WrapMode wrap_v,
                     float out[4]) const {
    float max_lod = float(levels.size() - 1);
    if (!(lod > 0)) lod = 0;
    if (lod > max_lod) lod = max_lod;
    uint32_t l0 = uint32_t(lod);
    float f = lod - float(l0);
    sample_level(l0, u, v, wrap_u, wrap_v, out);
    if (f > 1e-3f && l0 + 1 < levels.size()) {
        float o[4];
        sample_level(l0 + 1, u, v, wrap_u, wrap_v, o);
        for (int c = 0; c < 4; c++) out[c] = out[c] * (1 - f) + o[c] * f;
    }
}

} // namespace svdag_mesh_impl
