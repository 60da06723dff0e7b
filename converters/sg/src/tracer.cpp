// tracer.cpp - see tracer.hpp.
#include "tracer.hpp"

#include <algorithm>
#include <cfloat>
#include <cstring>

namespace svdag_sg_impl {

namespace {

inline float mis(float a, float b) {
    float a2 = a * a, b2 = b * b;
    return a2 + b2 > 0 ? a2 / (a2 + b2) : 0.0f;
}

inline Vec3 fresnel(Vec3 f0, float cos_theta) {
    float m = std::min(std::max(1.0f - cos_theta, 0.0f), 1.0f);
    float m5 = m * m * m * m * m;
    return f0 + (Vec3(1, 1, 1) - f0) * m5;
}

inline Vec3 cosine_direction(Vec3 n, float u1, float u2) {
    Vec3 t, b;
    orthonormal_basis(n, t, b);
    float r = std::sqrt(u1), phi = 2 * kPi * u2;
    float z = std::sqrt(std::max(0.0f, 1.0f - u1));
    return normalize(t * (r * std::cos(phi)) + b * (r * std::sin(phi)) + n * z);
}

// Closest point on triangle (a, b, c) to p (Ericson, Real-Time Collision
// Detection 5.1.5), with the barycentric weights of b and c.
Vec3 closest_on_triangle(Vec3 p, Vec3 a, Vec3 b, Vec3 c, float *w1, float *w2) {
    Vec3 ab = b - a, ac = c - a, ap = p - a;
    float d1 = dot(ab, ap), d2 = dot(ac, ap);
    if (d1 <= 0 && d2 <= 0) {
        *w1 = 0;
        *w2 = 0;
        return a;
    }
    Vec3 bp = p - b;
    float d3 = dot(ab, bp), d4 = dot(ac, bp);
    if (d3 >= 0 && d4 <= d3) {
        *w1 = 1;
        *w2 = 0;
        return b;
    }
    float vc = d1 * d4 - d3 * d2;
    if (vc <= 0 && d1 >= 0 && d3 <= 0) {
        float v = d1 / (d1 - d3);
        *w1 = v;
        *w2 = 0;
        return a + ab * v;
    }
    Vec3 cp = p - c;
    float d5 = dot(ab, cp), d6 = dot(ac, cp);
    if (d6 >= 0 && d5 <= d6) {
        *w1 = 0;
        *w2 = 1;
        return c;
    }
    float vb = d5 * d2 - d1 * d6;
    if (vb <= 0 && d2 >= 0 && d6 <= 0) {
        float w = d2 / (d2 - d6);
        *w1 = 0;
        *w2 = w;
        return a + ac * w;
    }
    float va = d3 * d6 - d5 * d4;
    if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
        float w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        *w1 = 1 - w;
        *w2 = w;
        return b + (c - b) * w;
    }
    float denom = 1.0f / (va + vb + vc);
    float v = vb * denom, w = vc * denom;
    *w1 = v;
    *w2 = w;
    return a + ab * v + ac * w;
}

struct ClosestQuery {
    const std::vector<std::vector<float>> *vertices;
    const std::vector<std::vector<uint32_t>> *indices;
    Vec3 p;
    float best_d2 = FLT_MAX;
    uint32_t mesh = UINT32_MAX, triangle = 0;
    float b1 = 0, b2 = 0;
};

bool closest_callback(RTCPointQueryFunctionArguments *args) {
    ClosestQuery *q = static_cast<ClosestQuery *>(args->userPtr);
    const uint32_t *idx = &(*q->indices)[args->geomID][size_t(args->primID) * 3];
    const float *v = (*q->vertices)[args->geomID].data();
    Vec3 a(&v[idx[0] * 3]), b(&v[idx[1] * 3]), c(&v[idx[2] * 3]);
    float w1, w2;
    Vec3 x = closest_on_triangle(q->p, a, b, c, &w1, &w2);
    Vec3 d = x - q->p;
    float d2 = dot(d, d);
    // Ties go to the lower (mesh, triangle): the answer does not depend on
    // the traversal order.
    bool better = d2 < q->best_d2 ||
                  (d2 == q->best_d2 && (args->geomID < q->mesh ||
                                        (args->geomID == q->mesh && args->primID < q->triangle)));
    if (better) {
        q->best_d2 = d2;
        q->mesh = args->geomID;
        q->triangle = args->primID;
        q->b1 = w1;
        q->b2 = w2;
        float r = std::sqrt(d2);
        if (r < args->query->radius) {
            args->query->radius = r;
            return true;
        }
    }
    return false;
}

} // namespace

