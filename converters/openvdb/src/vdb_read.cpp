/*
 * vdb_read.cpp - OpenVDB (.vdb) -> svdag: grid listing, grid selection and
 * the voxel traversal for every grid type OpenVDB registers (one of the two
 * translation units that include OpenVDB).
 */
#include <cstring>
#include <sstream>
#include <type_traits>

#include <openvdb/openvdb.h>
#include <openvdb/io/File.h>
#include <openvdb/points/PointCount.h>
#include <openvdb/points/PointDataGrid.h>
#include <openvdb/tree/LeafManager.h>
#include <tbb/parallel_for.h>

#include "vdb_internal.h"

namespace svdag_vdb {

namespace {

void initialize_openvdb() { openvdb::initialize(); } // idempotent, thread-safe

svdag_vdb_grid_class class_of(openvdb::GridClass c) {
    switch (c) {
    case openvdb::GRID_LEVEL_SET: return SVDAG_VDB_CLASS_LEVEL_SET;
    case openvdb::GRID_FOG_VOLUME: return SVDAG_VDB_CLASS_FOG_VOLUME;
    case openvdb::GRID_STAGGERED: return SVDAG_VDB_CLASS_STAGGERED;
    default: return SVDAG_VDB_CLASS_UNKNOWN;
    }
}

bool is_color_type(const openvdb::GridBase &g) {
    return g.isType<openvdb::Vec3SGrid>() || g.isType<openvdb::Vec3DGrid>();
}
bool is_scalar_type(const openvdb::GridBase &g) {
    return g.isType<openvdb::FloatGrid>() || g.isType<openvdb::DoubleGrid>();
}

/* The affine index-to-world matrix, row-major, and the voxel size. false
 * for a non-linear (frustum) map. */
bool transform_of(const openvdb::math::Transform &t, double matrix[16], double voxel_size[3]) {
    const openvdb::Vec3d vs = t.voxelSize();
    for (int a = 0; a < 3; ++a) voxel_size[a] = vs[a];
    if (!t.isLinear()) return false;
    const openvdb::Mat4d m = t.baseMap()->getAffineMap()->getMat4();
    for (int r = 0; r < 4; ++r)
        for (int c = 0; c < 4; ++c) matrix[4 * r + c] = m[r][c];
    return true;
}

/* An open .vdb with its grids listed. OpenVDB reports a damaged header or
 * descriptor table as IoError/other exceptions; the file's magic has been
 * checked before, so any failure here means a damaged file. */
struct OpenFile {
    openvdb::io::File file;
    std::vector<GridEntry> grids;
    std::string path;

    explicit OpenFile(const std::string &p) : file(p), path(p) {
        initialize_openvdb();
        check_vdb_layout(path);
        try {
            file.open(/*delayLoad=*/false);
        } catch (const openvdb::Exception &e) {
            fail(SVDAG_ERR_MALFORMED, path + ": cannot read the OpenVDB header: " + e.what());
        } catch (const std::bad_alloc &) {
            fail(SVDAG_ERR_MALFORMED,
                 path + ": the OpenVDB header asks for an impossible allocation");
        } catch (const std::exception &e) {
            fail(SVDAG_ERR_MALFORMED, path + ": cannot read the OpenVDB header: " + e.what());
        }
        try {
            for (auto it = file.beginName(); it != file.endName(); ++it)
                grids.push_back(describe(it.gridName()));
        } catch (const Failure &) { throw; } catch (const std::exception &e) {
            fail(SVDAG_ERR_MALFORMED, path + ": cannot read the grid descriptors: " + e.what());
        }
    }
    ~OpenFile() {
        try {
            if (file.isOpen()) file.close();
        } catch (...) {}
    }

