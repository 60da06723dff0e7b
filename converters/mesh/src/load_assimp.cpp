// load_assimp.cpp - meshes through Assimp: glTF 2.0 (.gltf/.glb), OBJ+MTL,
// PLY with faces, and the other formats Assimp reads. Flattens the scene
// graph (node transforms applied, instances duplicated), resolves each
// material's base color (factor, texture with its wrap modes and UV set,
// vertex colors) and decodes the textures.
#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <map>
#include <set>

#include <assimp/BaseImporter.h>
#include <assimp/Importer.hpp>
#include <assimp/material.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include "scene.hpp"
#include "texture_files.hpp"

namespace svdag_mesh_impl {

namespace {

std::string lower(std::string s) {
    for (char &c : s) c = char(std::tolower(static_cast<unsigned char>(c)));
    return s;
}

std::string directory_of(const std::string &path) {
    size_t slash = path.find_last_of('/');
    return slash == std::string::npos ? std::string() : path.substr(0, slash + 1);
}

WrapMode wrap_of(int mode) {
    switch (mode) {
    case aiTextureMapMode_Clamp:
    case aiTextureMapMode_Decal: return WrapMode::Clamp;
    case aiTextureMapMode_Mirror: return WrapMode::Mirror;
    default: return WrapMode::Repeat;
    }
}

struct Loader {
    const aiScene *ai = nullptr;
    std::string path, dir;
    bool is_gltf = false;
    svdag_mesh_scene &scene;
    const svdag_mesh_load_options &options;
    TextureFiles *files = nullptr;
    uint64_t triangle_count = 0;

    Loader(svdag_mesh_scene &s, const svdag_mesh_load_options &o) : scene(s), options(o) {}

    void warn(const std::string &text) { files->warn(text); }

    // Index of the decoded texture for a reference (a file, or an image
    // embedded in the model), or -1 (warned). Color textures are sRGB; data
    // textures (metallic-roughness) linear.
    int texture_for(const std::string &ref, bool srgb = true) {
        const aiTexture *embedded = ai->GetEmbeddedTexture(ref.c_str());
        if (!embedded) return files->load(ref, srgb);
        const std::string key = (srgb ? "embedded:" : "linear:embedded:") + ref;
        int index;
        if (files->known(key, &index)) return index;
        Texture t;
        t.name = ref;
        t.srgb = srgb;
        std::string reason;
        bool ok;
        const uint64_t budget = files->remaining();
        if (embedded->mHeight == 0) {
            ok = t.decode(reinterpret_cast<const uint8_t *>(embedded->pcData), embedded->mWidth,
                          budget, &reason);
        } else if (texture_bytes(embedded->mWidth, embedded->mHeight) > budget) {
            ok = t.set_rgba(embedded->mWidth, embedded->mHeight, nullptr, budget, &reason);
        } else {
            // Raw BGRA texels (aiTexel); reorder to RGBA.
            uint64_t n = uint64_t(embedded->mWidth) * embedded->mHeight;
            std::vector<uint8_t> rgba(size_t(n) * 4);
            for (uint64_t i = 0; i < n; i++) {
                const aiTexel &p = embedded->pcData[i];
                rgba[i * 4 + 0] = p.r;
                rgba[i * 4 + 1] = p.g;
                rgba[i * 4 + 2] = p.b;
                rgba[i * 4 + 3] = p.a;
            }
            ok = t.set_rgba(embedded->mWidth, embedded->mHeight, rgba.data(), budget, &reason);
        }
        if (!ok) {
            files->refuse(key, ref, reason);
            return -1;
        }
        return files->add(std::move(t), key);
    }

