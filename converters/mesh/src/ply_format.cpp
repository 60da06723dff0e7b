// ply_format.cpp - PLY header parsing and the body-size check (see
// ply_format.hpp).
#include "ply_format.hpp"

#include <cinttypes>
#include <cstdlib>
#include <cstring>

#include "scene.hpp"

namespace svdag_mesh_impl {

namespace {

PlyType type_of(const std::string &s) {
    if (s == "char" || s == "int8") return PlyType::Int8;
    if (s == "uchar" || s == "uint8") return PlyType::UInt8;
    if (s == "short" || s == "int16") return PlyType::Int16;
    if (s == "ushort" || s == "uint16") return PlyType::UInt16;
    if (s == "int" || s == "int32") return PlyType::Int32;
    if (s == "uint" || s == "uint32") return PlyType::UInt32;
    if (s == "float" || s == "float32") return PlyType::Float32;
    if (s == "double" || s == "float64") return PlyType::Float64;
    return PlyType::Invalid;
}

std::vector<std::string> words_of(const std::string &line) {
    std::vector<std::string> w;
    size_t i = 0;
    while (i < line.size()) {
        while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) i++;
        size_t s = i;
        while (i < line.size() && line[i] != ' ' && line[i] != '\t') i++;
        if (i > s) w.push_back(line.substr(s, i - s));
    }
    return w;
}

// A header line for a message: at most 60 bytes, control bytes as '?'.
std::string shown(const std::string &line) {
    std::string s = line.substr(0, 60);
    for (char &c : s)
        if (static_cast<unsigned char>(c) < 0x20) c = '?';
    return line.size() > 60 ? s + "..." : s;
}

} // namespace

size_t ply_type_size(PlyType t) {
    switch (t) {
    case PlyType::Int8:
    case PlyType::UInt8: return 1;
    case PlyType::Int16:
    case PlyType::UInt16: return 2;
    case PlyType::Int32:
    case PlyType::UInt32:
    case PlyType::Float32: return 4;
    case PlyType::Float64: return 8;
    default: return 0;
    }
}

svdag_result parse_ply_header(const std::vector<uint8_t> &data, const std::string &path,
                              PlyHeader &out, svdag_error *error) {
    const char *file = path.c_str();
    size_t pos = 0;
    unsigned line_number = 0;
    auto next_line = [&](std::string &line) {
        if (pos >= data.size()) return false;
        size_t end = pos;
        while (end < data.size() && data[end] != '\n') end++;
        line.assign(reinterpret_cast<const char *>(&data[pos]), end - pos);
        if (!line.empty() && line.back() == '\r') line.pop_back();
        pos = end < data.size() ? end + 1 : end;
        line_number++;
        return true;
    };
    std::string line;
    if (!next_line(line) || line != "ply")
        return fail(error, SVDAG_ERR_MALFORMED,
                    "%s: not a PLY file (it does not start with \"ply\")", file);
    bool have_format = false, ended = false;
    out = PlyHeader();
    while (next_line(line)) {
        std::vector<std::string> w = words_of(line);
        if (w.empty() || w[0] == "comment" || w[0] == "obj_info") continue;
        if (w[0] == "end_header") {
            ended = true;
            break;
        }
        if (w[0] == "format" && w.size() >= 2) {
            have_format = true;
            if (w[1] == "ascii")
                out.encoding = PlyEncoding::Ascii;
            else if (w[1] == "binary_little_endian")
                out.encoding = PlyEncoding::Little;
            else if (w[1] == "binary_big_endian")
                out.encoding = PlyEncoding::Big;
            else
                return fail(error, SVDAG_ERR_MALFORMED,
                            "%s: PLY header line %u: unknown format '%s'", file, line_number,
                            shown(w[1]).c_str());
        } else if (w[0] == "element" && w.size() == 3) {
            char *end = nullptr;
            errno = 0;
            unsigned long long n = std::strtoull(w[2].c_str(), &end, 10);
            if (!end || *end || w[2][0] == '-' || errno == ERANGE)
                return fail(error, SVDAG_ERR_MALFORMED,
                            "%s: PLY header line %u: element '%s' has a bad count '%s'", file,
                            line_number, shown(w[1]).c_str(), shown(w[2]).c_str());
            PlyElement e;
            e.name = w[1];
            e.count = n;
            out.elements.push_back(e);
        } else if (w[0] == "property" && !out.elements.empty()) {
            PlyProperty p;
            if (w.size() == 5 && w[1] == "list") {
                p.is_list = true;
                p.count_type = type_of(w[2]);
                p.type = type_of(w[3]);
                p.name = w[4];
                if (p.count_type == PlyType::Invalid || p.count_type == PlyType::Float32 ||
                    p.count_type == PlyType::Float64 || p.type == PlyType::Invalid)
                    return fail(error, SVDAG_ERR_MALFORMED,
                                "%s: PLY header line %u: list property '%s' has unusable types",
                                file, line_number, shown(p.name).c_str());
            } else if (w.size() == 3) {
                p.type = type_of(w[1]);
                p.name = w[2];
                if (p.type == PlyType::Invalid)
                    return fail(error, SVDAG_ERR_MALFORMED,
                                "%s: PLY header line %u: property '%s' has the unknown type '%s'",
                                file, line_number, shown(p.name).c_str(), shown(w[1]).c_str());
            } else {
                return fail(error, SVDAG_ERR_MALFORMED,
                            "%s: PLY header line %u: cannot read the property line '%s'", file,
                            line_number, shown(line).c_str());
            }
            out.elements.back().properties.push_back(p);
        } else {
            return fail(error, SVDAG_ERR_MALFORMED, "%s: PLY header line %u: unexpected line '%s'",
                        file, line_number, shown(line).c_str());
        }
    }
    if (!ended)
        return fail(error, SVDAG_ERR_MALFORMED,
                    "%s: the PLY header has no end_header line (truncated?)", file);
    if (!have_format)
        return fail(error, SVDAG_ERR_MALFORMED, "%s: the PLY header has no format line", file);
    out.body_offset = pos;
    return SVDAG_OK;
}

