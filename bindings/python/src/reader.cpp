// svdag._svdag.Reader: an open .svdag file and its queries.
//
// The C reader lives in a shared ReaderHandle. The Python Reader holds one
// reference, every zero-copy array handed out holds another (through its
// capsule owner), so close() only drops the Reader's reference: the C
// reader, its mapping and the buffer it reads from stay alive until the last
// view is gone. Batch queries take their own reference before releasing the
// GIL and drop it after taking the GIL back, so a close() from another
// thread cannot free the reader under them (nor release a Python buffer
// without the GIL).
#include "bindings.h"
#include "errors.h"

#include <nanobind/ndarray.h>
#include <nanobind/stl/optional.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <memory>
#include <mutex>
#include <shared_mutex>
#include <vector>

namespace nb = nanobind;
using namespace nb::literals;

namespace svdag_py {

namespace {

struct ReaderHandle {
    svdag_reader *reader = nullptr;
    Py_buffer buffer{}; // the bytes of open_buffer, pinned
    bool have_buffer = false;
    bool streaming = false; // open_prefix: fed by append
    // svdag_reader_append needs the reader to itself: queries running
    // without the GIL hold this shared, append (with the GIL) exclusively.
    // Everything else runs with the GIL, so append excludes it already.
    std::shared_mutex mutex;

    ReaderHandle() = default;
    ReaderHandle(const ReaderHandle &) = delete;
    ReaderHandle &operator=(const ReaderHandle &) = delete;
    // Destroyed with the GIL held (Reader dealloc, capsule destructor or a
    // query's reference, dropped after the GIL is back).
    ~ReaderHandle() {
        svdag_reader_close(reader);
        if (have_buffer) PyBuffer_Release(&buffer);
    }
};

using handle_ptr = std::shared_ptr<ReaderHandle>;

struct read_limits {
    uint64_t max_file_size, max_decoded_section, max_total_memory;
    uint32_t max_depth, max_sections, max_parts, max_metadata_entries, max_expansion;
};

svdag_read_options make_read_options(bool skip_checksums, bool decode_optional_at_open,
                                     const read_limits &l) {
    svdag_read_options o{};
    o.struct_size = sizeof o;
    o.skip_checksums = skip_checksums ? 1 : 0;
    o.decode_optional_at_open = decode_optional_at_open ? 1 : 0;
    o.max_expansion = l.max_expansion;
    o.max_file_size = l.max_file_size;
    o.max_decoded_section = l.max_decoded_section;
    o.max_total_memory = l.max_total_memory;
    o.max_depth = l.max_depth;
    o.max_sections = l.max_sections;
    o.max_parts = l.max_parts;
    o.max_metadata_entries = l.max_metadata_entries;
    return o;
}

nb::dlpack::dtype channel_dtype(svdag_channel_type t) {
    switch (t) {
    case SVDAG_CHANNEL_U8: return nb::dtype<uint8_t>();
    case SVDAG_CHANNEL_U16: return nb::dtype<uint16_t>();
    case SVDAG_CHANNEL_F32: return nb::dtype<float>();
    default: return nb::dtype<uint8_t>();
    }
}

const char *channel_type_name(svdag_channel_type t) {
    switch (t) {
    case SVDAG_CHANNEL_U8: return "uint8";
    case SVDAG_CHANNEL_U16: return "uint16";
    case SVDAG_CHANNEL_F32: return "float32";
    default: return "unknown";
    }
}

const char *semantic_name(svdag_semantic s) {
    switch (s) {
    case SVDAG_SEMANTIC_GENERIC: return "generic";
    case SVDAG_SEMANTIC_COLOR_SRGB: return "color_srgb";
    case SVDAG_SEMANTIC_COLOR_LINEAR: return "color_linear";
    case SVDAG_SEMANTIC_NORMAL: return "normal";
    case SVDAG_SEMANTIC_SCALAR: return "scalar";
    default: return "generic";
    }
}

// The averaging space of the builder's LOD attributes (svdag.h: sRGB 8-bit
// colors are averaged in linear light), so that a coarse color computed
// here from leaf attributes equals the one an LOD file stores.
struct Averager {
    svdag_channel_type type;
    bool srgb;
    uint32_t channels;
    float to_linear[256];

