// load_ply_mesh.cpp - PLY meshes (elements "vertex" and "face"), read here
// rather than by Assimp: Assimp 5.2 reads face lists past their data and
// crashes in its post-processing on a file whose last face list is cut
// short (found by fuzz/fuzz_mesh_ply.cpp), and believes declared counts.
// Every element of the file is walked in order (ASCII or either binary
// order), every list length is checked against the bytes left, and every
// face index against the vertex count, before anything is allocated for it.
//
// What is read: vertex x y z, nx ny nz, red green blue (alpha) (also
// diffuse_* and r g b; 8-bit values are display colors, sRGB), texture
// coordinates s t / u v / texture_u texture_v / texture_s texture_t; face
// vertex_indices (or vertex_index), polygons split into triangle fans; the
// texture named by a "comment TextureFile NAME" line. Other elements are
// skipped.
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "ply_format.hpp"
#include "scene.hpp"
#include "texture_files.hpp"

namespace svdag_mesh_impl {

namespace {

// Reads the values of one element entry after another.
struct PlyCursor {
    const uint8_t *p, *end;
    PlyEncoding encoding;

    // One value; false when the data ends or (ASCII) is not a number.
    bool value(PlyType type, double &out) {
        if (encoding != PlyEncoding::Ascii) {
            const size_t n = ply_type_size(type);
            if (size_t(end - p) < n) return false;
            out = ply_read_binary(p, type, encoding == PlyEncoding::Big);
            p += n;
            return true;
        }
        while (p < end && (*p == ' ' || *p == '\t' || *p == '\n' || *p == '\r')) p++;
        const uint8_t *s = p;
        while (p < end && !(*p == ' ' || *p == '\t' || *p == '\n' || *p == '\r')) p++;
        if (s == p || p - s > 64) return false;
        char token[72];
        std::memcpy(token, s, size_t(p - s));
        token[p - s] = '\0';
        char *stop = nullptr;
        out = std::strtod(token, &stop);
        return stop && *stop == '\0' && std::isfinite(out);
    }
    // A list's length, bounded by what the data can still hold.
    bool length(const PlyProperty &prop, uint64_t &out) {
        double v;
        if (!value(prop.count_type, v) || !(v >= 0) || v != std::floor(v)) return false;
        const uint64_t least = encoding == PlyEncoding::Ascii ? 2 : ply_type_size(prop.type);
        if (v > double(size_t(end - p) + 1) / double(least)) return false;
        out = uint64_t(v);
        return true;
    }
};

int find(const PlyElement &e, std::initializer_list<const char *> names, bool list = false) {
    for (const char *name : names)
        for (size_t i = 0; i < e.properties.size(); i++)
            if (e.properties[i].name == name && e.properties[i].is_list == list) return int(i);
    return -1;
}

// 0..1 from a color property's value: integers by their range.
float unit_color(double v, PlyType t) {
    switch (t) {
    case PlyType::UInt8:
    case PlyType::Int8: return float(v / 255.0);
    case PlyType::UInt16:
    case PlyType::Int16: return float(v / 65535.0);
    case PlyType::Float32:
    case PlyType::Float64: return float(v);
    default: return float(v / 4294967295.0);
    }
}

std::string texture_comment(const std::vector<uint8_t> &data, size_t header_end) {
    const std::string header(reinterpret_cast<const char *>(data.data()), header_end);
    const std::string key = "comment TextureFile ";
    const size_t at = header.find(key);
    if (at == std::string::npos) return std::string();
    size_t end = header.find('\n', at);
    std::string name = header.substr(
        at + key.size(), end == std::string::npos ? std::string::npos : end - at - key.size());
    while (!name.empty() && (name.back() == '\r' || name.back() == ' ')) name.pop_back();
    return name;
}

} // namespace

svdag_result load_ply_mesh(const std::vector<uint8_t> &data, const PlyHeader &header,
                           const std::string &path, const svdag_mesh_load_options &options,
                           svdag_mesh_scene &scene, svdag_error *error) {
    const char *file = path.c_str();
    PlyCursor cur{data.data() + header.body_offset, data.data() + data.size(), header.encoding};
    Mesh mesh;
    mesh.name = "mesh";
    size_t vertex_count = 0;
    bool have_vertices = false, have_faces = false, have_colors = false, have_uvs = false,
         have_normals = false;
    const uint64_t limit = options.max_elements ? options.max_elements : (uint64_t(1) << 31);
    std::vector<double> values;
    for (const PlyElement &e : header.elements) {
        const bool vertex = e.name == "vertex" && !have_vertices;
        const bool face = e.name == "face" && !have_faces;
        int pos[3] = {-1, -1, -1}, nrm[3] = {-1, -1, -1}, col[4] = {-1, -1, -1, -1},
            uv[2] = {-1, -1};
        int indices = -1;
        if (vertex) {
            if (e.count > limit)
                return fail(error, SVDAG_ERR_LIMIT_EXCEEDED,
                            "%s: PLY element 'vertex': %llu vertices, above the limit of %llu",
                            file, (unsigned long long)e.count, (unsigned long long)limit);
            pos[0] = find(e, {"x"});
            pos[1] = find(e, {"y"});
            pos[2] = find(e, {"z"});
            if (pos[0] < 0 || pos[1] < 0 || pos[2] < 0)
                return fail(error, SVDAG_ERR_MALFORMED,
                            "%s: PLY element 'vertex' has no x, y and z properties", file);
            nrm[0] = find(e, {"nx"});
            nrm[1] = find(e, {"ny"});
            nrm[2] = find(e, {"nz"});
            col[0] = find(e, {"red", "diffuse_red", "r"});
            col[1] = find(e, {"green", "diffuse_green", "g"});
            col[2] = find(e, {"blue", "diffuse_blue", "b"});
            col[3] = find(e, {"alpha", "diffuse_alpha", "a"});
            uv[0] = find(e, {"s", "u", "texture_u", "texture_s"});
            uv[1] = find(e, {"t", "v", "texture_v", "texture_t"});
            have_colors = col[0] >= 0 && col[1] >= 0 && col[2] >= 0;
            have_uvs = uv[0] >= 0 && uv[1] >= 0;
            have_normals = nrm[0] >= 0 && nrm[1] >= 0 && nrm[2] >= 0;
            // check_ply_body has bounded count by the file size.
            vertex_count = size_t(e.count);
            mesh.positions.resize(vertex_count * 3);
            if (have_colors) mesh.colors.resize(vertex_count * 4);
            if (have_uvs) mesh.uvs.resize(vertex_count * 2);
            if (have_normals) mesh.normals.resize(vertex_count * 3);
            have_vertices = true;
        }
        if (face) {
            if (!have_vertices)
                return fail(error, SVDAG_ERR_MALFORMED,
                            "%s: PLY element 'face' comes before the vertices", file);
            indices = find(e, {"vertex_indices", "vertex_index"}, true);
            if (indices < 0)
                return fail(error, SVDAG_ERR_MALFORMED,
                            "%s: PLY element 'face' has no vertex_indices list", file);
            have_faces = true;
        }
        values.resize(e.properties.size());
        std::vector<uint32_t> polygon;
        for (uint64_t i = 0; i < e.count; i++) {
            for (size_t q = 0; q < e.properties.size(); q++) {
                const PlyProperty &prop = e.properties[q];
                if (!prop.is_list) {
                    if (!cur.value(prop.type, values[q]))
                        return fail(error, SVDAG_ERR_TRUNCATED,
                                    "%s: PLY element '%s' %llu, property '%s': the data ends "
                                    "or is not a number",
                                    file, e.name.c_str(), (unsigned long long)i, prop.name.c_str());
                    continue;
                }
                uint64_t n = 0;
                if (!cur.length(prop, n))
                    return fail(error, SVDAG_ERR_MALFORMED,
                                "%s: PLY element '%s' %llu, list '%s': a length the data "
                                "cannot hold",
                                file, e.name.c_str(), (unsigned long long)i, prop.name.c_str());
                const bool keep = face && int(q) == indices;
                if (keep) polygon.clear();
                for (uint64_t k = 0; k < n; k++) {
                    double v;
                    if (!cur.value(prop.type, v))
                        return fail(error, SVDAG_ERR_TRUNCATED,
                                    "%s: PLY element '%s' %llu, list '%s': the data ends", file,
                                    e.name.c_str(), (unsigned long long)i, prop.name.c_str());
                    if (!keep) continue;
                    if (!(v >= 0 && v < double(vertex_count)) || v != std::floor(v))
                        return fail(error, SVDAG_ERR_MALFORMED,
                                    "%s: PLY face %llu: vertex index %.0f, but the file has "
                                    "%zu vertices",
                                    file, (unsigned long long)i, v, vertex_count);
                    polygon.push_back(uint32_t(v));
                }
            }
            if (vertex) {
                for (int k = 0; k < 3; k++)
                    mesh.positions[i * 3 + size_t(k)] = float(values[size_t(pos[k])]);
                if (have_normals)
                    for (int k = 0; k < 3; k++)
                        mesh.normals[i * 3 + size_t(k)] = float(values[size_t(nrm[k])]);
                if (have_colors) {
                    for (int k = 0; k < 3; k++) {
                        const float c =
                            unit_color(values[size_t(col[k])], e.properties[size_t(col[k])].type);
                        mesh.colors[i * 4 + size_t(k)] =
                            srgb_to_linear(std::fmin(std::fmax(c, 0.0f), 1.0f));
                    }
                    mesh.colors[i * 4 + 3] =
                        col[3] >= 0
                            ? unit_color(values[size_t(col[3])], e.properties[size_t(col[3])].type)
                            : 1.0f;
                }
                if (have_uvs) {
                    mesh.uvs[i * 2] = float(values[size_t(uv[0])]);
                    mesh.uvs[i * 2 + 1] =
                        1.0f - float(values[size_t(uv[1])]); // images store the top row first
                }
            } else if (face) {
                // A fan: (0, k, k + 1). Zero-area and non-finite triangles
                // are skipped and counted.
                for (size_t k = 1; k + 1 < polygon.size(); k++) {
                    const uint32_t a = polygon[0], b = polygon[k], c = polygon[k + 1];
                    const float *pa = &mesh.positions[size_t(a) * 3],
                                *pb = &mesh.positions[size_t(b) * 3],
                                *pc = &mesh.positions[size_t(c) * 3];
                    double e1[3], e2[3];
                    bool finite = true;
                    for (int d = 0; d < 3; d++) {
                        finite = finite && std::isfinite(pa[d]) && std::isfinite(pb[d]) &&
                                 std::isfinite(pc[d]);
                        e1[d] = double(pb[d]) - pa[d];
                        e2[d] = double(pc[d]) - pa[d];
                    }
                    const double nx = e1[1] * e2[2] - e1[2] * e2[1],
                                 ny = e1[2] * e2[0] - e1[0] * e2[2],
                                 nz = e1[0] * e2[1] - e1[1] * e2[0];
                    if (!finite || (nx == 0 && ny == 0 && nz == 0)) {
                        scene.degenerate_count++;
                        continue;
                    }
                    if (mesh.indices.size() / 3 >= limit)
                        return fail(error, SVDAG_ERR_LIMIT_EXCEEDED, "%s: more than %llu triangles",
                                    file, (unsigned long long)limit);
                    mesh.indices.insert(mesh.indices.end(), {a, b, c});
                }
            }
        }
    }
    if (!have_faces || mesh.indices.empty())
        return fail(error, SVDAG_ERR_NOT_FOUND, "%s: empty scene: no usable triangles%s", file,
                    scene.degenerate_count ? " (all degenerate)" : "");
    // One material: white, or the texture the header names.
    Material material;
    material.name = "ply";
    const std::string texture = texture_comment(data, header.body_offset);
    if (!texture.empty()) {
        const size_t slash = path.find_last_of('/');
        TextureFiles files(
            scene, slash == std::string::npos ? std::string() : path.substr(0, slash + 1),
            options.max_texture_memory ? options.max_texture_memory : (uint64_t(4) << 30));
        material.texture = files.load(texture);
        if (material.texture >= 0 && !have_uvs) {
            files.warn("the PLY file names texture " + texture +
                       " but its vertices have no texture coordinates "
                       "(using the material color)");
            material.texture = -1;
        }
    }
    if (material.texture < 0 && texture.empty() && options.texture_override && have_uvs) {
        const std::string override_path = options.texture_override;
        const size_t slash = override_path.find_last_of('/');
        TextureFiles files(
            scene, slash == std::string::npos ? std::string() : override_path.substr(0, slash + 1),
            options.max_texture_memory ? options.max_texture_memory : (uint64_t(4) << 30));
        material.texture = files.load(slash == std::string::npos ? override_path
                                                                 : override_path.substr(slash + 1));
    }
    if (material.texture < 0) mesh.uvs.clear();
    scene.materials.push_back(material);
    scene.meshes.push_back(std::move(mesh));
    return SVDAG_OK;
}

} // namespace svdag_mesh_impl
