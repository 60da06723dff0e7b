// surface.cpp - the "Surfaces" entry points of svdag_mesh.h: the loaded
// triangles of each mesh instance and the material at a point of one, for
// consumers that shade the mesh itself (the light-field baker).
#include <algorithm>
#include <cmath>
#include <cstring>

#include "scene.hpp"
#include "svdag_mesh.h"

using namespace svdag_mesh_impl;

extern "C" svdag_result svdag_mesh_get_geometry(const svdag_mesh_scene *scene, uint32_t mesh,
                                                svdag_mesh_geometry *out) {
    if (!scene || !out) return SVDAG_ERR_INVALID_ARGUMENT;
    std::memset(out, 0, sizeof *out);
    if (mesh >= scene->meshes.size()) return SVDAG_ERR_OUT_OF_BOUNDS;
    const Mesh &m = scene->meshes[mesh];
    out->positions = m.positions.data();
    out->normals = m.normals.empty() ? nullptr : m.normals.data();
    out->indices = m.indices.data();
    out->vertex_count = uint32_t(m.positions.size() / 3);
    out->triangle_count = uint32_t(m.indices.size() / 3);
    out->material = m.material;
    return SVDAG_OK;
}

extern "C" svdag_result svdag_mesh_get_material(const svdag_mesh_scene *scene, uint32_t material,
                                                svdag_mesh_material_info *out) {
    if (!scene || !out) return SVDAG_ERR_INVALID_ARGUMENT;
    std::memset(out, 0, sizeof *out);
    if (material >= scene->materials.size()) return SVDAG_ERR_OUT_OF_BOUNDS;
    const Material &m = scene->materials[material];
    out->name = m.name.c_str();
    for (int c = 0; c < 4; c++) out->base_color[c] = m.base_color[c];
    out->roughness = m.roughness;
    out->metallic = m.metallic;
    out->has_base_color_texture = m.texture >= 0;
    out->has_metal_rough_texture = m.metal_rough_texture >= 0;
    out->pbr = m.pbr;
    out->from_source = m.from_source;
    return SVDAG_OK;
}

namespace {

// Texture level whose texels are `footprint` wide on this triangle: the
// square root of the ratio of its texel area to its world area.
float texture_lod(const Mesh &mesh, const uint32_t *idx, const Texture &tex, float footprint) {
    if (!(footprint > 0)) return 0.0f;
    double w = tex.levels[0].width, h = tex.levels[0].height;
    double du1 = (mesh.uvs[idx[1] * 2] - mesh.uvs[idx[0] * 2]) * w;
    double dv1 = (mesh.uvs[idx[1] * 2 + 1] - mesh.uvs[idx[0] * 2 + 1]) * h;
    double du2 = (mesh.uvs[idx[2] * 2] - mesh.uvs[idx[0] * 2]) * w;
    double dv2 = (mesh.uvs[idx[2] * 2 + 1] - mesh.uvs[idx[0] * 2 + 1]) * h;
    double uv_area = std::fabs(du1 * dv2 - du2 * dv1);
    const float *p0 = &mesh.positions[idx[0] * 3], *p1 = &mesh.positions[idx[1] * 3],
                *p2 = &mesh.positions[idx[2] * 3];
    double e1[3], e2[3];
    for (int k = 0; k < 3; k++) {
        e1[k] = double(p1[k]) - p0[k];
        e2[k] = double(p2[k]) - p0[k];
    }
    double cx = e1[1] * e2[2] - e1[2] * e2[1], cy = e1[2] * e2[0] - e1[0] * e2[2],
           cz = e1[0] * e2[1] - e1[1] * e2[0];
    double area = std::sqrt(cx * cx + cy * cy + cz * cz);
    if (!(area > 0)) return 0.0f;
    double texels = std::sqrt(uv_area / area) * footprint;
    return texels > 1 ? float(std::log2(texels)) : 0.0f;
}

void normalize3(float v[3]) {
    float len = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    if (!(len > 0)) {
        v[0] = v[1] = 0;
        v[2] = 1;
        return;
    }
    for (int k = 0; k < 3; k++) v[k] /= len;
}

} // namespace

