/* 64-bit Morton codes: 21 bits per axis, x in bit 3k, y in 3k+1, z in 3k+2. */
#include "internal.h"

static uint64_t spread3(uint32_t v) {
    uint64_t x = v & 0x1FFFFFu;
    x = (x | x << 32) & 0x001F00000000FFFFull;
    x = (x | x << 16) & 0x001F0000FF0000FFull;
    x = (x | x << 8) & 0x100F00F00F00F00Full;
    x = (x | x << 4) & 0x10C30C30C30C30C3ull;
    x = (x | x << 2) & 0x1249249249249249ull;
    return x;
}

static uint32_t compact3(uint64_t x) {
    x &= 0x1249249249249249ull;
    x = (x | x >> 2) & 0x10C30C30C30C30C3ull;
    x = (x | x >> 4) & 0x100F00F00F00F00Full;
    x = (x | x >> 8) & 0x001F0000FF0000FFull;
    x = (x | x >> 16) & 0x001F00000000FFFFull;
    x = (x | x >> 32) & 0x1FFFFFull;
    return (uint32_t)x;
}

uint64_t svdag_morton_encode(uint32_t x, uint32_t y, uint32_t z) {
    return spread3(x) | spread3(y) << 1 | spread3(z) << 2;
}

void svdag_morton_decode(uint64_t code, uint32_t *out_x, uint32_t *out_y, uint32_t *out_z) {
    if (out_x) *out_x = compact3(code);
    if (out_y) *out_y = compact3(code >> 1);
    if (out_z) *out_z = compact3(code >> 2);
}
