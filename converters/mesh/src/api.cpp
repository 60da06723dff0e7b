// api.cpp - the C interface of svdag_mesh (include/svdag_mesh.h): loading
// dispatch, scene information, and the builder set-up around the voxelizer.
#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstring>
#include <new>
#include <string>

#include "scene.hpp"
#include "svdag_mesh.h"
#include "voxelize.hpp"

namespace svdag_mesh_impl {

svdag_result fail(svdag_error *error, svdag_result result, const char *format, ...) {
    if (error) {
        error->result = result;
        error->rule[0] = '\0';
        error->offset = UINT64_MAX;
        va_list args;
        va_start(args, format);
        std::vsnprintf(error->message, sizeof error->message, format, args);
        va_end(args);
    }
    return result;
}

void compute_bounds(svdag_mesh_scene &scene) {
    double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    auto add = [&](const float *p) {
        for (int k = 0; k < 3; k++) {
            lo[k] = std::min(lo[k], double(p[k]));
            hi[k] = std::max(hi[k], double(p[k]));
        }
    };
    if (scene.is_point_cloud) {
        for (size_t i = 0; i + 2 < scene.points.positions.size(); i += 3)
            add(&scene.points.positions[i]);
    } else {
        for (const Mesh &m : scene.meshes)
            for (uint32_t i : m.indices) add(&m.positions[size_t(i) * 3]);
    }
    for (int k = 0; k < 3; k++) {
        scene.bounds_min[k] = std::isfinite(lo[k]) ? lo[k] : 0;
        scene.bounds_max[k] = std::isfinite(hi[k]) ? hi[k] : 0;
    }
}

} // namespace svdag_mesh_impl

using namespace svdag_mesh_impl;

// A double count as a uint64_t, UINT64_MAX when it does not fit.
static uint64_t saturate(double v) {
    if (!(v > 0)) return 0;
    return v >= 1.8e19 ? UINT64_MAX : uint64_t(v);
}

static std::string bytes_text(double bytes) {
    char text[48];
    if (bytes >= 1099511627776.0)
        std::snprintf(text, sizeof text, "%.3g TiB", bytes / 1099511627776.0);
    else if (bytes >= 1073741824.0)
        std::snprintf(text, sizeof text, "%.3g GiB", bytes / 1073741824.0);
    else
        std::snprintf(text, sizeof text, "%.3g MiB", bytes / 1048576.0);
    return text;
}

// Refuses work whose estimate is above max_memory before any of it starts.
static svdag_result check_estimate(const svdag_mesh_scene &scene,
                                   const svdag_mesh_voxelize_options &o, svdag_error *error) {
    const uint64_t limit = memory_limit(o.max_memory);
    if (limit == UINT64_MAX) return SVDAG_OK;
    WorkEstimate w = estimate_work(scene, o);
    if (w.bytes <= double(limit)) return SVDAG_OK;
    return fail(
        error, SVDAG_ERR_LIMIT_EXCEEDED,
        "voxelizing at %u^3 needs about %.3g voxels and %s of memory, above the limit of %s "
        "(max_memory); use a lower resolution or raise the limit",
        1u << (o.depth ? o.depth : 10), w.voxels, bytes_text(w.bytes).c_str(),
        bytes_text(double(limit)).c_str());
}

// The caller's options in this library's layout, by svdag.h's rule
// ("Growable structs"): NULL gives every default.
template <class Options>
static svdag_result options_in(const Options *user, Options &out, const char *type,
                               svdag_error *error) {
    // The options of 1.0 are the whole structs of this header.
    svdag_result r = svdag_options_copy_in(user, sizeof out, sizeof out, &out);
    if (r == SVDAG_ERR_INVALID_ARGUMENT)
        return fail(error, r, "%s.struct_size is %u, not set (%s_init)", type,
                    unsigned(user->struct_size), type);
    if (r) return fail(error, r, "%s of a later version sets options this library lacks", type);
    return SVDAG_OK;
}

static std::string lower_extension(const char *path) {
    const char *dot = std::strrchr(path, '.');
    const char *slash = std::strrchr(path, '/');
    if (!dot || (slash && dot < slash)) return std::string();
    std::string e(dot + 1);
    for (char &c : e) c = char(std::tolower(static_cast<unsigned char>(c)));
    return e;
}