    GridEntry describe(const std::string &unique) {
        openvdb::GridBase::Ptr g = file.readGridMetadata(unique);
        GridEntry e;
        e.name = g->getName();
        e.unique_name = unique;
        e.type = g->type();
        e.value_type = g->valueType();
        e.grid_class = class_of(g->getGridClass());
        e.can_be_color = is_color_type(*g);
        e.can_be_scalar = is_scalar_type(*g);
        e.transform_is_linear = transform_of(g->transform(), e.transform, e.voxel_size);
        if (g->isType<openvdb::points::PointDataGrid>() ||
            g->type().find("ptidx") != std::string::npos ||
            g->type().find("ptdataidx") != std::string::npos)
            e.grid_class = SVDAG_VDB_CLASS_POINTS;
        try {
            if (g->getMetadata<openvdb::StringMetadata>("svdag_role"))
                e.role = g->metaValue<std::string>("svdag_role");
            if (g->getMetadata<openvdb::Int64Metadata>(openvdb::GridBase::META_FILE_VOXEL_COUNT))
                e.active_voxel_count = static_cast<uint64_t>(
                    g->metaValue<openvdb::Int64>(openvdb::GridBase::META_FILE_VOXEL_COUNT));
            if (g->getMetadata<openvdb::Vec3IMetadata>(openvdb::GridBase::META_FILE_BBOX_MIN) &&
                g->getMetadata<openvdb::Vec3IMetadata>(openvdb::GridBase::META_FILE_BBOX_MAX)) {
                const openvdb::Vec3i lo =
                    g->metaValue<openvdb::Vec3i>(openvdb::GridBase::META_FILE_BBOX_MIN);
                const openvdb::Vec3i hi =
                    g->metaValue<openvdb::Vec3i>(openvdb::GridBase::META_FILE_BBOX_MAX);
                for (int a = 0; a < 3; ++a) {
                    e.bbox_min[a] = lo[a];
                    e.bbox_max[a] = hi[a];
                }
            }
            if (g->getMetadata<openvdb::StringMetadata>(openvdb::GridBase::META_FILE_COMPRESSION))
                e.codec = g->metaValue<std::string>(openvdb::GridBase::META_FILE_COMPRESSION);
        } catch (const openvdb::Exception &) {
            // Optional statistics of another type than usual: leave unknown.
        }
        return e;
    }

    openvdb::GridBase::Ptr read(const GridEntry &e) {
        try {
            openvdb::GridBase::Ptr g = file.readGrid(e.unique_name);
            if (!g) fail(SVDAG_ERR_MALFORMED, path + ": grid '" + e.name + "' could not be read");
            return g;
        } catch (const Failure &) { throw; } catch (const std::bad_alloc &) {
            fail(SVDAG_ERR_MALFORMED, path + ": grid '" + e.name +
                                          "' asks for an impossible allocation (damaged file?)");
        } catch (const std::exception &e2) {
            fail(SVDAG_ERR_MALFORMED,
                 path + ": grid '" + e.name + "' is truncated or damaged: " + e2.what());
        }
    }
};

/* Writes a voxel's attribute bytes. */
using AttributeFn = std::function<void(const openvdb::Coord &, uint8_t *)>;

/* Looks a grid's value up at the geometry grid's voxels: at the same index
 * coordinate when the transforms agree, otherwise at the nearest voxel of
 * the world position of the voxel's center. */
template <typename GridT, typename Encode>
AttributeFn make_sampler(const GridT &grid, const openvdb::math::Transform &geometry,
                         Encode encode) {
    const bool same = grid.transform() == geometry;
    auto accessor = std::make_shared<typename GridT::ConstAccessor>(grid.getConstAccessor());
    const openvdb::math::Transform::ConstPtr own = grid.transformPtr();
    const openvdb::math::Transform::ConstPtr geo = geometry.copy();
    return [accessor, same, own, geo, encode](const openvdb::Coord &c, uint8_t *out) {
        if (same) {
            encode(accessor->getValue(c), out);
        } else {
            const openvdb::Vec3d world = geo->indexToWorld(c);
            encode(accessor->getValue(own->worldToIndexCellCentered(world)), out);
        }
    };
}

AttributeFn color_sampler(const openvdb::GridBase &g, const openvdb::math::Transform &geometry,
                          svdag_vdb_color_format format) {
    auto encode_with = [format](auto v, uint8_t *out) {
        if (format == SVDAG_VDB_COLOR_SRGB8) {
            for (int a = 0; a < 3; ++a) out[a] = linear_to_srgb8(double(v[a]));
        } else {
            const float f[3] = {float(v[0]), float(v[1]), float(v[2])};
            std::memcpy(out, f, sizeof f);
        }
    };
    if (g.isType<openvdb::Vec3SGrid>())
        return make_sampler(static_cast<const openvdb::Vec3SGrid &>(g), geometry, encode_with);
    return make_sampler(static_cast<const openvdb::Vec3DGrid &>(g), geometry, encode_with);
}

AttributeFn scalar_sampler(const openvdb::GridBase &g, const openvdb::math::Transform &geometry) {
    auto encode = [](auto v, uint8_t *out) {
        const float f = float(v);
        std::memcpy(out, &f, sizeof f);
    };
    if (g.isType<openvdb::FloatGrid>())
        return make_sampler(static_cast<const openvdb::FloatGrid &>(g), geometry, encode);
    return make_sampler(static_cast<const openvdb::DoubleGrid &>(g), geometry, encode);
}

struct Traversal {
    VoxelSink &sink;
    svdag_vdb_voxel_mode mode;
    double threshold;
    const AttributeFn &attribute;
    const svdag_vdb_to_svdag_options &options;
    std::vector<uint8_t> scratch = std::vector<uint8_t>(64);

