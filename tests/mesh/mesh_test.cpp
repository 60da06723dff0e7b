// Tests of the mesh and point-cloud importer (converters/mesh) through its C
// API and the svdag reader. One program, one case per invocation:
//   mesh_test CASE DATA_DIR WORK_DIR
// Cases needing the shared data exit 77 (skipped) when it is absent.
//
// The color references are computed here independently of the importer:
// Assimp and stb_image are called directly, the texture is sampled
// bilinearly at full resolution, and the voxel is found from the file's
// svdag.transform metadata.
#include <assimp/Importer.hpp>
#include <assimp/material.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <stb/stb_image.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include <sys/resource.h>

#include "svdag.h"
#include "svdag_mesh.h"

namespace {

int failures = 0;

#define CHECK(cond, ...)                                                                           \
    do {                                                                                           \
        if (!(cond)) {                                                                             \
            std::fprintf(stderr, "FAIL %s:%d: %s: ", __FILE__, __LINE__, #cond);                   \
            std::fprintf(stderr, __VA_ARGS__);                                                     \
            std::fprintf(stderr, "\n");                                                            \
            failures++;                                                                            \
        }                                                                                          \
    } while (0)

const int kSkip = 77;

bool exists(const std::string &path) {
    FILE *f = std::fopen(path.c_str(), "rb");
    if (f) std::fclose(f);
    return f != nullptr;
}

void write_file(const std::string &path, const std::string &content) {
    FILE *f = std::fopen(path.c_str(), "wb");
    if (!f) {
        std::fprintf(stderr, "cannot write %s\n", path.c_str());
        std::exit(1);
    }
    std::fwrite(content.data(), 1, content.size(), f);
    std::fclose(f);
}

svdag_mesh_scene *load(const std::string &path, const char *texture = nullptr) {
    svdag_mesh_load_options o;
    svdag_mesh_load_options_init(&o);
    o.texture_override = texture;
    svdag_mesh_scene *scene = nullptr;
    svdag_error e{};
    svdag_result r = svdag_mesh_load(path.c_str(), &o, &scene, &e);
    if (r) std::fprintf(stderr, "load %s: %s\n", path.c_str(), e.message);
    return scene;
}

struct Collected {
    std::vector<std::vector<uint64_t>> codes; // per part
    std::vector<std::vector<uint8_t>> attributes;
    uint32_t attribute_size = 0;
    bool ordered = true;
};

int collect(void *user, uint32_t part, const uint32_t *xyz, const uint8_t *attributes,
            size_t count) {
    Collected *c = static_cast<Collected *>(user);
    if (c->codes.size() <= part) {
        c->codes.resize(part + 1);
        c->attributes.resize(part + 1);
    }
    for (size_t i = 0; i < count; i++) {
        uint64_t code = svdag_morton_encode(xyz[i * 3], xyz[i * 3 + 1], xyz[i * 3 + 2]);
        if (!c->codes[part].empty() && code <= c->codes[part].back()) c->ordered = false;
        c->codes[part].push_back(code);
    }
    if (attributes)
        c->attributes[part].insert(c->attributes[part].end(), attributes,
                                   attributes + count * c->attribute_size);
    return 0;
}

// ---------------------------------------------------------------- watertight

// Signed volume of a closed triangle mesh (divergence theorem), world units.
double mesh_volume(const std::string &path) {
    Assimp::Importer importer;
    const aiScene *s =
        importer.ReadFile(path, aiProcess_Triangulate | aiProcess_PreTransformVertices);
    double v = 0;
    for (unsigned m = 0; s && m < s->mNumMeshes; m++) {
        const aiMesh *mesh = s->mMeshes[m];
        for (unsigned f = 0; f < mesh->mNumFaces; f++) {
            if (mesh->mFaces[f].mNumIndices != 3) continue;
            const aiVector3D &a = mesh->mVertices[mesh->mFaces[f].mIndices[0]];
            const aiVector3D &b = mesh->mVertices[mesh->mFaces[f].mIndices[1]];
            const aiVector3D &c = mesh->mVertices[mesh->mFaces[f].mIndices[2]];
            v += double(a * (b ^ c)) / 6.0;
        }
    }
    return std::fabs(v);
}

// Voxelizes at 2^depth, floods the outside (6-connected) on a dense grid
// padded by one voxel, and checks that the flood does not get in: the
// voxels neither shell nor outside must hold the mesh's volume, to within
// the shell.
void check_watertight(const std::string &path, uint32_t depth) {
    svdag_mesh_scene *scene = load(path);
    CHECK(scene, "%s loads", path.c_str());
    if (!scene) return;
    svdag_mesh_voxelize_options o;
    svdag_mesh_voxelize_options_init(&o);
    o.depth = depth;
    o.geometry_only = 1;
    Collected c;
    svdag_mesh_stats stats{};
    svdag_error e{};
    CHECK(svdag_mesh_voxelize(scene, &o, collect, &c, &stats, &e) == SVDAG_OK, "%s", e.message);
    CHECK(c.ordered, "voxels of %s arrive in strictly increasing Morton order", path.c_str());
    int n = 1 << depth, p = n + 2;
    std::vector<uint8_t> grid(size_t(p) * p * p, 0); // 1 shell, 2 outside
    auto at = [&](int x, int y, int z) -> uint8_t & { return grid[(size_t(z) * p + y) * p + x]; };
    size_t shell = 0;
    for (uint64_t code : c.codes[0]) {
        uint32_t x, y, z;
        svdag_morton_decode(code, &x, &y, &z);
        at(int(x) + 1, int(y) + 1, int(z) + 1) = 1;
        shell++;
    }
    std::vector<int> stack = {0};
    at(0, 0, 0) = 2;
    size_t outside = 0;
    while (!stack.empty()) {
        int i = stack.back();
        stack.pop_back();
        outside++;
        int x = i % p, y = (i / p) % p, z = i / (p * p);
        const int d[6][3] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
        for (const auto &s : d) {
            int a = x + s[0], b = y + s[1], cc = z + s[2];
            if (a < 0 || b < 0 || cc < 0 || a >= p || b >= p || cc >= p) continue;
            if (at(a, b, cc)) continue;
            at(a, b, cc) = 2;
            stack.push_back((cc * p + b) * p + a);
        }
    }
    size_t inside = size_t(p) * p * p - outside - shell;
    double volume = mesh_volume(path) / (stats.voxel_size * stats.voxel_size * stats.voxel_size);
    std::printf("%s at %d^3: %zu shell voxels, %zu inside, mesh volume %.0f voxels\n", path.c_str(),
                n, shell, inside, volume);
    CHECK(double(inside) <= volume,
          "interior %zu within the mesh volume %.0f (no outside leaks in)", inside, volume);
    CHECK(double(inside) + double(shell) >= volume, "interior + shell %zu cover the volume %.0f",
          inside + shell, volume);
    CHECK(double(inside) > 0.5 * volume, "interior %zu is most of the volume %.0f (shell closed)",
          inside, volume);
    svdag_mesh_scene_destroy(scene);
}

// A closed sphere of thin, arbitrarily oriented triangles (a rotated UV
// sphere with many slivers near the poles), written as OBJ.
std::string write_sphere(const std::string &dir) {
    const int rings = 37, segments = 53;
    const double tilt = 0.4312, turn = 1.1237;
    std::string obj = "# test sphere\n";
    auto vertex = [&](double x, double y, double z) {
        double y1 = y * std::cos(tilt) - z * std::sin(tilt),
               z1 = y * std::sin(tilt) + z * std::cos(tilt);
        double x2 = x * std::cos(turn) + z1 * std::sin(turn),
               z2 = -x * std::sin(turn) + z1 * std::cos(turn);
        char line[128];
        std::snprintf(line, sizeof line, "v %.9f %.9f %.9f\n", x2 + 0.1234, y1 - 0.05, z2 + 0.3);
        obj += line;
    };
    vertex(0, 1, 0);
    for (int r = 1; r < rings; r++) {
        double th = M_PI * r / rings;
        for (int s = 0; s < segments; s++) {
            double ph = 2 * M_PI * s / segments;
            vertex(std::sin(th) * std::cos(ph), std::cos(th), std::sin(th) * std::sin(ph));
        }
    }
    vertex(0, -1, 0);
    int bottom = 2 + (rings - 1) * segments;
    auto ring_vertex = [&](int r, int s) { return 2 + (r - 1) * segments + (s % segments); };
    char line[128];
    for (int s = 0; s < segments; s++) {
        std::snprintf(line, sizeof line, "f 1 %d %d\n", ring_vertex(1, s + 1), ring_vertex(1, s));
        obj += line;
        std::snprintf(line, sizeof line, "f %d %d %d\n", bottom, ring_vertex(rings - 1, s),
                      ring_vertex(rings - 1, s + 1));
        obj += line;
    }
    for (int r = 1; r + 1 < rings; r++)
        for (int s = 0; s < segments; s++) {
            std::snprintf(line, sizeof line, "f %d %d %d\nf %d %d %d\n", ring_vertex(r, s),
                          ring_vertex(r, s + 1), ring_vertex(r + 1, s + 1), ring_vertex(r, s),
                          ring_vertex(r + 1, s + 1), ring_vertex(r + 1, s));
            obj += line;
        }
    std::string path = dir + "/sphere.obj";
    write_file(path, obj);
    return path;
}

int case_watertight(const std::string &data, const std::string &work) {
    check_watertight(write_sphere(work), 7);
    check_watertight(write_sphere(work), 8);
    std::string spot = data + "/mesh_textured/spot/spot_triangulated.obj";
    std::string armadillo = data + "/mesh_plain/armadillo.obj";
    if (!exists(spot) || !exists(armadillo)) {
        std::printf("shared meshes absent: only the synthetic sphere checked\n");
        return failures ? 1 : 0;
    }
    check_watertight(spot, 8);
    check_watertight(armadillo, 8);
    return failures ? 1 : 0;
}

// ---------------------------------------------------------------- colors

struct RefTexture {
    int w = 0, h = 0;
    std::vector<uint8_t> rgba;
    bool load(const std::string &path) {
        int n;
        unsigned char *p = stbi_load(path.c_str(), &w, &h, &n, 4);
        if (!p) return false;
        rgba.assign(p, p + size_t(w) * h * 4);
        stbi_image_free(p);
        return true;
    }
    bool load_memory(const void *data, int size) {
        int n;
        unsigned char *p =
            stbi_load_from_memory(static_cast<const unsigned char *>(data), size, &w, &h, &n, 4);
        if (!p) return false;
        rgba.assign(p, p + size_t(w) * h * 4);
        stbi_image_free(p);
        return true;
    }
    // Bilinear, repeat, in sRGB values (the test's own, simpler filter).
    void sample(double u, double v, double out[3]) const {
        double x = (u - std::floor(u)) * w - 0.5, y = (v - std::floor(v)) * h - 0.5;
        int x0 = int(std::floor(x)), y0 = int(std::floor(y));
        double ax = x - x0, ay = y - y0;
        for (int c = 0; c < 3; c++) out[c] = 0;
        for (int j = 0; j < 2; j++)
            for (int i = 0; i < 2; i++) {
                int xi = ((x0 + i) % w + w) % w, yi = ((y0 + j) % h + h) % h;
                double wgt = (i ? ax : 1 - ax) * (j ? ay : 1 - ay);
                for (int c = 0; c < 3; c++) out[c] += wgt * rgba[(size_t(yi) * w + xi) * 4 + c];
            }
    }
};

struct OpenFile {
    std::vector<uint8_t> bytes;
    svdag_reader *reader = nullptr;
    double vs = 0, t[3] = {0, 0, 0};
    ~OpenFile() { svdag_reader_close(reader); }
    bool open(const std::vector<uint8_t> &b) {
        bytes = b;
        svdag_error e{};
        if (svdag_reader_open_memory(bytes.data(), bytes.size(), nullptr, &reader, &e)) {
            std::fprintf(stderr, "open: %s\n", e.message);
            return false;
        }
        const char *value;
        size_t length;
        if (svdag_reader_metadata_get(reader, "svdag.transform", &value, &length)) return false;
        std::string m(value, length);
        double n[16];
        if (std::sscanf(m.c_str(),
                        "%lf %lf %lf %lf %lf %lf %lf %lf %lf %lf %lf %lf %lf %lf %lf %lf", &n[0],
                        &n[1], &n[2], &n[3], &n[4], &n[5], &n[6], &n[7], &n[8], &n[9], &n[10],
                        &n[11], &n[12], &n[13], &n[14], &n[15]) != 16)
            return false;
        vs = n[0];
        t[0] = n[12], t[1] = n[13], t[2] = n[14];
        return true;
    }
    // sRGB color of the voxel containing world point p in part, false if empty.
    bool color_at(uint32_t part, const double p[3], uint8_t out[3]) const {
        uint32_t c[3];
        for (int k = 0; k < 3; k++) {
            double i = std::floor((p[k] - t[k]) / vs + 0.5);
            if (i < 0) return false;
            c[k] = uint32_t(i);
        }
        uint64_t index;
        if (svdag_reader_attribute_index(reader, part, c[0], c[1], c[2], &index)) return false;
        return svdag_reader_attribute(reader, 0, index, out, 3) == SVDAG_OK;
    }
};

std::vector<uint8_t> build_to_memory(svdag_mesh_scene *scene, const svdag_mesh_voxelize_options &o,
                                     uint32_t builder_threads) {
    svdag_builder_options bo{};
    bo.struct_size = sizeof bo;
    bo.thread_count = builder_threads;
    svdag_builder *b = nullptr;
    svdag_error e{};
    std::vector<uint8_t> out;
    if (svdag_mesh_build(scene, &o, &bo, "test", &b, nullptr, &e)) {
        std::fprintf(stderr, "build: %s\n", e.message);
        return out;
    }
    void *data = nullptr;
    size_t size = 0;
    if (svdag_builder_write_memory(b, nullptr, &data, &size, nullptr) == SVDAG_OK) {
        out.assign(static_cast<uint8_t *>(data), static_cast<uint8_t *>(data) + size);
        svdag_buffer_free(nullptr, data, size);
    }
    svdag_builder_destroy(b);
    return out;
}

// PSNR of voxel colors against texture lookups at random surface points of
// textured triangles (area-weighted). flip_v: the reference deliberately
// wrong (to show the test can fail).
double color_psnr(const std::string &path, const char *texture_override, uint32_t depth,
                  bool flip_v, svdag_mesh_color_query query, size_t *out_samples) {
    svdag_mesh_scene *scene = load(path, texture_override);
    if (!scene) return 0;
    svdag_mesh_voxelize_options o;
    svdag_mesh_voxelize_options_init(&o);
    o.depth = depth;
    o.color_query = query;
    OpenFile file;
    bool opened = file.open(build_to_memory(scene, o, 2));
    svdag_mesh_scene_destroy(scene);
    if (!opened) return 0;

    Assimp::Importer importer;
    const aiScene *s =
        importer.ReadFile(path, aiProcess_Triangulate | aiProcess_PreTransformVertices);
    if (!s) return 0;
    std::string dir = path.substr(0, path.find_last_of('/') + 1);
    std::vector<RefTexture> textures(s->mNumMaterials);
    std::vector<bool> has(s->mNumMaterials, false);
    std::vector<aiColor4D> factor(s->mNumMaterials, aiColor4D(1, 1, 1, 1));
    bool gltf = path.find(".gl") != std::string::npos;
    for (unsigned m = 0; m < s->mNumMaterials; m++) {
        aiString tex;
        const aiMaterial *mat = s->mMaterials[m];
        if (gltf) mat->Get(AI_MATKEY_BASE_COLOR, factor[m]);
        if (mat->GetTexture(aiTextureType_DIFFUSE, 0, &tex) == AI_SUCCESS) {
            const aiTexture *emb = s->GetEmbeddedTexture(tex.C_Str());
            if (emb && emb->mHeight == 0)
                has[m] = textures[m].load_memory(emb->pcData, int(emb->mWidth));
            else
                has[m] = textures[m].load(dir + tex.C_Str());
        } else if (texture_override) {
            has[m] = textures[m].load(texture_override);
        }
    }
    // Triangles with their areas.
    struct Tri {
        const aiMesh *mesh;
        unsigned face;
        double area;
    };
    std::vector<Tri> tris;
    double total = 0;
    for (unsigned m = 0; m < s->mNumMeshes; m++) {
        const aiMesh *mesh = s->mMeshes[m];
        if (!has[mesh->mMaterialIndex] || !mesh->HasTextureCoords(0)) continue;
        for (unsigned f = 0; f < mesh->mNumFaces; f++) {
            if (mesh->mFaces[f].mNumIndices != 3) continue;
            const unsigned *ix = mesh->mFaces[f].mIndices;
            aiVector3D e1 = mesh->mVertices[ix[1]] - mesh->mVertices[ix[0]];
            aiVector3D e2 = mesh->mVertices[ix[2]] - mesh->mVertices[ix[0]];
            double a = (e1 ^ e2).Length() * 0.5;
            if (a <= 0) continue;
            tris.push_back({mesh, f, a});
            total += a;
        }
    }
    std::vector<double> cumulative;
    double acc = 0;
    for (const Tri &t : tris) cumulative.push_back(acc += t.area);
    std::mt19937_64 rng(12345);
    std::uniform_real_distribution<double> uni(0, 1);
    double sq = 0;
    size_t n = 0;
    for (int i = 0; i < 20000 && total > 0; i++) {
        size_t k = size_t(std::lower_bound(cumulative.begin(), cumulative.end(), uni(rng) * total) -
                          cumulative.begin());
        if (k >= tris.size()) continue;
        const Tri &t = tris[k];
        const unsigned *ix = t.mesh->mFaces[t.face].mIndices;
        double r1 = uni(rng), r2 = uni(rng);
        if (r1 + r2 > 1) r1 = 1 - r1, r2 = 1 - r2;
        double b0 = 1 - r1 - r2;
        double p[3], uv[2];
        for (int c = 0; c < 3; c++)
            p[c] = b0 * t.mesh->mVertices[ix[0]][c] + r1 * t.mesh->mVertices[ix[1]][c] +
                   r2 * t.mesh->mVertices[ix[2]][c];
        for (int c = 0; c < 2; c++)
            uv[c] = b0 * t.mesh->mTextureCoords[0][ix[0]][c] +
                    r1 * t.mesh->mTextureCoords[0][ix[1]][c] +
                    r2 * t.mesh->mTextureCoords[0][ix[2]][c];
        double ref[3];
        textures[t.mesh->mMaterialIndex].sample(uv[0], flip_v ? uv[1] : 1 - uv[1], ref);
        const aiColor4D &f = factor[t.mesh->mMaterialIndex];
        double fl[3] = {f.r, f.g, f.b};
        for (int c = 0; c < 3; c++) {
            // factor is linear: apply it in linear light.
            double lin = std::pow(ref[c] / 255.0, 2.2) * fl[c];
            ref[c] = 255.0 * std::pow(lin, 1 / 2.2);
        }
        uint8_t got[3];
        if (!file.color_at(0, p, got)) continue; // a point on the very edge of a voxel
        for (int c = 0; c < 3; c++) sq += (got[c] - ref[c]) * (got[c] - ref[c]);
        n++;
    }
    *out_samples = n;
    if (n == 0) return 0;
    double mse = sq / double(3 * n);
    return 10 * std::log10(255.0 * 255.0 / std::max(mse, 1e-9));
}

int case_colors(const std::string &data, const std::string &) {
    struct Model {
        std::string path;
        const char *texture;
        double threshold;
    };
    std::string spot_tex = data + "/mesh_textured/spot/spot_texture.png";
    std::vector<Model> models = {
        {data + "/mesh_textured/spot/spot_triangulated.obj", nullptr, 32},
        {data + "/mesh_textured/Fox/Fox.glb", nullptr, 27},
        {data + "/mesh_textured/FlightHelmet/FlightHelmet.gltf", nullptr, 24},
    };
    models[0].texture = spot_tex.c_str();
    for (const Model &m : models)
        if (!exists(m.path)) return kSkip;
    for (const Model &m : models) {
        size_t n = 0;
        double psnr = color_psnr(m.path, m.texture, 9, false, SVDAG_MESH_COLOR_QUERY_OVERLAP, &n);
        std::printf("%s at 512^3: PSNR %.2f dB over %zu surface points\n", m.path.c_str(), psnr, n);
        CHECK(n > 10000, "enough surface points hit voxels (%zu)", n);
        CHECK(psnr >= m.threshold, "PSNR %.2f >= %.1f", psnr, m.threshold);
    }
    // The check can fail: a reference with the texture upside down.
    size_t n = 0;
    double wrong =
        color_psnr(models[0].path, models[0].texture, 9, true, SVDAG_MESH_COLOR_QUERY_OVERLAP, &n);
    std::printf("spot with a flipped reference: PSNR %.2f dB\n", wrong);
    CHECK(wrong < models[0].threshold - 5, "a wrong reference scores low (%.2f)", wrong);
    // Embree's point query gives the same colors.
    double embree =
        color_psnr(models[1].path, nullptr, 8, false, SVDAG_MESH_COLOR_QUERY_EMBREE, &n);
    std::printf("Fox at 256^3 through Embree point queries: PSNR %.2f dB\n", embree);
    CHECK(embree >= models[1].threshold - 1, "Embree colors PSNR %.2f", embree);
    return failures ? 1 : 0;
}

// ---------------------------------------------------------------- parts

// Two squares in the plane z = 0 sharing the edge x = 0.51 (inside a voxel column; red left, green
// right), as two objects with their own materials.
std::string write_two_squares(const std::string &dir) {
    write_file(dir + "/two.mtl", "newmtl red\nKd 1 0 0\nnewmtl green\nKd 0 1 0\n");
    write_file(dir + "/two.obj", "mtllib two.mtl\n"
                                 "v 0.0 0.0 0.0\nv 0.51 0.0 0.0\nv 0.51 1.0 0.0\nv 0.0 1.0 0.0\n"
                                 "v 1.0 0.0 0.0\nv 1.0 1.0 0.0\nv 0.0 0.0 0.013\n"
                                 "o left\nusemtl red\nf 1 2 3\nf 1 3 4\n"
                                 "o right\nusemtl green\nf 2 5 6\nf 2 6 3\n");
    return dir + "/two.obj";
}

int case_parts(const std::string &, const std::string &work) {
    std::string path = write_two_squares(work);
    svdag_mesh_scene *scene = load(path);
    CHECK(scene, "two squares load");
    if (!scene) return 1;
    for (svdag_mesh_parts mode : {SVDAG_MESH_PARTS_PER_MESH, SVDAG_MESH_PARTS_PER_MATERIAL}) {
        svdag_mesh_voxelize_options o;
        svdag_mesh_voxelize_options_init(&o);
        o.depth = 6;
        o.parts = mode;
        OpenFile file;
        CHECK(file.open(build_to_memory(scene, o, 1)), "parts file opens");
        svdag_info info{};
        info.struct_size = sizeof info;
        svdag_reader_info(file.reader, &info);
        CHECK(info.part_count == 2, "two parts (%u)", info.part_count);
        size_t shared = 0, checked = 0;
        for (uint32_t part = 0; part < 2; part++) {
            svdag_part_info pi{};
            pi.struct_size = sizeof pi;
            svdag_reader_part(file.reader, part, &pi);
            for (uint64_t i = 0; i < pi.attribute_count; i++) {
                uint8_t c[3];
                svdag_reader_attribute(file.reader, 0, pi.attribute_base + i, c, 3);
                bool red = c[0] == 255 && c[1] == 0 && c[2] == 0,
                     green = c[0] == 0 && c[1] == 255 && c[2] == 0;
                CHECK(part == 0 ? red : green, "part %u voxel %llu has its own color, got %u %u %u",
                      part, (unsigned long long)i, c[0], c[1], c[2]);
                checked++;
            }
        }
        // The voxels along the shared edge exist in both parts.
        for (uint32_t y = 0; y < 64; y++) {
            double p[3] = {0.51, (y + 0.5) / 64.0, 0.0};
            uint8_t a[3], b[3];
            if (file.color_at(0, p, a) && file.color_at(1, p, b)) shared++;
        }
        std::printf("mode %d: %zu voxel colors checked, %zu edge voxels in both parts\n", int(mode),
                    checked, shared);
        CHECK(shared >= 60, "the shared edge is in both parts (%zu)", shared);
    }
    // Without parts the same voxels mix the two colors: the check above
    // would see it.
    svdag_mesh_voxelize_options o;
    svdag_mesh_voxelize_options_init(&o);
    o.depth = 6;
    OpenFile file;
    CHECK(file.open(build_to_memory(scene, o, 1)), "single-part file opens");
    size_t mixed = 0;
    for (uint32_t y = 0; y < 64; y++) {
        double p[3] = {0.51, (y + 0.5) / 64.0, 0.0};
        uint8_t c[3];
        if (file.color_at(0, p, c) && c[0] > 0 && c[1] > 0) mixed++;
    }
    std::printf("without parts: %zu edge voxels mix red and green\n", mixed);
    CHECK(mixed > 0, "one DAG for both mixes colors at the edge");
    // Part depths: the right square at half the resolution.
    uint32_t depths[2] = {6, 5};
    o.parts = SVDAG_MESH_PARTS_PER_MESH;
    o.part_depths = depths;
    o.part_depth_count = 2;
    OpenFile half;
    CHECK(half.open(build_to_memory(scene, o, 1)), "mixed-depth parts open");
    svdag_part_info p1{};
    p1.struct_size = sizeof p1;
    svdag_reader_part(half.reader, 1, &p1);
    CHECK(p1.depth == 5 && p1.root_level == 1, "part 1 depth %u root level %u", p1.depth,
          p1.root_level);
    CHECK(svdag_reader_validate(half.reader, nullptr) == SVDAG_OK, "mixed-depth file validates");
    svdag_mesh_scene_destroy(scene);
    return failures ? 1 : 0;
}

// ---------------------------------------------------------------- determinism

int case_determinism(const std::string &data, const std::string &work) {
    std::string path = data + "/mesh_textured/FlightHelmet/FlightHelmet.gltf";
    if (!exists(path)) path = write_sphere(work);
    svdag_mesh_scene *scene = load(path);
    CHECK(scene, "loads");
    if (!scene) return 1;
    std::vector<uint8_t> first;
    for (uint32_t threads : {1u, 2u, 2u, 3u}) {
        svdag_mesh_voxelize_options o;
        svdag_mesh_voxelize_options_init(&o);
        o.depth = 8;
        o.parts = SVDAG_MESH_PARTS_PER_MESH;
        o.thread_count = threads;
        o.normals = 1;
        std::vector<uint8_t> bytes = build_to_memory(scene, o, threads);
        CHECK(!bytes.empty(), "builds with %u threads", threads);
        if (first.empty())
            first = bytes;
        else
            CHECK(bytes == first, "same bytes with %u threads (%zu vs %zu bytes)", threads,
                  bytes.size(), first.size());
    }
    std::printf("%s: %zu bytes, identical for 1, 2, 2 and 3 threads\n", path.c_str(), first.size());
    svdag_mesh_scene_destroy(scene);
    return failures ? 1 : 0;
}

// ---------------------------------------------------------------- bad inputs

svdag_result try_load(const std::string &path, svdag_mesh_scene **scene, std::string *message) {
    svdag_error e{};
    svdag_result r = svdag_mesh_load(path.c_str(), nullptr, scene, &e);
    *message = r ? e.message : "";
    return r;
}

int case_bad_inputs(const std::string &, const std::string &work) {
    svdag_mesh_scene *scene = nullptr;
    std::string msg;
    svdag_result r = try_load(work + "/does-not-exist.gltf", &scene, &msg);
    CHECK(r == SVDAG_ERR_IO && !scene, "missing file: I/O error (%d: %s)", int(r), msg.c_str());

    write_file(work + "/corrupt.gltf",
               "{\"asset\": {\"version\": \"2.0\"}, \"meshes\": [ {\"primitives\": [");
    r = try_load(work + "/corrupt.gltf", &scene, &msg);
    CHECK(r == SVDAG_ERR_MALFORMED && !scene, "corrupt glTF: malformed (%d: %s)", int(r),
          msg.c_str());

    write_file(
        work + "/nobin.gltf",
        "{\"asset\":{\"version\":\"2.0\"},\"buffers\":[{\"uri\":\"missing.bin\",\"byteLength\":36}]"
        ","
        "\"bufferViews\":[{\"buffer\":0,\"byteLength\":36}],\"accessors\":[{\"bufferView\":0,"
        "\"componentType\":5126,\"count\":3,\"type\":\"VEC3\",\"min\":[0,0,0],\"max\":[1,1,0]}],"
        "\"meshes\":[{\"primitives\":[{\"attributes\":{\"POSITION\":0}}]}],\"nodes\":[{\"mesh\":0}]"
        ","
        "\"scenes\":[{\"nodes\":[0]}],\"scene\":0}");
    r = try_load(work + "/nobin.gltf", &scene, &msg);
    CHECK(r != SVDAG_OK && !scene, "glTF with a missing buffer fails (%d: %s)", int(r),
          msg.c_str());

    // A texture that does not decode: a warning, the material color used.
    write_file(work + "/badtex.png", "\x89PNG\r\n\x1a\n this is not a PNG at all");
    write_file(work + "/badtex.mtl", "newmtl m\nKd 0 0 1\nmap_Kd sub\\..\\badtex.png\n");
    write_file(work + "/badtex.obj",
               "mtllib badtex.mtl\nusemtl m\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\n"
               "f 1/1 2/2 3/3\nf 1/1 1/1 2/2\n");
    r = try_load(work + "/badtex.obj", &scene, &msg);
    CHECK(r == SVDAG_OK && scene, "bad texture still loads (%s)", msg.c_str());
    if (scene) {
        svdag_mesh_scene_info info;
        svdag_mesh_scene_get_info(scene, &info);
        CHECK(info.missing_texture_count == 1 && info.texture_count == 0,
              "one texture failed (%u, %u)", info.missing_texture_count, info.texture_count);
        CHECK(info.degenerate_count == 1 && info.triangle_count == 1,
              "one degenerate triangle skipped (%llu)", (unsigned long long)info.degenerate_count);
        bool warned = false;
        for (uint32_t i = 0; i < svdag_mesh_warning_count(scene); i++) {
            std::printf("warning: %s\n", svdag_mesh_warning(scene, i));
            warned = warned || std::strstr(svdag_mesh_warning(scene, i), "badtex.png");
        }
        CHECK(warned, "the warning names the texture");
        svdag_mesh_voxelize_options o;
        svdag_mesh_voxelize_options_init(&o);
        o.depth = 4;
        Collected c;
        c.attribute_size = 3;
        CHECK(svdag_mesh_voxelize(scene, &o, collect, &c, nullptr, nullptr) == SVDAG_OK,
              "voxelizes");
        bool blue = !c.attributes.empty() && !c.attributes[0].empty();
        for (size_t i = 0; blue && i < c.attributes[0].size(); i += 3)
            blue = c.attributes[0][i] == 0 && c.attributes[0][i + 1] == 0 &&
                   c.attributes[0][i + 2] == 255;
        CHECK(blue, "the material color (blue) is used");
        svdag_mesh_scene_destroy(scene);
        scene = nullptr;
    }
    // A Windows-style relative texture path that does resolve.
    unsigned char png[] = {0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a, 0x00, 0x00, 0x00, 0x0d,
                           0x49, 0x48, 0x44, 0x52, 0x00, 0x00, 0x00, 0x01, 0x00, 0x00, 0x00, 0x01,
                           0x08, 0x02, 0x00, 0x00, 0x00, 0x90, 0x77, 0x53, 0xde, 0x00, 0x00, 0x00,
                           0x0c, 0x49, 0x44, 0x41, 0x54, 0x08, 0xd7, 0x63, 0xf8, 0xcf, 0xc0, 0x00,
                           0x00, 0x03, 0x01, 0x01, 0x00, 0x18, 0xdd, 0x8d, 0xb0, 0x00, 0x00, 0x00,
                           0x00, 0x49, 0x45, 0x4e, 0x44, 0xae, 0x42, 0x60, 0x82};
    std::string sub = work + "/tex";
    std::string cmd = "mkdir -p '" + sub + "'";
    CHECK(std::system(cmd.c_str()) == 0, "mkdir");
    write_file(sub + "/red.png", std::string(reinterpret_cast<const char *>(png), sizeof png));
    write_file(work + "/wintex.mtl", "newmtl m\nKd 0 0 1\nmap_Kd tex\\red.png\n");
    write_file(work + "/wintex.obj",
               "mtllib wintex.mtl\nusemtl m\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\n"
               "f 1/1 2/2 3/3\n");
    r = try_load(work + "/wintex.obj", &scene, &msg);
    CHECK(r == SVDAG_OK && scene, "Windows texture path loads (%s)", msg.c_str());
    if (scene) {
        svdag_mesh_scene_info info;
        svdag_mesh_scene_get_info(scene, &info);
        CHECK(info.texture_count == 1 && info.missing_texture_count == 0,
              "tex\\red.png resolved (%u textures)", info.texture_count);
        svdag_mesh_scene_destroy(scene);
        scene = nullptr;
    }

    write_file(work + "/empty.obj", "# nothing\nv 0 0 0\n");
    r = try_load(work + "/empty.obj", &scene, &msg);
    CHECK(r != SVDAG_OK && !scene, "empty scene fails (%d: %s)", int(r), msg.c_str());

    write_file(work + "/bad.ply",
               "ply\nformat binary_little_endian 1.0\nelement vertex 1000\nproperty float x\n"
               "property float y\nproperty float z\nend_header\n\x01\x02");
    r = try_load(work + "/bad.ply", &scene, &msg);
    CHECK(r == SVDAG_ERR_TRUNCATED && !scene, "truncated PLY: truncated (%d: %s)", int(r),
          msg.c_str());
    write_file(work + "/badhdr.ply",
               "ply\nformat binary_little_endian 1.0\nelement vertex 18446744073709551615\n"
               "property float x\nproperty float y\nproperty float z\nend_header\n");
    r = try_load(work + "/badhdr.ply", &scene, &msg);
    CHECK(r == SVDAG_ERR_LIMIT_EXCEEDED && !scene, "huge PLY count: limit (%d: %s)", int(r),
          msg.c_str());
    // Mutated binary point clouds (with normals, so the resynchronizing
    // path runs too) must load or fail cleanly, never crash (ASan run).
    {
        std::string header =
            "ply\nformat binary_little_endian 1.0\nelement vertex 40\nproperty float x\n"
            "property float y\nproperty float z\nproperty float nx\nproperty float ny\n"
            "property float nz\nproperty uchar red\nproperty uchar green\nproperty uchar blue\n"
            "end_header\n";
        std::string body;
        for (int i = 0; i < 40; i++) {
            float v[6] = {float(i), float(i % 7), 0.5f, 0.0f, 0.6f, 0.8f};
            body.append(reinterpret_cast<const char *>(v), sizeof v);
            body += char(i * 5);
            body += '\n';
            body += char(200);
        }
        std::mt19937 rng(7);
        size_t loaded = 0;
        for (int round = 0; round < 300; round++) {
            std::string b = header + body;
            int edits = 1 + int(rng() % 4);
            for (int e = 0; e < edits; e++) {
                size_t at = rng() % b.size();
                switch (rng() % 3) {
                case 0: b[at] = char(rng()); break;
                case 1: b.erase(at, 1 + rng() % 3); break;
                default: b.resize(at); break;
                }
            }
            write_file(work + "/mutated.ply", b);
            r = try_load(work + "/mutated.ply", &scene, &msg);
            if (r == SVDAG_OK) {
                loaded++;
                svdag_mesh_voxelize_options o;
                svdag_mesh_voxelize_options_init(&o);
                o.depth = 5;
                Collected c;
                c.attribute_size = 3;
                CHECK(svdag_mesh_voxelize(scene, &o, collect, &c, nullptr, nullptr) == SVDAG_OK,
                      "mutated cloud voxelizes");
                svdag_mesh_scene_destroy(scene);
                scene = nullptr;
            }
        }
        std::printf("mutated PLY: %zu of 300 loaded, the rest refused cleanly\n", loaded);
    }
    write_file(work + "/noxyz.ply",
               "ply\nformat ascii 1.0\nelement vertex 1\nproperty float a\nend_header\n1\n");
    r = try_load(work + "/noxyz.ply", &scene, &msg);
    CHECK(r == SVDAG_ERR_MALFORMED && !scene, "PLY without x y z: malformed (%d: %s)", int(r),
          msg.c_str());
    return failures ? 1 : 0;
}

// ---------------------------------------------------------------- point clouds

int case_points(const std::string &data, const std::string &work) {
    // Two points in one voxel (red and blue) average in linear light; a
    // third point alone keeps its color.
    write_file(work + "/three.ply",
               "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
               "property float z\nproperty uchar red\nproperty uchar green\nproperty uchar blue\n"
               "end_header\n0 0 0 255 0 0\n0.001 0 0 0 0 255\n1 1 1 10 20 30\n");
    svdag_mesh_scene *scene = load(work + "/three.ply");
    CHECK(scene, "ascii PLY loads");
    if (scene) {
        svdag_mesh_voxelize_options o;
        svdag_mesh_voxelize_options_init(&o);
        o.depth = 4;
        Collected c;
        c.attribute_size = 3;
        CHECK(svdag_mesh_voxelize(scene, &o, collect, &c, nullptr, nullptr) == SVDAG_OK, "splats");
        CHECK(c.codes.size() == 1 && c.codes[0].size() == 2, "two voxels");
        if (c.codes.size() == 1 && c.codes[0].size() == 2) {
            const uint8_t *a = &c.attributes[0][0], *b = &c.attributes[0][3];
            CHECK(a[0] == 188 && a[1] == 0 && a[2] == 188,
                  "red+blue average in linear light: %u %u %u", a[0], a[1], a[2]);
            CHECK(b[0] == 10 && b[1] == 20 && b[2] == 30, "lone point keeps its color: %u %u %u",
                  b[0], b[1], b[2]);
            CHECK(c.codes[0][1] == svdag_morton_encode(15, 15, 15), "far corner in the last voxel");
        }
        svdag_mesh_scene_destroy(scene);
    }
    std::string pond = data + "/pointcloud/pond.0.ply";
    if (!exists(pond)) return failures ? 1 : kSkip;
    scene = load(pond);
    CHECK(scene, "pond loads");
    if (!scene) return 1;
    svdag_mesh_scene_info info;
    svdag_mesh_scene_get_info(scene, &info);
    std::printf("pond: %llu points\n", (unsigned long long)info.point_count);
    CHECK(info.is_point_cloud && info.point_count > 70000,
          "pond's points recovered (%llu of 70051)", (unsigned long long)info.point_count);
    svdag_mesh_voxelize_options o;
    svdag_mesh_voxelize_options_init(&o);
    o.depth = 8;
    OpenFile file;
    CHECK(file.open(build_to_memory(scene, o, 2)), "pond file opens");
    svdag_info fi{};
    fi.struct_size = sizeof fi;
    svdag_reader_info(file.reader, &fi);
    std::printf("pond at 256^3: %llu voxels\n", (unsigned long long)fi.voxel_count);
    CHECK(fi.voxel_count > 10000 && fi.voxel_count < info.point_count, "voxels %llu",
          (unsigned long long)fi.voxel_count);
    svdag_mesh_scene_destroy(scene);
    return failures ? 1 : 0;
}

// ---------------------------------------------------------------- normals

// The sphere's stored normals point along the radius (face normals: the OBJ
// has none), all to the same side.
int case_normals(const std::string &, const std::string &work) {
    svdag_mesh_scene *scene = load(write_sphere(work));
    CHECK(scene, "sphere loads");
    if (!scene) return 1;
    svdag_mesh_voxelize_options o;
    svdag_mesh_voxelize_options_init(&o);
    o.depth = 6;
    o.normals = 1;
    CHECK(svdag_mesh_attribute_size(&o) == 6, "6 bytes per voxel");
    Collected c;
    c.attribute_size = 6;
    svdag_mesh_stats stats{};
    CHECK(svdag_mesh_voxelize(scene, &o, collect, &c, &stats, nullptr) == SVDAG_OK, "voxelizes");
    size_t aligned = 0, outward = 0, n = c.codes.empty() ? 0 : c.codes[0].size();
    const double center[3] = {0.1234, -0.05, 0.3};
    for (size_t i = 0; i < n; i++) {
        uint32_t x, y, z;
        svdag_morton_decode(c.codes[0][i], &x, &y, &z);
        double p[3] = {stats.world_min[0] + (x + 0.5) * stats.voxel_size,
                       stats.world_min[1] + (y + 0.5) * stats.voxel_size,
                       stats.world_min[2] + (z + 0.5) * stats.voxel_size};
        double r[3], len = 0, dot = 0;
        for (int k = 0; k < 3; k++) {
            r[k] = p[k] - center[k];
            len += r[k] * r[k];
        }
        len = std::sqrt(len);
        const uint8_t *a = &c.attributes[0][i * 6 + 3];
        for (int k = 0; k < 3; k++) dot += (a[k] / 255.0 * 2 - 1) * r[k] / len;
        if (std::fabs(dot) > 0.9) aligned++;
        if (dot > 0) outward++;
    }
    std::printf(
        "sphere at 64^3: %zu voxels, %zu normals within 26 degrees of the radius, %zu outward\n", n,
        aligned, outward);
    CHECK(n > 1000 && aligned > n * 95 / 100, "normals follow the radius (%zu of %zu)", aligned, n);
    CHECK(outward == 0 || outward == n, "one orientation (%zu of %zu outward)", outward, n);
    svdag_mesh_scene_destroy(scene);
    return failures ? 1 : 0;
}

} // namespace

// Hostile inputs of issue 11 (defects 1, 5, 13): files of a few hundred
// bytes that declare gigabytes, resolutions that would need terabytes, and
// errors that must reach the user in plain words.
bool has_warning(const svdag_mesh_scene *scene, const char *text) {
    for (uint32_t i = 0; i < svdag_mesh_warning_count(scene); i++) {
        std::printf("warning: %s\n", svdag_mesh_warning(scene, i));
        if (std::strstr(svdag_mesh_warning(scene, i), text)) return true;
    }
    return false;
}

std::string png_header_only(uint32_t width, uint32_t height) {
    // Signature and an IHDR declaring the size; the image data never comes.
    std::string s("\x89PNG\r\n\x1a\n\0\0\0\x0dIHDR", 16);
    for (uint32_t v : {width, height})
        for (int shift = 24; shift >= 0; shift -= 8) s += char((v >> shift) & 0xFF);
    s += std::string("\x08\x02\0\0\0\0\0\0\0", 9);
    return s;
}

int case_hostile_inputs(const std::string &, const std::string &work) {
#if !defined(__SANITIZE_ADDRESS__) && !defined(__has_feature)
    // Without the fixes these inputs allocate tens of gigabytes; a cap on
    // the address space turns that into a clean failure of this test
    // instead of the machine's OOM killer. (Not under AddressSanitizer,
    // which reserves terabytes of address space.)
    struct rlimit cap = {rlim_t(6) << 30, rlim_t(6) << 30};
    setrlimit(RLIMIT_AS, &cap);
#endif
    svdag_mesh_scene *scene = nullptr;
    std::string msg;
    // 1. A 334-byte binary point cloud declaring 2e9 points with 10 present.
    std::string points =
        "ply\nformat binary_little_endian 1.0\nelement vertex 2000000000\nproperty float x\n"
        "property float y\nproperty float z\nproperty uchar red\nproperty uchar green\n"
        "property uchar blue\nend_header\n";
    for (int i = 0; i < 10; i++) {
        float v[3] = {float(i), float(i), float(i)};
        points.append(reinterpret_cast<const char *>(v), sizeof v);
        points += "\x01\x02\x03";
    }
    write_file(work + "/bomb_points.ply", points);
    svdag_result r = try_load(work + "/bomb_points.ply", &scene, &msg);
    CHECK(r == SVDAG_OK && scene, "point bomb loads what is present (%d: %s)", int(r), msg.c_str());
    if (scene) {
        svdag_mesh_scene_info info;
        svdag_mesh_scene_get_info(scene, &info);
        CHECK(info.point_count == 10, "10 points, not 2e9 (%llu)",
              (unsigned long long)info.point_count);
        CHECK(has_warning(scene, "10 of 2000000000 points"), "the truncation is reported");
        svdag_mesh_scene_destroy(scene);
        scene = nullptr;
    }
    // The same in ASCII: refused before any allocation.
    write_file(work + "/bomb_ascii.ply",
               "ply\nformat ascii 1.0\nelement vertex 2000000000\nproperty float x\n"
               "property float y\nproperty float z\nend_header\n1 2 3\n4 5 6\n");
    r = try_load(work + "/bomb_ascii.ply", &scene, &msg);
    CHECK(r == SVDAG_ERR_TRUNCATED && !scene && msg.find("2000000000") != std::string::npos,
          "ASCII point bomb refused (%d: %s)", int(r), msg.c_str());
    // A mesh PLY declaring 4e9 vertices: refused before Assimp allocates
    // for them ("cannot import: std::bad_alloc" before).
    std::string mesh =
        "ply\nformat binary_little_endian 1.0\nelement vertex 4000000000\nproperty float x\n"
        "property float y\nproperty float z\nelement face 1\nproperty list uchar int "
        "vertex_indices\n"
        "end_header\n";
    for (int i = 0; i < 9; i++) mesh.append("\0\0\x80\x3f", 4);
    mesh.append("\x03\0\0\0\0\x01\0\0\0\x02\0\0\0", 13);
    write_file(work + "/bomb_mesh.ply", mesh);
    r = try_load(work + "/bomb_mesh.ply", &scene, &msg);
    CHECK(r == SVDAG_ERR_TRUNCATED && !scene, "mesh bomb refused (%d: %s)", int(r), msg.c_str());
    CHECK(msg.find("bomb_mesh.ply") != std::string::npos &&
              msg.find("'vertex'") != std::string::npos &&
              msg.find("4000000000") != std::string::npos &&
              msg.find("bad_alloc") == std::string::npos,
          "the message names the file, the element and the count: %s", msg.c_str());

    // PLY meshes are read here, not by Assimp, which read the last face
    // list past its data and crashed (fuzz/regressions/fuzz_mesh_ply).
    {
        std::string cut = "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float "
                          "x\nproperty float y\n"
                          "property float z\nelement face 1\nproperty list uchar int "
                          "vertex_indices\nend_header\n";
        const float v[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
        cut.append(reinterpret_cast<const char *>(v), sizeof v);
        cut += '\x09'; // nine indices announced, three present
        for (int32_t i : {0, 1, 2}) cut.append(reinterpret_cast<const char *>(&i), 4);
        write_file(work + "/cut_face.ply", cut);
        r = try_load(work + "/cut_face.ply", &scene, &msg);
        CHECK(r == SVDAG_ERR_MALFORMED && !scene &&
                  msg.find("element 'face' 0, list 'vertex_indices'") != std::string::npos,
              "a face list cut short is refused (%d: %s)", int(r), msg.c_str());
        std::string bad_index = cut.substr(0, cut.size() - 13);
        bad_index += '\x03';
        for (int32_t i : {0, 1, 7}) bad_index.append(reinterpret_cast<const char *>(&i), 4);
        write_file(work + "/bad_index.ply", bad_index);
        r = try_load(work + "/bad_index.ply", &scene, &msg);
        CHECK(r == SVDAG_ERR_MALFORMED &&
                  msg.find("vertex index 7, but the file has 3 vertices") != std::string::npos,
              "an index past the vertices is refused (%d: %s)", int(r), msg.c_str());
        // A valid ASCII mesh: a colored quad (two triangles) and a triangle.
        write_file(
            work + "/quad.ply",
            "ply\nformat ascii 1.0\nelement vertex 5\nproperty float x\nproperty float y\n"
            "property float z\nproperty uchar red\nproperty uchar green\nproperty uchar blue\n"
            "element face 2\nproperty list uchar int vertex_indices\nend_header\n"
            "0 0 0 255 0 0\n1 0 0 255 0 0\n1 1 0 255 0 0\n0 1 0 255 0 0\n0 0 1 255 0 0\n"
            "4 0 1 2 3\n3 0 1 4\n");
        r = try_load(work + "/quad.ply", &scene, &msg);
        CHECK(r == SVDAG_OK && scene, "an ASCII PLY mesh loads (%s)", msg.c_str());
        if (scene) {
            svdag_mesh_scene_info info;
            svdag_mesh_scene_get_info(scene, &info);
            CHECK(info.triangle_count == 3 && !info.is_point_cloud, "3 triangles (%llu)",
                  (unsigned long long)info.triangle_count);
            svdag_mesh_voxelize_options o;
            svdag_mesh_voxelize_options_init(&o);
            o.depth = 4;
            Collected c;
            c.attribute_size = 3;
            CHECK(svdag_mesh_voxelize(scene, &o, collect, &c, nullptr, nullptr) == SVDAG_OK,
                  "voxelizes");
            bool red = !c.attributes.empty() && !c.attributes[0].empty();
            for (size_t i = 0; red && i < c.attributes[0].size(); i += 3)
                red = c.attributes[0][i] == 255 && c.attributes[0][i + 1] == 0 &&
                      c.attributes[0][i + 2] == 0;
            CHECK(red, "the vertex colors (red) are used");
            svdag_mesh_scene_destroy(scene);
            scene = nullptr;
        }
    }

    // 13. Importer errors in plain words: no Assimp prefix, no C++ text.
    write_file(work + "/badidx.obj", "v 0 0 0\nv 1 0 0\nf 1 2 9\n");
    r = try_load(work + "/badidx.obj", &scene, &msg);
    CHECK(r == SVDAG_ERR_MALFORMED && msg.find("badidx.obj: the OBJ file") != std::string::npos &&
              msg.find("OBJ:") == std::string::npos,
          "OBJ error in plain words: %s", msg.c_str());
    write_file(work + "/junk.gltf", "{\"asset\":{\"version\":\"2.0\"},");
    r = try_load(work + "/junk.gltf", &scene, &msg);
    CHECK(r == SVDAG_ERR_MALFORMED && msg.find("not a valid glTF file") != std::string::npos &&
              msg.find("No suitable reader") == std::string::npos,
          "glTF error in plain words: %s", msg.c_str());
    // A missing material library and an undefined material warn.
    write_file(work + "/nomtl.obj",
               "mtllib nosuch.mtl\nusemtl foo\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
    r = try_load(work + "/nomtl.obj", &scene, &msg);
    CHECK(r == SVDAG_OK && scene, "OBJ without its library loads (%s)", msg.c_str());
    if (scene) {
        CHECK(has_warning(scene, "material library 'nosuch.mtl' (mtllib, line 1) not found"),
              "mtllib warned");
        svdag_mesh_scene_destroy(scene);
        scene = nullptr;
    }
    write_file(work + "/onemtl.mtl", "newmtl foo\nKd 1 0 0\n");
    write_file(work + "/undef.obj",
               "mtllib onemtl.mtl\nusemtl bar\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
    r = try_load(work + "/undef.obj", &scene, &msg);
    if (scene) {
        CHECK(has_warning(scene, "material 'bar' (usemtl, line 2) is not defined"),
              "undefined material warned");
        svdag_mesh_scene_destroy(scene);
        scene = nullptr;
    }
    // A PNG decompression bomb: 100000 x 100000 pixels declared in a few
    // bytes. Reported as what it is, not "not of any known type".
    write_file(work + "/bomb.png", png_header_only(100000, 100000));
    write_file(work + "/bomb.mtl", "newmtl m\nKd 0 1 0\nmap_Kd bomb.png\n");
    write_file(work + "/bomb.obj",
               "mtllib bomb.mtl\nusemtl m\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\n"
               "f 1/1 2/2 3/3\n");
    r = try_load(work + "/bomb.obj", &scene, &msg);
    CHECK(r == SVDAG_OK && scene, "a model with a bomb texture loads (%s)", msg.c_str());
    if (scene) {
        CHECK(has_warning(scene, "a 100000 x 100000 PNG image"), "the bomb is named plainly");
        svdag_mesh_scene_destroy(scene);
        scene = nullptr;
    }
    // One under the pixel limit but above the caller's texture budget.
    write_file(work + "/big.png", png_header_only(8192, 8192));
    write_file(work + "/big.mtl", "newmtl m\nmap_Kd big.png\n");
    write_file(work + "/big.obj",
               "mtllib big.mtl\nusemtl m\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\n"
               "f 1/1 2/2 3/3\n");
    {
        svdag_mesh_load_options o;
        svdag_mesh_load_options_init(&o);
        o.max_texture_memory = 64u << 20;
        svdag_error e{};
        r = svdag_mesh_load((work + "/big.obj").c_str(), &o, &scene, &e);
        CHECK(r == SVDAG_OK && scene, "loads (%s)", e.message);
        if (scene) {
            CHECK(has_warning(scene, "more than the 64.0 MiB of texture memory left"),
                  "texture budget applied");
            svdag_mesh_scene_destroy(scene);
            scene = nullptr;
        }
    }

    // 5. One triangle at 2^21 per axis: refused from the estimate, at once,
    // no exception (it was an uncaught std::bad_alloc in a thread).
    write_file(work + "/tri.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
    scene = load(work + "/tri.obj");
    CHECK(scene, "triangle loads");
    if (scene) {
        svdag_mesh_voxelize_options o;
        svdag_mesh_voxelize_options_init(&o);
        o.depth = 21;
        svdag_mesh_estimate estimate{};
        CHECK(svdag_mesh_estimate_build(scene, &o, &estimate) == SVDAG_OK, "estimate");
        // Half of 2^42 voxels in the triangle's plane.
        CHECK(estimate.voxel_count > (uint64_t(1) << 40) &&
                  estimate.voxel_count < (uint64_t(3) << 40),
              "about 2^41 voxels (%llu)", (unsigned long long)estimate.voxel_count);
        o.max_memory = uint64_t(1) << 30;
        svdag_builder *builder = nullptr;
        svdag_error e{};
        r = svdag_mesh_build(scene, &o, nullptr, nullptr, &builder, nullptr, &e);
        CHECK(r == SVDAG_ERR_LIMIT_EXCEEDED && !builder, "refused (%d: %s)", int(r), e.message);
        CHECK(std::strstr(e.message, "above the limit") != nullptr,
              "the message gives the estimate: %s", e.message);
        // At 2^10 the estimate holds: within 30% of the voxels produced.
        o.depth = 10;
        o.max_memory = 0;
        CHECK(svdag_mesh_estimate_build(scene, &o, &estimate) == SVDAG_OK, "estimate at 1024");
        Collected c;
        CHECK(svdag_mesh_voxelize(scene, &o, collect, &c, nullptr, nullptr) == SVDAG_OK,
              "voxelizes at 1024");
        double made = double(c.codes.empty() ? 0 : c.codes[0].size());
        CHECK(made > 0 && double(estimate.voxel_count) >= 0.7 * made &&
                  double(estimate.voxel_count) <= 1.3 * made,
              "estimate %llu for %.0f voxels", (unsigned long long)estimate.voxel_count, made);
        svdag_mesh_scene_destroy(scene);
    }
    return failures ? 1 : 0;
}

// ------------------------------------------------------ options_are_sized

// A newer caller's options struct: this header's, then a field this
// library does not know.
template <class Options> struct Grown {
    Options options;
    uint64_t later_option;
};

template <class Options> Grown<Options> grown(void (*init)(Options *)) {
    Grown<Options> g;
    std::memset(&g, 0, sizeof g);
    init(&g.options);
    g.options.struct_size = uint32_t(sizeof g);
    return g;
}

// The options structs grow as svdag.h's do ("Growable structs"): a struct
// zeroed but not sized is refused with SVDAG_ERR_INVALID_ARGUMENT before any
// work, a newer caller's larger struct whose extra bytes are zero is read as
// this library's, one that sets an option this library lacks is refused.
// Also the builder options svdag_mesh_build takes from its caller (they
// were copied whole, whatever the caller's struct_size).
int case_options_are_sized_by_the_caller(const std::string &, const std::string &work) {
    const std::string path = work + "/sized.obj";
    write_file(path, "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n");
    svdag_mesh_scene *scene = nullptr;
    svdag_error e{};
    svdag_mesh_load_options load_zeroed;
    std::memset(&load_zeroed, 0, sizeof load_zeroed);
    svdag_result r = svdag_mesh_load(path.c_str(), &load_zeroed, &scene, &e);
    CHECK(r == SVDAG_ERR_INVALID_ARGUMENT && !scene, "zeroed load options refused (%d)", int(r));
    CHECK(std::strstr(e.message, "svdag_mesh_load_options.struct_size") != nullptr, "%s",
          e.message);
    Grown<svdag_mesh_load_options> load_grown = grown(svdag_mesh_load_options_init);
    load_grown.later_option = 1;
    r = svdag_mesh_load(path.c_str(), &load_grown.options, &scene, &e);
    CHECK(r == SVDAG_ERR_UNSUPPORTED_FEATURE && !scene, "a later option refused (%d)", int(r));
    load_grown.later_option = 0;
    load_grown.options.max_elements = 3; // read: the tetrahedron has 4 triangles
    r = svdag_mesh_load(path.c_str(), &load_grown.options, &scene, &e);
    CHECK(r != SVDAG_OK && !scene, "the known fields of a larger struct are read (%d)", int(r));
    load_grown.options.max_elements = 0;
    r = svdag_mesh_load(path.c_str(), &load_grown.options, &scene, &e);
    CHECK(r == SVDAG_OK && scene, "a larger struct with zero extra bytes loads (%s)", e.message);
    if (!scene) return 1;

    svdag_mesh_voxelize_options vox_zeroed;
    std::memset(&vox_zeroed, 0, sizeof vox_zeroed);
    Collected c;
    r = svdag_mesh_voxelize(scene, &vox_zeroed, collect, &c, nullptr, &e);
    CHECK(r == SVDAG_ERR_INVALID_ARGUMENT && c.codes.empty(), "zeroed voxelize options (%d)",
          int(r));
    CHECK(std::strstr(e.message, "svdag_mesh_voxelize_options.struct_size") != nullptr, "%s",
          e.message);
    svdag_mesh_estimate estimate{};
    CHECK(svdag_mesh_estimate_build(scene, &vox_zeroed, &estimate) == SVDAG_ERR_INVALID_ARGUMENT,
          "estimate refuses zeroed options");
    CHECK(svdag_mesh_attribute_size(&vox_zeroed) == 0, "no attribute size for refused options");
    svdag_builder *builder = nullptr;
    r = svdag_mesh_build(scene, &vox_zeroed, nullptr, nullptr, &builder, nullptr, &e);
    CHECK(r == SVDAG_ERR_INVALID_ARGUMENT && !builder, "build refuses zeroed options (%d)", int(r));

    Grown<svdag_mesh_voxelize_options> vox_grown = grown(svdag_mesh_voxelize_options_init);
    vox_grown.options.depth = 4;
    vox_grown.later_option = 1;
    r = svdag_mesh_voxelize(scene, &vox_grown.options, collect, &c, nullptr, &e);
    CHECK(r == SVDAG_ERR_UNSUPPORTED_FEATURE && c.codes.empty(), "a later option refused (%d)",
          int(r));
    vox_grown.later_option = 0;
    CHECK(svdag_mesh_attribute_size(&vox_grown.options) == 3, "RGB8 for a larger struct");
    CHECK(svdag_mesh_estimate_build(scene, &vox_grown.options, &estimate) == SVDAG_OK,
          "estimate with a larger struct");
    r = svdag_mesh_voxelize(scene, &vox_grown.options, collect, &c, nullptr, &e);
    CHECK(r == SVDAG_OK && c.codes.size() == 1 && !c.codes[0].empty(), "voxelizes (%s)", e.message);
    // Depth 4 was read from the larger struct: every voxel inside 16^3.
    bool inside = true;
    for (uint64_t code : c.codes.empty() ? std::vector<uint64_t>() : c.codes[0])
        inside = inside && code < (uint64_t(1) << 12);
    CHECK(inside, "the depth of the larger struct was used");

    // The caller's builder options: refused unsized, read as far as sized.
    svdag_builder_options base_zeroed;
    std::memset(&base_zeroed, 0, sizeof base_zeroed);
    r = svdag_mesh_build(scene, &vox_grown.options, &base_zeroed, nullptr, &builder, nullptr, &e);
    CHECK(r == SVDAG_ERR_INVALID_ARGUMENT && !builder, "an unsized base is refused (%d)", int(r));
    CHECK(std::strstr(e.message, "svdag_builder_options.struct_size") != nullptr, "%s", e.message);
    Grown<svdag_builder_options> base_grown;
    std::memset(&base_grown, 0, sizeof base_grown);
    base_grown.options.struct_size = uint32_t(sizeof base_grown);
    base_grown.later_option = 1;
    r = svdag_mesh_build(scene, &vox_grown.options, &base_grown.options, nullptr, &builder, nullptr,
                         &e);
    CHECK(r == SVDAG_ERR_UNSUPPORTED_FEATURE && !builder, "a later base option (%d)", int(r));
    base_grown.later_option = 0;
    r = svdag_mesh_build(scene, &vox_grown.options, &base_grown.options, nullptr, &builder, nullptr,
                         &e);
    CHECK(r == SVDAG_OK && builder, "builds with larger structs (%s)", e.message);
    svdag_builder_destroy(builder);
    svdag_mesh_scene_destroy(scene);
    return failures ? 1 : 0;
}

int main(int argc, char **argv) {
    if (argc < 4) {
        std::fprintf(stderr, "usage: mesh_test CASE DATA_DIR WORK_DIR\n");
        return 2;
    }
    std::string which = argv[1], data = argv[2], work = argv[3];
    if (which == "watertight") return case_watertight(data, work);
    if (which == "colors") return case_colors(data, work);
    if (which == "parts") return case_parts(data, work);
    if (which == "determinism") return case_determinism(data, work);
    if (which == "bad_inputs") return case_bad_inputs(data, work);
    if (which == "points") return case_points(data, work);
    if (which == "hostile_inputs") return case_hostile_inputs(data, work);
    if (which == "normals") return case_normals(data, work);
    if (which == "options_are_sized_by_the_caller")
        return case_options_are_sized_by_the_caller(data, work);
    std::fprintf(stderr, "unknown case %s\n", which.c_str());
    return 2;
}
