// api.cpp - the C entry points of svdag_sg_pipeline.h for environment maps
// and the reference tracer (the bake, fit, streams and files have their own).
#include <cstring>
#include <memory>
#include <new>

#include "env_map.hpp"
#include "light_field.hpp"
#include "tracer.hpp"

struct svdag_sg_tracer {
    std::unique_ptr<svdag_sg_impl::Tracer> tracer;
};

using namespace svdag_sg_impl;

namespace svdag_sg_impl {
MaterialOverride material_override_of(const svdag_sg_bake_options &o);
svdag_result check_materials(const svdag_mesh_scene *scene, const svdag_sg_bake_options &o,
                             svdag_error *error);
} // namespace svdag_sg_impl

extern "C" svdag_result svdag_sg_env_load(const char *path, const svdag_sg_env_options *options,
                                          svdag_sg_env **out, svdag_error *error) {
    if (!path || !out) return fail(error, SVDAG_ERR_INVALID_ARGUMENT, "NULL argument");
    *out = nullptr;
    svdag_sg_env_options o;
    svdag_result valid = options_in(options, o, "svdag_sg_env_options", error);
    if (valid) return valid;
    std::unique_ptr<svdag_sg_env> env(new (std::nothrow) svdag_sg_env);
    if (!env) return fail(error, SVDAG_ERR_OUT_OF_MEMORY, "out of memory");
    try {
        svdag_result r = env->map.load(path, o.rotation_degrees, o.intensity, o.max_texels, error);
        if (r) return r;
    } catch (const std::bad_alloc &) {
        return fail(error, SVDAG_ERR_OUT_OF_MEMORY, "%s: out of memory", path);
    }
    *out = env.release();
    return SVDAG_OK;
}

extern "C" svdag_result svdag_sg_env_create(uint32_t width, uint32_t height, const float *rgb,
                                            const svdag_sg_env_options *options, svdag_sg_env **out,
                                            svdag_error *error) {
    if (!rgb || !out) return fail(error, SVDAG_ERR_INVALID_ARGUMENT, "NULL argument");
    *out = nullptr;
    if (width != 2 * height || height == 0)
        return fail(error, SVDAG_ERR_INVALID_ARGUMENT, "%u x %u is not a 2:1 map", width, height);
    svdag_sg_env_options o;
    svdag_result valid = options_in(options, o, "svdag_sg_env_options", error);
    if (valid) return valid;
    std::unique_ptr<svdag_sg_env> env(new (std::nothrow) svdag_sg_env);
    if (!env) return fail(error, SVDAG_ERR_OUT_OF_MEMORY, "out of memory");
    try {
        std::vector<float> data(rgb, rgb + size_t(width) * height * 3);
        float scale = o.intensity > 0 ? o.intensity : 1.0f;
        for (float &v : data) {
            if (!std::isfinite(v))
                return fail(error, SVDAG_ERR_INVALID_ARGUMENT, "non-finite texel");
            v *= scale;
        }
        svdag_result r = env->map.set(width, height, std::move(data), o.rotation_degrees, error);
        if (r) return r;
    } catch (const std::bad_alloc &) {
        return fail(error, SVDAG_ERR_OUT_OF_MEMORY, "out of memory");
    }
    *out = env.release();
    return SVDAG_OK;
}

extern "C" void svdag_sg_env_destroy(svdag_sg_env *env) { delete env; }

extern "C" void svdag_sg_env_get_info(const svdag_sg_env *env, svdag_sg_env_info *out) {
    std::memset(out, 0, sizeof *out);
    if (!env) return;
    out->width = env->map.width();
    out->height = env->map.height();
    out->clamped_count = env->map.clamped_count();
    Vec3 m = env->map.mean();
    out->mean[0] = m.x;
    out->mean[1] = m.y;
    out->mean[2] = m.z;
    out->max_luminance = env->map.max_luminance();
}

extern "C" void svdag_sg_env_radiance(const svdag_sg_env *env, const float direction[3],
                                      float out_rgb[3]) {
    Vec3 c = env->map.radiance(normalize(Vec3(direction)));
    out_rgb[0] = c.x;
    out_rgb[1] = c.y;
    out_rgb[2] = c.z;
}

extern "C" void svdag_sg_env_preconvolved(const svdag_sg_env *env, const float direction[3],
                                          float sharpness, float out_rgb[3]) {
    Vec3 c = env->map.preconvolved(normalize(Vec3(direction)), sharpness);
    out_rgb[0] = c.x;
    out_rgb[1] = c.y;
    out_rgb[2] = c.z;
}

