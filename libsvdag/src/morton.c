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

typedef struct encode_job {
    const uint32_t *xyz;
    const uint8_t *payload;
    uint32_t payload_size;
    uint64_t *out;
    size_t begin, end;
} encode_job;

static void encode_range(void *arg) {
    encode_job *j = arg;
    uint32_t ps = j->payload_size;
    for (size_t i = j->begin; i < j->end; i++) {
        uint64_t code = spread3(j->xyz[3 * i]) | spread3(j->xyz[3 * i + 1]) << 1 |
                        spread3(j->xyz[3 * i + 2]) << 2;
        if (ps) {
            uint64_t v = 0;
            const uint8_t *p = j->payload + (size_t)ps * i;
            for (uint32_t k = 0; k < ps; k++) v |= (uint64_t)p[k] << (8 * k);
            code = code << (8 * ps) | v;
        }
        j->out[i] = code;
    }
}

void svdag_morton_encode_many(const uint32_t *xyz, const uint8_t *payload, uint32_t payload_size,
                              uint64_t *out, size_t count, uint32_t thread_count) {
    uint32_t n = thread_count ? thread_count : 1;
    if (n > SVDAG_MAX_THREADS) n = SVDAG_MAX_THREADS;
    if (count < (1u << 18)) n = 1; /* not worth a thread */
    encode_job jobs[SVDAG_MAX_THREADS];
    for (uint32_t t = 0; t < n; t++)
        jobs[t] = (encode_job){xyz, payload, payload_size, out, count * t / n, count * (t + 1) / n};
    svdag_parallel_run(n, encode_range, jobs, sizeof *jobs);
}
