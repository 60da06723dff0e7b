// raster.hpp - conservative triangle/box overlap after Schwarz and Seidel
// ("Fast parallel surface and solid voxelization on GPUs", 2010): a box
// overlaps a triangle iff it straddles the triangle's plane and overlaps the
// triangle in each of the three axis projections. The plane test is done
// per voxel column (the range of voxels the plane crosses), the projection
// tests with precomputed edge functions. Boxes are closed and grown by
// kGrow voxels, so a voxel that an edge or a vertex merely touches is set
// by every triangle sharing it: adjacent triangles leave no holes.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace svdag_mesh_impl {

static const double kGrow = 1e-7;

// Projections: 0 = (x, y) seen along z, 1 = (y, z) along x, 2 = (z, x) along y.
static const int kProjA[3] = {0, 1, 2};
static const int kProjB[3] = {1, 2, 0};
static const int kProjC[3] = {2, 0, 1};

struct TriangleSetup {
    double v0[3];
    double n[3];
    double plane_d;     // n . v0
    double en[3][3][2]; // edge normals [projection][edge][2]
    double ed[3][3];    // edge offsets for a box of size `box`
    int lo[3], hi[3];   // voxel bounding box (inclusive), unclipped

    // box: edge length of the boxes tested (1 for voxels, the brick size
    // for bricks). The grid is [0, limit) per axis.
    void init(const float *a, const float *b, const float *c, double box) {
        const float *v[3] = {a, b, c};
        double e[3][3];
        for (int k = 0; k < 3; k++) {
            v0[k] = a[k];
            for (int i = 0; i < 3; i++) e[i][k] = double(v[(i + 1) % 3][k]) - double(v[i][k]);
        }
        n[0] = e[0][1] * -e[2][2] - e[0][2] * -e[2][1];
        n[1] = e[0][2] * -e[2][0] - e[0][0] * -e[2][2];
        n[2] = e[0][0] * -e[2][1] - e[0][1] * -e[2][0];
        plane_d = n[0] * v0[0] + n[1] * v0[1] + n[2] * v0[2];
        for (int p = 0; p < 3; p++) {
            int pa = kProjA[p], pb = kProjB[p], pc = kProjC[p];
            double s = n[pc] >= 0 ? 1.0 : -1.0;
            for (int i = 0; i < 3; i++) {
                double nx = -e[i][pb] * s, ny = e[i][pa] * s;
                en[p][i][0] = nx;
                en[p][i][1] = ny;
                ed[p][i] = -(nx * double(v[i][pa]) + ny * double(v[i][pb])) +
                           std::max(0.0, box * nx) + std::max(0.0, box * ny) +
                           kGrow * (std::fabs(nx) + std::fabs(ny));
            }
        }
        for (int k = 0; k < 3; k++) {
            double mn = std::min({double(a[k]), double(b[k]), double(c[k])});
            double mx = std::max({double(a[k]), double(b[k]), double(c[k])});
            lo[k] = int(std::floor(mn - kGrow));
            hi[k] = int(std::floor(mx + kGrow));
        }
    }

    bool projection_overlaps(int p, double a, double b) const {
        for (int i = 0; i < 3; i++)
            if (en[p][i][0] * a + en[p][i][1] * b + ed[p][i] < 0) return false;
        return true;
    }

    // Full test of the box [p, p + box] (for bricks).
    bool box_overlaps(const double p[3], double box) const {
        double c1 = 0, c2 = 0;
        for (int k = 0; k < 3; k++) {
            double lo_k = p[k] - kGrow, hi_k = p[k] + box + kGrow;
            c1 += n[k] * (n[k] > 0 ? hi_k : lo_k);
            c2 += n[k] * (n[k] > 0 ? lo_k : hi_k);
        }
        if ((c1 - plane_d) < 0 || (c2 - plane_d) > 0) return false;
        for (int q = 0; q < 3; q++)
            if (!projection_overlaps(q, p[kProjA[q]], p[kProjB[q]])) return false;
        return true;
    }

    // Calls emit(x, y, z) for every unit voxel in [clip_lo, clip_hi]
    // (inclusive) that the triangle overlaps.
    template <class Emit>
    void rasterize(const int clip_lo[3], const int clip_hi[3], Emit &&emit) const {
        int lo_c[3], hi_c[3];
        for (int k = 0; k < 3; k++) {
            lo_c[k] = std::max(lo[k], clip_lo[k]);
            hi_c[k] = std::min(hi[k], clip_hi[k]);
            if (lo_c[k] > hi_c[k]) return;
        }
        // Columns along the dominant normal axis w: the plane crosses few
        // voxels per column, so the work follows the covered voxels.
        int w = 0;
        if (std::fabs(n[1]) > std::fabs(n[w])) w = 1;
        if (std::fabs(n[2]) > std::fabs(n[w])) w = 2;
        int proj_w = w == 2 ? 0 : (w == 0 ? 1 : 2); // the projection seen along w
        int u = kProjA[proj_w], v = kProjB[proj_w];
        int proj_u = (proj_w + 1) % 3, proj_v = (proj_w + 2) % 3;
        double inv_nw = 1.0 / n[w];
        double du = -n[u] * inv_nw, dv = -n[v] * inv_nw;
        double pos[3];
        for (int iu = lo_c[u]; iu <= hi_c[u]; iu++) {
            for (int iv = lo_c[v]; iv <= hi_c[v]; iv++) {
                if (!projection_overlaps(proj_w, double(iu), double(iv))) continue;
                // Plane height over the column's square [iu, iu+1] x [iv, iv+1].
                double base = plane_d * inv_nw + du * iu + dv * iv;
                double wmin = base + std::min(0.0, du) + std::min(0.0, dv);
                double wmax = base + std::max(0.0, du) + std::max(0.0, dv);
                double grow = kGrow * (1.0 + std::fabs(du) + std::fabs(dv));
                int w0 = std::max(lo_c[w], int(std::ceil(wmin - 1.0 - grow)));
                int w1 = std::min(hi_c[w], int(std::floor(wmax + grow)));
                pos[u] = iu;
                pos[v] = iv;
                for (int iw = w0; iw <= w1; iw++) {
                    pos[w] = iw;
                    if (!projection_overlaps(proj_u, pos[kProjA[proj_u]], pos[kProjB[proj_u]]))
                        continue;
                    if (!projection_overlaps(proj_v, pos[kProjA[proj_v]], pos[kProjB[proj_v]]))
                        continue;
                    emit(int(pos[0]), int(pos[1]), int(pos[2]));
                }
            }
        }
    }
};

} // namespace svdag_mesh_impl