    // Roughness and metallic (glTF pbrMetallicRoughness): Assimp 5.2 lists
    // the metallic-roughness texture as both the roughness and the metalness
    // texture.
    void load_pbr(const aiMaterial *m, Material &mat) {
        aiString name;
        if (m->Get(AI_MATKEY_NAME, name) == AI_SUCCESS &&
            std::strcmp(name.C_Str(), AI_DEFAULT_MATERIAL_NAME) == 0)
            mat.from_source = false;
        float factor = 1.0f;
        if (m->Get(AI_MATKEY_ROUGHNESS_FACTOR, factor) == AI_SUCCESS) {
            mat.roughness = std::min(std::max(factor, 0.0f), 1.0f);
            mat.pbr = true;
        }
        if (m->Get(AI_MATKEY_METALLIC_FACTOR, factor) == AI_SUCCESS) {
            mat.metallic = std::min(std::max(factor, 0.0f), 1.0f);
            mat.pbr = true;
        }
        aiTextureType type = aiTextureType_DIFFUSE_ROUGHNESS;
        if (m->GetTextureCount(type) == 0) type = aiTextureType_METALNESS;
        aiString texture_path;
        if (is_gltf && m->GetTextureCount(type) > 0 &&
            m->Get(AI_MATKEY_TEXTURE(type, 0), texture_path) == AI_SUCCESS)
            mat.metal_rough_texture = texture_for(texture_path.C_Str(), false);
    }

    void load_materials() {
        int override_texture = -1;
        if (options.texture_override) { override_texture = texture_for(options.texture_override); }
        for (unsigned i = 0; i < ai->mNumMaterials; i++) {
            const aiMaterial *m = ai->mMaterials[i];
            Material mat;
            aiString name;
            if (m->Get(AI_MATKEY_NAME, name) == AI_SUCCESS) mat.name = name.C_Str();
            aiColor4D color(1, 1, 1, 1);
            // glTF: baseColorFactor multiplies the texture (linear).
            // OBJ/MTL and others: the diffuse color stands in for a texture
            // that is absent; when a texture is present it alone gives the color,
            // as Blender and most viewers show it.
            bool have_base = m->Get(AI_MATKEY_BASE_COLOR, color) == AI_SUCCESS;
            if (!have_base) have_base = m->Get(AI_MATKEY_COLOR_DIFFUSE, color) == AI_SUCCESS;
            if (have_base) {
                mat.base_color[0] = color.r;
                mat.base_color[1] = color.g;
                mat.base_color[2] = color.b;
                mat.base_color[3] = color.a;
            }
            aiTextureType type = aiTextureType_BASE_COLOR;
            if (m->GetTextureCount(type) == 0) type = aiTextureType_DIFFUSE;
            aiString tex_path;
            if (m->GetTextureCount(type) > 0 &&
                m->Get(AI_MATKEY_TEXTURE(type, 0), tex_path) == AI_SUCCESS) {
                mat.texture = texture_for(tex_path.C_Str());
                int mode = aiTextureMapMode_Wrap;
                if (m->Get(AI_MATKEY_MAPPINGMODE_U(type, 0), mode) == AI_SUCCESS)
                    mat.wrap_u = wrap_of(mode);
                mode = aiTextureMapMode_Wrap;
                if (m->Get(AI_MATKEY_MAPPINGMODE_V(type, 0), mode) == AI_SUCCESS)
                    mat.wrap_v = wrap_of(mode);
                int uv = 0;
                if (m->Get(AI_MATKEY_UVWSRC(type, 0), uv) == AI_SUCCESS && uv >= 0 &&
                    uv < AI_MAX_NUMBER_OF_TEXTURECOORDS)
                    mat.uv_set = uint32_t(uv);
                if (mat.texture >= 0 && !is_gltf)
                    mat.base_color[0] = mat.base_color[1] = mat.base_color[2] = 1.0f;
            } else if (override_texture >= 0) {
                mat.texture = override_texture;
                mat.base_color[0] = mat.base_color[1] = mat.base_color[2] = 1.0f;
            }
            load_pbr(m, mat);
            scene.materials.push_back(mat);
        }
        if (scene.materials.empty()) {
            Material mat;
            mat.name = "default";
            mat.texture = override_texture;
            scene.materials.push_back(mat);
        }
    }

