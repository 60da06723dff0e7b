/* What the mesh importer's fuzz targets (fuzz_mesh_ply, fuzz_mesh_assimp)
 * ask of every input file: it loads within the fuzz limits (no declared
 * count is believed) or fails with an error that says why, and what loads
 * voxelizes at a small depth. */
#ifndef SVDAG_FUZZ_MESH_H
#define SVDAG_FUZZ_MESH_H

#include <cstdlib>
#include <cstring>

#include "svdag_mesh.h"

// error_names_the_file: every error must begin with the path (and a
// reader's raw text, which could quote the input, is never the whole
// message), as the Assimp path promises.
static inline void fuzz_mesh_load_and_voxelize(const char *path, bool error_names_the_file) {
    svdag_mesh_load_options lo;
    svdag_mesh_load_options_init(&lo);
    lo.max_elements = 1u << 20;
    lo.max_texture_memory = 64u << 20;
    svdag_mesh_scene *scene = nullptr;
    svdag_error error{};
    if (svdag_mesh_load(path, &lo, &scene, &error) != SVDAG_OK) {
        if (scene || !error.message[0]) abort(); // a failure always says why
        if (error_names_the_file && (std::strncmp(error.message, path, std::strlen(path)) != 0 ||
                                     std::strcmp(error.message, "std::bad_alloc") == 0))
            abort();
        return;
    }
    svdag_mesh_voxelize_options vo;
    svdag_mesh_voxelize_options_init(&vo);
    vo.depth = 5;
    vo.thread_count = 1;
    vo.max_memory = 256u << 20;
    svdag_builder *builder = nullptr;
    if (svdag_mesh_build(scene, &vo, nullptr, nullptr, &builder, nullptr, &error) == SVDAG_OK)
        svdag_builder_destroy(builder);
    svdag_mesh_scene_destroy(scene);
}

#endif
