/*
 * vdb_internal.h - what the converter's translation units share. Nothing
 * here includes OpenVDB or NanoVDB: those headers stay in vdb_read.cpp,
 * vdb_write.cpp and nvdb_read.cpp, because they compile slowly.
 */
#ifndef SVDAG_VDB_INTERNAL_H
#define SVDAG_VDB_INTERNAL_H

#include <cstdint>
#include <cstring>
#include <exception>
#include <functional>
#include <string>
#include <vector>

#include "svdag.h"
#include "svdag_openvdb.h"

namespace svdag_vdb {

/* Every failure inside the converter is thrown as this and turned into an
 * svdag_vdb_error at the C boundary (guarded()). */
struct Failure : std::exception {
    svdag_vdb_result code;
    std::string message;
    svdag_error svdag;
    Failure(svdag_vdb_result c, std::string m);
    const char *what() const noexcept override { return message.c_str(); }
};

[[noreturn]] void fail(svdag_vdb_result code, const std::string &message);
/* A libsvdag failure, with the library's error when it filled one. */
[[noreturn]] void fail_svdag(svdag_result result, const svdag_error *error,
                             const std::string &context);

/* Runs body, mapping exceptions to results; fills out_error on failure.
 * what names the operation for unexpected exceptions. */
svdag_vdb_result guarded(svdag_vdb_error *out_error, const char *what,
                         const std::function<void()> &body);

enum class FileKind { OpenVDB, NanoVDB };
/* Reads the first bytes of path: SVDAG_VDB_ERR_IO when it cannot be read,
 * SVDAG_VDB_ERR_NOT_VDB when neither magic matches. */
FileKind sniff_file(const char *path);

uint64_t file_size_of(const char *path);
std::string base_name(const std::string &path);
double now_seconds();

/* One grid of a listing, owning its strings. */
struct GridEntry {
    std::string name;         /* as the user selects it ("density")        */
    std::string unique_name;  /* OpenVDB: "density[1]"; NanoVDB: ""         */
    std::string type;
    std::string value_type;
    std::string codec;
    svdag_vdb_grid_class grid_class = SVDAG_VDB_CLASS_UNKNOWN;
    bool can_be_color = false;
    bool can_be_scalar = false;
    uint64_t active_voxel_count = UINT64_MAX;
    int32_t bbox_min[3] = {1, 1, 1};
    int32_t bbox_max[3] = {0, 0, 0};
    bool transform_is_linear = true;
    double voxel_size[3] = {1, 1, 1};
    double transform[16] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
    uint64_t file_index = 0;  /* NanoVDB: grid number in the file          */
};

/* Selects a grid as svdag_openvdb.h's "Grid selection" says. role is
 * "grid", "color grid" or "scalar grid" for the message. */
size_t select_grid(const std::vector<GridEntry> &grids, const char *name, uint32_t index,
                   const char *role, const std::string &path);

/* Walks a .vdb file's header and grid-descriptor table and fails with
 * SVDAG_VDB_ERR_CORRUPT when a grid's bytes run past the end of the file
 * (vdb_layout.cpp; OpenVDB itself does not notice truncation). */
void check_vdb_layout(const std::string &path);

void list_openvdb(const std::string &path, std::vector<GridEntry> &out);
void list_nanovdb(const std::string &path, std::vector<GridEntry> &out);

/* Placement of the converted voxels: their index-space bounding box (a
 * superset is fine) and the grid's transform. */
struct Placement {
    int32_t min[3];
    int32_t max[3];
    double transform[16];
    double voxel_size[3];
};

struct SourceDescription {
    std::string source_name;  /* file name for svdag.source */
    std::string grid_name;
    std::string grid_class;   /* "level set", "fog volume", "" */
    std::string voxels;       /* "surface", "active", "threshold" */
    std::string attribute_grid;
};

/* Collects voxels in index space and writes the .svdag: creates the
 * builder from the placement (origin = placement min), takes voxels in
 * batches, sets the metadata and writes atomically. */
class VoxelSink {
public:
    VoxelSink(const svdag_vdb_to_svdag_options &options, const Placement &placement,
              const svdag_attribute_format &attribute);
    ~VoxelSink();
    VoxelSink(const VoxelSink &) = delete;
    VoxelSink &operator=(const VoxelSink &) = delete;

    /* attribute: attribute_size bytes, or nullptr without attributes. */
    void add(int32_t i, int32_t j, int32_t k, const void *attribute) {
        if (pending_ == batch_) flush();
        uint32_t *c = &xyz_[3 * pending_];
        c[0] = static_cast<uint32_t>(static_cast<int64_t>(i) - origin_[0]);
        c[1] = static_cast<uint32_t>(static_cast<int64_t>(j) - origin_[1]);
        c[2] = static_cast<uint32_t>(static_cast<int64_t>(k) - origin_[2]);
        if (attribute_size_ && attribute)
            std::memcpy(&attributes_[pending_ * attribute_size_], attribute, attribute_size_);
        ++pending_;
        check_bounds(i, j, k);
    }
    uint64_t count() const { return added_ + pending_; }
    void write(const char *out_path, const SourceDescription &source,
               svdag_vdb_convert_stats *stats);
    uint32_t depth() const { return depth_; }
    const int32_t *origin() const { return origin_; }

private:
    void flush();
    void check_bounds(int32_t i, int32_t j, int32_t k) {
        if (i < min_[0] || j < min_[1] || k < min_[2] || i > max_[0] || j > max_[1] ||
            k > max_[2])
            out_of_placement(i, j, k);
    }
    [[noreturn]] void out_of_placement(int32_t i, int32_t j, int32_t k);

    svdag_builder *builder_ = nullptr;
    const svdag_vdb_to_svdag_options &options_;
    Placement placement_;
    int32_t origin_[3];
    int32_t min_[3], max_[3];
    uint32_t depth_ = 0;
    size_t attribute_size_ = 0;
    size_t batch_;
    size_t pending_ = 0;
    uint64_t added_ = 0;
    std::vector<uint32_t> xyz_;
    std::vector<uint8_t> attributes_;
};

/* Bytes per element of an attribute format. */
size_t attribute_size(const svdag_attribute_format &format);

/* Linear [0,1] to an 8-bit sRGB code, and back. */
uint8_t linear_to_srgb8(double linear);
float srgb8_to_linear(uint8_t code);

/* Builder progress forwarded to the converter's callback. */
void forward_progress(void *user, const char *stage, uint64_t done, uint64_t total);

/* The conversions themselves (vdb_read.cpp, nvdb_read.cpp, vdb_write.cpp). */
void openvdb_to_svdag(const char *in_path, const char *out_path,
                      const svdag_vdb_to_svdag_options &options, svdag_vdb_convert_stats *stats);
void nanovdb_to_svdag(const char *in_path, const char *out_path,
                      const svdag_vdb_to_svdag_options &options, svdag_vdb_convert_stats *stats);
void reader_to_openvdb(const svdag_reader *reader, const char *out_path,
                       const svdag_svdag_to_vdb_options &options, svdag_vdb_convert_stats *stats);

} // namespace svdag_vdb

/* The list handle of the C API. */
struct svdag_vdb_grid_list {
    std::vector<svdag_vdb::GridEntry> entries;
    std::vector<svdag_vdb_grid_info> infos;
};

#endif
