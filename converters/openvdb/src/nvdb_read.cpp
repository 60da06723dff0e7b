/*
 * nvdb_read.cpp - NanoVDB (.nvdb) -> svdag.
 *
 * The file layout (segments of a 16-byte header, 176-byte grid records
 * with names, then the grid buffers, raw or ZIP/BLOSC-compressed) is parsed
 * here rather than with nanovdb/util/IO.h: that reader of NanoVDB 32.4
 * trusts every size in the file (unbounded allocations, unchecked zlib
 * status, a missing return in Segment::read). Every size is checked against
 * the file before it is used, the decoded buffer's node arrays and child
 * offsets are validated, and only then is the grid read through NanoVDB.h.
 * The leaf arrays are walked directly, so no child pointer is followed
 * except by the accessor of the surface test, after validation.
 */
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <memory>
#include <sstream>

#include <blosc.h>
#include <zlib.h>

#include <nanovdb/NanoVDB.h>
#include <nanovdb/util/GridHandle.h>
#include <nanovdb/util/HostBuffer.h>

#include "vdb_internal.h"

namespace svdag_vdb {

namespace {

constexpr uint64_t kMagic = 0x304244566f6e614eULL;      // "NanoVDB0": grids and old files
constexpr uint64_t kMagicFile = 0x324244566f6e614eULL;  // "NanoVDB2": files of NanoVDB 32.6+
constexpr uint32_t kMajor = 32;
constexpr uint64_t kBloscChunk = uint64_t(1) << 30;     // NanoVDB's MAX_SIZE per BLOSC chunk

#pragma pack(push, 1)
struct RawHeader {
    uint64_t magic;
    uint32_t version;
    uint16_t grid_count;
    uint16_t codec;
};
struct RawMeta {
    uint64_t grid_size, file_size, name_key, voxel_count;
    uint32_t grid_type, grid_class;
    double world_bbox[6];
    int32_t index_bbox[6];
    double voxel_size[3];
    uint32_t name_size;
    uint32_t node_count[4];
    uint32_t tile_count[3];
    uint16_t codec;
    uint16_t padding;
    uint32_t version;
};
#pragma pack(pop)
static_assert(sizeof(RawHeader) == 16, "NanoVDB segment header is 16 bytes");
static_assert(sizeof(RawMeta) == 176, "NanoVDB grid record is 176 bytes");

std::string version_text(uint32_t v) {
    std::ostringstream s;
    s << (v >> 21) << '.' << ((v >> 10) & 2047) << '.' << (v & 1023);
    return s.str();
}

const char *codec_name(uint16_t codec) {
    switch (codec) {
    case 0: return "none";
    case 1: return "zip";
    case 2: return "blosc";
    default: return nullptr;
    }
}

struct FileGrid {
    RawMeta meta;
    std::string name;
    uint16_t codec;
    uint64_t data_offset;
};

struct NanoFile {
    std::string path;
    std::ifstream in;
    uint64_t size = 0;
    std::vector<FileGrid> grids;

