// byte_order.hpp - the little-endian integers and IEEE floats of the two
// files of converters/sg (the light field `.svlf`, light_field.cpp, and the
// side file `.svsg`, sg_file.cpp): one encoding for both, whatever the
// host's byte order.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <vector>

namespace svdag_sg_impl {

inline void put32(uint8_t *p, uint32_t v) {
    for (int i = 0; i < 4; i++) p[i] = uint8_t(v >> (8 * i));
}
inline void put64(uint8_t *p, uint64_t v) {
    for (int i = 0; i < 8; i++) p[i] = uint8_t(v >> (8 * i));
}
inline void putf32(uint8_t *p, float v) {
    uint32_t u;
    std::memcpy(&u, &v, 4);
    put32(p, u);
}
inline void putf64(uint8_t *p, double v) {
    uint64_t u;
    std::memcpy(&u, &v, 8);
    put64(p, u);
}
inline uint32_t get32(const uint8_t *p) {
    return uint32_t(p[0]) | uint32_t(p[1]) << 8 | uint32_t(p[2]) << 16 | uint32_t(p[3]) << 24;
}
inline uint64_t get64(const uint8_t *p) {
    return uint64_t(get32(p)) | uint64_t(get32(p + 4)) << 32;
}
inline float getf32(const uint8_t *p) {
    uint32_t u = get32(p);
    float v;
    std::memcpy(&v, &u, 4);
    return v;
}
inline double getf64(const uint8_t *p) {
    uint64_t u = get64(p);
    double v;
    std::memcpy(&v, &u, 8);
    return v;
}

// At a byte offset of a buffer being assembled (the side file's writer).
inline void put32(std::vector<uint8_t> &b, size_t at, uint32_t v) { put32(&b[at], v); }
inline void put64(std::vector<uint8_t> &b, size_t at, uint64_t v) { put64(&b[at], v); }
inline void putf32(std::vector<uint8_t> &b, size_t at, float v) { putf32(&b[at], v); }
inline void putf64(std::vector<uint8_t> &b, size_t at, double v) { putf64(&b[at], v); }

} // namespace svdag_sg_impl
