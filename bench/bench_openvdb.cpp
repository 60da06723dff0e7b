/*
 * bench_openvdb - svdag against OpenVDB and NanoVDB for the same topology.
 *
 *   bench_openvdb WORK_DIR file PATH [GRID]      a shared .vdb/.nvdb file
 *   bench_openvdb WORK_DIR mesh MESH.obj N [HALF_WIDTH]
 *       a narrow-band level set made by OpenVDB's meshToLevelSet with N
 *       voxels along the mesh's longest side, written as a .vdb first
 *
 * For the voxels svdag keeps (level sets: the surface shell; fog: above 0;
 * others: active), it prints one markdown table row:
 *   case | voxels | svdag plain | svdag zstd | OpenVDB bool none/zip/blosc |
 *   OpenVDB mask none/zip/blosc | NanoVDB mask none/zip/blosc |
 *   in memory: svdag plain, svdag zstd, NanoVDB mask | convert s | read s
 * The OpenVDB and NanoVDB files are written by OpenVDB/NanoVDB themselves
 * in the same run from the same voxel set. "read" is OpenVDB's own time to
 * read the source file (NanoVDB's for .nvdb); "convert" is the library
 * call svdag_vdb_to_svdag on that file (read, select, build, write), timed
 * in-process by bench_vdb_convert ($SVDAG_VDB_CONVERT) like the read, the
 * two interleaved, best of 3 each; "svdag convert" is the command (process
 * start, OpenVDB's initialisation and the child process it reads in
 * included), best of 2. The commands run the tool named by $SVDAG_TOOL
 * (default "svdag").
 *
 *   bench_openvdb WORK_DIR levelset MESH.obj N OUT.vdb
 *       only writes the level set (for profiling a conversion by hand)
 */
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <sys/stat.h>
#include <vector>

#include <openvdb/openvdb.h>
#include <openvdb/io/File.h>
#include <openvdb/tools/MeshToVolume.h>

#define NANOVDB_USE_ZIP
#define NANOVDB_USE_BLOSC
#include <nanovdb/util/IO.h>
#include <nanovdb/util/OpenToNanoVDB.h>

#include "svdag.h"

namespace {

double now() {
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch())
        .count();
}

uint64_t file_size(const std::string &path) {
    struct stat st;
    return stat(path.c_str(), &st) == 0 ? uint64_t(st.st_size) : 0;
}

bool ends_with(const std::string &s, const char *suffix) {
    const size_t n = std::strlen(suffix);
    return s.size() >= n && s.compare(s.size() - n, n, suffix) == 0;
}

/* Live bytes of the svdag reader's allocations. */
std::atomic<uint64_t> g_live{0};
void *count_alloc(void *, size_t size) {
    g_live += size;
    return std::malloc(size);
}
void count_free(void *, void *p, size_t size) {
    if (p) g_live -= size;
    std::free(p);
}
void *count_realloc(void *, void *p, size_t old_size, size_t new_size) {
    g_live += new_size;
    g_live -= old_size;
    return std::realloc(p, new_size);
}

uint64_t reader_memory(const std::string &path) {
    svdag_read_options o{};
    o.struct_size = sizeof o;
    o.allocator.alloc = count_alloc;
    o.allocator.free = count_free;
    o.allocator.realloc = count_realloc;
    const uint64_t before = g_live;
    svdag_reader *r = nullptr;
    svdag_error e;
    if (svdag_reader_open_file(path.c_str(), &o, &r, &e) != SVDAG_OK) {
        std::fprintf(stderr, "reader: %s\n", e.message);
        std::exit(1);
    }
    const uint64_t bytes = g_live - before;
    svdag_reader_close(r);
    return bytes;
}

std::string tool() {
    const char *t = std::getenv("SVDAG_TOOL");
    return t && *t ? t : "svdag";
}

/* Runs `svdag convert ARGS`; exits on failure. */
void convert(const std::string &args) {
    const std::string command = tool() + " convert -q " + args;
    if (std::system(command.c_str()) != 0) {
        std::fprintf(stderr, "bench_openvdb: failed: %s\n", command.c_str());
        std::exit(1);
    }
}

uint64_t voxel_count(const std::string &path) {
    svdag_reader *r = nullptr;
    svdag_error e;
    svdag_info info{};
    info.struct_size = sizeof info;
    if (svdag_reader_open_file(path.c_str(), nullptr, &r, &e) != SVDAG_OK ||
        svdag_reader_info(r, &info) != SVDAG_OK)
        std::exit(1);
    svdag_reader_close(r);
    return info.voxel_count;
}

