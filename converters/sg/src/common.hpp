// common.hpp - what every part of svdag_sg shares: error reporting, small
// vector maths, the keyed random numbers that make bakes deterministic, and
// a parallel loop whose results do not depend on the thread count.
#pragma once

#include <atomic>
#include <cmath>
#include <cstdint>
#include <functional>
#include <thread>
#include <vector>

#include "svdag.h"

namespace svdag_sg_impl {

// Fills error (may be NULL) and returns result.
svdag_result fail(svdag_error *error, svdag_result result, const char *format, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;

// The caller's options struct in this library's layout, by svdag.h's rule
// ("Growable structs"; the options of 1.0 are the whole structs of
// svdag_sg_pipeline.h): NULL gives every default, a refused size an error
// naming the struct (type).
template <class Options>
svdag_result options_in(const Options *user, Options &out, const char *type, svdag_error *error) {
    svdag_result r = svdag_options_copy_in(user, sizeof out, sizeof out, &out);
    if (r == SVDAG_ERR_INVALID_ARGUMENT)
        return fail(error, r, "%s.struct_size is %u, not set (%s_init)", type,
                    unsigned(user->struct_size), type);
    if (r) return fail(error, r, "%s of a later version sets options this library lacks", type);
    return SVDAG_OK;
}

struct Vec3 {
    float x = 0, y = 0, z = 0;
    Vec3() = default;
    Vec3(float a, float b, float c) : x(a), y(b), z(c) {}
    explicit Vec3(const float *p) : x(p[0]), y(p[1]), z(p[2]) {}
    float operator[](int i) const { return i == 0 ? x : i == 1 ? y : z; }
};
inline Vec3 operator+(Vec3 a, Vec3 b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
inline Vec3 operator-(Vec3 a, Vec3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
inline Vec3 operator-(Vec3 a) { return {-a.x, -a.y, -a.z}; }
inline Vec3 operator*(Vec3 a, float s) { return {a.x * s, a.y * s, a.z * s}; }
inline Vec3 operator*(float s, Vec3 a) { return {a.x * s, a.y * s, a.z * s}; }
inline Vec3 operator*(Vec3 a, Vec3 b) { return {a.x * b.x, a.y * b.y, a.z * b.z}; }
inline Vec3 &operator+=(Vec3 &a, Vec3 b) {
    a.x += b.x;
    a.y += b.y;
    a.z += b.z;
    return a;
}
inline float dot(Vec3 a, Vec3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
inline Vec3 cross(Vec3 a, Vec3 b) {
    return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
inline float length(Vec3 a) { return std::sqrt(dot(a, a)); }
inline Vec3 normalize(Vec3 a) {
    float l = length(a);
    return l > 0 ? a * (1.0f / l) : Vec3(0, 0, 1);
}
inline float luminance(Vec3 c) { return 0.2126f * c.x + 0.7152f * c.y + 0.0722f * c.z; }
inline float max_component(Vec3 c) { return std::fmax(c.x, std::fmax(c.y, c.z)); }
// Two unit vectors completing n to an orthonormal frame (Duff et al. 2017).
inline void orthonormal_basis(Vec3 n, Vec3 &t, Vec3 &b) {
    float sign = std::copysign(1.0f, n.z);
    float a = -1.0f / (sign + n.z);
    float c = n.x * n.y * a;
    t = Vec3(1.0f + sign * n.x * n.x * a, sign * c, -sign * n.x);
    b = Vec3(c, sign + n.y * n.y * a, -n.y);
}
constexpr float kPi = 3.14159265358979323846f;

// splitmix64: the key of a random stream from (seed, voxel, pass, purpose),
// so every voxel draws the same numbers whichever thread bakes it.
inline uint64_t mix64(uint64_t z) {
    z += 0x9E3779B97F4A7C15ull;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}
inline uint64_t stream_key(uint64_t seed, uint64_t a, uint64_t b, uint64_t c) {
    return mix64(mix64(mix64(seed ^ 0x5356444147534700ull) ^ a) ^ (b * 0x100000001B3ull)) ^ c;
}

// PCG32 (O'Neill 2014): small state, good statistics, fast.
class Rng {
  public:
    explicit Rng(uint64_t key) : state_(0), inc_((mix64(key) << 1) | 1) {
        next();
        state_ += mix64(key ^ 0xDA3E39CB94B95BDBull);
        next();
    }
    uint32_t next() {
        uint64_t old = state_;
        state_ = old * 6364136223846793005ull + inc_;
        uint32_t xorshifted = uint32_t(((old >> 18) ^ old) >> 27);
        uint32_t rot = uint32_t(old >> 59);
        return (xorshifted >> rot) | (xorshifted << ((32 - rot) & 31));
    }
    // Uniform in [0, 1).
    float uniform() { return float(next() >> 8) * (1.0f / 16777216.0f); }

  private:
    uint64_t state_, inc_;
};

// Runs body(i) for i in [0, count) on `threads` threads (0 = the online
// processors), handing out indices in blocks from a shared counter. The
// body must write only results owned by its index, which makes the output
// independent of the thread count and of scheduling. tick (may be empty)
// runs on the calling thread between its items with the number of items
// finished so far: the place for progress reports.
void parallel_for(uint64_t count, uint32_t threads, uint64_t block,
                  const std::function<void(uint64_t)> &body,
                  const std::function<void(uint64_t)> &tick = nullptr);

// Writes bytes to path atomically: a temporary file in the same folder,
// then a rename.
svdag_result write_file_atomic(const char *path, const void *data, size_t size, svdag_error *error);
// Reads the whole file at path into bytes (SVDAG_ERR_IO when it cannot be
// opened or read, SVDAG_ERR_OUT_OF_MEMORY); the caller bounds what it
// decodes from them.
svdag_result read_file_bytes(const char *path, std::vector<uint8_t> &bytes, svdag_error *error);
uint32_t resolve_threads(uint32_t requested);

} // namespace svdag_sg_impl
