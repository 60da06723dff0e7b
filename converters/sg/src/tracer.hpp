// tracer.hpp - the path tracer behind the bake and the reference renders:
// an Embree scene of the mesh's triangles (world space), closest surface
// points of voxels, the material model (Lambert + GGX as glTF's
// metallic-roughness describes it) and the radiance estimators.
//
// Material model (the one of the glTF 2.0 specification's appendix B, in
// its common split form): f = c_diff / pi + D * V * F with
//   c_diff = base_color * (1 - metallic), f0 = mix(0.04, base_color, metallic),
//   alpha = roughness^2 (roughness clamped to >= 0.05), D = GGX (Trowbridge-
//   Reitz), V = height-correlated Smith visibility, F = Schlick's Fresnel.
// Surfaces other than the voxel's own are two-sided.
#pragma once

#include <embree3/rtcore.h>

#include <vector>

#include "common.hpp"
#include "env_map.hpp"
#include "svdag_mesh.h"
#include "svdag_sg_pipeline.h"

namespace svdag_sg_impl {

struct Surface {
    Vec3 p;          // position
    Vec3 n;          // unit shading normal
    Vec3 ng;         // unit geometric normal, on the side of n
    Vec3 base_color; // linear
    float roughness = 1, metallic = 0;
};

struct MaterialOverride {
    bool roughness = false, metallic = false, base_color = false;
    float roughness_value = 1, metallic_value = 0;
    Vec3 base_color_value;
};

class Tracer {
  public:
    // footprint: world size texture lookups are filtered to (the voxel).
    Tracer(const svdag_mesh_scene *scene, const EnvMap *env, const MaterialOverride &material,
           uint32_t bounces, float footprint);
    ~Tracer();
    Tracer(const Tracer &) = delete;
    Tracer &operator=(const Tracer &) = delete;
    svdag_result init(svdag_error *error);

    // The surface point closest to `center` within `radius`; false when
    // none is (the voxel then has no surface: cannot happen for voxels the
    // voxelizer set, up to rounding).
    bool closest_surface(const double center[3], double radius, Surface *out) const;

    // Radiance leaving s toward wo (unit, mirrored into the upper
    // hemisphere of s.n by the caller): the diffuse part (view independent)
    // and the specular part are estimated separately, so that the diffuse
    // one can be computed once per voxel.
    Vec3 diffuse(const Surface &s, Rng &rng) const;           // one sample
    Vec3 specular(const Surface &s, Vec3 wo, Rng &rng) const; // one sample
    // Radiance back along a primary ray that hit the mesh (one sample, full
    // material); *hit = false and the environment when it misses.
    Vec3 primary(Vec3 origin, Vec3 dir, Rng &rng, bool *hit) const;

    // Visibility ray from s toward d: true when nothing is in the way.
    bool unoccluded(const Surface &s, Vec3 d) const;

    uint64_t ray_count() const { return rays_.load(); }
    const EnvMap &env() const { return *env_; }
    float scene_epsilon() const { return epsilon_; }

  private:
    bool intersect(Vec3 origin, Vec3 dir, Surface *out) const;
    bool occluded(Vec3 origin, Vec3 dir) const;
    Surface surface_at(uint32_t mesh, uint32_t triangle, float b1, float b2, Vec3 p) const;
    // Full-material radiance leaving q toward wo with `bounces` more
    // surface interactions allowed (environment lighting with MIS).
    Vec3 radiance_at(Surface q, Vec3 wo, uint32_t bounces, Rng &rng) const;
    Vec3 offset_origin(const Surface &s, Vec3 dir) const;

    const svdag_mesh_scene *scene_;
    const EnvMap *env_;
    MaterialOverride material_;
    uint32_t bounces_;
    float footprint_;
    float epsilon_ = 1e-5f;
    RTCDevice device_ = nullptr;
    RTCScene rtc_ = nullptr;
    std::vector<std::vector<float>> vertices_; // per mesh, padded for Embree
    std::vector<std::vector<uint32_t>> indices_;
    mutable std::atomic<uint64_t> rays_{0};
};

// The light-field convention below the surface: a direction with
// dot(wo, n) < 0 stands for its mirror image about the tangent plane
// (nudged off the horizon), so the stored function is continuous where
// views graze a voxel's cube.
inline Vec3 mirror_into_hemisphere(Vec3 wo, Vec3 n) {
    float c = dot(wo, n);
    if (c < 0) wo = normalize(wo - n * (2 * c));
    if (dot(wo, n) < 1e-4f) wo = normalize(wo + n * 1e-3f);
    return wo;
}

// BRDF pieces (exposed for the tests).
struct Brdf {
    Vec3 c_diff, f0;
    float alpha;
    float specular_probability; // lobe selection when one sample serves both
    explicit Brdf(const Surface &s);
    // f_s(wi, wo) * cos(wi) and the VNDF pdf of wi given wo (local frame
    // values: n_dot_* are cosines to the shading normal).
    Vec3 specular_cos(Vec3 n, Vec3 wi, Vec3 wo, float *pdf) const;
    // Samples wi from the visible normals of wo; returns false below the surface.
    bool sample_specular(Vec3 n, Vec3 wo, float u1, float u2, Vec3 *wi) const;
};

} // namespace svdag_sg_impl
