/*
 * bench_mesh_openvdb - the established alternative for mesh voxelization:
 * OpenVDB's mesh-to-volume conversion on the same meshes and grids as
 * `svdag voxelize`, as the baseline of bench/run_mesh.sh (issue 3, item 8).
 *
 *   bench_mesh_openvdb MESH --resolution N [--resolution N ...]
 *                      [--threads T] [--repeat R]
 *
 * Loads MESH with Assimp (the loader of svdag_mesh too) with the node
 * transforms applied, and fits the grid as svdag voxelize does: one
 * uniform voxel size, the bounding box's longest side divided by N, grid
 * voxel (0,0,0) at the box minimum. Then, for each N, times
 * openvdb::tools::meshToUnsignedDistanceField with a half-width of one
 * voxel on T TBB threads (default 2), the fastest of R runs (default 1).
 * The unsigned field is the fair choice: the shared meshes are not all
 * closed, so a signed one would spend time on a meaningless inside/outside
 * flood, and svdag voxelizes surfaces only.
 *
 * "Surface voxels" are the band's active voxels whose center lies within
 * half a voxel diagonal (sqrt(3)/2 voxels) of the surface. Every voxel
 * whose closed box touches a triangle (the conservative voxelization of
 * svdag voxelize) is among them, so this count is an upper bound of that
 * one; the band's other active voxels are reported too.
 *
 * Prints one line per resolution (seconds: wall time of the conversion;
 * cpu_s: the process's CPU time over it, all threads, which the shared
 * machine's load disturbs less):
 *   openvdb_mesh mesh=NAME resolution=N triangles=T threads=T
 *     load_s=S seconds=S cpu_s=C band_voxels=B surface_voxels=V
 */
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include <assimp/Importer.hpp>
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <openvdb/openvdb.h>
#include <openvdb/tools/MeshToVolume.h>
#include <sys/resource.h>
#include <tbb/global_control.h>

namespace {

struct Mesh {
    std::vector<openvdb::Vec3s> points;
    std::vector<openvdb::Vec3I> triangles;
    double min[3], max[3];
};

double now_seconds() {
    using clock = std::chrono::steady_clock;
    return std::chrono::duration<double>(clock::now().time_since_epoch()).count();
}

bool load_mesh(const char *path, Mesh &mesh) {
    Assimp::Importer importer;
    const aiScene *scene =
        importer.ReadFile(path, aiProcess_Triangulate | aiProcess_PreTransformVertices |
                                    aiProcess_JoinIdenticalVertices | aiProcess_SortByPType);
    if (!scene) {
        std::fprintf(stderr, "bench_mesh_openvdb: %s: %s\n", path, importer.GetErrorString());
        return false;
    }
    for (int a = 0; a < 3; a++) {
        mesh.min[a] = std::numeric_limits<double>::infinity();
        mesh.max[a] = -std::numeric_limits<double>::infinity();
    }
    for (unsigned m = 0; m < scene->mNumMeshes; m++) {
        const aiMesh *am = scene->mMeshes[m];
        if (!(am->mPrimitiveTypes & aiPrimitiveType_TRIANGLE)) continue;
        size_t base = mesh.points.size();
        for (unsigned v = 0; v < am->mNumVertices; v++) {
            const aiVector3D &p = am->mVertices[v];
            mesh.points.emplace_back(p.x, p.y, p.z);
        }
        for (unsigned f = 0; f < am->mNumFaces; f++) {
            const aiFace &face = am->mFaces[f];
            if (face.mNumIndices != 3) continue;
            mesh.triangles.emplace_back(static_cast<uint32_t>(base + face.mIndices[0]),
                                        static_cast<uint32_t>(base + face.mIndices[1]),
                                        static_cast<uint32_t>(base + face.mIndices[2]));
            /* The box of the triangles' corners, as the voxelizer fits it. */
            for (int k = 0; k < 3; k++) {
                const aiVector3D &p = am->mVertices[face.mIndices[k]];
                const double c[3] = {p.x, p.y, p.z};
                for (int a = 0; a < 3; a++) {
                    mesh.min[a] = std::min(mesh.min[a], c[a]);
                    mesh.max[a] = std::max(mesh.max[a], c[a]);
                }
            }
        }
    }
    if (mesh.triangles.empty()) {
        std::fprintf(stderr, "bench_mesh_openvdb: %s: no triangles\n", path);
        return false;
    }
    return true;
}

double cpu_seconds() {
    struct rusage usage;
    getrusage(RUSAGE_SELF, &usage);
    return static_cast<double>(usage.ru_utime.tv_sec + usage.ru_stime.tv_sec) +
           1e-6 * static_cast<double>(usage.ru_utime.tv_usec + usage.ru_stime.tv_usec);
}

const char *base_name(const char *path) {
    const char *slash = std::strrchr(path, '/');
    return slash ? slash + 1 : path;
}

int usage() {
    std::fprintf(stderr, "usage: bench_mesh_openvdb MESH --resolution N [--resolution N ...] "
                         "[--threads T] [--repeat R]\n");
    return 1;
}

} // namespace

