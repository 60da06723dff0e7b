// estimate.cpp - what a voxelization will take, before any of it is done,
// so a resolution that would need terabytes is refused in a second instead
// of running until the machine gives out (svdag_mesh_estimate_build).
//
// A unit cube touches a plane of unit normal n when its center is within
// (|nx| + |ny| + |nz|) / 2 of it, so conservative voxelization sets about
// area x (|nx| + |ny| + |nz|) voxels of a large triangle; its edges add a
// band of about half their L1 length, and even the smallest triangle sets a
// voxel. Shared edges are counted by both triangles, so on closed meshes the
// estimate errs high. The same count at the 32^3 brick scale gives the
// (brick, triangle) pairs of the binning pass.
#include <algorithm>
#include <cmath>

#include <unistd.h>

#include "voxelize.hpp"

namespace svdag_mesh_impl {

namespace {

// Per part, in world units: sum of area x L1(normal), sum of edge L1
// lengths / 2, and the triangle count.
struct PartSums {
    double area = 0, edges = 0, triangles = 0;
};

PartSums part_sums(const svdag_mesh_scene &scene, const PartSpec &spec) {
    PartSums s;
    for (uint32_t m : spec.meshes) {
        const Mesh &mesh = scene.meshes[m];
        for (size_t f = 0; f + 2 < mesh.indices.size(); f += 3) {
            const float *a = &mesh.positions[size_t(mesh.indices[f]) * 3];
            const float *b = &mesh.positions[size_t(mesh.indices[f + 1]) * 3];
            const float *c = &mesh.positions[size_t(mesh.indices[f + 2]) * 3];
            double e1[3], e2[3], e3[3];
            for (int k = 0; k < 3; k++) {
                e1[k] = double(b[k]) - a[k];
                e2[k] = double(c[k]) - a[k];
                e3[k] = double(c[k]) - b[k];
            }
            // |e1 x e2| / 2 times L1 of the unit normal = L1 of the cross / 2.
            double cx = e1[1] * e2[2] - e1[2] * e2[1], cy = e1[2] * e2[0] - e1[0] * e2[2],
                   cz = e1[0] * e2[1] - e1[1] * e2[0];
            s.area += 0.5 * (std::fabs(cx) + std::fabs(cy) + std::fabs(cz));
            for (const double *e : {e1, e2, e3})
                s.edges += 0.5 * (std::fabs(e[0]) + std::fabs(e[1]) + std::fabs(e[2]));
            s.triangles += 1;
        }
    }
    return s;
}

} // namespace

uint64_t memory_limit(uint64_t max_memory) {
    if (max_memory) return max_memory;
    const long pages = sysconf(_SC_PHYS_PAGES), page_size = sysconf(_SC_PAGE_SIZE);
    if (pages <= 0 || page_size <= 0) return uint64_t(4) << 30;
    return std::max<uint64_t>(uint64_t(pages) * uint64_t(page_size) / 2, uint64_t(256) << 20);
}

WorkEstimate estimate_work(const svdag_mesh_scene &scene,
                           const svdag_mesh_voxelize_options &options) {
    WorkEstimate w;
    const uint32_t depth = options.depth ? options.depth : 10;
    const double attribute = double(svdag_mesh_attribute_size(&options));
    double world_min[3], vs;
    fit_grid(scene, std::min<uint32_t>(depth, 21), world_min, &vs);
    if (scene.is_point_cloud) {
        // Every point may land in a voxel of its own.
        const double points = double(scene.points.positions.size() / 3);
        const double cells = std::ldexp(1.0, int(3 * std::min<uint32_t>(depth, 21)));
        w.voxels = std::min(points, cells);
        w.bytes = points * 16 + w.voxels * (double(kBytesPerVoxel) + attribute);
        return w;
    }
    const std::vector<PartSpec> specs = part_specs(scene, options.parts);
    for (size_t p = 0; p < specs.size(); p++) {
        uint32_t part_depth = depth;
        if (options.part_depths && p < options.part_depth_count && options.part_depths[p])
            part_depth = std::min(options.part_depths[p], depth);
        const double part_vs = vs * std::ldexp(1.0, int(depth - part_depth));
        const double edge = std::ldexp(1.0, int(std::min<uint32_t>(5, part_depth)));
        const PartSums s = part_sums(scene, specs[p]);
        const double cells = std::ldexp(1.0, int(3 * part_depth));
        const double voxels = s.area / (part_vs * part_vs) + s.edges / part_vs + s.triangles;
        w.voxels += std::min(voxels, cells);
        const double brick_vs = part_vs * edge;
        // A triangle that straddles a brick border is binned to both sides:
        // half a brick more in each direction.
        const double pairs =
            s.area / (brick_vs * brick_vs) + 2 * s.edges / brick_vs + 2 * s.triangles;
        w.pairs = std::max(w.pairs, pairs);
    }
    w.bytes = w.pairs * double(kBytesPerPair) + w.voxels * (double(kBytesPerVoxel) + attribute);
    return w;
}

} // namespace svdag_mesh_impl
