// ply_format.hpp - the PLY header: elements, properties and encodings, and
// the least number of body bytes a header's declarations need. Shared by the
// point-cloud reader and the check that runs before Assimp reads a mesh PLY,
// so no declared count is believed before the bytes for it are present.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "svdag.h"

namespace svdag_mesh_impl {

enum class PlyType {
    Int8,
    UInt8,
    Int16,
    UInt16,
    Int32,
    UInt32,
    Float32,
    Float64,
    Invalid
};
enum class PlyEncoding {
    Ascii,
    Little,
    Big
};

struct PlyProperty {
    std::string name;
    PlyType type = PlyType::Invalid;
    bool is_list = false;
    PlyType count_type = PlyType::Invalid;
};

struct PlyElement {
    std::string name;
    uint64_t count = 0;
    std::vector<PlyProperty> properties;
};

struct PlyHeader {
    PlyEncoding encoding = PlyEncoding::Ascii;
    std::vector<PlyElement> elements;
    size_t body_offset = 0; // first byte after "end_header\n"
};

size_t ply_type_size(PlyType type);

// Parses the header of a PLY file held in data. Fails with
// SVDAG_ERR_MALFORMED naming the offending line.
svdag_result parse_ply_header(const std::vector<uint8_t> &data, const std::string &path,
                              PlyHeader &out, svdag_error *error);

// Bytes one element takes at the least: binary, the fixed-size properties
// plus each list's count field (a list may be empty); ASCII, one digit and
// one separator per value.
uint64_t ply_min_element_bytes(const PlyHeader &header, const PlyElement &element);

// Fails with SVDAG_ERR_TRUNCATED when the declared elements cannot fit in
// the bytes after the header, naming the element, its count and the sizes.
svdag_result check_ply_body(const PlyHeader &header, uint64_t file_size, const std::string &path,
                            svdag_error *error);

// One binary value as a double.
double ply_read_binary(const uint8_t *p, PlyType type, bool big_endian);

} // namespace svdag_mesh_impl
