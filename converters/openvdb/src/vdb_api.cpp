/*
 * vdb_api.cpp - the C entry points of svdag_openvdb.h: argument checks,
 * exception-to-result mapping, file sniffing and grid selection. No
 * OpenVDB headers here (they live in vdb_read.cpp / vdb_write.cpp).
 */
#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <memory>
#include <new>
#include <sstream>
#include <sys/stat.h>
#include <unistd.h>

#include "vdb_internal.h"

namespace svdag_vdb {

Failure::Failure(svdag_result code, const std::string &message) : error() {
    error.result = code;
    error.rule[0] = '\0';
    error.offset = UINT64_MAX;
    std::snprintf(error.message, sizeof error.message, "%s", message.c_str());
}

void fail(svdag_result code, const std::string &message) { throw Failure(code, message); }

void fail_svdag(svdag_result result, const svdag_error *error, const std::string &context) {
    std::string text = context + ": " + svdag_result_string(result);
    if (error && error->result == result && error->message[0] &&
        std::strcmp(error->message, svdag_result_string(result)) != 0) {
        text += ": ";
        text += error->message;
    }
    Failure f(result, text);
    if (error && error->result == result) {
        std::memcpy(f.error.rule, error->rule, sizeof f.error.rule);
        f.error.offset = error->offset;
    }
    throw f;
}

static void fill_error(svdag_error *out, const svdag_error &error) {
    if (out) *out = error;
}

svdag_result guarded(svdag_error *out_error, const char *what, const std::function<void()> &body) {
    try {
        body();
        return SVDAG_OK;
    } catch (const Failure &f) {
        fill_error(out_error, f.error);
        return f.error.result;
    } catch (const std::bad_alloc &) {
        fill_error(out_error,
                   Failure(SVDAG_ERR_OUT_OF_MEMORY, std::string(what) + ": out of memory").error);
        return SVDAG_ERR_OUT_OF_MEMORY;
    } catch (const std::exception &e) {
        // OpenVDB reports damaged files with exceptions of its own.
        fill_error(out_error,
                   Failure(SVDAG_ERR_MALFORMED, std::string(what) + ": " + e.what()).error);
        return SVDAG_ERR_MALFORMED;
    } catch (...) {
        fill_error(out_error,
                   Failure(SVDAG_ERR_MALFORMED, std::string(what) + ": unexpected failure").error);
        return SVDAG_ERR_MALFORMED;
    }
}

void Reporter::dropped(svdag_vdb_dropped_kind kind, const std::string &name,
                       const std::string &message) {
    ++count_;
    if (stats_) stats_->dropped_count = count_;
    if (!fn_) return;
    svdag_vdb_dropped d;
    d.kind = kind;
    d.name = name.c_str();
    d.message = message.c_str();
    fn_(user_, &d);
}

std::string bytes_text(double bytes) {
    static const char *const units[] = {"KiB", "MiB", "GiB", "TiB", "PiB", "EiB"};
    char text[48];
    if (bytes < 1024) {
        std::snprintf(text, sizeof text, "%.0f bytes", bytes);
        return text;
    }
    int unit = -1;
    while (bytes >= 1024 && unit < 5) {
        bytes /= 1024;
        ++unit;
    }
    std::snprintf(text, sizeof text, "%.1f %s", bytes, units[unit]);
    return text;
}

uint64_t default_max_memory() {
    const long pages = sysconf(_SC_PHYS_PAGES), page_size = sysconf(_SC_PAGE_SIZE);
    if (pages <= 0 || page_size <= 0) return uint64_t(4) << 30;
    return std::max<uint64_t>(uint64_t(pages) * uint64_t(page_size) / 2, uint64_t(256) << 20);
}

void check_voxel_budget(uint64_t voxels, size_t attribute_bytes, uint64_t max_memory,
                        const std::string &what) {
    if (max_memory == UINT64_MAX) return;
    const double need = double(voxels) * double(kBuilderBytesPerVoxel + attribute_bytes);
    if (need <= double(max_memory)) return;
    std::ostringstream s;
    s << what << " has " << voxels
      << " active voxels (tiles expanded); converting them needs about " << bytes_text(need)
      << ", above the limit of " << bytes_text(double(max_memory)) << " (max_memory)";
    fail(SVDAG_ERR_LIMIT_EXCEEDED, s.str());
}

bool is_color_name(const std::string &name) {
    std::string n;
    for (char c : name) n += char(std::tolower(static_cast<unsigned char>(c)));
    return n == "cd" || n.find("color") != std::string::npos ||
           n.find("colour") != std::string::npos || n == "rgb" || n == "rgba" ||
           n.find("albedo") != std::string::npos || n.find("diffuse") != std::string::npos;
}

size_t default_geometry_grid(const std::vector<GridEntry> &grids) {
    for (size_t g = 0; g < grids.size(); ++g)
        if (grids[g].role == "geometry") return g;
    return 0;
}

std::string pick_option(const std::vector<GridEntry> &grids, size_t g, const char *option) {
    const GridEntry &e = grids[g];
    if (e.name.empty()) return std::string(option) + "-index " + std::to_string(g);
    uint32_t same = 0, position = 0;
    for (size_t h = 0; h < grids.size(); ++h)
        if (grids[h].name == e.name) {
            if (h < g) ++position;
            ++same;
        }
    std::string text = std::string(option) + " " + e.name;
    if (same > 1) text += " " + std::string(option) + "-index " + std::to_string(position);
    return text;
}

void report_unused_grids(Reporter &reporter, const std::vector<GridEntry> &grids,
                         const std::vector<size_t> &used, const std::string &path) {
    for (size_t g = 0; g < grids.size(); ++g) {
        if (std::find(used.begin(), used.end(), g) != used.end()) continue;
        const GridEntry &e = grids[g];
        uint32_t same = 0, position = 0;
        for (size_t h = 0; h < grids.size(); ++h)
            if (grids[h].name == e.name) {
                if (h < g) ++position;
                ++same;
            }
        std::ostringstream s;
        s << path << ": grid "
          << (e.name.empty() ? "#" + std::to_string(g) + " (unnamed)" : "'" + e.name + "'");
        if (same > 1 && !e.name.empty()) s << " [" << position << "]";
        s << " (" << e.value_type << ") is not converted";
        if (e.role == "lod")
            s << ": a coarser level of detail, which the DAG holds by itself";
        else if (e.can_be_color)
            s << "; keep it as the colors with " << pick_option(grids, g, "--color-grid")
              << ", or convert it with " << pick_option(grids, g, "--grid");
        else if (e.can_be_scalar)
            s << "; keep it as the scalar attribute with " << pick_option(grids, g, "--scalar-grid")
              << ", or convert it with " << pick_option(grids, g, "--grid");
        else
            s << "; convert it with " << pick_option(grids, g, "--grid");
        reporter.dropped(SVDAG_VDB_DROPPED_GRID, e.name, s.str());
    }
}

FileKind sniff_file(const char *path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) fail(SVDAG_ERR_IO, std::string(path) + ": cannot open: " + std::strerror(errno));
    unsigned char magic[8] = {0};
    in.read(reinterpret_cast<char *>(magic), sizeof magic);
    const std::streamsize got = in.gcount();
    // OpenVDB: the int64 0x56444220 ("VDB " little-endian) at the start.
    static const unsigned char vdb_magic[8] = {0x20, 0x42, 0x44, 0x56, 0, 0, 0, 0};
    if (got == 8 && std::memcmp(magic, vdb_magic, 8) == 0) return FileKind::OpenVDB;
    if (got == 8 && std::memcmp(magic, "NanoVDB", 7) == 0) return FileKind::NanoVDB;
    if (got == 8 &&
        (std::memcmp(magic + 1, "BDVonaN", 7) == 0 || std::memcmp(magic, "BDVonaN", 7) == 0))
        fail(SVDAG_ERR_UNSUPPORTED_FEATURE,
             std::string(path) + ": a big-endian NanoVDB file; only little-endian files are read");
    fail(SVDAG_ERR_MALFORMED,
         std::string(path) + ": not an OpenVDB or NanoVDB file (no VDB magic number at its start)");
}

