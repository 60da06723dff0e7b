// env_map.hpp - a distant environment as an equirectangular (2:1) HDR map:
// loading (.hdr through stb_image, .exr through OpenEXR), lookups,
// importance sampling proportional to luminance, and the map pre-convolved
// with normalized spherical-Gaussian kernels (the "pre-convolved
// environment" of the visibility term).
//
// Directions are world space with +y up (glTF, OBJ): row 0 of the image is
// the zenith, and column u looks along (sin phi, ., -cos phi) with
// phi = 2 pi (u - 1/2), i.e. the image centre looks toward -z, as in most
// renderers. A rotation about +y turns the map.
#pragma once

#include <mutex>
#include <string>
#include <vector>

#include "common.hpp"

namespace svdag_sg_impl {

class EnvMap {
  public:
    // Loads path; the extension picks the reader (.hdr, .pic, .exr).
    svdag_result load(const std::string &path, float rotation_degrees, float intensity,
                      uint64_t max_texels, svdag_error *error);
    // From memory (tests): width x height x 3 linear floats.
    svdag_result set(uint32_t width, uint32_t height, std::vector<float> rgb,
                     float rotation_degrees, svdag_error *error);

    uint32_t width() const { return width_; }
    uint32_t height() const { return height_; }
    uint32_t clamped_count() const { return clamped_; }
    Vec3 mean() const { return mean_; }
    float max_luminance() const { return max_luminance_; }

    // Bilinear radiance toward the unit direction d.
    Vec3 radiance(Vec3 d) const;
    // A direction drawn proportionally to luminance x solid angle, with its
    // radiance and pdf (per steradian).
    Vec3 sample(float u1, float u2, Vec3 *out_radiance, float *out_pdf) const;
    float pdf(Vec3 d) const;

    // The environment convolved with the normalized kernel
    // exp(s (dot(w, d) - 1)) at direction d: a weighted mean of radiance
    // around d. Sharpness s is clamped to [kMinSharpness, kMaxSharpness];
    // lookups blend the two nearest precomputed sharpness levels.
    Vec3 preconvolved(Vec3 d, float sharpness) const;
    static constexpr float kMinSharpness = 1.0f;
    static constexpr float kMaxSharpness = 64.0f;

  private:
    svdag_result finish(svdag_error *error);
    void texel_of(Vec3 d, float *u, float *v) const;
    Vec3 direction_of(float u, float v) const; // u, v in [0, 1]
    void build_sampling();
    void build_preconvolved() const;

    uint32_t width_ = 0, height_ = 0;
    std::vector<float> rgb_;
    float rotation_ = 0; // radians
    uint32_t clamped_ = 0;
    Vec3 mean_;
    float max_luminance_ = 0;
    // Importance sampling: marginal CDF over rows, conditional per row.
    std::vector<float> row_cdf_, col_cdf_;
    float total_weight_ = 0;
    // Pre-convolved levels: kLevels sharpness values, each a lat-long map
    // whose texels are at most half the kernel's angular width.
    static constexpr int kLevels = 7; // sharpness 1, 2, 4, ..., 64
    struct Level {
        uint32_t width = 0, height = 0;
        std::vector<float> rgb;
    };
    // Built on the first preconvolved() call (most uses never need them).
    mutable Level conv_[kLevels];
    mutable std::once_flag conv_once_;
};

} // namespace svdag_sg_impl

// The handle of svdag_sg_pipeline.h.
struct svdag_sg_env {
    svdag_sg_impl::EnvMap map;
};
