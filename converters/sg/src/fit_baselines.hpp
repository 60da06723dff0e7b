// fit_baselines.hpp - the bases free lobes are measured against: fixed-axis
// spherical Gaussians (shared spherical-Fibonacci axes and one sharpness,
// non-negative amplitudes per voxel) and real spherical harmonics (least
// squares over the texels).
#pragma once

#include <vector>

#include "common.hpp"
#include "octahedral.hpp"

namespace svdag_sg_impl {

class FixedFitter {
  public:
    FixedFitter(const OctMap &oct, uint32_t lobes, float sharpness, uint32_t channels);
    // Non-negative amplitudes (lobes x channels) for data y, with texel
    // weights (NULL: the solid angles).
    void fit(const float *y, float *amplitudes, const float *weights = nullptr) const;
    const std::vector<Vec3> &axes() const { return axes_; }
    float sharpness() const { return sharpness_; }
    static std::vector<Vec3> fibonacci_axes(uint32_t count);

  private:
    const OctMap &oct_;
    uint32_t lobes_, channels_;
    float sharpness_;
    std::vector<Vec3> axes_;
    std::vector<float> g_;     // lobes x texels
    std::vector<double> gram_; // lobes x lobes
};

// Real spherical harmonics up to `degree` (3 at most), the usual
// orthonormal basis (index l^2 + l + m).
uint32_t sh_count(uint32_t degree);
void sh_basis(uint32_t degree, Vec3 d, float *out);

class ShFitter {
  public:
    ShFitter(const OctMap &oct, uint32_t degree, uint32_t channels);
    // coefficients x channels, least squares with texel weights (NULL: the
    // solid angles).
    void fit(const float *y, float *coefficients, const float *weights = nullptr) const;

  private:
    const OctMap &oct_;
    uint32_t degree_, n_, channels_;
    std::vector<float> basis_; // n x texels
    std::vector<double> chol_; // Cholesky factor of the Gram matrix
};

} // namespace svdag_sg_impl