Brdf::Brdf(const Surface &s) {
    float m = s.metallic;
    c_diff = s.base_color * (1.0f - m);
    f0 = Vec3(0.04f, 0.04f, 0.04f) * (1.0f - m) + s.base_color * m;
    float r = std::max(s.roughness, 0.05f);
    alpha = r * r;
    float ls = luminance(f0), ld = luminance(c_diff);
    specular_probability = ls + ld > 0 ? std::min(std::max(ls / (ls + ld), 0.1f), 0.9f) : 0.5f;
}

Vec3 Brdf::specular_cos(Vec3 n, Vec3 wi, Vec3 wo, float *pdf) const {
    float nl = dot(n, wi), nv = dot(n, wo);
    *pdf = 0;
    if (nl <= 0 || nv <= 0) return Vec3();
    Vec3 h = normalize(wi + wo);
    float nh = std::max(dot(n, h), 0.0f), vh = std::max(dot(wo, h), 0.0f);
    float a2 = alpha * alpha;
    float dd = nh * nh * (a2 - 1.0f) + 1.0f;
    float d = a2 / (kPi * dd * dd);
    float vis =
        0.5f / (nl * std::sqrt(nv * nv * (1 - a2) + a2) + nv * std::sqrt(nl * nl * (1 - a2) + a2));
    float g1 = 2 * nv / (nv + std::sqrt(a2 + (1 - a2) * nv * nv));
    *pdf = g1 * d / (4 * nv);
    return fresnel(f0, vh) * (d * vis * nl);
}

bool Brdf::sample_specular(Vec3 n, Vec3 wo, float u1, float u2, Vec3 *wi) const {
    // Visible-normal sampling of GGX (Heitz 2018) in the frame (t, b, n).
    Vec3 t, b;
    orthonormal_basis(n, t, b);
    Vec3 v(dot(wo, t), dot(wo, b), dot(wo, n));
    if (v.z <= 0) return false;
    Vec3 vh = normalize(Vec3(alpha * v.x, alpha * v.y, v.z));
    float len2 = vh.x * vh.x + vh.y * vh.y;
    Vec3 t1 = len2 > 0 ? Vec3(-vh.y, vh.x, 0) * (1.0f / std::sqrt(len2)) : Vec3(1, 0, 0);
    Vec3 t2 = cross(vh, t1);
    float r = std::sqrt(u1), phi = 2 * kPi * u2;
    float p1 = r * std::cos(phi), p2 = r * std::sin(phi);
    float s = 0.5f * (1.0f + vh.z);
    p2 = (1.0f - s) * std::sqrt(std::max(0.0f, 1.0f - p1 * p1)) + s * p2;
    Vec3 nh = t1 * p1 + t2 * p2 + vh * std::sqrt(std::max(0.0f, 1.0f - p1 * p1 - p2 * p2));
    Vec3 hl = normalize(Vec3(alpha * nh.x, alpha * nh.y, std::max(0.0f, nh.z)));
    Vec3 h = normalize(t * hl.x + b * hl.y + n * hl.z);
    *wi = h * (2.0f * dot(wo, h)) - wo;
    return dot(*wi, n) > 0;
}

Tracer::Tracer(const svdag_mesh_scene *scene, const EnvMap *env, const MaterialOverride &material,
               uint32_t bounces, float footprint)
    : scene_(scene), env_(env), material_(material), bounces_(bounces), footprint_(footprint) {}

Tracer::~Tracer() {
    if (rtc_) rtcReleaseScene(rtc_);
    if (device_) rtcReleaseDevice(device_);
}

