/*
 * nvdb_read.cpp - NanoVDB (.nvdb) -> svdag: the grid-type table, node
 * validation, traversal and the conversion (the file layer is in
 * nvdb_file.cpp).
 *
 * Grid types are those of NanoVDB 32.3 to 32.9 (GridType 0..26). Debian
 * ships NanoVDB 32.4, whose templates describe most node layouts as they
 * still are; the types added since (OnIndex, IndexMask, OnIndexMask,
 * PointIndex, UInt8) have root and internal nodes laid out like those of
 * 32.4's ValueIndex grids (64-bit values and statistics) and leaves that
 * differ only after the value mask, so they are read through that proxy
 * with their own leaf size:
 *   Index, OnIndex           leaf  96 bytes (bbox, flags, mask, two u64)
 *   IndexMask, OnIndexMask   leaf 160 bytes (the same and a second mask)
 *   PointIndex               leaf 1120 bytes (the same and 512 u16 values)
 * Every leaf begins with its origin (12 bytes), bbox extent and flags (4)
 * and the 512-bit value mask (active states), so topology is read the same
 * way for all. The node arrays and every child offset are validated
 * against the buffer before any node is followed.
 */
#include <cmath>
#include <cstring>
#include <limits>
#include <memory>
#include <sstream>

#include "nvdb_internal.h"

