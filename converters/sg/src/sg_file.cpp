// sg_file.cpp - the side file `.svsg` (spec/sg-draft.md, section "Side
// file"): a 64-byte header (placement of the voxels), one 64-byte
// descriptor per stream, the source text, then per stream its payload: the
// fixed axes of a FIXED stream, the chunk index and the chunks. The
// descriptor and the payload of a stream are the draft `sg` stream itself;
// the header stands in for the .svdag file until streams live there.
//
// Rule ids ([SG-0xx]) are those of spec/sg-draft.md.
#include <zstd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <memory>
#include <new>
#include <string>

#include "byte_order.hpp"
#include "fit_baselines.hpp"
#include "stream.hpp"

using namespace svdag_sg_impl;

struct svdag_sg_file {
    std::vector<std::unique_ptr<svdag_sg_stream>> streams;
    std::vector<uint64_t> stream_bytes;
    svdag_sg_light_field_info placement{};
    std::string source;
};

namespace {

constexpr char kMagic[4] = {'S', 'V', 'S', 'G'};
constexpr uint32_t kVersion = 1;
constexpr size_t kHeaderSize = 64, kDescriptorSize = 64, kChunkEntrySize = 16;
constexpr uint32_t kMaxStreams = 8;
constexpr uint32_t kCodecRaw = 0, kCodecZstd = 1, kCodecZstdPlanes = 2;
// Readers refuse chunks above 64 MiB decoded and sources above 64 KiB.
constexpr uint64_t kMaxChunkBytes = uint64_t(64) << 20;
constexpr uint32_t kMaxSource = 65536;

// Byte planes: byte b of element i goes to plane b, position i.
void to_planes(const uint8_t *src, size_t elements, uint32_t bytes, uint8_t *dst) {
    for (size_t i = 0; i < elements; i++)
        for (uint32_t b = 0; b < bytes; b++) dst[size_t(b) * elements + i] = src[i * bytes + b];
}
void from_planes(const uint8_t *src, size_t elements, uint32_t bytes, uint8_t *dst) {
    for (size_t i = 0; i < elements; i++)
        for (uint32_t b = 0; b < bytes; b++) dst[i * bytes + b] = src[size_t(b) * elements + i];
}

} // namespace

