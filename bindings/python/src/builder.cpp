// svdag._svdag.Builder: voxels in, a .svdag file out.
//
// A libsvdag builder is not thread-safe, and its long calls (add_voxels,
// finish, write) run without the GIL, so each Builder serialises them with
// a mutex of its own: two Python threads using one builder wait for each
// other instead of corrupting it.
#include "bindings.h"
#include "errors.h"

#include <nanobind/ndarray.h>
#include <nanobind/stl/optional.h>
#include <nanobind/stl/string.h>

#include <cstring>
#include <mutex>

namespace nb = nanobind;
using namespace nb::literals;

namespace svdag_py {

namespace {

using coords_array = nb::ndarray<const uint32_t, nb::shape<-1, 3>, nb::c_contig, nb::device::cpu>;
using bytes_array = nb::ndarray<const uint8_t, nb::c_contig, nb::device::cpu>;

class Builder {
  public:
    Builder(uint32_t depth, uint32_t counters, bool lod, uint32_t channel_count,
            uint32_t channel_type, uint32_t semantic, uint32_t threads, uint32_t color_codec,
            uint32_t color_metric, double color_max_error, double color_target_bits,
            uint32_t color_bits_per_weight, uint64_t color_chunk_elements,
            int color_chunk_zstd_level) {
        svdag_builder_options o{};
        o.struct_size = sizeof o;
        o.depth = depth;
        o.counters = (svdag_counter_mode)counters;
        o.attribute_mode = lod ? SVDAG_ATTRIBUTES_LOD : SVDAG_ATTRIBUTES_LEAF;
        o.attribute.channel_count = channel_count;
        o.attribute.channel_type = (svdag_channel_type)channel_type;
        o.attribute.semantic = (svdag_semantic)semantic;
        o.thread_count = threads;
        svdag_color_encode_options color{};
        color.struct_size = sizeof color;
        color.codec = (svdag_color_codec)color_codec;
        color.metric = (svdag_color_metric)color_metric;
        color.max_error = color_max_error;
        color.target_bits_per_element = color_target_bits;
        color.bits_per_weight = color_bits_per_weight;
        color.chunk_elements = color_chunk_elements;
        color.chunk_zstd_level = color_chunk_zstd_level;
        o.color = &color;
        element_size_ = channel_count * (channel_type == SVDAG_CHANNEL_U8    ? 1u
                                         : channel_type == SVDAG_CHANNEL_U16 ? 2u
                                                                             : 4u);
        check(svdag_builder_create(&o, &builder_));
    }
    Builder(const Builder &) = delete;
    Builder &operator=(const Builder &) = delete;
    ~Builder() { svdag_builder_destroy(builder_); }

    uint32_t add_part(uint32_t part_depth) {
        std::lock_guard<std::mutex> lock(mutex_);
        uint32_t part = 0;
        check(svdag_builder_add_part(builder_, part_depth, &part));
        return part;
    }

    // attributes: count * element size bytes (any shape), or None.
    void add_voxels(uint32_t part, coords_array coords, std::optional<bytes_array> attributes) {
        size_t count = coords.shape(0);
        const void *attr = nullptr;
        if (attributes) {
            if (attributes->size() != count * element_size_)
                fail(SVDAG_ERR_INVALID_ARGUMENT,
                     "attributes hold " + std::to_string(attributes->size()) + " bytes for " +
                         std::to_string(count) + " voxels of " + std::to_string(element_size_) +
                         " bytes");
            attr = attributes->data();
        } else if (element_size_) {
            fail(SVDAG_ERR_INVALID_ARGUMENT, "this builder needs attributes for every voxel");
        }
        svdag_result r;
        {
            nb::gil_scoped_release release;
            std::lock_guard<std::mutex> lock(mutex_);
            r = svdag_builder_add_voxels(builder_, part, coords.data(), attr, count);
        }
        check(r);
    }

    void reserve(uint32_t part, size_t count) {
        std::lock_guard<std::mutex> lock(mutex_);
        check(svdag_builder_reserve(builder_, part, count));
    }

    void set_metadata(const std::string &key, const std::string &value) {
        if (key.find('\0') != std::string::npos || value.find('\0') != std::string::npos)
            fail(SVDAG_ERR_INVALID_ARGUMENT, "metadata keys and values cannot hold NUL");
        std::lock_guard<std::mutex> lock(mutex_);
        check(svdag_builder_set_metadata(builder_, key.c_str(), value.c_str()));
    }

    void set_origin(int32_t x, int32_t y, int32_t z) {
        std::lock_guard<std::mutex> lock(mutex_);
        check(svdag_builder_set_origin(builder_, x, y, z));
    }

    void finish() {
        svdag_result r;
        {
            nb::gil_scoped_release release;
            std::lock_guard<std::mutex> lock(mutex_);
            r = svdag_builder_build(builder_);
        }
        check(r);
    }