    Averager(const svdag_attribute_stream_info &s)
        : type(s.channel_type), srgb(s.semantic == SVDAG_SEMANTIC_COLOR_SRGB),
          channels(s.channel_count) {
        for (int i = 0; i < 256; i++) {
            double c = i / 255.0;
            to_linear[i] = (float)(c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4));
        }
    }
    double value(const uint8_t *e, uint32_t ch) const {
        switch (type) {
        case SVDAG_CHANNEL_U8: return srgb && ch < 3 ? to_linear[e[ch]] : e[ch];
        case SVDAG_CHANNEL_U16: {
            uint16_t v;
            std::memcpy(&v, e + 2 * ch, 2);
            return v;
        }
        case SVDAG_CHANNEL_F32: {
            float v;
            std::memcpy(&v, e + 4 * ch, 4);
            return v;
        }
        default: return 0;
        }
    }
    static uint8_t linear_to_srgb8(double l) {
        if (l <= 0) return 0;
        if (l >= 1) return 255;
        double c = l <= 0.0031308 ? l * 12.92 : 1.055 * std::pow(l, 1 / 2.4) - 0.055;
        return (uint8_t)std::lround(c * 255.0);
    }
    void store(uint8_t *e, const double *sum, uint64_t n) const {
        for (uint32_t ch = 0; ch < channels; ch++) {
            double v = sum[ch] / (double)n;
            switch (type) {
            case SVDAG_CHANNEL_U8:
                e[ch] = srgb && ch < 3 ? linear_to_srgb8(v)
                                       : (uint8_t)std::lround(v < 0     ? 0
                                                              : v > 255 ? 255
                                                                        : v);
                break;
            case SVDAG_CHANNEL_U16: {
                uint16_t u = (uint16_t)std::lround(v < 0 ? 0 : v > 65535 ? 65535 : v);
                std::memcpy(e + 2 * ch, &u, 2);
                break;
            }
            case SVDAG_CHANNEL_F32: {
                float f = (float)v;
                std::memcpy(e + 4 * ch, &f, 4);
                break;
            }
            default: break;
            }
        }
    }
};

using points_array = nb::ndarray<const uint32_t, nb::shape<-1, 3>, nb::c_contig, nb::device::cpu>;
using found_out = nb::ndarray<uint8_t, nb::ndim<1>, nb::c_contig, nb::device::cpu>;
using index_out = nb::ndarray<uint64_t, nb::ndim<1>, nb::c_contig, nb::device::cpu>;
using coords_out = nb::ndarray<uint32_t, nb::shape<-1, 3>, nb::c_contig, nb::device::cpu>;
using bytes_out = nb::ndarray<uint8_t, nb::c_contig, nb::device::cpu>;

class Reader {
  public:
    explicit Reader(handle_ptr h) : h_(std::move(h)) {}

    static Reader open_file(const std::string &path, bool use_mmap, bool skip_checksums,
                            bool decode_optional_at_open, uint64_t max_file_size,
                            uint64_t max_decoded_section, uint64_t max_total_memory,
                            uint32_t max_depth, uint32_t max_sections, uint32_t max_parts,
                            uint32_t max_metadata_entries, uint32_t max_expansion) {
        svdag_read_options o =
            make_read_options(skip_checksums, decode_optional_at_open,
                              {max_file_size, max_decoded_section, max_total_memory, max_depth,
                               max_sections, max_parts, max_metadata_entries, max_expansion});
        auto h = std::make_shared<ReaderHandle>();
        svdag_error e;
        svdag_result r;
        {
            nb::gil_scoped_release release;
            r = use_mmap ? svdag_reader_open_mmap(path.c_str(), &o, &h->reader, &e)
                         : svdag_reader_open_file(path.c_str(), &o, &h->reader, &e);
        }
        check(r, &e);
        return Reader(std::move(h));
    }

    static Reader open_buffer(nb::handle data, bool zero_copy, bool skip_checksums,
                              bool decode_optional_at_open, uint64_t max_file_size,
                              uint64_t max_decoded_section, uint64_t max_total_memory,
                              uint32_t max_depth, uint32_t max_sections, uint32_t max_parts,
                              uint32_t max_metadata_entries, uint32_t max_expansion) {
        svdag_read_options o =
            make_read_options(skip_checksums, decode_optional_at_open,
                              {max_file_size, max_decoded_section, max_total_memory, max_depth,
                               max_sections, max_parts, max_metadata_entries, max_expansion});
        auto h = std::make_shared<ReaderHandle>();
        if (PyObject_GetBuffer(data.ptr(), &h->buffer, PyBUF_SIMPLE) != 0) throw nb::python_error();
        h->have_buffer = true;
        if (!zero_copy || !h->buffer.readonly) {
            // The reader trusts the bytes it validated and reads optional
            // sections later: only memory nobody can change (bytes, a
            // read-only mapping the caller owns, zero_copy) is referenced.
            // A read-only view says nothing about its base (a bytearray
            // behind memoryview.toreadonly(), a numpy array behind a
            // read-only view): those, like anything writable, are read from
            // a private immutable copy.
            nb::bytes copy(static_cast<const char *>(h->buffer.buf), (size_t)h->buffer.len);
            PyBuffer_Release(&h->buffer);
            h->have_buffer = false;
            if (PyObject_GetBuffer(copy.ptr(), &h->buffer, PyBUF_SIMPLE) != 0)
                throw nb::python_error();
            h->have_buffer = true;
        }
        svdag_error e;
        svdag_result r;
        {
            nb::gil_scoped_release release;
            r = svdag_reader_open_memory(h->buffer.buf, (size_t)h->buffer.len, &o, &h->reader, &e);
        }
        check(r, &e);
        return Reader(std::move(h));
    }

