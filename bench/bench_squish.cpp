// BC1 (DXT1) of one 4x4 block through libsquish, for bench_colors.c: the
// library is C++, so this is its only C++ file.
#include <squish.h>

#include <cstdint>

extern "C" void bench_bc1_roundtrip(const uint8_t *rgba_in, uint8_t *rgba_out);

extern "C" void bench_bc1_roundtrip(const uint8_t *rgba_in, uint8_t *rgba_out) {
    unsigned char block[8];
    squish::Compress(rgba_in, block, squish::kDxt1 | squish::kColourClusterFit);
    squish::Decompress(rgba_out, block, squish::kDxt1);
}