    explicit NanoFile(const std::string &p) : path(p), in(p, std::ios::binary) {
        if (!in) fail(SVDAG_VDB_ERR_IO, path + ": cannot open: " + std::strerror(errno));
        size = file_size_of(p.c_str());
        uint64_t at = 0;
        while (at < size) {
            RawHeader h;
            read_at(at, &h, sizeof h, "segment header");
            if (h.magic != kMagic && h.magic != kMagicFile)
                fail(at == 0 ? SVDAG_VDB_ERR_NOT_VDB : SVDAG_VDB_ERR_CORRUPT,
                     path + ": no NanoVDB segment magic at byte " + std::to_string(at));
            if ((h.version >> 21) != kMajor)
                fail(SVDAG_VDB_ERR_UNSUPPORTED, path + ": NanoVDB file version " + version_text(h.version) +
                                                    "; this build reads major version " + std::to_string(kMajor));
            if (!codec_name(h.codec))
                fail(SVDAG_VDB_ERR_UNSUPPORTED_CODEC,
                     path + ": NanoVDB codec " + std::to_string(h.codec) +
                         " is not known to this build (it reads none, zip and blosc)");
            if (h.grid_count == 0) fail(SVDAG_VDB_ERR_CORRUPT, path + ": a NanoVDB segment with no grids");
            at += sizeof h;
            const size_t first = grids.size();
            for (uint32_t g = 0; g < h.grid_count; ++g) {
                FileGrid fg;
                read_at(at, &fg.meta, sizeof fg.meta, "grid record");
                at += sizeof fg.meta;
                if (fg.meta.name_size == 0 || fg.meta.name_size > size - at)
                    fail(SVDAG_VDB_ERR_CORRUPT, path + ": a grid name runs past the end of the file (truncated?)");
                std::vector<char> name(fg.meta.name_size);
                read_at(at, name.data(), name.size(), "grid name");
                at += name.size();
                fg.name.assign(name.data(), strnlen(name.data(), name.size()));
                fg.codec = h.codec;
                grids.push_back(fg);
            }
            for (size_t g = first; g < grids.size(); ++g) {
                FileGrid &fg = grids[g];
                if (fg.meta.file_size > size - at)
                    fail(SVDAG_VDB_ERR_CORRUPT, path + ": grid '" + fg.name + "' needs " +
                                                    std::to_string(fg.meta.file_size) + " bytes but the file ends after " +
                                                    std::to_string(size - at) + " (truncated?)");
                check_sizes(fg);
                fg.data_offset = at;
                at += fg.meta.file_size;
            }
        }
        if (grids.empty()) fail(SVDAG_VDB_ERR_CORRUPT, path + ": an empty NanoVDB file");
    }

    void check_sizes(const FileGrid &fg) const {
        const RawMeta &m = fg.meta;
        const uint64_t minimum = sizeof(nanovdb::GridData) + sizeof(nanovdb::TreeData<3>);
        bool ok = m.grid_size >= minimum && m.grid_size % NANOVDB_DATA_ALIGNMENT == 0;
        // Decoded sizes are bounded by what the codec can expand to (zlib:
        // about 1032:1), so a damaged size cannot ask for unbounded memory.
        if (fg.codec == 0) ok = ok && m.grid_size == m.file_size;
        else ok = ok && m.file_size >= 8 && m.grid_size / 1100 <= m.file_size;
        if (!ok)
            fail(SVDAG_VDB_ERR_CORRUPT, path + ": grid '" + fg.name + "' has inconsistent sizes (stored " +
                                            std::to_string(m.file_size) + ", decoded " + std::to_string(m.grid_size) + ")");
    }

    void read_at(uint64_t offset, void *out, size_t n, const char *what) {
        if (offset > size || n > size - offset)
            fail(SVDAG_VDB_ERR_CORRUPT, path + ": the " + std::string(what) + " at byte " + std::to_string(offset) +
                                            " runs past the end of the file (truncated?)");
        in.clear();
        in.seekg(std::streamoff(offset));
        in.read(static_cast<char *>(out), std::streamsize(n));
        if (!in) fail(SVDAG_VDB_ERR_IO, path + ": read error");
    }

