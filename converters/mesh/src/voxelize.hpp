// voxelize.hpp - the voxelization driver shared by the C API: parts, grid
// placement, the per-part brick pipeline and the point-cloud splatter.
#pragma once

#include <string>
#include <vector>

#include "scene.hpp"
#include "svdag_mesh.h"

namespace svdag_mesh_impl {

struct PartSpec {
    std::string name;
    std::vector<uint32_t> meshes; // indices into scene.meshes
};

std::vector<PartSpec> part_specs(const svdag_mesh_scene &scene, svdag_mesh_parts mode);

// Grid placement of the whole scene at 2^depth: world_min and voxel size.
void fit_grid(const svdag_mesh_scene &scene, uint32_t depth, double world_min[3],
              double *voxel_size);

// Memory per unit of work, for the estimate and for the guards that enforce
// max_memory while the work runs: a voxel held by the builder (coordinates,
// sort key and scratch, measured: about 20 bytes at 57 M voxels) plus its
// attribute; a (brick, triangle) pair while binning and sorting (it is held
// twice when the per-thread lists are joined).
constexpr uint64_t kBytesPerVoxel = 24;
constexpr uint64_t kBytesPerPair = 32;

// The memory bound of max_memory: 0 means half of the physical memory.
uint64_t memory_limit(uint64_t max_memory);

struct WorkEstimate {
    double voxels = 0; // expected voxels, all parts
    double pairs = 0;  // expected (brick, triangle) pairs of the largest part
    double bytes = 0;  // expected peak memory
};
WorkEstimate estimate_work(const svdag_mesh_scene &scene,
                           const svdag_mesh_voxelize_options &options);

svdag_result voxelize_scene(const svdag_mesh_scene &scene,
                            const svdag_mesh_voxelize_options &options, svdag_mesh_voxel_sink sink,
                            void *sink_user, svdag_mesh_stats *stats, svdag_error *error);

} // namespace svdag_mesh_impl