    // Streaming: a reader fed the file in pieces (svdag_reader_open_prefix).
    static Reader open_prefix(bool skip_checksums, bool decode_optional_at_open,
                              uint64_t max_file_size, uint64_t max_decoded_section,
                              uint64_t max_total_memory, uint32_t max_depth, uint32_t max_sections,
                              uint32_t max_parts, uint32_t max_metadata_entries,
                              uint32_t max_expansion) {
        svdag_read_options o =
            make_read_options(skip_checksums, decode_optional_at_open,
                              {max_file_size, max_decoded_section, max_total_memory, max_depth,
                               max_sections, max_parts, max_metadata_entries, max_expansion});
        auto h = std::make_shared<ReaderHandle>();
        h->streaming = true;
        check(svdag_reader_open_prefix(&o, &h->reader));
        return Reader(std::move(h));
    }

    // Copies the bytes in (libsvdag keeps its own buffer) and validates the
    // sections they complete. Holds the GIL and waits for running queries.
    void append(nb::bytes data) {
        handle_ptr h = pinned();
        if (!h->streaming) fail(SVDAG_ERR_INVALID_ARGUMENT, "only a prefix reader takes bytes");
        std::unique_lock<std::shared_mutex> writing(h->mutex);
        svdag_error e;
        check(svdag_reader_append(h->reader, data.c_str(), data.size(), &e), &e);
    }

    void finish() const {
        svdag_error e;
        check(svdag_reader_end_of_input(get(), &e), &e);
    }

    uint32_t available_levels() const { return svdag_reader_available_levels(get()); }
    bool complete() const { return svdag_reader_is_complete(get()) != 0; }
    bool streaming() const { return pinned()->streaming; }

    // The nodes at `level` containing each point (svdag_reader_node_at):
    // found (0/1), file level, offset, child mask, attribute index and count.
    void node_at_into(uint32_t part, uint32_t level, points_array points, found_out found,
                      coords_out where, index_out index, index_out count, index_out offset) const {
        size_t n = points.shape(0);
        if (found.shape(0) != n || where.shape(0) != n || index.shape(0) != n ||
            count.shape(0) != n || offset.shape(0) != n)
            fail(SVDAG_ERR_INVALID_ARGUMENT, "output size differs from the point count");
        handle_ptr h = pinned();
        const uint32_t *xyz = points.data();
        svdag_result r = SVDAG_OK;
        {
            nb::gil_scoped_release release;
            std::shared_lock<std::shared_mutex> reading(h->mutex);
            for (size_t k = 0; k < n && r == SVDAG_OK; k++) {
                svdag_node_ref node;
                std::memset(&node, 0, sizeof node);
                svdag_result q = svdag_reader_node_at(h->reader, part, xyz[3 * k], xyz[3 * k + 1],
                                                      xyz[3 * k + 2], level, &node);
                if (q != SVDAG_OK && q != SVDAG_ERR_NOT_FOUND) r = q;
                found.data()[k] = q == SVDAG_OK;
                // where: level, file level, child mask per point.
                where.data()[3 * k] = node.level;
                where.data()[3 * k + 1] = node.file_level;
                where.data()[3 * k + 2] = node.child_mask;
                index.data()[k] = q == SVDAG_OK ? node.attribute_index : UINT64_MAX;
                count.data()[k] = node.attribute_count;
                offset.data()[k] = node.offset;
            }
        }
        check(r);
    }

    void close() { h_.reset(); }
    bool closed() const { return !h_; }

    nb::dict info() const {
        svdag_info i{};
        i.struct_size = sizeof i;
        check(svdag_reader_info(get(), &i));
        nb::dict d;
        d["version"] = nb::make_tuple(i.format_version_major, i.format_version_minor);
        d["file_size"] = i.file_size;
        d["depth"] = i.depth;
        d["level_count"] = i.level_count;
        d["counters"] = i.counters == SVDAG_COUNTERS_PER_NODE      ? "per_node"
                        : i.counters == SVDAG_COUNTERS_PER_POINTER ? "per_pointer"
                                                                   : "none";
        d["attribute_mode"] = i.attribute_mode == SVDAG_ATTRIBUTES_LOD ? "lod" : "leaf";
        d["voxel_count"] = i.voxel_count;
        d["attribute_count"] = i.attribute_count;
        d["origin"] = nb::make_tuple(i.origin[0], i.origin[1], i.origin[2]);
        d["part_count"] = i.part_count;
        d["section_count"] = i.section_count;
        d["attribute_stream_count"] = i.attribute_stream_count;
        d["required_features"] = i.required_features;
        d["complete"] = svdag_reader_is_complete(get()) != 0;
        return d;
    }

