// stream.cpp - evaluation, quantization and measurements of svdag_sg_stream
// (stream.hpp), and their C entry points.
#include "stream.hpp"

#include <algorithm>
#include <cstring>
#include <unordered_map>

#include "fit_baselines.hpp"
#include "light_field.hpp"
#include "sg_codec.h"

using namespace svdag_sg_impl;

namespace {

uint16_t get16(const uint8_t *p) { return uint16_t(p[0] | p[1] << 8); }
void put16(uint8_t *p, uint16_t v) {
    p[0] = uint8_t(v);
    p[1] = uint8_t(v >> 8);
}

} // namespace

namespace svdag_sg_impl {

bool stream_description_valid(const svdag_sg_stream &s) {
    if (s.channel_count != 1 && s.channel_count != 3) return false;
    switch (s.basis) {
    case SVDAG_SG_BASIS_FREE:
        if (s.lobe_count < 1 || s.lobe_count > 16 || s.coefficient_count != s.lobe_count)
            return false;
        if (s.channel_count == 3 && s.encoding != SVDAG_SG_ENCODING_RGB8 &&
            s.encoding != SVDAG_SG_ENCODING_RGB12)
            return false;
        if (s.channel_count == 1 && s.encoding != SVDAG_SG_ENCODING_MONO8) return false;
        break;
    case SVDAG_SG_BASIS_FIXED:
        if (s.lobe_count < 1 || s.lobe_count > 64 || s.coefficient_count != s.lobe_count ||
            s.encoding != 0 || !(s.fixed_sharpness > 0) ||
            s.fixed_axes.size() != size_t(s.lobe_count) * 3)
            return false;
        break;
    case SVDAG_SG_BASIS_SH:
        if (s.lobe_count < 1 || s.lobe_count > 3 || s.coefficient_count != sh_count(s.lobe_count) ||
            s.encoding != 0)
            return false;
        break;
    default: return false;
    }
    if (s.semantic == SVDAG_SG_SEMANTIC_VISIBILITY &&
        (s.channel_count != 1 || !(s.kernel_sharpness > 0)))
        return false;
    if (s.semantic != SVDAG_SG_SEMANTIC_RADIANCE && s.semantic != SVDAG_SG_SEMANTIC_VISIBILITY)
        return false;
    if (s.layout != SVDAG_SG_LAYOUT_LEAF && s.layout != SVDAG_SG_LAYOUT_LOD) return false;
    if (s.depth < 2 || s.depth > 21) return false;
    return s.element_bytes == s.stored_element_bytes();
}

} // namespace svdag_sg_impl

uint32_t svdag_sg_stream::stored_element_bytes() const {
    if (basis == SVDAG_SG_BASIS_FREE) return lobe_count * svdag_sg_codec_lobe_bytes(encoding);
    return coefficient_count * channel_count * 2;
}

void svdag_sg_stream::quantize() {
    element_bytes = stored_element_bytes();
    data.assign(size_t(element_count) * element_bytes, 0);
    const uint32_t fpe = floats_per_element();
    for (uint64_t e = 0; e < element_count; e++) {
        const float *p = &params[size_t(e) * fpe];
        uint8_t *o = &data[size_t(e) * element_bytes];
        if (basis == SVDAG_SG_BASIS_FREE) {
            uint32_t lb = svdag_sg_codec_lobe_bytes(encoding);
            for (uint32_t k = 0; k < lobe_count; k++)
                svdag_sg_codec_encode_lobe(encoding, p + 7 * k, p[7 * k + 3], p + 7 * k + 4,
                                           o + k * lb);
        } else {
            for (uint32_t i = 0; i < coefficient_count; i++)
                for (uint32_t c = 0; c < channel_count; c++)
                    put16(o + (i * channel_count + c) * 2, svdag_sg_codec_half(p[i * 3 + c]));
        }
    }
}

