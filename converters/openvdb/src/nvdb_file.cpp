/*
 * nvdb_file.cpp - the NanoVDB file layer: segments or a raw grid buffer,
 * grid records, ZIP/BLOSC decoding, and the grids inside each decoded
 * record (a record of an fVDB batch holds several grids back to back).
 *
 * Parsed here rather than with nanovdb/util/IO.h: that reader of NanoVDB
 * 32.4 trusts every size in the file (unbounded allocations, unchecked
 * zlib status, a missing return in Segment::read) and knows one grid per
 * record. Every size is checked against the file and the memory limit
 * before it is used. Layouts, as NanoVDB 32.3 to 32.9 write them:
 *   segment: FileHeader (16 bytes: magic "NanoVDB0" or "NanoVDB2", version,
 *            u16 grid count, u16 codec), per grid a FileMetaData record
 *            (176 bytes) and its name, then each grid's stored bytes
 *            (raw, ZIP: u64 size + zlib stream, BLOSC: chunks of u64 size
 *            + blosc frame, at most 2^30 bytes decoded each);
 *   raw:     (32.6+) one or more grid buffers as they are in memory, each
 *            starting with its GridData (magic "NanoVDB0" or "NanoVDB1").
 * A record's decoded size (gridSize) is the sum of the grids in it; each
 * grid's GridData gives its own size, index and count.
 */
#include <cerrno>
#include <cstring>
#include <sstream>

#include <blosc.h>
#include <zlib.h>

#include "nvdb_internal.h"

