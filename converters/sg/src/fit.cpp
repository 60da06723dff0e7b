// fit.cpp - svdag_sg_fit: the octree over the baked voxels, the node light
// fields (each node's is the mean of the voxels below it, the union of its
// children's), and the fits level by level into a stream.
//
// The consistent fit of free lobes: the root is fitted from a greedy start;
// every node of the next level starts from its parent's lobes and is then
// refined in Jacobi sweeps, each pulling every lobe toward the mean of the
// same lobe in the node's 26 neighbours and its parent (as they were after
// the previous sweep, so the result does not depend on the order or the
// thread count). Neighbouring voxels thus descend from the same lobes and
// are held together where their data agree: lobe k stays "the same lobe"
// across the surface, which is what filtering between voxels needs.
#include <algorithm>
#include <chrono>
#include <cstring>
#include <memory>
#include <new>
#include <unordered_map>

#include "fit_baselines.hpp"
#include "fit_free.hpp"
#include "light_field.hpp"
#include "stream.hpp"

using namespace svdag_sg_impl;

namespace {

double now() {
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch())
        .count();
}

struct Level {
    std::vector<uint64_t> codes;      // Morton codes at this level, ascending
    std::vector<uint32_t> voxels;     // voxels below each node
    std::vector<uint64_t> parent;     // index of the parent node (level - 1)
    std::vector<float> data;          // node light fields (empty at the leaf level)
    std::vector<Vec3> normals;        // mean surface normal of the voxels below
    const float *leaf_data = nullptr; // the leaf level's: the light field itself
    const float *node(uint64_t i, uint32_t values) const {
        return leaf_data ? leaf_data + size_t(i) * values : &data[size_t(i) * values];
    }
};

// Levels 0 (root) .. depth (voxels) of the voxels' octree, with node data
// built bottom-up: channels values per texel.
std::vector<Level> build_levels(const svdag_sg_light_field &lf, const float *leaf_data,
                                uint32_t channels) {
    const uint32_t depth = lf.depth, values = lf.texel_count() * channels;
    std::vector<Level> levels(depth + 1);
    Level &leaf = levels[depth];
    leaf.codes.resize(size_t(lf.voxel_count));
    for (uint64_t v = 0; v < lf.voxel_count; v++)
        leaf.codes[size_t(v)] =
            svdag_morton_encode(lf.xyz[v * 3], lf.xyz[v * 3 + 1], lf.xyz[v * 3 + 2]);
    leaf.voxels.assign(size_t(lf.voxel_count), 1);
    leaf.leaf_data = leaf_data;
    leaf.normals.resize(size_t(lf.voxel_count));
    for (uint64_t v = 0; v < lf.voxel_count; v++)
        leaf.normals[size_t(v)] = normalize(Vec3(lf.surfaces[v].normal));
    for (uint32_t l = depth; l-- > 0;) {
        Level &child = levels[l + 1], &node = levels[l];
        child.parent.resize(child.codes.size());
        for (size_t i = 0; i < child.codes.size(); i++) {
            uint64_t code = child.codes[i] >> 3;
            if (node.codes.empty() || node.codes.back() != code) {
                node.codes.push_back(code);
                node.voxels.push_back(0);
            }
            child.parent[i] = node.codes.size() - 1;
            node.voxels.back() += child.voxels[i];
        }
        node.data.assign(node.codes.size() * values, 0.0f);
        node.normals.assign(node.codes.size(), Vec3());
        for (size_t i = 0; i < child.codes.size(); i++) {
            float w = float(child.voxels[i]);
            node.normals[size_t(child.parent[i])] += child.normals[i] * w;
            const float *src = child.node(i, values);
            float *dst = &node.data[size_t(child.parent[i]) * values];
            for (uint32_t k = 0; k < values; k++) dst[k] += w * src[k];
        }
        for (size_t i = 0; i < node.codes.size(); i++) {
            node.normals[i] = normalize(node.normals[i]);
            float inv = 1.0f / float(node.voxels[i]);
            float *dst = &node.data[i * values];
            for (uint32_t k = 0; k < values; k++) dst[k] *= inv;
        }
    }
    return levels;
}

void morton_decode3(uint64_t code, int64_t c[3]) {
    uint32_t x, y, z;
    svdag_morton_decode(code, &x, &y, &z);
    c[0] = x;
    c[1] = y;
    c[2] = z;
}

