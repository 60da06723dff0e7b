// light_field.hpp - a baked light field in memory (svdag_sg_light_field):
// the voxels, their surface points and materials, R x R radiance texels per
// voxel and optionally the visibility texels.
#pragma once

#include <vector>

#include "common.hpp"
#include "octahedral.hpp"
#include "svdag_sg_pipeline.h"

struct svdag_sg_light_field {
    uint32_t depth = 0;
    uint32_t directions = 0;
    uint64_t voxel_count = 0;
    double world_min[3] = {0, 0, 0};
    double voxel_size = 1;
    uint32_t passes = 0, samples = 0, diffuse_samples = 0, bounces = 0, visibility_samples = 0;
    uint64_t seed = 0;
    // Sharpness of the kernel the visibility was pre-convolved with.
    float visibility_sharpness = 0;
    std::vector<uint32_t> xyz;              // 3 per voxel, Morton order
    std::vector<svdag_sg_surface> surfaces; // per voxel
    std::vector<float> radiance;            // voxel x texel x 3
    std::vector<float> visibility;          // voxel x texel, or empty
    svdag_sg_impl::OctMap oct;

    uint32_t texel_count() const { return directions * directions; }
    const float *voxel_radiance(uint64_t v) const {
        return &radiance[size_t(v) * texel_count() * 3];
    }
    const float *voxel_visibility(uint64_t v) const {
        return visibility.empty() ? nullptr : &visibility[size_t(v) * texel_count()];
    }
};

namespace svdag_sg_impl {

// Visibility kernel sharpness of the bake (kept in the stream as well).
constexpr float kVisibilitySharpness = 8.0f;

} // namespace svdag_sg_impl
