// texture.hpp - decoded base-color textures with a mip chain, sampled
// bilinearly in linear light between two mip levels (trilinear).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace svdag_mesh_impl {

enum class WrapMode {
    Repeat,
    Clamp,
    Mirror
};

struct Texture {
    std::string name;
    bool srgb = true;
    // levels[0] is the image; each next level halves both sizes (at least 1).
    struct Level {
        uint32_t width = 0, height = 0;
        std::vector<uint8_t> rgba; // 4 bytes per texel, row 0 at the top
    };
    std::vector<Level> levels;

    // Decodes PNG/JPEG/... bytes (stb_image). The image's own header is
    // read first: an image whose texels and mip chain would take more than
    // max_bytes is refused unread (a decompression bomb: a few KB of PNG
    // that inflate to gigabytes). Returns false with a reason in plain
    // words ("a 100000 x 100000 PNG image ...").
    bool decode(const uint8_t *bytes, size_t size, uint64_t max_bytes, std::string *reason);
    // Takes raw RGBA8 texels, under the same bound.
    bool set_rgba(uint32_t width, uint32_t height, const uint8_t *rgba, uint64_t max_bytes,
                  std::string *reason);
    // Bytes of the texels and the mip chain.
    uint64_t memory_bytes() const;
    // Builds the mip chain (box filter in linear light for sRGB data).
    void build_mips();

    // Linear RGBA at (u, v) (v = 0 at the top row) and level of detail lod
    // (0 = full resolution, fractional values blend two levels).
    void sample(float u, float v, float lod, WrapMode wrap_u, WrapMode wrap_v, float out[4]) const;
    // Bilinear lookup at one level.
    void sample_level(uint32_t level, float u, float v, WrapMode wrap_u, WrapMode wrap_v,
                      float out[4]) const;
};

// Bytes an image of that size takes decoded, mip chain included.
uint64_t texture_bytes(uint64_t width, uint64_t height);

// The format and size an image file declares in its header (PNG, JPEG, BMP,
// TGA), without decoding it; false when the bytes are none of those.
struct ImageHeader {
    const char *format = "";
    uint64_t width = 0, height = 0;
};
bool probe_image(const uint8_t *bytes, size_t size, ImageHeader *out);

// sRGB <-> linear.
float srgb_to_linear(float c);
float linear_to_srgb(float c);
// Table of srgb_to_linear(i / 255).
const float *srgb_decode_table();
uint8_t encode_srgb8(float linear);
uint8_t encode_linear8(float linear);

} // namespace svdag_mesh_impl
