/*
 * vdb_write.cpp - svdag -> OpenVDB: the DAG's voxels to a BoolGrid/MaskGrid
 * in the file's world transform, attribute streams to FloatGrid/Vec3SGrid,
 * optional coarser level-of-detail topology grids, written atomically.
 *
 * The topology is written by walking the DAG, not its voxels: a subtree
 * that is full (every voxel set; found once per shared DAG node and
 * remembered) becomes an OpenVDB tile of its size, bricks set their leaf
 * bits from the 64-bit mask. A file of a few KB can hold 2^63 voxels in 21
 * nodes; it costs what its tiles cost. Before anything is built, the same
 * walk over the distinct DAG nodes counts the OpenVDB nodes and tiles the
 * output needs, and the conversion is refused when their memory is above
 * the caller's limit. Attributes need a value per voxel, so attribute
 * grids are filled per voxel, within the same estimate.
 */
#define SVDAG_EXPERIMENTAL /* the direct traversal API (svdag.h): the DAG walk above */
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <iomanip>
#include <sstream>
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>
#include <unordered_map>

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
    if (metadata_string(reader, "svdag.voxel_size", text) && parse_numbers(text, v, 3) &&
        v[0] > 0 && v[1] > 0 && v[2] > 0) {
        for (int a = 0; a < 3; ++a) m[a][a] = v[a];
    }
    return m;
}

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

const char *semantic_text(svdag_semantic s) {
    switch (s) {
    case SVDAG_SEMANTIC_COLOR_SRGB: return "color-srgb";
    case SVDAG_SEMANTIC_COLOR_LINEAR: return "color-linear";
    case SVDAG_SEMANTIC_NORMAL: return "normal";
    case SVDAG_SEMANTIC_SCALAR: return "scalar";
    default: return "generic";
    }
}

/* One grid made from channels [first, first + count) of a stream: a
 * Vec3SGrid for three channels, a FloatGrid for one. */
struct AttributeGrid {
    uint32_t stream = 0;
    uint32_t first = 0, count = 0;
    svdag_attribute_stream_info info{};
    openvdb::FloatGrid::Ptr scalar;
    openvdb::Vec3SGrid::Ptr vector;
    std::unique_ptr<openvdb::FloatGrid::Accessor> scalar_access;
    std::unique_ptr<openvdb::Vec3SGrid::Accessor> vector_access;
    openvdb::GridBase::Ptr base() const {
        return scalar ? openvdb::GridBase::Ptr(scalar) : openvdb::GridBase::Ptr(vector);
    }
};

void write_atomically(const std::string &path, const openvdb::GridPtrVec &grids,
                      uint32_t compression) {
    // A fresh name beside the target, created exclusively with mode 0666:
    // the kernel applies the umask, as for any new file (mkstemp would make
    // it 0600, and reading the umask means setting it, process-wide).
    std::string tmp;
    for (unsigned attempt = 0;; ++attempt) {
        char suffix[64];
        std::snprintf(suffix, sizeof suffix, ".tmp-%ld-%u-%08lx", long(getpid()), attempt,
                      (unsigned long)(std::rand() ^ (long(now_seconds() * 1e6) & 0xffffffffL)));
        tmp = path + suffix;
        const int fd = open(tmp.c_str(), O_CREAT | O_EXCL | O_WRONLY | O_CLOEXEC, 0666);
        if (fd >= 0) {
            close(fd);
            break;
        }
        if (errno != EEXIST || attempt > 100)
            fail(SVDAG_ERR_IO,
                 path + ": cannot create a temporary file beside it: " + std::strerror(errno));
    }
    try {
        openvdb::io::File file(tmp);
        if (compression != UINT32_MAX) file.setCompression(compression);
        file.write(grids);
        file.close();
    } catch (const std::exception &e) {
        std::remove(tmp.c_str());
        fail(SVDAG_ERR_IO, path + ": writing the OpenVDB file failed: " + e.what());
    }
    if (std::rename(tmp.c_str(), path.c_str()) != 0) {
        const int err = errno;
        std::remove(tmp.c_str());
        fail(SVDAG_ERR_IO, path + ": cannot rename the temporary file: " + std::strerror(err));
    }
}

/* What the subtree of one DAG node needs in OpenVDB, computed once per
 * distinct node (nodes are shared; the walk visits each once). Counts
 * assume blocks aligned to the node sizes (8, 128, 4096), which holds when
 * the origin is a multiple of 4096 and is close otherwise. */