    svdag_result add_instance(const aiMesh *src, const aiMatrix4x4 &transform,
                              const std::string &node_name, svdag_error *error) {
        if (!(src->mPrimitiveTypes & aiPrimitiveType_TRIANGLE) || src->mNumVertices == 0)
            return SVDAG_OK;
        Mesh mesh;
        mesh.name = src->mName.length ? std::string(src->mName.C_Str()) : node_name;
        if (mesh.name.empty()) mesh.name = "mesh" + std::to_string(scene.meshes.size());
        mesh.material = src->mMaterialIndex < scene.materials.size() ? src->mMaterialIndex : 0;
        const Material &mat = scene.materials[mesh.material];
        uint32_t nv = src->mNumVertices;
        mesh.positions.resize(size_t(nv) * 3);
        aiMatrix3x3 normal_matrix = aiMatrix3x3(transform);
        normal_matrix.Inverse().Transpose();
        for (uint32_t v = 0; v < nv; v++) {
            aiVector3D p = transform * src->mVertices[v];
            mesh.positions[v * 3 + 0] = p.x;
            mesh.positions[v * 3 + 1] = p.y;
            mesh.positions[v * 3 + 2] = p.z;
        }
        uint32_t uv_set = mat.uv_set;
        bool textured = mat.texture >= 0 || mat.metal_rough_texture >= 0;
        if (textured && !src->HasTextureCoords(uv_set)) {
            if (src->HasTextureCoords(0)) {
                uv_set = 0;
            } else {
                warn("mesh " + mesh.name +
                     " has a texture but no texture coordinates "
                     "(using the material color)");
                uv_set = UINT32_MAX;
            }
        }
        if (textured && uv_set != UINT32_MAX) {
            mesh.uvs.resize(size_t(nv) * 2);
            for (uint32_t v = 0; v < nv; v++) {
                // Assimp's convention is v up (glTF is flipped on import);
                // images store the top row first.
                mesh.uvs[v * 2 + 0] = src->mTextureCoords[uv_set][v].x;
                mesh.uvs[v * 2 + 1] = 1.0f - src->mTextureCoords[uv_set][v].y;
            }
        }
        if (src->HasVertexColors(0)) {
            mesh.colors.resize(size_t(nv) * 4);
            for (uint32_t v = 0; v < nv; v++) {
                const aiColor4D &c = src->mColors[0][v];
                float rgb[3] = {c.r, c.g, c.b};
                for (int k = 0; k < 3; k++) {
                    float x = std::min(std::max(rgb[k], 0.0f), 1.0f);
                    // glTF COLOR_0 is linear; PLY/OBJ vertex colors are 8-bit
                    // display values.
                    mesh.colors[v * 4 + k] = is_gltf ? x : srgb_to_linear(x);
                }
                mesh.colors[v * 4 + 3] = c.a;
            }
        }
        if (src->HasNormals()) {
            mesh.normals.resize(size_t(nv) * 3);
            for (uint32_t v = 0; v < nv; v++) {
                aiVector3D n = normal_matrix * src->mNormals[v];
                n.NormalizeSafe();
                mesh.normals[v * 3 + 0] = n.x;
                mesh.normals[v * 3 + 1] = n.y;
                mesh.normals[v * 3 + 2] = n.z;
            }
        }
        mesh.indices.reserve(size_t(src->mNumFaces) * 3);
        for (uint32_t f = 0; f < src->mNumFaces; f++) {
            const aiFace &face = src->mFaces[f];
            if (face.mNumIndices != 3) continue; // points and lines are not surfaces
            uint32_t a = face.mIndices[0], b = face.mIndices[1], c = face.mIndices[2];
            if (a >= nv || b >= nv || c >= nv) {
                return fail(error, SVDAG_ERR_MALFORMED,
                            "%s: mesh '%s', face %u: vertex index out of range", path.c_str(),
                            mesh.name.c_str(), f);
            }
            const float *pa = &mesh.positions[a * 3], *pb = &mesh.positions[b * 3],
                        *pc = &mesh.positions[c * 3];
            double e1[3], e2[3], n[3];
            bool finite = true;
            for (int k = 0; k < 3; k++) {
                finite =
                    finite && std::isfinite(pa[k]) && std::isfinite(pb[k]) && std::isfinite(pc[k]);
                e1[k] = double(pb[k]) - pa[k];
                e2[k] = double(pc[k]) - pa[k];
            }
            n[0] = e1[1] * e2[2] - e1[2] * e2[1];
            n[1] = e1[2] * e2[0] - e1[0] * e2[2];
            n[2] = e1[0] * e2[1] - e1[1] * e2[0];
            if (!finite || (n[0] == 0 && n[1] == 0 && n[2] == 0)) {
                scene.degenerate_count++;
                continue;
            }
            mesh.indices.push_back(a);
            mesh.indices.push_back(b);
            mesh.indices.push_back(c);
        }
        triangle_count += mesh.indices.size() / 3;
        uint64_t limit = options.max_elements ? options.max_elements : (uint64_t(1) << 31);
        if (triangle_count > limit)
            return fail(error, SVDAG_ERR_LIMIT_EXCEEDED, "%s: more than %llu triangles",
                        path.c_str(), (unsigned long long)limit);
        if (!mesh.indices.empty()) scene.meshes.push_back(std::move(mesh));
        return SVDAG_OK;
    }

