/* libFuzzer target for the mesh importer through Assimp: the first byte
 * picks the format (OBJ, glTF text, glTF binary, PLY, STL), the rest is the
 * file. Any input must load or fail with a message that names the file,
 * and what loads must voxelize at a small depth. */
#include <cstdint>
#include <cstdlib>
#include <cstring>

#include "fuzz_input_file.h"
#include "svdag_mesh.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
    static const char *const extensions[] = {".obj", ".gltf", ".glb", ".ply", ".stl"};
    if (size < 1) return 0;
    const char *extension = extensions[data[0] % 5];
    const char *path = fuzz_input_file("mesh", extension, data + 1, size - 1);
    if (!path) return 0;
    svdag_mesh_load_options lo{};
    lo.max_elements = 1u << 20;
    lo.max_texture_memory = 64u << 20;
    svdag_mesh_scene *scene = nullptr;
    svdag_error error{};
    if (svdag_mesh_load(path, &lo, &scene, &error) != SVDAG_OK) {
        if (scene || !error.message[0]) abort();
        // Every error names the file first (and a reader's raw text, which
        // could quote the input, is never the whole message).
        if (std::strncmp(error.message, path, std::strlen(path)) != 0 ||
            std::strcmp(error.message, "std::bad_alloc") == 0)
            abort();
        return 0;
    }
    svdag_mesh_voxelize_options vo{};
    vo.depth = 5;
    vo.thread_count = 1;
    vo.max_memory = 256u << 20;
    svdag_builder *builder = nullptr;
    if (svdag_mesh_build(scene, &vo, nullptr, nullptr, &builder, nullptr, &error) == SVDAG_OK)
        svdag_builder_destroy(builder);
    svdag_mesh_scene_destroy(scene);
    return 0;
}
