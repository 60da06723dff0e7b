/*
 * vdb_check - the OpenVDB side of the converter tests: it reads files with
 * OpenVDB itself (and NanoVDB files with NanoVDB's own reader, converted by
 * nanovdb::nanoToOpenVDB), never with the converter under test.
 *
 *   vdb_check voxels SRC[:GRID] MODE OUT.vdb[:GRID]
 *       the expected voxel set of SRC's grid (MODE: active, surface, or
 *       threshold=T) equals the active voxels of OUT's grid, and the two
 *       index-to-world transforms are identical
 *   vdb_check values SRC[:GRID] OUT.vdb:GRID [TOLERANCE]
 *       every active voxel of OUT's float/vec3 grid has SRC's value there
 *   vdb_check lod OUT.vdb:FINE OUT.vdb:COARSE
 *       every fine voxel's world center lies in an active coarse voxel and
 *       every coarse voxel holds one
 *   vdb_check make FILE.vdb
 *       writes the test scene: a fog "density" ball at negative
 *       coordinates with a rotated, scaled, translated transform, its "Cd"
 *       color grid, a BoolGrid "flags" with an active tile, a second grid
 *       named "density", and a level set "surface"
 *   vdb_check grids FILE.vdb          prints name, type, active voxels
 *   vdb_check make-points FILE.vdb REF.vdb
 *       a PointDataGrid "points" (positions, a Cd and an id attribute, a
 *       few points per voxel) and, in REF.vdb, the mean Cd of each voxel's
 *       points as a Vec3SGrid "Cd"
 *   vdb_check make-tile FILE.vdb
 *       a BoolGrid "huge" with one active root tile (4096^3 voxels) and a
 *       voxel: 33 bytes of tree that expand to 6.9e10 voxels
 *   vdb_check count FILE.vdb:GRID N   the grid has N active voxels
 *
 * GRID is an OpenVDB grid name ("density", "density[1]"); default: the
 * first grid. Exit 0 on success, 1 on a difference, 2 on bad usage/I/O.
 */
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <string>

#include <openvdb/openvdb.h>
#include <openvdb/io/File.h>
#include <openvdb/points/PointConversion.h>
#include <openvdb/tools/LevelSetSphere.h>

#define NANOVDB_USE_ZIP
#define NANOVDB_USE_BLOSC
#include <nanovdb/util/IO.h>
#include <nanovdb/util/NanoToOpenVDB.h>