int main(int argc, char **argv) {
    const char *path = nullptr;
    std::vector<unsigned> resolutions;
    unsigned threads = 2, repeat = 1;
    for (int i = 1; i < argc; i++) {
        std::string arg = argv[i];
        auto value = [&](unsigned &out) {
            if (i + 1 >= argc) return false;
            char *end = nullptr;
            unsigned long v = std::strtoul(argv[++i], &end, 10);
            if (!*argv[i] || *end || v < 1 || v > (1ul << 20)) return false;
            out = static_cast<unsigned>(v);
            return true;
        };
        unsigned v = 0;
        if (arg == "--resolution") {
            if (!value(v)) return usage();
            resolutions.push_back(v);
        } else if (arg == "--threads") {
            if (!value(threads)) return usage();
        } else if (arg == "--repeat") {
            if (!value(repeat)) return usage();
        } else if (!path && arg.size() && arg[0] != '-') {
            path = argv[i];
        } else {
            return usage();
        }
    }
    if (!path || resolutions.empty()) return usage();

    openvdb::initialize();
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);

    double load_start = now_seconds();
    Mesh mesh;
    if (!load_mesh(path, mesh)) return 2;
    double load_seconds = now_seconds() - load_start;
    double extent = 0;
    for (int a = 0; a < 3; a++) extent = std::max(extent, mesh.max[a] - mesh.min[a]);
    const std::vector<openvdb::Vec4I> no_quads;

    for (unsigned n : resolutions) {
        double voxel = extent / n;
        /* Voxel centers at min + (i + 0.5) * voxel: OpenVDB puts a voxel's
         * center at its index coordinate, like svdag (spec 5.1). */
        openvdb::math::Transform::Ptr xform =
            openvdb::math::Transform::createLinearTransform(voxel);
        xform->postTranslate(openvdb::Vec3d(mesh.min[0] + 0.5 * voxel, mesh.min[1] + 0.5 * voxel,
                                            mesh.min[2] + 0.5 * voxel));
        double best = std::numeric_limits<double>::infinity(), best_cpu = 0;
        uint64_t band = 0, surface = 0;
        for (unsigned r = 0; r < repeat; r++) {
            double start = now_seconds(), cpu_start = cpu_seconds();
            openvdb::FloatGrid::Ptr grid =
                openvdb::tools::meshToUnsignedDistanceField<openvdb::FloatGrid>(
                    *xform, mesh.points, mesh.triangles, no_quads, 1.0f);
            double seconds = now_seconds() - start, cpu = cpu_seconds() - cpu_start;
            if (seconds < best) {
                best = seconds;
                best_cpu = cpu;
            }
            /* Distances are in world units. */
            const float limit_distance = static_cast<float>(0.5 * std::sqrt(3.0) * voxel);
            band = surface = 0;
            for (auto it = grid->cbeginValueOn(); it; ++it) {
                uint64_t count = it.getVoxelCount();
                band += count;
                if (*it <= limit_distance) surface += count;
            }
        }
        std::printf("openvdb_mesh mesh=%s resolution=%u triangles=%zu threads=%u load_s=%.3f "
                    "seconds=%.3f cpu_s=%.3f band_voxels=%llu surface_voxels=%llu\n",
                    base_name(path), n, mesh.triangles.size(), threads, load_seconds, best,
                    best_cpu, static_cast<unsigned long long>(band),
                    static_cast<unsigned long long>(surface));
        std::fflush(stdout);
    }
    return 0;
}
