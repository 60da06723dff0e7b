// part_geometry.hpp - one part's triangles in its own voxel space, ready for
// rasterization (TriangleSetup) and for Embree's point queries, with the
// references back to the source meshes that color transfer needs.
#pragma once

#include <cstdint>
#include <vector>

#include "scene.hpp"

namespace svdag_mesh_impl {

struct PartGeometry {
    uint32_t depth = 0;
    uint32_t resolution = 0;
    // 9 floats per triangle (three voxel-space vertices), plus 4 floats of
    // padding at the end: Embree reads vertices with 16-byte loads.
    std::vector<float> vertices;
    std::vector<uint32_t> mesh_of;  // source mesh per triangle
    std::vector<uint32_t> first_of; // first index (into Mesh::indices) per triangle
    std::vector<float> lod;         // texture level of detail for one voxel
    size_t triangle_count() const { return mesh_of.size(); }
    const float *triangle(size_t t) const { return &vertices[t * 9]; }
};

} // namespace svdag_mesh_impl