    /* The decoded, validated-size buffer of grid g. */
    nanovdb::HostBuffer decode(size_t g) {
        const FileGrid &fg = grids[g];
        nanovdb::HostBuffer buffer = nanovdb::HostBuffer::create(fg.meta.grid_size);
        uint8_t *data = buffer.data();
        const std::string gname = path + ": grid '" + fg.name + "'";
        if (fg.codec == 0) {
            read_at(fg.data_offset, data, fg.meta.grid_size, "grid");
            return buffer;
        }
        uint64_t at = fg.data_offset;
        const uint64_t end = fg.data_offset + fg.meta.file_size;
        uint64_t residual = fg.meta.grid_size;
        std::vector<uint8_t> packed;
        do {
            uint64_t stored = 0;
            if (end - at < 8) fail(SVDAG_VDB_ERR_CORRUPT, gname + ": compressed data cut short");
            read_at(at, &stored, 8, "compressed block size");
            at += 8;
            if (stored > end - at)
                fail(SVDAG_VDB_ERR_CORRUPT, gname + ": a compressed block runs past the grid's data");
            packed.resize(stored);
            read_at(at, packed.data(), stored, "compressed block");
            at += stored;
            if (fg.codec == 1) {
                uLongf produced = uLongf(residual);
                const int status = uncompress(data, &produced, packed.data(), uLong(stored));
                if (status != Z_OK || produced != residual)
                    fail(SVDAG_VDB_ERR_CORRUPT, gname + ": ZIP data does not decode (" + zError(status) + ")");
                residual = 0;
            } else {
                const uint64_t chunk = residual < kBloscChunk ? residual : kBloscChunk;
                size_t nbytes = 0, cbytes = 0, blocksize = 0;
                if (stored < BLOSC_MIN_HEADER_LENGTH)
                    fail(SVDAG_VDB_ERR_CORRUPT, gname + ": BLOSC block too short");
                blosc_cbuffer_sizes(packed.data(), &nbytes, &cbytes, &blocksize);
                if (nbytes != chunk || cbytes > stored)
                    fail(SVDAG_VDB_ERR_CORRUPT, gname + ": BLOSC block sizes disagree with the grid record");
                const int count = blosc_decompress_ctx(packed.data(), data, size_t(chunk), 1);
                if (count < 0 || uint64_t(count) != chunk)
                    fail(SVDAG_VDB_ERR_CORRUPT, gname + ": BLOSC data does not decode");
                data += chunk;
                residual -= chunk;
            }
        } while (residual > 0);
        return buffer;
    }
};

template <typename T> bool in_array(const uint8_t *p, const uint8_t *base, uint64_t count) {
    if (p < base) return false;
    const uint64_t d = uint64_t(p - base);
    return d % sizeof(T) == 0 && d / sizeof(T) < count;
}

/* Checks that the node arrays lie inside the buffer and that every child
 * offset lands on a node of the next level, so NanoVDB's accessors stay
 * inside the buffer. */
template <typename BuildT> void validate_tree(const nanovdb::NanoGrid<BuildT> &grid, uint64_t size,
                                              const std::string &gname) {
    using Root = nanovdb::NanoRoot<BuildT>;
    using Upper = nanovdb::NanoUpper<BuildT>;
    using Lower = nanovdb::NanoLower<BuildT>;
    using Leaf = nanovdb::NanoLeaf<BuildT>;
    auto bad = [&](const char *what) { fail(SVDAG_VDB_ERR_CORRUPT, gname + ": " + what); };
    const uint8_t *begin = reinterpret_cast<const uint8_t *>(&grid);
    const uint8_t *end = begin + size;
    const auto *tree = reinterpret_cast<const nanovdb::TreeData<3> *>(begin + sizeof(nanovdb::GridData));
    const uint8_t *tree_at = reinterpret_cast<const uint8_t *>(tree);
    const uint64_t room = uint64_t(end - tree_at);
    const uint64_t sizes[3] = {sizeof(Leaf), sizeof(Lower), sizeof(Upper)};
    for (int l = 0; l < 3; ++l) {
        const uint64_t off = tree->mNodeOffset[l], count = tree->mNodeCount[l];
        if (count && (off > room || count > (room - off) / sizes[l])) bad("a node array lies outside the grid");
    }
    const uint64_t root_off = tree->mNodeOffset[3];
    if (root_off > room || room - root_off < sizeof(Root)) bad("the root node lies outside the grid");
    const Root &root = *reinterpret_cast<const Root *>(tree_at + root_off);
    const uint32_t table = root.data()->mTableSize;
    if ((room - root_off - sizeof(Root)) / sizeof(typename Root::DataType::Tile) < table)
        bad("the root table runs past the grid");
    const uint8_t *leaves = tree_at + tree->mNodeOffset[0];
    const uint8_t *lowers = tree_at + tree->mNodeOffset[1];
    const uint8_t *uppers = tree_at + tree->mNodeOffset[2];
    for (uint32_t t = 0; t < table; ++t) {
        const auto *tile = root.data()->tile(t);
        if (tile->child && !in_array<Upper>(reinterpret_cast<const uint8_t *>(root.data()) + tile->child, uppers,
                                            tree->mNodeCount[2]))
            bad("a root child offset does not point at an upper node");
    }
    for (uint32_t u = 0; u < tree->mNodeCount[2]; ++u) {
        const auto *node = reinterpret_cast<const Upper *>(uppers) + u;
        for (auto it = node->data()->mChildMask.beginOn(); it; ++it)
            if (!in_array<Lower>(reinterpret_cast<const uint8_t *>(node->data()) + node->data()->mTable[*it].child,
                                 lowers, tree->mNodeCount[1]))
                bad("an upper-node child offset does not point at a lower node");
    }
    for (uint32_t w = 0; w < tree->mNodeCount[1]; ++w) {
        const auto *node = reinterpret_cast<const Lower *>(lowers) + w;
        for (auto it = node->data()->mChildMask.beginOn(); it; ++it)
            if (!in_array<Leaf>(reinterpret_cast<const uint8_t *>(node->data()) + node->data()->mTable[*it].child,
                                leaves, tree->mNodeCount[0]))
                bad("a lower-node child offset does not point at a leaf");
    }
}

/* A grid handle that has passed validation. */
struct CheckedGrid {
    nanovdb::GridHandle<nanovdb::HostBuffer> handle;
    const nanovdb::GridData *data = nullptr;
    nanovdb::GridType type = nanovdb::GridType::Unknown;
};

template <typename BuildT> using NanoLeafOf = nanovdb::NanoLeaf<BuildT>;

/* Calls op.template run<BuildT>(grid) for the grid's build type. */
template <typename Op> void dispatch(const CheckedGrid &g, Op &op, const std::string &gname) {
    using nanovdb::GridType;
    const void *p = g.handle.data();
    switch (g.type) {
    case GridType::Float: op(*static_cast<const nanovdb::NanoGrid<float> *>(p)); break;
    case GridType::Double: op(*static_cast<const nanovdb::NanoGrid<double> *>(p)); break;
    case GridType::Int16: op(*static_cast<const nanovdb::NanoGrid<int16_t> *>(p)); break;
    case GridType::Int32: op(*static_cast<const nanovdb::NanoGrid<int32_t> *>(p)); break;
    case GridType::Int64: op(*static_cast<const nanovdb::NanoGrid<int64_t> *>(p)); break;
    case GridType::Vec3f: op(*static_cast<const nanovdb::NanoGrid<nanovdb::Vec3f> *>(p)); break;
    case GridType::Vec3d: op(*static_cast<const nanovdb::NanoGrid<nanovdb::Vec3d> *>(p)); break;
    case GridType::Mask: op(*static_cast<const nanovdb::NanoGrid<nanovdb::ValueMask> *>(p)); break;
    case GridType::UInt32: op(*static_cast<const nanovdb::NanoGrid<uint32_t> *>(p)); break;
    case GridType::Boolean: op(*static_cast<const nanovdb::NanoGrid<bool> *>(p)); break;
    case GridType::Fp4: op(*static_cast<const nanovdb::NanoGrid<nanovdb::Fp4> *>(p)); break;
    case GridType::Fp8: op(*static_cast<const nanovdb::NanoGrid<nanovdb::Fp8> *>(p)); break;
    case GridType::Fp16: op(*static_cast<const nanovdb::NanoGrid<nanovdb::Fp16> *>(p)); break;
    case GridType::Vec4f: op(*static_cast<const nanovdb::NanoGrid<nanovdb::Vec4f> *>(p)); break;
    case GridType::Vec4d: op(*static_cast<const nanovdb::NanoGrid<nanovdb::Vec4d> *>(p)); break;
    default:
        fail(SVDAG_VDB_ERR_UNSUPPORTED, gname + " has the NanoVDB type " +
                                            nanovdb::toStr(g.type) + ", which this converter does not read");
    }
}

struct Validate {
    uint64_t size;
    const std::string &gname;
    template <typename G> void operator()(const G &grid) {
        using BuildT = typename G::BuildType;
        validate_tree<BuildT>(grid, size, gname);
    }
};

CheckedGrid load(NanoFile &file, size_t g) {
    const FileGrid &fg = file.grids[g];
    const std::string gname = file.path + ": grid '" + fg.name + "'";
    CheckedGrid c;
    c.handle = nanovdb::GridHandle<nanovdb::HostBuffer>(file.decode(g));
    const auto *data = reinterpret_cast<const nanovdb::GridData *>(c.handle.data());
    if (data->mMagic != kMagic && data->mMagic != kMagicFile) fail(SVDAG_VDB_ERR_CORRUPT, gname + ": no grid magic");
    if (data->mVersion.getMajor() != kMajor)
        fail(SVDAG_VDB_ERR_UNSUPPORTED, gname + ": NanoVDB grid version " + version_text(data->mVersion.id()));
    if (data->mGridSize != fg.meta.grid_size || uint32_t(data->mGridType) != fg.meta.grid_type)
        fail(SVDAG_VDB_ERR_CORRUPT, gname + ": the grid buffer disagrees with its file record");
    c.data = data;
    c.type = data->mGridType;
    Validate v{fg.meta.grid_size, gname};
    dispatch(c, v, gname);
    return c;
}

bool is_scalar(nanovdb::GridType t) {
    using nanovdb::GridType;
    return t == GridType::Float || t == GridType::Double || t == GridType::Fp4 || t == GridType::Fp8 ||
           t == GridType::Fp16;
}
bool is_color(nanovdb::GridType t) { return t == nanovdb::GridType::Vec3f || t == nanovdb::GridType::Vec3d; }

svdag_vdb_grid_class class_of(uint32_t c) {
    switch (c) {
    case 0: return SVDAG_VDB_CLASS_UNKNOWN;
    case 1: return SVDAG_VDB_CLASS_LEVEL_SET;
    case 2: return SVDAG_VDB_CLASS_FOG_VOLUME;
    case 3: return SVDAG_VDB_CLASS_STAGGERED;
    default: return SVDAG_VDB_CLASS_OTHER;
    }
}
const char *class_text(uint32_t c) {
    switch (c) {
    case 1: return "level set";
    case 2: return "fog volume";
    case 3: return "staggered";
    default: return "unknown";
    }
}

void matrix_of(const nanovdb::Map &map, double m[16]) {
    // Map stores the transposed 3x3 (column-vector form) and the translation.
    for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) m[4 * r + c] = map.mMatD[3 * c + r];
        m[4 * r + 3] = 0;
    }
    for (int c = 0; c < 3; ++c) m[12 + c] = map.mVecD[c];
    m[15] = 1;
}