namespace {

// FIXED and SH evaluation from per-coefficient values (channels 1 or 3).
void eval_linear(const svdag_sg_stream &s, const float *values, uint32_t stride, const float v[3],
                 float out[3]) {
    out[0] = out[1] = out[2] = 0;
    Vec3 d(v);
    if (s.basis == SVDAG_SG_BASIS_FIXED) {
        for (uint32_t k = 0; k < s.coefficient_count; k++) {
            float g = std::exp(s.fixed_sharpness *
                               (std::fmin(dot(Vec3(&s.fixed_axes[k * 3]), d), 1.0f) - 1.0f));
            for (uint32_t c = 0; c < 3; c++)
                out[c] += g * values[k * stride + (s.channel_count == 1 ? 0 : c)];
        }
    } else {
        float b[16];
        sh_basis(s.lobe_count, d, b);
        for (uint32_t i = 0; i < s.coefficient_count; i++)
            for (uint32_t c = 0; c < 3; c++)
                out[c] += b[i] * values[i * stride + (s.channel_count == 1 ? 0 : c)];
        // Radiance is not negative; SH ringing below zero is clipped.
        for (uint32_t c = 0; c < 3; c++) out[c] = std::max(out[c], 0.0f);
    }
}

} // namespace

void svdag_sg_stream::eval_quantized(uint64_t element, const float v[3], float out[3]) const {
    out[0] = out[1] = out[2] = 0;
    if (element >= element_count) return;
    const uint8_t *p = &data[size_t(element) * element_bytes];
    if (basis == SVDAG_SG_BASIS_FREE) {
        svdag_sg_codec_eval(encoding, p, lobe_count, v, out);
        return;
    }
    float values[64 * 3];
    for (uint32_t i = 0; i < coefficient_count * channel_count; i++)
        values[i] = svdag_sg_codec_half_value(get16(p + 2 * i));
    eval_linear(*this, values, channel_count, v, out);
}

void svdag_sg_stream::eval_params(uint64_t element, const float v[3], float out[3]) const {
    out[0] = out[1] = out[2] = 0;
    if (element >= element_count) return;
    if (params.empty()) {
        eval_quantized(element, v, out);
        return;
    }
    const float *p = &params[size_t(element) * floats_per_element()];
    if (basis == SVDAG_SG_BASIS_FREE) {
        Vec3 d(v);
        for (uint32_t k = 0; k < lobe_count; k++) {
            const float *l = p + 7 * k;
            float g = std::exp(l[3] * (std::fmin(dot(Vec3(l), d), 1.0f) - 1.0f));
            for (uint32_t c = 0; c < 3; c++) out[c] += g * l[4 + (channel_count == 1 ? 0 : c)];
        }
        return;
    }
    eval_linear(*this, p, 3, v, out);
}

extern "C" void svdag_sg_stream_destroy(svdag_sg_stream *stream) { delete stream; }

extern "C" void svdag_sg_stream_get_info(const svdag_sg_stream *s, svdag_sg_stream_info *out) {
    std::memset(out, 0, sizeof *out);
    if (!s) return;
    out->semantic = s->semantic;
    out->basis = s->basis;
    out->lobe_count = s->lobe_count;
    out->coefficient_count = s->coefficient_count;
    out->channel_count = s->channel_count;
    out->encoding = s->encoding;
    out->layout = s->layout;
    out->element_count = s->element_count;
    out->element_bytes = s->element_bytes;
    out->depth = s->depth;
    out->fixed_sharpness = s->fixed_sharpness;
    out->kernel_sharpness = s->kernel_sharpness;
}

extern "C" const uint8_t *svdag_sg_stream_data(const svdag_sg_stream *s) {
    return s ? s->data.data() : nullptr;
}

extern "C" const float *svdag_sg_stream_fixed_axes(const svdag_sg_stream *s) {
    return s && !s->fixed_axes.empty() ? s->fixed_axes.data() : nullptr;
}

extern "C" void svdag_sg_stream_eval(const svdag_sg_stream *s, uint64_t element,
                                     const float direction[3], float out_rgb[3]) {
    s->eval_quantized(element, direction, out_rgb);
}