namespace {

using openvdb::Coord;

struct Spec {
    std::string path, grid;
};

std::string text_of(const Coord &c) {
    return "(" + std::to_string(c.x()) + ", " + std::to_string(c.y()) + ", " +
           std::to_string(c.z()) + ")";
}

Spec parse_spec(const std::string &text) {
    Spec s;
    const size_t colon = text.find(':');
    s.path = text.substr(0, colon);
    if (colon != std::string::npos) s.grid = text.substr(colon + 1);
    return s;
}

bool ends_with(const std::string &s, const char *suffix) {
    const size_t n = std::strlen(suffix);
    return s.size() >= n && s.compare(s.size() - n, n, suffix) == 0;
}

openvdb::GridBase::Ptr load(const Spec &s) {
    if (ends_with(s.path, ".nvdb")) {
        auto handle = s.grid.empty() ? nanovdb::io::readGrid(s.path, 0)
                                     : nanovdb::io::readGrid(s.path, s.grid);
        if (!handle) throw std::runtime_error("no grid '" + s.grid + "' in " + s.path);
        return nanovdb::nanoToOpenVDB(handle);
    }
    openvdb::io::File file(s.path);
    file.open(false);
    openvdb::GridBase::Ptr g;
    if (s.grid.empty()) {
        g = file.readGrid(file.beginName().gridName());
    } else {
        g = file.readGrid(s.grid);
    }
    file.close();
    return g;
}

/* The voxel set the converter should produce, as a MaskGrid. */
openvdb::MaskGrid::Ptr expected_voxels(const openvdb::GridBase &grid, const std::string &mode) {
    auto mask = openvdb::MaskGrid::create();
    mask->setTransform(grid.transform().copy());
    if (mode == "active") {
        grid.apply<openvdb::GridTypes>([&](const auto &g) { mask->topologyUnion(g); });
        return mask;
    }
    auto acc = mask->getAccessor();
    auto scalar = [&](const auto &g) {
        auto in = g.getConstAccessor();
        const bool surface = mode == "surface";
        const double threshold =
            surface ? 0.0 : std::atof(mode.c_str() + std::strlen("threshold="));
        for (auto it = g.cbeginValueOn(); it; ++it) {
            openvdb::CoordBBox box;
            it.getBoundingBox(box);
            for (auto c = box.begin(); c; ++c) {
                const double v = double(*it);
                bool take;
                if (surface) {
                    take = v <= 0.0;
                    if (take) {
                        take = false;
                        const Coord p = *c;
                        const Coord n[6] = {p.offsetBy(1, 0, 0), p.offsetBy(-1, 0, 0),
                                            p.offsetBy(0, 1, 0), p.offsetBy(0, -1, 0),
                                            p.offsetBy(0, 0, 1), p.offsetBy(0, 0, -1)};
                        for (const Coord &q : n)
                            if (double(in.getValue(q)) > 0.0) take = true;
                    }
                } else {
                    take = v > threshold;
                }
                if (take) acc.setValueOn(*c);
            }
        }
    };
    if (grid.isType<openvdb::FloatGrid>())
        scalar(static_cast<const openvdb::FloatGrid &>(grid));
    else if (grid.isType<openvdb::DoubleGrid>())
        scalar(static_cast<const openvdb::DoubleGrid &>(grid));
    else
        throw std::runtime_error("mode " + mode + " needs a float grid, not " + grid.type());
    return mask;
}

openvdb::MaskGrid::Ptr active_of(const openvdb::GridBase &grid) {
    return expected_voxels(grid, "active");
}

int compare_sets(const openvdb::MaskGrid &want, const openvdb::MaskGrid &got) {
    auto missing = want.deepCopy();
    missing->topologyDifference(got);
    auto extra = got.deepCopy();
    extra->topologyDifference(want);
    const auto m = missing->activeVoxelCount(), e = extra->activeVoxelCount();
    if (m || e) {
        std::printf("DIFFERENT: expected %llu voxels, got %llu: %llu missing, %llu extra\n",
                    (unsigned long long)want.activeVoxelCount(),
                    (unsigned long long)got.activeVoxelCount(), (unsigned long long)m,
                    (unsigned long long)e);
        if (m)
            std::printf("  first missing: %s\n",
                        text_of(missing->cbeginValueOn().getCoord()).c_str());
        if (e)
            std::printf("  first extra: %s\n", text_of(extra->cbeginValueOn().getCoord()).c_str());
        return 1;
    }
    return 0;
}

int compare_transforms(const openvdb::GridBase &a, const openvdb::GridBase &b) {
    const openvdb::Mat4d ma = a.transform().baseMap()->getAffineMap()->getMat4();
    const openvdb::Mat4d mb = b.transform().baseMap()->getAffineMap()->getMat4();
    for (int r = 0; r < 4; ++r)
        for (int c = 0; c < 4; ++c)
            if (ma[r][c] != mb[r][c]) {
                std::printf("DIFFERENT transforms: [%d][%d] %.17g vs %.17g\n", r, c, ma[r][c],
                            mb[r][c]);
                return 1;
            }
    // The same world position for a voxel center, through each grid's own map.
    const openvdb::Vec3d wa = a.transform().indexToWorld(Coord(-3, 5, 7));
    const openvdb::Vec3d wb = b.transform().indexToWorld(Coord(-3, 5, 7));
    if ((wa - wb).length() > 1e-12 * (1 + wa.length())) {
        std::printf("DIFFERENT world positions\n");
        return 1;
    }
    return 0;
}

int cmd_voxels(const Spec &src, const std::string &mode, const Spec &out) {
    auto a = load(src);
    auto b = load(out);
    auto want = expected_voxels(*a, mode);
    auto got = active_of(*b);
    int rc = compare_sets(*want, *got);
    rc |= compare_transforms(*a, *b);
    if (rc == 0)
        std::printf("ok: %llu voxels (%s), transforms identical\n",
                    (unsigned long long)want->activeVoxelCount(), mode.c_str());
    return rc;
}

int cmd_values(const Spec &src, const Spec &out, double tolerance) {
    auto a = load(src);
    auto b = load(out);
    uint64_t checked = 0, bad = 0;
    auto report = [&](const Coord &c, double x, double y) {
        if (bad++ < 3) std::printf("  at %s: source %.9g, output %.9g\n", text_of(c).c_str(), x, y);
    };
    if (b->isType<openvdb::FloatGrid>() && a->isType<openvdb::FloatGrid>()) {
        auto in = static_cast<openvdb::FloatGrid &>(*a).getConstAccessor();
        for (auto it = static_cast<openvdb::FloatGrid &>(*b).cbeginValueOn(); it; ++it, ++checked) {
            const double x = in.getValue(it.getCoord()), y = *it;
            if (std::fabs(x - y) > tolerance) report(it.getCoord(), x, y);
        }
    } else if (b->isType<openvdb::Vec3SGrid>() && a->isType<openvdb::Vec3SGrid>()) {
        auto in = static_cast<openvdb::Vec3SGrid &>(*a).getConstAccessor();
        for (auto it = static_cast<openvdb::Vec3SGrid &>(*b).cbeginValueOn(); it; ++it, ++checked) {
            const openvdb::Vec3s x = in.getValue(it.getCoord()), y = *it;
            for (int k = 0; k < 3; ++k)
                if (std::fabs(double(x[k]) - double(y[k])) > tolerance) {
                    report(it.getCoord(), x[k], y[k]);
                    break;
                }
        }
    } else {
        std::printf("cannot compare %s with %s\n", a->type().c_str(), b->type().c_str());
        return 2;
    }
    if (bad) {
        std::printf("DIFFERENT: %llu of %llu values differ by more than %g\n",
                    (unsigned long long)bad, (unsigned long long)checked, tolerance);
        return 1;
    }
    std::printf("ok: %llu values within %g\n", (unsigned long long)checked, tolerance);
    return checked ? 0 : 1;
}

int cmd_lod(const Spec &fine_spec, const Spec &coarse_spec) {
    auto fine = load(fine_spec);
    auto coarse = load(coarse_spec);
    auto fine_set = active_of(*fine);
    auto coarse_set = active_of(*coarse);
    auto hit = openvdb::MaskGrid::create();
    auto hits = hit->getAccessor();
    auto in = coarse_set->getConstAccessor();
    uint64_t outside = 0;
    for (auto it = fine_set->cbeginValueOn(); it; ++it) {
        openvdb::CoordBBox box;
        it.getBoundingBox(box);
        for (auto c = box.begin(); c; ++c) {
            const Coord q =
                coarse->transform().worldToIndexCellCentered(fine->transform().indexToWorld(*c));
            if (!in.isValueOn(q)) ++outside;
            hits.setValueOn(q);
        }
    }
    const int rc = compare_sets(*coarse_set, *hit);
    if (outside)
        std::printf("DIFFERENT: %llu fine voxels outside the coarse grid\n",
                    (unsigned long long)outside);
    if (rc || outside) return 1;
    std::printf("ok: %llu fine voxels in %llu coarse voxels\n",
                (unsigned long long)fine_set->activeVoxelCount(),
                (unsigned long long)coarse_set->activeVoxelCount());
    return 0;
}

int cmd_make(const std::string &path) {
    // A transform with rotation, non-uniform scale and translation.
    openvdb::math::Transform::Ptr xf = openvdb::math::Transform::createLinearTransform(0.25);
    xf->postRotate(0.3, openvdb::math::Z_AXIS);
    xf->postScale(openvdb::Vec3d(1.0, 1.5, 2.0));
    xf->postTranslate(openvdb::Vec3d(1.5, -2.0, 3.25));

    auto density = openvdb::FloatGrid::create(0.0f);
    density->setName("density");
    density->setGridClass(openvdb::GRID_FOG_VOLUME);
    density->setTransform(xf);
    auto color = openvdb::Vec3SGrid::create(openvdb::Vec3s(0.0f));
    color->setName("Cd");
    color->setTransform(xf);
    auto d = density->getAccessor();
    auto c = color->getAccessor();
    const Coord center(-20, 7, -33);
    for (int x = -12; x <= 12; ++x)
        for (int y = -12; y <= 12; ++y)
            for (int z = -12; z <= 12; ++z) {
                const double r = std::sqrt(double(x * x + y * y + z * z));
                if (r > 12) continue;
                const Coord p = center.offsetBy(x, y, z);
                d.setValue(p, float(1.0 - r / 12.0)); // 0 at the rim: threshold drops it
                c.setValue(p, openvdb::Vec3s(float(x + 12) / 24.0f, float(y + 12) / 24.0f,
                                             float(z + 12) / 24.0f));
            }
    auto flags = openvdb::BoolGrid::create(false);
    flags->setName("flags");
    flags->setTransform(xf);
    flags->tree().addTile(1, Coord(-16, -16, -16), true, true); // an active 8^3 tile
    flags->tree().setValueOn(Coord(-100, 3, 5), true);
    auto density2 = openvdb::FloatGrid::create(0.0f);
    density2->setName("density");
    density2->setGridClass(openvdb::GRID_FOG_VOLUME);
    density2->tree().setValueOn(Coord(1, 2, 3), 0.5f);
    density2->tree().setValueOn(Coord(-4, 2, 3), 0.25f);
    auto surface = openvdb::tools::createLevelSetSphere<openvdb::FloatGrid>(
        6.0f, openvdb::Vec3f(-1.0f, 2.0f, 0.5f), 0.5f);
    surface->setName("surface");
    openvdb::GridPtrVec grids{density, color, flags, density2, surface};
    openvdb::io::File(path).write(grids);
    std::printf("wrote %s\n", path.c_str());
    return 0;
}

int cmd_grids(const std::string &path) {
    openvdb::io::File file(path);
    file.open(false);
    for (auto it = file.beginName(); it != file.endName(); ++it) {
        auto g = file.readGrid(it.gridName());
        std::printf("%s %s %llu\n", it.gridName().c_str(), g->valueType().c_str(),
                    (unsigned long long)g->activeVoxelCount());
    }
    return 0;
}

int cmd_make_points(const std::string &path, const std::string &ref_path) {
    auto xf = openvdb::math::Transform::createLinearTransform(0.5);
    std::vector<openvdb::Vec3R> positions;
    std::vector<openvdb::Vec3f> colors;
    std::vector<int32_t> ids;
    for (int i = 0; i < 3000; ++i) {
        // Points on a spiral, about three per voxel of 0.5.
        const double t = i * 0.01;
        positions.emplace_back(std::cos(t * 3) * (2 + t), std::sin(t * 3) * (2 + t), t - 10.0);
        colors.emplace_back(float(i % 7) / 6.0f, float(i % 11) / 10.0f, float(i % 3) / 2.0f);
        ids.push_back(i);
    }
    openvdb::points::PointAttributeVector<openvdb::Vec3R> wrapper(positions);
    auto index = openvdb::tools::createPointIndexGrid<openvdb::tools::PointIndexGrid>(wrapper, *xf);
    auto points =
        openvdb::points::createPointDataGrid<openvdb::points::NullCodec,
                                             openvdb::points::PointDataGrid>(*index, wrapper, *xf);
    points->setName("points");
    openvdb::points::appendAttribute<openvdb::Vec3f>(points->tree(), "Cd");
    openvdb::points::populateAttribute(
        points->tree(), index->tree(), "Cd",
        openvdb::points::PointAttributeVector<openvdb::Vec3f>(colors));
    openvdb::points::appendAttribute<int32_t>(points->tree(), "id");
    openvdb::points::populateAttribute(points->tree(), index->tree(), "id",
                                       openvdb::points::PointAttributeVector<int32_t>(ids));
    // The reference: the mean color of the points in each voxel.
    auto mean = openvdb::Vec3SGrid::create(openvdb::Vec3s(0.0f));
    mean->setName("Cd");
    mean->setTransform(xf);
    std::map<Coord, std::pair<openvdb::Vec3d, int>> sums;
    for (size_t i = 0; i < positions.size(); ++i) {
        auto &e = sums[xf->worldToIndexCellCentered(positions[i])];
        e.first += openvdb::Vec3d(colors[i]);
        e.second += 1;
    }
    auto acc = mean->getAccessor();
    for (const auto &e : sums)
        acc.setValueOn(e.first, openvdb::Vec3s(e.second.first / double(e.second.second)));
    openvdb::io::File(path).write({points});
    openvdb::io::File(ref_path).write({mean});
    std::printf("wrote %s: %zu points in %zu voxels\n", path.c_str(), positions.size(),
                sums.size());
    return 0;
}

int cmd_make_tile(const std::string &path) {
    auto grid = openvdb::BoolGrid::create(false);
    grid->setName("huge");
    grid->tree().addTile(3, Coord(0, 0, 0), true, true); // a root tile: 4096^3 voxels
    grid->tree().setValueOn(Coord(-5, 1, 2), true);
    openvdb::io::File(path).write({grid});
    std::printf("wrote %s: %llu active voxels\n", path.c_str(),
                (unsigned long long)grid->activeVoxelCount());
    return 0;
}

int cmd_count(const Spec &spec, const char *expected) {
    auto g = load(spec);
    const unsigned long long n = (unsigned long long)g->activeVoxelCount();
    if (std::to_string(n) != expected) {
        std::printf("DIFFERENT: %llu active voxels, expected %s\n", n, expected);
        return 1;
    }
    std::printf("ok: %llu active voxels\n", n);
    return 0;
}

} // namespace