bool same_map(const nanovdb::Map &a, const nanovdb::Map &b) {
    return std::memcmp(a.mMatD, b.mMatD, sizeof a.mMatD) == 0 && std::memcmp(a.mVecD, b.mVecD, sizeof a.mVecD) == 0;
}

/* Visits every active voxel (leaf voxels, then active tiles expanded). */
template <typename G, typename F> void for_each_active(const G &grid, F &&visit) {
    using BuildT = typename G::BuildType;
    using Leaf = nanovdb::NanoLeaf<BuildT>;
    using Lower = nanovdb::NanoLower<BuildT>;
    using Upper = nanovdb::NanoUpper<BuildT>;
    const auto &tree = grid.tree();
    const auto *td = reinterpret_cast<const nanovdb::TreeData<3> *>(&tree);
    const uint8_t *tree_at = reinterpret_cast<const uint8_t *>(td);
    const auto *leaves = reinterpret_cast<const Leaf *>(tree_at + td->mNodeOffset[0]);
    for (uint32_t l = 0; l < td->mNodeCount[0]; ++l) {
        const Leaf &leaf = leaves[l];
        const nanovdb::Coord origin = leaf.origin();
        for (auto it = leaf.valueMask().beginOn(); it; ++it)
            visit(origin + Leaf::OffsetToLocalCoord(*it), leaf.getValue(*it));
    }
    auto expand = [&](const nanovdb::Coord &o, uint32_t dim, const auto &value) {
        for (uint32_t x = 0; x < dim; ++x)
            for (uint32_t y = 0; y < dim; ++y)
                for (uint32_t z = 0; z < dim; ++z)
                    visit(o.offsetBy(int32_t(x), int32_t(y), int32_t(z)), value);
    };
    const auto *lowers = reinterpret_cast<const Lower *>(tree_at + td->mNodeOffset[1]);
    for (uint32_t n = 0; n < td->mNodeCount[1]; ++n) {
        const auto *d = lowers[n].data();
        for (auto it = d->mValueMask.beginOn(); it; ++it)
            if (!d->mChildMask.isOn(*it)) expand(lowers[n].offsetToGlobalCoord(*it), Leaf::DIM, lowers[n].getValue(lowers[n].offsetToGlobalCoord(*it)));
    }
    const auto *uppers = reinterpret_cast<const Upper *>(tree_at + td->mNodeOffset[2]);
    for (uint32_t n = 0; n < td->mNodeCount[2]; ++n) {
        const auto *d = uppers[n].data();
        for (auto it = d->mValueMask.beginOn(); it; ++it)
            if (!d->mChildMask.isOn(*it)) expand(uppers[n].offsetToGlobalCoord(*it), Lower::DIM, uppers[n].getValue(uppers[n].offsetToGlobalCoord(*it)));
    }
    const auto &root = tree.root();
    for (uint32_t t = 0; t < root.data()->mTableSize; ++t) {
        const auto *tile = root.data()->tile(t);
        if (tile->isActive()) expand(tile->origin(), Upper::DIM, tile->value);
    }
}

