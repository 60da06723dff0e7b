// octahedral.hpp - the direction maps of the light fields: an R x R
// octahedral parameterisation of the whole sphere (Engelhardt and
// Dachsbacher 2008), the texel directions and solid angles, and bilinear
// lookups across the folded edges. The direction of octahedral coordinates
// is the one of shaders/svdag_sg.h (svdag_sg_oct_direction).
#pragma once

#include <vector>

#include "common.hpp"

namespace svdag_sg_impl {

// (px, py) in [-1, 1]^2 to the unit vector.
inline Vec3 oct_direction(float px, float py) {
    float z = 1.0f - std::fabs(px) - std::fabs(py);
    float x = px, y = py;
    if (z < 0) {
        x = (1.0f - std::fabs(py)) * (px >= 0 ? 1.0f : -1.0f);
        y = (1.0f - std::fabs(px)) * (py >= 0 ? 1.0f : -1.0f);
    }
    return normalize(Vec3(x, y, z));
}

// The unit vector d to (px, py) in [-1, 1]^2.
inline void oct_coordinates(Vec3 d, float *px, float *py) {
    float s = std::fabs(d.x) + std::fabs(d.y) + std::fabs(d.z);
    float x = d.x / s, y = d.y / s;
    if (d.z < 0) {
        float ox = (1.0f - std::fabs(y)) * (x >= 0 ? 1.0f : -1.0f);
        float oy = (1.0f - std::fabs(x)) * (y >= 0 ? 1.0f : -1.0f);
        x = ox;
        y = oy;
    }
    *px = x;
    *py = y;
}

class OctMap {
  public:
    explicit OctMap(uint32_t resolution = 16) { reset(resolution); }
    void reset(uint32_t resolution);
    uint32_t resolution() const { return r_; }
    uint32_t texel_count() const { return r_ * r_; }
    // Texel t = i + j * R: centre direction and solid angle (they sum to 4 pi).
    Vec3 direction(uint32_t t) const { return dirs_[t]; }
    float solid_angle(uint32_t t) const { return areas_[t]; }
    const std::vector<Vec3> &directions() const { return dirs_; }
    const std::vector<float> &solid_angles() const { return areas_; }
    // A direction uniformly jittered inside texel t (u1, u2 in [0, 1)).
    Vec3 jittered(uint32_t t, float u1, float u2) const;
    // Bilinear weights of direction d: four texels and weights summing to 1.
    void bilinear(Vec3 d, uint32_t texels[4], float weights[4]) const;

  private:
    uint32_t r_ = 0;
    std::vector<Vec3> dirs_;
    std::vector<float> areas_;
};

} // namespace svdag_sg_impl
