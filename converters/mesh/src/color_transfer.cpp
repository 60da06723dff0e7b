// color_transfer.cpp - see color_transfer.hpp.
#include "color_transfer.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

namespace svdag_mesh_impl {

namespace {

// Closest point to p on triangle (a, b, c) by Voronoi regions (Ericson,
// Real-Time Collision Detection, 5.1.5). Returns the squared distance and
// the barycentric weights of b and c.
float closest_on_triangle(const float p[3], const float a[3], const float b[3], const float c[3],
                          float *out_v, float *out_w) {
    float ab[3], ac[3], ap[3];
    for (int k = 0; k < 3; k++) {
        ab[k] = b[k] - a[k];
        ac[k] = c[k] - a[k];
        ap[k] = p[k] - a[k];
    }
    auto dot = [](const float *x, const float *y) {
        return x[0] * y[0] + x[1] * y[1] + x[2] * y[2];
    };
    float v, w;
    float d1 = dot(ab, ap), d2 = dot(ac, ap);
    if (d1 <= 0 && d2 <= 0) {
        v = 0, w = 0;
    } else {
        float bp[3] = {p[0] - b[0], p[1] - b[1], p[2] - b[2]};
        float d3 = dot(ab, bp), d4 = dot(ac, bp);
        float vc = d1 * d4 - d3 * d2;
        if (d3 >= 0 && d4 <= d3) {
            v = 1, w = 0;
        } else if (vc <= 0 && d1 >= 0 && d3 <= 0) {
            v = d1 / (d1 - d3), w = 0;
        } else {
            float cp[3] = {p[0] - c[0], p[1] - c[1], p[2] - c[2]};
            float d5 = dot(ab, cp), d6 = dot(ac, cp);
            float vb = d5 * d2 - d1 * d6;
            float va = d3 * d6 - d5 * d4;
            if (d6 >= 0 && d5 <= d6) {
                v = 0, w = 1;
            } else if (vb <= 0 && d2 >= 0 && d6 <= 0) {
                v = 0, w = d2 / (d2 - d6);
            } else if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
                w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
                v = 1 - w;
            } else {
                float denom = 1.0f / (va + vb + vc);
                v = vb * denom;
                w = vc * denom;
            }
        }
    }
    if (!std::isfinite(v) || !std::isfinite(w)) v = 0, w = 0;
    float q[3], d2sum = 0;
    for (int k = 0; k < 3; k++) {
        q[k] = a[k] + ab[k] * v + ac[k] * w;
        d2sum += (p[k] - q[k]) * (p[k] - q[k]);
    }
    *out_v = v;
    *out_w = w;
    return d2sum;
}

struct QueryResult {
    const PartGeometry *part;
    float best_d2;
    uint32_t best_triangle;
    float b1, b2;
};

bool point_query_callback(RTCPointQueryFunctionArguments *args) {
    QueryResult *r = static_cast<QueryResult *>(args->userPtr);
    const float *t = r->part->triangle(args->primID);
    const float p[3] = {args->query->x, args->query->y, args->query->z};
    float v, w;
    float d2 = closest_on_triangle(p, t, t + 3, t + 6, &v, &w);
    // Ties go to the lower triangle index, so the result does not depend on
    // the order in which the BVH is traversed.
    if (d2 < r->best_d2 || (d2 == r->best_d2 && args->primID < r->best_triangle)) {
        r->best_d2 = d2;
        r->best_triangle = args->primID;
        r->b1 = v;
        r->b2 = w;
        float radius = std::sqrt(d2);
        if (radius < args->query->radius) {
            args->query->radius = radius;
            return true;
        }
    }
    return false;
}

float radical_inverse(uint32_t i, uint32_t base) {
    float inv = 1.0f / float(base), f = inv, r = 0;
    while (i) {
        r += f * float(i % base);
        i /= base;
        f *= inv;
    }
    return r;
}

} // namespace

