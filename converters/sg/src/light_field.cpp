// light_field.cpp - the accessors of svdag_sg_light_field and its file, the
// `.svlf` intermediate of converters/sg/README.md: a 96-byte little-endian
// header, then one zstd frame holding the voxel coordinates, the surfaces,
// the radiance and the visibility (all 32-bit), in that order.
#include <zstd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <new>

#include "byte_order.hpp"
#include "light_field.hpp"

using namespace svdag_sg_impl;

namespace {

constexpr char kMagic[4] = {'S', 'V', 'L', 'F'};
constexpr uint32_t kVersion = 1;
constexpr size_t kHeaderSize = 96;
constexpr uint32_t kFlagVisibility = 1;
constexpr size_t kSurfaceFloats =
    14; // position, normal, geometric normal, base color (3 each), roughness, metallic
// Refuse light fields above 2^32 floats (16 GiB) when reading.
constexpr uint64_t kMaxFloats = uint64_t(1) << 32;

} // namespace

extern "C" void svdag_sg_light_field_destroy(svdag_sg_light_field *lf) { delete lf; }

extern "C" void svdag_sg_light_field_get_info(const svdag_sg_light_field *lf,
                                              svdag_sg_light_field_info *out) {
    std::memset(out, 0, sizeof *out);
    if (!lf) return;
    out->depth = lf->depth;
    out->voxel_count = lf->voxel_count;
    out->directions = lf->directions;
    out->has_visibility = !lf->visibility.empty();
    out->passes = lf->passes;
    out->samples = lf->samples;
    out->diffuse_samples = lf->diffuse_samples;
    out->bounces = lf->bounces;
    out->visibility_samples = lf->visibility_samples;
    out->seed = lf->seed;
    for (int k = 0; k < 3; k++) out->world_min[k] = lf->world_min[k];
    out->voxel_size = lf->voxel_size;
}

extern "C" const uint32_t *svdag_sg_light_field_voxels(const svdag_sg_light_field *lf) {
    return lf ? lf->xyz.data() : nullptr;
}
extern "C" const float *svdag_sg_light_field_radiance(const svdag_sg_light_field *lf) {
    return lf ? lf->radiance.data() : nullptr;
}
extern "C" const float *svdag_sg_light_field_visibility(const svdag_sg_light_field *lf) {
    return lf && !lf->visibility.empty() ? lf->visibility.data() : nullptr;
}

extern "C" svdag_result svdag_sg_light_field_surface(const svdag_sg_light_field *lf, uint64_t voxel,
                                                     svdag_sg_surface *out) {
    if (!lf || !out) return SVDAG_ERR_INVALID_ARGUMENT;
    if (voxel >= lf->voxel_count) return SVDAG_ERR_OUT_OF_BOUNDS;
    *out = lf->surfaces[voxel];
    return SVDAG_OK;
}

extern "C" void svdag_sg_texel_direction(uint32_t directions, uint32_t texel,
                                         float out_direction[3], float *out_solid_angle) {
    // The map for one resolution is small; callers in loops use OctMap.
    OctMap oct(directions);
    Vec3 d = texel < oct.texel_count() ? oct.direction(texel) : Vec3(0, 0, 1);
    out_direction[0] = d.x;
    out_direction[1] = d.y;
    out_direction[2] = d.z;
    if (out_solid_angle)
        *out_solid_angle = texel < oct.texel_count() ? oct.solid_angle(texel) : 0.0f;
}

extern "C" void svdag_sg_light_field_lookup(const svdag_sg_light_field *lf, uint64_t voxel,
                                            const float direction[3], float out_rgb[3]) {
    out_rgb[0] = out_rgb[1] = out_rgb[2] = 0;
    if (!lf || voxel >= lf->voxel_count) return;
    // The map holds mirrored directions below the surface, as stored.
    uint32_t t[4];
    float w[4];
    lf->oct.bilinear(normalize(Vec3(direction)), t, w);
    const float *r = lf->voxel_radiance(voxel);
    for (int i = 0; i < 4; i++)
        for (int c = 0; c < 3; c++) out_rgb[c] += w[i] * r[size_t(t[i]) * 3 + c];
}

