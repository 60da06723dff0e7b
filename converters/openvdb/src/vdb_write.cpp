/*
 * vdb_write.cpp - svdag -> OpenVDB: voxels to a BoolGrid/MaskGrid in the
 * file's world transform, attribute streams to FloatGrid/Vec3SGrid,
 * optional coarser level-of-detail topology grids, written atomically.
 */
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <sstream>
#include <sys/stat.h>
#include <unistd.h>

#include <openvdb/openvdb.h>
#include <openvdb/io/File.h>

#include "vdb_internal.h"

namespace svdag_vdb {

namespace {

bool metadata_string(const svdag_reader *reader, const char *key, std::string &out) {
    const char *value = nullptr;
    size_t length = 0;
    if (svdag_reader_metadata_get(reader, key, &value, &length) != SVDAG_OK) return false;
    out.assign(value, length);
    return true;
}

/* Parses `count` space-separated finite numbers; false on any other
 * syntax, which readers ignore (META-007). */
bool parse_numbers(const std::string &text, double *out, size_t count) {
    const char *p = text.c_str();
    for (size_t n = 0; n < count; ++n) {
        if (n) {
            if (*p != ' ') return false;
            ++p;
        }
        char *end = nullptr;
        errno = 0;
        out[n] = std::strtod(p, &end);
        if (end == p || errno == ERANGE || !std::isfinite(out[n])) return false;
        p = end;
    }
    return *p == '\0';
}

/* M of spec section 5.1: svdag.transform, else diag(voxel size), else I. */
openvdb::Mat4d world_matrix(const svdag_reader *reader) {
    openvdb::Mat4d m = openvdb::Mat4d::identity();
    std::string text;
    double v[16];
    if (metadata_string(reader, "svdag.transform", text) && parse_numbers(text, v, 16) &&
        v[3] == 0 && v[7] == 0 && v[11] == 0 && v[15] == 1) {
        for (int r = 0; r < 4; ++r)
            for (int c = 0; c < 4; ++c) m[r][c] = v[4 * r + c];
        return m;
    }
    if (metadata_string(reader, "svdag.voxel_size", text) && parse_numbers(text, v, 3) && v[0] > 0 &&
        v[1] > 0 && v[2] > 0) {
        for (int a = 0; a < 3; ++a) m[a][a] = v[a];
    }
    return m;
}

/* One attribute stream turned into a grid. */
struct AttributeGrid {
    uint32_t stream = 0;
    svdag_attribute_stream_info info{};
    openvdb::FloatGrid::Ptr scalar;
    openvdb::Vec3SGrid::Ptr vector;
    std::unique_ptr<openvdb::FloatGrid::Accessor> scalar_access;
    std::unique_ptr<openvdb::Vec3SGrid::Accessor> vector_access;
};

float channel_value(const svdag_attribute_stream_info &info, const uint8_t *element, uint32_t c) {
    switch (info.channel_type) {
    case SVDAG_CHANNEL_U8: {
        const uint8_t code = element[c];
        if (info.semantic == SVDAG_SEMANTIC_COLOR_SRGB && c < 3) return srgb8_to_linear(code);
        return code / 255.0f;
    }
    case SVDAG_CHANNEL_U16: {
        uint16_t v;
        std::memcpy(&v, element + 2 * c, 2);
        return v / 65535.0f;
    }
    default: {
        float f;
        std::memcpy(&f, element + 4 * c, 4);
        return f;
    }
    }
}

template <typename GridPtr> void write_atomically(const std::string &path, const openvdb::GridPtrVec &grids,
                                                  uint32_t compression, GridPtr) {
    std::string tmp = path + ".tmp-XXXXXX";
    std::vector<char> name(tmp.begin(), tmp.end());
    name.push_back('\0');
    const int fd = mkstemp(name.data());
    if (fd < 0) fail(SVDAG_VDB_ERR_IO, path + ": cannot create a temporary file beside it: " + std::strerror(errno));
    // mkstemp creates the file 0600; give it the mode a plain create would.
    const mode_t mask = umask(0);
    umask(mask);
    if (fchmod(fd, 0666 & ~mask) != 0) {
        // Not fatal: the file is still written, only with narrower permissions.
    }
    close(fd);
    tmp = name.data();
    try {
        openvdb::io::File file(tmp);
        if (compression != UINT32_MAX) file.setCompression(compression);
        file.write(grids);
        file.close();
    } catch (const std::exception &e) {
        std::remove(tmp.c_str());
        fail(SVDAG_VDB_ERR_IO, path + ": writing the OpenVDB file failed: " + e.what());
    }
    if (std::rename(tmp.c_str(), path.c_str()) != 0) {
        const int err = errno;
        std::remove(tmp.c_str());
        fail(SVDAG_VDB_ERR_IO, path + ": cannot rename the temporary file: " + std::strerror(err));
    }
}

template <typename TopologyGrid>
void convert(const svdag_reader *reader, const char *out_path, const svdag_svdag_to_vdb_options &o,
             svdag_vdb_convert_stats *stats) {
    svdag_info info{};
    info.struct_size = sizeof info;
    svdag_result r = svdag_reader_info(reader, &info);
    if (r != SVDAG_OK) fail_svdag(r, nullptr, "reading the file information");
    const openvdb::Mat4d m = world_matrix(reader);
    openvdb::math::Transform::Ptr transform = openvdb::math::Transform::createLinearTransform(m);

    std::string name;
    if (o.grid_name && *o.grid_name)
        name = o.grid_name;
    else if (!metadata_string(reader, "svdag.grid_name", name) || name.empty())
        name = "voxels";

    typename TopologyGrid::Ptr topology = TopologyGrid::create();
    topology->setName(name);
    topology->setTransform(transform);
    typename TopologyGrid::Accessor topology_access = topology->getAccessor();

    // Coarser levels: voxel (x >> k, y >> k, z >> k) in grid coordinates,
    // with a transform that puts its center where the 2^k fine voxels'
    // center is: [C 1] * A_k * M, A_k = scale 2^k, shift (2^k - 1)/2 + origin.
    uint32_t lod_levels = o.lod_levels;
    if (lod_levels > info.depth) lod_levels = info.depth;
    std::vector<typename TopologyGrid::Ptr> lods;
    std::vector<typename TopologyGrid::Accessor> lod_access;
    for (uint32_t k = 1; k <= lod_levels; ++k) {
        const double scale = std::ldexp(1.0, int(k));
        openvdb::Mat4d a = openvdb::Mat4d::identity();
        for (int axis = 0; axis < 3; ++axis) {
            a[axis][axis] = scale;
            a[3][axis] = (scale - 1.0) / 2.0 + info.origin[axis];
        }
        typename TopologyGrid::Ptr g = TopologyGrid::create();
        g->setName(name + "_lod" + std::to_string(k));
        g->setTransform(openvdb::math::Transform::createLinearTransform(a * m));
        g->insertMeta("svdag_lod", openvdb::Int32Metadata(int32_t(k)));
        lods.push_back(g);
    }
    for (auto &g : lods) lod_access.push_back(g->getAccessor());

    std::vector<std::unique_ptr<AttributeGrid>> attributes;
    std::string attribute_name;
    metadata_string(reader, "openvdb.attribute_grid", attribute_name);
    if (!o.no_attributes && info.counters != SVDAG_COUNTERS_NONE) {
        for (uint32_t s = 0; s < info.attribute_stream_count; ++s) {
            auto a = std::make_unique<AttributeGrid>();
            a->stream = s;
            a->info.struct_size = sizeof a->info;
            r = svdag_reader_attribute_stream(reader, s, &a->info);
            if (r != SVDAG_OK) fail_svdag(r, nullptr, "reading an attribute stream");
            std::string grid_name = attribute_name;
            if (grid_name.empty() || s > 0) grid_name.clear();
            if (a->info.channel_count == 1) {
                if (grid_name.empty()) grid_name = name + (s ? "_value" + std::to_string(s) : "_value");
                a->scalar = openvdb::FloatGrid::create(0.0f);
                a->scalar->setName(grid_name);
                a->scalar->setTransform(transform);
                if (a->info.semantic == SVDAG_SEMANTIC_SCALAR) a->scalar->setGridClass(openvdb::GRID_FOG_VOLUME);
                a->scalar_access = std::make_unique<openvdb::FloatGrid::Accessor>(a->scalar->getAccessor());
            } else if (a->info.channel_count == 3 || a->info.channel_count == 4) {
                const bool color = a->info.semantic == SVDAG_SEMANTIC_COLOR_SRGB ||
                                   a->info.semantic == SVDAG_SEMANTIC_COLOR_LINEAR;
                if (grid_name.empty())
                    grid_name = color ? (s ? "Cd" + std::to_string(s) : "Cd") : name + "_vector" + std::to_string(s);
                a->vector = openvdb::Vec3SGrid::create(openvdb::Vec3s(0.0f));
                a->vector->setName(grid_name);
                a->vector->setTransform(transform);
                a->vector_access = std::make_unique<openvdb::Vec3SGrid::Accessor>(a->vector->getAccessor());
            } else {
                continue; // 2 or 5..16 channels have no OpenVDB grid type here
            }
            attributes.push_back(std::move(a));
        }
    }

    struct Context {
        const svdag_reader *reader;
        const svdag_info *info;
        typename TopologyGrid::Accessor *topology;
        std::vector<typename TopologyGrid::Accessor> *lods;
        std::vector<std::unique_ptr<AttributeGrid>> *attributes;
        const svdag_svdag_to_vdb_options *options;
        uint64_t done;
        std::vector<uint8_t> element;
        std::string failure;
    } ctx{reader, &info, &topology_access, &lod_access, &attributes, &o, 0, std::vector<uint8_t>(64), {}};

    auto callback = [](void *user, const uint32_t *xyz, const uint64_t *index, size_t count) -> int {
        auto &c = *static_cast<Context *>(user);
        try {
            const int32_t *origin = c.info->origin;
            for (size_t n = 0; n < count; ++n) {
                const uint32_t *p = xyz + 3 * n;
                const openvdb::Coord coord(static_cast<int32_t>(int64_t(p[0]) + origin[0]),
                                           static_cast<int32_t>(int64_t(p[1]) + origin[1]),
                                           static_cast<int32_t>(int64_t(p[2]) + origin[2]));
                if constexpr (std::is_same<TopologyGrid, openvdb::BoolGrid>::value)
                    c.topology->setValueOn(coord, true);
                else
                    c.topology->setValueOn(coord);
                for (size_t k = 0; k < c.lods->size(); ++k) {
                    const openvdb::Coord q(static_cast<int32_t>(p[0] >> (k + 1)),
                                           static_cast<int32_t>(p[1] >> (k + 1)),
                                           static_cast<int32_t>(p[2] >> (k + 1)));
                    if constexpr (std::is_same<TopologyGrid, openvdb::BoolGrid>::value)
                        (*c.lods)[k].setValueOn(q, true);
                    else
                        (*c.lods)[k].setValueOn(q);
                }
                if (!index) continue;
                for (auto &a : *c.attributes) {
                    if (index[n] >= a->info.element_count) continue;
                    const uint8_t *element =
                        static_cast<const uint8_t *>(a->info.data) + index[n] * a->info.element_size;
                    if (a->scalar_access) {
                        a->scalar_access->setValueOn(coord, channel_value(a->info, element, 0));
                    } else {
                        a->vector_access->setValueOn(
                            coord, openvdb::Vec3s(channel_value(a->info, element, 0), channel_value(a->info, element, 1),
                                                  channel_value(a->info, element, 2)));
                    }
                }
            }
            c.done += count;
            if (c.options->progress)
                c.options->progress(c.options->progress_user, "voxels", c.done, c.info->voxel_count);
        } catch (const std::bad_alloc &) {
            c.failure = "out of memory";
            return 1;
        }
        return 0;
    };
    for (uint32_t part = 0; part < info.part_count; ++part) {
        r = svdag_reader_foreach_voxel(reader, part, callback, &ctx);
        if (!ctx.failure.empty()) fail(SVDAG_VDB_ERR_OUT_OF_MEMORY, "building the OpenVDB grids: " + ctx.failure);
        if (r != SVDAG_OK) fail_svdag(r, nullptr, "enumerating the voxels");
    }

    // Constant, fully active leaves become tiles: the active-voxel set is
    // unchanged and the file is what OpenVDB itself would write.
    topology->tree().prune();
    for (auto &g : lods) g->tree().prune();

    // A fog volume's density comes back under its own name; the voxels
    // then need another one, or the file would hold two grids "density".
    for (auto &a : attributes) {
        const std::string attribute = a->scalar ? a->scalar->getName() : a->vector->getName();
        if (attribute == name) {
            topology->setName(name + "_voxels");
            break;
        }
    }
    openvdb::GridPtrVec grids;
    grids.push_back(topology);
    for (auto &a : attributes) {
        if (a->scalar) grids.push_back(a->scalar);
        if (a->vector) grids.push_back(a->vector);
    }
    for (auto &g : lods) grids.push_back(g);

    uint32_t compression = UINT32_MAX;
    switch (o.compression) {
    case SVDAG_VDB_COMPRESSION_NONE: compression = openvdb::io::COMPRESS_NONE; break;
    case SVDAG_VDB_COMPRESSION_ZIP: compression = openvdb::io::COMPRESS_ZIP | openvdb::io::COMPRESS_ACTIVE_MASK; break;
    case SVDAG_VDB_COMPRESSION_BLOSC:
        compression = openvdb::io::COMPRESS_BLOSC | openvdb::io::COMPRESS_ACTIVE_MASK;
        break;
    default: break;
    }
    write_atomically(out_path, grids, compression, topology);
    if (stats) {
        stats->voxel_count = info.voxel_count;
        stats->active_voxel_count = topology->activeVoxelCount();
        stats->depth = info.depth;
        std::memcpy(stats->origin, info.origin, sizeof stats->origin);
        stats->has_attribute = attributes.empty() ? 0 : (attributes[0]->vector ? 1 : 2);
        stats->grid_count = uint32_t(grids.size());
    }
}

} // namespace

void reader_to_openvdb(const svdag_reader *reader, const char *out_path,
                       const svdag_svdag_to_vdb_options &options, svdag_vdb_convert_stats *stats) {
    openvdb::initialize();
    if (options.topology == SVDAG_VDB_TOPOLOGY_MASK)
        convert<openvdb::MaskGrid>(reader, out_path, options, stats);
    else
        convert<openvdb::BoolGrid>(reader, out_path, options, stats);
}

} // namespace svdag_vdb