extern "C" svdag_result svdag_sg_file_write(const char *path, const svdag_sg_stream *const *streams,
                                            uint32_t count,
                                            const svdag_sg_light_field_info *placement,
                                            const char *source,
                                            const svdag_sg_write_options *options,
                                            uint64_t *out_bytes, svdag_error *error) {
    if (!path || !streams || !placement)
        return fail(error, SVDAG_ERR_INVALID_ARGUMENT, "NULL argument");
    if (count < 1 || count > kMaxStreams)
        return fail(error, SVDAG_ERR_INVALID_ARGUMENT, "%u streams: a side file holds 1..%u", count,
                    kMaxStreams);
    svdag_sg_write_options o;
    svdag_result valid = options_in(options, o, "svdag_sg_write_options", error);
    if (valid) return valid;
    const int level = o.zstd_level ? o.zstd_level : 19;
    const uint32_t chunk_elements = o.chunk_elements ? o.chunk_elements : 4096;
    const uint32_t codec = o.raw ? kCodecRaw : (o.no_shuffle ? kCodecZstd : kCodecZstdPlanes);
    size_t source_length = source ? std::strlen(source) : 0;
    if (source_length > kMaxSource)
        return fail(error, SVDAG_ERR_INVALID_ARGUMENT, "source text above %u bytes", kMaxSource);
    for (uint32_t i = 0; i < count; i++) {
        if (!streams[i] || !stream_description_valid(*streams[i]))
            return fail(error, SVDAG_ERR_INVALID_ARGUMENT, "stream %u is not a valid stream", i);
        if (streams[i]->element_count != streams[0]->element_count ||
            streams[i]->layout != streams[0]->layout)
            return fail(error, SVDAG_ERR_INVALID_ARGUMENT,
                        "the streams of a file index the same elements");
        if (uint64_t(chunk_elements) * streams[i]->element_bytes > kMaxChunkBytes)
            return fail(error, SVDAG_ERR_INVALID_ARGUMENT, "chunks above 64 MiB");
    }
    try {
        std::vector<uint8_t> out(kHeaderSize + kDescriptorSize * count + source_length, 0);
        std::memcpy(out.data(), kMagic, 4);
        put32(out, 4, kVersion);
        put32(out, 8, count);
        put32(out, 12, placement->depth);
        put64(out, 16, placement->voxel_count);
        for (int k = 0; k < 3; k++) putf64(out, 24 + 8 * size_t(k), placement->world_min[k]);
        putf64(out, 48, placement->voxel_size);
        put32(out, 56, uint32_t(source_length));
        if (source_length)
            std::memcpy(&out[kHeaderSize + kDescriptorSize * count], source, source_length);
        for (uint32_t i = 0; i < count; i++) {
            const svdag_sg_stream &s = *streams[i];
            uint64_t chunks = (s.element_count + chunk_elements - 1) / chunk_elements;
            std::vector<uint8_t> payload;
            for (float a : s.fixed_axes) {
                size_t at = payload.size();
                payload.resize(at + 4);
                putf32(payload, at, a);
            }
            size_t index_at = payload.size();
            payload.resize(index_at + size_t(chunks) * kChunkEntrySize, 0);
            std::vector<uint8_t> planes, packed;
            for (uint64_t c = 0; c < chunks; c++) {
                uint64_t first = c * chunk_elements;
                size_t m = size_t(std::min<uint64_t>(chunk_elements, s.element_count - first));
                const uint8_t *src = &s.data[size_t(first) * s.element_bytes];
                size_t bytes = m * s.element_bytes;
                size_t at = payload.size();
                size_t stored;
                if (codec == kCodecRaw) {
                    payload.insert(payload.end(), src, src + bytes);
                    stored = bytes;
                } else {
                    if (codec == kCodecZstdPlanes) {
                        planes.resize(bytes);
                        to_planes(src, m, s.element_bytes, planes.data());
                        src = planes.data();
                    }
                    packed.resize(ZSTD_compressBound(bytes));
                    stored = ZSTD_compress(packed.data(), packed.size(), src, bytes, level);
                    if (ZSTD_isError(stored))
                        return fail(error, SVDAG_ERR_CODEC, "zstd: %s", ZSTD_getErrorName(stored));
                    payload.insert(payload.end(), packed.begin(),
                                   packed.begin() + ptrdiff_t(stored));
                }
                put64(payload, index_at + size_t(c) * kChunkEntrySize, at);
                put32(payload, index_at + size_t(c) * kChunkEntrySize + 8, uint32_t(stored));
            }
            size_t d = kHeaderSize + kDescriptorSize * i;
            put32(out, d + 0, uint32_t(s.semantic));
            put32(out, d + 4, uint32_t(s.basis));
            put32(out, d + 8, s.lobe_count);
            put32(out, d + 12, s.channel_count);
            put32(out, d + 16, s.encoding);
            put32(out, d + 20, uint32_t(s.layout));
            put64(out, d + 24, s.element_count);
            put32(out, d + 32, s.element_bytes);
            put32(out, d + 36, chunk_elements);
            put32(out, d + 40, uint32_t(chunks));
            put32(out, d + 44, codec);
            putf32(out, d + 48, s.fixed_sharpness);
            putf32(out, d + 52, s.kernel_sharpness);
            put64(out, d + 56, payload.size());
            out.insert(out.end(), payload.begin(), payload.end());
        }
        if (out_bytes) *out_bytes = out.size();
        return write_file_atomic(path, out.data(), out.size(), error);
    } catch (const std::bad_alloc &) {
        return fail(error, SVDAG_ERR_OUT_OF_MEMORY, "out of memory while writing %s", path);
    }
}

