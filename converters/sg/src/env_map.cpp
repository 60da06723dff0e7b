// env_map.cpp - see env_map.hpp.
#include "env_map.hpp"

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <exception>

#include <OpenEXR/ImfArray.h>
#include <OpenEXR/ImfRgbaFile.h>

#include "stb_hdr.h"

namespace svdag_sg_impl {

namespace {

std::string lower_extension(const std::string &path) {
    size_t dot = path.find_last_of('.');
    size_t slash = path.find_last_of('/');
    if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return "";
    std::string e = path.substr(dot + 1);
    for (char &c : e) c = char(std::tolower(static_cast<unsigned char>(c)));
    return e;
}

svdag_result read_whole_file(const std::string &path, std::vector<unsigned char> &out,
                             svdag_error *error) {
    FILE *f = std::fopen(path.c_str(), "rb");
    if (!f)
        return fail(error, SVDAG_ERR_IO, "%s: cannot open: %s", path.c_str(), std::strerror(errno));
    bool ok = std::fseek(f, 0, SEEK_END) == 0;
    long size = ok ? std::ftell(f) : -1;
    ok = ok && size >= 0 && std::fseek(f, 0, SEEK_SET) == 0;
    if (ok) {
        out.resize(size_t(size));
        ok = size == 0 || std::fread(out.data(), 1, size_t(size), f) == size_t(size);
    }
    std::fclose(f);
    if (!ok) return fail(error, SVDAG_ERR_IO, "%s: cannot read", path.c_str());
    return SVDAG_OK;
}

svdag_result load_hdr(const std::string &path, uint64_t max_texels, uint32_t *w, uint32_t *h,
                      std::vector<float> &rgb, svdag_error *error) {
    std::vector<unsigned char> bytes;
    svdag_result r = read_whole_file(path, bytes, error);
    if (r) return r;
    int width = 0, height = 0, truncated = 0;
    const char *reason = "";
    float *pixels = svdag_sg_hdr_decode(bytes.data(), bytes.size(), max_texels, &width, &height,
                                        &truncated, &reason);
    if (!pixels && truncated)
        return fail(error, SVDAG_ERR_TRUNCATED,
                    "%s: the Radiance image ends before its texels (%s)", path.c_str(), reason);
    if (!pixels)
        return fail(error, SVDAG_ERR_MALFORMED, "%s: not a readable Radiance .hdr image: %s",
                    path.c_str(), reason);
    if (truncated) {
        svdag_sg_hdr_free(pixels);
        return fail(error, SVDAG_ERR_TRUNCATED,
                    "%s: the Radiance image ends before its %d x %d texels", path.c_str(), width,
                    height);
    }
    *w = uint32_t(width);
    *h = uint32_t(height);
    rgb.assign(pixels, pixels + size_t(width) * size_t(height) * 3);
    svdag_sg_hdr_free(pixels);
    return SVDAG_OK;
}

svdag_result load_exr(const std::string &path, uint64_t max_texels, uint32_t *w, uint32_t *h,
                      std::vector<float> &rgb, svdag_error *error) {
    // OpenEXR reports a missing file as an exception like any other; say
    // what it is first.
    FILE *f = std::fopen(path.c_str(), "rb");
    if (!f)
        return fail(error, SVDAG_ERR_IO, "%s: cannot open: %s", path.c_str(), std::strerror(errno));
    std::fclose(f);
    try {
        // RgbaInputFile reads scanline and tiled files (level 0 of a
        // mip-mapped one), any compression, and luminance-only images.
        Imf::RgbaInputFile file(path.c_str(), 1);
        Imath::Box2i dw = file.dataWindow();
        int64_t width = int64_t(dw.max.x) - dw.min.x + 1, height = int64_t(dw.max.y) - dw.min.y + 1;
        if (width <= 0 || height <= 0)
            return fail(error, SVDAG_ERR_MALFORMED, "%s: empty data window", path.c_str());
        if (uint64_t(width) * uint64_t(height) > max_texels)
            return fail(error, SVDAG_ERR_LIMIT_EXCEEDED,
                        "%s: %lld x %lld texels, above the limit of %llu", path.c_str(),
                        (long long)width, (long long)height, (unsigned long long)max_texels);
        Imf::Array2D<Imf::Rgba> pixels(height, width);
        file.setFrameBuffer(&pixels[0][0] - dw.min.x - dw.min.y * width, 1, size_t(width));
        file.readPixels(dw.min.y, dw.max.y);
        *w = uint32_t(width);
        *h = uint32_t(height);
        rgb.resize(size_t(width) * size_t(height) * 3);
        for (int64_t y = 0; y < height; y++)
            for (int64_t x = 0; x < width; x++) {
                const Imf::Rgba &p = pixels[y][x];
                float *d = &rgb[(size_t(y) * size_t(width) + size_t(x)) * 3];
                d[0] = float(p.r);
                d[1] = float(p.g);
                d[2] = float(p.b);
            }
    } catch (const std::bad_alloc &) {
        return fail(error, SVDAG_ERR_OUT_OF_MEMORY, "%s: out of memory", path.c_str());
    } catch (const std::exception &e) {
        return fail(error, SVDAG_ERR_MALFORMED, "%s: not a readable OpenEXR image: %s",
                    path.c_str(), e.what());
    }
    return SVDAG_OK;
}

// Index of the first cdf entry above x (cdf ascending, last entry = total).
size_t find_interval(const float *cdf, size_t n, float x) {
    size_t lo = 0, hi = n - 1;
    while (lo < hi) {
        size_t mid = (lo + hi) / 2;
        if (cdf[mid] <= x)
            lo = mid + 1;
        else
            hi = mid;
    }
    return lo;
}

} // namespace

svdag_result EnvMap::load(const std::string &path, float rotation_degrees, float intensity,
                          uint64_t max_texels, svdag_error *error) {
    if (!max_texels) max_texels = uint64_t(1) << 28;
    std::string ext = lower_extension(path);
    std::vector<float> rgb;
    uint32_t w = 0, h = 0;
    svdag_result r;
    if (ext == "hdr" || ext == "pic" || ext == "rgbe")
        r = load_hdr(path, max_texels, &w, &h, rgb, error);
    else if (ext == "exr")
        r = load_exr(path, max_texels, &w, &h, rgb, error);
    else
        return fail(error, SVDAG_ERR_UNSUPPORTED_FEATURE,
                    "%s: unknown environment map type (expected .hdr or .exr)", path.c_str());
    if (r) return r;
    if (w != 2 * h)
        return fail(error, SVDAG_ERR_INVALID_ARGUMENT,
                    "%s: %u x %u is not an equirectangular (2:1 latitude-longitude) map",
                    path.c_str(), w, h);
    // Non-finite texels mean a damaged file; stop here rather than bake NaN.
    for (size_t i = 0; i < rgb.size(); i++) {
        if (!std::isfinite(rgb[i]))
            return fail(error, SVDAG_ERR_MALFORMED, "%s: texel %zu has a non-finite value",
                        path.c_str(), i / 3);
        rgb[i] *= intensity > 0 ? intensity : 1.0f;
    }
    svdag_result s = set(w, h, std::move(rgb), rotation_degrees, error);
    if (s) return fail(error, s, "%s: %s", path.c_str(), error ? error->message : "");
    return SVDAG_OK;
}

svdag_result EnvMap::set(uint32_t width, uint32_t height, std::vector<float> rgb,
                         float rotation_degrees, svdag_error *error) {
    if (width < 2 || height < 1 || rgb.size() != size_t(width) * height * 3)
        return fail(error, SVDAG_ERR_INVALID_ARGUMENT, "bad environment map size");
    width_ = width;
    height_ = height;
    rgb_ = std::move(rgb);
    rotation_ = rotation_degrees * kPi / 180.0f;
    return finish(error);
}

svdag_result EnvMap::finish(svdag_error *error) {
    clamped_ = 0;
    double sum[3] = {0, 0, 0}, weight = 0;
    max_luminance_ = 0;
    for (uint32_t y = 0; y < height_; y++) {
        double sin_theta = std::sin((double(y) + 0.5) / height_ * kPi);
        for (uint32_t x = 0; x < width_; x++) {
            float *p = &rgb_[(size_t(y) * width_ + x) * 3];
            for (int c = 0; c < 3; c++)
                if (p[c] < 0) {
                    p[c] = 0;
                    clamped_++;
                }
            for (int c = 0; c < 3; c++) sum[c] += p[c] * sin_theta;
            max_luminance_ = std::max(max_luminance_, luminance(Vec3(p)));
        }
        weight += sin_theta * width_;
    }
    mean_ = Vec3(float(sum[0] / weight), float(sum[1] / weight), float(sum[2] / weight));
    if (!(max_luminance_ > 0))
        return fail(error, SVDAG_ERR_INVALID_ARGUMENT,
                    "the environment map is black: it lights nothing");
    build_sampling();
    return SVDAG_OK;
}

void EnvMap::texel_of(Vec3 d, float *u, float *v) const {
    float phi = std::atan2(d.x, -d.z) - rotation_;
    float uu = phi / (2 * kPi) + 0.5f;
    uu -= std::floor(uu);
    float cy = std::min(std::max(d.y, -1.0f), 1.0f);
    *u = uu;
    *v = std::acos(cy) / kPi;
}

Vec3 EnvMap::direction_of(float u, float v) const {
    float phi = (u - 0.5f) * 2 * kPi + rotation_;
    float theta = v * kPi;
    float st = std::sin(theta);
    return Vec3(st * std::sin(phi), std::cos(theta), -st * std::cos(phi));
}

Vec3 EnvMap::radiance(Vec3 d) const {
    float u, v;
    texel_of(d, &u, &v);
    // Bilinear between texel centres; wraps in u, clamps in v.
    float fx = u * width_ - 0.5f, fy = v * height_ - 0.5f;
    float x0f = std::floor(fx), y0f = std::floor(fy);
    float tx = fx - x0f, ty = fy - y0f;
    int x0 = int(x0f), y0 = int(y0f);
    auto at = [&](int x, int y) {
        x = ((x % int(width_)) + int(width_)) % int(width_);
        y = std::min(std::max(y, 0), int(height_) - 1);
        return Vec3(&rgb_[(size_t(y) * width_ + size_t(x)) * 3]);
    };
    Vec3 a = at(x0, y0) * (1 - tx) + at(x0 + 1, y0) * tx;
    Vec3 b = at(x0, y0 + 1) * (1 - tx) + at(x0 + 1, y0 + 1) * tx;
    return a * (1 - ty) + b * ty;
}

void EnvMap::build_sampling() {
    // Texel weights: luminance x sin(theta) (the solid angle of a texel is
    // proportional to it), plus a small floor so that every direction has
    // a non-zero pdf and MIS stays unbiased.
    col_cdf_.assign(size_t(width_) * height_, 0);
    row_cdf_.assign(height_, 0);
    double floor_weight = 1e-4 * max_luminance_;
    double total = 0;
    for (uint32_t y = 0; y < height_; y++) {
        double sin_theta = std::sin((double(y) + 0.5) / height_ * kPi);
        double row = 0;
        for (uint32_t x = 0; x < width_; x++) {
            double l = luminance(Vec3(&rgb_[(size_t(y) * width_ + x) * 3])) + floor_weight;
            row += l * sin_theta;
            col_cdf_[size_t(y) * width_ + x] = float(row);
        }
        total += row;
        row_cdf_[y] = float(total);
    }
    total_weight_ = float(total);
}

Vec3 EnvMap::sample(float u1, float u2, Vec3 *out_radiance, float *out_pdf) const {
    size_t y = find_interval(row_cdf_.data(), height_, u1 * total_weight_);
    const float *row = &col_cdf_[y * width_];
    float row_total = row[width_ - 1];
    size_t x = find_interval(row, width_, u2 * row_total);
    // Uniform within the texel (the pdf is constant over it in (u, v)).
    float row_start = y ? row_cdf_[y - 1] : 0.0f;
    float row_weight = row_cdf_[y] - row_start;
    float col_start = x ? row[x - 1] : 0.0f;
    float col_weight = row[x] - col_start;
    float ju = col_weight > 0 ? (u2 * row_total - col_start) / col_weight : 0.5f;
    float jv = row_weight > 0 ? (u1 * total_weight_ - row_cdf_[y] + row_weight) / row_weight : 0.5f;
    ju = std::min(std::max(ju, 0.0f), 0.999999f);
    jv = std::min(std::max(jv, 0.0f), 0.999999f);
    float u = (float(x) + ju) / width_, v = (float(y) + jv) / height_;
    Vec3 d = direction_of(u, v);
    *out_radiance = radiance(d);
    *out_pdf = pdf(d);
    return d;
}

float EnvMap::pdf(Vec3 d) const {
    float u, v;
    texel_of(d, &u, &v);
    uint32_t x = std::min(uint32_t(u * width_), width_ - 1),
             y = std::min(uint32_t(v * height_), height_ - 1);
    const float *row = &col_cdf_[size_t(y) * width_];
    float w = row[x] - (x ? row[x - 1] : 0.0f);
    float sin_theta = std::sin((float(y) + 0.5f) / height_ * kPi);
    if (!(sin_theta > 0) || !(total_weight_ > 0)) return 0;
    // p(u, v) = w / total * (width * height); dw = 2 pi^2 sin(theta) du dv.
    float puv = w / total_weight_ * float(width_) * float(height_);
    return puv / (2 * kPi * kPi * sin_theta);
}

void EnvMap::build_preconvolved() const {
    for (int level = 0; level < kLevels; level++) {
        float s = kMinSharpness * float(1 << level);
        // The kernel's angular width is about 1/sqrt(s) radians; texels of
        // pi / h radians at most half of it: h >= 2 pi sqrt(s), as a power
        // of two in 16..64 (the source is box-filtered to the same grid).
        uint32_t sh = 16;
        while (sh < 64 && float(sh) < 2.0f * kPi * std::sqrt(s)) sh *= 2;
        sh = std::min(sh, height_);
        uint32_t sw = 2 * sh;
        std::vector<Vec3> src_dir(size_t(sw) * sh), src_rad(size_t(sw) * sh);
        std::vector<float> src_area(size_t(sw) * sh);
        for (uint32_t y = 0; y < sh; y++) {
            uint32_t y0 = y * height_ / sh, y1 = std::max(y0 + 1, (y + 1) * height_ / sh);
            for (uint32_t x = 0; x < sw; x++) {
                uint32_t x0 = x * width_ / sw, x1 = std::max(x0 + 1, (x + 1) * width_ / sw);
                double acc[3] = {0, 0, 0}, wsum = 0;
                for (uint32_t yy = y0; yy < y1; yy++) {
                    double st = std::sin((double(yy) + 0.5) / height_ * kPi);
                    for (uint32_t xx = x0; xx < x1; xx++) {
                        const float *p = &rgb_[(size_t(yy) * width_ + xx) * 3];
                        for (int c = 0; c < 3; c++) acc[c] += p[c] * st;
                        wsum += st;
                    }
                }
                size_t i = size_t(y) * sw + x;
                src_rad[i] = wsum > 0 ? Vec3(float(acc[0] / wsum), float(acc[1] / wsum),
                                             float(acc[2] / wsum))
                                      : Vec3();
                float v = (float(y) + 0.5f) / sh;
                src_dir[i] = direction_of((float(x) + 0.5f) / sw, v);
                src_area[i] = std::sin(v * kPi);
            }
        }
        Level &out = conv_[level];
        out.width = sw;
        out.height = sh;
        out.rgb.assign(size_t(sw) * sh * 3, 0);
        parallel_for(sh, 0, 1, [&](uint64_t y) {
            for (uint32_t x = 0; x < sw; x++) {
                Vec3 d = src_dir[size_t(y) * sw + x];
                double acc[3] = {0, 0, 0}, wsum = 0;
                for (size_t i = 0; i < src_dir.size(); i++) {
                    float e = s * (dot(src_dir[i], d) - 1.0f);
                    if (e < -17.0f) continue; // weight below 4e-8
                    float k = std::exp(e) * src_area[i];
                    acc[0] += k * src_rad[i].x;
                    acc[1] += k * src_rad[i].y;
                    acc[2] += k * src_rad[i].z;
                    wsum += k;
                }
                float *o = &out.rgb[(size_t(y) * sw + x) * 3];
                for (int c = 0; c < 3; c++) o[c] = wsum > 0 ? float(acc[c] / wsum) : 0.0f;
            }
        });
    }
}

Vec3 EnvMap::preconvolved(Vec3 d, float sharpness) const {
    std::call_once(conv_once_, [this] { build_preconvolved(); });
    float s = std::min(std::max(sharpness, kMinSharpness), kMaxSharpness);
    float lf = std::log2(s / kMinSharpness);
    int l0 = std::min(int(lf), kLevels - 1);
    int l1 = std::min(l0 + 1, kLevels - 1);
    float t = lf - float(l0);
    float u, v;
    texel_of(d, &u, &v);
    // texel_of includes the rotation, and the levels were built through
    // direction_of, which applies it too: (u, v) index them directly.
    auto bilinear = [&](const Level &level) {
        int w = int(level.width), h = int(level.height);
        float fx = u * float(w) - 0.5f, fy = v * float(h) - 0.5f;
        float x0f = std::floor(fx), y0f = std::floor(fy);
        float tx = fx - x0f, ty = fy - y0f;
        int x0 = int(x0f), y0 = int(y0f);
        auto at = [&](int x, int y) {
            x = ((x % w) + w) % w;
            y = std::min(std::max(y, 0), h - 1);
            return Vec3(&level.rgb[(size_t(y) * size_t(w) + size_t(x)) * 3]);
        };
        Vec3 a = at(x0, y0) * (1 - tx) + at(x0 + 1, y0) * tx;
        Vec3 b = at(x0, y0 + 1) * (1 - tx) + at(x0 + 1, y0 + 1) * tx;
        return a * (1 - ty) + b * ty;
    };
    return bilinear(conv_[l0]) * (1 - t) + bilinear(conv_[l1]) * t;
}

} // namespace svdag_sg_impl