    nb::dict metadata() const {
        nb::dict d;
        uint32_t n = 0;
        check_section(svdag_reader_metadata_count(get(), &n));
        for (uint32_t k = 0; k < n; k++) {
            const char *key, *value;
            size_t key_length, value_length;
            check(svdag_reader_metadata_entry(get(), k, &key, &key_length, &value, &value_length));
            d[nb::str(key, key_length)] = nb::str(value, value_length);
        }
        return d;
    }

    nb::list sections() const {
        svdag_info i{};
        i.struct_size = sizeof i;
        check(svdag_reader_info(get(), &i));
        nb::list out;
        for (uint32_t k = 0; k < i.section_count; k++) {
            svdag_section_info s{};
            s.struct_size = sizeof s;
            check(svdag_reader_section(get(), k, &s));
            nb::dict d;
            d["type"] = s.type;
            d["type_name"] = s.type_name;
            d["required"] = (s.flags & 1u) != 0;
            d["offset"] = s.offset;
            d["stored_length"] = s.stored_length;
            d["decoded_length"] = s.decoded_length;
            d["codec"] = s.codec;
            d["param"] = s.param;
            d["checksum"] = s.checksum;
            out.append(d);
        }
        return out;
    }

    nb::list levels() const {
        svdag_info i{};
        i.struct_size = sizeof i;
        check(svdag_reader_info(get(), &i));
        nb::list out;
        for (uint32_t k = 0; k < i.level_count; k++) {
            svdag_level_info l{};
            l.struct_size = sizeof l;
            check(svdag_reader_level(get(), k, &l));
            nb::dict d;
            d["node_count"] = l.node_count;
            d["word_count"] = l.word_count;
            d["overflow_count"] = l.overflow_count;
            d["bytes"] = l.bytes;
            out.append(d);
        }
        return out;
    }

    nb::list parts() const {
        svdag_info i{};
        i.struct_size = sizeof i;
        check(svdag_reader_info(get(), &i));
        nb::list out;
        for (uint32_t k = 0; k < i.part_count; k++) {
            svdag_part_info p{};
            p.struct_size = sizeof p;
            check(svdag_reader_part(get(), k, &p));
            nb::dict d;
            d["root_level"] = p.root_level;
            d["root"] = p.root;
            d["depth"] = p.depth;
            d["voxel_count"] = p.voxel_count;
            d["attribute_base"] = p.attribute_base;
            d["attribute_count"] = p.attribute_count;
            out.append(d);
        }
        return out;
    }

    nb::list attribute_streams() const {
        svdag_info i{};
        i.struct_size = sizeof i;
        check(svdag_reader_info(get(), &i));
        nb::list out;
        for (uint32_t k = 0; k < i.attribute_stream_count; k++) out.append(attribute_stream(k));
        return out;
    }

    nb::dict attribute_stream(uint32_t stream) const {
        svdag_attribute_stream_info s{};
        s.struct_size = sizeof s;
        check_stream(svdag_reader_attribute_stream(get(), stream, &s), stream);
        nb::dict d;
        d["stream"] = s.stream;
        d["channel_count"] = s.channel_count;
        d["dtype"] = channel_type_name(s.channel_type);
        d["semantic"] = semantic_name(s.semantic);
        d["element_count"] = s.element_count;
        d["element_size"] = s.element_size;
        d["zero_copy"] = s.data != nullptr;
        d["color_codec"] = svdag_color_codec_name(s.color_codec);
        d["stored_bytes"] = s.stored_bytes;
        d["chunk_count"] = s.chunk_count;
        d["decodable"] = s.decodable != 0;
        return d;
    }

    // Whether a stream can be used now (svdag_reader_check_stream): None,
    // or the exception of the problem with libsvdag's rule, offset and
    // message (NotAvailableError for one a prefix has not received yet).
    void stream_status(uint32_t stream) const {
        svdag_error e;
        check(svdag_reader_check_stream(get(), stream, &e), &e);
    }

    void validate() const {
        handle_ptr h = pinned();
        svdag_error e;
        svdag_result r;
        {
            nb::gil_scoped_release release;
            std::shared_lock<std::shared_mutex> reading(h->mutex);
            r = svdag_reader_validate(h->reader, &e);
        }
        check(r, &e);
    }

