/*
 * voxel_sink.cpp - the svdag side of the OpenVDB/NanoVDB -> svdag
 * conversions: places index-space voxels into the DAG's unsigned grid
 * (origin = bounding-box minimum), batches them into the builder, and
 * writes the world transform metadata of spec section 5.1.
 */
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <sstream>

#include "vdb_internal.h"

namespace svdag_vdb {

/* Voxels handed to the builder per call: bounds the staging buffers. */
static const size_t kBatch = size_t(1) << 16;

static std::string number_list(const double *values, size_t count) {
    std::string text;
    char buffer[40];
    for (size_t n = 0; n < count; ++n) {
        // %.17g reads back to the same binary64 (META-004); JSON-number
        // syntax as long as the value is finite, which the callers check.
        std::snprintf(buffer, sizeof buffer, "%.17g", values[n] == 0.0 ? 0.0 : values[n]);
        if (n) text += ' ';
        text += buffer;
    }
    return text;
}

VoxelSink::VoxelSink(const svdag_vdb_to_svdag_options &options, const Placement &placement,
                     const svdag_attribute_format &attribute)
    : options_(options), placement_(placement), batch_(kBatch) {
    int64_t extent = 1;
    for (int a = 0; a < 3; ++a) {
        if (placement.min[a] > placement.max[a])
            fail(SVDAG_ERR_NOT_FOUND, "the selected grid has no voxels");
        origin_[a] = placement.min[a];
        min_[a] = placement.min[a];
        max_[a] = placement.max[a];
        const int64_t e = int64_t(placement.max[a]) - placement.min[a] + 1;
        if (e > extent) extent = e;
    }
    uint32_t needed = 2;
    while (needed < 63 && (int64_t(1) << needed) < extent) ++needed;
    if (needed > 21) {
        std::ostringstream s;
        s << "the voxels span " << extent << " voxels along an axis; an svdag grid holds at most "
          << (1u << 21) << " (depth 21)";
        fail(SVDAG_ERR_LIMIT_EXCEEDED, s.str());
    }
    depth_ = needed;
    // A file svdag wrote records its own origin and depth: keep them when
    // the voxels fit, so the grid coordinates come back as they were.
    if (options.depth == 0 && placement.have_svdag_placement && placement.svdag_depth >= needed) {
        bool fits = true;
        for (int a = 0; a < 3; ++a) {
            const int64_t lo = placement.svdag_origin[a];
            fits = fits && placement.min[a] >= lo &&
                   int64_t(placement.max[a]) < lo + (int64_t(1) << placement.svdag_depth);
        }
        if (fits) {
            depth_ = placement.svdag_depth;
            for (int a = 0; a < 3; ++a) origin_[a] = placement.svdag_origin[a];
        }
    }
    if (options.depth != 0) {
        if (options.depth < needed) {
            std::ostringstream s;
            s << "the voxels span " << extent << " voxels along an axis, more than depth "
              << options.depth << " holds (" << (1u << options.depth) << "); depth " << needed
              << " or more is needed";
            fail(SVDAG_ERR_LIMIT_EXCEEDED, s.str());
        }
        depth_ = options.depth;
    }
    for (int a = 0; a < 16; ++a)
        if (!std::isfinite(placement.transform[a]))
            fail(SVDAG_ERR_UNSUPPORTED_FEATURE, "the grid transform has a non-finite entry");

    svdag_builder_options b{};
    b.struct_size = sizeof b;
    b.depth = depth_;
    b.counters = options.counters;
    b.attribute_mode = options.attribute_mode;
    if (options.counters != SVDAG_COUNTERS_NONE) b.attribute = attribute;
    b.thread_count = options.thread_count;
    if (options.progress) {
        b.progress = forward_progress;
        b.progress_user = const_cast<svdag_vdb_to_svdag_options *>(&options);
    }
    attribute_size_ = attribute_size(b.attribute);
    const svdag_result r = svdag_builder_create(&b, &builder_);
    if (r != SVDAG_OK) fail_svdag(r, nullptr, "creating the svdag builder");
    xyz_.resize(3 * batch_);
    attributes_.resize(batch_ * attribute_size_);
}

VoxelSink::~VoxelSink() { svdag_builder_destroy(builder_); }

void VoxelSink::out_of_placement(int32_t i, int32_t j, int32_t k) {
    std::ostringstream s;
    s << "voxel (" << i << ", " << j << ", " << k << ") lies outside the grid's bounding box";
    fail(SVDAG_ERR_MALFORMED, s.str());
}

void VoxelSink::flush() {
    if (pending_ == 0) return;
    const svdag_result r = svdag_builder_add_voxels(
        builder_, 0, xyz_.data(), attribute_size_ ? attributes_.data() : nullptr, pending_);
    if (r != SVDAG_OK) fail_svdag(r, nullptr, "adding voxels");
    added_ += pending_;
    pending_ = 0;
}

void VoxelSink::write(const char *out_path, const SourceDescription &source,
                      svdag_vdb_convert_stats *stats) {
    flush();
    if (added_ == 0) {
        std::string text = "grid '" + source.grid_name + "': the selection holds no voxels";
        if (source.voxels == "threshold")
            text += " (every active value is at or below the threshold)";
        if (source.voxels == "surface") text += " (no sign change between neighbouring voxels)";
        fail(SVDAG_ERR_NOT_FOUND, text);
    }
    svdag_result r = svdag_builder_set_origin(builder_, origin_[0], origin_[1], origin_[2]);
    if (r != SVDAG_OK) fail_svdag(r, nullptr, "setting the origin");
    auto set = [&](const char *key, const std::string &value) {
        if (value.empty()) return;
        const svdag_result m = svdag_builder_set_metadata(builder_, key, value.c_str());
        if (m != SVDAG_OK) fail_svdag(m, nullptr, std::string("setting metadata ") + key);
    };
    set("svdag.generator", std::string("svdag_openvdb ") + svdag_version_string());
    set("svdag.source", source.source_name);
    set("svdag.grid_name", source.grid_name);
    set("svdag.transform", number_list(placement_.transform, 16));
    set("svdag.voxel_size", number_list(placement_.voxel_size, 3));
    set("openvdb.grid_class", source.grid_class);
    set("openvdb.voxels", source.voxels);
    if (attribute_size_) set("openvdb.attribute_grid", source.attribute_grid);

    svdag_error error;
    std::memset(&error, 0, sizeof error);
    // The caller's write options (NULL: the defaults) are checked by
    // libsvdag, by the same rule as the converter's own.
    r = svdag_builder_write_file(builder_, options_.write, out_path, &error);
    if (r != SVDAG_OK) fail_svdag(r, &error, out_path);
    if (stats) {
        svdag_build_stats b{};
        b.struct_size = sizeof b;
        if (svdag_builder_stats(builder_, &b) == SVDAG_OK) stats->voxel_count = b.voxel_count;
        stats->depth = depth_;
        std::memcpy(stats->origin, origin_, sizeof origin_);
    }
}

} // namespace svdag_vdb