/* Value of a scalar/vector grid at an index coordinate of the geometry. */
template <typename G> struct Lookup {
    const G &grid;
    typename G::AccessorType accessor;
    bool same;
    const nanovdb::Map &geometry;
    Lookup(const G &g, const nanovdb::Map &geo) : grid(g), accessor(g.getAccessor()), same(same_map(g.map(), geo)), geometry(geo) {}
    typename G::ValueType at(const nanovdb::Coord &c) {
        if (same) return accessor.getValue(c);
        const nanovdb::Vec3d w = geometry.applyMap(nanovdb::Vec3d(c[0], c[1], c[2]));
        const nanovdb::Vec3d i = grid.map().applyInverseMap(w);
        return accessor.getValue(nanovdb::Coord(int32_t(std::floor(i[0] + 0.5)), int32_t(std::floor(i[1] + 0.5)),
                                                int32_t(std::floor(i[2] + 0.5))));
    }
};

using AttributeFn = std::function<void(const nanovdb::Coord &, uint8_t *)>;

struct Convert {
    VoxelSink *sink = nullptr;
    svdag_vdb_voxel_mode mode;
    double threshold;
    AttributeFn attribute;
    const svdag_vdb_to_svdag_options &options;
    bool bbox_pass = true;
    int32_t lo[3] = {INT32_MAX, INT32_MAX, INT32_MAX}, hi[3] = {INT32_MIN, INT32_MIN, INT32_MIN};
    uint64_t active = 0;
    uint8_t scratch[64] = {0};