    void contains_into(uint32_t part, points_array points, found_out out) const {
        if (out.shape(0) != points.shape(0))
            fail(SVDAG_ERR_INVALID_ARGUMENT, "output length differs from the point count");
        handle_ptr h = pinned();
        svdag_result r;
        {
            nb::gil_scoped_release release;
            std::shared_lock<std::shared_mutex> reading(h->mutex);
            r = svdag_reader_contains_batch(h->reader, part, points.data(), points.shape(0),
                                            out.data());
        }
        check(r);
    }

    void attribute_index_into(uint32_t part, points_array points, index_out out) const {
        if (out.shape(0) != points.shape(0))
            fail(SVDAG_ERR_INVALID_ARGUMENT, "output length differs from the point count");
        handle_ptr h = pinned();
        svdag_result r;
        {
            nb::gil_scoped_release release;
            std::shared_lock<std::shared_mutex> reading(h->mutex);
            r = svdag_reader_attribute_index_batch(h->reader, part, points.data(), points.shape(0),
                                                   out.data());
        }
        check(r);
    }

    // Attributes of the nodes at `level` (0 = part root, part depth = the
    // voxel) containing each point: the node's own attribute in LOD files,
    // the mean of its voxels' attributes (in the LOD builder's averaging
    // space) in leaf files. out holds point count * element size bytes;
    // found gets 0 where no node contains the point (its bytes are zeroed).
    // Elements are fetched with svdag_reader_attribute_batch, in the order
    // of the points, so Morton-sorted points take the decoder's fast path.
    void attributes_at_into(uint32_t part, uint32_t stream, uint32_t level, points_array points,
                            bytes_out out, found_out found) const {
        handle_ptr h = pinned();
        svdag_attribute_stream_info s{};
        s.struct_size = sizeof s;
        check_stream(svdag_reader_attribute_stream(h->reader, stream, &s), stream);
        svdag_info info{};
        info.struct_size = sizeof info;
        check(svdag_reader_info(h->reader, &info));
        svdag_part_info p{};
        p.struct_size = sizeof p;
        check(svdag_reader_part(h->reader, part, &p));
        size_t n = points.shape(0);
        if (found.shape(0) != n || out.size() != n * s.element_size)
            fail(SVDAG_ERR_INVALID_ARGUMENT, "output size differs from the point count");
        if (level > p.depth)
            fail(SVDAG_ERR_INVALID_ARGUMENT, "level " + std::to_string(level) +
                                                 " is below the voxels (part depth " +
                                                 std::to_string(p.depth) + ")");
        bool lod = info.attribute_mode == SVDAG_ATTRIBUTES_LOD;
        const svdag_reader *reader = h->reader;
        const uint32_t *xyz = points.data();
        uint8_t *dst = out.data();
        uint8_t *hit = found.data();
        const size_t es = s.element_size;
        svdag_result r = SVDAG_OK;
        {
            nb::gil_scoped_release release;
            std::shared_lock<std::shared_mutex> reading(h->mutex);
            std::memset(dst, 0, n * es);
            // Per point: the attribute index to fetch (one element), or, for
            // a coarse node of a leaf file, the range to average.
            std::vector<uint64_t> first(n, UINT64_MAX), count(n, 0);
            if (level == p.depth) {
                r = svdag_reader_attribute_index_batch(reader, part, xyz, n, first.data());
                for (size_t k = 0; k < n; k++) count[k] = first[k] != UINT64_MAX;
            } else {
                for (size_t k = 0; k < n && r == SVDAG_OK; k++) {
                    svdag_node_ref node;
                    svdag_result q = svdag_reader_node_at(reader, part, xyz[3 * k], xyz[3 * k + 1],
                                                          xyz[3 * k + 2], level, &node);
                    if (q == SVDAG_ERR_NOT_FOUND) continue;
                    if (q != SVDAG_OK) r = q;
                    first[k] = node.attribute_index;
                    count[k] = lod ? 1 : node.attribute_count;
                }
            }
            // Single elements in one batch call.
            std::vector<uint64_t> single;
            std::vector<size_t> single_at;
            for (size_t k = 0; k < n && r == SVDAG_OK; k++) {
                hit[k] = count[k] != 0;
                if (count[k] == 1) {
                    single.push_back(first[k]);
                    single_at.push_back(k);
                }
            }
            if (r == SVDAG_OK && !single.empty()) {
                std::vector<uint8_t> values(single.size() * es);
                r = svdag_reader_attribute_batch(reader, stream, single.data(), single.size(),
                                                 values.data(), values.size());
                for (size_t j = 0; j < single.size() && r == SVDAG_OK; j++)
                    std::memcpy(dst + single_at[j] * es, values.data() + j * es, es);
            }
            // Means of coarse nodes in leaf files, decoding each range once.
            Averager avg(s);
            std::vector<uint8_t> range;
            std::vector<double> sum(s.channel_count);
            size_t previous = SIZE_MAX; // sorted points often share their node
            for (size_t k = 0; k < n && r == SVDAG_OK; k++) {
                if (count[k] < 2) continue;
                if (previous != SIZE_MAX && first[previous] == first[k] &&
                    count[previous] == count[k]) {
                    std::memcpy(dst + k * es, dst + previous * es, es);
                    continue;
                }
                previous = k;
                range.resize((size_t)count[k] * es);
                r = svdag_reader_attribute_range(reader, stream, first[k], count[k], range.data(),
                                                 range.size());
                std::fill(sum.begin(), sum.end(), 0.0);
                for (uint64_t a = 0; a < count[k] && r == SVDAG_OK; a++)
                    for (uint32_t ch = 0; ch < s.channel_count; ch++)
                        sum[ch] += avg.value(range.data() + a * es, ch);
                avg.store(dst + k * es, sum.data(), count[k]);
            }
        }
        check_stream(r, stream);
    }