namespace svdag_vdb {

namespace {

/* What a grid type's values can become. */
enum class Values {
    Scalar, /* float-like: a scalar attribute, surface and threshold modes */
    Vector, /* Vec3f, Vec3d                                             */
    Rgba8,  /* packed 8-bit RGBA (R lowest byte): a 4-channel sRGB color */
    Byte,   /* UInt8: one u8 channel                                     */
    None,   /* Mask, Boolean: active states only                         */
    Index,  /* offsets into an external array: topology                  */
    Points, /* PointIndex: point counts per voxel: topology              */
    Other   /* integers, Vec4: topology, values reported as dropped      */
};

struct TypeInfo {
    const char *name; /* NanoVDB's own name (toStr of 32.9)      */
    Values values;
    uint32_t leaf_size;  /* 0: read through the 32.4 template        */
    const char *refusal; /* non-null: not readable, and why          */
};

TypeInfo type_info(uint32_t type) {
    switch (type) {
    case 1: return {"float", Values::Scalar, 0, nullptr};
    case 2: return {"double", Values::Scalar, 0, nullptr};
    case 3: return {"int16", Values::Other, 0, nullptr};
    case 4: return {"int32", Values::Other, 0, nullptr};
    case 5: return {"int64", Values::Other, 0, nullptr};
    case 6: return {"Vec3f", Values::Vector, 0, nullptr};
    case 7: return {"Vec3d", Values::Vector, 0, nullptr};
    case 8: return {"Mask", Values::None, 0, nullptr};
    case 9:
        return {"Half", Values::Other, 0,
                "a Half grid: NanoVDB reserves the type but defines no layout for it"};
    case 10: return {"uint32", Values::Other, 0, nullptr};
    case 11: return {"bool", Values::None, 0, nullptr};
    case 12: return {"RGBA8", Values::Rgba8, 0, nullptr};
    case 13: return {"Float4", Values::Scalar, 0, nullptr};
    case 14: return {"Float8", Values::Scalar, 0, nullptr};
    case 15: return {"Float16", Values::Scalar, 0, nullptr};
    case 16:
        return {"FloatN", Values::Scalar, 0,
                "a FloatN grid (variable bit width per leaf) is not read by this converter; "
                "convert it to "
                "Float with nanovdb_convert first"};
    case 17: return {"Vec4f", Values::Other, 0, nullptr};
    case 18: return {"Vec4d", Values::Other, 0, nullptr};
    case 19: return {"Index", Values::Index, 96, nullptr};
    case 20: return {"OnIndex", Values::Index, 96, nullptr};
    case 21: return {"IndexMask", Values::Index, 160, nullptr};
    case 22: return {"OnIndexMask", Values::Index, 160, nullptr};
    case 23: return {"PointIndex", Values::Points, 1120, nullptr};
    case 24:
        return {"Vec3u8", Values::Other, 0, "Vec3u8 is a NanoVDB blind-data type, not a grid type"};
    case 25:
        return {"Vec3u16", Values::Other, 0,
                "Vec3u16 is a NanoVDB blind-data type, not a grid type"};
    case 26: return {"UInt8", Values::Byte, 0, nullptr};
    case 0: return {"?", Values::Other, 0, "the grid type is Unknown (0)"};
    default:
        return {"unknown", Values::Other, 0, "an unknown grid type (a NanoVDB newer than 32.9?)"};
    }
}

std::string type_name(uint32_t type) {
    const TypeInfo t = type_info(type);
    return std::strcmp(t.name, "unknown") == 0 ? "type " + std::to_string(type) : t.name;
}

bool is_scalar(uint32_t t) {
    return type_info(t).values == Values::Scalar && !type_info(t).refusal;
}
bool is_color(uint32_t t) { return type_info(t).values == Values::Vector; }

svdag_vdb_grid_class class_of(uint32_t c) {
    switch (c) {
    case 0: return SVDAG_VDB_CLASS_UNKNOWN;
    case 1: return SVDAG_VDB_CLASS_LEVEL_SET;
    case 2: return SVDAG_VDB_CLASS_FOG_VOLUME;
    case 3: return SVDAG_VDB_CLASS_STAGGERED;
    case 4:
    case 5: return SVDAG_VDB_CLASS_POINTS;
    case 8:
    case 9: return SVDAG_VDB_CLASS_INDEX;
    default: return SVDAG_VDB_CLASS_OTHER;
    }
}

const char *class_text(uint32_t c) {
    switch (c) {
    case 1: return "level set";
    case 2: return "fog volume";
    case 3: return "staggered";
    case 4: return "point index";
    case 5: return "point data";
    case 6: return "topology";
    case 7: return "voxel volume";
    case 8: return "index";
    case 9: return "tensor";
    case 10: return "voxel BVH";
    default: return "unknown";
    }
}

/* The grid's tree data, right after its GridData. */
const nanovdb::TreeData<3> &tree_of(const nanovdb::GridData *grid) {
    return *reinterpret_cast<const nanovdb::TreeData<3> *>(reinterpret_cast<const uint8_t *>(grid) +
                                                           sizeof(nanovdb::GridData));
}

/* Checks that the node arrays lie inside the buffer and that every child
 * offset lands on a node of the next level, so NanoVDB's accessors stay
 * inside the buffer. BuildT describes the root and internal nodes; leaves
 * are leaf_size bytes apart. */
template <typename BuildT>
void validate_tree(const nanovdb::GridData *grid, uint64_t size, uint64_t leaf_size,
                   const std::string &gname) {
    using Root = nanovdb::NanoRoot<BuildT>;
    using Upper = nanovdb::NanoUpper<BuildT>;
    using Lower = nanovdb::NanoLower<BuildT>;
    auto bad = [&](const char *what) { fail(SVDAG_ERR_MALFORMED, gname + ": " + what); };
    const uint8_t *begin = reinterpret_cast<const uint8_t *>(grid);
    const auto &tree = tree_of(grid);
    const uint8_t *tree_at = reinterpret_cast<const uint8_t *>(&tree);
    const uint64_t room = size - sizeof(nanovdb::GridData);
    const uint64_t sizes[3] = {leaf_size, sizeof(Lower), sizeof(Upper)};
    for (int l = 0; l < 3; ++l) {
        const uint64_t off = tree.mNodeOffset[l], count = tree.mNodeCount[l];
        if (count && (off > room || count > (room - off) / sizes[l]))
            bad("a node array lies outside the grid");
        if (count && off % 32 != 0) bad("a node array is not aligned");
    }
    const uint64_t root_off = tree.mNodeOffset[3];
    if (root_off > room || room - root_off < sizeof(Root) || root_off % 32 != 0)
        bad("the root node lies outside the grid");
    const Root &root = *reinterpret_cast<const Root *>(tree_at + root_off);
    const uint32_t table = root.data()->mTableSize;
    if ((room - root_off - sizeof(Root)) / sizeof(typename Root::DataType::Tile) < table)
        bad("the root table runs past the grid");
    // An empty array's offset is not checked above: it is not used either.
    const uint8_t *leaves = tree.mNodeCount[0] ? tree_at + tree.mNodeOffset[0] : tree_at;
    const uint8_t *lowers = tree.mNodeCount[1] ? tree_at + tree.mNodeOffset[1] : tree_at;
    const uint8_t *uppers = tree.mNodeCount[2] ? tree_at + tree.mNodeOffset[2] : tree_at;
    // Where a child offset from a node lands, in addresses (unsigned,
    // wrapping): a pointer moved by an unchecked offset would be undefined
    // behaviour before any comparison could reject it (found by fuzz_nanovdb).
    auto lands = [](const void *node, int64_t child, const uint8_t *base, uint64_t stride,
                    uint64_t count) {
        const uint64_t d = uint64_t(reinterpret_cast<uintptr_t>(node)) + uint64_t(child) -
                           uint64_t(reinterpret_cast<uintptr_t>(base));
        return d % stride == 0 && d / stride < count;
    };
    (void)begin;
    for (uint32_t t = 0; t < table; ++t) {
        const auto *tile = root.data()->tile(t);
        if (tile->child &&
            !lands(root.data(), tile->child, uppers, sizeof(Upper), tree.mNodeCount[2]))
            bad("a root child offset does not point at an upper node");
    }
    for (uint32_t u = 0; u < tree.mNodeCount[2]; ++u) {
        const auto *node = reinterpret_cast<const Upper *>(uppers) + u;
        for (auto it = node->data()->mChildMask.beginOn(); it; ++it)
            if (!lands(node->data(), node->data()->mTable[*it].child, lowers, sizeof(Lower),
                       tree.mNodeCount[1]))
                bad("an upper-node child offset does not point at a lower node");
    }
    for (uint32_t w = 0; w < tree.mNodeCount[1]; ++w) {
        const auto *node = reinterpret_cast<const Lower *>(lowers) + w;
        for (auto it = node->data()->mChildMask.beginOn(); it; ++it)
            if (!lands(node->data(), node->data()->mTable[*it].child, leaves, leaf_size,
                       tree.mNodeCount[0]))
                bad("a lower-node child offset does not point at a leaf");
    }
}

/* Visits every active voxel: leaf voxels (from the value masks), then the
 * active tiles of the internal nodes and the root, expanded. With values,
 * the leaves are typed (sizeof(Leaf) apart) and visit gets the value; for
 * topology only, leaves are leaf_size apart and visit gets a zero. */
template <typename BuildT, bool kValues, typename F>
void for_each_active(const nanovdb::GridData *grid, uint64_t leaf_size, F &&visit) {
    using Leaf = nanovdb::NanoLeaf<BuildT>;
    using Lower = nanovdb::NanoLower<BuildT>;
    using Upper = nanovdb::NanoUpper<BuildT>;
    using Root = nanovdb::NanoRoot<BuildT>;
    using ValueT = typename Leaf::ValueType;
    const auto &tree = tree_of(grid);
    const uint8_t *tree_at = reinterpret_cast<const uint8_t *>(&tree);
    // Offsets of empty arrays are unchecked (validate_tree): not applied.
    const uint8_t *leaves = tree.mNodeCount[0] ? tree_at + tree.mNodeOffset[0] : tree_at;
    for (uint32_t l = 0; l < tree.mNodeCount[0]; ++l) {
        const uint8_t *at = leaves + uint64_t(l) * (kValues ? sizeof(Leaf) : leaf_size);
        nanovdb::Coord origin;
        std::memcpy(&origin, at, sizeof origin);
        origin &= ~int32_t(Leaf::MASK);
        const auto &mask = *reinterpret_cast<const nanovdb::Mask<3> *>(at + 16);
        for (auto it = mask.beginOn(); it; ++it) {
            if constexpr (kValues)
                visit(origin + Leaf::OffsetToLocalCoord(*it),
                      reinterpret_cast<const Leaf *>(at)->getValue(*it));
            else
                visit(origin + Leaf::OffsetToLocalCoord(*it), ValueT{});
        }
    }
    auto expand = [&](const nanovdb::Coord &o, uint32_t dim, const ValueT &value) {
        for (uint32_t x = 0; x < dim; ++x)
            for (uint32_t y = 0; y < dim; ++y)
                for (uint32_t z = 0; z < dim; ++z)
                    visit(o.offsetBy(int32_t(x), int32_t(y), int32_t(z)), value);
    };
    const auto *lowers = reinterpret_cast<const Lower *>(
        tree.mNodeCount[1] ? tree_at + tree.mNodeOffset[1] : tree_at);
    for (uint32_t n = 0; n < tree.mNodeCount[1]; ++n) {
        const auto *d = lowers[n].data();
        for (auto it = d->mValueMask.beginOn(); it; ++it)
            if (!d->mChildMask.isOn(*it))
                expand(lowers[n].offsetToGlobalCoord(*it), Leaf::DIM,
                       kValues ? ValueT(d->mTable[*it].value) : ValueT{});
    }
    const auto *uppers = reinterpret_cast<const Upper *>(
        tree.mNodeCount[2] ? tree_at + tree.mNodeOffset[2] : tree_at);
    for (uint32_t n = 0; n < tree.mNodeCount[2]; ++n) {
        const auto *d = uppers[n].data();
        for (auto it = d->mValueMask.beginOn(); it; ++it)
            if (!d->mChildMask.isOn(*it))
                expand(uppers[n].offsetToGlobalCoord(*it), Lower::DIM,
                       kValues ? ValueT(d->mTable[*it].value) : ValueT{});
    }
    const Root &root = *reinterpret_cast<const Root *>(tree_at + tree.mNodeOffset[3]);
    for (uint32_t t = 0; t < root.data()->mTableSize; ++t) {
        const auto *tile = root.data()->tile(t);
        if (tile->isActive())
            expand(tile->origin(), Upper::DIM, kValues ? ValueT(tile->value) : ValueT{});
    }
}

/* Calls op.template run<BuildT, kValues>(grid, leaf_size) for the grid's
 * type: the 32.4 template for the types it describes, the ValueIndex proxy
 * for the index and point types. */
template <typename Op> void dispatch(const NanoFile::Grid &g, Op &op, const std::string &gname) {
    const uint32_t type = uint32_t(g.data->mGridType);
    const TypeInfo info = type_info(type);
    if (info.refusal) fail(SVDAG_ERR_UNSUPPORTED_FEATURE, gname + " is " + info.refusal);
    switch (type) {
    case 1: op.template run<float, true>(g, 0); break;
    case 2: op.template run<double, true>(g, 0); break;
    case 3: op.template run<int16_t, true>(g, 0); break;
    case 4: op.template run<int32_t, true>(g, 0); break;
    case 5: op.template run<int64_t, true>(g, 0); break;
    case 6: op.template run<nanovdb::Vec3f, true>(g, 0); break;
    case 7: op.template run<nanovdb::Vec3d, true>(g, 0); break;
    case 8: op.template run<nanovdb::ValueMask, true>(g, 0); break;
    case 10: op.template run<uint32_t, true>(g, 0); break;
    case 11: op.template run<bool, true>(g, 0); break;
    case 12: op.template run<nanovdb::Rgba8, true>(g, 0); break;
    case 13: op.template run<nanovdb::Fp4, true>(g, 0); break;
    case 14: op.template run<nanovdb::Fp8, true>(g, 0); break;
    case 15: op.template run<nanovdb::Fp16, true>(g, 0); break;
    case 17: op.template run<nanovdb::Vec4f, true>(g, 0); break;
    case 18: op.template run<nanovdb::Vec4d, true>(g, 0); break;
    case 26: op.template run<uint8_t, true>(g, 0); break;
    default: op.template run<nanovdb::ValueIndex, false>(g, info.leaf_size); break;
    }
}

struct Validate {
    const std::string &gname;
    template <typename BuildT, bool kValues> void run(const NanoFile::Grid &g, uint64_t leaf_size) {
        validate_tree<BuildT>(g.data, g.size,
                              kValues ? sizeof(nanovdb::NanoLeaf<BuildT>) : leaf_size, gname);
    }
};

void validate(const NanoFile::Grid &g, const std::string &gname) {
    if (uint32_t(g.data->mGridClass) > 64)
        fail(SVDAG_ERR_MALFORMED, gname + ": a damaged grid class");
    Validate v{gname};
    dispatch(g, v, gname);
}

/* The index bounding box of a grid: its root's (validated root offset). */
bool root_bbox(const NanoFile::Grid &g, int32_t lo[3], int32_t hi[3]) {
    const auto &tree = tree_of(g.data);
    const uint64_t room = g.size - sizeof(nanovdb::GridData);
    if (tree.mNodeOffset[3] > room || room - tree.mNodeOffset[3] < 24) return false;
    const uint8_t *root = reinterpret_cast<const uint8_t *>(&tree) + tree.mNodeOffset[3];
    std::memcpy(lo, root, 12);
    std::memcpy(hi, root + 12, 12);
    return true;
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
    return std::memcmp(a.mMatD, b.mMatD, sizeof a.mMatD) == 0 &&
           std::memcmp(a.mVecD, b.mVecD, sizeof a.mVecD) == 0;
}

/* Value of a grid at an index coordinate of the geometry grid: the same
 * coordinate when the maps agree, else the voxel nearest to the world
 * position. */
template <typename G> struct Lookup {
    const G &grid;
    typename G::AccessorType accessor;
    bool same;
    const nanovdb::Map &geometry;
    Lookup(const G &g, const nanovdb::Map &geo)
        : grid(g), accessor(g.getAccessor()), same(same_map(g.map(), geo)), geometry(geo) {}
    typename G::ValueType at(const nanovdb::Coord &c) {
        if (same) return accessor.getValue(c);
        const nanovdb::Vec3d w = geometry.applyMap(nanovdb::Vec3d(c[0], c[1], c[2]));
        const nanovdb::Vec3d i = grid.map().applyInverseMap(w);
        return accessor.getValue(nanovdb::Coord(int32_t(std::floor(i[0] + 0.5)),
                                                int32_t(std::floor(i[1] + 0.5)),
                                                int32_t(std::floor(i[2] + 0.5))));
    }
};

using AttributeFn = std::function<void(const nanovdb::Coord &, uint8_t *)>;

/* Counts (bounding pass) or converts (sink set) the active voxels that the
 * mode keeps. */
struct Convert {
    VoxelSink *sink = nullptr;
    svdag_vdb_voxel_mode mode;
    double threshold;
    AttributeFn attribute;
    bool bbox_pass = true;
    int32_t lo[3] = {INT32_MAX, INT32_MAX, INT32_MAX}, hi[3] = {INT32_MIN, INT32_MIN, INT32_MIN};
    uint64_t active = 0;
    uint8_t scratch[64] = {0};