    void emit(const openvdb::Coord &c) {
        if (attribute) {
            attribute(c, scratch.data());
            sink.add(c.x(), c.y(), c.z(), scratch.data());
        } else {
            sink.add(c.x(), c.y(), c.z(), nullptr);
        }
    }

    /* The surface test of one leaf: neighbours inside the leaf come from its
     * value buffer (inactive voxels there hold their own value, as the
     * accessor would return), the others through the accessor. Same result
     * as the generic path, several times faster on narrow bands. */
    template <typename LeafT, typename AccessorT>
    static void surface_leaf(const LeafT &leaf, AccessorT &accessor,
                             std::vector<openvdb::Coord> &out) {
        using ValueT = typename LeafT::ValueType;
        const ValueT *data = leaf.buffer().data();
        const openvdb::Coord origin = leaf.origin();
        for (auto it = leaf.getValueMask().beginOn(); it; ++it) {
            const openvdb::Index n = it.pos();
            if (!(data[n] <= ValueT(0))) continue;
            const int x = int(n >> 6), y = int((n >> 3) & 7), z = int(n & 7);
            const openvdb::Coord c = origin.offsetBy(x, y, z);
            auto outside = [&](int dx, int dy, int dz, bool inside_leaf, openvdb::Index m) {
                return inside_leaf ? data[m] > ValueT(0)
                                   : accessor.getValue(c.offsetBy(dx, dy, dz)) > ValueT(0);
            };
            if (outside(0, 0, 1, z < 7, n + 1) || outside(0, 0, -1, z > 0, n - 1) ||
                outside(0, 1, 0, y < 7, n + 8) || outside(0, -1, 0, y > 0, n - 8) ||
                outside(1, 0, 0, x < 7, n + 64) || outside(-1, 0, 0, x > 0, n - 64))
                out.push_back(c);
        }
    }