namespace {

svdag_result bad(svdag_error *error, svdag_result r, const char *rule, const char *format,
                 uint64_t a = 0, uint64_t b = 0) {
    char text[200];
    std::snprintf(text, sizeof text, format, (unsigned long long)a, (unsigned long long)b);
    fail(error, r, "%s [%s]", text, rule);
    if (error) std::snprintf(error->rule, sizeof error->rule, "%s", rule);
    return r;
}

} // namespace

extern "C" svdag_result svdag_sg_file_read_memory(const void *data, size_t size,
                                                  svdag_sg_file **out, svdag_error *error) {
    if (!data || !out) return fail(error, SVDAG_ERR_INVALID_ARGUMENT, "NULL argument");
    *out = nullptr;
    const uint8_t *b = static_cast<const uint8_t *>(data);
    if (size < kHeaderSize)
        return bad(error, SVDAG_ERR_TRUNCATED, "SG-100", "shorter than the header");
    if (std::memcmp(b, kMagic, 4) != 0)
        return bad(error, SVDAG_ERR_MALFORMED, "SG-100", "not an SG side file");
    if (get32(b + 4) != kVersion)
        return bad(error, SVDAG_ERR_UNSUPPORTED_VERSION, "SG-100", "side-file version %llu",
                   get32(b + 4));
    uint32_t count = get32(b + 8);
    if (count < 1 || count > kMaxStreams)
        return bad(error, SVDAG_ERR_MALFORMED, "SG-101", "stream count %llu", count);
    std::unique_ptr<svdag_sg_file> file(new (std::nothrow) svdag_sg_file);
    if (!file) return fail(error, SVDAG_ERR_OUT_OF_MEMORY, "out of memory");
    svdag_sg_light_field_info &pl = file->placement;
    pl.depth = get32(b + 12);
    pl.voxel_count = get64(b + 16);
    for (int k = 0; k < 3; k++) pl.world_min[k] = getf64(b + 24 + 8 * k);
    pl.voxel_size = getf64(b + 48);
    uint32_t source_length = get32(b + 56);
    if (get32(b + 60) != 0)
        return bad(error, SVDAG_ERR_MALFORMED, "SG-101", "reserved header field is not zero");
    if (pl.depth < 2 || pl.depth > 21 || !(pl.voxel_size > 0) || !std::isfinite(pl.voxel_size))
        return bad(error, SVDAG_ERR_MALFORMED, "SG-101", "placement out of range");
    if (source_length > kMaxSource)
        return bad(error, SVDAG_ERR_LIMIT_EXCEEDED, "SG-101", "source text of %llu bytes",
                   source_length);
    uint64_t at = kHeaderSize + uint64_t(kDescriptorSize) * count;
    if (size < at + source_length)
        return bad(error, SVDAG_ERR_TRUNCATED, "SG-100", "descriptors or source cut off");
    file->source.assign(reinterpret_cast<const char *>(b + at), source_length);
    at += source_length;
    try {
        for (uint32_t i = 0; i < count; i++) {
            const uint8_t *d = b + kHeaderSize + kDescriptorSize * i;
            std::unique_ptr<svdag_sg_stream> s(new svdag_sg_stream);
            uint32_t semantic = get32(d), basis = get32(d + 4), layout = get32(d + 20);
            if (semantic > 1)
                return bad(error, SVDAG_ERR_MALFORMED, "SG-001", "unknown semantic %llu", semantic);
            if (basis > 2)
                return bad(error, SVDAG_ERR_MALFORMED, "SG-002", "unknown basis %llu", basis);
            if (layout > 1)
                return bad(error, SVDAG_ERR_MALFORMED, "SG-005", "unknown layout %llu", layout);
            s->semantic = svdag_sg_semantic(semantic);
            s->basis = svdag_sg_basis(basis);
            s->lobe_count = get32(d + 8);
            s->channel_count = get32(d + 12);
            s->encoding = get32(d + 16);
            s->layout = svdag_sg_layout(layout);
            s->element_count = get64(d + 24);
            s->element_bytes = get32(d + 32);
            uint32_t chunk_elements = get32(d + 36), chunks = get32(d + 40), codec = get32(d + 44);
            s->fixed_sharpness = getf32(d + 48);
            s->kernel_sharpness = getf32(d + 52);
            uint64_t payload_bytes = get64(d + 56);
            s->depth = pl.depth;
            s->coefficient_count = s->basis == SVDAG_SG_BASIS_SH
                                       ? sh_count(std::min(s->lobe_count, 3u))
                                       : s->lobe_count;
            uint32_t axes = s->basis == SVDAG_SG_BASIS_FIXED ? s->lobe_count : 0;
            if (axes > 64)
                return bad(error, SVDAG_ERR_MALFORMED, "SG-003", "%llu fixed lobes", axes);
            if (payload_bytes > size - at)
                return bad(error, SVDAG_ERR_TRUNCATED, "SG-020", "stream %llu payload cut off", i);
            const uint8_t *p = b + at;
            if (payload_bytes < uint64_t(axes) * 12)
                return bad(error, SVDAG_ERR_MALFORMED, "SG-020", "payload too short");
            for (uint32_t k = 0; k < axes * 3; k++) s->fixed_axes.push_back(getf32(p + 4 * k));
            if (!stream_description_valid(*s))
                return bad(error, SVDAG_ERR_MALFORMED, "SG-006",
                           "stream %llu: inconsistent description", i);
            if (s->element_count == 0 || s->element_count > (uint64_t(1) << 40))
                return bad(error, SVDAG_ERR_MALFORMED, "SG-007", "element count %llu",
                           s->element_count);
            // Leaf streams have one element per voxel; LOD streams more.
            if ((s->layout == SVDAG_SG_LAYOUT_LEAF && s->element_count != pl.voxel_count) ||
                (s->layout == SVDAG_SG_LAYOUT_LOD && s->element_count <= pl.voxel_count))
                return bad(error, SVDAG_ERR_MALFORMED, "SG-007",
                           "element count %llu for %llu voxels", s->element_count, pl.voxel_count);
            if (i > 0 && (s->element_count != file->streams[0]->element_count ||
                          s->layout != file->streams[0]->layout))
                return bad(error, SVDAG_ERR_MALFORMED, "SG-007",
                           "stream %llu indexes other elements", i);
            if (codec > kCodecZstdPlanes)
                return bad(error, SVDAG_ERR_UNSUPPORTED_CODEC, "SG-022", "chunk codec %llu", codec);
            if (chunk_elements == 0 || uint64_t(chunk_elements) * s->element_bytes > kMaxChunkBytes)
                return bad(error, SVDAG_ERR_MALFORMED, "SG-020", "chunk size %llu elements",
                           chunk_elements);
            if (chunks != (s->element_count + chunk_elements - 1) / chunk_elements)
                return bad(error, SVDAG_ERR_MALFORMED, "SG-020", "chunk count %llu", chunks);
            uint64_t index_at = uint64_t(axes) * 12;
            if (payload_bytes < index_at + uint64_t(chunks) * kChunkEntrySize)
                return bad(error, SVDAG_ERR_MALFORMED, "SG-020", "chunk index cut off");
            uint64_t data_bytes = s->element_count * s->element_bytes;
            s->data.resize(size_t(data_bytes));
            uint64_t expected_offset = index_at + uint64_t(chunks) * kChunkEntrySize;
            std::vector<uint8_t> planes;
            for (uint32_t c = 0; c < chunks; c++) {
                const uint8_t *e = p + index_at + uint64_t(c) * kChunkEntrySize;
                uint64_t off = get64(e);
                uint32_t stored = get32(e + 8);
                if (get32(e + 12) != 0)
                    return bad(error, SVDAG_ERR_MALFORMED, "SG-020", "reserved chunk field");
                // Chunks follow the index back to back, in order.
                if (off != expected_offset || stored > payload_bytes - off)
                    return bad(error, SVDAG_ERR_MALFORMED, "SG-021", "chunk %llu outside its place",
                               c);
                expected_offset = off + stored;
                uint64_t first = uint64_t(c) * chunk_elements;
                size_t m = size_t(std::min<uint64_t>(chunk_elements, s->element_count - first));
                size_t bytes = m * s->element_bytes;
                uint8_t *dst = &s->data[size_t(first) * s->element_bytes];
                if (codec == kCodecRaw) {
                    if (stored != bytes)
                        return bad(error, SVDAG_ERR_MALFORMED, "SG-021", "raw chunk %llu size", c);
                    std::memcpy(dst, p + off, bytes);
                    continue;
                }
                unsigned long long content = ZSTD_getFrameContentSize(p + off, stored);
                if (content != bytes)
                    return bad(error, SVDAG_ERR_CODEC, "SG-021",
                               "chunk %llu does not decode to its elements", c);
                planes.resize(bytes);
                uint8_t *target = codec == kCodecZstdPlanes ? planes.data() : dst;
                size_t z = ZSTD_decompress(target, bytes, p + off, stored);
                if (ZSTD_isError(z) || z != bytes)
                    return bad(error, SVDAG_ERR_CODEC, "SG-021", "chunk %llu does not decode", c);
                if (codec == kCodecZstdPlanes) from_planes(planes.data(), m, s->element_bytes, dst);
            }
            if (expected_offset != payload_bytes)
                return bad(error, SVDAG_ERR_MALFORMED, "SG-021",
                           "stream %llu has bytes after its chunks", i);
            file->stream_bytes.push_back(payload_bytes + kDescriptorSize);
            at += payload_bytes;
            file->streams.push_back(std::move(s));
        }
    } catch (const std::bad_alloc &) {
        return fail(error, SVDAG_ERR_OUT_OF_MEMORY, "out of memory");
    }
    if (at != size)
        return bad(error, SVDAG_ERR_MALFORMED, "SG-100", "%llu bytes after the last stream",
                   size - at);
    *out = file.release();
    return SVDAG_OK;
}