    template <typename G> void operator()(const G &grid) {
        using ValueT = typename G::ValueType;
        auto accessor = grid.getAccessor();
        for_each_active(grid, [&](const nanovdb::Coord &c, const ValueT &v) {
            if constexpr (std::is_floating_point<ValueT>::value) {
                if (mode == SVDAG_VDB_VOXELS_THRESHOLD && !(double(v) > threshold)) return;
                if (mode == SVDAG_VDB_VOXELS_SURFACE) {
                    if (bbox_pass) {
                        // A superset is enough for the placement.
                    } else {
                        if (!(v <= ValueT(0))) return;
                        static const int d[6][3] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
                        bool crossing = false;
                        for (const auto &o : d)
                            if (accessor.getValue(c.offsetBy(o[0], o[1], o[2])) > ValueT(0)) {
                                crossing = true;
                                break;
                            }
                        if (!crossing) return;
                    }
                }
            } else {
                (void)v;
            }
            if (bbox_pass) {
                for (int a = 0; a < 3; ++a) {
                    if (c[a] < lo[a]) lo[a] = c[a];
                    if (c[a] > hi[a]) hi[a] = c[a];
                }
                ++active;
                return;
            }
            if (attribute) {
                attribute(c, scratch);
                sink->add(c[0], c[1], c[2], scratch);
            } else {
                sink->add(c[0], c[1], c[2], nullptr);
            }
        });
    }
};

/* The float lookup of a scalar grid, for any build type with float values. */
struct MakeScalar {
    const nanovdb::Map &geo;
    AttributeFn &out;
    template <typename G> void operator()(const G &sg) {
        if constexpr (std::is_floating_point<typename G::ValueType>::value) {
            auto l = std::make_shared<Lookup<G>>(sg, geo);
            out = [l](const nanovdb::Coord &p, uint8_t *dst) {
                const float f = float(l->at(p));
                std::memcpy(dst, &f, sizeof f);
            };
        }
    }
};

