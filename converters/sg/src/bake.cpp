// bake.cpp - svdag_sg_bake: voxelize (svdag_mesh, geometry only), find each
// voxel's surface point, path trace its light field pass by pass, and bake
// the illumination-weighted environment visibility.
#include <algorithm>
#include <chrono>
#include <cstring>
#include <memory>
#include <new>

#include "env_map.hpp"
#include "light_field.hpp"
#include "tracer.hpp"

using namespace svdag_sg_impl;

namespace {

double now() {
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch())
        .count();
}

struct VoxelSink {
    std::vector<uint32_t> xyz;
};

int collect_voxels(void *user, uint32_t part, const uint32_t *xyz, const uint8_t *attributes,
                   size_t count) {
    (void)part;
    (void)attributes;
    VoxelSink *s = static_cast<VoxelSink *>(user);
    try {
        s->xyz.insert(s->xyz.end(), xyz, xyz + count * 3);
    } catch (const std::bad_alloc &) { return 1; }
    return 0;
}

struct Progress {
    const svdag_sg_bake_options &o;
    void operator()(const char *stage, uint64_t done, uint64_t total) const {
        if (o.progress) o.progress(o.progress_user, stage, done, total);
    }
};

// Spherical Fibonacci directions: nearly uniform, the same for every voxel.
std::vector<Vec3> fibonacci_sphere(uint32_t count) {
    std::vector<Vec3> d(count);
    const double golden = (1.0 + std::sqrt(5.0)) / 2.0;
    for (uint32_t i = 0; i < count; i++) {
        double z = 1.0 - (2.0 * i + 1.0) / count;
        double r = std::sqrt(std::max(0.0, 1.0 - z * z));
        double phi = 2.0 * 3.14159265358979323846 * std::fmod(i / golden, 1.0);
        d[i] = Vec3(float(r * std::cos(phi)), float(z), float(r * std::sin(phi)));
    }
    return d;
}

} // namespace

namespace svdag_sg_impl {

MaterialOverride material_override_of(const svdag_sg_bake_options &o) {
    MaterialOverride m;
    m.roughness = o.override_roughness != 0;
    m.roughness_value = std::min(std::max(o.roughness, 0.0f), 1.0f);
    m.metallic = o.override_metallic != 0;
    m.metallic_value = std::min(std::max(o.metallic, 0.0f), 1.0f);
    m.base_color = o.override_base_color != 0;
    m.base_color_value = Vec3(std::max(o.base_color[0], 0.0f), std::max(o.base_color[1], 0.0f),
                              std::max(o.base_color[2], 0.0f));
    return m;
}

// A mesh needs real materials to be lit meaningfully: refuse the
// placeholder of a file without any unless the caller chose a material.
svdag_result check_materials(const svdag_mesh_scene *scene, const svdag_sg_bake_options &o,
                             svdag_error *error) {
    svdag_mesh_scene_info info;
    svdag_mesh_scene_get_info(scene, &info);
    if (info.is_point_cloud || info.mesh_count == 0)
        return fail(error, SVDAG_ERR_INVALID_ARGUMENT,
                    "a point cloud has no surface to light: give a mesh");
    if (o.override_roughness) return SVDAG_OK;
    for (uint32_t m = 0; m < info.mesh_count; m++) {
        svdag_mesh_geometry g;
        svdag_mesh_material_info mat;
        if (svdag_mesh_get_geometry(scene, m, &g) ||
            svdag_mesh_get_material(scene, g.material, &mat))
            return fail(error, SVDAG_ERR_INVALID_ARGUMENT, "mesh %u has no readable material", m);
        if (!mat.from_source)
            return fail(error, SVDAG_ERR_INVALID_ARGUMENT,
                        "the mesh has no materials (no MTL or material list): choose one with a "
                        "roughness (and optionally metallic, base color or texture) to bake it");
    }
    return SVDAG_OK;
}

} // namespace svdag_sg_impl