uint64_t ply_min_element_bytes(const PlyHeader &header, const PlyElement &element) {
    uint64_t bytes = 0;
    for (const PlyProperty &p : element.properties) {
        if (header.encoding == PlyEncoding::Ascii)
            bytes += 2;
        else
            bytes += ply_type_size(p.is_list ? p.count_type : p.type);
    }
    return bytes;
}

svdag_result check_ply_body(const PlyHeader &header, uint64_t file_size, const std::string &path,
                            svdag_error *error) {
    uint64_t left = file_size > header.body_offset ? file_size - header.body_offset : 0;
    // ASCII: the last value of the file needs no separator.
    if (header.encoding == PlyEncoding::Ascii) left += 1;
    for (const PlyElement &e : header.elements) {
        if (e.count == 0) continue;
        uint64_t each = ply_min_element_bytes(header, e);
        if (each == 0)
            return fail(error, SVDAG_ERR_MALFORMED,
                        "%s: PLY element '%s' declares %" PRIu64 " entries but has no properties",
                        path.c_str(), e.name.c_str(), e.count);
        if (e.count > left / each)
            return fail(error, SVDAG_ERR_TRUNCATED,
                        "%s: PLY element '%s' declares %" PRIu64 " entries of at least %" PRIu64
                        " bytes, but only %" PRIu64 " bytes follow (truncated or damaged file)",
                        path.c_str(), e.name.c_str(), e.count, each, left);
        left -= e.count * each;
    }
    return SVDAG_OK;
}

double ply_read_binary(const uint8_t *p, PlyType t, bool big) {
    uint8_t b[8];
    size_t n = ply_type_size(t);
    for (size_t i = 0; i < n; i++) b[i] = big ? p[n - 1 - i] : p[i];
    switch (t) {
    case PlyType::Int8: return double(int8_t(b[0]));
    case PlyType::UInt8: return double(b[0]);
    case PlyType::Int16: {
        int16_t v;
        std::memcpy(&v, b, 2);
        return v;
    }
    case PlyType::UInt16: {
        uint16_t v;
        std::memcpy(&v, b, 2);
        return v;
    }
    case PlyType::Int32: {
        int32_t v;
        std::memcpy(&v, b, 4);
        return v;
    }
    case PlyType::UInt32: {
        uint32_t v;
        std::memcpy(&v, b, 4);
        return v;
    }
    case PlyType::Float32: {
        float v;
        std::memcpy(&v, b, 4);
        return double(v);
    }
    case PlyType::Float64: {
        double v;
        std::memcpy(&v, b, 8);
        return v;
    }
    default: return 0;
    }
}

} // namespace svdag_mesh_impl
