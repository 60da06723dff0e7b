// load_ply_points.cpp - PLY point clouds (vertices without faces), read by
// hand: Assimp turns a face-less PLY into a point mesh and loses nothing,
// but it accepts truncated files silently, and a point cloud needs only the
// position and color properties. ASCII and both binary encodings. A
// declared count is never believed: arrays are sized by the points whose
// bytes are present (a 334-byte file declaring 2e9 points allocates for the
// 10 it holds), so memory is bounded by the file size.
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <algorithm>
#include <cstring>
#include <string>
#include <vector>

#include "ply_format.hpp"
#include "scene.hpp"

namespace svdag_mesh_impl {

namespace {

// A binary PLY that went through a text-mode transfer (CR LF turned into
// LF) is short by the CR bytes it lost, and the records after each loss are
// shifted. With unit normals in the records the shift shows: a record whose
// position is not finite or whose normal is not of unit length is not a
// record. Reading such a file, we resynchronize at each damaged record: the
// next offset at which two consecutive records are valid. The damaged
// records are dropped. Appends the offsets of the records kept.
void resync_records(const std::vector<uint8_t> &data, size_t pos, size_t stride, uint64_t n,
                    const size_t field_offset[6], bool big, std::vector<size_t> &records,
                    size_t *out_resyncs) {
    size_t validated_end = 0;
    for (int k = 0; k < 6; k++) validated_end = std::max(validated_end, field_offset[k] + 4);
    auto valid = [&](size_t at) {
        if (at + stride > data.size()) return false;
        double v[6];
        for (int k = 0; k < 6; k++)
            v[k] = ply_read_binary(&data[at + field_offset[k]], PlyType::Float32, big);
        for (int k = 0; k < 3; k++)
            if (!std::isfinite(v[k]) || std::fabs(v[k]) > 1e20) return false;
        double len2 = v[3] * v[3] + v[4] * v[4] + v[5] * v[5];
        return len2 > 0.98 && len2 < 1.02;
    };
    *out_resyncs = 0;
    size_t s = pos;
    while (s + stride <= data.size() && records.size() < n) {
        if (valid(s)) {
            records.push_back(s);
            s += stride;
            continue;
        }
        size_t t = records.empty() ? s : s - (stride - validated_end);
        while (t + stride <= data.size() &&
               !(valid(t) && (t + 2 * stride > data.size() || valid(t + stride))))
            t++;
        // t > s - stride: every turn of the loop moves forward.
        (*out_resyncs)++;
        s = t;
    }
}

// Color channel value as 0..255 from a property of any type: integer types
// wider than a byte are scaled from their range, floats from 0..1.
double color_value(double v, PlyType t) {
    switch (t) {
    case PlyType::UInt16: return v / 257.0;
    case PlyType::Float32:
    case PlyType::Float64: return v * 255.0;
    default: return v;
    }
}

uint8_t color_byte(double v, PlyType t) {
    return uint8_t(std::lround(std::fmin(std::fmax(color_value(v, t), 0.0), 255.0)));
}

// Where the vertex properties a point cloud needs are.
struct VertexLayout {
    int idx[6] = {-1, -1, -1, -1, -1, -1}; // x y z r g b: property indices
    int normal[3] = {-1, -1, -1};          // float nx ny nz, for resync_records
    std::vector<size_t> offsets;           // binary: byte offset of each property
    size_t stride = 0;                     // binary record size
    bool has_list = false;
    bool colors = false;
};

svdag_result vertex_layout(const PlyElement &vertex, const std::string &path, VertexLayout &l,
                           svdag_error *error) {
    static const char *const names[6][3] = {{"x", "x", "x"},
                                            {"y", "y", "y"},
                                            {"z", "z", "z"},
                                            {"red", "diffuse_red", "r"},
                                            {"green", "diffuse_green", "g"},
                                            {"blue", "diffuse_blue", "b"}};
    static const char *const normal_names[3] = {"nx", "ny", "nz"};
    for (size_t p = 0; p < vertex.properties.size(); p++) {
        const PlyProperty &pr = vertex.properties[p];
        l.offsets.push_back(l.stride);
        if (pr.is_list)
            l.has_list = true;
        else
            l.stride += ply_type_size(pr.type);
        for (int k = 0; k < 6; k++)
            for (int a = 0; a < 3; a++)
                if (l.idx[k] < 0 && pr.name == names[k][a] && !pr.is_list) l.idx[k] = int(p);
        for (int k = 0; k < 3; k++)
            if (pr.name == normal_names[k] && pr.type == PlyType::Float32 && !pr.is_list)
                l.normal[k] = int(p);
    }
    if (l.idx[0] < 0 || l.idx[1] < 0 || l.idx[2] < 0)
        return fail(error, SVDAG_ERR_MALFORMED,
                    "%s: PLY element 'vertex' has no x, y and z properties", path.c_str());
    l.colors = l.idx[3] >= 0 && l.idx[4] >= 0 && l.idx[5] >= 0;
    return SVDAG_OK;
}

svdag_result read_binary_points(const std::vector<uint8_t> &data, const PlyHeader &header,
                                const PlyElement &vertex, const VertexLayout &l,
                                const std::string &path, svdag_mesh_scene &scene,
                                svdag_error *error) {
    const size_t pos = header.body_offset;
    const size_t remaining = data.size() - pos;
    const bool big = header.encoding == PlyEncoding::Big;
    if (l.has_list)
        return fail(error, SVDAG_ERR_MALFORMED,
                    "%s: PLY element 'vertex' has list properties, which binary point "
                    "clouds cannot have here",
                    path.c_str());
    if (l.stride == 0 || remaining < l.stride)
        return fail(error, SVDAG_ERR_TRUNCATED,
                    "%s: PLY data holds no complete vertex (%zu bytes, %zu per vertex)",
                    path.c_str(), remaining, l.stride);
    uint64_t n = vertex.count;
    const uint64_t present = remaining / l.stride;
    std::vector<size_t> records; // record offsets when resynchronized
    bool float_xyz = vertex.properties[size_t(l.idx[0])].type == PlyType::Float32 &&
                     vertex.properties[size_t(l.idx[1])].type == PlyType::Float32 &&
                     vertex.properties[size_t(l.idx[2])].type == PlyType::Float32;
    if (n > present && float_xyz && l.normal[0] >= 0 && l.normal[1] >= 0 && l.normal[2] >= 0) {
        size_t fields[6] = {l.offsets[size_t(l.idx[0])],    l.offsets[size_t(l.idx[1])],
                            l.offsets[size_t(l.idx[2])],    l.offsets[size_t(l.normal[0])],
                            l.offsets[size_t(l.normal[1])], l.offsets[size_t(l.normal[2])]};
        size_t resyncs = 0;
        resync_records(data, pos, l.stride, n, fields, big, records, &resyncs);
        if (resyncs == 0) {
            records.clear(); // plainly truncated: handled below
        } else {
            char text[240];
            std::snprintf(
                text, sizeof text,
                "binary data %llu bytes short and shifted in %zu places (damaged by a text-mode "
                "transfer?): %zu of %llu points recovered",
                (unsigned long long)(n - present) * l.stride - remaining % l.stride, resyncs,
                records.size(), (unsigned long long)n);
            scene.warnings.push_back(text);
            if (records.empty())
                return fail(error, SVDAG_ERR_MALFORMED, "%s: no valid point records", path.c_str());
            n = records.size();
        }
    }
    if (records.empty() && n > present) {
        // Real files end short (assimp's own pond.0.ply lacks 69 bytes);
        // other readers take the complete records, and so do we, loudly.
        char text[200];
        std::snprintf(text, sizeof text,
                      "file truncated: %llu of %llu points present, the rest dropped",
                      (unsigned long long)present, (unsigned long long)n);
        scene.warnings.push_back(text);
        n = present;
    }
    scene.points.positions.resize(size_t(n) * 3);
    scene.points.colors.assign(size_t(n) * 3, 255);
    for (uint64_t i = 0; i < n; i++) {
        const uint8_t *rec = &data[records.empty() ? pos + size_t(i) * l.stride : records[i]];
        for (int k = 0; k < 3; k++)
            scene.points.positions[i * 3 + k] = float(ply_read_binary(
                rec + l.offsets[size_t(l.idx[k])], vertex.properties[size_t(l.idx[k])].type, big));
        if (l.colors)
            for (int k = 0; k < 3; k++) {
                PlyType t = vertex.properties[size_t(l.idx[3 + k])].type;
                scene.points.colors[i * 3 + k] =
                    color_byte(ply_read_binary(rec + l.offsets[size_t(l.idx[3 + k])], t, big), t);
            }
    }
    return SVDAG_OK;
}

svdag_result read_ascii_points(const std::vector<uint8_t> &data, const PlyHeader &header,
                               const PlyElement &vertex, const VertexLayout &l,
                               const std::string &path, svdag_mesh_scene &scene,
                               svdag_error *error) {
    const char *p = reinterpret_cast<const char *>(data.data()) + header.body_offset;
    const char *end = reinterpret_cast<const char *>(data.data()) + data.size();
    const uint64_t n = vertex.count;
    // Every value takes a digit and a separator: a count beyond that is a
    // truncated (or hostile) file, refused before anything is allocated.
    const uint64_t fit = (uint64_t(end - p) + 1) / ply_min_element_bytes(header, vertex);
    if (n > fit)
        return fail(error, SVDAG_ERR_TRUNCATED,
                    "%s: PLY element 'vertex' declares %llu points, but the %zu bytes "
                    "after the header hold at most %llu",
                    path.c_str(), (unsigned long long)n, size_t(end - p), (unsigned long long)fit);
    scene.points.positions.resize(size_t(n) * 3);
    scene.points.colors.assign(size_t(n) * 3, 255);
    std::vector<double> values(vertex.properties.size());
    std::string token;
    for (uint64_t i = 0; i < n; i++) {
        for (size_t q = 0; q < vertex.properties.size(); q++) {
            size_t reps = 1;
            for (size_t r = 0; r < reps + (vertex.properties[q].is_list ? 1 : 0); r++) {
                while (p < end && (*p == ' ' || *p == '\t' || *p == '\n' || *p == '\r')) p++;
                const char *s = p;
                while (p < end && !(*p == ' ' || *p == '\t' || *p == '\n' || *p == '\r')) p++;
                if (s == p)
                    return fail(error, SVDAG_ERR_TRUNCATED,
                                "%s: PLY ASCII data ends at point %llu of %llu", path.c_str(),
                                (unsigned long long)i, (unsigned long long)n);
                token.assign(s, std::min<size_t>(size_t(p - s), 64));
                char *stop = nullptr;
                double v = std::strtod(token.c_str(), &stop);
                if (!stop || *stop || size_t(p - s) > 64)
                    return fail(error, SVDAG_ERR_MALFORMED,
                                "%s: PLY point %llu, property '%s': '%s' is not a number",
                                path.c_str(), (unsigned long long)i,
                                vertex.properties[q].name.c_str(), token.c_str());
                if (vertex.properties[q].is_list && r == 0) {
                    if (!(v >= 0 && v <= 1e6))
                        return fail(error, SVDAG_ERR_MALFORMED,
                                    "%s: PLY point %llu, list '%s': bad length", path.c_str(),
                                    (unsigned long long)i, vertex.properties[q].name.c_str());
                    reps = size_t(v); // the list entries are read and dropped
                    continue;
                }
                values[q] = v;
            }
        }
        for (int k = 0; k < 3; k++)
            scene.points.positions[i * 3 + k] = float(values[size_t(l.idx[k])]);
        if (l.colors)
            for (int k = 0; k < 3; k++)
                scene.points.colors[i * 3 + k] = color_byte(
                    values[size_t(l.idx[3 + k])], vertex.properties[size_t(l.idx[3 + k])].type);
    }
    return SVDAG_OK;
}

// Non-finite points cannot be placed: drop them, count them.
size_t drop_non_finite(svdag_mesh_scene &scene) {
    size_t n = scene.points.positions.size() / 3, kept = 0;
    for (size_t i = 0; i < n; i++) {
        const float *q = &scene.points.positions[i * 3];
        if (!std::isfinite(q[0]) || !std::isfinite(q[1]) || !std::isfinite(q[2])) {
            scene.degenerate_count++;
            continue;
        }
        std::memmove(&scene.points.positions[kept * 3], q, 3 * sizeof(float));
        std::memmove(&scene.points.colors[kept * 3], &scene.points.colors[i * 3], 3);
        kept++;
    }
    scene.points.positions.resize(kept * 3);
    scene.points.colors.resize(kept * 3);
    return kept;
}

} // namespace

bool read_whole_file(const std::string &path, std::vector<uint8_t> &out) {
    FILE *f = std::fopen(path.c_str(), "rb");
    if (!f) return false;
    bool ok = std::fseek(f, 0, SEEK_END) == 0;
    long size = ok ? std::ftell(f) : -1;
    ok = ok && size >= 0 && std::fseek(f, 0, SEEK_SET) == 0;
    if (ok) {
        out.resize(size_t(size));
        ok = size == 0 || std::fread(out.data(), 1, size_t(size), f) == size_t(size);
    }
    std::fclose(f);
    return ok;
}

svdag_result load_ply(const std::string &path, const svdag_mesh_load_options &options,
                      svdag_mesh_scene &scene, svdag_error *error) {
    std::vector<uint8_t> data;
    if (!read_whole_file(path, data))
        return fail(error, SVDAG_ERR_IO, "%s: cannot read: %s", path.c_str(), std::strerror(errno));
    if (data.empty())
        return fail(error, SVDAG_ERR_MALFORMED, "%s: an empty file, not a PLY file", path.c_str());
    PlyHeader header;
    svdag_result r = parse_ply_header(data, path, header, error);
    if (r) return r;
    for (const PlyElement &e : header.elements)
        if ((e.name == "face" || e.name == "tristrips") && e.count > 0) {
            // A mesh: its declared elements must fit in the file before any
            // is read (load_ply_mesh.cpp).
            r = check_ply_body(header, data.size(), path, error);
            if (r) return r;
            if (e.name == "tristrips")
                return fail(error, SVDAG_ERR_UNSUPPORTED_FEATURE,
                            "%s: PLY triangle strips (element 'tristrips') are "
                            "not read; faces are",
                            path.c_str());
            return load_ply_mesh(data, header, path, options, scene, error);
        }
    // The vertex element has to come first for a point cloud we can read
    // without parsing other elements' lists; it does in every writer we know.
    if (header.elements.empty() || header.elements[0].name != "vertex")
        return fail(error, SVDAG_ERR_MALFORMED,
                    "%s: PLY file without faces whose first element is not 'vertex'", path.c_str());
    const PlyElement &vertex = header.elements[0];
    uint64_t max_points = options.max_elements ? options.max_elements : (uint64_t(1) << 31);
    if (vertex.count > max_points)
        return fail(error, SVDAG_ERR_LIMIT_EXCEEDED, "%s: %llu points, above the limit of %llu",
                    path.c_str(), (unsigned long long)vertex.count, (unsigned long long)max_points);
    if (vertex.count == 0)
        return fail(error, SVDAG_ERR_NOT_FOUND, "%s: an empty point cloud (0 vertices)",
                    path.c_str());
    VertexLayout layout;
    r = vertex_layout(vertex, path, layout, error);
    if (r) return r;
    if (!layout.colors)
        scene.warnings.push_back("point cloud has no red/green/blue properties (voxels are white)");
    r = header.encoding == PlyEncoding::Ascii
            ? read_ascii_points(data, header, vertex, layout, path, scene, error)
            : read_binary_points(data, header, vertex, layout, path, scene, error);
    if (r) return r;
    if (drop_non_finite(scene) == 0)
        return fail(error, SVDAG_ERR_NOT_FOUND, "%s: no finite points", path.c_str());
    scene.is_point_cloud = true;
    return SVDAG_OK;
}

} // namespace svdag_mesh_impl