extern "C" svdag_result svdag_sg_light_field_write(const svdag_sg_light_field *lf, const char *path,
                                                   svdag_error *error) {
    if (!lf || !path) return fail(error, SVDAG_ERR_INVALID_ARGUMENT, "NULL argument");
    try {
        size_t n = size_t(lf->voxel_count);
        size_t floats = n * 3 /* xyz as u32 */ + n * kSurfaceFloats + lf->radiance.size() +
                        lf->visibility.size();
        std::vector<uint8_t> payload(floats * 4);
        uint8_t *p = payload.data();
        for (size_t i = 0; i < n * 3; i++, p += 4) put32(p, lf->xyz[i]);
        for (size_t i = 0; i < n; i++) {
            const svdag_sg_surface &s = lf->surfaces[i];
            const float v[kSurfaceFloats] = {s.position[0],         s.position[1],
                                             s.position[2],         s.normal[0],
                                             s.normal[1],           s.normal[2],
                                             s.geometric_normal[0], s.geometric_normal[1],
                                             s.geometric_normal[2], s.base_color[0],
                                             s.base_color[1],       s.base_color[2],
                                             s.roughness,           s.metallic};
            for (size_t k = 0; k < kSurfaceFloats; k++, p += 4) putf32(p, v[k]);
        }
        for (float v : lf->radiance) putf32(p, v), p += 4;
        for (float v : lf->visibility) putf32(p, v), p += 4;
        std::vector<uint8_t> out(kHeaderSize + ZSTD_compressBound(payload.size()), 0);
        uint8_t *h = out.data();
        std::memcpy(h, kMagic, 4);
        put32(h + 4, kVersion);
        put32(h + 8, lf->depth);
        put32(h + 12, lf->directions);
        put64(h + 16, lf->voxel_count);
        put32(h + 24, lf->visibility.empty() ? 0 : kFlagVisibility);
        put32(h + 28, lf->passes);
        put32(h + 32, lf->samples);
        put32(h + 36, lf->diffuse_samples);
        put32(h + 40, lf->bounces);
        put32(h + 44, lf->visibility_samples);
        put64(h + 48, lf->seed);
        putf64(h + 56, lf->world_min[0]);
        putf64(h + 64, lf->world_min[1]);
        putf64(h + 72, lf->world_min[2]);
        putf64(h + 80, lf->voxel_size);
        putf32(h + 88, lf->visibility_sharpness);
        // Level 3: the floats barely compress; speed matters more.
        size_t z = ZSTD_compress(out.data() + kHeaderSize, out.size() - kHeaderSize, payload.data(),
                                 payload.size(), 3);
        if (ZSTD_isError(z)) return fail(error, SVDAG_ERR_CODEC, "zstd: %s", ZSTD_getErrorName(z));
        return write_file_atomic(path, out.data(), kHeaderSize + z, error);
    } catch (const std::bad_alloc &) {
        return fail(error, SVDAG_ERR_OUT_OF_MEMORY, "out of memory while writing %s", path);
    }
}