extern "C" svdag_result svdag_mesh_load(const char *path, const svdag_mesh_load_options *options,
                                        svdag_mesh_scene **out_scene, svdag_error *out_error) {
    if (!path || !out_scene) return fail(out_error, SVDAG_ERR_INVALID_ARGUMENT, "NULL argument");
    *out_scene = nullptr;
    svdag_mesh_load_options o;
    svdag_result valid = options_in(options, o, "svdag_mesh_load_options", out_error);
    if (valid) return valid;
    // Assimp reports a missing file as a parse failure; say what it is.
    FILE *f = std::fopen(path, "rb");
    if (!f) return fail(out_error, SVDAG_ERR_IO, "%s: cannot open: %s", path, std::strerror(errno));
    std::fclose(f);
    svdag_mesh_scene *scene = new (std::nothrow) svdag_mesh_scene;
    if (!scene) return fail(out_error, SVDAG_ERR_OUT_OF_MEMORY, "out of memory");
    svdag_result r = SVDAG_OK;
    try {
        // PLY is read here, points and meshes (Assimp's PLY reader trusts
        // the file); the other formats through Assimp.
        if (lower_extension(path) == "ply")
            r = load_ply(path, o, *scene, out_error);
        else
            r = load_with_assimp(path, o, *scene, out_error);
        if (r == SVDAG_OK) compute_bounds(*scene);
    } catch (const std::bad_alloc &) {
        r = fail(out_error, SVDAG_ERR_OUT_OF_MEMORY, "%s: out of memory while loading", path);
    } catch (...) {
        // Not a text for the user: the file made a reader fail unexpectedly.
        r = fail(out_error, SVDAG_ERR_MALFORMED,
                 "%s: the file could not be read (a reader failed on its content)", path);
    }
    if (r) {
        delete scene;
        return r;
    }
    *out_scene = scene;
    return SVDAG_OK;
}

extern "C" void svdag_mesh_scene_destroy(svdag_mesh_scene *scene) { delete scene; }

extern "C" void svdag_mesh_scene_get_info(const svdag_mesh_scene *scene,
                                          svdag_mesh_scene_info *out) {
    std::memset(out, 0, sizeof *out);
    if (!scene) return;
    out->is_point_cloud = scene->is_point_cloud;
    out->point_count = scene->points.positions.size() / 3;
    for (const Mesh &m : scene->meshes) out->triangle_count += m.indices.size() / 3;
    out->degenerate_count = scene->degenerate_count;
    out->mesh_count = uint32_t(scene->meshes.size());
    out->material_count = uint32_t(scene->materials.size());
    out->texture_count = uint32_t(scene->textures.size());
    out->missing_texture_count = scene->missing_texture_count;
    for (int k = 0; k < 3; k++) {
        out->bounds_min[k] = scene->bounds_min[k];
        out->bounds_max[k] = scene->bounds_max[k];
    }
}

extern "C" uint32_t svdag_mesh_warning_count(const svdag_mesh_scene *scene) {
    return scene ? uint32_t(scene->warnings.size()) : 0;
}

extern "C" const char *svdag_mesh_warning(const svdag_mesh_scene *scene, uint32_t index) {
    if (!scene || index >= scene->warnings.size()) return "";
    return scene->warnings[index].c_str();
}

extern "C" uint32_t svdag_mesh_attribute_size(const svdag_mesh_voxelize_options *options) {
    svdag_mesh_voxelize_options o;
    if (options_in(options, o, "svdag_mesh_voxelize_options", nullptr) || o.geometry_only) return 0;
    return o.normals ? 6 : 3;
}

extern "C" uint32_t svdag_mesh_part_count(const svdag_mesh_scene *scene, svdag_mesh_parts mode) {
    if (!scene) return 0;
    try {
        return uint32_t(part_specs(*scene, mode).size());
    } catch (...) { return 0; }
}

extern "C" const char *svdag_mesh_part_name(const svdag_mesh_scene *scene, svdag_mesh_parts mode,
                                            uint32_t part) {
    if (!scene) return "";
    std::vector<PartSpec> specs;
    try {
        specs = part_specs(*scene, mode);
    } catch (...) { return ""; }
    if (part >= specs.size()) return "";
    // The names live in the scene (mesh and material names).
    if (mode == SVDAG_MESH_PARTS_PER_MESH && !scene->is_point_cloud)
        return scene->meshes[specs[part].meshes[0]].name.c_str();
    if (mode == SVDAG_MESH_PARTS_PER_MATERIAL && !scene->is_point_cloud)
        return scene->materials[scene->meshes[specs[part].meshes[0]].material].name.c_str();
    return "";
}

