/* libFuzzer target for the OpenVDB converter's traversal (surface test,
 * threshold, tile expansion, attribute sampling, placement, the memory
 * limit): the input is not a .vdb file but a program that builds grids
 * through OpenVDB's own API (grid type and class, voxels, active tiles at
 * every level, a transform, an optional color grid), which OpenVDB then
 * writes as a valid file and the converter reads back. Parsing damaged .vdb
 * bytes is OpenVDB's own code, not fuzzed here (see fuzz/README.md).
 *
 * Input: [type] [class] [mode] [flags] then 8-byte records:
 * op, x, y, z (int16 each, little-endian... op byte then three int16 and
 * a value byte). */
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <string>

#include <openvdb/openvdb.h>
#include <openvdb/io/File.h>

#include "fuzz_input_file.h"
#include "svdag_openvdb.h"

namespace {

struct Reader {
    const uint8_t *data;
    size_t size, at = 0;
    bool more() const { return at < size; }
    uint8_t u8() { return at < size ? data[at++] : 0; }
    int16_t i16() {
        const uint16_t lo = u8(), hi = u8();
        return int16_t(uint16_t(lo | hi << 8));
    }
};

template <typename GridT, typename ValueFn>
typename GridT::Ptr build(Reader &r, const openvdb::math::Transform::Ptr &xf, ValueFn value) {
    auto grid = GridT::create();
    grid->setTransform(xf);
    auto acc = grid->getAccessor();
    for (int n = 0; r.more() && n < 4096; ++n) {
        const uint8_t op = r.u8();
        const openvdb::Coord c(r.i16() / 16, r.i16() / 16, r.i16() / 16);
        const uint8_t v = r.u8();
        switch (op % 8) {
        case 0:
        case 1:
        case 2:
        case 3: acc.setValueOn(c, value(v)); break;
        case 4: acc.setValueOff(c, value(v)); break;
        // Tiles replace nodes the accessor may hold: it is cleared after.
        case 5: grid->tree().addTile(1, c, value(v), (v & 1) != 0), acc.clear(); break; // 8^3
        case 6: grid->tree().addTile(2, c, value(v), (v & 1) != 0), acc.clear(); break; // 128^3
        default:
            grid->tree().addTile(3, c, value(v), (v & 3) == 3), acc.clear();
            break; // 4096^3, rarely active
        }
    }
    return grid;
}

} // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
    static const bool initialized = [] {
        openvdb::initialize();
        return true;
    }();
    (void)initialized;
    if (size < 4) return 0;
    Reader r{data, size};
    const uint8_t type = r.u8(), klass = r.u8(), mode = r.u8(), flags = r.u8();
    // A transform: uniform or not, rotated or not (always affine).
    auto xf = openvdb::math::Transform::createLinearTransform(0.1 + (flags & 7) * 0.25);
    if (flags & 8) xf->postRotate(0.3 * (flags >> 4), openvdb::math::Y_AXIS);
    if (flags & 16) xf->postScale(openvdb::Vec3d(1.0, 1.5, 0.5));
    openvdb::GridPtrVec grids;
    openvdb::GridBase::Ptr geometry;
    switch (type % 6) {
    case 0:
        geometry =
            build<openvdb::FloatGrid>(r, xf, [](uint8_t v) { return float(int(v) - 128) / 16.0f; });
        break;
    case 1:
        geometry = build<openvdb::DoubleGrid>(r, xf, [](uint8_t v) { return double(v) / 255.0; });
        break;
    case 2:
        geometry = build<openvdb::Vec3SGrid>(
            r, xf, [](uint8_t v) { return openvdb::Vec3s(v / 255.0f, 0.5f, 1.0f); });
        break;
    case 3:
        geometry = build<openvdb::BoolGrid>(r, xf, [](uint8_t v) { return (v & 1) != 0; });
        break;
    case 4: geometry = build<openvdb::MaskGrid>(r, xf, [](uint8_t) { return true; }); break;
    default:
        geometry = build<openvdb::Int32Grid>(r, xf, [](uint8_t v) { return int32_t(v) - 7; });
        break;
    }
    geometry->setName(type & 8 ? "Cd" : "g");
    geometry->setGridClass(openvdb::GridClass(klass % 4));
    grids.push_back(geometry);
    if (flags & 32) {
        // A color grid over the same voxels, with another transform when
        // flag 64 says so (nearest-voxel lookup).
        auto color = openvdb::Vec3SGrid::create();
        color->setName("Cd");
        color->setTransform(flags & 64 ? openvdb::math::Transform::createLinearTransform(0.3) : xf);
        Reader again{data, size, 4};
        auto c = build<openvdb::Vec3SGrid>(again, color->transformPtr(), [](uint8_t v) {
            return openvdb::Vec3s(v / 255.0f, 1.0f - v / 255.0f, 0.5f);
        });
        c->setName("Cd");
        grids.push_back(c);
    }
    const char *path = fuzz_input_file("vdb", ".vdb", nullptr, 0);
    if (!path) return 0;
    try {
        openvdb::io::File file(path);
        file.write(grids);
        file.close();
    } catch (const std::exception &) { return 0; }
    std::string out = std::string(path) + ".svdag";
    svdag_vdb_to_svdag_options o;
    svdag_vdb_to_svdag_options_init(&o);
    o.max_memory = 256u << 20;
    o.voxels = svdag_vdb_voxel_mode(mode % 4);
    o.threshold = (mode >> 2) / 8.0;
    if (flags & 32 && !(type & 8)) o.color_grid_name = "Cd";
    if (mode & 64) o.attribute = SVDAG_VDB_ATTRIBUTE_NONE;
    if (mode & 128) o.color_format = SVDAG_VDB_COLOR_LINEAR_F32;
    svdag_error error{};
    if (svdag_vdb_to_svdag(path, out.c_str(), &o, nullptr, &error) == SVDAG_OK) {
        // What was written reads back and converts the other way.
        std::string back = out + ".vdb";
        svdag_vdb_from_svdag_options b;
        svdag_vdb_from_svdag_options_init(&b);
        b.max_memory = 256u << 20;
        if (svdag_vdb_from_svdag_file(out.c_str(), back.c_str(), &b, nullptr, &error) != SVDAG_OK &&
            error.result != SVDAG_ERR_LIMIT_EXCEEDED)
            abort();
        std::remove(back.c_str());
    } else if (!error.message[0]) {
        abort();
    }
    std::remove(out.c_str());
    return 0;
}