struct FitContext {
    const svdag_sg_fit_options &o;
    const svdag_sg_light_field &lf;
    uint32_t channels;
    const char *stage;
    float below_weight() const {
        float w = o.below_surface_weight;
        return w > 0 ? std::min(w, 1.0f) : 0.1f;
    }
    // Texel weights of a node with mean normal n: solid angles, scaled
    // down below the surface.
    void weights(Vec3 n, std::vector<float> &out) const {
        out.resize(lf.texel_count());
        float below = below_weight();
        for (uint32_t t = 0; t < lf.texel_count(); t++)
            out[t] = lf.oct.solid_angle(t) * (dot(lf.oct.direction(t), n) >= 0 ? 1.0f : below);
    }
    void progress(uint64_t done, uint64_t total) const {
        if (o.progress) o.progress(o.progress_user, stage, done, total);
    }
};

// The mean of lobe sets (same index = same lobe): axes weighted by the
// lobes' energies (a lobe that carries nothing barely votes), log
// sharpness and amplitudes averaged.
void mean_lobes(const std::vector<const Lobe *> &sets, uint32_t k_count, uint32_t channels,
                Lobe *out) {
    for (uint32_t k = 0; k < k_count; k++) {
        Vec3 axis;
        double log_s = 0, amp[3] = {0, 0, 0}, total = 0;
        for (const Lobe *set : sets) total += lobe_energy(set[k], channels);
        double floor_w = total / double(sets.size()) * 1e-3 + 1e-30;
        for (const Lobe *set : sets) {
            const Lobe &l = set[k];
            axis += l.axis * float(lobe_energy(l, channels) + floor_w);
            log_s += std::log(l.sharpness);
            for (int c = 0; c < 3; c++) amp[c] += l.amplitude[c];
        }
        out[k].axis = length(axis) > 0 ? normalize(axis) : sets[0][k].axis;
        out[k].sharpness = float(std::exp(log_s / double(sets.size())));
        for (int c = 0; c < 3; c++) out[k].amplitude[c] = float(amp[c] / double(sets.size()));
    }
}

