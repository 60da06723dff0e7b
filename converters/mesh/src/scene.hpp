// scene.hpp - the importer's in-memory scene: world-space triangles with
// their materials, decoded textures, or a colored point cloud. Everything the
// loaders (Assimp, the PLY point reader) produce and the voxelizer reads.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "svdag.h"
#include "svdag_mesh.h"
#include "texture.hpp"

namespace svdag_mesh_impl {

struct Material {
    std::string name;
    float base_color[4] = {1, 1, 1, 1}; // linear
    int texture = -1;                   // index into Scene::textures, -1: none
    uint32_t uv_set = 0;
    WrapMode wrap_u = WrapMode::Repeat, wrap_v = WrapMode::Repeat;
    // Physically based parameters (svdag_mesh_surface_at): glTF's
    // roughnessFactor and metallicFactor, multiplied by the G and B channels
    // of the metallic-roughness texture (linear, same UV set as the base
    // color). Sources without them: roughness 1, metallic 0, pbr false.
    float roughness = 1.0f, metallic = 0.0f;
    int metal_rough_texture = -1;
    bool pbr = false;
    // False for the placeholder of a file that has no material at all (an
    // OBJ without MTL: Assimp's "DefaultMaterial").
    bool from_source = true;
};

// One mesh instance (a mesh under one scene-graph node), in world space.
struct Mesh {
    std::string name;
    uint32_t material = 0;
    std::vector<float> positions;  // 3 per vertex, world space
    std::vector<float> uvs;        // 2 per vertex (image v down), or empty
    std::vector<float> colors;     // 4 per vertex, linear, or empty
    std::vector<float> normals;    // 3 per vertex, world space, or empty
    std::vector<uint32_t> indices; // 3 per usable triangle
};

struct PointCloud {
    std::vector<float> positions; // 3 per point
    std::vector<uint8_t> colors;  // 3 per point, sRGB, or empty
};

} // namespace svdag_mesh_impl

struct svdag_mesh_scene {
    std::vector<svdag_mesh_impl::Mesh> meshes;
    std::vector<svdag_mesh_impl::Material> materials;
    std::vector<svdag_mesh_impl::Texture> textures;
    svdag_mesh_impl::PointCloud points;
    bool is_point_cloud = false;
    uint64_t degenerate_count = 0;
    uint32_t missing_texture_count = 0;
    double bounds_min[3] = {0, 0, 0}, bounds_max[3] = {0, 0, 0};
    std::vector<std::string> warnings;
};

namespace svdag_mesh_impl {

// Fills error (may be NULL) and returns result.
svdag_result fail(svdag_error *error, svdag_result result, const char *format, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;

// Loaders. Both fill scene completely or return an error.
svdag_result load_with_assimp(const std::string &path, const svdag_mesh_load_options &options,
                              svdag_mesh_scene &scene, svdag_error *error);
// PLY, a point cloud or a mesh (load_ply_points.cpp, load_ply_mesh.cpp).
svdag_result load_ply(const std::string &path, const svdag_mesh_load_options &options,
                      svdag_mesh_scene &scene, svdag_error *error);
struct PlyHeader;
svdag_result load_ply_mesh(const std::vector<uint8_t> &data, const PlyHeader &header,
                           const std::string &path, const svdag_mesh_load_options &options,
                           svdag_mesh_scene &scene, svdag_error *error);

void compute_bounds(svdag_mesh_scene &scene);

// OBJ: warns about each `mtllib` library that is missing and each `usemtl`
// material no library defines (Assimp reads on with a default material and
// says nothing).
void check_obj_libraries(const std::string &path, const std::string &dir,
                         std::vector<std::string> &warnings);

// Reads a whole file; false when it cannot be opened or read.
bool read_whole_file(const std::string &path, std::vector<uint8_t> &out);

} // namespace svdag_mesh_impl