extern "C" svdag_result svdag_mesh_voxelize(const svdag_mesh_scene *scene,
                                            const svdag_mesh_voxelize_options *options,
                                            svdag_mesh_voxel_sink sink, void *sink_user,
                                            svdag_mesh_stats *out_stats, svdag_error *out_error) {
    if (!scene || !sink) return fail(out_error, SVDAG_ERR_INVALID_ARGUMENT, "NULL argument");
    if (out_stats) std::memset(out_stats, 0, sizeof *out_stats);
    svdag_mesh_voxelize_options o;
    svdag_result valid = options_in(options, o, "svdag_mesh_voxelize_options", out_error);
    if (valid) return valid;
    try {
        svdag_result r = check_estimate(*scene, o, out_error);
        if (r) return r;
        return voxelize_scene(*scene, o, sink, sink_user, out_stats, out_error);
    } catch (const std::bad_alloc &) {
        return fail(out_error, SVDAG_ERR_OUT_OF_MEMORY, "out of memory while voxelizing");
    } catch (...) {
        return fail(out_error, SVDAG_ERR_OUT_OF_MEMORY, "voxelizing failed unexpectedly");
    }
}

extern "C" svdag_result svdag_mesh_estimate_build(const svdag_mesh_scene *scene,
                                                  const svdag_mesh_voxelize_options *options,
                                                  svdag_mesh_estimate *out_estimate) {
    if (!scene || !out_estimate) return SVDAG_ERR_INVALID_ARGUMENT;
    svdag_mesh_voxelize_options o;
    svdag_result valid = options_in(options, o, "svdag_mesh_voxelize_options", nullptr);
    if (valid) return valid;
    try {
        WorkEstimate w = estimate_work(*scene, o);
        out_estimate->voxel_count = saturate(w.voxels);
        out_estimate->memory_bytes = saturate(w.bytes);
        return SVDAG_OK;
    } catch (...) { return SVDAG_ERR_OUT_OF_MEMORY; }
}

namespace {

struct BuilderSink {
    svdag_builder *builder;
    svdag_result result;
};

int add_to_builder(void *user, uint32_t part, const uint32_t *xyz, const uint8_t *attributes,
                   size_t count) {
    BuilderSink *s = static_cast<BuilderSink *>(user);
    s->result = svdag_builder_add_voxels(s->builder, part, xyz, attributes, count);
    return s->result != SVDAG_OK;
}

std::string number(double v) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.17g", v);
    return buf;
}

const char *parts_name(svdag_mesh_parts mode) {
    switch (mode) {
    case SVDAG_MESH_PARTS_PER_MESH: return "per-mesh";
    case SVDAG_MESH_PARTS_PER_MATERIAL: return "per-material";
    default: return "none";
    }
}

} // namespace

