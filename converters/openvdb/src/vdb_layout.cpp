/*
 * vdb_layout.cpp - checks the outer layout of a .vdb file before OpenVDB
 * reads it.
 *
 * OpenVDB 10 does not notice a truncated file: io::File reads past the end
 * of its stream without checking and returns grids with fewer (or no)
 * voxels. The file's header, metadata and grid-descriptor table give every
 * grid's byte range, so walking them (as File::readGridDescriptors does)
 * and comparing with the file size finds truncation exactly. Layout, as
 * written by io::Archive (file format 211-224):
 *   int64 magic, u32 file version, u32 u32 library version (>= 211),
 *   u8 has-grid-offsets (>= 212), u8 compressed (220..221),
 *   36-byte ASCII UUID (>= 218; 16 bytes before), MetaMap,
 *   i32 grid count, then per grid a descriptor: string unique name,
 *   string type, string instance parent (>= 216), i64 grid, block and
 *   end positions; the next descriptor starts at the end position.
 * A MetaMap is a u32 count and per entry string name, string type, u32
 * size and the value bytes; a string is a u32 length and its bytes.
 * Each grid's stream, at its grid position, begins with a u32 compression
 * (>= 222), the grid's own MetaMap and the transform (a string naming the
 * map type, then the map); its topology and leaf blocks follow. The
 * grid's MetaMap and the map name are walked too, bounded by the grid's
 * block position: OpenVDB allocates what their lengths say (a mutated
 * length of 3.5 GB took minutes to fill before anything failed).
 */
#include <cstring>
#include <fstream>
#include <sstream>

#include "vdb_internal.h"

namespace svdag_vdb {

namespace {

struct LayoutReader {
    std::ifstream in;
    std::string path;
    uint64_t size;
    uint64_t at = 0;

    LayoutReader(const std::string &p, uint64_t s) : in(p, std::ios::binary), path(p), size(s) {
        if (!in) fail(SVDAG_ERR_IO, path + ": cannot open: " + std::strerror(errno));
    }
    [[noreturn]] void truncated(const std::string &what) {
        fail(SVDAG_ERR_TRUNCATED, path + ": truncated or damaged OpenVDB file: " + what +
                                      " at byte " + std::to_string(at) + " runs past its end (" +
                                      std::to_string(size) + " bytes)");
    }
    void bytes(void *out, uint64_t n, const char *what) {
        if (n > size - at) truncated(what);
        in.read(static_cast<char *>(out), std::streamsize(n));
        if (!in) fail(SVDAG_ERR_IO, path + ": read error");
        at += n;
    }
    void skip(uint64_t n, const char *what) {
        if (n > size - at) truncated(what);
        at += n;
        in.seekg(std::streamoff(at));
    }
    /* Walks a MetaMap whose bytes end before limit. */
    void metadata(uint64_t limit, const std::string &owner) {
        const uint64_t saved = size;
        size = limit; // every read below is bounded by the owner's bytes
        const uint32_t entries = u32(("the metadata of " + owner).c_str());
        for (uint32_t e = 0; e < entries; ++e) {
            string("a metadata name");
            string("a metadata type");
            skip(u32("a metadata value"), "a metadata value");
        }
        size = saved;
    }
    uint32_t u32(const char *what) {
        uint32_t v;
        bytes(&v, 4, what);
        return v;
    }
    int64_t i64(const char *what) {
        int64_t v;
        bytes(&v, 8, what);
        return v;
    }
    std::string string(const char *what) {
        const uint32_t n = u32(what);
        if (n > size - at) truncated(what);
        std::string s(n, '\0');
        bytes(&s[0], n, what);
        return s;
    }
};

} // namespace

void check_vdb_layout(const std::string &path) {
    LayoutReader r(path, file_size_of(path.c_str()));
    r.i64("the magic number");
    const uint32_t version = r.u32("the file version");
    if (version < 211) return; // too old to have a descriptor table we walk
    r.u32("the library version");
    r.u32("the library version");
    uint8_t has_offsets = 1;
    if (version >= 212) r.bytes(&has_offsets, 1, "the grid-offset flag");
    if (version >= 220 && version < 222) r.skip(1, "the compression flag");
    r.skip(version >= 218 ? 36 : 16, "the UUID");
    const uint32_t entries = r.u32("the file metadata");
    for (uint32_t e = 0; e < entries; ++e) {
        r.string("a metadata name");
        r.string("a metadata type");
        r.skip(r.u32("a metadata value"), "a metadata value");
    }
    if (!has_offsets) return; // written as a stream: OpenVDB reads it sequentially
    const uint32_t grids = r.u32("the grid count");
    if (int32_t(grids) < 0) fail(SVDAG_ERR_MALFORMED, path + ": negative grid count");
    for (uint32_t g = 0; g < grids; ++g) {
        const uint64_t descriptor = r.at;
        std::string name = r.string("a grid descriptor");
        const size_t separator = name.find('\x1e');
        if (separator != std::string::npos) name.resize(separator);
        r.string("a grid type");
        if (version >= 216) r.string("a grid instance name");
        const int64_t grid_pos = r.i64("a grid position");
        const int64_t block_pos = r.i64("a grid position");
        const int64_t end_pos = r.i64("a grid position");
        if (grid_pos < int64_t(descriptor) || block_pos < grid_pos || end_pos < block_pos)
            fail(SVDAG_ERR_MALFORMED,
                 path + ": grid '" + name + "' has inconsistent byte positions");
        if (uint64_t(end_pos) > r.size) {
            std::ostringstream s;
            s << path << ": truncated OpenVDB file: grid '" << name << "' ends at byte " << end_pos
              << " but the file has " << r.size << " bytes";
            fail(SVDAG_ERR_TRUNCATED, s.str());
        }
        // The grid's own metadata and its map's name, before the blocks.
        r.at = uint64_t(grid_pos);
        r.in.clear();
        r.in.seekg(std::streamoff(r.at));
        const uint64_t file_size = r.size;
        r.size = uint64_t(block_pos);
        if (version >= 222) r.skip(4, "a grid's compression flags");
        r.size = file_size;
        r.metadata(uint64_t(block_pos), "grid '" + name + "'");
        if (version >= 219) { // transforms named by their map type
            const uint64_t map_at = r.at;
            r.size = uint64_t(block_pos);
            const std::string map = r.string("a grid's transform");
            r.size = file_size;
            if (map.size() > 64 || map.find("Map") == std::string::npos) {
                std::ostringstream s;
                s << path << ": grid '" << name << "' has no valid transform at byte " << map_at
                  << " (damaged OpenVDB file)";
                fail(SVDAG_ERR_MALFORMED, s.str());
            }
        }
        r.at = uint64_t(end_pos);
        r.in.clear();
        r.in.seekg(std::streamoff(r.at));
    }
}

} // namespace svdag_vdb