    // The voxels of a part in Morton order; index_out may be empty (no
    // attribute indices wanted, or the file has no counters).
    void voxels_into(uint32_t part, coords_out coords, index_out index) const {
        handle_ptr h = pinned();
        svdag_part_info p{};
        p.struct_size = sizeof p;
        check(svdag_reader_part(h->reader, part, &p));
        if (coords.shape(0) != p.voxel_count ||
            (index.shape(0) != 0 && index.shape(0) != p.voxel_count))
            fail(SVDAG_ERR_INVALID_ARGUMENT, "output size differs from the part's voxel count");
        struct sink {
            uint32_t *xyz;
            uint64_t *index;
            size_t capacity, done;
            bool index_missing;
        } out{coords.data(), index.shape(0) ? index.data() : nullptr, (size_t)p.voxel_count, 0,
              false};
        auto callback = [](void *user, const uint32_t *xyz, const uint64_t *idx,
                           size_t count) -> int {
            sink *o = static_cast<sink *>(user);
            if (count > o->capacity - o->done) return 1; // cannot happen on a valid file
            std::memcpy(o->xyz + 3 * o->done, xyz, count * 3 * sizeof *xyz);
            if (o->index) {
                if (!idx) {
                    o->index_missing = true;
                    return 1;
                }
                std::memcpy(o->index + o->done, idx, count * sizeof *idx);
            }
            o->done += count;
            return 0;
        };
        svdag_result r;
        {
            nb::gil_scoped_release release;
            std::shared_lock<std::shared_mutex> reading(h->mutex);
            r = svdag_reader_foreach_voxel(h->reader, part, callback, &out);
        }
        check(r);
        if (out.index_missing)
            fail(SVDAG_ERR_NO_ATTRIBUTES, "the file has no counters, so no attribute indices");
        if (out.done != p.voxel_count)
            fail(SVDAG_ERR_MALFORMED, "enumeration gave a different number of voxels");
    }

    // The whole attribute stream as an (element_count, channel_count) array:
    // a read-only view of the reader's memory when the stream is stored
    // uncompressed (it keeps the reader alive), else a decoded copy.
    nb::ndarray<nb::numpy, nb::ro> attributes(uint32_t stream) const {
        handle_ptr h = pinned();
        svdag_attribute_stream_info s{};
        s.struct_size = sizeof s;
        check_stream(svdag_reader_attribute_stream(h->reader, stream, &s), stream);
        size_t shape[2] = {(size_t)s.element_count, s.channel_count};
        // A prefix reader's buffer grows (and may move) with each append
        // until the file is complete: views only from then on.
        bool fixed = !h->streaming || svdag_reader_is_complete(h->reader);
        if (s.data && fixed) {
            auto *owner = new handle_ptr(h);
            nb::capsule keep(owner, [](void *p) noexcept { delete static_cast<handle_ptr *>(p); });
            return nb::ndarray<nb::numpy, nb::ro>(s.data, 2, shape, keep, nullptr,
                                                  channel_dtype(s.channel_type));
        }
        size_t bytes = (size_t)s.element_count * s.element_size;
        auto *copy = new std::vector<uint8_t>(bytes ? bytes : 1);
        nb::capsule keep(copy,
                         [](void *p) noexcept { delete static_cast<std::vector<uint8_t> *>(p); });
        svdag_result r;
        {
            nb::gil_scoped_release release;
            std::shared_lock<std::shared_mutex> reading(h->mutex);
            r = svdag_reader_attribute_range(h->reader, stream, 0, s.element_count, copy->data(),
                                             bytes);
        }
        check_stream(r, stream);
        return nb::ndarray<nb::numpy, nb::ro>(copy->data(), 2, shape, keep, nullptr,
                                              channel_dtype(s.channel_type));
    }