// Free lobes for every node of every level: lobes[l][node * K + k].
svdag_result fit_free_consistent(const FitContext &ctx, const std::vector<Level> &levels,
                                 const FreeFitter &fitter, std::vector<std::vector<Lobe>> &lobes) {
    const svdag_sg_fit_options &o = ctx.o;
    const uint32_t k_count = fitter.settings().lobes, values = ctx.lf.texel_count() * ctx.channels;
    const uint32_t depth = uint32_t(levels.size() - 1);
    const float beta = o.smoothness < 0 ? 0.0f : (o.smoothness > 0 ? o.smoothness : 0.002f);
    const uint32_t iterations = o.iterations ? o.iterations : 4, sweeps = o.sweeps ? o.sweeps : 3;
    lobes.assign(depth + 1, {});
    uint64_t total_nodes = 0, done_nodes = 0;
    for (const Level &l : levels) total_nodes += l.codes.size();
    {
        FitWorkspace ws;
        std::vector<float> w;
        ctx.weights(levels[0].normals[0], w);
        ws.weights = w.data();
        lobes[0].resize(k_count);
        const float *y = levels[0].node(0, values);
        fitter.greedy_init(y, lobes[0].data(), ws);
        fitter.refine(y, lobes[0].data(), nullptr, 0, 30, ws);
        for (int i = 0; i < int(k_count) && fitter.reseed_dead_lobes(y, lobes[0].data(), ws); i++)
            fitter.refine(y, lobes[0].data(), nullptr, 0, 10, ws);
        done_nodes = 1;
    }
    for (uint32_t l = 1; l <= depth; l++) {
        const Level &level = levels[l];
        const size_t count = level.codes.size();
        std::vector<Lobe> current(count * k_count), next(count * k_count);
        for (size_t i = 0; i < count; i++)
            std::copy_n(&lobes[l - 1][size_t(level.parent[i]) * k_count], k_count,
                        &current[i * k_count]);
        std::unordered_map<uint64_t, uint32_t> index;
        index.reserve(count * 2);
        for (size_t i = 0; i < count; i++) index[level.codes[i]] = uint32_t(i);
        // 26-neighbourhoods, found once.
        std::vector<uint32_t> neighbours;
        std::vector<uint32_t> first(count + 1, 0);
        const int64_t side = int64_t(1) << l;
        for (size_t i = 0; i < count; i++) {
            int64_t c[3];
            morton_decode3(level.codes[i], c);
            for (int dz = -1; dz <= 1; dz++)
                for (int dy = -1; dy <= 1; dy++)
                    for (int dx = -1; dx <= 1; dx++) {
                        if (!dx && !dy && !dz) continue;
                        int64_t x = c[0] + dx, y = c[1] + dy, z = c[2] + dz;
                        if (x < 0 || y < 0 || z < 0 || x >= side || y >= side || z >= side)
                            continue;
                        auto it =
                            index.find(svdag_morton_encode(uint32_t(x), uint32_t(y), uint32_t(z)));
                        if (it != index.end()) neighbours.push_back(it->second);
                    }
            first[i + 1] = uint32_t(neighbours.size());
        }
        for (uint32_t sweep = 0; sweep < sweeps; sweep++) {
            parallel_for(
                count, o.thread_count, 16,
                [&](uint64_t i) {
                    thread_local FitWorkspace ws;
                    thread_local std::vector<float> w;
                    ctx.weights(level.normals[i], w);
                    ws.weights = w.data();
                    std::vector<const Lobe *> sets;
                    sets.push_back(&lobes[l - 1][size_t(level.parent[i]) * k_count]);
                    for (uint32_t j = first[i]; j < first[i + 1]; j++)
                        sets.push_back(&current[size_t(neighbours[j]) * k_count]);
                    std::vector<Lobe> target(k_count);
                    mean_lobes(sets, k_count, ctx.channels, target.data());
                    Lobe *mine = &next[i * k_count];
                    std::copy_n(&current[i * k_count], k_count, mine);
                    const float *y = level.node(i, values);
                    fitter.refine(y, mine, target.data(), beta, iterations, ws);
                    if (sweep == 0 && fitter.reseed_dead_lobes(y, mine, ws))
                        fitter.refine(y, mine, target.data(), beta, iterations, ws);
                },
                [&](uint64_t done) {
                    if (sweep + 1 == sweeps) ctx.progress(done_nodes + done, total_nodes);
                });
            std::swap(current, next);
        }
        done_nodes += count;
        lobes[l] = std::move(current);
    }
    return SVDAG_OK;
}

void fit_free_independent(const FitContext &ctx, const std::vector<Level> &levels,
                          const FreeFitter &fitter, uint32_t first_level,
                          std::vector<std::vector<Lobe>> &lobes) {
    const uint32_t k_count = fitter.settings().lobes, values = ctx.lf.texel_count() * ctx.channels;
    const uint32_t iterations =
        (ctx.o.iterations ? ctx.o.iterations : 4) * (ctx.o.sweeps ? ctx.o.sweeps : 3) + 8;
    lobes.assign(levels.size(), {});
    uint64_t total = 0, base = 0;
    for (uint32_t l = first_level; l < levels.size(); l++) total += levels[l].codes.size();
    for (uint32_t l = first_level; l < levels.size(); l++) {
        const Level &level = levels[l];
        lobes[l].resize(level.codes.size() * k_count);
        parallel_for(
            level.codes.size(), ctx.o.thread_count, 16,
            [&](uint64_t i) {
                thread_local FitWorkspace ws;
                thread_local std::vector<float> w;
                ctx.weights(level.normals[i], w);
                ws.weights = w.data();
                Lobe *mine = &lobes[l][size_t(i) * k_count];
                const float *y = level.node(i, values);
                fitter.greedy_init(y, mine, ws);
                fitter.refine(y, mine, nullptr, 0, iterations, ws);
                if (fitter.reseed_dead_lobes(y, mine, ws))
                    fitter.refine(y, mine, nullptr, 0, iterations, ws);
                fitter.sort_by_energy(mine);
            },
            [&](uint64_t done) { ctx.progress(base + done, total); });
        base += level.codes.size();
    }
}