extern "C" svdag_result svdag_mesh_surface_at(const svdag_mesh_scene *scene, uint32_t mesh_index,
                                              uint32_t triangle, float b1, float b2,
                                              float footprint, svdag_mesh_surface *out) {
    if (!scene || !out) return SVDAG_ERR_INVALID_ARGUMENT;
    if (mesh_index >= scene->meshes.size()) return SVDAG_ERR_OUT_OF_BOUNDS;
    const Mesh &mesh = scene->meshes[mesh_index];
    if (triangle >= mesh.indices.size() / 3) return SVDAG_ERR_OUT_OF_BOUNDS;
    const Material &mat = scene->materials[mesh.material];
    const uint32_t *idx = &mesh.indices[size_t(triangle) * 3];
    float b0 = 1 - b1 - b2;
    for (int c = 0; c < 4; c++) out->base_color[c] = mat.base_color[c];
    if (!mesh.colors.empty()) {
        for (int c = 0; c < 4; c++)
            out->base_color[c] *= b0 * mesh.colors[idx[0] * 4 + c] +
                                  b1 * mesh.colors[idx[1] * 4 + c] +
                                  b2 * mesh.colors[idx[2] * 4 + c];
    }
    out->roughness = mat.roughness;
    out->metallic = mat.metallic;
    if (!mesh.uvs.empty()) {
        float u = b0 * mesh.uvs[idx[0] * 2] + b1 * mesh.uvs[idx[1] * 2] + b2 * mesh.uvs[idx[2] * 2];
        float v = b0 * mesh.uvs[idx[0] * 2 + 1] + b1 * mesh.uvs[idx[1] * 2 + 1] +
                  b2 * mesh.uvs[idx[2] * 2 + 1];
        float texel[4];
        if (mat.texture >= 0) {
            const Texture &tex = scene->textures[size_t(mat.texture)];
            tex.sample(u, v, texture_lod(mesh, idx, tex, footprint), mat.wrap_u, mat.wrap_v, texel);
            for (int c = 0; c < 4; c++) out->base_color[c] *= texel[c];
        }
        if (mat.metal_rough_texture >= 0) {
            // glTF: roughness in G, metallic in B, linear.
            const Texture &tex = scene->textures[size_t(mat.metal_rough_texture)];
            tex.sample(u, v, texture_lod(mesh, idx, tex, footprint), mat.wrap_u, mat.wrap_v, texel);
            out->roughness *= texel[1];
            out->metallic *= texel[2];
        }
    }
    out->roughness = std::min(std::max(out->roughness, 0.0f), 1.0f);
    out->metallic = std::min(std::max(out->metallic, 0.0f), 1.0f);
    const float *p0 = &mesh.positions[idx[0] * 3], *p1 = &mesh.positions[idx[1] * 3],
                *p2 = &mesh.positions[idx[2] * 3];
    float e1[3], e2[3];
    for (int k = 0; k < 3; k++) {
        e1[k] = p1[k] - p0[k];
        e2[k] = p2[k] - p0[k];
    }
    out->face_normal[0] = e1[1] * e2[2] - e1[2] * e2[1];
    out->face_normal[1] = e1[2] * e2[0] - e1[0] * e2[2];
    out->face_normal[2] = e1[0] * e2[1] - e1[1] * e2[0];
    normalize3(out->face_normal);
    if (!mesh.normals.empty()) {
        for (int k = 0; k < 3; k++)
            out->normal[k] = b0 * mesh.normals[idx[0] * 3 + k] + b1 * mesh.normals[idx[1] * 3 + k] +
                             b2 * mesh.normals[idx[2] * 3 + k];
        float len2 = out->normal[0] * out->normal[0] + out->normal[1] * out->normal[1] +
                     out->normal[2] * out->normal[2];
        if (len2 > 1e-12f)
            normalize3(out->normal);
        else
            std::memcpy(out->normal, out->face_normal, sizeof out->normal);
    } else {
        std::memcpy(out->normal, out->face_normal, sizeof out->normal);
    }
    return SVDAG_OK;
}
