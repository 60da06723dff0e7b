// OpenVDB / NanoVDB conversion through the converter library's C API
// (converters/openvdb/include/svdag_openvdb.h), file to file. Built only
// when the repository has the converter; otherwise the functions report
// that they are unavailable, and svdag.openvdb_available() says False.
#include "bindings.h"
#include "errors.h"

#include <nanobind/stl/optional.h>
#include <nanobind/stl/string.h>

#include <cstring>
#include <string>

#ifdef SVDAG_PYTHON_HAVE_OPENVDB
#include <svdag_openvdb.h>
#endif

namespace nb = nanobind;
using namespace nb::literals;

namespace svdag_py {

namespace {

#ifdef SVDAG_PYTHON_HAVE_OPENVDB

nb::dict stats_dict(const svdag_vdb_convert_stats &s) {
    nb::dict d;
    d["voxel_count"] = s.voxel_count;
    d["active_voxel_count"] = s.active_voxel_count;
    d["depth"] = s.depth;
    d["origin"] = nb::make_tuple(s.origin[0], s.origin[1], s.origin[2]);
    d["attribute"] = s.has_attribute == 1   ? "color"
                     : s.has_attribute == 2 ? "scalar"
                     : s.has_attribute == 3 ? "vectors"
                                            : "none";
    d["grid_count"] = s.grid_count;
    d["dropped_count"] = s.dropped_count;
    d["tile_count"] = s.tile_count;
    d["read_seconds"] = s.read_seconds;
    d["total_seconds"] = s.total_seconds;
    return d;
}

const char *class_name(svdag_vdb_grid_class c) {
    switch (c) {
    case SVDAG_VDB_CLASS_LEVEL_SET: return "level set";
    case SVDAG_VDB_CLASS_FOG_VOLUME: return "fog volume";
    case SVDAG_VDB_CLASS_STAGGERED: return "staggered";
    case SVDAG_VDB_CLASS_OTHER: return "other";
    case SVDAG_VDB_CLASS_POINTS: return "points";
    case SVDAG_VDB_CLASS_INDEX: return "index";
    default: break;
    }
    return "unknown";
}

nb::list list_grids(const std::string &path) {
    svdag_vdb_grid_list *list = nullptr;
    svdag_error e;
    std::memset(&e, 0, sizeof e);
    svdag_result r;
    {
        nb::gil_scoped_release release;
        r = svdag_vdb_list_grids(path.c_str(), &list, &e);
    }
    check(r, &e);
    nb::list out;
    size_t n = svdag_vdb_grid_list_count(list);
    try {
        for (size_t k = 0; k < n; k++) {
            const svdag_vdb_grid_info *g = svdag_vdb_grid_list_get(list, k);
            nb::dict d;
            d["index"] = g->index;
            d["index_in_name"] = g->index_in_name;
            d["name"] = g->name;
            d["type"] = g->type;
            d["value_type"] = g->value_type;
            d["grid_class"] = class_name(g->grid_class);
            d["can_be_color"] = g->can_be_color != 0;
            d["can_be_scalar"] = g->can_be_scalar != 0;
            d["active_voxel_count"] = nb::none();
            if (g->active_voxel_count != UINT64_MAX)
                d["active_voxel_count"] = g->active_voxel_count;
            d["bbox_min"] = nb::make_tuple(g->bbox_min[0], g->bbox_min[1], g->bbox_min[2]);
            d["bbox_max"] = nb::make_tuple(g->bbox_max[0], g->bbox_max[1], g->bbox_max[2]);
            d["transform_is_linear"] = g->transform_is_linear != 0;
            d["voxel_size"] = nb::make_tuple(g->voxel_size[0], g->voxel_size[1], g->voxel_size[2]);
            nb::list m;
            for (int i = 0; i < 4; i++)
                m.append(nb::make_tuple(g->transform[4 * i], g->transform[4 * i + 1],
                                        g->transform[4 * i + 2], g->transform[4 * i + 3]));
            d["transform"] = m;
            d["codec"] = g->codec ? g->codec : "";
            d["point_count"] = g->point_count;
            out.append(d);
        }
    } catch (...) {
        svdag_vdb_grid_list_destroy(list);
        throw;
    }
    svdag_vdb_grid_list_destroy(list);
    return out;
}

const char *c_str_or_null(const std::optional<std::string> &s) { return s ? s->c_str() : nullptr; }

nb::dict vdb_to_svdag(const std::string &in_path, const std::string &out_path,
                      std::optional<std::string> grid_name, uint32_t grid_index, int voxels,
                      double threshold, int attribute, std::optional<std::string> color_grid_name,
                      uint32_t color_grid_index, int color_format,
                      std::optional<std::string> scalar_grid_name, uint32_t scalar_grid_index,
                      uint32_t depth, uint32_t counters, bool lod, uint32_t codec, int zstd_level,
                      uint32_t threads) {
    svdag_vdb_to_svdag_options o;
    svdag_vdb_to_svdag_options_init(&o);
    o.grid_name = c_str_or_null(grid_name);
    o.grid_index = grid_index;
    o.voxels = (svdag_vdb_voxel_mode)voxels;
    o.threshold = threshold;
    o.attribute = (svdag_vdb_attribute)attribute;
    o.color_grid_name = c_str_or_null(color_grid_name);
    o.color_grid_index = color_grid_index;
    o.color_format = (svdag_vdb_color_format)color_format;
    o.scalar_grid_name = c_str_or_null(scalar_grid_name);
    o.scalar_grid_index = scalar_grid_index;
    o.depth = depth;
    o.counters = (svdag_counter_mode)counters;
    o.attribute_mode = lod ? SVDAG_ATTRIBUTES_LOD : SVDAG_ATTRIBUTES_LEAF;
    svdag_write_options write;
    std::memset(&write, 0, sizeof write);
    write.struct_size = sizeof write;
    write.codec = (svdag_codec)codec;
    write.zstd_level = zstd_level;
    o.write = &write;
    o.thread_count = threads;
    svdag_vdb_convert_stats s;
    std::memset(&s, 0, sizeof s);
    svdag_error e;
    std::memset(&e, 0, sizeof e);
    svdag_result r;
    {
        nb::gil_scoped_release release;
        r = svdag_vdb_to_svdag(in_path.c_str(), out_path.c_str(), &o, &s, &e);
    }
    check(r, &e);
    return stats_dict(s);
}

nb::dict svdag_to_vdb(const std::string &in_path, const std::string &out_path,
                      std::optional<std::string> grid_name, int topology, bool no_attributes,
                      uint32_t lod_levels, int compression) {
    svdag_vdb_from_svdag_options o;
    svdag_vdb_from_svdag_options_init(&o);
    o.grid_name = c_str_or_null(grid_name);
    o.topology = (svdag_vdb_topology_grid)topology;
    o.no_attributes = no_attributes ? 1 : 0;
    o.lod_levels = lod_levels;
    o.compression = (svdag_vdb_compression)compression;
    svdag_vdb_convert_stats s;
    std::memset(&s, 0, sizeof s);
    svdag_error e;
    std::memset(&e, 0, sizeof e);
    svdag_result r;
    {
        nb::gil_scoped_release release;
        r = svdag_vdb_from_svdag_file(in_path.c_str(), out_path.c_str(), &o, &s, &e);
    }
    check(r, &e);
    return stats_dict(s);
}

#else // no converter in this build

[[noreturn]] void unavailable() {
    fail(SVDAG_ERR_UNSUPPORTED_FEATURE,
         "this svdag package was built without the OpenVDB converter");
}

#endif

} // namespace

void bind_convert(nb::module_ &m) {
#ifdef SVDAG_PYTHON_HAVE_OPENVDB
    m.def("openvdb_available", [] { return true; });
    m.def("openvdb_version", [] { return std::string(svdag_vdb_openvdb_version()); });
    m.def(
        "nanovdb_codec_supported",
        [](const std::string &name) {
            return svdag_vdb_nanovdb_codec_supported(name.c_str()) != 0;
        },
        "name"_a);
    m.def("list_grids", &list_grids, "path"_a,
          "The grids of a .vdb/.nvdb file (descriptors only; GIL released while reading).");
    m.def("vdb_to_svdag", &vdb_to_svdag, "in_path"_a, "out_path"_a, "grid_name"_a.none(),
          "grid_index"_a, "voxels"_a, "threshold"_a, "attribute"_a, "color_grid_name"_a.none(),
          "color_grid_index"_a, "color_format"_a, "scalar_grid_name"_a.none(),
          "scalar_grid_index"_a, "depth"_a, "counters"_a, "lod"_a, "codec"_a, "zstd_level"_a,
          "threads"_a, "Converts a .vdb/.nvdb grid to a .svdag file (GIL released).");
    m.def("svdag_to_vdb", &svdag_to_vdb, "in_path"_a, "out_path"_a, "grid_name"_a.none(),
          "topology"_a, "no_attributes"_a, "lod_levels"_a, "compression"_a,
          "Converts a .svdag file to a .vdb file (GIL released).");
#else
    m.def("openvdb_available", [] { return false; });
    m.def("openvdb_version", [] { return std::string(); });
    m.def(
        "nanovdb_codec_supported", [](const std::string &) { return false; }, "name"_a);
    m.def(
        "list_grids", [](const std::string &) -> nb::list { unavailable(); }, "path"_a);
    m.def("vdb_to_svdag", [](nb::args, nb::kwargs) -> nb::dict { unavailable(); });
    m.def("svdag_to_vdb", [](nb::args, nb::kwargs) -> nb::dict { unavailable(); });
#endif
}

} // namespace svdag_py