extern "C" void svdag_sg_stream_eval_unquantized(const svdag_sg_stream *s, uint64_t element,
                                                 const float direction[3], float out_rgb[3]) {
    s->eval_params(element, direction, out_rgb);
}

extern "C" svdag_result svdag_sg_stream_lobes(const svdag_sg_stream *s, uint64_t element,
                                              svdag_sg_lobe_value *out, size_t capacity) {
    if (!s || !out) return SVDAG_ERR_INVALID_ARGUMENT;
    if (s->basis != SVDAG_SG_BASIS_FREE) return SVDAG_ERR_INVALID_ARGUMENT;
    if (element >= s->element_count) return SVDAG_ERR_OUT_OF_BOUNDS;
    if (capacity < s->lobe_count) return SVDAG_ERR_INVALID_ARGUMENT;
    uint32_t lb = svdag_sg_codec_lobe_bytes(s->encoding);
    for (uint32_t k = 0; k < s->lobe_count; k++)
        svdag_sg_codec_decode_lobe(s->encoding,
                                   &s->data[size_t(element) * s->element_bytes + k * lb],
                                   out[k].axis, &out[k].sharpness, out[k].amplitude);
    return SVDAG_OK;
}

extern "C" uint64_t svdag_sg_stream_element_of(const svdag_sg_stream *s, uint64_t voxel,
                                               uint32_t level) {
    if (!s || voxel >= s->voxel_codes.size()) {
        if (s && s->layout == SVDAG_SG_LAYOUT_LEAF && voxel < s->element_count) return voxel;
        return UINT64_MAX;
    }
    if (s->layout == SVDAG_SG_LAYOUT_LEAF) return voxel;
    if (level > s->depth) return UINT64_MAX;
    uint64_t code = s->voxel_codes[voxel] >> (3 * (s->depth - level));
    const std::vector<uint64_t> &codes = s->level_codes[level];
    auto it = std::lower_bound(codes.begin(), codes.end(), code);
    if (it == codes.end() || *it != code) return UINT64_MAX;
    return s->level_elements[level][size_t(it - codes.begin())];
}

namespace {

// Target values of a voxel for a stream (radiance or visibility).
const float *voxel_data(const svdag_sg_stream &s, const svdag_sg_light_field &lf, uint64_t v) {
    return s.semantic == SVDAG_SG_SEMANTIC_VISIBILITY ? lf.voxel_visibility(v)
                                                      : lf.voxel_radiance(v);
}

uint64_t leaf_element(const svdag_sg_stream &s, uint64_t v) {
    return s.layout == SVDAG_SG_LAYOUT_LEAF ? v : svdag_sg_stream_element_of(&s, v, s.depth);
}

// The 99.9th percentile of a voxel subsample's values: the PSNR peak
// (robust against a few bright texels).
double robust_peak(const svdag_sg_stream &s, const svdag_sg_light_field &lf) {
    std::vector<float> values;
    uint32_t texels = lf.texel_count();
    uint64_t step = std::max<uint64_t>(1, lf.voxel_count / 2000);
    for (uint64_t v = 0; v < lf.voxel_count; v += step) {
        const float *y = voxel_data(s, lf, v);
        values.insert(values.end(), y, y + size_t(texels) * s.channel_count);
    }
    if (values.empty()) return 1;
    size_t k = size_t(double(values.size() - 1) * 0.999);
    std::nth_element(values.begin(), values.begin() + ptrdiff_t(k), values.end());
    return std::max(double(values[k]), 1e-12);
}

} // namespace

