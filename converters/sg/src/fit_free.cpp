// fit_free.cpp - see fit_free.hpp.
#include "fit_free.hpp"

#include <algorithm>

namespace svdag_sg_impl {

namespace {

// Solves the symmetric positive definite system a x = b (n x n, row
// major) in place by Cholesky; returns false when it is not positive
// definite.
bool cholesky_solve(std::vector<double> &a, std::vector<double> &b, size_t n) {
    for (size_t j = 0; j < n; j++) {
        double d = a[j * n + j];
        for (size_t k = 0; k < j; k++) d -= a[j * n + k] * a[j * n + k];
        if (!(d > 0)) return false;
        d = std::sqrt(d);
        a[j * n + j] = d;
        for (size_t i = j + 1; i < n; i++) {
            double s = a[i * n + j];
            for (size_t k = 0; k < j; k++) s -= a[i * n + k] * a[j * n + k];
            a[i * n + j] = s / d;
        }
    }
    for (size_t i = 0; i < n; i++) {
        double s = b[i];
        for (size_t k = 0; k < i; k++) s -= a[i * n + k] * b[k];
        b[i] = s / a[i * n + i];
    }
    for (size_t i = n; i-- > 0;) {
        double s = b[i];
        for (size_t k = i + 1; k < n; k++) s -= a[k * n + i] * b[k];
        b[i] = s / a[i * n + i];
    }
    return true;
}

inline double target_amplitude(const Lobe *target, uint32_t k, uint32_t c) {
    return target ? double(target[k].amplitude[c]) : 0.0;
}

} // namespace

FreeFitter::FreeFitter(const OctMap &oct, const FreeFitSettings &settings)
    : oct_(oct), s_(settings), texels_(oct.texel_count()) {}

double FreeFitter::energy(const float *y, const FitWorkspace &ws) const {
    double e = 0;
    for (uint32_t d = 0; d < texels_; d++)
        for (uint32_t c = 0; c < s_.channels; c++)
            e += double(weight(ws, d)) * y[d * s_.channels + c] * y[d * s_.channels + c];
    return e;
}

void FreeFitter::lobe_values(const Lobe *lobes, FitWorkspace &ws) const {
    const uint32_t k_count = s_.lobes;
    ws.g.resize(size_t(k_count) * texels_);
    for (uint32_t k = 0; k < k_count; k++) {
        float *g = &ws.g[size_t(k) * texels_];
        for (uint32_t d = 0; d < texels_; d++) g[d] = lobe_value(lobes[k], oct_.direction(d));
    }
}

double FreeFitter::error(const float *y, const Lobe *lobes, FitWorkspace &ws) const {
    lobe_values(lobes, ws);
    return error_from_values(y, lobes, ws);
}

double FreeFitter::error_from_values(const float *y, const Lobe *lobes,
                                     const FitWorkspace &ws) const {
    double e = 0;
    const uint32_t ch = s_.channels;
    for (uint32_t d = 0; d < texels_; d++) {
        for (uint32_t c = 0; c < ch; c++) {
            float m = 0;
            for (uint32_t k = 0; k < s_.lobes; k++)
                m += lobes[k].amplitude[c] * ws.g[size_t(k) * texels_ + d];
            float r = m - y[d * ch + c];
            e += double(weight(ws, d)) * r * r;
        }
    }
    return e;
}

void FreeFitter::solve_amplitudes(const float *y, Lobe *lobes, const Lobe *target, float beta,
                                  FitWorkspace &ws) const {
    // Normal equations G W G^T mu = G W y per channel, plus the pull toward
    // the target amplitudes: beta_k (mu - t) with beta_k = beta * |g_k|^2,
    // then projected Gauss-Seidel for mu >= 0 (warm-started, converges
    // monotonically for this positive semi-definite system).
    const uint32_t k_count = s_.lobes, ch = s_.channels;
    ws.gram.assign(size_t(k_count) * k_count, 0.0);
    ws.rhs.assign(size_t(k_count) * ch, 0.0);
    for (uint32_t d = 0; d < texels_; d++) {
        double w = weight(ws, d);
        for (uint32_t k = 0; k < k_count; k++) {
            double gk = w * ws.g[size_t(k) * texels_ + d];
            if (gk < 1e-9 * w) continue; // the lobe does not reach this texel
            for (uint32_t l = k; l < k_count; l++)
                ws.gram[k * k_count + l] += gk * ws.g[size_t(l) * texels_ + d];
            for (uint32_t c = 0; c < ch; c++) ws.rhs[k * ch + c] += gk * y[d * ch + c];
        }
    }
    for (uint32_t k = 0; k < k_count; k++)
        for (uint32_t l = 0; l < k; l++) ws.gram[k * k_count + l] = ws.gram[l * k_count + k];
    for (uint32_t k = 0; k < k_count; k++) {
        double gkk = ws.gram[k * k_count + k];
        // A floor keeps the diagonal positive for lobes that see no texel.
        double ridge = 1e-9 * gkk + 1e-30;
        double pull = target && beta > 0 ? double(beta) * gkk : 0.0;
        ws.gram[k * k_count + k] += ridge + pull;
        for (uint32_t c = 0; c < ch; c++)
            ws.rhs[k * ch + c] += pull * target_amplitude(target, k, c);
    }
    for (uint32_t c = 0; c < ch; c++) {
        for (int sweep = 0; sweep < 40; sweep++) {
            double change = 0, scale = 0;
            for (uint32_t k = 0; k < k_count; k++) {
                double s = ws.rhs[k * ch + c];
                for (uint32_t l = 0; l < k_count; l++)
                    if (l != k) s -= ws.gram[k * k_count + l] * lobes[l].amplitude[c];
                double v = std::max(0.0, s / ws.gram[k * k_count + k]);
                change += std::fabs(v - lobes[k].amplitude[c]);
                scale += v;
                lobes[k].amplitude[c] = float(v);
            }
            if (change <= 1e-6 * scale) break;
        }
    }
    for (uint32_t k = 0; k < k_count; k++)
        for (uint32_t c = ch; c < 3; c++) lobes[k].amplitude[c] = lobes[k].amplitude[0];
}

double FreeFitter::objective(const float *y, const Lobe *lobes, const Lobe *target, float beta,
                             double e0, FitWorkspace &ws) const {
    // ws.g holds the lobes' values (the callers computed them).
    double e = error_from_values(y, lobes, ws) / e0;
    if (target && beta > 0) {
        for (uint32_t k = 0; k < s_.lobes; k++) {
            Vec3 du = lobes[k].axis - target[k].axis;
            float ds = std::log(lobes[k].sharpness) - std::log(target[k].sharpness);
            e += double(beta) * (dot(du, du) + ds * ds);
        }
    }
    return e;
}

double FreeFitter::refine(const float *y, Lobe *lobes, const Lobe *target, float beta,
                          uint32_t iterations, FitWorkspace &ws) const {
    const uint32_t k_count = s_.lobes, ch = s_.channels, np = 3 * k_count;
    double e0 = std::max(energy(y, ws), 1e-30);
    lobe_values(lobes, ws);
    solve_amplitudes(y, lobes, target, beta, ws);
    double current = objective(y, lobes, target, beta, e0, ws);
    double damping = 1e-3;
    std::vector<Vec3> t1(k_count), t2(k_count);
    std::vector<float> q(np);
    ws.trial.resize(k_count);
    for (uint32_t it = 0; it < iterations; it++) {
        // ws.g holds the lobe values of `lobes` (objective computed them).
        for (uint32_t k = 0; k < k_count; k++) orthonormal_basis(lobes[k].axis, t1[k], t2[k]);
        // J^T W J accumulates in float (a Gauss-Newton approximation needs
        // no more), solved in double.
        ws.hf.assign(size_t(np) * np, 0.0f);
        ws.grad.assign(np, 0.0);
        ws.residual.resize(ch);
        // M_kl = sum_c mu_kc mu_lc couples lobes k and l in J^T W J.
        std::vector<double> mm(size_t(k_count) * k_count);
        for (uint32_t k = 0; k < k_count; k++)
            for (uint32_t l = 0; l < k_count; l++) {
                double s = 0;
                for (uint32_t c = 0; c < ch; c++)
                    s += double(lobes[k].amplitude[c]) * lobes[l].amplitude[c];
                mm[k * k_count + l] = s;
            }
        for (uint32_t d = 0; d < texels_; d++) {
            // Only lobes that reach this texel contribute (sharp lobes
            // reach few): their values, residual and derivatives.
            uint32_t active[16], n_active = 0;
            for (uint32_t k = 0; k < k_count; k++)
                if (ws.g[size_t(k) * texels_ + d] > 1e-7f) active[n_active++] = k;
            if (n_active == 0) continue;
            Vec3 v = oct_.direction(d);
            double w = weight(ws, d) / e0;
            for (uint32_t c = 0; c < ch; c++) {
                float m = 0;
                for (uint32_t a = 0; a < n_active; a++)
                    m += lobes[active[a]].amplitude[c] * ws.g[size_t(active[a]) * texels_ + d];
                ws.residual[c] = m - y[d * ch + c];
            }
            // q: derivatives of each lobe's value wrt (a, b, log s).
            for (uint32_t a = 0; a < n_active; a++) {
                uint32_t k = active[a];
                float gv = ws.g[size_t(k) * texels_ + d] * lobes[k].sharpness;
                q[3 * k] = gv * dot(v, t1[k]);
                q[3 * k + 1] = gv * dot(v, t2[k]);
                q[3 * k + 2] = gv * (dot(v, lobes[k].axis) - 1.0f);
                double rk = 0;
                for (uint32_t c = 0; c < ch; c++)
                    rk += double(lobes[k].amplitude[c]) * ws.residual[c];
                for (uint32_t i = 0; i < 3; i++) ws.grad[3 * k + i] += w * q[3 * k + i] * rk;
            }
            for (uint32_t a = 0; a < n_active; a++) {
                uint32_t k = active[a];
                for (uint32_t b = a; b < n_active; b++) {
                    uint32_t l = active[b];
                    float wm = float(w * mm[k * k_count + l]);
                    // Blocks above the diagonal only (k <= l); mirrored below.
                    uint32_t lo = std::min(k, l), hi = std::max(k, l);
                    const float *qlo = &q[3 * lo], *qhi = &q[3 * hi];
                    float *row = &ws.hf[size_t(3 * lo) * np + 3 * hi];
                    for (uint32_t i = 0; i < 3; i++) {
                        float wq = wm * qlo[i];
                        row[size_t(i) * np] += wq * qhi[0];
                        row[size_t(i) * np + 1] += wq * qhi[1];
                        row[size_t(i) * np + 2] += wq * qhi[2];
                    }
                }
            }
        }
        ws.h.resize(size_t(np) * np);
        for (uint32_t a = 0; a < np; a++)
            for (uint32_t b = a; b < np; b++) {
                double v = ws.hf[size_t(a) * np + b];
                ws.h[size_t(a) * np + b] = v;
                ws.h[size_t(b) * np + a] = v;
            }
        if (target && beta > 0) {
            for (uint32_t k = 0; k < k_count; k++) {
                Vec3 du = lobes[k].axis - target[k].axis;
                float ds = std::log(lobes[k].sharpness) - std::log(target[k].sharpness);
                float r3[3] = {dot(du, t1[k]), dot(du, t2[k]), ds};
                for (uint32_t i = 0; i < 3; i++) {
                    ws.grad[3 * k + i] += double(beta) * r3[i];
                    ws.h[size_t(3 * k + i) * np + 3 * k + i] += double(beta);
                }
            }
        }
        bool accepted = false, converged = false;
        for (int attempt = 0; attempt < 5 && !accepted; attempt++) {
            std::vector<double> a = ws.h;
            ws.delta.assign(np, 0.0);
            for (uint32_t i = 0; i < np; i++) {
                a[size_t(i) * np + i] += damping * (a[size_t(i) * np + i] + 1e-12);
                ws.delta[i] = -ws.grad[i];
            }
            if (!cholesky_solve(a, ws.delta, np)) {
                damping *= 10;
                continue;
            }
            for (uint32_t k = 0; k < k_count; k++) {
                Lobe &l = ws.trial[k];
                l = lobes[k];
                // Steps of more than half a radian are not trusted.
                float da = float(std::max(-0.5, std::min(0.5, ws.delta[3 * k])));
                float db = float(std::max(-0.5, std::min(0.5, ws.delta[3 * k + 1])));
                float ds = float(std::max(-1.0, std::min(1.0, ws.delta[3 * k + 2])));
                l.axis = normalize(lobes[k].axis + t1[k] * da + t2[k] * db);
                l.sharpness =
                    std::min(std::max(lobes[k].sharpness * std::exp(ds), s_.min_sharpness),
                             s_.max_sharpness);
            }
            lobe_values(ws.trial.data(), ws);
            solve_amplitudes(y, ws.trial.data(), target, beta, ws);
            double e = objective(y, ws.trial.data(), target, beta, e0, ws);
            if (e < current) {
                std::copy(ws.trial.begin(), ws.trial.end(), lobes);
                converged = current - e <= 1e-6 * current;
                current = e;
                damping = std::max(damping * 0.3, 1e-7);
                accepted = true;
            } else {
                damping *= 8;
            }
        }
        if (!accepted || converged) break;
        // ws.g holds the accepted trial's values: the lobes' now.
    }
    return error(y, lobes, ws);
}

void FreeFitter::greedy_init(const float *y, Lobe *lobes, FitWorkspace &ws) const {
    const uint32_t k_count = s_.lobes, ch = s_.channels;
    std::vector<float> residual(y, y + size_t(texels_) * ch);
    for (uint32_t k = 0; k < k_count; k++) lobes[k] = Lobe();
    const float candidates[] = {1.0f, 4.0f, 16.0f, 64.0f};
    for (uint32_t k = 0; k < k_count; k++) {
        // Brightest residual texel.
        uint32_t best_d = 0;
        float best = -1;
        for (uint32_t d = 0; d < texels_; d++) {
            // Brightest where it matters: scaled by the texel's importance.
            float l = (ch == 1 ? residual[d] : luminance(Vec3(&residual[d * 3]))) * weight(ws, d) /
                      oct_.solid_angle(d);
            if (l > best) {
                best = l;
                best_d = d;
            }
        }
        Lobe lobe;
        lobe.axis = oct_.direction(best_d);
        double best_err = INFINITY;
        for (float s : candidates) {
            float sharp = std::min(std::max(s, s_.min_sharpness), s_.max_sharpness);
            // One-lobe least squares on the residual, per channel.
            double gg = 0, gy[3] = {0, 0, 0};
            for (uint32_t d = 0; d < texels_; d++) {
                double g = std::exp(sharp * (dot(lobe.axis, oct_.direction(d)) - 1.0f));
                double w = weight(ws, d);
                gg += w * g * g;
                for (uint32_t c = 0; c < ch; c++) gy[c] += w * g * residual[d * ch + c];
            }
            float amp[3];
            for (uint32_t c = 0; c < 3; c++)
                amp[c] = c < ch && gg > 0 ? float(std::max(0.0, gy[c] / gg)) : 0.0f;
            double err = 0;
            for (uint32_t c = 0; c < ch; c++) err -= amp[c] * gy[c]; // drop of the squared error
            if (err < best_err) {
                best_err = err;
                lobe.sharpness = sharp;
                for (int c = 0; c < 3; c++) lobe.amplitude[c] = amp[c];
            }
        }
        lobes[k] = lobe;
        for (uint32_t d = 0; d < texels_; d++) {
            float g = lobe_value(lobe, oct_.direction(d));
            for (uint32_t c = 0; c < ch; c++) residual[d * ch + c] -= lobe.amplitude[c] * g;
        }
    }
    lobe_values(lobes, ws);
    solve_amplitudes(y, lobes, nullptr, 0, ws);
}

bool FreeFitter::reseed_dead_lobes(const float *y, Lobe *lobes, FitWorkspace &ws) const {
    const uint32_t k_count = s_.lobes, ch = s_.channels;
    double e0 = energy(y, ws);
    if (!(e0 > 0)) return false;
    double err = error(y, lobes, ws);
    if (err < 1e-3 * e0) return false; // a good fit has no lobe to spare
    double total = 0;
    for (uint32_t k = 0; k < k_count; k++) total += lobe_energy(lobes[k], ch);
    // The weakest lobe, if it carries almost nothing.
    uint32_t weakest = 0;
    float weakest_energy = INFINITY;
    for (uint32_t k = 0; k < k_count; k++) {
        float e = lobe_energy(lobes[k], ch);
        if (e < weakest_energy) {
            weakest_energy = e;
            weakest = k;
        }
    }
    if (weakest_energy > 1e-3 * total) return false;
    // Residual peak (positive part: lobes only add light).
    uint32_t best_d = 0;
    float best = 0;
    for (uint32_t d = 0; d < texels_; d++) {
        float r[3] = {0, 0, 0};
        for (uint32_t c = 0; c < ch; c++) {
            float m = 0;
            for (uint32_t k = 0; k < k_count; k++)
                m += lobes[k].amplitude[c] * ws.g[size_t(k) * texels_ + d];
            r[c] = y[d * ch + c] - m;
        }
        float l = (ch == 1 ? r[0] : luminance(Vec3(r))) * weight(ws, d) / oct_.solid_angle(d);
        if (l > best) {
            best = l;
            best_d = d;
        }
    }
    if (!(best > 0)) return false;
    lobes[weakest].axis = oct_.direction(best_d);
    lobes[weakest].sharpness = std::min(std::max(16.0f, s_.min_sharpness), s_.max_sharpness);
    lobe_values(lobes, ws);
    solve_amplitudes(y, lobes, nullptr, 0, ws);
    return true;
}

void FreeFitter::sort_by_energy(Lobe *lobes) const {
    const uint32_t ch = s_.channels;
    std::stable_sort(lobes, lobes + s_.lobes, [ch](const Lobe &a, const Lobe &b) {
        return lobe_energy(a, ch) > lobe_energy(b, ch);
    });
}

} // namespace svdag_sg_impl
