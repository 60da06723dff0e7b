/*
 * bench_peers - svdag against OpenVDB and NanoVDB on the same voxel set, in
 * one process, interleaved.
 *
 *   bench_peers FILE.svpts [--label NAME] [--queries N] [--rounds R]
 *               [--skip-build] [--skip-size] [--skip-queries]
 *
 * FILE is a point list as `svdag extract --format bin` writes it (Morton
 * order, which is what ordered input means below). Every round runs every
 * method once, in a fixed order, so that interference from other work on a
 * shared machine hits all methods alike; each figure is the median over the
 * rounds, and each ratio the median of the per-round ratios.
 *
 * build (M voxels/s of input, thread CPU time for one thread, wall for two):
 *   svdag_ordered_t1/t2   svdag_builder_add_voxels + _finish, Morton order
 *   svdag_shuffled_t1/t2  the same on a shuffled copy
 *   vdb_setvalueon_ordered / _shuffled   MaskGrid through a ValueAccessor
 *   vdb_createpointmask   tools::createPointMask (TBB, both cores), shuffled
 *   nanovdb_convert       nanovdb::openToNanoVDB of the MaskGrid
 * queries (M queries/s, one thread, thread CPU time), sets of N queries:
 *   random     half voxels drawn uniformly, half uniform points of the
 *              bounding box (mostly empty), interleaved at random
 *   sorted     every k-th voxel in Morton order (spans the whole model)
 *   coherent   the sorted walk, each voxel followed by a face neighbour
 *              (often empty): hit, then nearby miss
 *   miss       uniform points of the whole 2^depth grid (almost all empty)
 *   methods: svdag_contains (plain, one call each), svdag_batch (plain
 *   batch), svdag_index (query index, one call each), svdag_index_batch
 *   (interleaved batch), svdag_accessor (cached path, the header's inline
 *   svdag_accessor_contains_inline); nano_acc (NanoVDB
 *   ReadAccessor isActive), nano_tree (NanoVDB tree isActive, no cache),
 *   vdb_acc (OpenVDB ValueAccessor isValueOn). Every method's hit count is
 *   checked against the others; a disagreement fails the run.
 * size (bits per voxel): svdag file raw / zstd-19, OpenVDB mask file (zip,
 *   blosc), NanoVDB grid, and zstd -19 / xz -9 over delta-varint Morton codes.
 * memory: peak heap of svdag_reader_open_memory on the zstd file (counting
 *   allocator) against the decoded sections.
 * end to end (with --svdag-tool PATH, CPU time of both processes or threads):
 *   svdag_build_cli  `svdag build FILE out.svdag --quiet` (child process, user +
 *                    system time, both threads of the build counted)
 *   vdb_read_build_write  reading FILE, setValueOn into a MaskGrid in file
 *                    order, writing a .vdb (blosc, active-mask compression)
 * transport: bits per voxel of the coded geometry (spec 7.5), its ratio to
 *   xz -9 / zstd -19 over the varints, and the open (decode + DAG rebuild)
 *   throughput on one thread.
 */
#define SVDAG_EXPERIMENTAL
#include "svdag.h"

#include <lzma.h>
#include <zstd.h>

#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <openvdb/openvdb.h>
#include <openvdb/io/Stream.h>
#include <openvdb/tools/PointsToMask.h>
#include <nanovdb/util/OpenToNanoVDB.h>

#include <algorithm>
#include <cinttypes>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <fstream>
#include <functional>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <vector>