extern "C" svdag_result svdag_sg_light_field_read(const char *path, svdag_sg_light_field **out,
                                                  svdag_error *error) {
    if (!path || !out) return fail(error, SVDAG_ERR_INVALID_ARGUMENT, "NULL argument");
    *out = nullptr;
    std::vector<uint8_t> bytes;
    svdag_result read = read_file_bytes(path, bytes, error);
    if (read) return read;
    if (bytes.size() < kHeaderSize)
        return fail(error, SVDAG_ERR_TRUNCATED, "%s: shorter than the header", path);
    const uint8_t *h = bytes.data();
    if (std::memcmp(h, kMagic, 4) != 0)
        return fail(error, SVDAG_ERR_MALFORMED, "%s: not a light-field (.svlf) file", path);
    if (get32(h + 4) != kVersion)
        return fail(error, SVDAG_ERR_UNSUPPORTED_VERSION, "%s: light-field version %u", path,
                    get32(h + 4));
    svdag_sg_light_field *lf = new (std::nothrow) svdag_sg_light_field;
    if (!lf) return fail(error, SVDAG_ERR_OUT_OF_MEMORY, "out of memory");
    lf->depth = get32(h + 8);
    lf->directions = get32(h + 12);
    lf->voxel_count = get64(h + 16);
    uint32_t flags = get32(h + 24);
    lf->passes = get32(h + 28);
    lf->samples = get32(h + 32);
    lf->diffuse_samples = get32(h + 36);
    lf->bounces = get32(h + 40);
    lf->visibility_samples = get32(h + 44);
    lf->seed = get64(h + 48);
    for (int k = 0; k < 3; k++) lf->world_min[k] = getf64(h + 56 + 8 * k);
    lf->voxel_size = getf64(h + 80);
    lf->visibility_sharpness = getf32(h + 88);
    auto bad = [&](svdag_result r, const char *why) {
        delete lf;
        return fail(error, r, "%s: %s", path, why);
    };
    if (lf->depth < 2 || lf->depth > 21 || lf->directions < 2 || lf->directions > 64 ||
        (flags & ~kFlagVisibility) || !(lf->voxel_size > 0) || !std::isfinite(lf->voxel_size))
        return bad(SVDAG_ERR_MALFORMED, "header field out of range");
    if ((flags & kFlagVisibility) &&
        !(lf->visibility_sharpness > 0 && lf->visibility_sharpness <= 1e4f))
        return bad(SVDAG_ERR_MALFORMED, "visibility kernel sharpness out of range");
    uint64_t texels = uint64_t(lf->directions) * lf->directions;
    if (lf->voxel_count == 0 || lf->voxel_count > kMaxFloats / (texels * 4 + 16))
        return bad(SVDAG_ERR_LIMIT_EXCEEDED, "voxel count out of range");
    uint64_t n = lf->voxel_count;
    uint64_t floats =
        n * 3 + n * kSurfaceFloats + n * texels * 3 + ((flags & kFlagVisibility) ? n * texels : 0);
    unsigned long long content =
        ZSTD_getFrameContentSize(h + kHeaderSize, bytes.size() - kHeaderSize);
    if (content == ZSTD_CONTENTSIZE_ERROR)
        return bad(SVDAG_ERR_CODEC, "the payload is not a zstd frame");
    if (content != floats * 4)
        return bad(SVDAG_ERR_MALFORMED, "payload size disagrees with the header");
    try {
        std::vector<uint8_t> payload(size_t(floats * 4));
        size_t z = ZSTD_decompress(payload.data(), payload.size(), h + kHeaderSize,
                                   bytes.size() - kHeaderSize);
        if (ZSTD_isError(z) || z != payload.size())
            return bad(SVDAG_ERR_CODEC, "the payload does not decompress");
        const uint8_t *p = payload.data();
        lf->xyz.resize(size_t(n) * 3);
        uint32_t side = uint32_t(1) << lf->depth;
        for (size_t i = 0; i < n * 3; i++, p += 4) {
            lf->xyz[i] = get32(p);
            if (lf->xyz[i] >= side) return bad(SVDAG_ERR_MALFORMED, "voxel outside the grid");
        }
        // Element i is the voxel of Morton rank i: the order is part of the data.
        for (size_t i = 1; i < n; i++)
            if (svdag_morton_encode(lf->xyz[i * 3], lf->xyz[i * 3 + 1], lf->xyz[i * 3 + 2]) <=
                svdag_morton_encode(lf->xyz[i * 3 - 3], lf->xyz[i * 3 - 2], lf->xyz[i * 3 - 1]))
                return bad(SVDAG_ERR_MALFORMED, "voxels not in increasing Morton order");
        lf->surfaces.resize(size_t(n));
        for (size_t i = 0; i < n; i++) {
            float v[kSurfaceFloats];
            for (size_t k = 0; k < kSurfaceFloats; k++, p += 4) {
                v[k] = getf32(p);
                if (!std::isfinite(v[k]))
                    return bad(SVDAG_ERR_MALFORMED, "non-finite surface value");
            }
            svdag_sg_surface &s = lf->surfaces[i];
            for (int k = 0; k < 3; k++) {
                s.position[k] = v[k];
                s.normal[k] = v[3 + k];
                s.geometric_normal[k] = v[6 + k];
                s.base_color[k] = v[9 + k];
            }
            s.roughness = v[12];
            s.metallic = v[13];
        }
        lf->radiance.resize(size_t(n * texels * 3));
        for (float &r : lf->radiance) {
            r = getf32(p);
            p += 4;
            if (!(r >= 0) || !std::isfinite(r))
                return bad(SVDAG_ERR_MALFORMED, "radiance not finite and >= 0");
        }
        if (flags & kFlagVisibility) {
            lf->visibility.resize(size_t(n * texels));
            for (float &v : lf->visibility) {
                v = getf32(p);
                p += 4;
                if (!(v >= 0 && v <= 1))
                    return bad(SVDAG_ERR_MALFORMED, "visibility outside [0, 1]");
            }
        }
        lf->oct.reset(lf->directions);
    } catch (const std::bad_alloc &) { return bad(SVDAG_ERR_OUT_OF_MEMORY, "out of memory"); }
    *out = lf;
    return SVDAG_OK;
}
