// octahedral.cpp - see octahedral.hpp.
#include "octahedral.hpp"

#include <algorithm>

namespace svdag_sg_impl {

void OctMap::reset(uint32_t resolution) {
    r_ = resolution;
    dirs_.resize(size_t(r_) * r_);
    areas_.resize(size_t(r_) * r_);
    // Solid angles by the area element |dd/du x dd/dv| on an 8 x 8 grid of
    // sub-points per texel, then scaled to exactly 4 pi.
    const int sub = 8;
    double total = 0;
    float h = 1.0f / float(r_ * sub);
    for (uint32_t j = 0; j < r_; j++)
        for (uint32_t i = 0; i < r_; i++) {
            uint32_t t = i + j * r_;
            dirs_[t] = oct_direction(2.0f * (float(i) + 0.5f) / float(r_) - 1.0f,
                                     2.0f * (float(j) + 0.5f) / float(r_) - 1.0f);
            double a = 0;
            for (int sy = 0; sy < sub; sy++)
                for (int sx = 0; sx < sub; sx++) {
                    float u = (float(i) + (float(sx) + 0.5f) / sub) / float(r_);
                    float v = (float(j) + (float(sy) + 0.5f) / sub) / float(r_);
                    Vec3 du = oct_direction(2 * (u + 0.5f * h) - 1, 2 * v - 1) -
                              oct_direction(2 * (u - 0.5f * h) - 1, 2 * v - 1);
                    Vec3 dv = oct_direction(2 * u - 1, 2 * (v + 0.5f * h) - 1) -
                              oct_direction(2 * u - 1, 2 * (v - 0.5f * h) - 1);
                    a += length(cross(du, dv));
                }
            areas_[t] = float(a);
            total += a;
        }
    for (float &a : areas_) a = float(a * (4.0 * kPi / total));
}

Vec3 OctMap::jittered(uint32_t t, float u1, float u2) const {
    uint32_t i = t % r_, j = t / r_;
    return oct_direction(2.0f * (float(i) + u1) / float(r_) - 1.0f,
                         2.0f * (float(j) + u2) / float(r_) - 1.0f);
}

void OctMap::bilinear(Vec3 d, uint32_t texels[4], float weights[4]) const {
    float px, py;
    oct_coordinates(d, &px, &py);
    float fx = (px * 0.5f + 0.5f) * float(r_) - 0.5f, fy = (py * 0.5f + 0.5f) * float(r_) - 0.5f;
    float x0f = std::floor(fx), y0f = std::floor(fy);
    float tx = fx - x0f, ty = fy - y0f;
    int x0 = int(x0f), y0 = int(y0f);
    int r = int(r_);
    // Outside the square the map folds: texel (-1, j) is (0, R-1-j), and
    // likewise on the other edges (corners fold twice).
    auto wrap = [r](int x, int y) {
        if (x < 0) {
            x = -1 - x;
            y = r - 1 - y;
        } else if (x >= r) {
            x = 2 * r - 1 - x;
            y = r - 1 - y;
        }
        if (y < 0) {
            y = -1 - y;
            x = r - 1 - x;
        } else if (y >= r) {
            y = 2 * r - 1 - y;
            x = r - 1 - x;
        }
        x = std::min(std::max(x, 0), r - 1);
        y = std::min(std::max(y, 0), r - 1);
        return uint32_t(x + y * r);
    };
    texels[0] = wrap(x0, y0);
    texels[1] = wrap(x0 + 1, y0);
    texels[2] = wrap(x0, y0 + 1);
    texels[3] = wrap(x0 + 1, y0 + 1);
    weights[0] = (1 - tx) * (1 - ty);
    weights[1] = tx * (1 - ty);
    weights[2] = (1 - tx) * ty;
    weights[3] = tx * ty;
}

} // namespace svdag_sg_impl