// Element order of a layout: leaf = voxels; LOD = every node in
// depth-first pre-order (a node before its children, children in Morton
// order), i.e. sorted by (code << 3 (depth - level), level).
void assign_elements(const std::vector<Level> &levels, svdag_sg_layout layout, svdag_sg_stream &s) {
    const uint32_t depth = uint32_t(levels.size() - 1);
    s.level_codes.assign(depth + 1, {});
    s.level_elements.assign(depth + 1, {});
    for (uint32_t l = 0; l <= depth; l++) {
        s.level_codes[l] = levels[l].codes;
        s.level_elements[l].assign(levels[l].codes.size(), UINT64_MAX);
    }
    s.voxel_codes = levels[depth].codes;
    if (layout == SVDAG_SG_LAYOUT_LEAF) {
        for (size_t i = 0; i < levels[depth].codes.size(); i++) s.level_elements[depth][i] = i;
        s.element_count = levels[depth].codes.size();
        return;
    }
    struct Key {
        uint64_t code;
        uint32_t level;
        uint64_t node;
    };
    std::vector<Key> keys;
    for (uint32_t l = 0; l <= depth; l++)
        for (size_t i = 0; i < levels[l].codes.size(); i++)
            keys.push_back({levels[l].codes[i] << (3 * (depth - l)), l, i});
    std::sort(keys.begin(), keys.end(), [](const Key &a, const Key &b) {
        return a.code != b.code ? a.code < b.code : a.level < b.level;
    });
    for (size_t e = 0; e < keys.size(); e++) s.level_elements[keys[e].level][keys[e].node] = e;
    s.element_count = keys.size();
}

// Writes per-node values (FREE: lobes; else linear coefficients) into the
// stream's params in element order.
void store_free(const std::vector<std::vector<Lobe>> &lobes, uint32_t k_count, svdag_sg_stream &s) {
    s.params.assign(size_t(s.element_count) * 7 * k_count, 0.0f);
    for (size_t l = 0; l < lobes.size(); l++)
        for (size_t i = 0; i < s.level_elements[l].size(); i++) {
            uint64_t e = s.level_elements[l][i];
            if (e == UINT64_MAX || lobes[l].empty()) continue;
            for (uint32_t k = 0; k < k_count; k++) {
                const Lobe &lb = lobes[l][i * k_count + k];
                float *p = &s.params[(size_t(e) * k_count + k) * 7];
                p[0] = lb.axis.x;
                p[1] = lb.axis.y;
                p[2] = lb.axis.z;
                p[3] = lb.sharpness;
                for (int c = 0; c < 3; c++) p[4 + c] = lb.amplitude[c];
            }
        }
}

// The sharpness of fixed lobes: the best of a few multiples of K on a
// voxel subsample (about as wide as the axes are apart, give or take).
float choose_fixed_sharpness(const FitContext &ctx, const Level &leaf, const float *data,
                             uint32_t channels, uint32_t k_count) {
    const svdag_sg_light_field &lf = ctx.lf;
    std::vector<float> w;
    const uint32_t texels = lf.texel_count();
    uint64_t step = std::max<uint64_t>(1, lf.voxel_count / 500);
    float best_s = float(k_count) * 0.25f;
    double best = INFINITY;
    for (float f : {0.0625f, 0.125f, 0.25f, 0.5f, 1.0f, 2.0f}) {
        float sharp = std::max(0.5f, f * float(k_count));
        FixedFitter fitter(lf.oct, k_count, sharp, channels);
        std::vector<float> amp(size_t(k_count) * channels);
        double err = 0;
        for (uint64_t v = 0; v < lf.voxel_count; v += step) {
            const float *y = data + size_t(v) * texels * channels;
            ctx.weights(leaf.normals[size_t(v)], w);
            fitter.fit(y, amp.data(), w.data());
            for (uint32_t t = 0; t < texels; t++) {
                Vec3 d = lf.oct.direction(t);
                for (uint32_t c = 0; c < channels; c++) {
                    double m = 0;
                    for (uint32_t k = 0; k < k_count; k++)
                        m += amp[k * channels + c] *
                             std::exp(sharp * (dot(fitter.axes()[k], d) - 1.0f));
                    double r = m - y[t * channels + c];
                    err += w[t] * r * r;
                }
            }
        }
        if (err < best) {
            best = err;
            best_s = sharp;
        }
    }
    return best_s;
}

