// load_ply_points.cpp - PLY point clouds (vertices without faces), read by
// hand: Assimp turns a face-less PLY into a point mesh and loses nothing,
// but it accepts truncated files silently, and a point cloud needs only the
// position and color properties. ASCII and both binary encodings; every
// count and size is checked against the bytes present before use.
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <algorithm>
#include <cstring>
#include <string>
#include <vector>

#include "scene.hpp"

namespace svdag_mesh_impl {

namespace {

enum class Type { Int8, UInt8, Int16, UInt16, Int32, UInt32, Float32, Float64, Invalid };

Type type_of(const std::string &s) {
    if (s == "char" || s == "int8") return Type::Int8;
    if (s == "uchar" || s == "uint8") return Type::UInt8;
    if (s == "short" || s == "int16") return Type::Int16;
    if (s == "ushort" || s == "uint16") return Type::UInt16;
    if (s == "int" || s == "int32") return Type::Int32;
    if (s == "uint" || s == "uint32") return Type::UInt32;
    if (s == "float" || s == "float32") return Type::Float32;
    if (s == "double" || s == "float64") return Type::Float64;
    return Type::Invalid;
}

size_t size_of(Type t) {
    switch (t) {
    case Type::Int8: case Type::UInt8: return 1;
    case Type::Int16: case Type::UInt16: return 2;
    case Type::Int32: case Type::UInt32: case Type::Float32: return 4;
    case Type::Float64: return 8;
    default: return 0;
    }
}

struct Property {
    std::string name;
    Type type = Type::Invalid;
    bool is_list = false;
    Type count_type = Type::Invalid;
};

struct Element {
    std::string name;
    uint64_t count = 0;
    std::vector<Property> properties;
};

enum class Encoding { Ascii, Little, Big };

double read_binary(const uint8_t *p, Type t, bool big) {
    uint8_t b[8];
    size_t n = size_of(t);
    for (size_t i = 0; i < n; i++) b[i] = big ? p[n - 1 - i] : p[i];
    switch (t) {
    case Type::Int8: return double(int8_t(b[0]));
    case Type::UInt8: return double(b[0]);
    case Type::Int16: { int16_t v; std::memcpy(&v, b, 2); return v; }
    case Type::UInt16: { uint16_t v; std::memcpy(&v, b, 2); return v; }
    case Type::Int32: { int32_t v; std::memcpy(&v, b, 4); return v; }
    case Type::UInt32: { uint32_t v; std::memcpy(&v, b, 4); return v; }
    case Type::Float32: { float v; std::memcpy(&v, b, 4); return double(v); }
    case Type::Float64: { double v; std::memcpy(&v, b, 8); return v; }
    default: return 0;
    }
}

// Color channel value as 0..255 from a property of any type: integer types
// wider than a byte are scaled from their range, floats from 0..1.
double color_value(double v, Type t) {
    switch (t) {
    case Type::UInt16: return v / 257.0;
    case Type::Float32: case Type::Float64: return v * 255.0;
    default: return v;
    }
}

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
        for (int k = 0; k < 6; k++) v[k] = read_binary(&data[at + field_offset[k]], Type::Float32, big);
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
        while (t + stride <= data.size() && !(valid(t) && (t + 2 * stride > data.size() || valid(t + stride)))) t++;
        // t > s - stride: every turn of the loop moves forward.
        (*out_resyncs)++;
        s = t;
    }
}

}  // namespace