extern "C" svdag_result svdag_sg_bake(const svdag_mesh_scene *scene, const svdag_sg_env *env,
                                      const svdag_sg_bake_options *options,
                                      svdag_sg_light_field **out, svdag_sg_bake_stats *out_stats,
                                      svdag_error *error) {
    if (!scene || !env || !out) return fail(error, SVDAG_ERR_INVALID_ARGUMENT, "NULL argument");
    *out = nullptr;
    svdag_sg_bake_options o;
    svdag_result valid = options_in(options, o, "svdag_sg_bake_options", error);
    if (valid) return valid;
    if (!o.depth) o.depth = 7;
    if (!o.directions) o.directions = 16;
    if (!o.samples) o.samples = 4;
    if (!o.diffuse_samples) o.diffuse_samples = 64;
    if (!o.passes) o.passes = o.time_limit > 0 ? 1024 : 1;
    if (!o.bounces) o.bounces = 1;
    if (!o.visibility_samples) o.visibility_samples = 512;
    if (o.depth < 2 || o.depth > 12)
        return fail(error, SVDAG_ERR_INVALID_ARGUMENT,
                    "depth %u outside 2..12 (grids up to 4096^3)", o.depth);
    if (o.directions < 2 || o.directions > 64)
        return fail(error, SVDAG_ERR_INVALID_ARGUMENT, "direction map %u x %u outside 2..64",
                    o.directions, o.directions);
    if (o.samples > 65536 || o.diffuse_samples > 1048576 || o.visibility_samples > 65536 ||
        o.bounces > 16 || !(o.time_limit >= 0))
        return fail(error, SVDAG_ERR_INVALID_ARGUMENT, "sample counts or bounces out of range");
    svdag_result r = check_materials(scene, o, error);
    if (r) return r;
    Progress progress{o};
    svdag_sg_bake_stats stats{};
    double t_start = now();
    std::unique_ptr<svdag_sg_light_field> lf;
    try {
        lf.reset(new svdag_sg_light_field);
        // 1. The voxels, exactly as svdag_mesh_build sets them.
        progress("voxelize", 0, 1);
        svdag_mesh_voxelize_options vo;
        svdag_mesh_voxelize_options_init(&vo);
        vo.depth = o.depth;
        vo.parts = SVDAG_MESH_PARTS_NONE;
        vo.geometry_only = 1;
        vo.thread_count = o.thread_count;
        VoxelSink sink;
        svdag_mesh_stats ms{};
        r = svdag_mesh_voxelize(scene, &vo, collect_voxels, &sink, &ms, error);
        if (r) return r;
        progress("voxelize", 1, 1);
        stats.seconds_voxelize = now() - t_start;
        lf->depth = o.depth;
        lf->directions = o.directions;
        lf->voxel_count = sink.xyz.size() / 3;
        for (int k = 0; k < 3; k++) lf->world_min[k] = ms.world_min[k];
        lf->voxel_size = ms.voxel_size;
        lf->xyz = std::move(sink.xyz);
        lf->samples = o.samples;
        lf->diffuse_samples = o.diffuse_samples;
        lf->bounces = o.direct_only ? 0 : o.bounces;
        lf->seed = o.seed;
        lf->oct.reset(o.directions);
        const uint64_t n = lf->voxel_count;
        if (n == 0)
            return fail(error, SVDAG_ERR_NOT_FOUND, "the mesh sets no voxel at this resolution");
        stats.voxel_count = n;

        Tracer tracer(scene, &env->map, material_override_of(o), lf->bounces, float(ms.voxel_size));
        r = tracer.init(error);
        if (r) return r;

        // 2. Surface points: the closest within the voxel's circumsphere
        // (the voxelizer set the voxel because a triangle touches its box),
        // else within four voxels.
        lf->surfaces.resize(size_t(n));
        std::vector<Surface> surfaces(static_cast<size_t>(n));
        std::vector<uint8_t> fallback(size_t(n), 0);
        parallel_for(
            n, o.thread_count, 256,
            [&](uint64_t v) {
                double c[3];
                for (int k = 0; k < 3; k++)
                    c[k] = lf->world_min[k] + (lf->xyz[v * 3 + k] + 0.5) * lf->voxel_size;
                Surface s;
                bool found = tracer.closest_surface(c, lf->voxel_size * 0.8661, &s);
                if (!found) {
                    fallback[v] = 1;
                    found = tracer.closest_surface(c, lf->voxel_size * 4.0, &s);
                }
                if (!found) {
                    s.p = Vec3(float(c[0]), float(c[1]), float(c[2]));
                    s.n = s.ng = Vec3(0, 1, 0);
                }
                surfaces[v] = s;
                svdag_sg_surface &out_s = lf->surfaces[v];
                const Vec3 *src[4] = {&s.p, &s.n, &s.ng, &s.base_color};
                float *dst[4] = {out_s.position, out_s.normal, out_s.geometric_normal,
                                 out_s.base_color};
                for (int a = 0; a < 4; a++) {
                    dst[a][0] = src[a]->x;
                    dst[a][1] = src[a]->y;
                    dst[a][2] = src[a]->z;
                }
                out_s.roughness = s.roughness;
                out_s.metallic = s.metallic;
            },
            [&](uint64_t done) { progress("surface", done, n); });
        for (uint8_t f : fallback) stats.fallback_voxels += f;

        // 3. The light field, pass by pass: per voxel the diffuse part
        // (view independent) and per texel the specular part, each texel's
        // direction jittered within it, below the surface mirrored.
        const uint32_t texels = lf->texel_count();
        std::vector<float> specular(size_t(n) * texels * 3, 0.0f);
        std::vector<float> diffuse(size_t(n) * 3, 0.0f);
        double t_lf = now();
        uint32_t passes = 0;
        for (uint32_t pass = 0; pass < o.passes; pass++) {
            parallel_for(
                n, o.thread_count, 16,
                [&](uint64_t v) {
                    const Surface &s = surfaces[v];
                    Rng rng(stream_key(o.seed, v, pass, 1));
                    Vec3 d;
                    for (uint32_t i = 0; i < o.diffuse_samples; i++) d += tracer.diffuse(s, rng);
                    float *dv = &diffuse[size_t(v) * 3];
                    dv[0] += d.x;
                    dv[1] += d.y;
                    dv[2] += d.z;
                    float *sv = &specular[size_t(v) * texels * 3];
                    for (uint32_t t = 0; t < texels; t++) {
                        Vec3 sum;
                        for (uint32_t i = 0; i < o.samples; i++) {
                            float u1 = rng.uniform(), u2 = rng.uniform();
                            Vec3 wo = mirror_into_hemisphere(lf->oct.jittered(t, u1, u2), s.n);
                            sum += tracer.specular(s, wo, rng);
                        }
                        sv[t * 3] += sum.x;
                        sv[t * 3 + 1] += sum.y;
                        sv[t * 3 + 2] += sum.z;
                    }
                },
                [&](uint64_t done) {
                    progress("light field", uint64_t(pass) * n + done, uint64_t(o.passes) * n);
                });
            passes = pass + 1;
            if (o.time_limit > 0 && now() - t_lf >= o.time_limit) break;
        }
        lf->passes = passes;
        stats.passes = passes;
        stats.paths = uint64_t(passes) * n * (o.diffuse_samples + uint64_t(texels) * o.samples);
        lf->radiance.resize(size_t(n) * texels * 3);
        float inv_d = 1.0f / float(uint64_t(passes) * o.diffuse_samples);
        float inv_s = 1.0f / float(uint64_t(passes) * o.samples);
        for (uint64_t v = 0; v < n; v++)
            for (uint32_t t = 0; t < texels; t++)
                for (int c = 0; c < 3; c++) {
                    size_t i = (size_t(v) * texels + t) * 3 + size_t(c);
                    float value = diffuse[size_t(v) * 3 + size_t(c)] * inv_d + specular[i] * inv_s;
                    lf->radiance[i] = std::isfinite(value) && value > 0 ? value : 0.0f;
                }
        stats.seconds_light_field = now() - t_lf;

        // 4. Illumination-weighted environment visibility: per texel
        // direction w, sum_j K(w_j, w) L(w_j) vis(w_j) / sum_j K(w_j, w) L(w_j)
        // over fixed sphere directions w_j, K the normalized SG kernel of
        // sharpness kVisibilitySharpness, L the environment's luminance
        // (pre-convolved at the sharpest level), vis 0 below the surface or
        // where the mesh is in the way: the ratio of the pre-convolved
        // environment with and without local occlusion.
        if (!o.no_visibility) {
            double t_vis = now();
            const uint32_t m = o.visibility_samples;
            std::vector<Vec3> dirs = fibonacci_sphere(m);
            std::vector<float> weight(size_t(m) * texels), den(texels, 0.0f);
            for (uint32_t j = 0; j < m; j++) {
                float l = luminance(env->map.preconvolved(dirs[j], EnvMap::kMaxSharpness));
                for (uint32_t t = 0; t < texels; t++) {
                    float k = std::exp(kVisibilitySharpness *
                                       (dot(dirs[j], lf->oct.direction(t)) - 1.0f));
                    weight[size_t(j) * texels + t] = k * l;
                    den[t] += k * l;
                }
            }
            lf->visibility.assign(size_t(n) * texels, 0.0f);
            lf->visibility_samples = m;
            lf->visibility_sharpness = kVisibilitySharpness;
            parallel_for(
                n, o.thread_count, 16,
                [&](uint64_t v) {
                    const Surface &s = surfaces[v];
                    float *out_v = &lf->visibility[size_t(v) * texels];
                    for (uint32_t j = 0; j < m; j++) {
                        if (!tracer.unoccluded(s, dirs[j])) continue;
                        const float *w = &weight[size_t(j) * texels];
                        for (uint32_t t = 0; t < texels; t++) out_v[t] += w[t];
                    }
                    for (uint32_t t = 0; t < texels; t++)
                        out_v[t] =
                            den[t] > 0 ? std::min(std::max(out_v[t] / den[t], 0.0f), 1.0f) : 0.0f;
                },
                [&](uint64_t done) { progress("visibility", done, n); });
            stats.paths += n * m;
            stats.seconds_visibility = now() - t_vis;
        }
        stats.rays = tracer.ray_count();
    } catch (const std::bad_alloc &) {
        return fail(error, SVDAG_ERR_OUT_OF_MEMORY, "out of memory while baking");
    }
    stats.seconds_total = now() - t_start;
    if (out_stats) *out_stats = stats;
    *out = lf.release();
    return SVDAG_OK;
}
