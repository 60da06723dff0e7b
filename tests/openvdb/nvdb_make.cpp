/*
 * nvdb_make - NanoVDB files for the converter tests, in the layouts that
 * NanoVDB 32.5-32.9 and fVDB write and Debian's NanoVDB 32.4 cannot:
 *
 *   nvdb_make batch OUT.nvdb REF_PREFIX
 *       an fVDB-style batch: three float level sets (made with NanoVDB's
 *       own GridBuilder) back to back in ONE BLOSC-compressed grid record,
 *       each GridData numbered 0..2 of 3; and REF_PREFIX0.nvdb .. 2.nvdb,
 *       the same grids one per file, which NanoVDB's reader reads
 *   nvdb_make index OUT.nvdb REF.nvdb TYPE [raw]
 *       a 32.6 index grid (TYPE: onindex, onindexmask) of a voxel set with
 *       negative coordinates and several leaves, nodes and root entries,
 *       class IndexGrid, in a ZIP segment (or as a raw grid buffer, the
 *       other 32.6 file form); and REF.nvdb, the same voxels as a float
 *       grid NanoVDB 32.4 reads
 *   nvdb_make unnamed OUT.nvdb
 *       two unnamed grids in one segment: a float grid of unknown class and
 *       a Vec3f grid over the same voxels
 *
 * The index grid is laid out by hand from NanoVDB's own node structs: its
 * root, upper and lower nodes are those of 32.4's ValueIndex grids (64-bit
 * values and statistics, unchanged in 32.6), its leaves 32.6's
 * LeafIndexBase (origin, extent, flags, value mask, u64 offset, u64 packed
 * prefix sums), 96 bytes, plus a second 512-bit mask for the *Mask types.
 * Values follow 32.6's ValueOnIndex: index 0 is the background, active
 * voxels count from 1 in leaf order.
 */
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <algorithm>
#include <cstring>
#include <map>
#include <string>
#include <vector>

#include <blosc.h>
#include <zlib.h>

#include <nanovdb/NanoVDB.h>
#include <nanovdb/util/GridBuilder.h>