struct NodeCost {
    bool solid = false;
    double leaves = 0;       /* 8^3 leaves of the topology grid            */
    double lowers = 0;       /* 128^3 internal nodes                        */
    double uppers = 0;       /* 4096^3 internal nodes                       */
    double root_tiles = 0;   /* 4096^3 tiles in the root table              */
    double dense_leaves = 0; /* leaves with full subtrees expanded (attributes) */
};

struct DagWalk {
    const svdag_reader *reader;
    uint32_t part;
    uint32_t depth; /* part depth */
    std::unordered_map<uint64_t, NodeCost> memo;

    static uint64_t key(const svdag_node_ref &n) { return uint64_t(n.file_level) << 56 | n.offset; }

    void check(svdag_result r, const char *what) {
        if (r != SVDAG_OK) fail_svdag(r, nullptr, what);
    }

    /* Cost of the subtree of node (size 2^(depth - level)). */
    const NodeCost &cost(const svdag_node_ref &node) {
        const uint64_t k = key(node);
        auto found = memo.find(k);
        if (found != memo.end()) return found->second;
        NodeCost c;
        const uint32_t log_size = depth - node.level;
        if (node.level + 2 == depth) {
            uint64_t mask = 0;
            check(svdag_reader_brick_mask(reader, part, &node, &mask), "reading a brick");
            c.solid = mask == ~uint64_t(0);
            c.leaves = c.dense_leaves = 0.125; // an eighth of an 8^3 leaf
        } else {
            svdag_node_ref children[8];
            check(svdag_reader_node_children(reader, part, &node, children), "reading a node");
            c.solid = node.child_mask == 0xFF;
            NodeCost sum;
            for (int i = 0; i < 8; ++i) {
                if (!(node.child_mask >> i & 1)) continue;
                const NodeCost &child = cost(children[i]);
                c.solid = c.solid && child.solid;
                sum.leaves += child.leaves;
                sum.lowers += child.lowers;
                sum.uppers += child.uppers;
                sum.root_tiles += child.root_tiles;
                sum.dense_leaves += child.dense_leaves;
            }
            c.dense_leaves = log_size <= 3 ? 1 : sum.dense_leaves;
            if (c.solid) {
                // One tile: in a lower node (8^3), an upper node (128^3),
                // the root (4096^3 each).
                c.leaves = log_size < 3 ? sum.leaves : 0;
                c.lowers = log_size < 7 ? sum.lowers : 0;
                c.uppers = log_size < 12 ? sum.uppers : 0;
                c.root_tiles = log_size >= 12 ? std::ldexp(1.0, int(3 * (log_size - 12))) : 0;
            } else {
                c.leaves = log_size == 3 ? 1 : sum.leaves;
                c.lowers = log_size == 7 ? 1 : sum.lowers;
                c.uppers = log_size == 12 ? 1 : sum.uppers;
                c.root_tiles = sum.root_tiles;
            }
            // A part smaller than a leaf or node still needs one.
        }
        return memo.emplace(k, c).first->second;
    }
};