const char *mode_name(svdag_vdb_voxel_mode m) {
    return m == SVDAG_VDB_VOXELS_SURFACE ? "surface" : m == SVDAG_VDB_VOXELS_THRESHOLD ? "threshold" : "active";
}

} // namespace

void list_nanovdb(const std::string &path, std::vector<GridEntry> &out) {
    NanoFile file(path);
    out.clear();
    for (size_t g = 0; g < file.grids.size(); ++g) {
        const FileGrid &fg = file.grids[g];
        GridEntry e;
        e.name = fg.name;
        const auto type = static_cast<nanovdb::GridType>(fg.meta.grid_type);
        e.type = fg.meta.grid_type < uint32_t(nanovdb::GridType::End) ? nanovdb::toStr(type) : "unknown";
        e.value_type = e.type;
        e.codec = codec_name(fg.codec);
        e.grid_class = class_of(fg.meta.grid_class);
        e.can_be_color = is_color(type);
        e.can_be_scalar = is_scalar(type);
        e.active_voxel_count = fg.meta.voxel_count;
        for (int a = 0; a < 3; ++a) {
            e.bbox_min[a] = fg.meta.index_bbox[a];
            e.bbox_max[a] = fg.meta.index_bbox[3 + a];
            e.voxel_size[a] = fg.meta.voxel_size[a];
            // The record holds the voxel size only; the full map is in the
            // (possibly compressed) grid buffer: see svdag_openvdb.h.
            e.transform[5 * a] = fg.meta.voxel_size[a];
        }
        e.file_index = g;
        out.push_back(e);
    }
}