svdag_result Tracer::init(svdag_error *error) {
    svdag_mesh_scene_info info;
    svdag_mesh_scene_get_info(scene_, &info);
    if (info.is_point_cloud || info.mesh_count == 0)
        return fail(error, SVDAG_ERR_INVALID_ARGUMENT,
                    "a point cloud has no surface to light: give a mesh");
    device_ = rtcNewDevice("verbose=0");
    if (!device_) return fail(error, SVDAG_ERR_OUT_OF_MEMORY, "cannot create the Embree device");
    rtc_ = rtcNewScene(device_);
    rtcSetSceneBuildQuality(rtc_, RTC_BUILD_QUALITY_HIGH);
    rtcSetSceneFlags(rtc_, RTC_SCENE_FLAG_ROBUST);
    vertices_.resize(info.mesh_count);
    indices_.resize(info.mesh_count);
    double extent = 0;
    for (int k = 0; k < 3; k++) {
        extent = std::max(extent, info.bounds_max[k] - info.bounds_min[k]);
        extent = std::max(extent, std::fabs(info.bounds_max[k]));
        extent = std::max(extent, std::fabs(info.bounds_min[k]));
    }
    epsilon_ = float(std::max(extent, 1e-12) * 2e-5);
    for (uint32_t m = 0; m < info.mesh_count; m++) {
        svdag_mesh_geometry g;
        if (svdag_mesh_get_geometry(scene_, m, &g) != SVDAG_OK)
            return fail(error, SVDAG_ERR_INVALID_ARGUMENT, "mesh %u is not readable", m);
        // Embree reads vertices with 16-byte loads: one spare float.
        vertices_[m].assign(g.positions, g.positions + size_t(g.vertex_count) * 3);
        vertices_[m].push_back(0.0f);
        indices_[m].assign(g.indices, g.indices + size_t(g.triangle_count) * 3);
        RTCGeometry geom = rtcNewGeometry(device_, RTC_GEOMETRY_TYPE_TRIANGLE);
        rtcSetSharedGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                   vertices_[m].data(), 0, 3 * sizeof(float), g.vertex_count);
        rtcSetSharedGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                   indices_[m].data(), 0, 3 * sizeof(uint32_t), g.triangle_count);
        rtcCommitGeometry(geom);
        rtcAttachGeometryByID(rtc_, geom, m);
        rtcReleaseGeometry(geom);
    }
    rtcCommitScene(rtc_);
    RTCError e = rtcGetDeviceError(device_);
    if (e != RTC_ERROR_NONE)
        return fail(error, SVDAG_ERR_OUT_OF_MEMORY, "Embree could not build the scene (%d)",
                    int(e));
    return SVDAG_OK;
}

Surface Tracer::surface_at(uint32_t mesh, uint32_t triangle, float b1, float b2, Vec3 p) const {
    svdag_mesh_surface ms;
    Surface s;
    s.p = p;
    if (svdag_mesh_surface_at(scene_, mesh, triangle, b1, b2, footprint_, &ms) != SVDAG_OK)
        return s;
    s.n = Vec3(ms.normal);
    s.ng = Vec3(ms.face_normal);
    if (dot(s.ng, s.n) < 0) s.ng = -s.ng;
    s.base_color = material_.base_color ? material_.base_color_value : Vec3(ms.base_color);
    s.roughness = material_.roughness ? material_.roughness_value : ms.roughness;
    s.metallic = material_.metallic ? material_.metallic_value : ms.metallic;
    return s;
}

bool Tracer::closest_surface(const double center[3], double radius, Surface *out) const {
    ClosestQuery q;
    q.vertices = &vertices_;
    q.indices = &indices_;
    q.p = Vec3(float(center[0]), float(center[1]), float(center[2]));
    RTCPointQuery pq;
    pq.x = q.p.x;
    pq.y = q.p.y;
    pq.z = q.p.z;
    pq.time = 0;
    pq.radius = float(radius);
    RTCPointQueryContext context;
    rtcInitPointQueryContext(&context);
    rtcPointQuery(rtc_, &pq, &context, closest_callback, &q);
    if (q.mesh == UINT32_MAX) return false;
    const uint32_t *idx = &indices_[q.mesh][size_t(q.triangle) * 3];
    const float *v = vertices_[q.mesh].data();
    Vec3 a(&v[idx[0] * 3]), b(&v[idx[1] * 3]), c(&v[idx[2] * 3]);
    Vec3 p = a * (1 - q.b1 - q.b2) + b * q.b1 + c * q.b2;
    *out = surface_at(q.mesh, q.triangle, q.b1, q.b2, p);
    return true;
}