template <typename TopologyGrid>
void convert(const svdag_reader *reader, const char *out_path,
             const svdag_vdb_from_svdag_options &o, svdag_vdb_convert_stats *stats) {
    using TopologyTree = typename TopologyGrid::TreeType;
    constexpr bool kBool = std::is_same<TopologyGrid, openvdb::BoolGrid>::value;
    Reporter reporter(o.report, o.report_user, stats);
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

    // ---- the attribute streams and how their channels become grids ----
    std::vector<std::unique_ptr<AttributeGrid>> attributes;
    std::string attribute_name;
    metadata_string(reader, "openvdb.attribute_grid", attribute_name);
    for (uint32_t s = 0; s < info.attribute_stream_count && info.counters != SVDAG_COUNTERS_NONE;
         ++s) {
        svdag_attribute_stream_info stream{};
        stream.struct_size = sizeof stream;
        r = svdag_reader_attribute_stream(reader, s, &stream);
        if (r != SVDAG_OK) {
            // Decoded on first use: the rule and the bound that stopped it.
            svdag_error detail{};
            if (svdag_reader_check_stream(reader, s, &detail) != r) detail = svdag_error{};
            fail_svdag(r, &detail, "reading attribute stream " + std::to_string(s));
        }
        const std::string stream_label = "attribute stream " + std::to_string(s);
        if (o.no_attributes) {
            reporter.dropped(SVDAG_VDB_DROPPED_ATTRIBUTE, stream_label,
                             stream_label + " (" + std::to_string(stream.channel_count) +
                                 " channels) is not written: --no-attributes");
            continue;
        }
        if (!stream.decodable) {
            reporter.dropped(SVDAG_VDB_DROPPED_ATTRIBUTE, stream_label,
                             stream_label + " uses a color codec this build cannot decode (" +
                                 svdag_color_codec_name(stream.color_codec) +
                                 "); it is not written");
            continue;
        }
        const bool color = stream.semantic == SVDAG_SEMANTIC_COLOR_SRGB ||
                           stream.semantic == SVDAG_SEMANTIC_COLOR_LINEAR;
        std::string base = s == 0 && !attribute_name.empty() ? attribute_name : std::string();
        if (base.empty())
            base = stream.channel_count == 1 ? name + (s ? "_value" + std::to_string(s) : "_value")
                   : color                   ? (s ? "Cd" + std::to_string(s) : std::string("Cd"))
                           : name + "_vector" + (s ? std::to_string(s) : std::string());
        // Channels in groups: three to a Vec3SGrid, the rest one to a
        // FloatGrid; 1 channel keeps the base name, 3 too (and a colour's
        // alpha becomes "<base>_alpha").
        for (uint32_t first = 0; first < stream.channel_count;) {
            auto a = std::make_unique<AttributeGrid>();
            a->stream = s;
            a->info = stream;
            a->first = first;
            a->count = stream.channel_count - first >= 3 ? 3 : 1;
            std::string grid_name = base;
            if (stream.channel_count != 1 && stream.channel_count != 3) {
                if (color && stream.channel_count == 4 && first == 3)
                    grid_name = base + "_alpha";
                else if (!(color && first == 0))
                    grid_name = base + "_c" + std::to_string(first) +
                                (a->count == 3 ? "_" + std::to_string(first + 2) : std::string());
            }
            if (a->count == 1) {
                a->scalar = openvdb::FloatGrid::create(0.0f);
                a->scalar->setName(grid_name);
                a->scalar->setTransform(transform);
                if (stream.semantic == SVDAG_SEMANTIC_SCALAR)
                    a->scalar->setGridClass(openvdb::GRID_FOG_VOLUME);
                a->scalar_access =
                    std::make_unique<openvdb::FloatGrid::Accessor>(a->scalar->getAccessor());
            } else {
                a->vector = openvdb::Vec3SGrid::create(openvdb::Vec3s(0.0f));
                a->vector->setName(grid_name);
                a->vector->setTransform(transform);
                a->vector_access =
                    std::make_unique<openvdb::Vec3SGrid::Accessor>(a->vector->getAccessor());
            }
            openvdb::GridBase::Ptr g = a->base();
            g->insertMeta(
                "svdag_role",
                openvdb::StringMetadata(
                    a->count == 1 && stream.channel_count == 1
                        ? (stream.semantic == SVDAG_SEMANTIC_SCALAR ? "scalar" : "channel")
                    : color && first == 0 ? "color"
                                          : "channels"));
            g->insertMeta("svdag_semantic",
                          openvdb::StringMetadata(semantic_text(stream.semantic)));
            g->insertMeta("svdag_stream", openvdb::Int32Metadata(int32_t(s)));
            g->insertMeta("svdag_channels", openvdb::Vec2IMetadata(
                                                openvdb::Vec2i(int32_t(first), int32_t(a->count))));
            first += a->count;
            attributes.push_back(std::move(a));
        }
        if (s > 0)
            reporter.dropped(SVDAG_VDB_DROPPED_ATTRIBUTE, stream_label,
                             stream_label +
                                 " is written as its own grid(s); svdag_vdb_to_svdag takes one "
                                 "attribute stream back");
    }
    if (info.part_count > 1)
        reporter.dropped(
            SVDAG_VDB_DROPPED_PARTS, "",
            "the file's " + std::to_string(info.part_count) +
                " parts are merged into one grid (OpenVDB grids have no parts); where parts "
                "share a voxel, the attribute of the last part is kept");

    // ---- the estimate, over the distinct DAG nodes of every part ----
    uint32_t lod_levels = o.lod_levels;
    if (lod_levels > info.depth) lod_levels = info.depth;
    NodeCost total;
    std::vector<DagWalk> walks;
    for (uint32_t part = 0; part < info.part_count; ++part) {
        svdag_part_info p{};
        p.struct_size = sizeof p;
        r = svdag_reader_part(reader, part, &p);
        if (r != SVDAG_OK) fail_svdag(r, nullptr, "reading the part table");
        walks.push_back(DagWalk{reader, part, p.depth, {}});
        svdag_node_ref root;
        r = svdag_reader_root_node(reader, part, &root);
        if (r == SVDAG_ERR_NOT_FOUND) continue; // an empty part
        if (r != SVDAG_OK) fail_svdag(r, nullptr, "reading a part's root");
        const NodeCost &c = walks.back().cost(root);
        total.leaves += std::max(c.leaves, 1.0);
        total.lowers += std::max(c.lowers, 1.0);
        total.uppers += std::max(c.uppers, 1.0);
        total.root_tiles += c.root_tiles;
        total.dense_leaves += std::max(c.dense_leaves, 1.0);
    }
    using Leaf = typename TopologyTree::LeafNodeType;
    using Lower = typename TopologyTree::RootNodeType::ChildNodeType::ChildNodeType;
    using Upper = typename TopologyTree::RootNodeType::ChildNodeType;
    // A root table entry is a std::map node: key, child pointer, tile value
    // and the tree's links, about 80 bytes with malloc's overhead.
    double need = total.root_tiles * 80 + total.uppers * double(sizeof(Upper)) +
                  total.lowers * double(sizeof(Lower)) + total.leaves * double(sizeof(Leaf));
    need *= 1.0 + (lod_levels ? 1.0 / 7.0 : 0.0); // coarser levels: a seventh more, together
    for (const auto &a : attributes)
        need += total.dense_leaves * (a->scalar ? double(sizeof(openvdb::FloatTree::LeafNodeType))
                                                : double(sizeof(openvdb::Vec3STree::LeafNodeType)));
    const uint64_t limit = memory_limit(o.max_memory);
    if (limit != UINT64_MAX && need > double(limit)) {
        std::ostringstream s;
        s << std::fixed << std::setprecision(0);
        s << "the OpenVDB grids of this file need about " << bytes_text(need) << " ("
          << total.root_tiles << " root tiles, " << total.uppers << " upper and " << total.lowers
          << " lower nodes, " << total.leaves << " leaves"
          << (attributes.empty() ? "" : ", and per-voxel attribute leaves") << ") for "
          << info.voxel_count << " voxels, above the limit of " << bytes_text(double(limit))
          << " (max_memory)";
        fail(SVDAG_ERR_LIMIT_EXCEEDED, s.str());
    }

    // ---- the grids ----
    typename TopologyGrid::Ptr topology = TopologyGrid::create();
    topology->setName(name);
    topology->setTransform(transform);
    std::vector<typename TopologyGrid::Ptr> lods;
    for (uint32_t k = 1; k <= lod_levels; ++k) {
        // Voxel (x >> k, y >> k, z >> k) in grid coordinates, with a
        // transform that puts its center where the 2^k fine voxels' center
        // is: [C 1] * A_k * M, A_k = scale 2^k, shift (2^k - 1)/2 + origin.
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
        g->insertMeta("svdag_role", openvdb::StringMetadata("lod"));
        lods.push_back(g);
    }

    // Topology from the DAG: tiles for full subtrees, bits for bricks.
    typename TopologyGrid::Accessor access = topology->getAccessor();
    std::vector<typename TopologyGrid::Accessor> lod_access;
    for (auto &g : lods) lod_access.push_back(g->getAccessor());
    uint64_t tiles = 0, visited = 0;
    const uint64_t node_total = [&] {
        uint64_t n = 0;
        for (const auto &w : walks) n += w.memo.size();
        return n;
    }();
    const int64_t origin[3] = {info.origin[0], info.origin[1], info.origin[2]};
    auto set_on = [&](typename TopologyGrid::Accessor &acc, const openvdb::Coord &c) {
        if constexpr (kBool)
            acc.setValueOn(c, true);
        else
            acc.setValueOn(c);
    };
    std::function<void(DagWalk &, const svdag_node_ref &, int64_t, int64_t, int64_t)> walk =
        [&](DagWalk &w, const svdag_node_ref &node, int64_t x, int64_t y, int64_t z) {
            const uint32_t log_size = w.depth - node.level;
            const int64_t size = int64_t(1) << log_size;
            if ((++visited & 4095) == 0 && o.progress)
                o.progress(o.progress_user, "voxels", std::min(visited, node_total), node_total);
            if (w.memo.at(DagWalk::key(node)).solid && log_size >= 3) {
                const openvdb::Coord lo(int32_t(x + origin[0]), int32_t(y + origin[1]),
                                        int32_t(z + origin[2]));
                const openvdb::CoordBBox box(lo, lo.offsetBy(int32_t(size - 1)));
                topology->tree().sparseFill(box, true, true);
                ++tiles;
                for (uint32_t k = 1; k <= lods.size(); ++k) {
                    const openvdb::Coord l(int32_t(x >> k), int32_t(y >> k), int32_t(z >> k));
                    const int32_t extent = int32_t(std::max<int64_t>(size >> k, 1));
                    lods[k - 1]->tree().sparseFill(openvdb::CoordBBox(l, l.offsetBy(extent - 1)),
                                                   true, true);
                }
                return;
            }
            for (uint32_t k = 1; k <= lods.size(); ++k)
                if (k == log_size)
                    set_on(lod_access[k - 1],
                           openvdb::Coord(int32_t(x >> k), int32_t(y >> k), int32_t(z >> k)));
            if (node.level + 2 == w.depth) {
                uint64_t mask = 0;
                w.check(svdag_reader_brick_mask(w.reader, w.part, &node, &mask), "reading a brick");
                for (uint64_t bits = mask; bits;) {
                    const uint32_t bit = uint32_t(__builtin_ctzll(bits));
                    bits &= bits - 1;
                    uint32_t bx, by, bz;
                    svdag_morton_decode(bit, &bx, &by, &bz);
                    set_on(access,
                           openvdb::Coord(int32_t(x + bx + origin[0]), int32_t(y + by + origin[1]),
                                          int32_t(z + bz + origin[2])));
                    if (!lods.empty())
                        set_on(lod_access[0],
                               openvdb::Coord(int32_t((x + bx) >> 1), int32_t((y + by) >> 1),
                                              int32_t((z + bz) >> 1)));
                }
                return;
            }
            svdag_node_ref children[8];
            w.check(svdag_reader_node_children(w.reader, w.part, &node, children),
                    "reading a node");
            const int64_t half_size = size / 2;
            for (uint32_t i = 0; i < 8; ++i) {
                if (!(node.child_mask >> i & 1)) continue;
                uint32_t cx, cy, cz;
                svdag_morton_decode(i, &cx, &cy, &cz);
                walk(w, children[i], x + cx * half_size, y + cy * half_size, z + cz * half_size);
            }
        };
    for (auto &w : walks) {
        svdag_node_ref root;
        if (svdag_reader_root_node(reader, w.part, &root) != SVDAG_OK) continue;
        // A part of lower depth has its voxels 2^(file depth - part depth)
        // times larger; its grid coordinates are those of the file's grid
        // only at full depth, which is what svdag_builder_add_part makes.
        walk(w, root, 0, 0, 0);
    }

    // Attributes: one value per voxel, through sorted batches of indices.
    struct Context {
        const svdag_reader *reader;
        const svdag_info *info;
        std::vector<std::unique_ptr<AttributeGrid>> *attributes;
        const svdag_vdb_from_svdag_options *options;
        uint64_t done;
        std::vector<uint8_t> elements;
        std::string failure;
        svdag_result result;
    } ctx{reader, &info, &attributes, &o, 0, {}, {}, SVDAG_OK};
    auto callback = [](void *user, const uint32_t *xyz, const uint64_t *index,
                       size_t count) -> int {
        auto &c = *static_cast<Context *>(user);
        try {
            if (!index) return 0;
            const int32_t *origin_ = c.info->origin;
            uint32_t stream = UINT32_MAX;
            for (auto &a : *c.attributes) {
                if (a->stream != stream) {
                    stream = a->stream;
                    c.elements.resize(count * a->info.element_size);
                    c.result = svdag_reader_attribute_batch(c.reader, stream, index, count,
                                                            c.elements.data(), c.elements.size());
                    if (c.result != SVDAG_OK) return 1;
                }
                for (size_t n = 0; n < count; ++n) {
                    const uint32_t *p = xyz + 3 * n;
                    const openvdb::Coord coord(
                        static_cast<int32_t>(static_cast<int64_t>(p[0]) + origin_[0]),
                        static_cast<int32_t>(static_cast<int64_t>(p[1]) + origin_[1]),
                        static_cast<int32_t>(static_cast<int64_t>(p[2]) + origin_[2]));
                    const uint8_t *element = c.elements.data() + n * a->info.element_size;
                    if (a->scalar_access)
                        a->scalar_access->setValueOn(coord,
                                                     channel_value(a->info, element, a->first));
                    else
                        a->vector_access->setValueOn(
                            coord, openvdb::Vec3s(channel_value(a->info, element, a->first),
                                                  channel_value(a->info, element, a->first + 1),
                                                  channel_value(a->info, element, a->first + 2)));
                }
            }
            c.done += count;
            if (c.options->progress)
                c.options->progress(c.options->progress_user, "attributes", c.done,
                                    c.info->voxel_count);
        } catch (const std::bad_alloc &) {
            c.failure = "out of memory";
            return 1;
        }
        return 0;
    };
    for (uint32_t part = 0; part < info.part_count && !attributes.empty(); ++part) {
        r = svdag_reader_foreach_voxel(reader, part, callback, &ctx);
        if (!ctx.failure.empty())
            fail(SVDAG_ERR_OUT_OF_MEMORY, "building the OpenVDB grids: " + ctx.failure);
        if (ctx.result != SVDAG_OK) fail_svdag(ctx.result, nullptr, "decoding the attributes");
        if (r != SVDAG_OK) fail_svdag(r, nullptr, "enumerating the voxels");
    }

    // Constant, fully active leaves become tiles: the active-voxel set is
    // unchanged and the file is what OpenVDB itself would write.
    topology->tree().prune();
    for (auto &g : lods) g->tree().prune();

    // A fog volume's density comes back under its own name; the voxels
    // then need another one, or the file would hold two grids "density".
    for (auto &a : attributes)
        if (a->base()->getName() == name) {
            topology->setName(name + "_voxels");
            break;
        }
    // What svdag_vdb_to_svdag needs to convert the file back as it was.
    topology->insertMeta("svdag_role", openvdb::StringMetadata("geometry"));
    topology->insertMeta("svdag_origin", openvdb::Vec3IMetadata(openvdb::Vec3i(
                                             info.origin[0], info.origin[1], info.origin[2])));
    topology->insertMeta("svdag_depth", openvdb::Int32Metadata(int32_t(info.depth)));
    if (!attributes.empty() && attributes[0]->stream == 0 &&
        attributes[0]->info.channel_count <= 3 + 1)
        topology->insertMeta("svdag_attribute",
                             openvdb::StringMetadata(attributes[0]->base()->getName()));
    openvdb::GridPtrVec grids;
    grids.push_back(topology);
    for (auto &a : attributes) grids.push_back(a->base());
    for (auto &g : lods) grids.push_back(g);

    uint32_t compression = UINT32_MAX;
    switch (o.compression) {
    case SVDAG_VDB_COMPRESSION_NONE: compression = openvdb::io::COMPRESS_NONE; break;
    case SVDAG_VDB_COMPRESSION_ZIP:
        compression = openvdb::io::COMPRESS_ZIP | openvdb::io::COMPRESS_ACTIVE_MASK;
        break;
    case SVDAG_VDB_COMPRESSION_BLOSC:
        compression = openvdb::io::COMPRESS_BLOSC | openvdb::io::COMPRESS_ACTIVE_MASK;
        break;
    default: break;
    }
    if (o.progress) o.progress(o.progress_user, "write", 0, 1);
    write_atomically(out_path, grids, compression);
    if (stats) {
        stats->voxel_count = info.voxel_count;
        stats->active_voxel_count = uint64_t(topology->activeVoxelCount());
        stats->depth = info.depth;
        std::memcpy(stats->origin, info.origin, sizeof stats->origin);
        stats->has_attribute = attributes.empty() ? 0 : (attributes[0]->vector ? 1 : 2);
        stats->grid_count = uint32_t(grids.size());
        stats->tile_count = tiles;
    }
}

} // namespace

void reader_to_openvdb(const svdag_reader *reader, const char *out_path,
                       const svdag_vdb_from_svdag_options &options,
                       svdag_vdb_convert_stats *stats) {
    openvdb::initialize();
    if (options.topology == SVDAG_VDB_TOPOLOGY_MASK)
        convert<openvdb::MaskGrid>(reader, out_path, options, stats);
    else
        convert<openvdb::BoolGrid>(reader, out_path, options, stats);
}

} // namespace svdag_vdb
