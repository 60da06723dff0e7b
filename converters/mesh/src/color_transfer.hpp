// color_transfer.hpp - the color (and normal) of the surface inside a voxel:
// closest surface points found with Embree's point query from sample points
// spread over the voxel, texture looked up at the interpolated UV with the
// level of detail of the sample's footprint, averaged in linear light.
#pragma once

#include <cstdint>

#include <embree3/rtcore.h>

#include "part_geometry.hpp"

namespace svdag_mesh_impl {

struct ColorOptions {
    uint32_t samples = 4;
    bool normals = false;
    bool linear = false;
    bool embree = false; // all samples through Embree instead of the overlap lists
};

class ColorTransfer {
  public:
    // Builds the part's Embree scene (when options.embree). device must
    // outlive this object.
    ColorTransfer(RTCDevice device, const svdag_mesh_scene &scene, const PartGeometry &part,
                  const ColorOptions &options);
    ~ColorTransfer();
    ColorTransfer(const ColorTransfer &) = delete;
    ColorTransfer &operator=(const ColorTransfer &) = delete;
    bool ok() const { return ok_; }

    // Writes the attribute of voxel (x, y, z) (3 or 6 bytes). fallback_triangle
    // is a triangle known to overlap the voxel, used when no query lands
    // inside it. Thread-safe. Returns true when the fallback was used.
    bool voxel_attribute(uint32_t x, uint32_t y, uint32_t z, uint32_t fallback_triangle,
                         uint8_t *out, uint64_t *queries) const;
    // The same from the triangles known to overlap the voxel (candidates):
    // the closest point of each sample among them, no BVH traversal.
    bool voxel_attribute_overlap(uint32_t x, uint32_t y, uint32_t z, const uint32_t *candidates,
                                 size_t candidate_count, uint8_t *out) const;
    bool uses_embree() const { return options_.embree; }

    // Linear RGBA of triangle t at barycentric (b1, b2) (weights of vertices 1 and 2).
    void surface_color(uint32_t t, float b1, float b2, float out[4]) const;
    void surface_normal(uint32_t t, float b1, float b2, float out[3]) const;

  private:
    void add_sample(uint32_t t, float b1, float b2, float sum[4], float nsum[3]) const;
    bool finish(float sum[4], float nsum[3], uint32_t accepted, uint8_t *out) const;
    const svdag_mesh_scene &scene_;
    const PartGeometry &part_;
    ColorOptions options_;
    RTCScene rtc_scene_ = nullptr;
    bool ok_ = false;
    float sample_offsets_[64][3];
};

} // namespace svdag_mesh_impl