uint64_t file_size_of(const char *path) {
    struct stat st;
    if (stat(path, &st) != 0)
        fail(SVDAG_ERR_IO, std::string(path) + ": cannot stat: " + std::strerror(errno));
    return static_cast<uint64_t>(st.st_size);
}

std::string base_name(const std::string &path) {
    const size_t slash = path.find_last_of('/');
    return slash == std::string::npos ? path : path.substr(slash + 1);
}

double now_seconds() {
    using clock = std::chrono::steady_clock;
    return std::chrono::duration<double>(clock::now().time_since_epoch()).count();
}

size_t select_grid(const std::vector<GridEntry> &grids, const char *name, uint32_t index,
                   bool by_index, const char *role, const std::string &path) {
    if (grids.empty()) fail(SVDAG_ERR_NOT_FOUND, path + ": the file holds no grids");
    if (by_index || !name || !*name) {
        if (index >= grids.size()) {
            std::ostringstream s;
            s << path << ": no " << role << " with index " << index << " (the file holds "
              << grids.size() << " grid" << (grids.size() == 1 ? "" : "s") << ")";
            fail(SVDAG_ERR_NOT_FOUND, s.str());
        }
        return index;
    }
    uint32_t seen = 0;
    for (size_t g = 0; g < grids.size(); ++g) {
        if (grids[g].name == name ||
            (!grids[g].unique_name.empty() && grids[g].unique_name == name)) {
            if (grids[g].unique_name == name && grids[g].name != name) return g; // "name[N]"
            if (seen == index) return g;
            ++seen;
        }
    }
    std::ostringstream s;
    if (seen > 0) {
        s << path << ": there " << (seen == 1 ? "is " : "are ") << seen << " " << role
          << (seen == 1 ? "" : "s") << " named '" << name << "', so index " << index
          << " does not exist";
    } else {
        s << path << ": no " << role << " named '" << name << "'; the grids are:";
        for (size_t g = 0; g < grids.size(); ++g) s << (g ? ", '" : " '") << grids[g].name << "'";
        s << " (unnamed grids are chosen by index)";
    }
    fail(SVDAG_ERR_NOT_FOUND, s.str());
}