svdag_result fit_stream(const FitContext &ctx, svdag_sg_semantic semantic, svdag_sg_basis basis,
                        uint32_t count, std::unique_ptr<svdag_sg_stream> &out, svdag_error *error) {
    const svdag_sg_light_field &lf = ctx.lf;
    const svdag_sg_fit_options &o = ctx.o;
    const uint32_t channels = ctx.channels, texels = lf.texel_count(), values = texels * channels;
    const float *data =
        semantic == SVDAG_SG_SEMANTIC_VISIBILITY ? lf.visibility.data() : lf.radiance.data();
    std::unique_ptr<svdag_sg_stream> s(new svdag_sg_stream);
    s->semantic = semantic;
    s->basis = basis;
    s->channel_count = channels;
    s->layout = o.layout;
    s->depth = lf.depth;
    s->kernel_sharpness = semantic == SVDAG_SG_SEMANTIC_VISIBILITY ? lf.visibility_sharpness : 0.0f;
    std::vector<Level> levels = build_levels(lf, data, channels);
    assign_elements(levels, o.layout, *s);
    const uint32_t depth = lf.depth;
    const uint32_t first_level = o.layout == SVDAG_SG_LAYOUT_LOD ? 0 : depth;
    if (basis == SVDAG_SG_BASIS_FREE) {
        s->lobe_count = s->coefficient_count = count;
        s->encoding = channels == 1 ? SVDAG_SG_ENCODING_MONO8
                                    : (o.encoding ? o.encoding : SVDAG_SG_ENCODING_RGB8);
        if (channels == 3 && s->encoding != SVDAG_SG_ENCODING_RGB8 &&
            s->encoding != SVDAG_SG_ENCODING_RGB12)
            return fail(error, SVDAG_ERR_INVALID_ARGUMENT, "unknown lobe encoding %u", s->encoding);
        FreeFitSettings fs;
        fs.lobes = count;
        fs.channels = channels;
        // Lobes narrower than the map's texel spacing fit the samples, not
        // the light field between them: sharpness at most R^2 / pi.
        fs.max_sharpness = std::max(8.0f, float(lf.directions) * float(lf.directions) / kPi);
        FreeFitter fitter(lf.oct, fs);
        std::vector<std::vector<Lobe>> lobes;
        if (o.ordering == SVDAG_SG_ORDER_INDEPENDENT)
            fit_free_independent(ctx, levels, fitter, first_level, lobes);
        else
            fit_free_consistent(ctx, levels, fitter, lobes);
        store_free(lobes, count, *s);
    } else {
        const bool fixed = basis == SVDAG_SG_BASIS_FIXED;
        s->lobe_count = count;
        s->coefficient_count = fixed ? count : sh_count(count);
        s->encoding = 0;
        std::unique_ptr<FixedFitter> ff;
        std::unique_ptr<ShFitter> sf;
        if (fixed) {
            s->fixed_sharpness = choose_fixed_sharpness(ctx, levels[depth], data, channels, count);
            ff.reset(new FixedFitter(lf.oct, count, s->fixed_sharpness, channels));
            for (const Vec3 &a : ff->axes())
                s->fixed_axes.insert(s->fixed_axes.end(), {a.x, a.y, a.z});
        } else {
            sf.reset(new ShFitter(lf.oct, count, channels));
        }
        const uint32_t n = s->coefficient_count;
        s->params.assign(size_t(s->element_count) * 3 * n, 0.0f);
        uint64_t total = 0, base = 0;
        for (uint32_t l = first_level; l <= depth; l++) total += levels[l].codes.size();
        for (uint32_t l = first_level; l <= depth; l++) {
            const Level &level = levels[l];
            parallel_for(
                level.codes.size(), o.thread_count, 64,
                [&](uint64_t i) {
                    float v[64 * 3];
                    thread_local std::vector<float> w;
                    ctx.weights(level.normals[i], w);
                    if (fixed)
                        ff->fit(level.node(i, values), v, w.data());
                    else
                        sf->fit(level.node(i, values), v, w.data());
                    float *p = &s->params[size_t(s->level_elements[l][i]) * 3 * n];
                    for (uint32_t k = 0; k < n; k++)
                        for (uint32_t c = 0; c < 3; c++)
                            p[k * 3 + c] = v[k * channels + (channels == 1 ? 0 : c)];
                },
                [&](uint64_t done) { ctx.progress(base + done, total); });
            base += level.codes.size();
        }
    }
    s->quantize();
    out = std::move(s);
    return SVDAG_OK;
}

} // namespace