extern "C" svdag_result svdag_sg_stream_error(const svdag_sg_stream *s,
                                              const svdag_sg_light_field *lf, int quantized,
                                              svdag_sg_error_stats *out) {
    if (!s || !lf || !out) return SVDAG_ERR_INVALID_ARGUMENT;
    std::memset(out, 0, sizeof *out);
    if (s->semantic == SVDAG_SG_SEMANTIC_VISIBILITY && lf->visibility.empty())
        return SVDAG_ERR_NOT_FOUND;
    if (s->depth != lf->depth) return SVDAG_ERR_INVALID_ARGUMENT;
    const uint32_t texels = lf->texel_count(), ch = s->channel_count;
    uint64_t n = lf->voxel_count;
    std::vector<double> err(size_t(n), 0.0), energy(size_t(n), 0.0);
    parallel_for(n, 0, 64, [&](uint64_t v) {
        uint64_t e = leaf_element(*s, v);
        const float *y = voxel_data(*s, *lf, v);
        double se = 0, sy = 0;
        Vec3 normal = normalize(Vec3(lf->surfaces[v].normal));
        for (uint32_t t = 0; t < texels; t++) {
            Vec3 d = lf->oct.direction(t);
            if (dot(d, normal) < 0) continue; // mirrored values: not measured
            float dir[3] = {d.x, d.y, d.z}, m[3];
            if (quantized)
                s->eval_quantized(e, dir, m);
            else
                s->eval_params(e, dir, m);
            double w = lf->oct.solid_angle(t);
            for (uint32_t c = 0; c < ch; c++) {
                double r = double(m[c]) - y[t * ch + c];
                se += w * r * r;
                sy += w * double(y[t * ch + c]) * y[t * ch + c];
            }
        }
        err[size_t(v)] = se;
        energy[size_t(v)] = sy;
    });
    double se = 0, sy = 0;
    for (uint64_t v = 0; v < n; v++) {
        se += err[size_t(v)];
        sy += energy[size_t(v)];
    }
    out->samples = n * texels;
    out->relative_rmse = sy > 0 ? 100.0 * std::sqrt(se / sy) : 0.0;
    double mse = se / (2.0 * kPi * double(n) * ch); // a hemisphere per voxel
    double peak = robust_peak(*s, *lf);
    out->psnr = mse > 0 ? 10.0 * std::log10(peak * peak / mse) : 200.0;
    return SVDAG_OK;
}