static svdag_result build_into_builder(const svdag_mesh_scene *scene,
                                       const svdag_mesh_voxelize_options *options,
                                       const svdag_builder_options *base, const char *source_name,
                                       svdag_builder **out_builder, svdag_mesh_stats *out_stats,
                                       svdag_error *out_error) {
    svdag_mesh_voxelize_options o;
    svdag_result valid = options_in(options, o, "svdag_mesh_voxelize_options", out_error);
    if (valid) return valid;
    if (!o.depth) o.depth = 10;
    svdag_result estimate = check_estimate(*scene, o, out_error);
    if (estimate) return estimate;
    // The caller's builder options by libsvdag's rule, read only as far as
    // the caller's struct_size (a plain copy of *base would read past an
    // older caller's struct). Their 1.0 size is the whole struct of svdag.h.
    svdag_builder_options bo;
    valid = options_in(base, bo, "svdag_builder_options", out_error);
    if (valid) return valid;
    bo.depth = o.depth;
    uint32_t attribute_size = svdag_mesh_attribute_size(&o);
    if (attribute_size == 0) {
        bo.attribute = svdag_attribute_format{0, SVDAG_CHANNEL_U8, SVDAG_SEMANTIC_GENERIC};
    } else if (o.normals) {
        // One attribute stream per builder: color and normal share it.
        bo.attribute = svdag_attribute_format{6, SVDAG_CHANNEL_U8, SVDAG_SEMANTIC_GENERIC};
    } else {
        bo.attribute = svdag_attribute_format{3, SVDAG_CHANNEL_U8,
                                              o.linear_colors ? SVDAG_SEMANTIC_COLOR_LINEAR
                                                              : SVDAG_SEMANTIC_COLOR_SRGB};
    }
    svdag_builder *builder = nullptr;
    svdag_result r = svdag_builder_create(&bo, &builder);
    if (r) return fail(out_error, r, "cannot create the builder: %s", svdag_result_string(r));
    std::vector<PartSpec> specs;
    try {
        specs = part_specs(*scene, scene->is_point_cloud ? SVDAG_MESH_PARTS_NONE : o.parts);
    } catch (const std::bad_alloc &) {
        svdag_builder_destroy(builder);
        return fail(out_error, SVDAG_ERR_OUT_OF_MEMORY, "out of memory");
    }
    for (uint32_t p = 0; p < specs.size() && !r; p++) {
        uint32_t d = o.depth;
        if (o.part_depths && p < o.part_depth_count && o.part_depths[p]) d = o.part_depths[p];
        uint32_t index = 0;
        r = svdag_builder_add_part(builder, std::min(d, o.depth), &index);
        if (!r && index != p) r = SVDAG_ERR_INVALID_ARGUMENT;
    }
    if (r) {
        svdag_builder_destroy(builder);
        return fail(out_error, r, "cannot add the parts: %s", svdag_result_string(r));
    }
    BuilderSink sink{builder, SVDAG_OK};
    svdag_mesh_stats stats{};
    r = svdag_mesh_voxelize(scene, &o, add_to_builder, &sink, &stats, out_error);
    if (r && sink.result)
        r = fail(out_error, sink.result, "the builder refused voxels: %s",
                 svdag_result_string(sink.result));
    if (!r) {
        // Metadata: placement (section 5.1 of the spec: the voxel center is at
        // its index coordinate), color encoding and how the parts were made.
        double vs = stats.voxel_size;
        std::string size = number(vs) + " " + number(vs) + " " + number(vs);
        std::string transform = number(vs) + " 0 0 0 0 " + number(vs) + " 0 0 0 0 " + number(vs) +
                                " 0 " + number(stats.world_min[0] + 0.5 * vs) + " " +
                                number(stats.world_min[1] + 0.5 * vs) + " " +
                                number(stats.world_min[2] + 0.5 * vs) + " 1";
        r = svdag_builder_set_metadata(builder, "svdag.voxel_size", size.c_str());
        if (!r) r = svdag_builder_set_metadata(builder, "svdag.transform", transform.c_str());
        if (!r && attribute_size)
            r = svdag_builder_set_metadata(builder, "svdag.color_space",
                                           o.linear_colors ? "linear" : "srgb");
        if (!r && source_name) r = svdag_builder_set_metadata(builder, "svdag.source", source_name);
        if (!r)
            r = svdag_builder_set_metadata(builder, "mesh.parts",
                                           scene->is_point_cloud ? "none" : parts_name(o.parts));
        if (!r && attribute_size) {
            std::string samples = std::to_string(o.samples ? o.samples : 4);
            r = svdag_builder_set_metadata(builder, "mesh.samples",
                                           scene->is_point_cloud ? "points averaged"
                                                                 : samples.c_str());
        }
        if (!r && o.normals)
            r = svdag_builder_set_metadata(
                builder, "mesh.attribute_layout",
                "r g b (color, 8-bit) nx ny nz (unit normal, (n + 1) / 2 * 255)");
        for (uint32_t p = 0; p < specs.size() && !r && specs.size() > 1; p++) {
            std::string key = "mesh.part." + std::to_string(p) + ".name";
            r = svdag_builder_set_metadata(builder, key.c_str(), specs[p].name.c_str());
        }
        if (r) r = fail(out_error, r, "cannot set metadata: %s", svdag_result_string(r));
    }
    if (out_stats) *out_stats = stats;
    if (r) {
        svdag_builder_destroy(builder);
        return r;
    }
    *out_builder = builder;
    return SVDAG_OK;
}

extern "C" svdag_result svdag_mesh_build(const svdag_mesh_scene *scene,
                                         const svdag_mesh_voxelize_options *options,
                                         const svdag_builder_options *base, const char *source_name,
                                         svdag_builder **out_builder, svdag_mesh_stats *out_stats,
                                         svdag_error *out_error) {
    if (!scene || !out_builder) return fail(out_error, SVDAG_ERR_INVALID_ARGUMENT, "NULL argument");
    *out_builder = nullptr;
    try {
        return build_into_builder(scene, options, base, source_name, out_builder, out_stats,
                                  out_error);
    } catch (const std::bad_alloc &) {
        return fail(out_error, SVDAG_ERR_OUT_OF_MEMORY, "out of memory while voxelizing");
    } catch (...) {
        return fail(out_error, SVDAG_ERR_OUT_OF_MEMORY, "voxelizing failed unexpectedly");
    }
}