    template <typename GridT> void operator()(const GridT &grid) {
        using ValueT = typename GridT::ValueType;
        const auto &tree = grid.constTree();
        const uint64_t leaves = tree.leafCount();
        uint64_t done = 0;
        auto accessor = grid.getConstAccessor();
        auto accept = [&](const openvdb::Coord &c, const ValueT &v) -> bool {
            if constexpr (std::is_floating_point<ValueT>::value) {
                if (mode == SVDAG_VDB_VOXELS_THRESHOLD) return double(v) > threshold;
                if (mode == SVDAG_VDB_VOXELS_SURFACE) {
                    if (!(v <= ValueT(0))) return false;
                    static const int d[6][3] = {{1, 0, 0},  {-1, 0, 0}, {0, 1, 0},
                                                {0, -1, 0}, {0, 0, 1},  {0, 0, -1}};
                    for (const auto &o : d)
                        if (accessor.getValue(c.offsetBy(o[0], o[1], o[2])) > ValueT(0))
                            return true;
                    return false;
                }
            } else {
                (void)c;
                (void)v;
            }
            return true;
        };
        bool leaves_done = false;
        if constexpr (std::is_floating_point<ValueT>::value) {
            if (mode == SVDAG_VDB_VOXELS_SURFACE) {
                // The surface test reads only: leaves in parallel (TBB, as
                // OpenVDB itself), voxels handed to the sink in leaf order,
                // so the output does not depend on the thread count.
                using TreeT = typename GridT::TreeType;
                openvdb::tree::LeafManager<const TreeT> manager(tree);
                std::vector<std::vector<openvdb::Coord>> found(manager.leafCount());
                tbb::parallel_for(manager.leafRange(), [&](const auto &range) {
                    auto local = grid.getConstAccessor();
                    for (auto leaf = range.begin(); leaf; ++leaf)
                        surface_leaf(*leaf, local, found[leaf.pos()]);
                });
                for (auto &cells : found) {
                    for (const openvdb::Coord &c : cells) emit(c);
                    std::vector<openvdb::Coord>().swap(cells);
                    if (options.progress && (++done & 1023) == 0)
                        options.progress(options.progress_user, "voxels", done, leaves);
                }
                leaves_done = true;
            }
        }
        for (auto leaf = tree.cbeginLeaf(); leaf && !leaves_done; ++leaf) {
            for (auto v = leaf->cbeginValueOn(); v; ++v) {
                const openvdb::Coord c = v.getCoord();
                if (accept(c, *v)) emit(c);
            }
            if (options.progress && (++done & 1023) == 0)
                options.progress(options.progress_user, "voxels", done, leaves);
        }
        // Active tiles above the leaf level, expanded to their voxels.
        auto tile = tree.cbeginValueOn();
        tile.setMaxDepth(tile.getLeafDepth() - 1);
        for (; tile; ++tile) {
            const openvdb::CoordBBox box = tile.getBoundingBox();
            const ValueT value = *tile;
            for (auto c = box.begin(); c; ++c)
                if (accept(*c, value)) emit(*c);
        }
        if (options.progress) options.progress(options.progress_user, "voxels", leaves, leaves);
    }
};

const char *voxel_mode_name(svdag_vdb_voxel_mode m) {
    switch (m) {
    case SVDAG_VDB_VOXELS_SURFACE: return "surface";
    case SVDAG_VDB_VOXELS_THRESHOLD: return "threshold";
    default: return "active";
    }
}

} // namespace

void list_openvdb(const std::string &path, std::vector<GridEntry> &out) {
    OpenFile f(path);
    out = f.grids;
}

namespace {

std::string quoted(const GridEntry &e) { return "'" + e.name + "'"; }

/* svdag_vdb_from_svdag_file's grid metadata: origin and depth of the svdag
 * file, the attribute grid's semantic. */
void svdag_placement_of(const openvdb::GridBase &g, Placement &placement) {
    try {
        if (g.getMetadata<openvdb::Vec3IMetadata>("svdag_origin") &&
            g.getMetadata<openvdb::Int32Metadata>("svdag_depth")) {
            const openvdb::Vec3i o = g.metaValue<openvdb::Vec3i>("svdag_origin");
            const int32_t d = g.metaValue<int32_t>("svdag_depth");
            if (d >= 2 && d <= 21) {
                placement.have_svdag_placement = true;
                for (int a = 0; a < 3; ++a) placement.svdag_origin[a] = o[a];
                placement.svdag_depth = uint32_t(d);
            }
        }
    } catch (const openvdb::Exception &) {
        // Metadata of another type: an ordinary placement.
    }
}

std::string string_meta(const openvdb::GridBase &g, const char *key) {
    try {
        if (g.getMetadata<openvdb::StringMetadata>(key)) return g.metaValue<std::string>(key);
    } catch (const openvdb::Exception &) {}
    return std::string();
}

/* Point data grids: the voxels that hold points are the topology; the
 * points' "Cd" (vec3s) can become the voxel's color, averaged in linear
 * light; positions inside the voxel and the other attributes cannot be
 * kept and are reported. */
struct PointColors {
    const openvdb::points::PointDataGrid &grid;
    openvdb::points::PointDataGrid::ConstAccessor accessor;
    size_t cd = openvdb::points::AttributeSet::INVALID_POS;
    svdag_vdb_color_format format;
    explicit PointColors(const openvdb::points::PointDataGrid &g, svdag_vdb_color_format f)
        : grid(g), accessor(g.getConstAccessor()), format(f) {}
    void operator()(const openvdb::Coord &c, uint8_t *out) {
        double sum[3] = {0, 0, 0};
        uint64_t n = 0;
        if (const auto *leaf = accessor.probeConstLeaf(c)) {
            openvdb::points::AttributeHandle<openvdb::Vec3f> handle(leaf->constAttributeArray(cd));
            for (auto it = leaf->beginIndexVoxel(c); it; ++it, ++n) {
                const openvdb::Vec3f v = handle.get(*it);
                for (int a = 0; a < 3; ++a) sum[a] += double(v[a]);
            }
        }
        const double mean[3] = {n ? sum[0] / double(n) : 0, n ? sum[1] / double(n) : 0,
                                n ? sum[2] / double(n) : 0};
        if (format == SVDAG_VDB_COLOR_SRGB8) {
            for (int a = 0; a < 3; ++a) out[a] = linear_to_srgb8(mean[a]);
        } else {
            const float f[3] = {float(mean[0]), float(mean[1]), float(mean[2])};
            std::memcpy(out, f, sizeof f);
        }
    }
};

/* Vec3 values of the geometry grid itself as 3 x f32 (generic vectors). */
AttributeFn vector_sampler(const openvdb::GridBase &g, const openvdb::math::Transform &geometry) {
    auto encode = [](auto v, uint8_t *out) {
        const float f[3] = {float(v[0]), float(v[1]), float(v[2])};
        std::memcpy(out, f, sizeof f);
    };
    if (g.isType<openvdb::Vec3SGrid>())
        return make_sampler(static_cast<const openvdb::Vec3SGrid &>(g), geometry, encode);
    return make_sampler(static_cast<const openvdb::Vec3DGrid &>(g), geometry, encode);
}

/* Value kinds a grid has beyond its active states. */
bool has_values(const openvdb::GridBase &g) {
    return !(g.isType<openvdb::BoolGrid>() || g.isType<openvdb::MaskGrid>() ||
             g.isType<openvdb::points::PointDataGrid>());
}

void set_color_format(svdag_attribute_format &format, svdag_vdb_color_format color_format) {
    format.channel_count = 3;
    if (color_format == SVDAG_VDB_COLOR_SRGB8) {
        format.channel_type = SVDAG_CHANNEL_U8;
        format.semantic = SVDAG_SEMANTIC_COLOR_SRGB;
    } else {
        format.channel_type = SVDAG_CHANNEL_F32;
        format.semantic = SVDAG_SEMANTIC_COLOR_LINEAR;
    }
}

} // namespace

void openvdb_to_svdag(const char *in_path, const char *out_path,
                      const svdag_vdb_to_svdag_options &o, svdag_vdb_convert_stats *stats) {
    const double start = now_seconds();
    OpenFile f(in_path);
    const std::string path = in_path;
    Reporter reporter(o.report, o.report_user, stats);
    const size_t geometry_index =
        chosen(o.grid_name, o.grid_by_index != 0)
            ? select_grid(f.grids, o.grid_name, o.grid_index, o.grid_by_index != 0, "grid", path)
            : default_geometry_grid(f.grids);
    const GridEntry &entry = f.grids[geometry_index];
    std::vector<size_t> used{geometry_index};
    openvdb::GridBase::Ptr grid = f.read(entry);
    const std::string gname = "grid " + quoted(entry);

    Placement placement;
    if (!transform_of(grid->transform(), placement.transform, placement.voxel_size))
        fail(SVDAG_ERR_UNSUPPORTED_FEATURE,
             path + ": " + gname +
                 " has a non-linear (frustum) transform; svdag stores affine transforms only");
    svdag_placement_of(*grid, placement);

    const bool scalar = is_scalar_type(*grid);
    const bool level_set = scalar && grid->getGridClass() == openvdb::GRID_LEVEL_SET;
    const bool points = grid->isType<openvdb::points::PointDataGrid>();
    svdag_vdb_voxel_mode mode = o.voxels;
    if (mode == SVDAG_VDB_VOXELS_AUTO) {
        if (level_set)
            mode = SVDAG_VDB_VOXELS_SURFACE;
        else if (scalar && grid->getGridClass() == openvdb::GRID_FOG_VOLUME)
            mode = SVDAG_VDB_VOXELS_THRESHOLD;
        else
            mode = SVDAG_VDB_VOXELS_ACTIVE;
    }
    if ((mode == SVDAG_VDB_VOXELS_SURFACE || mode == SVDAG_VDB_VOXELS_THRESHOLD) && !scalar)
        fail(SVDAG_ERR_INVALID_ARGUMENT, path + ": " + gname + " is a " + entry.value_type +
                                             " grid; --" + voxel_mode_name(mode) +
                                             " needs a float or double grid");

    // The attribute: a color grid, a scalar grid, the grid's own values, the
    // points' colors, or for a file svdag wrote the attribute grid it names.
    openvdb::GridBase::Ptr attribute_grid;
    std::string attribute_name;
    svdag_attribute_format format{};
    AttributeFn attribute;
    int has_attribute = 0;
    bool own_values_kept = false;
    const bool want = o.attribute != SVDAG_VDB_ATTRIBUTE_NONE;
    const bool color_chosen = chosen(o.color_grid_name, o.color_grid_by_index != 0);
    const bool scalar_chosen = chosen(o.scalar_grid_name, o.scalar_grid_by_index != 0);
    svdag_vdb_color_format color_format = o.color_format;
    // A file svdag wrote names its attribute grid and its semantic.
    size_t svdag_attribute = SIZE_MAX;
    std::string svdag_semantic;
    if (want && !color_chosen && !scalar_chosen && o.attribute == SVDAG_VDB_ATTRIBUTE_AUTO &&
        entry.role == "geometry") {
        const std::string name = string_meta(*grid, "svdag_attribute");
        for (size_t g = 0; g < f.grids.size() && !name.empty(); ++g)
            if (f.grids[g].name == name &&
                (f.grids[g].role == "color" || f.grids[g].role == "scalar")) {
                svdag_attribute = g;
                break;
            }
    }
    if (want && (color_chosen ||
                 (svdag_attribute != SIZE_MAX && f.grids[svdag_attribute].role == "color"))) {
        const size_t c = color_chosen ? select_grid(f.grids, o.color_grid_name, o.color_grid_index,
                                                    o.color_grid_by_index != 0, "color grid", path)
                                      : svdag_attribute;
        const GridEntry &ce = f.grids[c];
        if (!ce.can_be_color)
            fail(SVDAG_ERR_INVALID_ARGUMENT, path + ": color grid " + quoted(ce) + " is a " +
                                                 ce.value_type +
                                                 " grid; colors need a Vec3 grid (vec3s or vec3d)");
        attribute_grid = f.read(ce);
        // Colors svdag stored as linear floats come back as such.
        if (!color_chosen && string_meta(*attribute_grid, "svdag_semantic") == "color-linear")
            color_format = SVDAG_VDB_COLOR_LINEAR_F32;
        attribute_name = ce.name;
        used.push_back(c);
        attribute = color_sampler(*attribute_grid, grid->transform(), color_format);
        set_color_format(format, color_format);
        has_attribute = 1;
    } else if (want &&
               (scalar_chosen || o.attribute == SVDAG_VDB_ATTRIBUTE_SCALAR ||
                (svdag_attribute != SIZE_MAX && f.grids[svdag_attribute].role == "scalar") ||
                (o.attribute == SVDAG_VDB_ATTRIBUTE_AUTO && scalar && !level_set))) {
        if (scalar_chosen || svdag_attribute != SIZE_MAX) {
            const size_t si = scalar_chosen
                                  ? select_grid(f.grids, o.scalar_grid_name, o.scalar_grid_index,
                                                o.scalar_grid_by_index != 0, "scalar grid", path)
                                  : svdag_attribute;
            const GridEntry &se = f.grids[si];
            if (!se.can_be_scalar)
                fail(SVDAG_ERR_INVALID_ARGUMENT,
                     path + ": scalar grid " + quoted(se) + " is a " + se.value_type +
                         " grid; a scalar attribute needs a float or double grid");
            attribute_grid = si == geometry_index ? grid : f.read(se);
            attribute_name = se.name;
            used.push_back(si);
            own_values_kept = si == geometry_index;
        } else {
            if (!scalar)
                fail(SVDAG_ERR_INVALID_ARGUMENT,
                     path + ": " + gname + " is a " + entry.value_type +
                         " grid; its values cannot be a scalar attribute");
            attribute_grid = grid;
            attribute_name = entry.name;
            own_values_kept = true;
        }
        attribute = scalar_sampler(*attribute_grid, grid->transform());
        format.channel_count = 1;
        format.channel_type = SVDAG_CHANNEL_F32;
        format.semantic = SVDAG_SEMANTIC_SCALAR;
        has_attribute = 2;
    } else if (want && o.attribute == SVDAG_VDB_ATTRIBUTE_AUTO && entry.can_be_color) {
        // A Vec3 grid's own vectors: colors when it is named like colors.
        attribute_name = entry.name;
        own_values_kept = true;
        if (is_color_name(entry.name)) {
            attribute = color_sampler(*grid, grid->transform(), color_format);
            set_color_format(format, color_format);
            has_attribute = 1;
        } else {
            attribute = vector_sampler(*grid, grid->transform());
            format = svdag_attribute_format{3, SVDAG_CHANNEL_F32, SVDAG_SEMANTIC_GENERIC};
            has_attribute = 3;
        }
    }
    uint64_t point_count = 0;
    if (points) {
        const auto &pgrid = static_cast<const openvdb::points::PointDataGrid &>(*grid);
        point_count = openvdb::points::pointCount(pgrid.tree());
        std::string kept_attributes, dropped_attributes;
        auto leaf = pgrid.tree().cbeginLeaf();
        size_t cd = openvdb::points::AttributeSet::INVALID_POS;
        if (leaf) {
            const auto &descriptor = leaf->attributeSet().descriptor();
            for (const auto &name_pos : descriptor.map()) {
                if (name_pos.first == "P") continue;
                const bool cd_usable =
                    name_pos.first == "Cd" && descriptor.valueType(name_pos.second) == "vec3s";
                if (cd_usable) cd = name_pos.second;
                std::string &list =
                    cd_usable && want && !has_attribute ? kept_attributes : dropped_attributes;
                list += (list.empty() ? "" : ", ") + name_pos.first;
            }
        }
        if (want && !has_attribute && cd != openvdb::points::AttributeSet::INVALID_POS) {
            auto colors = std::make_shared<PointColors>(pgrid, color_format);
            colors->cd = cd;
            attribute = [colors](const openvdb::Coord &c, uint8_t *out) { (*colors)(c, out); };
            set_color_format(format, color_format);
            attribute_name = entry.name + ".Cd";
            has_attribute = 1;
        }
        std::ostringstream s;
        s << path << ": " << gname << " holds " << point_count
          << " points: the voxels that contain points are converted; the positions inside the "
             "voxels are dropped"
          << (has_attribute == 1 && attribute_name == entry.name + ".Cd"
                  ? " (Cd is kept, averaged per voxel)"
                  : "");
        reporter.dropped(SVDAG_VDB_DROPPED_POINTS, entry.name, s.str());
        if (!dropped_attributes.empty())
            reporter.dropped(SVDAG_VDB_DROPPED_ATTRIBUTE, entry.name,
                             path + ": " + gname + ": the point attributes " + dropped_attributes +
                                 " cannot be stored per voxel and are dropped");
    }
    if (o.counters == SVDAG_COUNTERS_NONE && has_attribute) {
        reporter.dropped(SVDAG_VDB_DROPPED_VALUES, attribute_name,
                         path + ": the attribute from " + quoted(entry) +
                             " is dropped: --counters none stores geometry only");
        attribute = nullptr;
        format = svdag_attribute_format{};
        has_attribute = 0;
        own_values_kept = false;
    }
    if (want && !own_values_kept && has_values(*grid) && !points) {
        std::string what = level_set ? "signed distances" : entry.value_type + " values";
        std::string keep =
            scalar ? "; keep them with " + pick_option(f.grids, geometry_index, "--scalar-grid")
                   : " (svdag attributes hold colors, vectors and float scalars)";
        reporter.dropped(SVDAG_VDB_DROPPED_VALUES, entry.name,
                         path + ": the " + what + " of " + gname +
                             " are not kept, only its voxels" + keep);
    }
    report_unused_grids(reporter, f.grids, used, path);
    const double read_seconds = now_seconds() - start;

    const openvdb::CoordBBox box = grid->evalActiveVoxelBoundingBox();
    if (box.empty()) fail(SVDAG_ERR_NOT_FOUND, path + ": " + gname + " has no active voxels");
    // The voxels the traversal expands, tiles included, against the budget:
    // a damaged or hostile file can declare tiles of 4096^3 voxels.
    const uint64_t active = grid->activeVoxelCount();
    check_voxel_budget(active, attribute_size(format), memory_limit(o.max_memory),
                       path + ": " + gname);
    for (int a = 0; a < 3; ++a) {
        placement.min[a] = box.min()[a];
        placement.max[a] = box.max()[a];
    }
    VoxelSink sink(o, placement, format);
    Traversal traversal{sink, mode, o.threshold, attribute, o};
    if (!grid->apply<openvdb::GridTypes>(traversal))
        fail(SVDAG_ERR_UNSUPPORTED_FEATURE, path + ": " + gname + " has the grid type " +
                                                grid->type() +
                                                ", which this OpenVDB build does not know");

    SourceDescription source;
    source.source_name = base_name(path);
    source.grid_name = entry.name;
    source.grid_class = openvdb::GridBase::gridClassToString(grid->getGridClass());
    source.voxels = voxel_mode_name(mode);
    source.attribute_grid = attribute_name;
    sink.write(out_path, source, stats);
    if (stats) {
        stats->active_voxel_count = active;
        stats->has_attribute = has_attribute;
        stats->read_seconds = read_seconds;
        stats->total_seconds = now_seconds() - start;
    }
}

} // namespace svdag_vdb

extern "C" SVDAG_VDB_API const char *svdag_vdb_openvdb_version(void) {
    return OPENVDB_LIBRARY_VERSION_STRING;
}