extern "C" svdag_result svdag_sg_fit(const svdag_sg_light_field *lf,
                                     const svdag_sg_fit_options *options,
                                     svdag_sg_stream **out_stream, svdag_sg_stream **out_visibility,
                                     svdag_sg_fit_stats *out_stats, svdag_error *error) {
    if (!lf || !out_stream) return fail(error, SVDAG_ERR_INVALID_ARGUMENT, "NULL argument");
    *out_stream = nullptr;
    if (out_visibility) *out_visibility = nullptr;
    svdag_sg_fit_options o;
    svdag_result valid = options_in(options, o, "svdag_sg_fit_options", error);
    if (valid) return valid;
    uint32_t count = o.lobe_count;
    switch (o.basis) {
    case SVDAG_SG_BASIS_FREE:
        if (!count) count = 8;
        if (count > 16)
            return fail(error, SVDAG_ERR_INVALID_ARGUMENT, "%u free lobes: at most 16", count);
        break;
    case SVDAG_SG_BASIS_FIXED:
        if (!count) count = 16;
        if (count > 64)
            return fail(error, SVDAG_ERR_INVALID_ARGUMENT, "%u fixed lobes: at most 64", count);
        break;
    case SVDAG_SG_BASIS_SH:
        if (!count) count = 2;
        if (count > 3)
            return fail(error, SVDAG_ERR_INVALID_ARGUMENT, "SH degree %u: at most 3", count);
        break;
    default: return fail(error, SVDAG_ERR_INVALID_ARGUMENT, "unknown basis %d", int(o.basis));
    }
    if (o.layout != SVDAG_SG_LAYOUT_LEAF && o.layout != SVDAG_SG_LAYOUT_LOD)
        return fail(error, SVDAG_ERR_INVALID_ARGUMENT, "unknown layout %d", int(o.layout));
    if (o.ordering != SVDAG_SG_ORDER_CONSISTENT && o.ordering != SVDAG_SG_ORDER_INDEPENDENT)
        return fail(error, SVDAG_ERR_INVALID_ARGUMENT, "unknown ordering %d", int(o.ordering));
    if (o.visibility_lobe_count > 16)
        return fail(error, SVDAG_ERR_INVALID_ARGUMENT, "%u visibility lobes: at most 16",
                    o.visibility_lobe_count);
    if (!(o.below_surface_weight >= 0) || o.below_surface_weight > 1)
        return fail(error, SVDAG_ERR_INVALID_ARGUMENT, "below_surface_weight outside 0..1");
    if (o.visibility_lobe_count && lf->visibility.empty())
        return fail(error, SVDAG_ERR_NOT_FOUND, "the light field was baked without visibility");
    double t0 = now();
    std::unique_ptr<svdag_sg_stream> stream, visibility;
    try {
        FitContext ctx{o, *lf, 3, "fit"};
        svdag_result r = fit_stream(ctx, SVDAG_SG_SEMANTIC_RADIANCE, o.basis, count, stream, error);
        if (r) return r;
        if (o.visibility_lobe_count) {
            FitContext vctx{o, *lf, 1, "fit visibility"};
            r = fit_stream(vctx, SVDAG_SG_SEMANTIC_VISIBILITY, SVDAG_SG_BASIS_FREE,
                           o.visibility_lobe_count, visibility, error);
            if (r) return r;
        }
    } catch (const std::bad_alloc &) {
        return fail(error, SVDAG_ERR_OUT_OF_MEMORY, "out of memory while fitting");
    }
    double seconds = now() - t0;
    if (out_stats) {
        std::memset(out_stats, 0, sizeof *out_stats);
        out_stats->element_count = stream->element_count;
        out_stats->seconds = seconds;
        svdag_sg_error_stats e;
        if (svdag_sg_stream_error(stream.get(), lf, 0, &e) == SVDAG_OK) {
            out_stats->relative_rmse = e.relative_rmse;
            out_stats->psnr = e.psnr;
        }
        if (svdag_sg_stream_error(stream.get(), lf, 1, &e) == SVDAG_OK) {
            out_stats->relative_rmse_quantized = e.relative_rmse;
            out_stats->psnr_quantized = e.psnr;
        }
    }
    *out_stream = stream.release();
    if (out_visibility) *out_visibility = visibility.release();
    return SVDAG_OK;
}