Vec3 Tracer::offset_origin(const Surface &s, Vec3 dir) const {
    return s.p + s.ng * (dot(s.ng, dir) > 0 ? epsilon_ : -epsilon_);
}

bool Tracer::intersect(Vec3 origin, Vec3 dir, Surface *out) const {
    rays_.fetch_add(1, std::memory_order_relaxed);
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    RTCRayHit rh;
    std::memset(&rh, 0, sizeof rh);
    rh.ray.org_x = origin.x;
    rh.ray.org_y = origin.y;
    rh.ray.org_z = origin.z;
    rh.ray.dir_x = dir.x;
    rh.ray.dir_y = dir.y;
    rh.ray.dir_z = dir.z;
    rh.ray.tnear = 0;
    rh.ray.tfar = INFINITY;
    rh.ray.mask = 0xFFFFFFFFu;
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect1(rtc_, &context, &rh);
    if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return false;
    const uint32_t *idx = &indices_[rh.hit.geomID][size_t(rh.hit.primID) * 3];
    const float *v = vertices_[rh.hit.geomID].data();
    Vec3 a(&v[idx[0] * 3]), b(&v[idx[1] * 3]), c(&v[idx[2] * 3]);
    Vec3 p = a * (1 - rh.hit.u - rh.hit.v) + b * rh.hit.u + c * rh.hit.v;
    *out = surface_at(rh.hit.geomID, rh.hit.primID, rh.hit.u, rh.hit.v, p);
    return true;
}

bool Tracer::occluded(Vec3 origin, Vec3 dir) const {
    rays_.fetch_add(1, std::memory_order_relaxed);
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    RTCRay ray;
    std::memset(&ray, 0, sizeof ray);
    ray.org_x = origin.x;
    ray.org_y = origin.y;
    ray.org_z = origin.z;
    ray.dir_x = dir.x;
    ray.dir_y = dir.y;
    ray.dir_z = dir.z;
    ray.tnear = 0;
    ray.tfar = INFINITY;
    ray.mask = 0xFFFFFFFFu;
    rtcOccluded1(rtc_, &context, &ray);
    return ray.tfar < 0; // Embree sets tfar to -inf on a hit
}

bool Tracer::unoccluded(const Surface &s, Vec3 d) const {
    if (dot(s.ng, d) <= 0 || dot(s.n, d) <= 0) return false;
    return !occluded(offset_origin(s, d), d);
}

Vec3 Tracer::radiance_at(Surface q, Vec3 wo, uint32_t bounces, Rng &rng) const {
    Vec3 sum, throughput(1, 1, 1);
    for (;;) {
        if (dot(q.ng, wo) < 0) {
            q.n = -q.n;
            q.ng = -q.ng;
        }
        float nv = dot(q.n, wo);
        if (nv <= 1e-6f) return sum;
        Brdf f(q);
        Vec3 fs_max = fresnel(f.f0, nv);
        float ls = luminance(fs_max), ld = luminance(f.c_diff);
        float ps = ls + ld > 0 ? std::min(std::max(ls / (ls + ld), 0.1f), 0.9f) : 0.5f;
        // Environment sample (next-event estimation).
        {
            Vec3 le;
            float pl;
            float u1 = rng.uniform(), u2 = rng.uniform();
            Vec3 wi = env_->sample(u1, u2, &le, &pl);
            float nl = dot(q.n, wi);
            if (nl > 0 && dot(q.ng, wi) > 0 && pl > 0) {
                float pspec;
                Vec3 fc = f.specular_cos(q.n, wi, wo, &pspec) + f.c_diff * (nl / kPi);
                float pb = ps * pspec + (1 - ps) * nl / kPi;
                if (max_component(fc) > 0 && !occluded(offset_origin(q, wi), wi))
                    sum += throughput * fc * le * (mis(pl, pb) / pl);
            }
        }
        // Material sample.
        Vec3 wi;
        float u0 = rng.uniform(), u1 = rng.uniform(), u2 = rng.uniform();
        if (u0 < ps) {
            if (!f.sample_specular(q.n, wo, u1, u2, &wi)) return sum;
        } else {
            wi = cosine_direction(q.n, u1, u2);
        }
        float nl = dot(q.n, wi);
        if (nl <= 0 || dot(q.ng, wi) <= 0) return sum;
        float pspec;
        Vec3 fc = f.specular_cos(q.n, wi, wo, &pspec) + f.c_diff * (nl / kPi);
        float pb = ps * pspec + (1 - ps) * nl / kPi;
        if (!(pb > 0)) return sum;
        throughput = throughput * fc * (1.0f / pb);
        Surface h;
        if (!intersect(offset_origin(q, wi), wi, &h)) {
            sum += throughput * env_->radiance(wi) * mis(pb, env_->pdf(wi));
            return sum;
        }
        if (bounces == 0) return sum;
        bounces--;
        q = h;
        wo = -wi;
    }
}