namespace {

double thread_seconds() {
    timespec t;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

double wall_seconds() {
    timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

[[noreturn]] void die(const std::string &m) {
    fprintf(stderr, "bench_peers: %s\n", m.c_str());
    exit(1);
}

void check(svdag_result r, const char *what) {
    if (r != SVDAG_OK) die(std::string(what) + ": " + svdag_result_string(r));
}

struct VoxelSet {
    std::vector<uint32_t> xyz; // grid coordinates, Morton order
    uint32_t depth = 0;
    uint32_t extent[3] = {0, 0, 0};
    size_t size() const { return xyz.size() / 3; }
};

VoxelSet read_svpts(const char *path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) die(std::string("cannot open ") + path);
    std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (bytes.size() < 24 || memcmp(bytes.data(), "SVPTS\0\0\1", 8) != 0) die("not an .svpts file");
    uint32_t flags;
    uint64_t count;
    memcpy(&flags, bytes.data() + 8, 4);
    memcpy(&count, bytes.data() + 16, 8);
    size_t rec = flags & 1 ? 15 : 12;
    if (bytes.size() != 24 + rec * count) die("size does not match the count");
    VoxelSet s;
    s.xyz.resize(3 * count);
    int32_t lo[3] = {INT32_MAX, INT32_MAX, INT32_MAX};
    std::vector<int32_t> raw(3 * count);
    for (uint64_t i = 0; i < count; i++)
        for (int a = 0; a < 3; a++) {
            int32_t v;
            memcpy(&v, bytes.data() + 24 + rec * i + 4 * a, 4);
            raw[3 * i + a] = v;
            lo[a] = std::min(lo[a], v);
        }
    uint32_t hi = 0;
    for (uint64_t i = 0; i < 3 * count; i++) {
        s.xyz[i] = (uint32_t)(raw[i] - lo[i % 3]);
        hi = std::max(hi, s.xyz[i]);
        s.extent[i % 3] = std::max(s.extent[i % 3], s.xyz[i] + 1);
    }
    s.depth = 2;
    while (s.depth < 21 && (1u << s.depth) <= hi) s.depth++;
    return s;
}

double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    size_t n = v.size();
    return n == 0 ? 0 : n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// Figures of one round, collected per key over all rounds.
std::map<std::string, std::vector<double>> figures;
std::vector<std::string> order;

void record(const std::string &key, double value) {
    if (!figures.count(key)) order.push_back(key);
    figures[key].push_back(value);
}

svdag_reader *build_svdag(const VoxelSet &s, const uint32_t *xyz, uint32_t threads,
                          svdag_counter_mode counters, std::vector<uint8_t> *file,
                          svdag_codec codec, double *seconds,
                          svdag_geometry_form form = SVDAG_GEOMETRY_DAG) {
    svdag_builder_options o{};
    o.struct_size = sizeof o;
    o.depth = s.depth;
    o.counters = counters;
    o.thread_count = threads;
    svdag_builder *b = nullptr;
    check(svdag_builder_create(&o, &b), "builder_create");
    double t0 = threads == 1 ? thread_seconds() : wall_seconds();
    check(svdag_builder_add_voxels(b, 0, xyz, nullptr, s.size()), "add_voxels");
    check(svdag_builder_build(b), "build");
    double t1 = threads == 1 ? thread_seconds() : wall_seconds();
    if (seconds) *seconds = t1 - t0;
    svdag_reader *r = nullptr;
    if (file) {
        svdag_write_options w{};
        w.struct_size = sizeof w;
        w.codec = codec;
        w.geometry = form;
        void *data = nullptr;
        size_t size = 0;
        check(svdag_builder_write_memory(b, &w, &data, &size, nullptr), "write_memory");
        file->assign((uint8_t *)data, (uint8_t *)data + size);
        svdag_buffer_free(nullptr, data, size);
        check(svdag_reader_open_memory(file->data(), file->size(), nullptr, &r, nullptr), "open");
    }
    svdag_builder_destroy(b);
    return r;
}

// Counting allocator: peak bytes held.
struct Counting {
    size_t now = 0, peak = 0;
};
void *count_alloc(void *user, size_t size) {
    Counting *c = (Counting *)user;
    c->now += size;
    c->peak = std::max(c->peak, c->now);
    return malloc(size);
}
void count_free(void *user, void *p, size_t size) {
    Counting *c = (Counting *)user;
    if (p) c->now -= size;
    free(p);
}

std::string delta_varints(const VoxelSet &s) {
    std::vector<uint64_t> codes(s.size());
    for (size_t i = 0; i < s.size(); i++)
        codes[i] = svdag_morton_encode(s.xyz[3 * i], s.xyz[3 * i + 1], s.xyz[3 * i + 2]);
    std::sort(codes.begin(), codes.end());
    std::string out;
    uint64_t prev = 0;
    for (size_t i = 0; i < codes.size(); i++) {
        uint64_t d = i ? codes[i] - prev - 1 : codes[i];
        prev = codes[i];
        do {
            uint8_t byte = d & 0x7F;
            d >>= 7;
            out.push_back((char)(byte | (d ? 0x80 : 0)));
        } while (d);
    }
    return out;
}

size_t zstd_size(const std::string &in, int level) {
    std::vector<char> out(ZSTD_compressBound(in.size()));
    ZSTD_CCtx *c = ZSTD_createCCtx();
    ZSTD_CCtx_setParameter(c, ZSTD_c_compressionLevel, level);
    ZSTD_CCtx_setParameter(c, ZSTD_c_nbWorkers, 2);
    size_t n = ZSTD_compress2(c, out.data(), out.size(), in.data(), in.size());
    ZSTD_freeCCtx(c);
    if (ZSTD_isError(n)) die("zstd failed");
    return n;
}

size_t xz_size(const std::string &in) {
    std::vector<uint8_t> out(lzma_stream_buffer_bound(in.size()));
    size_t pos = 0;
    if (lzma_easy_buffer_encode(9, LZMA_CHECK_NONE, nullptr, (const uint8_t *)in.data(), in.size(),
                                out.data(), &pos, out.size()) != LZMA_OK)
        die("xz failed");
    return pos;
}

size_t vdb_file_size(openvdb::MaskGrid::Ptr grid, uint32_t compression) {
    std::ostringstream os(std::ios_base::binary);
    openvdb::io::Stream stream(os);
    stream.setCompression(compression);
    openvdb::GridPtrVec grids{grid};
    stream.write(grids);
    return os.str().size();
}

struct PointList {
    const VoxelSet *s;
    const uint32_t *xyz;
    size_t size() const { return s->size(); }
    void getPos(size_t n, openvdb::Vec3R &p) const {
        p = openvdb::Vec3R(xyz[3 * n], xyz[3 * n + 1], xyz[3 * n + 2]);
    }
};

struct QuerySet {
    std::string name;
    std::vector<uint32_t> xyz;
    size_t size() const { return xyz.size() / 3; }
};

std::vector<QuerySet> make_queries(const VoxelSet &s, size_t n, uint64_t seed) {
    std::mt19937_64 rng(seed);
    std::vector<QuerySet> sets(4);
    sets[0].name = "random";
    sets[1].name = "sorted";
    sets[2].name = "coherent";
    sets[3].name = "miss";
    size_t nv = s.size();
    for (size_t i = 0; i < n; i++) {
        if (i & 1) {
            size_t v = rng() % nv;
            for (int a = 0; a < 3; a++) sets[0].xyz.push_back(s.xyz[3 * v + a]);
        } else {
            for (int a = 0; a < 3; a++) sets[0].xyz.push_back((uint32_t)(rng() % s.extent[a]));
        }
    }
    size_t stride = std::max<size_t>(1, nv / n);
    for (size_t v = 0; v < nv && sets[1].size() < n; v += stride)
        for (int a = 0; a < 3; a++) sets[1].xyz.push_back(s.xyz[3 * v + a]);
    size_t stride2 = std::max<size_t>(1, nv / (n / 2));
    static const int face[6][3] = {{1, 0, 0},  {-1, 0, 0}, {0, 1, 0},
                                   {0, -1, 0}, {0, 0, 1},  {0, 0, -1}};
    for (size_t v = 0; v < nv && sets[2].size() + 1 < n; v += stride2) {
        const int *f = face[rng() % 6];
        for (int a = 0; a < 3; a++) sets[2].xyz.push_back(s.xyz[3 * v + a]);
        for (int a = 0; a < 3; a++) {
            int64_t c = (int64_t)s.xyz[3 * v + a] + f[a];
            sets[2].xyz.push_back(c < 0 ? 0 : (uint32_t)c);
        }
    }
    uint32_t grid = 1u << s.depth;
    for (size_t i = 0; i < n; i++)
        for (int a = 0; a < 3; a++) sets[3].xyz.push_back((uint32_t)(rng() % grid));
    return sets;
}

} // namespace

int main(int argc, char **argv) {
    const char *path = nullptr;
    std::string label;
    size_t nq = (size_t)1 << 21;
    int rounds = 5;
    bool skip_build = false, skip_size = false, skip_queries = false;
    const char *svdag_tool = nullptr;
    for (int i = 1; i < argc; i++) {
        std::string a = argv[i];
        if (a == "--label" && i + 1 < argc)
            label = argv[++i];
        else if (a == "--queries" && i + 1 < argc)
            nq = strtoull(argv[++i], nullptr, 10);
        else if (a == "--rounds" && i + 1 < argc)
            rounds = atoi(argv[++i]);
        else if (a == "--skip-build")
            skip_build = true;
        else if (a == "--skip-size")
            skip_size = true;
        else if (a == "--skip-queries")
            skip_queries = true;
        else if (a == "--svdag-tool" && i + 1 < argc)
            svdag_tool = argv[++i];
        else if (!path && a[0] != '-')
            path = argv[i];
        else
            die("usage: bench_peers FILE.svpts [--label NAME] [--queries N] [--rounds R] "
                "[--skip-build] [--skip-size] [--skip-queries]");
    }
    if (!path || rounds < 1 || nq < 2) die("usage: bench_peers FILE.svpts [options]");
    openvdb::initialize();
    VoxelSet s = read_svpts(path);
    if (label.empty()) label = path;
    size_t nv = s.size();
    printf("peers model=%s voxels=%zu depth=%u rounds=%d queries=%zu\n", label.c_str(), nv, s.depth,
           rounds, nq);
    fflush(stdout);

    std::vector<uint32_t> shuffled(s.xyz);
    {
        std::mt19937_64 rng(42);
        for (size_t i = nv; i > 1; i--) {
            size_t j = rng() % i;
            for (int a = 0; a < 3; a++) std::swap(shuffled[3 * (i - 1) + a], shuffled[3 * j + a]);
        }
    }
    const double mv = (double)nv / 1e6;

    // The structures the queries run on, built once.
    std::vector<uint8_t> file_raw, file_zstd;
    svdag_reader *reader = build_svdag(s, s.xyz.data(), 2, SVDAG_COUNTERS_PER_NODE, &file_raw,
                                       SVDAG_CODEC_NONE, nullptr);
    svdag_query_index *qindex = nullptr;
    check(svdag_query_index_create(reader, nullptr, &qindex), "query_index_create");
    uint32_t table_levels = 0;
    uint64_t table_bytes = 0;
    svdag_query_index_info(qindex, &table_levels, &table_bytes);
    openvdb::MaskGrid::Ptr vdb = openvdb::MaskGrid::create(false);
    {
        auto acc = vdb->getAccessor();
        for (size_t i = 0; i < nv; i++)
            acc.setValueOn(
                openvdb::Coord((int)s.xyz[3 * i], (int)s.xyz[3 * i + 1], (int)s.xyz[3 * i + 2]));
    }
    auto nano_handle = nanovdb::openToNanoVDB(*vdb);
    const nanovdb::NanoGrid<nanovdb::ValueMask> *nano = nano_handle.grid<nanovdb::ValueMask>();
    if (!nano) die("NanoVDB conversion gave no mask grid");
    printf("peers model=%s table_levels=%u table_mib=%.2f\n", label.c_str(), table_levels,
           (double)table_bytes / (1 << 20));

    if (!skip_size) {
        svdag_reader *rz = build_svdag(s, s.xyz.data(), 2, SVDAG_COUNTERS_PER_NODE, &file_zstd,
                                       SVDAG_CODEC_ZSTD, nullptr);
        svdag_info info{};
        info.struct_size = sizeof info;
        check(svdag_reader_info(rz, &info), "info");
        uint64_t decoded = 0;
        for (uint32_t i = 0; i < info.section_count; i++) {
            svdag_section_info si{};
            si.struct_size = sizeof si;
            check(svdag_reader_section(rz, i, &si), "section");
            decoded += si.decoded_length;
        }
        svdag_reader_close(rz);
        std::vector<uint8_t> file_none;
        svdag_reader *rn = build_svdag(s, s.xyz.data(), 2, SVDAG_COUNTERS_NONE, &file_none,
                                       SVDAG_CODEC_ZSTD, nullptr);
        svdag_reader_close(rn);
        // Peak heap while opening the zstd file.
        Counting counting;
        svdag_read_options ro{};
        ro.struct_size = sizeof ro;
        ro.allocator.alloc = count_alloc;
        ro.allocator.free = count_free;
        ro.allocator.user = &counting;
        svdag_reader *rc = nullptr;
        check(svdag_reader_open_memory(file_zstd.data(), file_zstd.size(), &ro, &rc, nullptr),
              "open");
        size_t held = counting.now;
        svdag_reader_close(rc);
        // The transport form: size, and open (decode + DAG rebuild) time.
        std::vector<uint8_t> file_transport, file_transport_none;
        svdag_reader_close(build_svdag(s, s.xyz.data(), 2, SVDAG_COUNTERS_PER_NODE, &file_transport,
                                       SVDAG_CODEC_NONE, nullptr, SVDAG_GEOMETRY_TRANSPORT));
        svdag_reader_close(build_svdag(s, s.xyz.data(), 2, SVDAG_COUNTERS_NONE,
                                       &file_transport_none, SVDAG_CODEC_NONE, nullptr,
                                       SVDAG_GEOMETRY_TRANSPORT));
        std::vector<double> open_mvs, open_zstd_mvs;
        Counting tcount;
        for (int k = 0; k < 3; k++) {
            svdag_reader *rt = nullptr;
            svdag_read_options tro{};
            tro.struct_size = sizeof tro;
            tro.allocator.alloc = count_alloc;
            tro.allocator.free = count_free;
            tro.allocator.user = &tcount;
            double t0 = thread_seconds();
            check(svdag_reader_open_memory(file_transport.data(), file_transport.size(), &tro, &rt,
                                           nullptr),
                  "open transport");
            double t1 = thread_seconds();
            svdag_reader_close(rt);
            open_mvs.push_back((double)nv / 1e6 / (t1 - t0));
            t0 = thread_seconds();
            check(
                svdag_reader_open_memory(file_zstd.data(), file_zstd.size(), nullptr, &rt, nullptr),
                "open zstd");
            t1 = thread_seconds();
            svdag_reader_close(rt);
            open_zstd_mvs.push_back((double)nv / 1e6 / (t1 - t0));
        }
        std::string varints = delta_varints(s);
        size_t zv = zstd_size(varints, 19), xv = xz_size(varints);
        size_t vdb_zip =
            vdb_file_size(vdb, openvdb::io::COMPRESS_ZIP | openvdb::io::COMPRESS_ACTIVE_MASK);
        size_t vdb_blosc =
            vdb_file_size(vdb, openvdb::io::COMPRESS_BLOSC | openvdb::io::COMPRESS_ACTIVE_MASK);
        auto bpv = [&](size_t bytes) { return 8.0 * (double)bytes / (double)nv; };
        printf("peers model=%s size svdag_raw=%.3f svdag_zstd=%.3f svdag_zstd_nocounters=%.3f "
               "vdb_zip=%.3f vdb_blosc=%.3f nanovdb=%.3f varint_zstd19=%.3f varint_xz9=%.3f "
               "(bits/voxel)\n",
               label.c_str(), bpv(file_raw.size()), bpv(file_zstd.size()), bpv(file_none.size()),
               bpv(vdb_zip), bpv(vdb_blosc), bpv(nano_handle.size()), bpv(zv), bpv(xv));
        printf("peers model=%s size ratio svdag_zstd/varint_xz9=%.3f svdag_zstd/varint_zstd19=%.3f "
               "counters_under_zstd=%.1f%%\n",
               label.c_str(), (double)file_zstd.size() / (double)xv,
               (double)file_zstd.size() / (double)zv,
               100.0 * ((double)file_zstd.size() / (double)file_none.size() - 1.0));
        printf(
            "peers model=%s transport bits_per_voxel=%.3f nocounters=%.3f ratio_to_varint_xz9=%.3f "
            "ratio_to_varint_zstd19=%.3f ratio_to_svdag_zstd=%.3f open_mvoxels_per_s=%.1f "
            "(zstd file: %.1f) open_peak_mib=%.1f\n",
            label.c_str(), bpv(file_transport.size()), bpv(file_transport_none.size()),
            (double)file_transport.size() / (double)xv, (double)file_transport.size() / (double)zv,
            (double)file_transport.size() / (double)file_zstd.size(), median(open_mvs),
            median(open_zstd_mvs), (double)tcount.peak / (1 << 20));
        printf("peers model=%s memory open_peak_mib=%.1f held_after_open_mib=%.1f decoded_mib=%.1f "
               "file_mib=%.1f peak/decoded=%.2f\n",
               label.c_str(), (double)counting.peak / (1 << 20), (double)held / (1 << 20),
               (double)decoded / (1 << 20), (double)file_zstd.size() / (1 << 20),
               (double)counting.peak / (double)decoded);
        fflush(stdout);
    }

    std::vector<QuerySet> sets = make_queries(s, nq, 7);
    std::vector<uint8_t> found(nq * 2 + 8);
    svdag_accessor *accessor = nullptr;

    for (int round = 0; round < rounds; round++) {
        if (!skip_build) {
            double t;
            for (uint32_t th = 1; th <= 2; th++) {
                build_svdag(s, s.xyz.data(), th, SVDAG_COUNTERS_PER_NODE, nullptr, SVDAG_CODEC_NONE,
                            &t);
                record("build svdag_ordered_t" + std::to_string(th), mv / t);
                build_svdag(s, shuffled.data(), th, SVDAG_COUNTERS_PER_NODE, nullptr,
                            SVDAG_CODEC_NONE, &t);
                record("build svdag_shuffled_t" + std::to_string(th), mv / t);
            }
            for (int sh = 0; sh < 2; sh++) {
                const uint32_t *in = sh ? shuffled.data() : s.xyz.data();
                double t0 = thread_seconds();
                openvdb::MaskGrid::Ptr g = openvdb::MaskGrid::create(false);
                auto acc = g->getAccessor();
                for (size_t i = 0; i < nv; i++)
                    acc.setValueOn(
                        openvdb::Coord((int)in[3 * i], (int)in[3 * i + 1], (int)in[3 * i + 2]));
                double t1 = thread_seconds();
                if (g->activeVoxelCount() != nv) die("OpenVDB voxel count differs");
                record(std::string("build vdb_setvalueon_") + (sh ? "shuffled" : "ordered"),
                       mv / (t1 - t0));
            }
            {
                openvdb::math::Transform::Ptr xf =
                    openvdb::math::Transform::createLinearTransform(1.0);
                PointList pl{&s, shuffled.data()};
                double t0 = wall_seconds();
                openvdb::MaskGrid::Ptr g = openvdb::tools::createPointMask(pl, *xf);
                double t1 = wall_seconds();
                if (g->activeVoxelCount() != nv) die("createPointMask voxel count differs");
                record("build vdb_createpointmask_t2", mv / (t1 - t0));
                double t2 = wall_seconds();
                auto h = nanovdb::openToNanoVDB(*g);
                double t3 = wall_seconds();
                if (!h.grid<nanovdb::ValueMask>()) die("NanoVDB conversion failed");
                record("build nanovdb_convert_t2", mv / (t3 - t2));
            }
        }
        if (svdag_tool && !skip_build) {
            // The end-to-end figures: svdag build as a child process (CPU
            // time of both its threads), OpenVDB's read + build + write here.
            std::string out =
                std::string("/tmp/bench_peers_") + std::to_string(getpid()) + ".svdag";
            rusage before{}, after{};
            getrusage(RUSAGE_CHILDREN, &before);
            pid_t pid = fork();
            if (pid == 0) {
                execl(svdag_tool, svdag_tool, "build", path, out.c_str(), "--quiet", "--threads",
                      "2", (char *)nullptr);
                _exit(127);
            }
            int wstatus = 0;
            waitpid(pid, &wstatus, 0);
            getrusage(RUSAGE_CHILDREN, &after);
            if (!WIFEXITED(wstatus) || WEXITSTATUS(wstatus) != 0) die("svdag build failed");
            auto cpu = [](const rusage &r) {
                return (double)r.ru_utime.tv_sec + 1e-6 * (double)r.ru_utime.tv_usec +
                       (double)r.ru_stime.tv_sec + 1e-6 * (double)r.ru_stime.tv_usec;
            };
            record("end_to_end svdag_build_cli_cpu_s", cpu(after) - cpu(before));
            unlink(out.c_str());
            double t0 = thread_seconds();
            {
                std::ifstream in(path, std::ios::binary);
                std::vector<char> bytes((std::istreambuf_iterator<char>(in)),
                                        std::istreambuf_iterator<char>());
                uint64_t count;
                memcpy(&count, bytes.data() + 16, 8);
                uint32_t flags;
                memcpy(&flags, bytes.data() + 8, 4);
                size_t rec = flags & 1 ? 15 : 12;
                openvdb::MaskGrid::Ptr g = openvdb::MaskGrid::create(false);
                auto acc = g->getAccessor();
                for (uint64_t i = 0; i < count; i++) {
                    int32_t c[3];
                    memcpy(c, bytes.data() + 24 + rec * i, 12);
                    acc.setValueOn(openvdb::Coord(c[0], c[1], c[2]));
                }
                std::string vdb_path =
                    std::string("/tmp/bench_peers_") + std::to_string(getpid()) + ".vdb";
                openvdb::io::File file(vdb_path);
                file.setCompression(openvdb::io::COMPRESS_BLOSC |
                                    openvdb::io::COMPRESS_ACTIVE_MASK);
                file.write({g});
                file.close();
                unlink(vdb_path.c_str());
            }
            record("end_to_end vdb_read_build_write_cpu_s", thread_seconds() - t0);
        }
        for (const QuerySet &q : sets) {
            if (skip_queries) break;
            size_t n = q.size();
            const uint32_t *p = q.xyz.data();
            std::map<std::string, size_t> hits;
            auto timed = [&](const std::string &method, const std::function<size_t()> &fn) {
                double t0 = thread_seconds();
                size_t h = fn();
                double t1 = thread_seconds();
                hits[method] = h;
                record("query " + q.name + " " + method, (double)n / 1e6 / (t1 - t0));
            };
            timed("svdag_contains", [&] {
                size_t h = 0;
                for (size_t i = 0; i < n; i++) {
                    uint8_t f = 0;
                    svdag_reader_contains(reader, 0, p[3 * i], p[3 * i + 1], p[3 * i + 2], &f);
                    h += (size_t)f;
                }
                return h;
            });
            timed("svdag_batch", [&] {
                size_t h = 0;
                for (size_t i = 0; i < n; i += 65536) {
                    size_t k = std::min<size_t>(65536, n - i);
                    svdag_reader_contains_batch(reader, 0, p + 3 * i, k, found.data());
                    for (size_t j = 0; j < k; j++) h += found[j];
                }
                return h;
            });
            timed("svdag_index", [&] {
                size_t h = 0;
                for (size_t i = 0; i < n; i++) {
                    uint8_t f = 0;
                    svdag_query_contains(qindex, p[3 * i], p[3 * i + 1], p[3 * i + 2], &f);
                    h += (size_t)f;
                }
                return h;
            });
            timed("svdag_index_batch", [&] {
                size_t h = 0;
                for (size_t i = 0; i < n; i += 65536) {
                    size_t k = std::min<size_t>(65536, n - i);
                    svdag_query_contains_batch(qindex, p + 3 * i, k, found.data());
                    for (size_t j = 0; j < k; j++) h += found[j];
                }
                return h;
            });
            timed("svdag_accessor", [&] {
                svdag_accessor_destroy(accessor);
                check(svdag_accessor_create(qindex, &accessor), "accessor_create");
                size_t h = 0;
                for (size_t i = 0; i < n; i++)
                    h += (size_t)svdag_accessor_contains_inline(accessor, p[3 * i], p[3 * i + 1],
                                                                p[3 * i + 2]);
                return h;
            });
            timed("nano_acc", [&] {
                auto acc = nano->getAccessor();
                size_t h = 0;
                for (size_t i = 0; i < n; i++)
                    h += acc.isActive(
                        nanovdb::Coord((int)p[3 * i], (int)p[3 * i + 1], (int)p[3 * i + 2]));
                return h;
            });
            timed("nano_tree", [&] {
                const auto &tree = nano->tree();
                size_t h = 0;
                for (size_t i = 0; i < n; i++)
                    h += tree.isActive(
                        nanovdb::Coord((int)p[3 * i], (int)p[3 * i + 1], (int)p[3 * i + 2]));
                return h;
            });
            timed("vdb_acc", [&] {
                auto acc = vdb->getConstAccessor();
                size_t h = 0;
                for (size_t i = 0; i < n; i++)
                    h += acc.isValueOn(
                        openvdb::Coord((int)p[3 * i], (int)p[3 * i + 1], (int)p[3 * i + 2]));
                return h;
            });
            for (auto &kv : hits)
                if (kv.second != hits["nano_acc"])
                    die("set " + q.name + ": " + kv.first + " found " + std::to_string(kv.second) +
                        ", NanoVDB " + std::to_string(hits["nano_acc"]));
            if (round == 0)
                printf("peers model=%s set=%s queries=%zu hits=%zu\n", label.c_str(),
                       q.name.c_str(), n, hits["nano_acc"]);
        }
        fflush(stdout);
    }
    // Medians and ratios.
    for (const std::string &k : order)
        printf("peers model=%s %s median=%.2f min=%.2f max=%.2f\n", label.c_str(), k.c_str(),
               median(figures[k]), *std::min_element(figures[k].begin(), figures[k].end()),
               *std::max_element(figures[k].begin(), figures[k].end()));
    auto ratio = [&](const std::string &a, const std::string &b) {
        if (!figures.count(a) || !figures.count(b)) return;
        std::vector<double> r;
        for (size_t i = 0; i < figures[a].size(); i++) r.push_back(figures[a][i] / figures[b][i]);
        printf("peers model=%s ratio %s / %s = %.2f (min %.2f max %.2f)\n", label.c_str(),
               a.c_str(), b.c_str(), median(r), *std::min_element(r.begin(), r.end()),
               *std::max_element(r.begin(), r.end()));
    };
    for (const char *set : {"random", "sorted", "coherent", "miss"}) {
        std::string q = std::string("query ") + set + " ";
        for (const char *m :
             {"svdag_contains", "svdag_index", "svdag_index_batch", "svdag_accessor"})
            ratio(q + m, q + "nano_acc");
    }
    ratio("build svdag_ordered_t1", "build vdb_setvalueon_ordered");
    ratio("build svdag_ordered_t2", "build vdb_setvalueon_ordered");
    ratio("build svdag_shuffled_t2", "build vdb_setvalueon_shuffled");
    ratio("build svdag_shuffled_t2", "build vdb_createpointmask_t2");
    ratio("end_to_end svdag_build_cli_cpu_s", "end_to_end vdb_read_build_write_cpu_s");
    svdag_accessor_destroy(accessor);
    svdag_query_index_destroy(qindex);
    svdag_reader_close(reader);
    return 0;
}