ColorTransfer::ColorTransfer(RTCDevice device, const svdag_mesh_scene &scene,
                             const PartGeometry &part, const ColorOptions &options)
    : scene_(scene), part_(part), options_(options) {
    // Sample points: the voxel center alone, or a Halton set spread over the
    // voxel (deterministic, so outputs are reproducible).
    uint32_t k = std::min<uint32_t>(std::max<uint32_t>(options_.samples, 1), 64);
    options_.samples = k;
    for (uint32_t i = 0; i < k; i++) {
        if (k == 1) {
            sample_offsets_[i][0] = sample_offsets_[i][1] = sample_offsets_[i][2] = 0.5f;
        } else {
            sample_offsets_[i][0] = radical_inverse(i + 1, 2);
            sample_offsets_[i][1] = radical_inverse(i + 1, 3);
            sample_offsets_[i][2] = radical_inverse(i + 1, 5);
        }
    }
    if (!options_.embree) {
        ok_ = true;
        return;
    }
    RTCScene s = rtcNewScene(device);
    if (!s) return;
    rtcSetSceneBuildQuality(s, RTC_BUILD_QUALITY_MEDIUM);
    RTCGeometry g = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
    if (!g) {
        rtcReleaseScene(s);
        return;
    }
    size_t n = part.triangle_count();
    rtcSetSharedGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                               part.vertices.data(), 0, 3 * sizeof(float), n * 3);
    unsigned *index = static_cast<unsigned *>(rtcSetNewGeometryBuffer(
        g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned), n));
    if (!index) {
        rtcReleaseGeometry(g);
        rtcReleaseScene(s);
        return;
    }
    for (size_t i = 0; i < n * 3; i++) index[i] = unsigned(i);
    rtcSetGeometryPointQueryFunction(g, point_query_callback);
    rtcCommitGeometry(g);
    rtcAttachGeometry(s, g);
    rtcReleaseGeometry(g);
    rtcCommitScene(s);
    if (rtcGetDeviceError(device) != RTC_ERROR_NONE) {
        rtcReleaseScene(s);
        return;
    }
    rtc_scene_ = s;
    ok_ = true;
}

ColorTransfer::~ColorTransfer() {
    if (rtc_scene_) rtcReleaseScene(rtc_scene_);
}

void ColorTransfer::surface_color(uint32_t t, float b1, float b2, float out[4]) const {
    const Mesh &mesh = scene_.meshes[part_.mesh_of[t]];
    const Material &mat = scene_.materials[mesh.material];
    const uint32_t *idx = &mesh.indices[part_.first_of[t]];
    float b0 = 1 - b1 - b2;
    for (int c = 0; c < 4; c++) out[c] = mat.base_color[c];
    if (!mesh.colors.empty()) {
        for (int c = 0; c < 4; c++)
            out[c] *= b0 * mesh.colors[idx[0] * 4 + c] + b1 * mesh.colors[idx[1] * 4 + c] +
                      b2 * mesh.colors[idx[2] * 4 + c];
    }
    if (mat.texture >= 0 && !mesh.uvs.empty()) {
        float u = b0 * mesh.uvs[idx[0] * 2] + b1 * mesh.uvs[idx[1] * 2] + b2 * mesh.uvs[idx[2] * 2];
        float v = b0 * mesh.uvs[idx[0] * 2 + 1] + b1 * mesh.uvs[idx[1] * 2 + 1] +
                  b2 * mesh.uvs[idx[2] * 2 + 1];
        float texel[4];
        scene_.textures[size_t(mat.texture)].sample(u, v, part_.lod[t], mat.wrap_u, mat.wrap_v,
                                                    texel);
        for (int c = 0; c < 4; c++) out[c] *= texel[c];
    }
}

void ColorTransfer::surface_normal(uint32_t t, float b1, float b2, float out[3]) const {
    const Mesh &mesh = scene_.meshes[part_.mesh_of[t]];
    float n[3] = {0, 0, 0};
    if (!mesh.normals.empty()) {
        const uint32_t *idx = &mesh.indices[part_.first_of[t]];
        float b0 = 1 - b1 - b2;
        for (int k = 0; k < 3; k++)
            n[k] = b0 * mesh.normals[idx[0] * 3 + k] + b1 * mesh.normals[idx[1] * 3 + k] +
                   b2 * mesh.normals[idx[2] * 3 + k];
    }
    float len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    if (!(len > 1e-12f)) {
        // No (usable) vertex normals: the face normal.
        const float *v = part_.triangle(t);
        float e1[3], e2[3];
        for (int k = 0; k < 3; k++) {
            e1[k] = v[3 + k] - v[k];
            e2[k] = v[6 + k] - v[k];
        }
        n[0] = e1[1] * e2[2] - e1[2] * e2[1];
        n[1] = e1[2] * e2[0] - e1[0] * e2[2];
        n[2] = e1[0] * e2[1] - e1[1] * e2[0];
        len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
        if (!(len > 0)) len = 1;
    }
    for (int k = 0; k < 3; k++) out[k] = n[k] / len;
}

void ColorTransfer::add_sample(uint32_t t, float b1, float b2, float sum[4], float nsum[3]) const {
    float c[4];
    surface_color(t, b1, b2, c);
    for (int k = 0; k < 4; k++) sum[k] += c[k];
    if (options_.normals) {
        float n[3];
        surface_normal(t, b1, b2, n);
        for (int k = 0; k < 3; k++) nsum[k] += n[k];
    }
}

bool ColorTransfer::finish(float sum[4], float nsum[3], uint32_t accepted, uint8_t *out) const {
    float inv = 1.0f / float(accepted);
    for (int k = 0; k < 3; k++)
        out[k] = options_.linear ? encode_linear8(sum[k] * inv) : encode_srgb8(sum[k] * inv);
    if (options_.normals) {
        float len = std::sqrt(nsum[0] * nsum[0] + nsum[1] * nsum[1] + nsum[2] * nsum[2]);
        if (!(len > 0)) len = 1;
        for (int k = 0; k < 3; k++) {
            float v = (nsum[k] / len + 1.0f) * 0.5f * 255.0f;
            out[3 + k] = uint8_t(std::lround(std::min(std::max(v, 0.0f), 255.0f)));
        }
    }
    return true;
}

