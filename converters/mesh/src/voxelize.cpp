// voxelize.cpp - conservative voxelization without a dense grid, in Morton
// order, on all cores.
//
// Per part: (1) every triangle is binned into the 32^3 bricks its box
// overlaps (triangle/brick test for triangles spanning several); (2) the
// (brick Morton code, triangle) pairs are sorted; (3) workers take runs of
// bricks, rasterize the brick's triangles into a 32^3 bit mask indexed by
// the local Morton code, and read the set bits in order. Brick order times
// local order is global Morton order, so no sort of voxels is ever needed
// and memory is the output plus the pairs. (4) colors are computed per
// voxel inside the worker; (5) the calling thread hands finished runs to the
// sink strictly in order, so the output does not depend on the scheduling.
#include "voxelize.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstring>
#include <memory>
#include <mutex>
#include <new>
#include <thread>

#include <embree3/rtcore.h>

#include "color_transfer.hpp"
#include "part_geometry.hpp"
#include "raster.hpp"

namespace svdag_mesh_impl {

namespace {

double now_seconds() {
    using namespace std::chrono;
    return duration<double>(steady_clock::now().time_since_epoch()).count();
}

uint32_t thread_count_of(uint32_t requested) {
    if (requested) return std::min<uint32_t>(requested, 256);
    unsigned n = std::thread::hardware_concurrency();
    return n ? n : 1;
}

// Spreads the low 5 bits of v to bits 0, 3, 6, 9, 12.
uint32_t spread5(uint32_t v) {
    uint32_t r = 0;
    for (int i = 0; i < 5; i++) r |= ((v >> i) & 1u) << (3 * i);
    return r;
}

struct LocalMorton {
    uint32_t encode[3][32];
    uint8_t decode[32768][3];
    LocalMorton() {
        for (uint32_t i = 0; i < 32; i++)
            for (int k = 0; k < 3; k++) encode[k][i] = spread5(i) << k;
        for (uint32_t c = 0; c < 32768; c++)
            for (int k = 0; k < 3; k++) {
                uint32_t v = 0;
                for (int i = 0; i < 5; i++) v |= ((c >> (3 * i + k)) & 1u) << i;
                decode[c][k] = uint8_t(v);
            }
    }
};

const LocalMorton &local_morton() {
    static const LocalMorton table;
    return table;
}

struct BrickPair {
    uint64_t brick; // Morton code of the brick
    uint32_t triangle;
    bool operator<(const BrickPair &o) const {
        return brick != o.brick ? brick < o.brick : triangle < o.triangle;
    }
};

// Triangles of the part's meshes in the part's voxel space.
void build_part_geometry(const svdag_mesh_scene &scene, const PartSpec &spec,
                         const double world_min[3], double part_voxel_size, uint32_t depth,
                         uint32_t samples, PartGeometry &part) {
    part.depth = depth;
    part.resolution = 1u << depth;
    size_t n = 0;
    for (uint32_t m : spec.meshes) n += scene.meshes[m].indices.size() / 3;
    part.vertices.resize(n * 9 + 4, 0.0f);
    part.mesh_of.resize(n);
    part.first_of.resize(n);
    part.lod.resize(n, 0.0f);
    double inv = 1.0 / part_voxel_size;
    size_t t = 0;
    for (uint32_t m : spec.meshes) {
        const Mesh &mesh = scene.meshes[m];
        const Material &mat = scene.materials[mesh.material];
        const Texture *tex = mat.texture >= 0 ? &scene.textures[size_t(mat.texture)] : nullptr;
        for (size_t f = 0; f + 2 < mesh.indices.size(); f += 3, t++) {
            float *v = &part.vertices[t * 9];
            for (int c = 0; c < 3; c++)
                for (int k = 0; k < 3; k++)
                    v[c * 3 + k] = float(
                        (double(mesh.positions[mesh.indices[f + c] * 3 + k]) - world_min[k]) * inv);
            part.mesh_of[t] = m;
            part.first_of[t] = uint32_t(f);
            if (tex && !mesh.uvs.empty()) {
                // Texels per voxel edge: the square root of the ratio of the
                // triangle's texel area to its voxel-space area. Each of the
                // samples covers 1/samples of the voxel's patch.
                const uint32_t *idx = &mesh.indices[f];
                double w = tex->levels[0].width, h = tex->levels[0].height;
                double du1 = (mesh.uvs[idx[1] * 2] - mesh.uvs[idx[0] * 2]) * w;
                double dv1 = (mesh.uvs[idx[1] * 2 + 1] - mesh.uvs[idx[0] * 2 + 1]) * h;
                double du2 = (mesh.uvs[idx[2] * 2] - mesh.uvs[idx[0] * 2]) * w;
                double dv2 = (mesh.uvs[idx[2] * 2 + 1] - mesh.uvs[idx[0] * 2 + 1]) * h;
                double uv_area = std::fabs(du1 * dv2 - du2 * dv1);
                double e1[3], e2[3];
                for (int k = 0; k < 3; k++) {
                    e1[k] = double(v[3 + k]) - v[k];
                    e2[k] = double(v[6 + k]) - v[k];
                }
                double cx = e1[1] * e2[2] - e1[2] * e2[1], cy = e1[2] * e2[0] - e1[0] * e2[2],
                       cz = e1[0] * e2[1] - e1[1] * e2[0];
                double area = std::sqrt(cx * cx + cy * cy + cz * cz);
                double texels = area > 0 ? std::sqrt(uv_area / area) : 0;
                double footprint = texels / std::sqrt(double(std::max<uint32_t>(samples, 1)));
                part.lod[t] = footprint > 1 ? float(std::log2(footprint)) : 0.0f;
            }
        }
    }
}

// max_memory enforced while the work runs (the estimate is checked before
// it starts; these catch an estimate that was too low).
struct Budget {
    uint64_t max_memory = 0; // 0: none (UINT64_MAX given by the caller)
    uint64_t bytes_per_voxel = kBytesPerVoxel;
    uint64_t voxels = 0; // handed to the sink so far, all parts
    bool voxels_fit(uint64_t more) const {
        return max_memory == 0 || (voxels + more) <= max_memory / bytes_per_voxel;
    }
};

svdag_result over_budget(svdag_error *error, const Budget &budget, const char *what) {
    return fail(
        error, SVDAG_ERR_LIMIT_EXCEEDED,
        "%s: more memory than the limit of %llu bytes (max_memory); use a lower resolution or "
        "raise the limit",
        what, (unsigned long long)budget.max_memory);
}

struct ChunkOut {
    std::vector<uint32_t> xyz;
    std::vector<uint8_t> attributes;
    uint64_t queries = 0, fallbacks = 0;
    bool done = false;
};

} // namespace

std::vector<PartSpec> part_specs(const svdag_mesh_scene &scene, svdag_mesh_parts mode) {
    std::vector<PartSpec> parts;
    if (scene.is_point_cloud || mode == SVDAG_MESH_PARTS_NONE) {
        PartSpec all;
        for (uint32_t m = 0; m < scene.meshes.size(); m++) all.meshes.push_back(m);
        parts.push_back(all);
    } else if (mode == SVDAG_MESH_PARTS_PER_MESH) {
        for (uint32_t m = 0; m < scene.meshes.size(); m++) {
            PartSpec p;
            p.name = scene.meshes[m].name;
            p.meshes.push_back(m);
            parts.push_back(p);
        }
    } else {
        for (uint32_t mat = 0; mat < scene.materials.size(); mat++) {
            PartSpec p;
            p.name = scene.materials[mat].name;
            for (uint32_t m = 0; m < scene.meshes.size(); m++)
                if (scene.meshes[m].material == mat) p.meshes.push_back(m);
            if (!p.meshes.empty()) parts.push_back(p);
        }
    }
    return parts;
}

void fit_grid(const svdag_mesh_scene &scene, uint32_t depth, double world_min[3],
              double *voxel_size) {
    double extent = 0;
    for (int k = 0; k < 3; k++) {
        world_min[k] = scene.bounds_min[k];
        extent = std::max(extent, scene.bounds_max[k] - scene.bounds_min[k]);
    }
    if (!(extent > 0)) extent = 1;
    // A hair larger than extent / resolution, so the maximum lands inside.
    *voxel_size = extent * (1 + 1e-6) / double(uint64_t(1) << depth);
}

namespace {

struct PartJob {
    const svdag_mesh_scene &scene;
    const PartGeometry &part;
    const ColorTransfer *color; // null: geometry only
    uint32_t attribute_size;
    uint32_t brick_bits; // log2 of the brick edge
    uint32_t samples;
    std::vector<BrickPair> pairs;
    std::vector<size_t> brick_start; // brick b: pairs[brick_start[b] .. brick_start[b+1])
    std::vector<size_t> chunk_start; // chunk c: bricks [chunk_start[c] .. chunk_start[c+1])
};

// Per-worker scratch of one brick: the occupancy bits and, for colors,
// the list of triangles overlapping each voxel (heads per cell, links).
struct BrickScratch {
    std::vector<uint64_t> bitmap;
    std::vector<int32_t> head;
    std::vector<std::pair<uint32_t, int32_t>> links; // triangle, next
    std::vector<uint32_t> candidates;
};

void process_chunk(const PartJob &job, size_t chunk, BrickScratch &scratch, ChunkOut &out) {
    std::vector<uint64_t> &bitmap = scratch.bitmap;
    const LocalMorton &lm = local_morton();
    uint32_t edge = 1u << job.brick_bits;
    uint32_t res = job.part.resolution;
    size_t cells = size_t(edge) * edge * edge;
    size_t words = (cells + 63) / 64;
    for (size_t b = job.chunk_start[chunk]; b < job.chunk_start[chunk + 1]; b++) {
        size_t first = job.brick_start[b], last = job.brick_start[b + 1];
        uint32_t bx, by, bz;
        svdag_morton_decode(job.pairs[first].brick, &bx, &by, &bz);
        int origin[3] = {int(bx << job.brick_bits), int(by << job.brick_bits),
                         int(bz << job.brick_bits)};
        int clip_lo[3], clip_hi[3];
        for (int k = 0; k < 3; k++) {
            clip_lo[k] = origin[k];
            clip_hi[k] = std::min(origin[k] + int(edge) - 1, int(res) - 1);
        }
        std::fill(bitmap.begin(), bitmap.begin() + ptrdiff_t(words), 0);
        scratch.links.clear();
        for (size_t i = first; i < last; i++) {
            uint32_t t = job.pairs[i].triangle;
            const float *v = job.part.triangle(t);
            TriangleSetup s;
            s.init(v, v + 3, v + 6, 1.0);
            if (s.n[0] == 0 && s.n[1] == 0 && s.n[2] == 0) continue; // collapsed in float
            bool track = job.color != nullptr;
            s.rasterize(clip_lo, clip_hi, [&](int x, int y, int z) {
                uint32_t local = lm.encode[0][x - origin[0]] | lm.encode[1][y - origin[1]] |
                                 lm.encode[2][z - origin[2]];
                uint64_t bit = uint64_t(1) << (local & 63);
                if (track) {
                    if (!(bitmap[local >> 6] & bit)) scratch.head[local] = -1;
                    scratch.links.push_back({t, scratch.head[local]});
                    scratch.head[local] = int32_t(scratch.links.size() - 1);
                }
                bitmap[local >> 6] |= bit;
            });
        }
        for (size_t w = 0; w < words; w++) {
            uint64_t bits = bitmap[w];
            while (bits) {
                uint32_t local = uint32_t(w * 64 + size_t(__builtin_ctzll(bits)));
                bits &= bits - 1;
                uint32_t x = uint32_t(origin[0]) + lm.decode[local][0];
                uint32_t y = uint32_t(origin[1]) + lm.decode[local][1];
                uint32_t z = uint32_t(origin[2]) + lm.decode[local][2];
                out.xyz.push_back(x);
                out.xyz.push_back(y);
                out.xyz.push_back(z);
                if (job.color) {
                    size_t at = out.attributes.size();
                    out.attributes.resize(at + job.attribute_size);
                    // Candidates in increasing triangle order (the links run
                    // backwards), so ties resolve the same way every time.
                    scratch.candidates.clear();
                    for (int32_t l = scratch.head[local]; l >= 0;
                         l = scratch.links[size_t(l)].second)
                        scratch.candidates.push_back(scratch.links[size_t(l)].first);
                    std::reverse(scratch.candidates.begin(), scratch.candidates.end());
                    bool fallback;
                    if (job.color->uses_embree()) {
                        fallback = job.color->voxel_attribute(x, y, z, scratch.candidates[0],
                                                              &out.attributes[at], &out.queries);
                    } else {
                        fallback = job.color->voxel_attribute_overlap(
                            x, y, z, scratch.candidates.data(), scratch.candidates.size(),
                            &out.attributes[at]);
                        out.queries += job.samples;
                    }
                    if (fallback) out.fallbacks++;
                }
            }
        }
    }
}

svdag_result voxelize_part(const svdag_mesh_scene &scene, const PartGeometry &part,
                           uint32_t part_index, const ColorTransfer *color, uint32_t attribute_size,
                           uint32_t threads, const svdag_mesh_voxelize_options &options,
                           svdag_mesh_voxel_sink sink, void *sink_user, svdag_mesh_stats *stats,
                           Budget &budget, svdag_error *error) {
    double t0 = now_seconds();
    PartJob job{scene,
                part,
                color,
                attribute_size,
                std::min<uint32_t>(5, part.depth),
                options.samples ? options.samples : 4,
                {},
                {},
                {}};
    uint32_t edge = 1u << job.brick_bits;
    int res = int(part.resolution);

    // (1) binning, in contiguous triangle ranges per thread.
    size_t n = part.triangle_count();
    std::vector<std::vector<BrickPair>> local(threads);
    // Each thread's share of the pairs the budget allows.
    const uint64_t pair_cap =
        budget.max_memory ? budget.max_memory / kBytesPerPair / threads : UINT64_MAX;
    std::atomic<int> bin_failure{0}; // 1: out of memory, 2: over the budget
    auto bin = [&](uint32_t th) {
        // An exception must not leave a std::thread (std::terminate).
        try {
            size_t begin = n * th / threads, end = n * (th + 1) / threads;
            std::vector<BrickPair> &out = local[th];
            out.reserve(std::min<size_t>((end - begin) * 2,
                                         size_t(std::min<uint64_t>(pair_cap, SIZE_MAX / 2))));
            for (size_t t = begin; t < end && !bin_failure.load(std::memory_order_relaxed); t++) {
                const float *v = part.triangle(t);
                TriangleSetup s;
                s.init(v, v + 3, v + 6, double(edge));
                int lo[3], hi[3];
                bool inside = true;
                for (int k = 0; k < 3; k++) {
                    lo[k] = std::max(0, s.lo[k]) >> job.brick_bits;
                    hi[k] = std::min(res - 1, s.hi[k]);
                    if (hi[k] < 0 || s.lo[k] > res - 1) inside = false;
                    hi[k] = std::max(0, hi[k]) >> job.brick_bits;
                }
                if (!inside) continue;
                bool single = lo[0] == hi[0] && lo[1] == hi[1] && lo[2] == hi[2];
                for (int bz = lo[2]; bz <= hi[2]; bz++)
                    for (int by = lo[1]; by <= hi[1]; by++)
                        for (int bx = lo[0]; bx <= hi[0]; bx++) {
                            if (!single) {
                                double p[3] = {double(bx) * edge, double(by) * edge,
                                               double(bz) * edge};
                                if (!s.box_overlaps(p, double(edge))) continue;
                            }
                            if (out.size() >= pair_cap) {
                                bin_failure.store(2);
                                return;
                            }
                            out.push_back(
                                {svdag_morton_encode(uint32_t(bx), uint32_t(by), uint32_t(bz)),
                                 uint32_t(t)});
                        }
            }
        } catch (...) { bin_failure.store(1); }
    };
    try {
        std::vector<std::thread> pool;
        for (uint32_t th = 1; th < threads; th++) pool.emplace_back(bin, th);
        bin(0);
        for (auto &p : pool) p.join();
        if (bin_failure.load() == 2)
            return over_budget(error, budget, "binning the triangles into bricks");
        if (bin_failure.load() == 1)
            return fail(error, SVDAG_ERR_OUT_OF_MEMORY, "out of memory binning triangles");
        size_t total = 0;
        for (auto &l : local) total += l.size();
        job.pairs.reserve(total);
        for (auto &l : local) {
            job.pairs.insert(job.pairs.end(), l.begin(), l.end());
            std::vector<BrickPair>().swap(l);
        }
    } catch (const std::bad_alloc &) {
        return fail(error, SVDAG_ERR_OUT_OF_MEMORY, "out of memory binning triangles");
    }
    // (2) sort: two halves in parallel, then a merge.
    if (threads > 1 && job.pairs.size() > 100000) {
        auto mid = job.pairs.begin() + ptrdiff_t(job.pairs.size() / 2);
        std::thread other([&] { std::sort(job.pairs.begin(), mid); });
        std::sort(mid, job.pairs.end());
        other.join();
        std::inplace_merge(job.pairs.begin(), mid, job.pairs.end());
    } else {
        std::sort(job.pairs.begin(), job.pairs.end());
    }
    if (stats) stats->triangle_brick_pairs += job.pairs.size();
    for (size_t i = 0; i < job.pairs.size(); i++)
        if (i == 0 || job.pairs[i].brick != job.pairs[i - 1].brick) job.brick_start.push_back(i);
    size_t bricks = job.brick_start.size();
    job.brick_start.push_back(job.pairs.size());
    // Runs of bricks with about the same number of pairs: enough runs to
    // balance the threads, few enough that handing them over costs nothing.
    size_t per_chunk =
        std::max<size_t>(1, std::min<size_t>(64, bricks / (size_t(threads) * 64) + 1));
    for (size_t b = 0; b < bricks; b += per_chunk) job.chunk_start.push_back(b);
    job.chunk_start.push_back(bricks);
    size_t chunks = job.chunk_start.size() - 1;
    double t1 = now_seconds();

    // (3)-(5) workers rasterize and color; this thread emits in order.
    std::vector<ChunkOut> outs(chunks);
    std::atomic<size_t> next{0};
    std::atomic<bool> stop{false};
    std::atomic<int> worker_error{0};
    std::mutex mutex;
    std::condition_variable ready;
    size_t cells = size_t(edge) * edge * edge;
    auto work = [&]() {
        try {
            BrickScratch scratch;
            scratch.bitmap.resize((cells + 63) / 64);
            scratch.head.resize(color ? cells : 0);
            for (;;) {
                size_t c = next.fetch_add(1);
                if (c >= chunks || stop.load()) break;
                process_chunk(job, c, scratch, outs[c]);
                std::lock_guard<std::mutex> lock(mutex);
                outs[c].done = true;
                ready.notify_all();
            }
        } catch (...) {
            worker_error.store(1);
            stop.store(true);
            std::lock_guard<std::mutex> lock(mutex);
            ready.notify_all();
        }
    };
    std::vector<std::thread> pool;
    svdag_result result = SVDAG_OK;
    try {
        for (uint32_t th = 0; th < threads; th++) pool.emplace_back(work);
    } catch (...) {
        stop.store(true);
        result = fail(error, SVDAG_ERR_OUT_OF_MEMORY, "cannot start threads");
    }
    for (size_t c = 0; c < chunks && result == SVDAG_OK; c++) {
        {
            std::unique_lock<std::mutex> lock(mutex);
            ready.wait(lock, [&] { return outs[c].done || worker_error.load(); });
        }
        if (!outs[c].done) {
            result = fail(error, SVDAG_ERR_OUT_OF_MEMORY, "out of memory while voxelizing");
            break;
        }
        ChunkOut &o = outs[c];
        size_t count = o.xyz.size() / 3;
        if (!budget.voxels_fit(count)) {
            result = over_budget(error, budget, "the voxels");
            break;
        }
        budget.voxels += count;
        if (count && sink(sink_user, part_index, o.xyz.data(),
                          color ? o.attributes.data() : nullptr, count)) {
            result = fail(error, SVDAG_ERR_INVALID_ARGUMENT, "stopped by the sink");
        }
        if (stats) {
            stats->voxel_count += count;
            stats->color_queries += o.queries;
            stats->color_fallbacks += o.fallbacks;
        }
        std::vector<uint32_t>().swap(o.xyz);
        std::vector<uint8_t>().swap(o.attributes);
        if (options.progress) options.progress(options.progress_user, part_index, c + 1, chunks);
    }
    stop.store(true);
    for (auto &p : pool) p.join();
    if (stats) {
        // Rasterization and color run interleaved per brick: with colors the
        // brick phase counts as color time (it dominates), else as voxelization.
        double t2 = now_seconds();
        stats->seconds_voxelize += t1 - t0 + (color ? 0.0 : t2 - t1);
        if (color) stats->seconds_color += t2 - t1;
    }
    return result;
}

svdag_result voxelize_points(const svdag_mesh_scene &scene,
                             const svdag_mesh_voxelize_options &options, uint32_t depth,
                             svdag_mesh_voxel_sink sink, void *sink_user, svdag_mesh_stats *stats,
                             Budget &budget, svdag_error *error) {
    double world_min[3], vs;
    fit_grid(scene, depth, world_min, &vs);
    size_t n = scene.points.positions.size() / 3;
    uint32_t res_max = (1u << depth) - 1;
    std::vector<std::pair<uint64_t, uint32_t>> keyed;
    try {
        keyed.resize(n);
    } catch (const std::bad_alloc &) {
        return fail(error, SVDAG_ERR_OUT_OF_MEMORY, "out of memory for %zu points", n);
    }
    for (size_t i = 0; i < n; i++) {
        uint32_t c[3];
        for (int k = 0; k < 3; k++) {
            double v = std::floor((double(scene.points.positions[i * 3 + k]) - world_min[k]) / vs);
            c[k] = uint32_t(std::min(std::max(v, 0.0), double(res_max)));
        }
        keyed[i] = {svdag_morton_encode(c[0], c[1], c[2]), uint32_t(i)};
    }
    std::sort(keyed.begin(), keyed.end());
    const float *decode = srgb_decode_table();
    bool colors = !options.geometry_only;
    const size_t batch = size_t(1) << 16;
    std::vector<uint32_t> xyz;
    std::vector<uint8_t> attr;
    for (size_t i = 0; i < n;) {
        size_t j = i;
        float sum[3] = {0, 0, 0};
        while (j < n && keyed[j].first == keyed[i].first) {
            for (int k = 0; k < 3; k++)
                sum[k] += decode[scene.points.colors[size_t(keyed[j].second) * 3 + k]];
            j++;
        }
        uint32_t x, y, z;
        svdag_morton_decode(keyed[i].first, &x, &y, &z);
        xyz.push_back(x);
        xyz.push_back(y);
        xyz.push_back(z);
        if (colors)
            for (int k = 0; k < 3; k++) {
                float c = sum[k] / float(j - i);
                attr.push_back(options.linear_colors ? encode_linear8(c) : encode_srgb8(c));
            }
        i = j;
        if (xyz.size() / 3 == batch || i == n) {
            size_t count = xyz.size() / 3;
            if (!budget.voxels_fit(count)) return over_budget(error, budget, "the voxels");
            budget.voxels += count;
            if (sink(sink_user, 0, xyz.data(), colors ? attr.data() : nullptr, count))
                return fail(error, SVDAG_ERR_INVALID_ARGUMENT, "stopped by the sink");
            if (stats) stats->voxel_count += count;
            xyz.clear();
            attr.clear();
            if (options.progress) options.progress(options.progress_user, 0, i, n);
        }
    }
    return SVDAG_OK;
}

} // namespace

svdag_result voxelize_scene(const svdag_mesh_scene &scene,
                            const svdag_mesh_voxelize_options &options, svdag_mesh_voxel_sink sink,
                            void *sink_user, svdag_mesh_stats *stats, svdag_error *error) {
    double t0 = now_seconds();
    uint32_t depth = options.depth ? options.depth : 10;
    if (depth < 1 || depth > 21)
        return fail(error, SVDAG_ERR_INVALID_ARGUMENT, "depth %u outside 1..21", depth);
    if (options.normals && scene.is_point_cloud)
        return fail(error, SVDAG_ERR_INVALID_ARGUMENT,
                    "normals are not available for point clouds");
    uint32_t samples = options.samples ? options.samples : 4;
    if (samples > 64)
        return fail(error, SVDAG_ERR_INVALID_ARGUMENT, "samples %u outside 1..64", samples);
    uint32_t threads = thread_count_of(options.thread_count);
    Budget budget;
    budget.max_memory =
        memory_limit(options.max_memory) == UINT64_MAX ? 0 : memory_limit(options.max_memory);
    budget.bytes_per_voxel = kBytesPerVoxel + svdag_mesh_attribute_size(&options);
    double world_min[3], vs;
    fit_grid(scene, depth, world_min, &vs);
    if (stats) {
        for (int k = 0; k < 3; k++) stats->world_min[k] = world_min[k];
        stats->voxel_size = vs;
    }
    if (scene.is_point_cloud) {
        if (stats) stats->part_count = 1;
        svdag_result r =
            voxelize_points(scene, options, depth, sink, sink_user, stats, budget, error);
        if (stats) stats->seconds_total = now_seconds() - t0;
        return r;
    }
    std::vector<PartSpec> specs = part_specs(scene, options.parts);
    if (options.part_depths && options.part_depth_count > 0 &&
        options.part_depth_count != specs.size())
        return fail(error, SVDAG_ERR_INVALID_ARGUMENT, "%zu part depths given for %zu parts",
                    options.part_depth_count, specs.size());
    if (stats) stats->part_count = uint32_t(specs.size());
    RTCDevice device = nullptr;
    bool embree = options.color_query == SVDAG_MESH_COLOR_QUERY_EMBREE;
    if (!options.geometry_only && embree) {
        std::string config = "threads=" + std::to_string(threads);
        device = rtcNewDevice(config.c_str());
        if (!device) return fail(error, SVDAG_ERR_OUT_OF_MEMORY, "cannot create the Embree device");
    }
    ColorOptions color_options;
    color_options.samples = samples;
    color_options.normals = options.normals != 0;
    color_options.linear = options.linear_colors != 0;
    color_options.embree = embree;
    uint32_t attribute_size = svdag_mesh_attribute_size(&options);
    svdag_result result = SVDAG_OK;
    for (uint32_t p = 0; p < specs.size() && result == SVDAG_OK; p++) {
        uint32_t part_depth = depth;
        if (options.part_depths && options.part_depths[p]) part_depth = options.part_depths[p];
        if (part_depth > depth) {
            result = fail(error, SVDAG_ERR_INVALID_ARGUMENT, "part %u depth %u above the depth %u",
                          p, part_depth, depth);
            break;
        }
        try {
            PartGeometry part;
            double part_vs = vs * double(uint64_t(1) << (depth - part_depth));
            build_part_geometry(scene, specs[p], world_min, part_vs, part_depth, samples, part);
            std::unique_ptr<ColorTransfer> color;
            if (!options.geometry_only) {
                color.reset(new ColorTransfer(device, scene, part, color_options));
                if (!color->ok()) {
                    result = fail(error, SVDAG_ERR_OUT_OF_MEMORY,
                                  "Embree could not build the scene of part %u", p);
                    break;
                }
            }
            result = voxelize_part(scene, part, p, color.get(), attribute_size, threads, options,
                                   sink, sink_user, stats, budget, error);
        } catch (const std::bad_alloc &) {
            result = fail(error, SVDAG_ERR_OUT_OF_MEMORY, "out of memory in part %u", p);
        }
    }
    if (device) rtcReleaseDevice(device);
    if (stats) stats->seconds_total = now_seconds() - t0;
    return result;
}

} // namespace svdag_mesh_impl