/* A tiny OBJ reader: v lines and f lines (polygons fanned to triangles). */
void load_obj(const std::string &path, std::vector<openvdb::Vec3s> &points,
              std::vector<openvdb::Vec3I> &triangles) {
    std::ifstream in(path);
    if (!in) {
        std::fprintf(stderr, "cannot open %s\n", path.c_str());
        std::exit(2);
    }
    std::string line;
    while (std::getline(in, line)) {
        if (line.size() < 2) continue;
        std::istringstream s(line.substr(2));
        if (line[0] == 'v' && line[1] == ' ') {
            float x, y, z;
            s >> x >> y >> z;
            points.emplace_back(x, y, z);
        } else if (line[0] == 'f' && line[1] == ' ') {
            std::vector<int64_t> idx;
            std::string token;
            while (s >> token) {
                int64_t i = std::atoll(token.c_str());
                if (i < 0) i += int64_t(points.size()) + 1;
                idx.push_back(i - 1);
            }
            for (size_t k = 2; k < idx.size(); ++k)
                triangles.emplace_back(uint32_t(idx[0]), uint32_t(idx[k - 1]), uint32_t(idx[k]));
        }
    }
}

std::string make_level_set(const std::string &work, const std::string &mesh, uint32_t n,
                           float half_width, double &seconds) {
    std::vector<openvdb::Vec3s> points;
    std::vector<openvdb::Vec3I> triangles;
    load_obj(mesh, points, triangles);
    openvdb::Vec3s lo(1e30f), hi(-1e30f);
    for (const auto &p : points) {
        lo = openvdb::math::minComponent(lo, p);
        hi = openvdb::math::maxComponent(hi, p);
    }
    const double extent = std::max({hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]});
    auto xform = openvdb::math::Transform::createLinearTransform(extent / n);
    const double t0 = now();
    std::vector<openvdb::Vec4I> quads;
    auto grid = openvdb::tools::meshToLevelSet<openvdb::FloatGrid>(*xform, points, triangles, quads,
                                                                   half_width);
    seconds = now() - t0;
    std::string base = mesh.substr(mesh.find_last_of('/') + 1);
    base = base.substr(0, base.find('.'));
    grid->setName("surface");
    const std::string path = work + "/" + base + "_" + std::to_string(n) + ".vdb";
    openvdb::io::File(path).write(openvdb::GridPtrVec{grid});
    return path;
}

double openvdb_read_seconds(const std::string &path, const std::string &grid, int repeats = 2) {
    double best = 1e30;
    for (int rep = 0; rep < repeats; ++rep) {
        const double t0 = now();
        if (ends_with(path, ".nvdb")) {
            auto h = nanovdb::io::readGrid(path, 0);
            if (!h) std::exit(1);
        } else {
            openvdb::io::File f(path);
            f.open(false);
            auto g = grid.empty() ? f.readGrid(f.beginName().gridName()) : f.readGrid(grid);
            f.close();
            if (!g) std::exit(1);
        }
        best = std::min(best, now() - t0);
    }
    return best;
}

std::string mib(uint64_t bytes) {
    char b[32];
    if (bytes >= (1u << 20))
        std::snprintf(b, sizeof b, "%.2f MiB", bytes / 1048576.0);
    else
        std::snprintf(b, sizeof b, "%.1f KiB", bytes / 1024.0);
    return b;
}

