/* libFuzzer target for the mesh importer through Assimp: the first byte
 * picks the format (OBJ, glTF text, glTF binary, PLY, STL), the rest is the
 * file. Any input must load or fail with a message that names the file,
 * and what loads must voxelize at a small depth (fuzz_mesh.h). */
#include <cstdint>

#include "fuzz_input_file.h"
#include "fuzz_mesh.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
    static const char *const extensions[] = {".obj", ".gltf", ".glb", ".ply", ".stl"};
    if (size < 1) return 0;
    const char *extension = extensions[data[0] % 5];
    const char *path = fuzz_input_file("mesh", extension, data + 1, size - 1);
    if (!path) return 0;
    fuzz_mesh_load_and_voxelize(path, true);
    return 0;
}
