// image_io.cpp - the images of the reference and SG renders: OpenEXR files
// (RGBA half, ZIP) written atomically, read back, and compared after the
// display transform.
#include <OpenEXR/ImfArray.h>
#include <OpenEXR/ImfRgbaFile.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <exception>
#include <string>

#include "common.hpp"
#include "svdag_sg_pipeline.h"

using namespace svdag_sg_impl;

extern "C" svdag_result svdag_sg_image_write_exr(const char *path, const float *rgba,
                                                 uint32_t width, uint32_t height,
                                                 svdag_error *error) {
    if (!path || !rgba || !width || !height)
        return fail(error, SVDAG_ERR_INVALID_ARGUMENT, "bad image");
    std::string tmp = std::string(path) + ".tmp-" + std::to_string(uint64_t(getpid()));
    try {
        std::vector<Imf::Rgba> pixels(size_t(width) * height);
        for (size_t i = 0; i < pixels.size(); i++)
            pixels[i] = Imf::Rgba(rgba[i * 4], rgba[i * 4 + 1], rgba[i * 4 + 2], rgba[i * 4 + 3]);
        {
            Imf::RgbaOutputFile file(tmp.c_str(), int(width), int(height), Imf::WRITE_RGBA, 1,
                                     Imath::V2f(0, 0), 1, Imf::INCREASING_Y, Imf::ZIP_COMPRESSION);
            file.setFrameBuffer(pixels.data(), 1, width);
            file.writePixels(int(height));
        }
    } catch (const std::exception &e) {
        std::remove(tmp.c_str());
        return fail(error, SVDAG_ERR_IO, "%s: cannot write: %s", path, e.what());
    }
    if (std::rename(tmp.c_str(), path) != 0) {
        int e = errno;
        std::remove(tmp.c_str());
        return fail(error, SVDAG_ERR_IO, "%s: cannot write: %s", path, std::strerror(e));
    }
    return SVDAG_OK;
}

extern "C" svdag_result svdag_sg_image_read_exr(const char *path, float **out_rgba,
                                                uint32_t *out_width, uint32_t *out_height,
                                                svdag_error *error) {
    if (!path || !out_rgba || !out_width || !out_height)
        return fail(error, SVDAG_ERR_INVALID_ARGUMENT, "NULL argument");
    *out_rgba = nullptr;
    FILE *f = std::fopen(path, "rb");
    if (!f) return fail(error, SVDAG_ERR_IO, "%s: cannot open: %s", path, std::strerror(errno));
    std::fclose(f);
    try {
        Imf::RgbaInputFile file(path, 1);
        Imath::Box2i dw = file.dataWindow();
        int64_t w = int64_t(dw.max.x) - dw.min.x + 1, h = int64_t(dw.max.y) - dw.min.y + 1;
        if (w <= 0 || h <= 0 || w * h > (int64_t(1) << 28))
            return fail(error, SVDAG_ERR_LIMIT_EXCEEDED, "%s: image size out of range", path);
        Imf::Array2D<Imf::Rgba> pixels(h, w);
        file.setFrameBuffer(&pixels[0][0] - dw.min.x - dw.min.y * w, 1, size_t(w));
        file.readPixels(dw.min.y, dw.max.y);
        float *rgba = static_cast<float *>(std::malloc(size_t(w * h) * 4 * sizeof(float)));
        if (!rgba) return fail(error, SVDAG_ERR_OUT_OF_MEMORY, "out of memory");
        for (int64_t y = 0; y < h; y++)
            for (int64_t x = 0; x < w; x++) {
                const Imf::Rgba &p = pixels[y][x];
                float *d = &rgba[size_t(y * w + x) * 4];
                d[0] = float(p.r);
                d[1] = float(p.g);
                d[2] = float(p.b);
                d[3] = float(p.a);
            }
        *out_rgba = rgba;
        *out_width = uint32_t(w);
        *out_height = uint32_t(h);
    } catch (const std::bad_alloc &) {
        return fail(error, SVDAG_ERR_OUT_OF_MEMORY, "%s: out of memory", path);
    } catch (const std::exception &e) {
        return fail(error, SVDAG_ERR_MALFORMED, "%s: not a readable OpenEXR image: %s", path,
                    e.what());
    }
    return SVDAG_OK;
}

extern "C" void svdag_sg_image_free(float *rgba) { std::free(rgba); }

extern "C" float svdag_sg_tonemap(float linear, float exposure) {
    float c = linear * exposure;
    if (!(c > 0)) return 0.0f;
    if (c >= 1) return 1.0f;
    return c <= 0.0031308f ? c * 12.92f : 1.055f * std::pow(c, 1.0f / 2.4f) - 0.055f;
}

extern "C" void svdag_sg_image_compare(const float *a, const float *b, uint32_t width,
                                       uint32_t height, float exposure, svdag_sg_image_stats *out) {
    std::memset(out, 0, sizeof *out);
    double se = 0;
    uint64_t n = 0;
    for (size_t i = 0; i < size_t(width) * height; i++) {
        if (!(a[i * 4 + 3] > 0) || !(b[i * 4 + 3] > 0)) continue;
        for (int c = 0; c < 3; c++) {
            double d = double(svdag_sg_tonemap(a[i * 4 + c], exposure)) -
                       svdag_sg_tonemap(b[i * 4 + c], exposure);
            se += d * d;
        }
        n++;
    }
    out->pixels = n;
    if (!n) return;
    double mse = se / double(3 * n);
    out->rmse = std::sqrt(mse);
    out->psnr = mse > 0 ? 10.0 * std::log10(1.0 / mse) : 200.0;
}