size_t attribute_size(const svdag_attribute_format &format) {
    static const size_t channel_bytes[] = {1, 2, 4};
    if (format.channel_count == 0) return 0;
    return format.channel_count * channel_bytes[format.channel_type];
}

uint8_t linear_to_srgb8(double linear) {
    if (!(linear > 0.0)) return 0; // also NaN
    if (linear >= 1.0) return 255;
    const double s =
        linear <= 0.0031308 ? 12.92 * linear : 1.055 * std::pow(linear, 1.0 / 2.4) - 0.055;
    return static_cast<uint8_t>(std::lround(s * 255.0));
}

float srgb8_to_linear(uint8_t code) {
    const double s = code / 255.0;
    return static_cast<float>(s <= 0.04045 ? s / 12.92 : std::pow((s + 0.055) / 1.055, 2.4));
}

void forward_progress(void *user, const char *stage, uint64_t done, uint64_t total) {
    auto *options = static_cast<const svdag_vdb_to_svdag_options *>(user);
    if (options->progress) options->progress(options->progress_user, stage, done, total);
}

} // namespace svdag_vdb

using namespace svdag_vdb;

// The caller's options struct in this library's layout, by svdag.h's rule
// ("Growable structs"; the options of 1.0 are the whole structs of
// svdag_openvdb.h): NULL gives every default; a refused size throws.
template <class Options> static Options options_in(const Options *user, const char *type) {
    Options out;
    const svdag_result r = svdag_options_copy_in(user, sizeof out, sizeof out, &out);
    if (r == SVDAG_ERR_INVALID_ARGUMENT)
        fail(r, std::string(type) + ".struct_size is " + std::to_string(user->struct_size) +
                    ", not set (" + type + "_init)");
    if (r != SVDAG_OK)
        fail(r, std::string(type) + " of a later version sets options this library lacks");
    return out;
}

