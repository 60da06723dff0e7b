// common.cpp - error reporting and the parallel loop of common.hpp.
#include "common.hpp"

#include <unistd.h>

#include <cerrno>
#include <cstdarg>
#include <cstdio>
#include <cstring>
#include <new>
#include <string>

namespace svdag_sg_impl {

svdag_result fail(svdag_error *error, svdag_result result, const char *format, ...) {
    if (error) {
        error->result = result;
        error->rule[0] = '\0';
        error->offset = UINT64_MAX;
        va_list args;
        va_start(args, format);
        std::vsnprintf(error->message, sizeof error->message, format, args);
        va_end(args);
    }
    return result;
}

uint32_t resolve_threads(uint32_t requested) {
    if (requested) return requested;
    unsigned n = std::thread::hardware_concurrency();
    return n ? n : 1;
}

void parallel_for(uint64_t count, uint32_t threads, uint64_t block,
                  const std::function<void(uint64_t)> &body,
                  const std::function<void(uint64_t)> &tick) {
    if (count == 0) return;
    if (block == 0) block = 1;
    uint32_t n = resolve_threads(threads);
    uint64_t blocks = (count + block - 1) / block;
    if (n > blocks) n = uint32_t(blocks);
    std::atomic<uint64_t> next{0}, done{0};
    auto worker = [&](bool main) {
        for (;;) {
            uint64_t b = next.fetch_add(1);
            if (b >= blocks) return;
            uint64_t end = std::min(count, (b + 1) * block);
            for (uint64_t i = b * block; i < end; i++) body(i);
            uint64_t finished = done.fetch_add(end - b * block) + (end - b * block);
            if (main && tick) tick(finished);
        }
    };
    std::vector<std::thread> pool;
    pool.reserve(n > 0 ? n - 1 : 0);
    for (uint32_t t = 1; t < n; t++) pool.emplace_back(worker, false);
    worker(true);
    for (std::thread &t : pool) t.join();
    if (tick) tick(count);
}

svdag_result read_file_bytes(const char *path, std::vector<uint8_t> &bytes, svdag_error *error) {
    FILE *f = std::fopen(path, "rb");
    if (!f) return fail(error, SVDAG_ERR_IO, "%s: cannot open: %s", path, std::strerror(errno));
    bytes.clear();
    try {
        uint8_t buffer[1 << 16];
        size_t got;
        while ((got = std::fread(buffer, 1, sizeof buffer, f)) > 0)
            bytes.insert(bytes.end(), buffer, buffer + got);
    } catch (const std::bad_alloc &) {
        std::fclose(f);
        return fail(error, SVDAG_ERR_OUT_OF_MEMORY, "%s: out of memory", path);
    }
    bool read_error = std::ferror(f) != 0;
    std::fclose(f);
    if (read_error) return fail(error, SVDAG_ERR_IO, "%s: read error", path);
    return SVDAG_OK;
}

svdag_result write_file_atomic(const char *path, const void *data, size_t size,
                               svdag_error *error) {
    std::string tmp = std::string(path) + ".tmp-" + std::to_string(uint64_t(getpid()));
    FILE *f = std::fopen(tmp.c_str(), "wb");
    if (!f) return fail(error, SVDAG_ERR_IO, "%s: cannot create: %s", path, std::strerror(errno));
    bool ok = size == 0 || std::fwrite(data, 1, size, f) == size;
    ok = std::fflush(f) == 0 && ok;
    ok = std::fclose(f) == 0 && ok;
    if (!ok || std::rename(tmp.c_str(), path) != 0) {
        int e = errno;
        std::remove(tmp.c_str());
        return fail(error, SVDAG_ERR_IO, "%s: cannot write: %s", path, std::strerror(e));
    }
    return SVDAG_OK;
}

} // namespace svdag_sg_impl