namespace {

using nanovdb::Coord;

constexpr uint64_t kMagic = 0x304244566f6e614eULL;     // "NanoVDB0"
constexpr uint64_t kMagicGrid = 0x314244566f6e614eULL; // "NanoVDB1"
constexpr uint32_t kVersion326 = (32u << 21) | (6u << 10);

#pragma pack(push, 1)
struct FileHeader {
    uint64_t magic;
    uint32_t version;
    uint16_t grid_count;
    uint16_t codec;
};
struct FileMeta {
    uint64_t grid_size, file_size, name_key, voxel_count;
    uint32_t grid_type, grid_class;
    double world_bbox[6];
    int32_t index_bbox[6];
    double voxel_size[3];
    uint32_t name_size;
    uint32_t node_count[4];
    uint32_t tile_count[3];
    uint16_t codec;
    uint16_t padding;
    uint32_t version;
};
#pragma pack(pop)
static_assert(sizeof(FileHeader) == 16 && sizeof(FileMeta) == 176, "NanoVDB file layout");

[[noreturn]] void die(const std::string &what) {
    std::fprintf(stderr, "nvdb_make: %s\n", what.c_str());
    std::exit(2);
}

struct Record {
    std::vector<uint8_t> grid; // decoded bytes: one or more grids
    std::string name;
    const nanovdb::GridData *first() const {
        return reinterpret_cast<const nanovdb::GridData *>(grid.data());
    }
};

std::vector<uint8_t> compress(const std::vector<uint8_t> &data, uint16_t codec) {
    std::vector<uint8_t> out;
    auto put64 = [&](uint64_t v) {
        const uint8_t *p = reinterpret_cast<const uint8_t *>(&v);
        out.insert(out.end(), p, p + 8);
    };
    if (codec == 1) {
        uLongf size = compressBound(uLong(data.size()));
        std::vector<uint8_t> tmp(size);
        if (compress2(tmp.data(), &size, data.data(), uLong(data.size()), 6) != Z_OK)
            die("zlib failed");
        put64(size);
        out.insert(out.end(), tmp.begin(), tmp.begin() + long(size));
    } else {
        std::vector<uint8_t> tmp(data.size() + BLOSC_MAX_OVERHEAD);
        const int n = blosc_compress_ctx(9, 1, 4, data.size(), data.data(), tmp.data(), tmp.size(),
                                         "lz4", 1 << 18, 1);
        if (n <= 0) die("blosc failed");
        put64(uint64_t(n));
        out.insert(out.end(), tmp.begin(), tmp.begin() + n);
    }
    return out;
}

/* A segment: header, one FileMeta and name per record, then the records'
 * stored bytes. The meta describes the record's first grid, as NanoVDB's
 * writer and fVDB do. */
void write_segment(const std::string &path, const std::vector<Record> &records, uint16_t codec) {
    FILE *f = std::fopen(path.c_str(), "wb");
    if (!f) die("cannot write " + path);
    FileHeader h{kMagic, records.front().first()->mVersion.id(), uint16_t(records.size()), codec};
    std::fwrite(&h, sizeof h, 1, f);
    std::vector<std::vector<uint8_t>> stored;
    for (const Record &r : records) {
        stored.push_back(codec ? compress(r.grid, codec) : r.grid);
        const nanovdb::GridData *g = r.first();
        const auto *tree = reinterpret_cast<const nanovdb::TreeData<3> *>(
            r.grid.data() + sizeof(nanovdb::GridData));
        FileMeta m;
        std::memset(&m, 0, sizeof m);
        m.grid_size = r.grid.size();
        m.file_size = stored.back().size();
        m.voxel_count = tree->mVoxelCount;
        m.grid_type = uint32_t(g->mGridType);
        m.grid_class = uint32_t(g->mGridClass);
        for (int a = 0; a < 3; ++a) {
            m.world_bbox[a] = g->mWorldBBox[0][a];
            m.world_bbox[3 + a] = g->mWorldBBox[1][a];
            m.voxel_size[a] = g->mVoxelSize[a];
        }
        m.name_size = uint32_t(r.name.size() + 1);
        for (int l = 0; l < 3; ++l) {
            m.node_count[l] = tree->mNodeCount[l];
            m.tile_count[l] = tree->mTileCount[l];
        }
        m.node_count[3] = 1;
        m.codec = codec;
        m.version = g->mVersion.id();
        std::fwrite(&m, sizeof m, 1, f);
        std::fwrite(r.name.c_str(), 1, r.name.size() + 1, f);
    }
    for (const auto &s : stored) std::fwrite(s.data(), 1, s.size(), f);
    if (std::fclose(f) != 0) die("cannot write " + path);
}

template <typename HandleT> std::vector<uint8_t> bytes_of(const HandleT &handle) {
    const uint8_t *p = handle.data();
    return std::vector<uint8_t>(p, p + handle.size());
}

std::vector<uint8_t> level_set(float radius, const Coord &center, const char *name) {
    nanovdb::GridBuilder<float> builder(3.0f, nanovdb::GridClass::LevelSet);
    auto acc = builder.getAccessor();
    const int r = int(radius) + 4;
    for (int x = -r; x <= r; ++x)
        for (int y = -r; y <= r; ++y)
            for (int z = -r; z <= r; ++z) {
                const float d = std::sqrt(float(x * x + y * y + z * z)) - radius;
                if (std::fabs(d) < 3.0f) acc.setValue(center.offsetBy(x, y, z), d);
            }
    return bytes_of(builder.getHandle<>(1.0, nanovdb::Vec3d(0), name));
}

int make_batch(const std::string &out, const std::string &ref_prefix) {
    const float radii[3] = {5.0f, 7.5f, 4.0f};
    const Coord centers[3] = {Coord(0, 0, 0), Coord(-20, 3, 9), Coord(40, -41, 2)};
    Record batch;
    batch.name = "z"; // fVDB names every grid of a batch alike
    for (int i = 0; i < 3; ++i) {
        std::vector<uint8_t> g = level_set(radii[i], centers[i], "z");
        Record single;
        single.grid = g;
        single.name = "z";
        write_segment(ref_prefix + std::to_string(i) + ".nvdb", {single}, 0);
        auto *data = reinterpret_cast<nanovdb::GridData *>(g.data());
        data->mGridIndex = uint32_t(i);
        data->mGridCount = 3;
        batch.grid.insert(batch.grid.end(), g.begin(), g.end());
    }
    write_segment(out, {batch}, 2);
    std::printf("wrote %s: one BLOSC record of %zu bytes holding 3 grids\n", out.c_str(),
                batch.grid.size());
    return 0;
}

/* ---- a 32.6 index grid by hand ---- */

using Root = nanovdb::NanoRoot<nanovdb::ValueIndex>;
using Upper = nanovdb::NanoUpper<nanovdb::ValueIndex>;
using Lower = nanovdb::NanoLower<nanovdb::ValueIndex>;

uint64_t align32(uint64_t n) { return (n + 31) & ~uint64_t(31); }

std::vector<uint8_t> index_grid(const std::vector<Coord> &voxels, uint32_t type, bool with_mask) {
    // Group the voxels by node: leaf origins (8^3), lower (128^3), upper (4096^3).
    std::map<Coord, std::vector<Coord>> leaves;
    for (const Coord &c : voxels) leaves[c & ~7].push_back(c);
    std::map<Coord, std::vector<Coord>> lowers, uppers; // node origin -> child origins
    for (const auto &l : leaves) lowers[l.first & ~127].push_back(l.first);
    for (const auto &w : lowers) uppers[w.first & ~4095].push_back(w.first);
    const uint64_t leaf_size = with_mask ? 160 : 96;
    const uint64_t root_size = align32(sizeof(Root) + uppers.size() * sizeof(Root::DataType::Tile));
    const uint64_t tree_at = sizeof(nanovdb::GridData);
    const uint64_t root_at = tree_at + sizeof(nanovdb::TreeData<3>);
    const uint64_t upper_at = root_at + root_size;
    const uint64_t lower_at = upper_at + uppers.size() * sizeof(Upper);
    const uint64_t leaf_at = lower_at + lowers.size() * sizeof(Lower);
    const uint64_t total = align32(leaf_at + leaves.size() * leaf_size);
    std::vector<uint8_t> buffer(total, 0);
    uint8_t *base = buffer.data();

    // Leaves, in the order of their origins, values numbered from 1.
    std::map<Coord, uint64_t> leaf_index;
    uint64_t next_value = 1, n = 0;
    Coord lo(INT32_MAX), hi(INT32_MIN);
    for (const auto &l : leaves) {
        uint8_t *leaf = base + leaf_at + n * leaf_size;
        leaf_index[l.first] = n++;
        nanovdb::Mask<3> mask;
        Coord leaf_lo(INT32_MAX), leaf_hi(INT32_MIN);
        for (const Coord &c : l.second) {
            mask.setOn(uint32_t((c[0] & 7) << 6 | (c[1] & 7) << 3 | (c[2] & 7)));
            for (int a = 0; a < 3; ++a) {
                leaf_lo[a] = std::min(leaf_lo[a], c[a]);
                leaf_hi[a] = std::max(leaf_hi[a], c[a]);
                lo[a] = std::min(lo[a], c[a]);
                hi[a] = std::max(hi[a], c[a]);
            }
        }
        std::memcpy(leaf, &leaf_lo, 12);
        for (int a = 0; a < 3; ++a) leaf[12 + a] = uint8_t(leaf_hi[a] - leaf_lo[a]);
        leaf[15] = 1u << 1; // has bbox; no stats
        std::memcpy(leaf + 16, &mask, 64);
        uint64_t words[8];
        for (int w = 0; w < 8; ++w) words[w] = mask.getWord<uint64_t>(uint32_t(w));
        uint64_t prefix = 0, sum = 0;
        for (int w = 0; w < 7; ++w) {
            sum += uint64_t(__builtin_popcountll(words[w]));
            prefix |= sum << (9 * w);
        }
        std::memcpy(leaf + 80, &next_value, 8);
        std::memcpy(leaf + 88, &prefix, 8);
        if (with_mask) std::memcpy(leaf + 96, &mask, 64); // the mutable mask: all on where active
        next_value += sum + uint64_t(__builtin_popcountll(words[7]));
    }
    // Lower nodes: child offsets relative to the node.
    std::map<Coord, uint64_t> lower_index;
    n = 0;
    for (const auto &w : lowers) {
        auto *node = reinterpret_cast<Lower::DataType *>(base + lower_at + n * sizeof(Lower));
        lower_index[w.first] = n++;
        node->mBBox = nanovdb::CoordBBox(w.first, w.first.offsetBy(127));
        for (const Coord &child : w.second) {
            const uint32_t i = uint32_t(((child[0] & 127) >> 3) << 8 |
                                        ((child[1] & 127) >> 3) << 4 | ((child[2] & 127) >> 3));
            node->mChildMask.setOn(i);
            node->mTable[i].child = int64_t(leaf_at + leaf_index[child] * leaf_size) -
                                    int64_t(reinterpret_cast<uint8_t *>(node) - base);
        }
    }
    std::map<Coord, uint64_t> upper_index;
    n = 0;
    for (const auto &u : uppers) {
        auto *node = reinterpret_cast<Upper::DataType *>(base + upper_at + n * sizeof(Upper));
        upper_index[u.first] = n++;
        node->mBBox = nanovdb::CoordBBox(u.first, u.first.offsetBy(4095));
        for (const Coord &child : u.second) {
            const uint32_t i = uint32_t(((child[0] & 4095) >> 7) << 10 |
                                        ((child[1] & 4095) >> 7) << 5 | ((child[2] & 4095) >> 7));
            node->mChildMask.setOn(i);
            node->mTable[i].child = int64_t(lower_at + lower_index[child] * sizeof(Lower)) -
                                    int64_t(reinterpret_cast<uint8_t *>(node) - base);
        }
    }
    // The root: one tile per upper node, sorted by key as NanoVDB's
    // builder sorts them.
    auto *root = reinterpret_cast<Root::DataType *>(base + root_at);
    root->mBBox = nanovdb::CoordBBox(lo, hi);
    root->mTableSize = uint32_t(uppers.size());
    std::vector<std::pair<uint64_t, Coord>> keyed;
    for (const auto &u : uppers) keyed.emplace_back(Root::DataType::CoordToKey(u.first), u.first);
    std::sort(keyed.begin(), keyed.end());
    for (uint32_t t = 0; t < keyed.size(); ++t) {
        auto *tile = root->tile(t);
        tile->key = keyed[t].first;
        tile->child =
            int64_t(upper_at + upper_index[keyed[t].second] * sizeof(Upper)) - int64_t(root_at);
        tile->state = 0;
    }
    auto *tree = reinterpret_cast<nanovdb::TreeData<3> *>(base + tree_at);
    tree->mNodeOffset[3] = root_at - tree_at;
    tree->mNodeOffset[2] = upper_at - tree_at;
    tree->mNodeOffset[1] = lower_at - tree_at;
    tree->mNodeOffset[0] = leaf_at - tree_at;
    tree->mNodeCount[2] = uint32_t(uppers.size());
    tree->mNodeCount[1] = uint32_t(lowers.size());
    tree->mNodeCount[0] = uint32_t(leaves.size());
    tree->mVoxelCount = voxels.size();
    // The grid.
    auto *grid = reinterpret_cast<nanovdb::GridData *>(base);
    grid->mMagic = kMagic;
    grid->mChecksum = ~uint64_t(0); // disabled
    grid->mVersion = nanovdb::Version(32, 6, 0);
    grid->mFlags = (1u << 1) | (1u << 5); // has bbox, breadth first (32.6 numbering)
    grid->mGridIndex = 0;
    grid->mGridCount = 1;
    grid->mGridSize = total;
    grid->mMap.set(1.0, nanovdb::Vec3d(0.0), 1.0);
    for (int a = 0; a < 3; ++a) {
        grid->mWorldBBox[0][a] = lo[a];
        grid->mWorldBBox[1][a] = hi[a] + 1.0;
        grid->mVoxelSize[a] = 1.0;
    }
    grid->mGridClass = nanovdb::GridClass(8); // IndexGrid
    grid->mGridType = nanovdb::GridType(type);
    grid->mData1 = next_value; // values indexed, the background included
    grid->mData2 = kMagicGrid; // 32.6 marks grid buffers so
    return buffer;
}

std::vector<Coord> index_voxels() {
    // A shell with negative coordinates over two upper nodes, and a lone
    // voxel far away (a root entry of its own).
    std::vector<Coord> v;
    for (int x = -70; x <= 70; ++x)
        for (int y = -9; y <= 9; ++y)
            for (int z = -9; z <= 9; ++z) {
                const int r2 = (x * x) / 49 + y * y + z * z;
                if (r2 >= 64 && r2 <= 81) v.push_back(Coord(x, y, z));
            }
    v.push_back(Coord(5000, -6000, 123));
    return v;
}

int make_index(const std::string &out, const std::string &ref, const std::string &type, bool raw) {
    const std::vector<Coord> voxels = index_voxels();
    const bool with_mask = type == "onindexmask";
    if (type != "onindex" && !with_mask) die("TYPE is onindex or onindexmask");
    Record r;
    r.grid = index_grid(voxels, with_mask ? 22 : 20, with_mask);
    r.name = "index";
    std::memcpy(reinterpret_cast<nanovdb::GridData *>(r.grid.data())->mGridName, "index", 6);
    if (raw) {
        FILE *f = std::fopen(out.c_str(), "wb");
        if (!f || std::fwrite(r.grid.data(), 1, r.grid.size(), f) != r.grid.size() ||
            std::fclose(f) != 0)
            die("cannot write " + out);
    } else {
        write_segment(out, {r}, 1);
    }
    nanovdb::GridBuilder<float> builder(0.0f);
    auto acc = builder.getAccessor();
    for (const Coord &c : voxels) acc.setValue(c, 1.0f);
    Record reference;
    reference.grid = bytes_of(builder.getHandle<>(1.0, nanovdb::Vec3d(0), "reference"));
    reference.name = "reference";
    write_segment(ref, {reference}, 0);
    std::printf("wrote %s: a %s grid of %zu voxels%s\n", out.c_str(), type.c_str(), voxels.size(),
                raw ? " (raw buffer)" : "");
    return 0;
}

int make_unnamed(const std::string &out) {
    nanovdb::GridBuilder<float> density(0.0f);
    nanovdb::GridBuilder<nanovdb::Vec3f> color(nanovdb::Vec3f(0.0f));
    auto d = density.getAccessor();
    auto c = color.getAccessor();
    for (int x = -6; x <= 6; ++x)
        for (int y = -6; y <= 6; ++y)
            for (int z = -6; z <= 6; ++z) {
                if (x * x + y * y + z * z > 36) continue;
                d.setValue(Coord(x, y, z), 0.5f + 0.01f * float(x));
                c.setValue(Coord(x, y, z),
                           nanovdb::Vec3f(float(x + 6) / 12.0f, float(y + 6) / 12.0f, 0.25f));
            }
    Record a, b;
    a.grid = bytes_of(density.getHandle<>(1.0, nanovdb::Vec3d(0), ""));
    b.grid = bytes_of(color.getHandle<>(1.0, nanovdb::Vec3d(0), ""));
    write_segment(out, {a, b}, 1);
    std::printf("wrote %s: two unnamed grids\n", out.c_str());
    return 0;
}

} // namespace

int main(int argc, char **argv) {
    const std::string cmd = argc > 1 ? argv[1] : "";
    if (cmd == "batch" && argc == 4) return make_batch(argv[2], argv[3]);
    if (cmd == "index" && (argc == 5 || (argc == 6 && std::strcmp(argv[5], "raw") == 0)))
        return make_index(argv[2], argv[3], argv[4], argc == 6);
    if (cmd == "unnamed" && argc == 3) return make_unnamed(argv[2]);
    std::fprintf(stderr, "usage: see the comment at the top of nvdb_make.cpp\n");
    return 2;
}