    template <typename BuildT, bool kValues> void run(const NanoFile::Grid &g, uint64_t leaf_size) {
        using Leaf = nanovdb::NanoLeaf<BuildT>;
        using ValueT = typename Leaf::ValueType;
        const auto &grid = *reinterpret_cast<const nanovdb::NanoGrid<BuildT> *>(g.data);
        auto accessor = grid.getAccessor();
        for_each_active<BuildT, kValues>(
            g.data, leaf_size, [&](const nanovdb::Coord &c, const ValueT &v) {
                if constexpr (std::is_floating_point<ValueT>::value && kValues) {
                    if (mode == SVDAG_VDB_VOXELS_THRESHOLD && !(double(v) > threshold)) return;
                    if (mode == SVDAG_VDB_VOXELS_SURFACE && !bbox_pass) {
                        // A superset is enough for the placement (bounding pass).
                        if (!(v <= ValueT{})) return;
                        static const int d[6][3] = {{1, 0, 0},  {-1, 0, 0}, {0, 1, 0},
                                                    {0, -1, 0}, {0, 0, 1},  {0, 0, -1}};
                        bool crossing = false;
                        for (const auto &o : d)
                            if (accessor.getValue(c.offsetBy(o[0], o[1], o[2])) > ValueT{}) {
                                crossing = true;
                                break;
                            }
                        if (!crossing) return;
                    }
                } else {
                    (void)v;
                    (void)accessor;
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

/* The attribute lookup of a grid's values: scalars as f32, vectors as
 * colors or 3 x f32, RGBA8 as 4 sRGB bytes, UInt8 as one byte. */
struct MakeAttribute {
    const nanovdb::Map &geo;
    Values want;
    svdag_vdb_color_format color_format;
    AttributeFn &out;
    template <typename BuildT, bool kValues> void run(const NanoFile::Grid &g, uint64_t) {
        if constexpr (kValues) {
            using G = nanovdb::NanoGrid<BuildT>;
            using ValueT = typename G::ValueType;
            auto l = std::make_shared<Lookup<G>>(*reinterpret_cast<const G *>(g.data), geo);
            if constexpr (std::is_floating_point<ValueT>::value) {
                out = [l](const nanovdb::Coord &p, uint8_t *dst) {
                    const float f = float(l->at(p));
                    std::memcpy(dst, &f, sizeof f);
                };
            } else if constexpr (std::is_same<ValueT, nanovdb::Vec3f>::value ||
                                 std::is_same<ValueT, nanovdb::Vec3d>::value) {
                const bool srgb = want == Values::Vector && color_format == SVDAG_VDB_COLOR_SRGB8;
                out = [l, srgb](const nanovdb::Coord &p, uint8_t *dst) {
                    const ValueT v = l->at(p);
                    if (srgb) {
                        for (int a = 0; a < 3; ++a) dst[a] = linear_to_srgb8(double(v[a]));
                    } else {
                        const float f[3] = {float(v[0]), float(v[1]), float(v[2])};
                        std::memcpy(dst, f, sizeof f);
                    }
                };
            } else if constexpr (std::is_same<ValueT, nanovdb::Rgba8>::value) {
                out = [l](const nanovdb::Coord &p, uint8_t *dst) {
                    const nanovdb::Rgba8 v = l->at(p);
                    for (int a = 0; a < 4; ++a) dst[a] = v[a];
                };
            } else if constexpr (std::is_same<ValueT, uint8_t>::value) {
                out = [l](const nanovdb::Coord &p, uint8_t *dst) { dst[0] = l->at(p); };
            }
        }
    }
};

const char *mode_name(svdag_vdb_voxel_mode m) {
    return m == SVDAG_VDB_VOXELS_SURFACE     ? "surface"
           : m == SVDAG_VDB_VOXELS_THRESHOLD ? "threshold"
                                             : "active";
}

GridEntry entry_of(const NanoFile &file, const NanoFile::Grid &g, size_t index) {
    GridEntry e;
    const uint32_t type = uint32_t(g.data->mGridType);
    const uint32_t klass = uint32_t(g.data->mGridClass);
    const NanoFile::Record &record = file.records[g.record];
    e.name = g.name;
    e.type = type_name(type);
    e.value_type = e.type;
    e.codec = record.raw          ? "none"
              : record.codec == 1 ? "zip"
              : record.codec == 2 ? "blosc"
                                  : "none";
    e.grid_class = class_of(klass);
    if (type_info(type).values == Values::Index) e.grid_class = SVDAG_VDB_CLASS_INDEX;
    if (type_info(type).values == Values::Points) e.grid_class = SVDAG_VDB_CLASS_POINTS;
    e.can_be_color = is_color(type);
    e.can_be_scalar = is_scalar(type);
    e.active_voxel_count = tree_of(g.data).mVoxelCount;
    if (!root_bbox(g, e.bbox_min, e.bbox_max)) {
        e.bbox_min[0] = 1;
        e.bbox_max[0] = 0;
    }
    for (int a = 0; a < 3; ++a) {
        e.voxel_size[a] = g.data->mVoxelSize[a];
        e.transform[5 * a] = g.data->mVoxelSize[a];
    }
    matrix_of(g.data->mMap, e.transform);
    e.file_index = index;
    return e;
}

} // namespace

void list_nanovdb(const std::string &path, std::vector<GridEntry> &out) {
    NanoFile file(path, default_max_memory());
    const std::vector<NanoFile::Grid> grids = file.grids();
    out.clear();
    for (size_t g = 0; g < grids.size(); ++g) out.push_back(entry_of(file, grids[g], g));
}

void nanovdb_to_svdag(const char *in_path, const char *out_path,
                      const svdag_vdb_to_svdag_options &o, svdag_vdb_convert_stats *stats) {
    const double start = now_seconds();
    const std::string path = in_path;
    const uint64_t limit = memory_limit(o.max_memory);
    NanoFile file(path, limit);
    Reporter reporter(o.report, o.report_user, stats);
    const std::vector<NanoFile::Grid> grids = file.grids();
    std::vector<GridEntry> entries;
    for (size_t g = 0; g < grids.size(); ++g) entries.push_back(entry_of(file, grids[g], g));
    const size_t gi =
        chosen(o.grid_name, o.grid_by_index != 0)
            ? select_grid(entries, o.grid_name, o.grid_index, o.grid_by_index != 0, "grid", path)
            : 0;
    std::vector<size_t> used{gi};
    const GridEntry &entry = entries[gi];
    const NanoFile::Grid &grid = grids[gi];
    const std::string gname =
        path + ": grid " +
        (entry.name.empty() ? "#" + std::to_string(gi) + " (unnamed)" : "'" + entry.name + "'");
    validate(grid, gname);
    const uint32_t type = uint32_t(grid.data->mGridType);
    const TypeInfo info = type_info(type);
    const bool scalar = is_scalar(type);
    const uint32_t grid_class = uint32_t(grid.data->mGridClass);
    const bool level_set = scalar && grid_class == 1;

    svdag_vdb_voxel_mode mode = o.voxels;
    if (mode == SVDAG_VDB_VOXELS_AUTO)
        mode = level_set                   ? SVDAG_VDB_VOXELS_SURFACE
               : scalar && grid_class == 2 ? SVDAG_VDB_VOXELS_THRESHOLD
                                           : SVDAG_VDB_VOXELS_ACTIVE;
    if ((mode == SVDAG_VDB_VOXELS_SURFACE || mode == SVDAG_VDB_VOXELS_THRESHOLD) && !scalar)
        fail(SVDAG_ERR_INVALID_ARGUMENT, gname + " is a " + entry.type + " grid; --" +
                                             mode_name(mode) + " needs a float or double grid");

    std::string attribute_name;
    svdag_attribute_format format{};
    AttributeFn attribute;
    int has_attribute = 0;
    bool own_values_kept = false;
    const nanovdb::Map &geometry_map = grid.data->mMap;
    const bool want = o.attribute != SVDAG_VDB_ATTRIBUTE_NONE;
    const bool color_chosen = chosen(o.color_grid_name, o.color_grid_by_index != 0);
    const bool scalar_chosen = chosen(o.scalar_grid_name, o.scalar_grid_by_index != 0);
    auto attach = [&](size_t source, Values kind) {
        if (source != gi) {
            validate(grids[source], path + ": grid '" + entries[source].name + "'");
            used.push_back(source);
        }
        MakeAttribute make{geometry_map, kind, o.color_format, attribute};
        dispatch(grids[source], make, gname);
        attribute_name = entries[source].name;
        own_values_kept = source == gi;
    };
    if (want && color_chosen) {
        const size_t c = select_grid(entries, o.color_grid_name, o.color_grid_index,
                                     o.color_grid_by_index != 0, "color grid", path);
        if (!entries[c].can_be_color)
            fail(SVDAG_ERR_INVALID_ARGUMENT, path + ": color grid '" + entries[c].name + "' is a " +
                                                 entries[c].type +
                                                 " grid; colors need a Vec3f or Vec3d grid");
        attach(c, Values::Vector);
        const bool srgb = o.color_format == SVDAG_VDB_COLOR_SRGB8;
        format = {3, srgb ? SVDAG_CHANNEL_U8 : SVDAG_CHANNEL_F32,
                  srgb ? SVDAG_SEMANTIC_COLOR_SRGB : SVDAG_SEMANTIC_COLOR_LINEAR};
        has_attribute = 1;
    } else if (want && (scalar_chosen || o.attribute == SVDAG_VDB_ATTRIBUTE_SCALAR ||
                        (o.attribute == SVDAG_VDB_ATTRIBUTE_AUTO && scalar && !level_set))) {
        // Any float grid that is not a level set keeps its values: a fog
        // volume, and one whose class is unknown (smoke-blosc.nvdb).
        size_t source = gi;
        if (scalar_chosen) {
            source = select_grid(entries, o.scalar_grid_name, o.scalar_grid_index,
                                 o.scalar_grid_by_index != 0, "scalar grid", path);
            if (!entries[source].can_be_scalar)
                fail(SVDAG_ERR_INVALID_ARGUMENT,
                     path + ": scalar grid '" + entries[source].name + "' is a " +
                         entries[source].type + " grid; a scalar attribute needs a float grid");
        } else if (!scalar) {
            fail(SVDAG_ERR_INVALID_ARGUMENT,
                 gname + " is a " + entry.type + " grid; its values cannot be a scalar attribute");
        }
        attach(source, Values::Scalar);
        format = {1, SVDAG_CHANNEL_F32, SVDAG_SEMANTIC_SCALAR};
        has_attribute = 2;
    } else if (want && o.attribute == SVDAG_VDB_ATTRIBUTE_AUTO && info.values == Values::Vector) {
        const bool color = is_color_name(entry.name);
        attach(gi, color ? Values::Vector : Values::Other);
        const bool srgb = color && o.color_format == SVDAG_VDB_COLOR_SRGB8;
        format = {3, srgb ? SVDAG_CHANNEL_U8 : SVDAG_CHANNEL_F32,
                  color ? (srgb ? SVDAG_SEMANTIC_COLOR_SRGB : SVDAG_SEMANTIC_COLOR_LINEAR)
                        : SVDAG_SEMANTIC_GENERIC};
        has_attribute = color ? 1 : 3;
    } else if (want && o.attribute == SVDAG_VDB_ATTRIBUTE_AUTO && info.values == Values::Rgba8) {
        attach(gi, Values::Rgba8);
        format = {4, SVDAG_CHANNEL_U8, SVDAG_SEMANTIC_COLOR_SRGB};
        has_attribute = 1;
    } else if (want && o.attribute == SVDAG_VDB_ATTRIBUTE_AUTO && info.values == Values::Byte) {
        attach(gi, Values::Byte);
        format = {1, SVDAG_CHANNEL_U8, SVDAG_SEMANTIC_GENERIC};
        has_attribute = 3;
    }
    if (o.counters == SVDAG_COUNTERS_NONE && has_attribute) {
        reporter.dropped(SVDAG_VDB_DROPPED_VALUES, attribute_name,
                         gname +
                             ": the attribute is dropped: --counters none stores geometry only");
        attribute = nullptr;
        format = svdag_attribute_format{};
        has_attribute = 0;
        own_values_kept = false;
    }
    if (want && !own_values_kept && info.values != Values::None) {
        std::string what;
        switch (info.values) {
        case Values::Index:
            what = "values (offsets into an external array of an index grid)";
            break;
        case Values::Points: what = "point offsets and counts"; break;
        default: what = level_set ? "signed distances" : entry.type + " values";
        }
        const std::string keep = pick_option(entries, gi, "--scalar-grid");
        reporter.dropped(info.values == Values::Points ? SVDAG_VDB_DROPPED_POINTS
                                                       : SVDAG_VDB_DROPPED_VALUES,
                         entry.name,
                         gname + ": the " + what + " are not kept, only the active voxels" +
                             (scalar ? "; keep them with " + keep : std::string()));
    }
    report_unused_grids(reporter, entries, used, path);
    const double read_seconds = now_seconds() - start;

    // The voxels to expand (tiles included) against the budget, from the
    // tree's own count, before they are visited: a tile of 4096^3 is one
    // root entry.
    check_voxel_budget(tree_of(grid.data).mVoxelCount, attribute_size(format), limit, gname);
    Convert convert{nullptr, mode, o.threshold, attribute};
    dispatch(grid, convert, gname);
    if (convert.active == 0) fail(SVDAG_ERR_NOT_FOUND, gname + ": the selection holds no voxels");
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
        stats->active_voxel_count = tree_of(grid.data).mVoxelCount;
        stats->has_attribute = has_attribute;
        stats->read_seconds = read_seconds;
        stats->total_seconds = now_seconds() - start;
    }
}

} // namespace svdag_vdb
