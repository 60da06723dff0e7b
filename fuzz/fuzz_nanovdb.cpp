/* libFuzzer target for the NanoVDB parser of the OpenVDB converter: any
 * input must list and convert or fail with an error, within the memory
 * limit given (every size is bounded by the file and every node offset
 * checked before it is followed). */
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <string>

#include "fuzz_input_file.h"
#include "svdag_openvdb.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
    // NanoVDB input only: an OpenVDB file would be read by OpenVDB, which is
    // not what this target fuzzes (and which allocates what damaged sizes
    // say; see fuzz/README.md).
    if (size < 7 || (std::memcmp(data, "NanoVDB", 7) != 0)) return 0;
    const char *path = fuzz_input_file("nvdb", ".nvdb", data, size);
    if (!path) return 0;
    svdag_vdb_grid_list *list = nullptr;
    svdag_error error{};
    if (svdag_vdb_list_grids(path, &list, &error) == SVDAG_OK) {
        for (size_t g = 0; g < svdag_vdb_grid_list_count(list); ++g)
            if (!svdag_vdb_grid_list_get(list, g)->name) abort();
        svdag_vdb_grid_list_destroy(list);
    } else if (list || !error.message[0]) {
        abort();
    }
    std::string out = std::string(path) + ".svdag";
    svdag_vdb_to_svdag_options o;
    svdag_vdb_to_svdag_options_init(&o);
    o.max_memory = 256u << 20;
    o.grid_index = size ? data[size - 1] % 3 : 0;
    o.grid_by_index = 1;
    o.voxels = svdag_vdb_voxel_mode(size > 1 ? data[size - 2] % 4 : 0);
    if (svdag_vdb_nanovdb_to_svdag(path, out.c_str(), &o, nullptr, &error) != SVDAG_OK &&
        !error.message[0])
        abort();
    std::remove(out.c_str());
    return 0;
}