void nanovdb_to_svdag(const char *in_path, const char *out_path, const svdag_vdb_to_svdag_options &o,
                      svdag_vdb_convert_stats *stats) {
    const double start = now_seconds();
    const std::string path = in_path;
    NanoFile file(path);
    std::vector<GridEntry> entries;
    list_nanovdb(path, entries);
    const size_t g = select_grid(entries, o.grid_name, o.grid_index, "grid", path);
    const GridEntry &entry = entries[g];
    const std::string gname = path + ": grid '" + entry.name + "'";
    CheckedGrid grid = load(file, g);
    const bool scalar = is_scalar(grid.type);
    const uint32_t grid_class = uint32_t(grid.data->mGridClass);

    svdag_vdb_voxel_mode mode = o.voxels;
    if (mode == SVDAG_VDB_VOXELS_AUTO)
        mode = scalar && grid_class == 1 ? SVDAG_VDB_VOXELS_SURFACE
               : scalar && grid_class == 2 ? SVDAG_VDB_VOXELS_THRESHOLD
                                           : SVDAG_VDB_VOXELS_ACTIVE;
    if ((mode == SVDAG_VDB_VOXELS_SURFACE || mode == SVDAG_VDB_VOXELS_THRESHOLD) && !scalar)
        fail(SVDAG_VDB_ERR_GRID_TYPE, gname + " is a " + entry.type + " grid; --" + mode_name(mode) +
                                          " needs a float or double grid");

    CheckedGrid attribute_grid;
    std::string attribute_name;
    svdag_attribute_format format{};
    AttributeFn attribute;
    int has_attribute = 0;
    const nanovdb::Map &geometry_map = grid.data->mMap;
    if (o.color_grid_name && *o.color_grid_name && o.attribute != SVDAG_VDB_ATTRIBUTE_NONE) {
        const size_t c = select_grid(entries, o.color_grid_name, o.color_grid_index, "color grid", path);
        if (!entries[c].can_be_color)
            fail(SVDAG_VDB_ERR_GRID_TYPE, path + ": color grid '" + entries[c].name + "' is a " + entries[c].type +
                                              " grid; colors need a Vec3f or Vec3d grid");
        attribute_grid = load(file, c);
        attribute_name = entries[c].name;
        const bool srgb = o.color_format == SVDAG_VDB_COLOR_SRGB8;
        auto encode = [srgb](const auto &v, uint8_t *out) {
            if (srgb) {
                for (int a = 0; a < 3; ++a) out[a] = linear_to_srgb8(double(v[a]));
            } else {
                const float f[3] = {float(v[0]), float(v[1]), float(v[2])};
                std::memcpy(out, f, sizeof f);
            }
        };
        if (attribute_grid.type == nanovdb::GridType::Vec3f) {
            auto l = std::make_shared<Lookup<nanovdb::NanoGrid<nanovdb::Vec3f>>>(
                *reinterpret_cast<const nanovdb::NanoGrid<nanovdb::Vec3f> *>(attribute_grid.handle.data()), geometry_map);
            attribute = [l, encode](const nanovdb::Coord &p, uint8_t *out) { encode(l->at(p), out); };
        } else {
            auto l = std::make_shared<Lookup<nanovdb::NanoGrid<nanovdb::Vec3d>>>(
                *reinterpret_cast<const nanovdb::NanoGrid<nanovdb::Vec3d> *>(attribute_grid.handle.data()), geometry_map);
            attribute = [l, encode](const nanovdb::Coord &p, uint8_t *out) { encode(l->at(p), out); };
        }
        format = {3, srgb ? SVDAG_CHANNEL_U8 : SVDAG_CHANNEL_F32,
                  srgb ? SVDAG_SEMANTIC_COLOR_SRGB : SVDAG_SEMANTIC_COLOR_LINEAR};
        has_attribute = 1;
    } else if (o.attribute == SVDAG_VDB_ATTRIBUTE_SCALAR ||
               (o.attribute == SVDAG_VDB_ATTRIBUTE_AUTO &&
                ((o.scalar_grid_name && *o.scalar_grid_name) || (scalar && grid_class == 2)))) {
        const CheckedGrid *source = &grid;
        attribute_name = entry.name;
        if (o.scalar_grid_name && *o.scalar_grid_name) {
            const size_t s = select_grid(entries, o.scalar_grid_name, o.scalar_grid_index, "scalar grid", path);
            if (!entries[s].can_be_scalar)
                fail(SVDAG_VDB_ERR_GRID_TYPE, path + ": scalar grid '" + entries[s].name + "' is a " + entries[s].type +
                                                  " grid; a scalar attribute needs a float grid");
            attribute_grid = load(file, s);
            source = &attribute_grid;
            attribute_name = entries[s].name;
        } else if (!scalar) {
            fail(SVDAG_VDB_ERR_GRID_TYPE, gname + " is a " + entry.type + " grid; its values cannot be a scalar attribute");
        }
        MakeScalar make{geometry_map, attribute};
        dispatch(*source, make, gname);
        format = {1, SVDAG_CHANNEL_F32, SVDAG_SEMANTIC_SCALAR};
        has_attribute = 2;
    }
    if (o.counters == SVDAG_COUNTERS_NONE) {
        attribute = nullptr;
        format = svdag_attribute_format{};
        has_attribute = 0;
    }
    const double read_seconds = now_seconds() - start;

    Convert convert{nullptr, mode, o.threshold, attribute, o};
    dispatch(grid, convert, gname);
    if (convert.active == 0) fail(SVDAG_VDB_ERR_EMPTY, gname + ": the selection holds no voxels");
    Placement placement;
    for (int a = 0; a < 3; ++a) {
        placement.min[a] = convert.lo[a];
        placement.max[a] = convert.hi[a];
        placement.voxel_size[a] = grid.data->mVoxelSize[a];
    }
    matrix_of(geometry_map, placement.transform);
    VoxelSink sink(o, placement, format);
    convert.sink = &sink;
    convert.bbox_pass = false;
    dispatch(grid, convert, gname);

    SourceDescription source;
    source.source_name = base_name(path);
    source.grid_name = entry.name;
    source.grid_class = class_text(grid_class);
    source.voxels = mode_name(mode);
    source.attribute_grid = attribute_name;
    sink.write(out_path, source, stats);
    if (stats) {
        stats->active_voxel_count = grid.data ? reinterpret_cast<const nanovdb::TreeData<3> *>(
                                                    reinterpret_cast<const uint8_t *>(grid.data) + sizeof(nanovdb::GridData))
                                                    ->mVoxelCount
                                              : 0;
        stats->has_attribute = has_attribute;
        stats->read_seconds = read_seconds;
        stats->total_seconds = now_seconds() - start;
    }
}

} // namespace svdag_vdb