    // Re-encodes the colour streams into a new file (path) or bytes (no
    // path); svdag_reencode_options with the given colour options.
    nb::object reencode(std::optional<std::string> path, uint32_t codec, uint32_t metric,
                        double max_error, double target_bits, uint32_t bits_per_weight,
                        uint64_t chunk_elements, int chunk_zstd_level, uint32_t threads,
                        uint64_t stream_mask, bool zstd, int zstd_level) const {
        handle_ptr h = pinned();
        svdag_reencode_options o{};
        o.struct_size = sizeof o;
        svdag_color_encode_options color{};
        color.struct_size = sizeof color;
        color.codec = (svdag_color_codec)codec;
        color.metric = (svdag_color_metric)metric;
        color.max_error = max_error;
        color.target_bits_per_element = target_bits;
        color.bits_per_weight = bits_per_weight;
        color.chunk_elements = chunk_elements;
        color.chunk_zstd_level = chunk_zstd_level;
        color.thread_count = threads;
        o.color = &color;
        o.stream_mask = stream_mask;
        o.zstd = zstd ? 1 : 0;
        o.zstd_level = zstd_level;
        svdag_color_report reports[64];
        for (svdag_color_report &rep : reports) {
            rep = svdag_color_report{};
            rep.struct_size = sizeof rep;
        }
        color.report = reports;
        color.report_count = 64;
        svdag_error e;
        svdag_result r;
        void *data = nullptr;
        size_t size = 0;
        {
            nb::gil_scoped_release release;
            std::shared_lock<std::shared_mutex> reading(h->mutex);
            r = path ? svdag_reencode_file(h->reader, &o, path->c_str(), &e)
                     : svdag_reencode_memory(h->reader, &o, &data, &size, &e);
        }
        check(r, &e);
        // What the encoder achieved per re-encoded stream (svdag_color_report).
        nb::list report;
        for (uint32_t k = 0; k < 64; k++) {
            const svdag_color_report &c = reports[k];
            if (!c.encoded) continue;
            nb::dict d;
            d["stream"] = k;
            d["codec"] = svdag_color_codec_name(c.codec);
            d["element_count"] = c.element_count;
            d["stored_bytes"] = c.stored_bytes;
            d["raw_bytes"] = c.raw_bytes;
            d["bound"] = c.bound;
            d["max_error"] = c.max_error;
            d["rms_error"] = c.rms_error;
            d["over_bound"] = c.over_bound;
            report.append(d);
        }
        if (path) return nb::make_tuple(nb::none(), report);
        nb::bytes out(static_cast<const char *>(data), size);
        svdag_buffer_free(nullptr, data, size);
        return nb::make_tuple(out, report);
    }

  private:
    const svdag_reader *get() const {
        if (!h_) fail(SVDAG_ERR_INVALID_ARGUMENT, "the reader is closed");
        return h_->reader;
    }
    // Optional sections are decoded on first use: a failure there is
    // reported with the detail (rule, offset) that svdag_reader_validate
    // gives for it.
    void check_section(svdag_result r) const {
        if (r == SVDAG_OK) return;
        svdag_error e;
        svdag_result v = svdag_reader_validate(get(), &e);
        check(r, v == r ? &e : nullptr);
    }
    // A failed call on an attribute stream, with the detail (rule, offset,
    // message) that svdag_reader_check_stream gives for that stream when
    // the stream is the cause; a failure it does not explain keeps its
    // result alone.
    void check_stream(svdag_result r, uint32_t stream) const {
        if (r == SVDAG_OK) return;
        svdag_error e;
        svdag_result why = svdag_reader_check_stream(get(), stream, &e);
        check(r, why == r ? &e : nullptr);
    }
    handle_ptr pinned() const {
        if (!h_) fail(SVDAG_ERR_INVALID_ARGUMENT, "the reader is closed");
        return h_;
    }

    handle_ptr h_;
};

} // namespace

