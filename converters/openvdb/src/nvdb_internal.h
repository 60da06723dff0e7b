/*
 * nvdb_internal.h - what the NanoVDB translation units share: the file
 * layer (nvdb_file.cpp) and the grid types and traversal (nvdb_read.cpp).
 * NanoVDB's headers are those of Debian's OpenVDB 10 (NanoVDB 32.4); the
 * node layouts of later versions are described in nvdb_read.cpp.
 */
#ifndef SVDAG_NVDB_INTERNAL_H
#define SVDAG_NVDB_INTERNAL_H

#include <cstdint>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include <nanovdb/NanoVDB.h>
#include <nanovdb/util/HostBuffer.h>

#include "vdb_internal.h"

namespace svdag_vdb {

constexpr uint64_t kMagicNumber = 0x304244566f6e614eULL; // "NanoVDB0": grids and files
constexpr uint64_t kMagicGrid = 0x314244566f6e614eULL;   // "NanoVDB1": grids (32.6+)
constexpr uint64_t kMagicFile = 0x324244566f6e614eULL;   // "NanoVDB2": files (32.6+)
constexpr uint32_t kMajor = 32;
/* GridData (672 bytes) and TreeData (64): the least a grid can be. */
constexpr uint64_t kMinGridBytes = 672 + 64;

#pragma pack(push, 1)
struct RawHeader {
    uint64_t magic;
    uint32_t version;
    uint16_t grid_count;
    uint16_t codec;
};
struct RawMeta {
    uint64_t grid_size, file_size, name_key, voxel_count;
    uint32_t grid_type, grid_class;
    double world_bbox[6];
    int32_t index_bbox[6];
    double voxel_size[3];
    uint32_t name_size;
    uint32_t node_count[4];
    uint32_t tile_count[3];
    uint16_t codec;
    uint16_t padding;
    uint32_t version;
};
#pragma pack(pop)
static_assert(sizeof(RawHeader) == 16, "NanoVDB segment header is 16 bytes");
static_assert(sizeof(RawMeta) == 176, "NanoVDB grid record is 176 bytes");
static_assert(sizeof(nanovdb::GridData) == 672, "NanoVDB GridData is 672 bytes");

std::string nanovdb_version_text(uint32_t version);

class NanoFile {
  public:
    /* A grid record of a segment (or the whole file, for a raw buffer). */
    struct Record {
        RawMeta meta;
        std::string name;
        uint16_t codec = 0;
        uint64_t data_offset = 0;
        bool raw = false;
    };
    /* One grid inside a decoded record; data points into the buffer, which
     * lives as long as the file object. Only its size, magic and version
     * are checked here; nodes are validated before they are read. */
    struct Grid {
        size_t record = 0;
        uint64_t offset = 0;
        uint64_t size = 0;
        std::string name;
        const nanovdb::GridData *data = nullptr;
    };

    /* Parses the layout; every decoded record must fit in memory_limit. */
    NanoFile(const std::string &path, uint64_t memory_limit);
    /* Every grid of every record, in file order (decodes the records). */
    std::vector<Grid> grids();

    std::string path;
    std::vector<Record> records;

  private:
    void parse_segments();
    void parse_raw();
    void check_sizes(const Record &record) const;
    void read_at(uint64_t offset, void *out, size_t n, const char *what);
    const nanovdb::HostBuffer &decoded(size_t record);

    std::ifstream in;
    uint64_t size = 0;
    uint64_t limit;
    std::vector<std::unique_ptr<nanovdb::HostBuffer>> buffers;
};

} // namespace svdag_vdb

#endif