extern "C" svdag_result svdag_sg_stream_filterability(const svdag_sg_stream *s,
                                                      const svdag_sg_light_field *lf,
                                                      svdag_sg_filter_stats *out) {
    if (!s || !lf || !out) return SVDAG_ERR_INVALID_ARGUMENT;
    std::memset(out, 0, sizeof *out);
    if (s->depth != lf->depth || s->params.empty()) return SVDAG_ERR_INVALID_ARGUMENT;
    if (s->semantic == SVDAG_SG_SEMANTIC_VISIBILITY && lf->visibility.empty())
        return SVDAG_ERR_NOT_FOUND;
    const uint32_t texels = lf->texel_count(), ch = s->channel_count;
    const uint64_t n = lf->voxel_count;
    std::unordered_map<uint64_t, uint64_t> index;
    index.reserve(size_t(n) * 2);
    for (uint64_t v = 0; v < n; v++)
        index[svdag_morton_encode(lf->xyz[v * 3], lf->xyz[v * 3 + 1], lf->xyz[v * 3 + 2])] = v;
    // Per voxel: its +x, +y, +z neighbours (each pair once).
    struct Acc {
        double interp = 0, blend = 0, energy = 0, angle = 0, angle_weight = 0;
        uint64_t pairs = 0;
    };
    std::vector<Acc> acc(static_cast<size_t>(n));
    const bool free_lobes = s->basis == SVDAG_SG_BASIS_FREE;
    const uint32_t fpe = s->floats_per_element();
    const uint32_t side = uint32_t(1) << lf->depth;
    parallel_for(n, 0, 64, [&](uint64_t v) {
        Acc &a = acc[size_t(v)];
        std::vector<float> mid(static_cast<size_t>(fpe));
        for (int axis = 0; axis < 3; axis++) {
            uint32_t c[3] = {lf->xyz[v * 3], lf->xyz[v * 3 + 1], lf->xyz[v * 3 + 2]};
            if (c[axis] + 1 >= side) continue;
            c[axis]++;
            auto it = index.find(svdag_morton_encode(c[0], c[1], c[2]));
            if (it == index.end()) continue;
            uint64_t w = it->second;
            uint64_t ea = leaf_element(*s, v), eb = leaf_element(*s, w);
            const float *pa = &s->params[size_t(ea) * fpe], *pb = &s->params[size_t(eb) * fpe];
            const float *ya = voxel_data(*s, *lf, v), *yb = voxel_data(*s, *lf, w);
            if (free_lobes) {
                for (uint32_t k = 0; k < s->lobe_count; k++) {
                    const float *la = pa + 7 * k, *lb = pb + 7 * k;
                    Vec3 u = normalize(Vec3(la) + Vec3(lb));
                    mid[7 * k] = u.x;
                    mid[7 * k + 1] = u.y;
                    mid[7 * k + 2] = u.z;
                    for (int i = 3; i < 7; i++) mid[7 * k + i] = 0.5f * (la[i] + lb[i]);
                    float ena = la[4] + la[5] + la[6], enb = lb[4] + lb[5] + lb[6];
                    double wgt = double(ena) + enb;
                    float cosang = std::fmin(std::fmax(dot(Vec3(la), Vec3(lb)), -1.0f), 1.0f);
                    a.angle += wgt * std::acos(cosang) * 180.0 / 3.14159265358979;
                    a.angle_weight += wgt;
                }
            }
            Vec3 nab = normalize(Vec3(lf->surfaces[v].normal) + Vec3(lf->surfaces[w].normal));
            for (uint32_t t = 0; t < texels; t++) {
                Vec3 d = lf->oct.direction(t);
                if (dot(d, nab) < 0) continue; // measured above the surface
                float dir[3] = {d.x, d.y, d.z}, ma[3], mb[3], mi[3] = {0, 0, 0};
                s->eval_params(ea, dir, ma);
                s->eval_params(eb, dir, mb);
                if (free_lobes) {
                    for (uint32_t k = 0; k < s->lobe_count; k++) {
                        const float *l = &mid[7 * k];
                        float g = std::exp(l[3] * (std::fmin(dot(Vec3(l), d), 1.0f) - 1.0f));
                        for (uint32_t cc = 0; cc < 3; cc++) mi[cc] += g * l[4 + (ch == 1 ? 0 : cc)];
                    }
                } else {
                    for (int cc = 0; cc < 3; cc++) mi[cc] = 0.5f * (ma[cc] + mb[cc]);
                }
                double wt = lf->oct.solid_angle(t);
                for (uint32_t cc = 0; cc < ch; cc++) {
                    double target = 0.5 * (double(ya[t * ch + cc]) + yb[t * ch + cc]);
                    double ri = mi[cc] - target, rb = 0.5 * (double(ma[cc]) + mb[cc]) - target;
                    a.interp += wt * ri * ri;
                    a.blend += wt * rb * rb;
                    a.energy += wt * target * target;
                }
            }
            a.pairs++;
        }
    });
    Acc total;
    for (const Acc &a : acc) {
        total.interp += a.interp;
        total.blend += a.blend;
        total.energy += a.energy;
        total.angle += a.angle;
        total.angle_weight += a.angle_weight;
        total.pairs += a.pairs;
    }
    out->pairs = total.pairs;
    if (total.pairs == 0) return SVDAG_OK;
    out->interpolated_rmse = total.energy > 0 ? 100.0 * std::sqrt(total.interp / total.energy) : 0;
    out->blended_rmse = total.energy > 0 ? 100.0 * std::sqrt(total.blend / total.energy) : 0;
    double peak = robust_peak(*s, *lf);
    double denom = 2.0 * kPi * double(total.pairs) * ch;
    out->interpolated_psnr =
        total.interp > 0 ? 10.0 * std::log10(peak * peak / (total.interp / denom)) : 200.0;
    out->blended_psnr =
        total.blend > 0 ? 10.0 * std::log10(peak * peak / (total.blend / denom)) : 200.0;
    out->mean_axis_angle = total.angle_weight > 0 ? total.angle / total.angle_weight : 0;
    return SVDAG_OK;
}