    nb::dict stats() {
        svdag_build_stats s{};
        s.struct_size = sizeof s;
        {
            std::lock_guard<std::mutex> lock(mutex_);
            check(svdag_builder_stats(builder_, &s));
        }
        nb::dict d;
        d["voxel_count"] = s.voxel_count;
        d["input_count"] = s.input_count;
        d["attribute_count"] = s.attribute_count;
        d["depth"] = s.depth;
        d["level_count"] = s.level_count;
        nb::list nodes;
        {
            std::lock_guard<std::mutex> lock(mutex_);
            for (uint32_t l = 0; l < s.level_count; l++) {
                svdag_level_info level{};
                level.struct_size = sizeof level;
                check(svdag_builder_level(builder_, l, &level));
                nodes.append(level.node_count);
            }
        }
        d["nodes_per_level"] = nodes;
        d["dag_bytes"] = s.dag_bytes;
        d["counter_overflow_count"] = s.counter_overflow_count;
        d["tree_nodes"] = s.tree_nodes;
        return d;
    }

    void write_file(const std::string &path, uint32_t codec, int zstd_level, bool transport) {
        svdag_write_options w{};
        w.struct_size = sizeof w;
        w.codec = (svdag_codec)codec;
        w.zstd_level = zstd_level;
        w.geometry = transport ? SVDAG_GEOMETRY_TRANSPORT : SVDAG_GEOMETRY_DAG;
        svdag_error e;
        svdag_result r;
        {
            nb::gil_scoped_release release;
            std::lock_guard<std::mutex> lock(mutex_);
            r = svdag_builder_write_file(builder_, &w, path.c_str(), &e);
        }
        check(r, &e);
    }

    nb::bytes write_bytes(uint32_t codec, int zstd_level, bool transport) {
        svdag_write_options w{};
        w.struct_size = sizeof w;
        w.codec = (svdag_codec)codec;
        w.zstd_level = zstd_level;
        w.geometry = transport ? SVDAG_GEOMETRY_TRANSPORT : SVDAG_GEOMETRY_DAG;
        void *data = nullptr;
        size_t size = 0;
        svdag_error e;
        svdag_result r;
        {
            nb::gil_scoped_release release;
            std::lock_guard<std::mutex> lock(mutex_);
            r = svdag_builder_write_memory(builder_, &w, &data, &size, &e);
        }
        check(r, &e);
        // One copy into the bytes object; the library's buffer is freed at
        // once (its allocator is the default one).
        nb::bytes out(static_cast<const char *>(data), size);
        svdag_buffer_free(nullptr, data, size);
        return out;
    }

  private:
    svdag_builder *builder_ = nullptr;
    uint32_t element_size_ = 0;
    std::mutex mutex_;
};

} // namespace

void bind_builder(nb::module_ &m) {
    nb::class_<Builder>(m, "Builder", "A libsvdag builder (low level; use svdag.Builder).")
        .def(nb::init<uint32_t, uint32_t, bool, uint32_t, uint32_t, uint32_t, uint32_t, uint32_t,
                      uint32_t, double, double, uint32_t, uint64_t, int>(),
             "depth"_a, "counters"_a, "lod"_a, "channel_count"_a, "channel_type"_a, "semantic"_a,
             "threads"_a, "color_codec"_a = 0, "color_metric"_a = 0, "color_max_error"_a = 0.0,
             "color_target_bits"_a = 0.0, "color_bits_per_weight"_a = 0,
             "color_chunk_elements"_a = 0, "color_chunk_zstd_level"_a = 0)
        .def("add_part", &Builder::add_part, "part_depth"_a, "Adds a part; returns its index.")
        .def("add_voxels", &Builder::add_voxels, "part"_a, "coords"_a, "attributes"_a = nb::none(),
             "Adds voxels (N x 3 uint32, C order) with their packed attributes (GIL released).")
        .def("reserve", &Builder::reserve, "part"_a, "count"_a)
        .def("set_metadata", &Builder::set_metadata, "key"_a, "value"_a)
        .def("set_origin", &Builder::set_origin, "x"_a, "y"_a, "z"_a)
        .def("finish", &Builder::finish, "Sorts and builds the DAG (GIL released).")
        .def("stats", &Builder::stats, "Build statistics (after finish).")
        .def("write_file", &Builder::write_file, "path"_a, "codec"_a = 0, "zstd_level"_a = 0,
             "transport"_a = false, "Writes the file atomically (GIL released).")
        .def("write_bytes", &Builder::write_bytes, "codec"_a = 0, "zstd_level"_a = 0,
             "transport"_a = false, "The file as bytes (GIL released while encoding).");
}

} // namespace svdag_py