void bind_reader(nb::module_ &m) {
    nb::class_<Reader>(m, "Reader", "An open, validated .svdag file (low level; use svdag.open()).")
        .def_static("open_file", &Reader::open_file, "path"_a, "use_mmap"_a = false,
                    "skip_checksums"_a = false, "decode_optional_at_open"_a = false,
                    "max_file_size"_a = 0, "max_decoded_section"_a = 0, "max_total_memory"_a = 0,
                    "max_depth"_a = 0, "max_sections"_a = 0, "max_parts"_a = 0,
                    "max_metadata_entries"_a = 0, "max_expansion"_a = 0,
                    "Opens and validates a file, read into memory (or mapped: use_mmap, for "
                    "files nobody changes while they are open). Limits of 0 take libsvdag's "
                    "defaults.")
        .def_static("open_buffer", &Reader::open_buffer, "data"_a, "zero_copy"_a = false,
                    "skip_checksums"_a = false, "decode_optional_at_open"_a = false,
                    "max_file_size"_a = 0, "max_decoded_section"_a = 0, "max_total_memory"_a = 0,
                    "max_depth"_a = 0, "max_sections"_a = 0, "max_parts"_a = 0,
                    "max_metadata_entries"_a = 0, "max_expansion"_a = 0,
                    "Opens and validates a file held in a bytes-like object: referenced while "
                    "the reader or a view lives when zero_copy says its memory cannot change "
                    "and it is read-only, copied first otherwise.")
        .def_static("open_prefix", &Reader::open_prefix, "skip_checksums"_a = false,
                    "decode_optional_at_open"_a = false, "max_file_size"_a = 0,
                    "max_decoded_section"_a = 0, "max_total_memory"_a = 0, "max_depth"_a = 0,
                    "max_sections"_a = 0, "max_parts"_a = 0, "max_metadata_entries"_a = 0,
                    "max_expansion"_a = 0,
                    "A streaming reader with no bytes yet; feed it with append().")
        .def("append", &Reader::append, "data"_a,
             "Feeds the next bytes of the file (prefix readers); validates completed sections.")
        .def("finish", &Reader::finish,
             "The input has ended: raises TruncatedError unless the whole file arrived.")
        .def_prop_ro("available_levels", &Reader::available_levels)
        .def_prop_ro("complete", &Reader::complete)
        .def_prop_ro("streaming", &Reader::streaming)
        .def("node_at_into", &Reader::node_at_into, "part"_a, "level"_a, "points"_a, "found"_a,
             "where"_a, "index"_a, "count"_a, "offset"_a,
             "Fills the node fields at level for each point (GIL released).")
        .def("close", &Reader::close,
             "Drops this object's hold on the file; views handed out keep it alive.")
        .def_prop_ro("closed", &Reader::closed)
        .def("info", &Reader::info, "Header and geometry summary as a dict.")
        .def("metadata", &Reader::metadata, "Metadata entries (str to str).")
        .def("sections", &Reader::sections, "The section directory, one dict per section.")
        .def("levels", &Reader::levels, "Per geometry level: node, word and byte counts.")
        .def("parts", &Reader::parts, "Per part: root level, depth, voxel and attribute counts.")
        .def("attribute_streams", &Reader::attribute_streams,
             "Per attribute stream: channels, dtype, semantic, element count.")
        .def("attribute_stream", &Reader::attribute_stream, "stream"_a,
             "One attribute stream's record (raises for a stream not usable yet).")
        .def("stream_status", &Reader::stream_status, "stream"_a,
             "Raises the problem that makes a stream unusable now, with libsvdag's rule, "
             "offset and message (NotAvailableError for one that has not arrived).")
        .def("validate", &Reader::validate,
             "Re-runs every check (checksums, pointers, counters); raises on failure.")
        .def("contains_into", &Reader::contains_into, "part"_a, "points"_a, "out"_a,
             "Fills out[i] with 1 where voxel points[i] is set (GIL released).")
        .def("attribute_index_into", &Reader::attribute_index_into, "part"_a, "points"_a, "out"_a,
             "Fills out[i] with the attribute index or 2**64-1 (GIL released).")
        .def("attributes_at_into", &Reader::attributes_at_into, "part"_a, "stream"_a, "level"_a,
             "points"_a, "out"_a, "found"_a,
             "Fills out with the attribute of the node at level containing each point "
             "(GIL released).")
        .def("voxels_into", &Reader::voxels_into, "part"_a, "coords"_a, "index"_a,
             "Fills coords (and index unless empty) with the part's voxels in Morton "
             "order (GIL released).")
        .def("reencode", &Reader::reencode, "path"_a.none(), "codec"_a, "metric"_a, "max_error"_a,
             "target_bits"_a, "bits_per_weight"_a, "chunk_elements"_a, "chunk_zstd_level"_a,
             "threads"_a, "stream_mask"_a, "zstd"_a, "zstd_level"_a,
             "Writes the file with its colour streams re-encoded, to path or as bytes "
             "(GIL released).")
        .def("attributes", &Reader::attributes, "stream"_a,
             "The attribute stream as a read-only (count, channels) array; zero copy when "
             "stored uncompressed.");
}

} // namespace svdag_py