extern "C" svdag_result svdag_sg_file_read(const char *path, svdag_sg_file **out,
                                           svdag_error *error) {
    if (!path || !out) return fail(error, SVDAG_ERR_INVALID_ARGUMENT, "NULL argument");
    *out = nullptr;
    std::vector<uint8_t> bytes;
    svdag_result read = read_file_bytes(path, bytes, error);
    if (read) return read;
    svdag_result r = svdag_sg_file_read_memory(bytes.data(), bytes.size(), out, error);
    if (r && error) {
        std::string m = std::string(path) + ": " + error->message;
        std::snprintf(error->message, sizeof error->message, "%s", m.c_str());
    }
    return r;
}

extern "C" void svdag_sg_file_destroy(svdag_sg_file *file) { delete file; }
extern "C" uint32_t svdag_sg_file_stream_count(const svdag_sg_file *file) {
    return file ? uint32_t(file->streams.size()) : 0;
}
extern "C" const svdag_sg_stream *svdag_sg_file_stream(const svdag_sg_file *file, uint32_t index) {
    return file && index < file->streams.size() ? file->streams[index].get() : nullptr;
}
extern "C" const svdag_sg_stream *svdag_sg_file_find(const svdag_sg_file *file,
                                                     svdag_sg_semantic semantic) {
    if (!file) return nullptr;
    for (const auto &s : file->streams)
        if (s->semantic == semantic) return s.get();
    return nullptr;
}
extern "C" void svdag_sg_file_placement(const svdag_sg_file *file, svdag_sg_light_field_info *out) {
    std::memset(out, 0, sizeof *out);
    if (file) *out = file->placement;
}
extern "C" const char *svdag_sg_file_source(const svdag_sg_file *file) {
    return file ? file->source.c_str() : "";
}
extern "C" uint64_t svdag_sg_file_stream_bytes(const svdag_sg_file *file, uint32_t index) {
    return file && index < file->stream_bytes.size() ? file->stream_bytes[index] : 0;
}