extern "C" {

SVDAG_VDB_API int svdag_vdb_nanovdb_codec_supported(const char *name) {
    if (!name) return 0;
    // nvdb_read.cpp decodes ZIP with zlib and BLOSC with c-blosc itself.
    return std::strcmp(name, "none") == 0 || std::strcmp(name, "zip") == 0 ||
           std::strcmp(name, "blosc") == 0;
}

SVDAG_VDB_API svdag_result svdag_vdb_list_grids(const char *path, svdag_vdb_grid_list **out_list,
                                                svdag_error *out_error) {
    if (out_list) *out_list = nullptr;
    return guarded(out_error, "listing grids", [&] {
        if (!path || !out_list) fail(SVDAG_ERR_INVALID_ARGUMENT, "path and out_list are required");
        auto list = std::make_unique<svdag_vdb_grid_list>();
        if (sniff_file(path) == FileKind::OpenVDB)
            list_openvdb(path, list->entries);
        else
            list_nanovdb(path, list->entries);
        for (size_t g = 0; g < list->entries.size(); ++g) {
            const GridEntry &e = list->entries[g];
            svdag_vdb_grid_info info;
            std::memset(&info, 0, sizeof info);
            info.index = static_cast<uint32_t>(g);
            for (size_t h = 0; h < g; ++h)
                if (list->entries[h].name == e.name) ++info.index_in_name;
            info.name = e.name.c_str();
            info.type = e.type.c_str();
            info.value_type = e.value_type.c_str();
            info.grid_class = e.grid_class;
            info.can_be_color = e.can_be_color;
            info.can_be_scalar = e.can_be_scalar;
            info.active_voxel_count = e.active_voxel_count;
            std::memcpy(info.bbox_min, e.bbox_min, sizeof info.bbox_min);
            std::memcpy(info.bbox_max, e.bbox_max, sizeof info.bbox_max);
            info.transform_is_linear = e.transform_is_linear;
            std::memcpy(info.voxel_size, e.voxel_size, sizeof info.voxel_size);
            std::memcpy(info.transform, e.transform, sizeof info.transform);
            info.codec = e.codec.c_str();
            info.point_count = e.point_count;
            list->infos.push_back(info);
        }
        *out_list = list.release();
    });
}

SVDAG_VDB_API size_t svdag_vdb_grid_list_count(const svdag_vdb_grid_list *list) {
    return list ? list->infos.size() : 0;
}

SVDAG_VDB_API const svdag_vdb_grid_info *svdag_vdb_grid_list_get(const svdag_vdb_grid_list *list,
                                                                 size_t index) {
    if (!list || index >= list->infos.size()) return nullptr;
    return &list->infos[index];
}

SVDAG_VDB_API void svdag_vdb_grid_list_destroy(svdag_vdb_grid_list *list) { delete list; }

static void check_to_svdag(const char *in_path, const char *out_path,
                           const svdag_vdb_to_svdag_options &o) {
    if (!in_path || !out_path)
        fail(SVDAG_ERR_INVALID_ARGUMENT, "input and output paths are required");
    if (o.voxels < SVDAG_VDB_VOXELS_AUTO || o.voxels > SVDAG_VDB_VOXELS_THRESHOLD)
        fail(SVDAG_ERR_INVALID_ARGUMENT, "unknown voxel mode");
    if (o.attribute < SVDAG_VDB_ATTRIBUTE_AUTO || o.attribute > SVDAG_VDB_ATTRIBUTE_SCALAR)
        fail(SVDAG_ERR_INVALID_ARGUMENT, "unknown attribute choice");
    if (o.color_format < SVDAG_VDB_COLOR_SRGB8 || o.color_format > SVDAG_VDB_COLOR_LINEAR_F32)
        fail(SVDAG_ERR_INVALID_ARGUMENT, "unknown color format");
    const bool color = chosen(o.color_grid_name, o.color_grid_by_index != 0);
    const bool scalar = chosen(o.scalar_grid_name, o.scalar_grid_by_index != 0);
    if (o.attribute == SVDAG_VDB_ATTRIBUTE_COLOR && !color)
        fail(SVDAG_ERR_INVALID_ARGUMENT,
             "a color attribute needs a color grid (a name, or an index over all grids)");
    if (color && scalar)
        fail(SVDAG_ERR_INVALID_ARGUMENT,
             "a color grid and a scalar grid were both given; a file holds one attribute stream");
    if (o.depth != 0 && (o.depth < 2 || o.depth > 21))
        fail(SVDAG_ERR_INVALID_ARGUMENT, "depth must be 0 (fit) or 2..21");
    if (!std::isfinite(o.threshold)) fail(SVDAG_ERR_INVALID_ARGUMENT, "threshold must be finite");
}

SVDAG_VDB_API svdag_result svdag_vdb_to_svdag(const char *in_path, const char *out_path,
                                              const svdag_vdb_to_svdag_options *options,
                                              svdag_vdb_convert_stats *out_stats,
                                              svdag_error *out_error) {
    if (out_stats) std::memset(out_stats, 0, sizeof *out_stats);
    return guarded(out_error, "converting to svdag", [&] {
        const svdag_vdb_to_svdag_options o = options_in(options, "svdag_vdb_to_svdag_options");
        check_to_svdag(in_path, out_path, o);
        if (sniff_file(in_path) == FileKind::OpenVDB)
            openvdb_to_svdag(in_path, out_path, o, out_stats);
        else
            nanovdb_to_svdag(in_path, out_path, o, out_stats);
    });
}

SVDAG_VDB_API svdag_result svdag_vdb_nanovdb_to_svdag(const char *in_path, const char *out_path,
                                                      const svdag_vdb_to_svdag_options *options,
                                                      svdag_vdb_convert_stats *out_stats,
                                                      svdag_error *out_error) {
    if (out_stats) std::memset(out_stats, 0, sizeof *out_stats);
    return guarded(out_error, "converting to svdag", [&] {
        const svdag_vdb_to_svdag_options o = options_in(options, "svdag_vdb_to_svdag_options");
        check_to_svdag(in_path, out_path, o);
        if (sniff_file(in_path) != FileKind::NanoVDB)
            fail(SVDAG_ERR_MALFORMED, std::string(in_path) + ": not a NanoVDB file");
        nanovdb_to_svdag(in_path, out_path, o, out_stats);
    });
}

static void check_to_vdb(const char *out_path, const svdag_vdb_from_svdag_options &o) {
    if (!out_path) fail(SVDAG_ERR_INVALID_ARGUMENT, "an output path is required");
    if (o.topology < SVDAG_VDB_TOPOLOGY_BOOL || o.topology > SVDAG_VDB_TOPOLOGY_MASK)
        fail(SVDAG_ERR_INVALID_ARGUMENT, "unknown topology grid type");
    if (o.compression < SVDAG_VDB_COMPRESSION_DEFAULT ||
        o.compression > SVDAG_VDB_COMPRESSION_BLOSC)
        fail(SVDAG_ERR_INVALID_ARGUMENT, "unknown compression");
}

SVDAG_VDB_API svdag_result svdag_vdb_from_svdag_file(const char *in_path, const char *out_path,
                                                     const svdag_vdb_from_svdag_options *options,
                                                     svdag_vdb_convert_stats *out_stats,
                                                     svdag_error *out_error) {
    if (out_stats) std::memset(out_stats, 0, sizeof *out_stats);
    return guarded(out_error, "converting to OpenVDB", [&] {
        const svdag_vdb_from_svdag_options o = options_in(options, "svdag_vdb_from_svdag_options");
        if (!in_path) fail(SVDAG_ERR_INVALID_ARGUMENT, "an input path is required");
        check_to_vdb(out_path, o);
        const double start = now_seconds();
        svdag_reader *reader = nullptr;
        svdag_error error;
        std::memset(&error, 0, sizeof error);
        // Read, not mapped: a file changed by another program while it is
        // converted must not be able to crash the conversion (svdag.h,
        // svdag_reader_open_mmap).
        const svdag_result r = svdag_reader_open_file(in_path, nullptr, &reader, &error);
        if (r != SVDAG_OK) fail_svdag(r, &error, in_path);
        const double read = now_seconds() - start;
        try {
            reader_to_openvdb(reader, out_path, o, out_stats);
        } catch (...) {
            svdag_reader_close(reader);
            throw;
        }
        svdag_reader_close(reader);
        if (out_stats) {
            out_stats->read_seconds += read;
            out_stats->total_seconds = now_seconds() - start;
        }
    });
}

SVDAG_VDB_API svdag_result svdag_vdb_from_reader(const svdag_reader *reader, const char *out_path,
                                                 const svdag_vdb_from_svdag_options *options,
                                                 svdag_vdb_convert_stats *out_stats,
                                                 svdag_error *out_error) {
    if (out_stats) std::memset(out_stats, 0, sizeof *out_stats);
    return guarded(out_error, "converting to OpenVDB", [&] {
        const svdag_vdb_from_svdag_options o = options_in(options, "svdag_vdb_from_svdag_options");
        if (!reader) fail(SVDAG_ERR_INVALID_ARGUMENT, "a reader is required");
        if (!svdag_reader_is_complete(reader))
            fail(SVDAG_ERR_INVALID_ARGUMENT, "the reader has not received the whole file");
        check_to_vdb(out_path, o);
        const double start = now_seconds();
        reader_to_openvdb(reader, out_path, o, out_stats);
        if (out_stats) out_stats->total_seconds = now_seconds() - start;
    });
}

} // extern "C"