int main(int argc, char **argv) {
    openvdb::initialize();
    try {
        const std::string cmd = argc > 1 ? argv[1] : "";
        if (cmd == "voxels" && argc == 5)
            return cmd_voxels(parse_spec(argv[2]), argv[3], parse_spec(argv[4]));
        if (cmd == "values" && (argc == 4 || argc == 5))
            return cmd_values(parse_spec(argv[2]), parse_spec(argv[3]),
                              argc == 5 ? std::atof(argv[4]) : 0.0);
        if (cmd == "lod" && argc == 4) return cmd_lod(parse_spec(argv[2]), parse_spec(argv[3]));
        if (cmd == "make" && argc == 3) return cmd_make(argv[2]);
        if (cmd == "grids" && argc == 3) return cmd_grids(argv[2]);
        if (cmd == "make-points" && argc == 4) return cmd_make_points(argv[2], argv[3]);
        if (cmd == "make-tile" && argc == 3) return cmd_make_tile(argv[2]);
        if (cmd == "count" && argc == 4) return cmd_count(parse_spec(argv[2]), argv[3]);
    } catch (const std::exception &e) {
        std::printf("error: %s\n", e.what());
        return 2;
    }
    std::fprintf(stderr, "usage: see the comment at the top of vdb_check.cpp\n");
    return 2;
}
