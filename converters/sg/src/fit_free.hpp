// fit_free.hpp - fitting K free spherical-Gaussian lobes to one node's
// light field (texel radiances over an octahedral map).
//
// Variable projection: for given axes and sharpnesses the amplitudes are a
// non-negative least-squares problem, solved exactly (coordinate descent on
// the normal equations); the axes (two tangent-plane coordinates each) and
// log-sharpnesses are updated by Levenberg-Marquardt on the residual with
// the amplitudes held (Kaufman's approximation). An optional penalty pulls
// every lobe's parameters toward target lobes (the neighbours' mean), which
// is what keeps lobe k of neighbouring voxels the same lobe.
#pragma once

#include <cstring>
#include <vector>

#include "common.hpp"
#include "octahedral.hpp"

namespace svdag_sg_impl {

struct Lobe {
    Vec3 axis{0, 0, 1};
    float sharpness = 1;
    float amplitude[3] = {0, 0, 0};
};

// exp(x) for x <= 0 to about 2e-7 relative (the fitter calls it a few
// hundred million times; evaluation proper uses expf): 2^(x log2 e) split
// into an exponent and a degree-6 polynomial of the fraction; below -87
// (the float range) zero.
inline float fast_exp_negative(float x) {
    if (!(x > -87.0f)) return 0.0f;
    float t = x * 1.44269504088896341f;
    float fi = std::floor(t);
    float f = t - fi; // [0, 1)
    float p = 1.53533e-4f;
    p = p * f + 1.33989e-3f;
    p = p * f + 9.61844e-3f;
    p = p * f + 5.55034e-2f;
    p = p * f + 2.40227e-1f;
    p = p * f + 6.93147e-1f;
    p = p * f + 1.0f;
    int e = int(fi) + 127;
    if (e <= 0) return 0.0f;
    uint32_t bits = uint32_t(e) << 23;
    float scale;
    std::memcpy(&scale, &bits, 4);
    return p * scale;
}

inline float lobe_value(const Lobe &l, Vec3 v) {
    return fast_exp_negative(l.sharpness * (std::fmin(dot(l.axis, v), 1.0f) - 1.0f));
}
// Integral of exp(s (dot(u, v) - 1)) over the sphere.
inline float lobe_integral(float s) { return 2 * kPi / s * (1 - std::exp(-2 * s)); }
// Luminance-weighted energy of a lobe (for ordering and re-seeding).
inline float lobe_energy(const Lobe &l, uint32_t channels) {
    float a = channels == 1 ? l.amplitude[0] : luminance(Vec3(l.amplitude));
    return a * a * lobe_integral(2 * l.sharpness);
}

struct FreeFitSettings {
    uint32_t lobes = 8;
    uint32_t channels = 3;
    float min_sharpness = 0.25f;
    float max_sharpness = 81.0f;
};

// Per-thread scratch space of FreeFitter::fit.
struct FitWorkspace {
    // Texel weights of the node being fitted (solid angle times the
    // importance of the direction); NULL: the solid angles.
    const float *weights = nullptr;
    std::vector<float> g;     // K x texels lobe values
    std::vector<double> gram; // K x K
    std::vector<double> rhs;  // K x channels
    std::vector<double> h, grad, delta;
    std::vector<float> hf;
    std::vector<float> residual;
    std::vector<Lobe> trial;
};

class FreeFitter {
  public:
    FreeFitter(const OctMap &oct, const FreeFitSettings &settings);

    // Data energy sum_d w_d sum_c y^2 (the normalization of every error).
    double energy(const float *y, const FitWorkspace &ws) const;
    // Squared error sum_d w_d sum_c (model - y)^2 of lobes against y.
    double error(const float *y, const Lobe *lobes, FitWorkspace &ws) const;
    // The same with ws.g already holding the lobes' values.
    double error_from_values(const float *y, const Lobe *lobes, const FitWorkspace &ws) const;
    // Greedy start: lobe after lobe at the residual's brightest texel with
    // the best of a few sharpnesses, amplitudes refitted each time.
    void greedy_init(const float *y, Lobe *lobes, FitWorkspace &ws) const;
    // Amplitudes for the current axes and sharpnesses (NNLS), pulled toward
    // target amplitudes with weight beta when target is given.
    void solve_amplitudes(const float *y, Lobe *lobes, const Lobe *target, float beta,
                          FitWorkspace &ws) const;
    // Levenberg-Marquardt on axes and sharpnesses (amplitudes re-solved at
    // every step); returns the final squared error. target/beta: penalty
    // beta * energy * sum_k (|u_k - t_k|^2 + (log s_k - log t_k)^2).
    double refine(const float *y, Lobe *lobes, const Lobe *target, float beta, uint32_t iterations,
                  FitWorkspace &ws) const;
    // Re-seeds lobes that carry (almost) nothing at the residual's peak when
    // the fit is poor; returns whether any was moved.
    bool reseed_dead_lobes(const float *y, Lobe *lobes, FitWorkspace &ws) const;
    // Lobes sorted by decreasing energy (the independent fit's order).
    void sort_by_energy(Lobe *lobes) const;

    const FreeFitSettings &settings() const { return s_; }

  private:
    float weight(const FitWorkspace &ws, uint32_t d) const {
        return ws.weights ? ws.weights[d] : oct_.solid_angle(d);
    }
    void lobe_values(const Lobe *lobes, FitWorkspace &ws) const;
    double objective(const float *y, const Lobe *lobes, const Lobe *target, float beta, double e0,
                     FitWorkspace &ws) const;
    const OctMap &oct_;
    FreeFitSettings s_;
    uint32_t texels_;
};

} // namespace svdag_sg_impl