namespace svdag_vdb {

namespace {

constexpr uint64_t kBloscChunk = uint64_t(1) << 30; // NanoVDB's MAX_SIZE per BLOSC chunk
constexpr uint64_t kMaxExpansion = 1100;            // zlib's ~1032:1, with room

const char *codec_name(uint16_t codec) {
    switch (codec) {
    case 0: return "none";
    case 1: return "zip";
    case 2: return "blosc";
    default: return nullptr;
    }
}

uint32_t load32(const uint8_t *p) {
    uint32_t v;
    std::memcpy(&v, p, 4);
    return v;
}

uint64_t load64(const uint8_t *p) {
    uint64_t v;
    std::memcpy(&v, p, 8);
    return v;
}

bool is_grid_magic(uint64_t m) { return m == kMagicNumber || m == kMagicGrid; }

} // namespace

std::string nanovdb_version_text(uint32_t v) {
    std::ostringstream s;
    s << (v >> 21) << '.' << ((v >> 10) & 2047) << '.' << (v & 1023);
    return s.str();
}

NanoFile::NanoFile(const std::string &p, uint64_t memory_limit)
    : path(p), in(p, std::ios::binary), limit(memory_limit) {
    if (!in) fail(SVDAG_ERR_IO, path + ": cannot open: " + std::strerror(errno));
    size = file_size_of(p.c_str());
    uint8_t head[24] = {0};
    read_at(0, head, size < 24 ? size_t(size) : 24, "file header");
    const uint64_t magic = load64(head);
    // A raw buffer starts with a GridData (its version at byte 16); a
    // segment with a FileHeader (its version at byte 8, then the grid count
    // and a codec below 3).
    const bool segment_like = size >= 16 && (load32(head + 8) >> 21) == kMajor &&
                              (head[12] | head[13]) != 0 && (head[14] | head[15] << 8) < 3;
    if (magic == kMagicGrid || (magic == kMagicNumber && !segment_like && size >= 24 &&
                                (load32(head + 16) >> 21) == kMajor))
        parse_raw();
    else
        parse_segments();
    if (records.empty()) fail(SVDAG_ERR_MALFORMED, path + ": an empty NanoVDB file");
}

void NanoFile::parse_raw() {
    // The whole file is the buffer; its grids are found after decoding.
    Record r;
    std::memset(&r.meta, 0, sizeof r.meta);
    r.meta.grid_size = size;
    r.meta.file_size = size;
    r.codec = 0;
    r.data_offset = 0;
    r.raw = true;
    records.push_back(r);
}

void NanoFile::parse_segments() {
    uint64_t at = 0;
    while (at < size) {
        RawHeader h;
        read_at(at, &h, sizeof h, "segment header");
        if (h.magic != kMagicNumber && h.magic != kMagicFile)
            fail(SVDAG_ERR_MALFORMED,
                 at == 0 ? path + ": not a NanoVDB file (no NanoVDB magic number at its start)"
                         : path + ": no NanoVDB segment magic at byte " + std::to_string(at) +
                               " (damaged, or bytes after the last segment)");
        if ((h.version >> 21) != kMajor)
            fail(SVDAG_ERR_UNSUPPORTED_VERSION,
                 path + ": NanoVDB file version " + nanovdb_version_text(h.version) +
                     "; this build reads major version " + std::to_string(kMajor));
        if (!codec_name(h.codec))
            fail(SVDAG_ERR_UNSUPPORTED_CODEC,
                 path + ": NanoVDB codec " + std::to_string(h.codec) +
                     " is not known to this build (it reads none, zip and blosc)");
        if (h.grid_count == 0)
            fail(SVDAG_ERR_MALFORMED, path + ": a NanoVDB segment with no grids");
        at += sizeof h;
        const size_t first = records.size();
        for (uint32_t g = 0; g < h.grid_count; ++g) {
            Record r;
            read_at(at, &r.meta, sizeof r.meta, "grid record");
            at += sizeof r.meta;
            if (r.meta.name_size == 0 || r.meta.name_size > size - at)
                fail(SVDAG_ERR_TRUNCATED,
                     path + ": a grid name runs past the end of the file (truncated?)");
            std::vector<char> name(r.meta.name_size);
            read_at(at, name.data(), name.size(), "grid name");
            at += name.size();
            r.name.assign(name.data(), strnlen(name.data(), name.size()));
            r.codec = h.codec;
            records.push_back(r);
        }
        for (size_t g = first; g < records.size(); ++g) {
            Record &r = records[g];
            if (r.meta.file_size > size - at)
                fail(SVDAG_ERR_TRUNCATED, path + ": grid '" + r.name + "' needs " +
                                              std::to_string(r.meta.file_size) +
                                              " bytes but the file ends after " +
                                              std::to_string(size - at) + " (truncated?)");
            check_sizes(r);
            r.data_offset = at;
            at += r.meta.file_size;
        }
    }
}

void NanoFile::check_sizes(const Record &r) const {
    const RawMeta &m = r.meta;
    bool ok = m.grid_size >= kMinGridBytes && m.grid_size % 32 == 0;
    // Decoded sizes are bounded by what the codec can expand to, so a
    // damaged size cannot ask for unbounded memory.
    if (r.codec == 0)
        ok = ok && m.grid_size == m.file_size;
    else
        ok = ok && m.file_size >= 8 && m.grid_size / kMaxExpansion <= m.file_size;
    if (!ok)
        fail(SVDAG_ERR_MALFORMED, path + ": grid '" + r.name + "' has inconsistent sizes (stored " +
                                      std::to_string(m.file_size) + ", decoded " +
                                      std::to_string(m.grid_size) + ")");
    if (m.grid_size > limit)
        fail(SVDAG_ERR_LIMIT_EXCEEDED,
             path + ": grid '" + r.name + "' decodes to " + bytes_text(double(m.grid_size)) +
                 ", above the limit of " + bytes_text(double(limit)) + " (max_memory)");
}

void NanoFile::read_at(uint64_t offset, void *out, size_t n, const char *what) {
    if (offset > size || n > size - offset)
        fail(SVDAG_ERR_TRUNCATED, path + ": the " + std::string(what) + " at byte " +
                                      std::to_string(offset) +
                                      " runs past the end of the file (truncated?)");
    in.clear();
    in.seekg(std::streamoff(offset));
    in.read(static_cast<char *>(out), std::streamsize(n));
    if (!in) fail(SVDAG_ERR_IO, path + ": read error");
}

const nanovdb::HostBuffer &NanoFile::decoded(size_t index) {
    if (buffers.size() < records.size()) buffers.resize(records.size());
    std::unique_ptr<nanovdb::HostBuffer> &slot = buffers[index];
    if (slot) return *slot;
    const Record &r = records[index];
    if (r.raw && r.meta.grid_size > limit)
        fail(SVDAG_ERR_LIMIT_EXCEEDED,
             path + ": the grid buffer of " + bytes_text(double(r.meta.grid_size)) +
                 " is above the limit of " + bytes_text(double(limit)) + " (max_memory)");
    slot = std::make_unique<nanovdb::HostBuffer>(nanovdb::HostBuffer::create(r.meta.grid_size));
    uint8_t *data = slot->data();
    const std::string gname = path + ": grid '" + r.name + "'";
    if (r.codec == 0) {
        read_at(r.data_offset, data, r.meta.grid_size, "grid");
        return *slot;
    }
    uint64_t at = r.data_offset;
    const uint64_t end = r.data_offset + r.meta.file_size;
    uint64_t residual = r.meta.grid_size;
    std::vector<uint8_t> packed;
    do {
        uint64_t stored = 0;
        if (end - at < 8) fail(SVDAG_ERR_TRUNCATED, gname + ": compressed data cut short");
        read_at(at, &stored, 8, "compressed block size");
        at += 8;
        if (stored > end - at)
            fail(SVDAG_ERR_MALFORMED, gname + ": a compressed block runs past the grid's data");
        packed.resize(stored);
        read_at(at, packed.data(), stored, "compressed block");
        at += stored;
        if (r.codec == 1) {
            uLongf produced = uLongf(residual);
            const int status = uncompress(data, &produced, packed.data(), uLong(stored));
            if (status != Z_OK || produced != residual)
                fail(SVDAG_ERR_MALFORMED,
                     gname + ": ZIP data does not decode (" + zError(status) + ")");
            residual = 0;
        } else {
            const uint64_t chunk = residual < kBloscChunk ? residual : kBloscChunk;
            size_t nbytes = 0, cbytes = 0, blocksize = 0;
            if (stored < BLOSC_MIN_HEADER_LENGTH)
                fail(SVDAG_ERR_MALFORMED, gname + ": BLOSC block too short");
            blosc_cbuffer_sizes(packed.data(), &nbytes, &cbytes, &blocksize);
            if (nbytes != chunk || cbytes > stored)
                fail(SVDAG_ERR_MALFORMED,
                     gname + ": BLOSC block sizes disagree with the grid record");
            const int count = blosc_decompress_ctx(packed.data(), data, size_t(chunk), 1);
            if (count < 0 || uint64_t(count) != chunk)
                fail(SVDAG_ERR_MALFORMED, gname + ": BLOSC data does not decode");
            data += chunk;
            residual -= chunk;
        }
    } while (residual > 0);
    return *slot;
}

std::vector<NanoFile::Grid> NanoFile::grids() {
    std::vector<Grid> out;
    for (size_t r = 0; r < records.size(); ++r) {
        const nanovdb::HostBuffer &buffer = decoded(r);
        const uint8_t *base = buffer.data();
        const uint64_t total = buffer.size();
        const std::string where =
            path + (records[r].raw ? std::string(": the grid buffer")
                                   : ": the record of grid '" + records[r].name + "'");
        uint64_t at = 0;
        while (at < total) {
            // Raw buffers may end in padding after the last grid.
            if (records[r].raw && total - at < kMinGridBytes) break;
            if (total - at < kMinGridBytes)
                fail(SVDAG_ERR_MALFORMED,
                     where + " ends " + std::to_string(total - at) + " bytes into a grid");
            const auto *data = reinterpret_cast<const nanovdb::GridData *>(base + at);
            if (!is_grid_magic(data->mMagic)) {
                if (records[r].raw && !out.empty()) break;
                fail(SVDAG_ERR_MALFORMED, where + ": no grid magic at byte " + std::to_string(at));
            }
            if (data->mVersion.getMajor() != kMajor)
                fail(SVDAG_ERR_UNSUPPORTED_VERSION,
                     where + ": NanoVDB grid version " + nanovdb_version_text(data->mVersion.id()));
            const uint64_t grid_size = data->mGridSize;
            if (grid_size < kMinGridBytes || grid_size % 32 != 0 || grid_size > total - at)
                fail(SVDAG_ERR_MALFORMED, where + ": grid " + std::to_string(out.size()) +
                                              " declares " + std::to_string(grid_size) +
                                              " bytes, of which " + std::to_string(total - at) +
                                              " are present");
            Grid g;
            g.record = r;
            g.offset = at;
            g.size = grid_size;
            g.data = data;
            g.name.assign(data->mGridName, strnlen(data->mGridName, sizeof data->mGridName));
            // The record names its (first) grid too; it wins when the grid
            // buffer's name was cut at 255 bytes.
            if (at == 0 && !records[r].raw && records[r].name.size() > g.name.size())
                g.name = records[r].name;
            out.push_back(g);
            at += grid_size;
        }
        // The grids' own counts are not checked against what is found: a
        // segment written from a handle of N grids gives each record one
        // grid that still says N, an fVDB batch puts all N in one record.
    }
    if (out.empty()) fail(SVDAG_ERR_MALFORMED, path + ": no NanoVDB grid found");
    return out;
}

} // namespace svdag_vdb
