/* libFuzzer target for the PLY reader of the mesh importer (points and the
 * pre-check of mesh PLYs before Assimp): any input must load or fail with
 * an error, within bounded memory (no declared count is believed), and
 * what loads must voxelize at a small depth. */
#include <cstdint>
#include <cstdlib>

#include "fuzz_input_file.h"
#include "svdag_mesh.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
    const char *path = fuzz_input_file("ply", ".ply", data, size);
    if (!path) return 0;
    svdag_mesh_load_options lo{};
    lo.max_elements = 1u << 20;
    lo.max_texture_memory = 64u << 20;
    svdag_mesh_scene *scene = nullptr;
    svdag_error error{};
    if (svdag_mesh_load(path, &lo, &scene, &error) != SVDAG_OK) {
        if (scene || !error.message[0]) abort(); // a failure always says why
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