svdag_result load_ply_points(const std::string &path, const svdag_mesh_load_options &options,
                             svdag_mesh_scene &scene, bool *out_has_faces, svdag_error *error) {
    *out_has_faces = false;
    FILE *f = std::fopen(path.c_str(), "rb");
    if (!f) return fail(error, SVDAG_ERR_IO, "%s: cannot open: %s", path.c_str(), std::strerror(errno));
    std::vector<uint8_t> data;
    if (std::fseek(f, 0, SEEK_END) == 0) {
        long size = std::ftell(f);
        if (size > 0 && std::fseek(f, 0, SEEK_SET) == 0) {
            data.resize(size_t(size));
            if (std::fread(data.data(), 1, data.size(), f) != data.size()) data.clear();
        }
    }
    std::fclose(f);
    if (data.empty()) return fail(error, SVDAG_ERR_IO, "%s: cannot read (empty file?)", path.c_str());

    // Header: lines up to "end_header".
    size_t pos = 0;
    auto next_line = [&](std::string &line) {
        if (pos >= data.size()) return false;
        size_t end = pos;
        while (end < data.size() && data[end] != '\n') end++;
        line.assign(reinterpret_cast<const char *>(&data[pos]), end - pos);
        if (!line.empty() && line.back() == '\r') line.pop_back();
        pos = end < data.size() ? end + 1 : end;
        return true;
    };
    std::string line;
    if (!next_line(line) || line != "ply") return fail(error, SVDAG_ERR_MALFORMED, "%s: not a PLY file", path.c_str());
    Encoding enc = Encoding::Ascii;
    bool have_format = false, ended = false;
    std::vector<Element> elements;
    while (next_line(line)) {
        std::vector<std::string> w;
        size_t i = 0;
        while (i < line.size()) {
            while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) i++;
            size_t s = i;
            while (i < line.size() && line[i] != ' ' && line[i] != '\t') i++;
            if (i > s) w.push_back(line.substr(s, i - s));
        }
        if (w.empty() || w[0] == "comment" || w[0] == "obj_info") continue;
        if (w[0] == "end_header") { ended = true; break; }
        if (w[0] == "format" && w.size() >= 2) {
            have_format = true;
            if (w[1] == "ascii") enc = Encoding::Ascii;
            else if (w[1] == "binary_little_endian") enc = Encoding::Little;
            else if (w[1] == "binary_big_endian") enc = Encoding::Big;
            else return fail(error, SVDAG_ERR_MALFORMED, "%s: unknown PLY format %s", path.c_str(), w[1].c_str());
        } else if (w[0] == "element" && w.size() == 3) {
            char *end = nullptr;
            unsigned long long n = std::strtoull(w[2].c_str(), &end, 10);
            if (!end || *end || w[2][0] == '-')
                return fail(error, SVDAG_ERR_MALFORMED, "%s: bad element count '%s'", path.c_str(), w[2].c_str());
            Element e;
            e.name = w[1];
            e.count = n;
            elements.push_back(e);
        } else if (w[0] == "property" && !elements.empty()) {
            Property p;
            if (w.size() == 5 && w[1] == "list") {
                p.is_list = true;
                p.count_type = type_of(w[2]);
                p.type = type_of(w[3]);
                p.name = w[4];
                if (p.count_type == Type::Invalid || p.count_type == Type::Float32 ||
                    p.count_type == Type::Float64 || p.type == Type::Invalid)
                    return fail(error, SVDAG_ERR_MALFORMED, "%s: bad list property '%s'", path.c_str(), line.c_str());
            } else if (w.size() == 3) {
                p.type = type_of(w[1]);
                p.name = w[2];
                if (p.type == Type::Invalid)
                    return fail(error, SVDAG_ERR_MALFORMED, "%s: unknown property type '%s'", path.c_str(), w[1].c_str());
            } else {
                return fail(error, SVDAG_ERR_MALFORMED, "%s: bad property line '%s'", path.c_str(), line.c_str());
            }
            elements.back().properties.push_back(p);
        } else {
            return fail(error, SVDAG_ERR_MALFORMED, "%s: unexpected header line '%s'", path.c_str(), line.c_str());
        }
    }
    if (!ended || !have_format) return fail(error, SVDAG_ERR_MALFORMED, "%s: PLY header without format or end_header", path.c_str());
    for (const Element &e : elements)
        if ((e.name == "face" || e.name == "tristrips") && e.count > 0) {
            *out_has_faces = true;
            return SVDAG_OK;
        }
    // The vertex element has to come first for a point cloud we can read
    // without parsing other elements' lists; it does in every writer we know.
    if (elements.empty() || elements[0].name != "vertex")
        return fail(error, SVDAG_ERR_MALFORMED, "%s: no vertex element first", path.c_str());
    const Element &vertex = elements[0];
    uint64_t max_points = options.max_elements ? options.max_elements : (uint64_t(1) << 31);
    if (vertex.count > max_points)
        return fail(error, SVDAG_ERR_LIMIT_EXCEEDED, "%s: %llu points, above the limit of %llu", path.c_str(),
                    (unsigned long long)vertex.count, (unsigned long long)max_points);
    if (vertex.count == 0) return fail(error, SVDAG_ERR_NOT_FOUND, "%s: empty point cloud", path.c_str());
    int idx[6] = {-1, -1, -1, -1, -1, -1};  // x y z r g b
    const char *names[6][3] = {{"x", "x", "x"}, {"y", "y", "y"}, {"z", "z", "z"},
                               {"red", "diffuse_red", "r"}, {"green", "diffuse_green", "g"},
                               {"blue", "diffuse_blue", "b"}};
    size_t stride = 0;
    std::vector<size_t> offsets;
    bool has_list = false;
    for (size_t p = 0; p < vertex.properties.size(); p++) {
        const Property &pr = vertex.properties[p];
        offsets.push_back(stride);
        if (pr.is_list) has_list = true;
        else stride += size_of(pr.type);
        for (int k = 0; k < 6; k++)
            for (int a = 0; a < 3; a++)
                if (idx[k] < 0 && pr.name == names[k][a] && !pr.is_list) idx[k] = int(p);
    }
    if (idx[0] < 0 || idx[1] < 0 || idx[2] < 0)
        return fail(error, SVDAG_ERR_MALFORMED, "%s: vertex element without x, y, z", path.c_str());
    if (enc != Encoding::Ascii && has_list)
        return fail(error, SVDAG_ERR_MALFORMED, "%s: list properties on vertices are not supported", path.c_str());
    bool colors = idx[3] >= 0 && idx[4] >= 0 && idx[5] >= 0;
    if (!colors) scene.warnings.push_back("point cloud has no red/green/blue properties (voxels are white)");
    uint64_t n = vertex.count;
    scene.points.positions.resize(size_t(n) * 3);
    scene.points.colors.assign(size_t(n) * 3, 255);
    if (enc != Encoding::Ascii) {
        size_t remaining = data.size() - pos;
        int normal_idx[3] = {-1, -1, -1};
        const char *normal_names[3] = {"nx", "ny", "nz"};
        for (size_t p = 0; p < vertex.properties.size(); p++)
            for (int k = 0; k < 3; k++)
                if (vertex.properties[p].name == normal_names[k] && vertex.properties[p].type == Type::Float32)
                    normal_idx[k] = int(p);
        bool float_xyz = vertex.properties[idx[0]].type == Type::Float32 &&
                         vertex.properties[idx[1]].type == Type::Float32 &&
                         vertex.properties[idx[2]].type == Type::Float32;
        std::vector<size_t> records;  // record offsets when resynchronized
        if (stride && n > remaining / stride && float_xyz && normal_idx[0] >= 0 && normal_idx[1] >= 0 &&
            normal_idx[2] >= 0) {
            size_t fields[6] = {offsets[idx[0]], offsets[idx[1]], offsets[idx[2]],
                                offsets[normal_idx[0]], offsets[normal_idx[1]], offsets[normal_idx[2]]};
            size_t resyncs = 0;
            resync_records(data, pos, stride, n, fields, enc == Encoding::Big, records, &resyncs);
            if (resyncs == 0) {
                records.clear();  // plainly truncated: handled below
            } else {
                char text[240];
                std::snprintf(text, sizeof text,
                              "binary data %llu bytes short and shifted in %zu places (damaged by a text-mode "
                              "transfer?): %zu of %llu points recovered",
                              (unsigned long long)(n * stride - remaining), resyncs, records.size(),
                              (unsigned long long)n);
                scene.warnings.push_back(text);
                if (records.empty())
                    return fail(error, SVDAG_ERR_MALFORMED, "%s: no valid point records", path.c_str());
                n = records.size();
                scene.points.positions.resize(size_t(n) * 3);
                scene.points.colors.resize(size_t(n) * 3);
            }
        }
        if (stride == 0 || remaining < stride)
            return fail(error, SVDAG_ERR_TRUNCATED, "%s: %llu points of %zu bytes need more than the %zu bytes present",
                        path.c_str(), (unsigned long long)n, stride, remaining);
        if (records.empty() && n > remaining / stride) {
            // Real files end short (assimp's own pond.0.ply lacks 69 bytes);
            // other readers take the complete records, and so do we, loudly.
            char text[160];
            std::snprintf(text, sizeof text, "file truncated: %llu of %llu points present, the rest dropped",
                          (unsigned long long)(remaining / stride), (unsigned long long)n);
            scene.warnings.push_back(text);
            n = remaining / stride;
            scene.points.positions.resize(size_t(n) * 3);
            scene.points.colors.resize(size_t(n) * 3);
        }
        bool big = enc == Encoding::Big;
        for (uint64_t i = 0; i < n; i++) {
            const uint8_t *rec = &data[records.empty() ? pos + size_t(i) * stride : records[i]];
            for (int k = 0; k < 3; k++)
                scene.points.positions[i * 3 + k] =
                    float(read_binary(rec + offsets[idx[k]], vertex.properties[idx[k]].type, big));
            if (colors)
                for (int k = 0; k < 3; k++) {
                    Type t = vertex.properties[idx[3 + k]].type;
                    double v = color_value(read_binary(rec + offsets[idx[3 + k]], t, big), t);
                    scene.points.colors[i * 3 + k] = uint8_t(std::lround(std::fmin(std::fmax(v, 0.0), 255.0)));
                }
        }
    } else {
        const char *p = reinterpret_cast<const char *>(data.data()) + pos;
        const char *end = reinterpret_cast<const char *>(data.data()) + data.size();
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
                        return fail(error, SVDAG_ERR_TRUNCATED, "%s: ASCII data ends at point %llu of %llu",
                                    path.c_str(), (unsigned long long)i, (unsigned long long)n);
                    token.assign(s, size_t(p - s));
                    char *stop = nullptr;
                    double v = std::strtod(token.c_str(), &stop);
                    if (!stop || *stop)
                        return fail(error, SVDAG_ERR_MALFORMED, "%s: bad number '%s' at point %llu",
                                    path.c_str(), token.c_str(), (unsigned long long)i);
                    if (vertex.properties[q].is_list && r == 0) {
                        if (v < 0 || v > 1e6)
                            return fail(error, SVDAG_ERR_MALFORMED, "%s: bad list length at point %llu",
                                        path.c_str(), (unsigned long long)i);
                        reps = size_t(v);  // the list entries are read and dropped
                        continue;
                    }
                    values[q] = v;
                }
            }
            for (int k = 0; k < 3; k++) scene.points.positions[i * 3 + k] = float(values[idx[k]]);
            if (colors)
                for (int k = 0; k < 3; k++) {
                    double v = color_value(values[idx[3 + k]], vertex.properties[idx[3 + k]].type);
                    scene.points.colors[i * 3 + k] = uint8_t(std::lround(std::fmin(std::fmax(v, 0.0), 255.0)));
                }
        }
    }
    // Non-finite points cannot be placed: drop them, count them.
    size_t kept = 0;
    for (uint64_t i = 0; i < n; i++) {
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
    if (kept == 0) return fail(error, SVDAG_ERR_NOT_FOUND, "%s: no finite points", path.c_str());
    scene.is_point_cloud = true;
    return SVDAG_OK;
}

}  // namespace svdag_mesh_impl
