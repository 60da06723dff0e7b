// fit_baselines.cpp - see fit_baselines.hpp.
#include "fit_baselines.hpp"

#include <algorithm>

namespace svdag_sg_impl {

std::vector<Vec3> FixedFitter::fibonacci_axes(uint32_t count) {
    std::vector<Vec3> d(count);
    const double golden = (1.0 + std::sqrt(5.0)) / 2.0;
    for (uint32_t i = 0; i < count; i++) {
        double z = 1.0 - (2.0 * i + 1.0) / count;
        double r = std::sqrt(std::max(0.0, 1.0 - z * z));
        double phi = 2.0 * 3.14159265358979323846 * std::fmod(i / golden, 1.0);
        d[i] = normalize(Vec3(float(r * std::cos(phi)), float(z), float(r * std::sin(phi))));
    }
    return d;
}

FixedFitter::FixedFitter(const OctMap &oct, uint32_t lobes, float sharpness, uint32_t channels)
    : oct_(oct), lobes_(lobes), channels_(channels), sharpness_(sharpness),
      axes_(fibonacci_axes(lobes)) {
    uint32_t texels = oct.texel_count();
    g_.resize(size_t(lobes) * texels);
    for (uint32_t k = 0; k < lobes; k++)
        for (uint32_t d = 0; d < texels; d++)
            g_[size_t(k) * texels + d] =
                std::exp(sharpness * (dot(axes_[k], oct.direction(d)) - 1.0f));
    gram_.assign(size_t(lobes) * lobes, 0.0);
    for (uint32_t k = 0; k < lobes; k++)
        for (uint32_t l = 0; l < lobes; l++) {
            double s = 0;
            for (uint32_t d = 0; d < texels; d++)
                s += double(oct.solid_angle(d)) * g_[size_t(k) * texels + d] *
                     g_[size_t(l) * texels + d];
            gram_[k * lobes + l] = s;
        }
    for (uint32_t k = 0; k < lobes; k++) gram_[k * lobes + k] *= 1.0 + 1e-9;
}

void FixedFitter::fit(const float *y, float *amplitudes, const float *weights) const {
    uint32_t texels = oct_.texel_count();
    std::vector<double> own_gram;
    const std::vector<double> *gram = &gram_;
    if (weights) {
        own_gram.assign(size_t(lobes_) * lobes_, 0.0);
        for (uint32_t k = 0; k < lobes_; k++)
            for (uint32_t l = k; l < lobes_; l++) {
                double s = 0;
                for (uint32_t d = 0; d < texels; d++)
                    s += double(weights[d]) * g_[size_t(k) * texels + d] *
                         g_[size_t(l) * texels + d];
                own_gram[k * lobes_ + l] = own_gram[l * lobes_ + k] = s;
            }
        for (uint32_t k = 0; k < lobes_; k++)
            own_gram[k * lobes_ + k] = own_gram[k * lobes_ + k] * (1.0 + 1e-9) + 1e-30;
        gram = &own_gram;
    }
    std::vector<double> rhs(size_t(lobes_) * channels_, 0.0);
    for (uint32_t k = 0; k < lobes_; k++)
        for (uint32_t d = 0; d < texels; d++) {
            double gw =
                double(weights ? weights[d] : oct_.solid_angle(d)) * g_[size_t(k) * texels + d];
            for (uint32_t c = 0; c < channels_; c++)
                rhs[k * channels_ + c] += gw * y[d * channels_ + c];
        }
    // Non-negative least squares by projected Gauss-Seidel from zero.
    for (uint32_t c = 0; c < channels_; c++) {
        std::vector<double> mu(lobes_, 0.0);
        for (int sweep = 0; sweep < 200; sweep++) {
            double change = 0, scale = 0;
            for (uint32_t k = 0; k < lobes_; k++) {
                double s = rhs[k * channels_ + c];
                for (uint32_t l = 0; l < lobes_; l++)
                    if (l != k) s -= (*gram)[k * lobes_ + l] * mu[l];
                double v = std::max(0.0, s / (*gram)[k * lobes_ + k]);
                change += std::fabs(v - mu[k]);
                scale += v;
                mu[k] = v;
            }
            if (change <= 1e-7 * scale) break;
        }
        for (uint32_t k = 0; k < lobes_; k++) amplitudes[k * channels_ + c] = float(mu[k]);
    }
}

uint32_t sh_count(uint32_t degree) { return (degree + 1) * (degree + 1); }

void sh_basis(uint32_t degree, Vec3 d, float *o) {
    const float x = d.x, y = d.y, z = d.z;
    o[0] = 0.282094791773878f;
    if (degree < 1) return;
    o[1] = 0.488602511902920f * y;
    o[2] = 0.488602511902920f * z;
    o[3] = 0.488602511902920f * x;
    if (degree < 2) return;
    o[4] = 1.092548430592079f * x * y;
    o[5] = 1.092548430592079f * y * z;
    o[6] = 0.315391565252520f * (3 * z * z - 1);
    o[7] = 1.092548430592079f * x * z;
    o[8] = 0.546274215296040f * (x * x - y * y);
    if (degree < 3) return;
    o[9] = 0.590043589926644f * y * (3 * x * x - y * y);
    o[10] = 2.890611442640554f * x * y * z;
    o[11] = 0.457045799464466f * y * (5 * z * z - 1);
    o[12] = 0.373176332590115f * z * (5 * z * z - 3);
    o[13] = 0.457045799464466f * x * (5 * z * z - 1);
    o[14] = 1.445305721320277f * z * (x * x - y * y);
    o[15] = 0.590043589926644f * x * (x * x - 3 * y * y);
}

namespace {

// The Cholesky factor (lower, in place) of the weighted Gram matrix of n
// basis functions sampled at the texels.
void weighted_gram_cholesky(const std::vector<float> &basis, uint32_t n, uint32_t texels,
                            const float *weights, const OctMap &oct, std::vector<double> &chol) {
    chol.assign(size_t(n) * n, 0.0);
    for (uint32_t i = 0; i < n; i++)
        for (uint32_t j = 0; j <= i; j++) {
            double s = 0;
            for (uint32_t d = 0; d < texels; d++)
                s += double(weights ? weights[d] : oct.solid_angle(d)) *
                     basis[size_t(i) * texels + d] * basis[size_t(j) * texels + d];
            chol[i * n + j] = chol[j * n + i] = s + (i == j ? 1e-9 : 0.0);
        }
    for (uint32_t j = 0; j < n; j++) {
        double dsum = chol[j * n + j];
        for (uint32_t k = 0; k < j; k++) dsum -= chol[j * n + k] * chol[j * n + k];
        dsum = std::sqrt(std::max(dsum, 1e-18));
        chol[j * n + j] = dsum;
        for (uint32_t i = j + 1; i < n; i++) {
            double s = chol[i * n + j];
            for (uint32_t k = 0; k < j; k++) s -= chol[i * n + k] * chol[j * n + k];
            chol[i * n + j] = s / dsum;
        }
    }
}

} // namespace

ShFitter::ShFitter(const OctMap &oct, uint32_t degree, uint32_t channels)
    : oct_(oct), degree_(degree), n_(sh_count(degree)), channels_(channels) {
    uint32_t texels = oct.texel_count();
    basis_.resize(size_t(n_) * texels);
    std::vector<float> b(n_);
    for (uint32_t d = 0; d < texels; d++) {
        sh_basis(degree, oct.direction(d), b.data());
        for (uint32_t i = 0; i < n_; i++) basis_[size_t(i) * texels + d] = b[i];
    }
    // Gram matrix of the discrete basis (close to the identity), factored.
    weighted_gram_cholesky(basis_, n_, texels, nullptr, oct, chol_);
}

void ShFitter::fit(const float *y, float *coefficients, const float *weights) const {
    uint32_t texels = oct_.texel_count();
    std::vector<double> own;
    const std::vector<double> *chol = &chol_;
    if (weights) {
        weighted_gram_cholesky(basis_, n_, texels, weights, oct_, own);
        chol = &own;
    }
    for (uint32_t c = 0; c < channels_; c++) {
        std::vector<double> b(n_, 0.0);
        for (uint32_t i = 0; i < n_; i++)
            for (uint32_t d = 0; d < texels; d++)
                b[i] += double(weights ? weights[d] : oct_.solid_angle(d)) *
                        basis_[size_t(i) * texels + d] * y[d * channels_ + c];
        const std::vector<double> &L = *chol;
        for (uint32_t i = 0; i < n_; i++) {
            double s = b[i];
            for (uint32_t k = 0; k < i; k++) s -= L[i * n_ + k] * b[k];
            b[i] = s / L[i * n_ + i];
        }
        for (uint32_t i = n_; i-- > 0;) {
            double s = b[i];
            for (uint32_t k = i + 1; k < n_; k++) s -= L[k * n_ + i] * b[k];
            b[i] = s / L[i * n_ + i];
        }
        for (uint32_t i = 0; i < n_; i++) coefficients[i * channels_ + c] = float(b[i]);
    }
}

} // namespace svdag_sg_impl