Vec3 Tracer::diffuse(const Surface &s, Rng &rng) const {
    Brdf f(s);
    Vec3 sum;
    if (!(max_component(f.c_diff) > 0)) {
        // Still draw the same count of numbers: the stream stays aligned.
        for (int i = 0; i < 4; i++) rng.uniform();
        return sum;
    }
    {
        Vec3 le;
        float pl;
        float u1 = rng.uniform(), u2 = rng.uniform();
        Vec3 wi = env_->sample(u1, u2, &le, &pl);
        float nl = dot(s.n, wi);
        if (nl > 0 && pl > 0 && unoccluded(s, wi))
            sum += f.c_diff * le * (nl / kPi * mis(pl, nl / kPi) / pl);
    }
    float u1 = rng.uniform(), u2 = rng.uniform();
    Vec3 wi = cosine_direction(s.n, u1, u2);
    float nl = dot(s.n, wi);
    if (nl <= 0 || dot(s.ng, wi) <= 0) return sum;
    Surface h;
    if (!intersect(offset_origin(s, wi), wi, &h)) {
        sum += f.c_diff * env_->radiance(wi) * mis(nl / kPi, env_->pdf(wi));
    } else if (bounces_ > 0) {
        sum += f.c_diff * radiance_at(h, -wi, bounces_ - 1, rng);
    }
    return sum;
}

Vec3 Tracer::specular(const Surface &s, Vec3 wo, Rng &rng) const {
    Brdf f(s);
    Vec3 sum;
    {
        Vec3 le;
        float pl;
        float u1 = rng.uniform(), u2 = rng.uniform();
        Vec3 wi = env_->sample(u1, u2, &le, &pl);
        float pspec;
        Vec3 fc = f.specular_cos(s.n, wi, wo, &pspec);
        if (pl > 0 && max_component(fc) > 0 && unoccluded(s, wi))
            sum += fc * le * (mis(pl, pspec) / pl);
    }
    float u1 = rng.uniform(), u2 = rng.uniform();
    Vec3 wi;
    if (!f.sample_specular(s.n, wo, u1, u2, &wi) || dot(s.ng, wi) <= 0) return sum;
    float pspec;
    Vec3 fc = f.specular_cos(s.n, wi, wo, &pspec);
    if (!(pspec > 0)) return sum;
    Vec3 weight = fc * (1.0f / pspec);
    Surface h;
    if (!intersect(offset_origin(s, wi), wi, &h)) {
        sum += weight * env_->radiance(wi) * mis(pspec, env_->pdf(wi));
    } else if (bounces_ > 0) {
        sum += weight * radiance_at(h, -wi, bounces_ - 1, rng);
    }
    return sum;
}

Vec3 Tracer::primary(Vec3 origin, Vec3 dir, Rng &rng, bool *hit) const {
    Surface h;
    if (!intersect(origin, dir, &h)) {
        *hit = false;
        return env_->radiance(dir);
    }
    *hit = true;
    return radiance_at(h, -dir, bounces_, rng);
}

} // namespace svdag_sg_impl