// Only surface points inside the voxel (with a small margin for rounding)
// belong to the voxel's patch.
static inline bool inside_voxel(const float p[3], uint32_t x, uint32_t y, uint32_t z) {
    const float margin = 0.05f;
    return p[0] >= float(x) - margin && p[0] <= float(x) + 1 + margin &&
           p[1] >= float(y) - margin && p[1] <= float(y) + 1 + margin &&
           p[2] >= float(z) - margin && p[2] <= float(z) + 1 + margin;
}

static inline void point_on(const float *t, float b1, float b2, float p[3]) {
    float b0 = 1 - b1 - b2;
    for (int k = 0; k < 3; k++) p[k] = b0 * t[k] + b1 * t[3 + k] + b2 * t[6 + k];
}

bool ColorTransfer::voxel_attribute(uint32_t x, uint32_t y, uint32_t z, uint32_t fallback_triangle,
                                    uint8_t *out, uint64_t *queries) const {
    // A sample point inside the voxel is at most a diagonal away from any
    // surface point in it.
    const float radius = 1.75f;
    float sum[4] = {0, 0, 0, 0}, nsum[3] = {0, 0, 0};
    uint32_t accepted = 0;
    QueryResult nearest{&part_, INFINITY, UINT32_MAX, 0, 0};
    for (uint32_t s = 0; s < options_.samples; s++) {
        RTCPointQuery q;
        q.x = float(x) + sample_offsets_[s][0];
        q.y = float(y) + sample_offsets_[s][1];
        q.z = float(z) + sample_offsets_[s][2];
        q.time = 0;
        q.radius = radius;
        RTCPointQueryContext context;
        rtcInitPointQueryContext(&context);
        QueryResult r{&part_, INFINITY, UINT32_MAX, 0, 0};
        rtcPointQuery(rtc_scene_, &q, &context, nullptr, &r);
        (*queries)++;
        if (r.best_triangle == UINT32_MAX) continue;
        if (r.best_d2 < nearest.best_d2) nearest = r;
        float p[3];
        point_on(part_.triangle(r.best_triangle), r.b1, r.b2, p);
        if (!inside_voxel(p, x, y, z)) continue;
        add_sample(r.best_triangle, r.b1, r.b2, sum, nsum);
        accepted++;
    }
    bool fallback = false;
    if (accepted == 0) {
        fallback = true;
        if (nearest.best_triangle != UINT32_MAX)
            add_sample(nearest.best_triangle, nearest.b1, nearest.b2, sum, nsum);
        else
            add_sample(fallback_triangle, 1.0f / 3, 1.0f / 3, sum, nsum);
        accepted = 1;
    }
    finish(sum, nsum, accepted, out);
    return fallback;
}

bool ColorTransfer::voxel_attribute_overlap(uint32_t x, uint32_t y, uint32_t z,
                                            const uint32_t *candidates, size_t candidate_count,
                                            uint8_t *out) const {
    float sum[4] = {0, 0, 0, 0}, nsum[3] = {0, 0, 0};
    uint32_t accepted = 0;
    float nearest_d2 = INFINITY, nb1 = 0, nb2 = 0;
    uint32_t nearest_t = candidates[0];
    for (uint32_t s = 0; s < options_.samples; s++) {
        const float q[3] = {float(x) + sample_offsets_[s][0], float(y) + sample_offsets_[s][1],
                            float(z) + sample_offsets_[s][2]};
        float best = INFINITY, bb1 = 0, bb2 = 0;
        uint32_t bt = UINT32_MAX;
        for (size_t c = 0; c < candidate_count; c++) {
            const float *t = part_.triangle(candidates[c]);
            float v, w;
            float d2 = closest_on_triangle(q, t, t + 3, t + 6, &v, &w);
            if (d2 < best || (d2 == best && candidates[c] < bt)) {
                best = d2, bb1 = v, bb2 = w, bt = candidates[c];
            }
        }
        if (best < nearest_d2) nearest_d2 = best, nb1 = bb1, nb2 = bb2, nearest_t = bt;
        float p[3];
        point_on(part_.triangle(bt), bb1, bb2, p);
        if (!inside_voxel(p, x, y, z)) continue;
        add_sample(bt, bb1, bb2, sum, nsum);
        accepted++;
    }
    bool fallback = false;
    if (accepted == 0) {
        fallback = true;
        add_sample(nearest_t, nb1, nb2, sum, nsum);
        accepted = 1;
    }
    finish(sum, nsum, accepted, out);
    return fallback;
}

} // namespace svdag_mesh_impl