void run_case(const std::string &work, const std::string &label, const std::string &source,
              const std::string &grid) {
    const std::string plain = work + "/" + label + ".svdag";
    const std::string packed = work + "/" + label + ".zstd.svdag";
    // Topology only, as the mask grids; 2 builder threads (2 cores).
    const std::string select =
        "--no-attributes --threads 2" + (grid.empty() ? std::string() : " --grid '" + grid + "'");
    double command_seconds = 1e30;
    for (int rep = 0; rep < 2; ++rep) {
        const double t0 = now();
        convert("'" + source + "' '" + plain + "' " + select);
        command_seconds = std::min(command_seconds, now() - t0);
    }
    // The library call and OpenVDB's read, in-process both, interleaved.
    double read = 1e30, convert_seconds = 1e30;
    const char *helper = std::getenv("SVDAG_VDB_CONVERT");
    for (int rep = 0; rep < 3; ++rep) {
        read = std::min(read, openvdb_read_seconds(source, grid, 1));
        if (!helper) continue;
        const std::string command =
            std::string(helper) + " '" + source + "' '" + plain + "' '" + grid + "' 2 1";
        FILE *p = popen(command.c_str(), "r");
        double seconds = 0;
        if (!p || std::fscanf(p, "%lf", &seconds) != 1 || pclose(p) != 0) {
            std::fprintf(stderr, "bench_openvdb: failed: %s\n", command.c_str());
            std::exit(1);
        }
        convert_seconds = std::min(convert_seconds, seconds);
    }
    if (!helper) convert_seconds = command_seconds;
    const double z0 = now();
    convert("'" + source + "' '" + packed + "' " + select + " --zstd 19");
    const double zstd_seconds = now() - z0;

    // The same voxel set as OpenVDB bool and mask grids, each compression.
    uint64_t bool_size[3], mask_size[3];
    const char *modes[3] = {"none", "zip", "blosc"};
    std::string mask_path;
    for (int t = 0; t < 2; ++t)
        for (int c = 0; c < 3; ++c) {
            const std::string out =
                work + "/" + label + (t ? ".mask" : ".bool") + std::to_string(c) + ".vdb";
            convert("'" + plain + "' '" + out + "' --compression " + modes[c] +
                    (t ? " --mask" : ""));
            (t ? mask_size : bool_size)[c] = file_size(out);
            if (t && c == 0) mask_path = out;
        }
    // NanoVDB mask grid of the same topology, in memory and in files.
    openvdb::io::File f(mask_path);
    f.open(false);
    auto mask = openvdb::gridPtrCast<openvdb::MaskGrid>(f.readGrid(f.beginName().gridName()));
    f.close();
    auto handle = nanovdb::openToNanoVDB(*mask);
    const uint64_t nano_memory = handle.size();
    uint64_t nano_size[3];
    const nanovdb::io::Codec codecs[3] = {nanovdb::io::Codec::NONE, nanovdb::io::Codec::ZIP,
                                          nanovdb::io::Codec::BLOSC};
    for (int c = 0; c < 3; ++c) {
        const std::string out = work + "/" + label + ".nano" + std::to_string(c) + ".nvdb";
        nanovdb::io::writeGrid(out, handle, codecs[c]);
        nano_size[c] = file_size(out);
    }
    const uint64_t mem_plain = reader_memory(plain), mem_zstd = reader_memory(packed);
    const uint64_t s_plain = file_size(plain), s_zstd = file_size(packed);
    const uint64_t best_vdb = std::min({bool_size[1], bool_size[2], mask_size[1], mask_size[2]});

    std::printf("| %s | %llu | %s | %s | %s / %s / %s | %s / %s / %s | %s / %s / %s | %s | %s | %s "
                "| %.1fx | "
                "%.1fx | %.2fx | %.3f | %.3f | %.2f | %.2f | %.2f |\n",
                label.c_str(), (unsigned long long)voxel_count(plain), mib(s_plain).c_str(),
                mib(s_zstd).c_str(), mib(bool_size[0]).c_str(), mib(bool_size[1]).c_str(),
                mib(bool_size[2]).c_str(), mib(mask_size[0]).c_str(), mib(mask_size[1]).c_str(),
                mib(mask_size[2]).c_str(), mib(nano_size[0]).c_str(), mib(nano_size[1]).c_str(),
                mib(nano_size[2]).c_str(), mib(mem_plain).c_str(), mib(mem_zstd).c_str(),
                mib(nano_memory).c_str(), double(nano_memory) / double(mem_plain),
                double(best_vdb) / double(s_zstd), double(s_zstd) / double(nano_size[1]),
                convert_seconds, read, convert_seconds / read, command_seconds, zstd_seconds);
    std::fflush(stdout);
}

} // namespace

int main(int argc, char **argv) {
    if (argc < 4) { // "WORK header table" prints the table header
        std::fprintf(
            stderr,
            "usage: bench_openvdb WORK file PATH [GRID] | WORK mesh MESH.obj N [HALF_WIDTH]\n");
        return 2;
    }
    openvdb::initialize();
    const std::string work = argv[1], kind = argv[2];
    if (kind == "header") {
        std::printf(
            "| case | voxels | svdag | svdag zstd-19 | OpenVDB bool none / zip / blosc | OpenVDB "
            "mask none / "
            "zip / blosc | NanoVDB mask none / zip / blosc | mem svdag | mem svdag zstd | mem "
            "NanoVDB | "
            "NanoVDB mem / svdag mem | best OpenVDB compressed / svdag zstd | svdag zstd / NanoVDB "
            "zip | "
            "convert s | OpenVDB read s | convert / read | svdag convert s | zstd convert s |\n");
        std::printf("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
        return 0;
    }
    if (kind == "file") {
        const std::string path = argv[3];
        const std::string grid = argc > 4 ? argv[4] : "";
        std::string label = path.substr(path.find_last_of('/') + 1);
        run_case(work, label, path, grid);
        return 0;
    }
    if (kind == "levelset" && argc == 6) {
        double seconds = 0;
        const std::string path =
            make_level_set(work, argv[3], uint32_t(std::atoi(argv[4])), 3.0f, seconds);
        if (std::rename(path.c_str(), argv[5]) != 0) return 1;
        std::fprintf(stderr, "meshToLevelSet %s: %.1f s -> %s\n", argv[3], seconds, argv[5]);
        return 0;
    }
    if (kind == "mesh" && argc >= 5) {
        const uint32_t n = uint32_t(std::atoi(argv[4]));
        const float half_width = argc > 5 ? float(std::atof(argv[5])) : 3.0f;
        double seconds = 0;
        const std::string path = make_level_set(work, argv[3], n, half_width, seconds);
        std::fprintf(stderr, "meshToLevelSet %s at %u: %.1f s, file %s\n", argv[3], n, seconds,
                     mib(file_size(path)).c_str());
        std::string label = path.substr(path.find_last_of('/') + 1);
        run_case(work, label, path, "surface");
        std::remove(path.c_str());
        return 0;
    }
    std::fprintf(stderr, "bad arguments\n");
    return 2;
}