extern "C" svdag_result svdag_sg_tracer_create(const svdag_mesh_scene *scene,
                                               const svdag_sg_env *env,
                                               const svdag_sg_bake_options *options,
                                               double texture_footprint, svdag_sg_tracer **out,
                                               svdag_error *error) {
    if (!scene || !env || !out) return fail(error, SVDAG_ERR_INVALID_ARGUMENT, "NULL argument");
    *out = nullptr;
    svdag_sg_bake_options o;
    svdag_result r = options_in(options, o, "svdag_sg_bake_options", error);
    if (r) return r;
    if (!o.bounces) o.bounces = 1;
    r = check_materials(scene, o, error);
    if (r) return r;
    std::unique_ptr<svdag_sg_tracer> t(new (std::nothrow) svdag_sg_tracer);
    if (!t) return fail(error, SVDAG_ERR_OUT_OF_MEMORY, "out of memory");
    try {
        float footprint = texture_footprint > 0 && std::isfinite(texture_footprint)
                              ? float(texture_footprint)
                              : 0.0f;
        t->tracer.reset(new Tracer(scene, &env->map, material_override_of(o),
                                   o.direct_only ? 0 : o.bounces, footprint));
        r = t->tracer->init(error);
        if (r) return r;
    } catch (const std::bad_alloc &) {
        return fail(error, SVDAG_ERR_OUT_OF_MEMORY, "out of memory");
    }
    *out = t.release();
    return SVDAG_OK;
}

extern "C" void svdag_sg_tracer_destroy(svdag_sg_tracer *tracer) { delete tracer; }

namespace {

Surface surface_of(const svdag_sg_surface &s) {
    Surface o;
    o.p = Vec3(s.position);
    o.n = normalize(Vec3(s.normal));
    o.ng = normalize(Vec3(s.geometric_normal));
    o.base_color = Vec3(s.base_color);
    o.roughness = s.roughness;
    o.metallic = s.metallic;
    return o;
}

} // namespace

extern "C" svdag_result svdag_sg_tracer_voxel_surface(const svdag_sg_tracer *t,
                                                      const double center[3], double voxel_size,
                                                      svdag_sg_surface *out) {
    if (!t || !out) return SVDAG_ERR_INVALID_ARGUMENT;
    Surface s;
    if (!t->tracer->closest_surface(center, voxel_size * 0.8661, &s) &&
        !t->tracer->closest_surface(center, voxel_size * 4.0, &s))
        return SVDAG_ERR_NOT_FOUND;
    const Vec3 *src[4] = {&s.p, &s.n, &s.ng, &s.base_color};
    float *dst[4] = {out->position, out->normal, out->geometric_normal, out->base_color};
    for (int a = 0; a < 4; a++) {
        dst[a][0] = src[a]->x;
        dst[a][1] = src[a]->y;
        dst[a][2] = src[a]->z;
    }
    out->roughness = s.roughness;
    out->metallic = s.metallic;
    return SVDAG_OK;
}

extern "C" void svdag_sg_tracer_diffuse(const svdag_sg_tracer *t, const svdag_sg_surface *surface,
                                        uint32_t samples, uint64_t seed, float out_rgb[3]) {
    Surface s = surface_of(*surface);
    Rng rng(stream_key(seed, 0, 0, 7));
    if (samples == 0) samples = 1;
    Vec3 d;
    for (uint32_t i = 0; i < samples; i++) d += t->tracer->diffuse(s, rng);
    d = d * (1.0f / float(samples));
    out_rgb[0] = d.x;
    out_rgb[1] = d.y;
    out_rgb[2] = d.z;
}

extern "C" void svdag_sg_tracer_specular(const svdag_sg_tracer *t, const svdag_sg_surface *surface,
                                         const float direction[3], uint32_t samples, uint64_t seed,
                                         float out_rgb[3]) {
    Surface s = surface_of(*surface);
    Vec3 wo = mirror_into_hemisphere(normalize(Vec3(direction)), s.n);
    Rng rng(stream_key(seed, 0, 0, 8));
    if (samples == 0) samples = 1;
    Vec3 sp;
    for (uint32_t i = 0; i < samples; i++) sp += t->tracer->specular(s, wo, rng);
    sp = sp * (1.0f / float(samples));
    out_rgb[0] = sp.x;
    out_rgb[1] = sp.y;
    out_rgb[2] = sp.z;
}

extern "C" int svdag_sg_tracer_trace(const svdag_sg_tracer *t, const double origin[3],
                                     const double direction[3], uint32_t samples, uint64_t seed,
                                     float out_rgb[3]) {
    Vec3 o{float(origin[0]), float(origin[1]), float(origin[2])};
    Vec3 d = normalize(Vec3(float(direction[0]), float(direction[1]), float(direction[2])));
    Rng rng(stream_key(seed, 0, 0, 9));
    if (samples == 0) samples = 1;
    Vec3 sum;
    bool hit = false;
    for (uint32_t i = 0; i < samples; i++) sum += t->tracer->primary(o, d, rng, &hit);
    Vec3 l = sum * (1.0f / float(samples));
    out_rgb[0] = l.x;
    out_rgb[1] = l.y;
    out_rgb[2] = l.z;
    return hit ? 1 : 0;
}
