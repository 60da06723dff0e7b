/* libFuzzer target for the PLY reader of the mesh importer (points and the
 * pre-check of mesh PLYs before Assimp): any input must load or fail with
 * an error, within bounded memory (no declared count is believed), and
 * what loads must voxelize at a small depth (fuzz_mesh.h). */
#include <cstdint>

#include "fuzz_input_file.h"
#include "fuzz_mesh.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
    const char *path = fuzz_input_file("ply", ".ply", data, size);
    if (!path) return 0;
    fuzz_mesh_load_and_voxelize(path, false);
    return 0;
}
