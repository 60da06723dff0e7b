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
 * svdag_error at the C boundary (guarded()). error is libsvdag's own when
 * the failure came from it (rule and offset set), else only result and
 * message are meaningful. */
struct Failure : std::exception {
    svdag_error error;
    Failure(svdag_result code, const std::string &message);
    const char *what() const noexcept override { return error.message; }
};

[[noreturn]] void fail(svdag_result code, const std::string &message);
/* A libsvdag failure, with the library's error when it filled one. */
[[noreturn]] void fail_svdag(svdag_result result, const svdag_error *error,
                             const std::string &context);

/* Runs body, mapping exceptions to results; fills out_error on failure.
 * what names the operation for unexpected exceptions. */
svdag_result guarded(svdag_error *out_error, const char *what, const std::function<void()> &body);

/* Hands what a conversion drops to the caller's report callback and
 * counts it. */
class Reporter {
  public:
    Reporter(svdag_vdb_report_fn fn, void *user, svdag_vdb_convert_stats *stats)
        : fn_(fn), user_(user), stats_(stats) {}
    void dropped(svdag_vdb_dropped_kind kind, const std::string &name, const std::string &message);
    uint32_t count() const { return count_; }

  private:
    svdag_vdb_report_fn fn_;
    void *user_;
    svdag_vdb_convert_stats *stats_;
    uint32_t count_ = 0;
};

/* max_memory 0: half of the machine's physical memory. */
uint64_t default_max_memory();
inline uint64_t memory_limit(uint64_t max_memory) {
    return max_memory ? max_memory : default_max_memory();
}

/* "1.5 GiB" for messages. */
std::string bytes_text(double bytes);

/* Builder bytes per voxel (coordinates, sort key, scratch) on top of the
 * attribute, as measured for svdag_builder_add_voxels. */
constexpr uint64_t kBuilderBytesPerVoxel = 24;
/* Fails with SVDAG_ERR_LIMIT_EXCEEDED when expanding `voxels` voxels for the
 * builder needs more than max_memory (UINT64_MAX: no limit). */
void check_voxel_budget(uint64_t voxels, size_t attribute_bytes, uint64_t max_memory,
                        const std::string &what);

enum class FileKind {
    OpenVDB,
    NanoVDB
};
/* Reads the first bytes of path: SVDAG_ERR_IO when it cannot be read,
 * SVDAG_ERR_MALFORMED when neither magic matches. */
FileKind sniff_file(const char *path);

uint64_t file_size_of(const char *path);
std::string base_name(const std::string &path);
double now_seconds();

/* One grid of a listing, owning its strings. */
struct GridEntry {
    std::string name;        /* as the user selects it ("density")        */
    std::string unique_name; /* OpenVDB: "density[1]"; NanoVDB: ""         */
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
    uint64_t file_index = 0; /* NanoVDB: grid number in the file          */
    uint64_t point_count = 0;
    std::string role; /* svdag_role metadata of files svdag wrote   */
};

/* Selects a grid as svdag_openvdb.h's "Grid selection" says; by_index
 * ignores the name. role is "grid", "color grid" or "scalar grid" for the
 * message. */
size_t select_grid(const std::vector<GridEntry> &grids, const char *name, uint32_t index,
                   bool by_index, const char *role, const std::string &path);
/* Whether a name or an index was given for a role. */
inline bool chosen(const char *name, bool by_index) { return by_index || (name && *name); }

/* The geometry grid when the caller chose none: the one a file written by
 * svdag_vdb_from_svdag_file marks as geometry, else the first. */
size_t default_geometry_grid(const std::vector<GridEntry> &grids);

/* The command-line options that choose grid g for a role, e.g.
 * "--scalar-grid z --scalar-grid-index 2" or "--color-grid-index 5" (for
 * messages; option is "--grid", "--color-grid" or "--scalar-grid"). */
std::string pick_option(const std::vector<GridEntry> &grids, size_t g, const char *option);

/* Reports every grid of the file other than those used. */
void report_unused_grids(Reporter &reporter, const std::vector<GridEntry> &grids,
                         const std::vector<size_t> &used, const std::string &path);

/* Names that say a Vec3 grid holds colors (Cd, color, colour, rgb, albedo,
 * diffuse, in any case). */
bool is_color_name(const std::string &name);

/* Walks a .vdb file's header and grid-descriptor table and fails with
 * SVDAG_ERR_TRUNCATED / SVDAG_ERR_MALFORMED when a grid's bytes run past
 * the end of the file (vdb_layout.cpp; OpenVDB itself does not notice
 * truncation). */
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
    /* A file written by svdag_vdb_from_svdag_file records the svdag file's
     * origin and depth: used when the voxels fit in them (an exact round
     * trip of the grid coordinates). */
    bool have_svdag_placement = false;
    int32_t svdag_origin[3] = {0, 0, 0};
    uint32_t svdag_depth = 0;
};

struct SourceDescription {
    std::string source_name; /* file name for svdag.source */
    std::string grid_name;
    std::string grid_class; /* "level set", "fog volume", "" */
    std::string voxels;     /* "surface", "active", "threshold" */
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
        if (i < min_[0] || j < min_[1] || k < min_[2] || i > max_[0] || j > max_[1] || k > max_[2])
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
                       const svdag_vdb_from_svdag_options &options, svdag_vdb_convert_stats *stats);

} // namespace svdag_vdb

/* The list handle of the C API. */
struct svdag_vdb_grid_list {
    std::vector<svdag_vdb::GridEntry> entries;
    std::vector<svdag_vdb_grid_info> infos;
};

#endif