    svdag_result walk(const aiNode *node, const aiMatrix4x4 &parent, unsigned depth,
                      svdag_error *error) {
        if (depth > 1000)
            return fail(error, SVDAG_ERR_MALFORMED, "%s: scene graph too deep", path.c_str());
        aiMatrix4x4 transform = parent * node->mTransformation;
        for (unsigned i = 0; i < node->mNumMeshes; i++) {
            unsigned m = node->mMeshes[i];
            if (m >= ai->mNumMeshes)
                return fail(error, SVDAG_ERR_MALFORMED,
                            "%s: node '%s' refers to mesh %u, which does not exist", path.c_str(),
                            node->mName.C_Str(), m);
            svdag_result r = add_instance(ai->mMeshes[m], transform, node->mName.C_Str(), error);
            if (r) return r;
        }
        for (unsigned i = 0; i < node->mNumChildren; i++) {
            svdag_result r = walk(node->mChildren[i], transform, depth + 1, error);
            if (r) return r;
        }
        return SVDAG_OK;
    }
};

} // namespace

namespace {

// The format a file is read as, from its extension, for messages.
const char *format_name(const std::string &ext) {
    if (ext == ".gltf" || ext == ".glb") return "glTF";
    if (ext == ".obj") return "OBJ";
    if (ext == ".ply") return "PLY";
    if (ext == ".fbx") return "FBX";
    if (ext == ".dae") return "COLLADA";
    if (ext == ".stl") return "STL";
    return nullptr;
}

// Assimp's error text turned into a sentence for the user: the file, the
// format and the problem, never a bare "std::bad_alloc" or a reader's
// internal prefix.
std::string plain_import_error(const std::string &path, const std::string &ext, std::string text) {
    const char *format = format_name(ext);
    const std::string what = format ? std::string(format) + " file" : "file";
    while (!text.empty() && (text.back() == '.' || text.back() == '\n' || text.back() == ' '))
        text.pop_back();
    if (text.empty()) return path + ": the " + what + " could not be read (no reason given)";
    if (text.find("No suitable reader found") != std::string::npos) {
        if (!format)
            return path + ": not a mesh format this build reads (glTF .gltf/.glb, OBJ, PLY, FBX, "
                          "COLLADA, STL, "
                          "and the other formats Assimp knows)";
        return path + ": not a valid " + what + ": it is damaged, truncated or not " + format;
    }
    // C++ runtime texts from inside a reader: the file declared sizes it
    // does not hold.
    if (text.find("bad_alloc") != std::string::npos || text.find("::_M_") != std::string::npos ||
        text.find("basic_string") != std::string::npos || text.find("std::") != std::string::npos ||
        text.find("length_error") != std::string::npos)
        return path + ": the " + what +
               " declares more data than it holds (damaged or hostile file); "
               "it was not read";
    // "OBJ: vertex index out of range" -> "OBJ file: vertex index out of range".
    size_t colon = text.find(": ");
    if (colon != std::string::npos && colon <= 12) {
        std::string prefix = text.substr(0, colon);
        bool tag = !prefix.empty();
        for (char c : prefix)
            tag = tag && (std::isupper(static_cast<unsigned char>(c)) ||
                          std::isdigit(static_cast<unsigned char>(c)));
        if (tag) text = text.substr(colon + 2);
    }
    if (!text.empty()) text[0] = char(std::tolower(static_cast<unsigned char>(text[0])));
    return path + ": the " + what + " cannot be read: " + text;
}

} // namespace

svdag_result load_with_assimp(const std::string &path, const svdag_mesh_load_options &options,
                              svdag_mesh_scene &scene, svdag_error *error) {
    std::string ext = lower(path.substr(
        path.find_last_of('.') == std::string::npos ? path.size() : path.find_last_of('.')));
    Assimp::Importer importer;
    // Points and lines are dropped (they have no surface to voxelize).
    importer.SetPropertyInteger(AI_CONFIG_PP_SBP_REMOVE,
                                aiPrimitiveType_POINT | aiPrimitiveType_LINE);
    // When the extension's reader declines a file, Assimp guesses the format
    // from the content and hands it to a reader the extension never named (a
    // PLY header in a .glb reached Assimp's PLY reader, which trusts the file
    // and crashed: found by fuzz_mesh_assimp). Only a reader of the file's
    // extension that recognises its content may read it.
    bool readable = false;
    const std::string bare = ext.empty() ? ext : ext.substr(1);
    for (size_t i = 0; i < importer.GetImporterCount() && !readable; i++) {
        Assimp::BaseImporter *reader = importer.GetImporter(i);
        std::set<std::string> extensions;
        reader->GetExtensionList(extensions);
        if (extensions.count(bare)) readable = reader->CanRead(path, importer.GetIOHandler(), true);
    }
    if (!readable)
        return fail(error, SVDAG_ERR_MALFORMED, "%s",
                    plain_import_error(path, ext, "No suitable reader found").c_str());
    const aiScene *ai = importer.ReadFile(path, aiProcess_Triangulate | aiProcess_SortByPType);
    if (!ai || !ai->mRootNode)
        return fail(error, SVDAG_ERR_MALFORMED, "%s",
                    plain_import_error(path, ext, importer.GetErrorString()).c_str());
    Loader loader(scene, options);
    loader.ai = ai;
    loader.path = path;
    loader.dir = directory_of(path);
    loader.is_gltf = ext == ".gltf" || ext == ".glb";
    TextureFiles files(scene, loader.dir,
                       options.max_texture_memory ? options.max_texture_memory
                                                  : (uint64_t(4) << 30));
    loader.files = &files;
    if (ext == ".obj") check_obj_libraries(path, loader.dir, scene.warnings);
    loader.load_materials();
    svdag_result r = loader.walk(ai->mRootNode, aiMatrix4x4(), 0, error);
    if (r) return r;
    if (scene.meshes.empty())
        return fail(error, SVDAG_ERR_NOT_FOUND, "%s: empty scene: no usable triangles%s",
                    path.c_str(), scene.degenerate_count ? " (all degenerate)" : "");
    return SVDAG_OK;
}

} // namespace svdag_mesh_impl
