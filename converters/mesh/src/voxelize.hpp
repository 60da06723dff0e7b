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
    std::vector<uint32_t> meshes;  // indices into scene.meshes
};

std::vector<PartSpec> part_specs(const svdag_mesh_scene &scene, svdag_mesh_parts mode);

// Grid placement of the whole scene at 2^depth: world_min and voxel size.
void fit_grid(const svdag_mesh_scene &scene, uint32_t depth, double world_min[3], double *voxel_size);

svdag_result voxelize_scene(const svdag_mesh_scene &scene, const svdag_mesh_voxelize_options &options,
                            svdag_mesh_voxel_sink sink, void *sink_user, svdag_mesh_stats *stats,
                            svdag_error *error);

}  // namespace svdag_mesh_impl
