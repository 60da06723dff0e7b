/* libFuzzer target for the .vox importer: any input must load or fail
 * cleanly, and a scene that loads must build into a DAG that the reader
 * accepts with every voxel present. Voxel counts are capped so one input
 * cannot take the run's whole time budget. */
#include "svdag.h"
#include "svdag_vox.h"

#include <stdint.h>
#include <stdlib.h>
#include <string.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
    svdag_vox_options vo;
    svdag_vox_options_init(&vo);
    vo.max_voxels = 1u << 18;
    vo.max_instances = 1u << 12;
    svdag_vox_scene *scene = NULL;
    svdag_error err_error;
    if (svdag_vox_load_memory(data, size, &vo, &scene, &err_error) != SVDAG_OK) return 0;
    size_t n = scene->voxel_count;
    uint32_t *xyz = malloc((n ? n : 1) * 12);
    uint8_t *rgba = malloc((n ? n : 1) * 4);
    if (!xyz || !rgba || svdag_vox_scene_pack(scene, xyz, rgba) != SVDAG_OK) abort();
    uint32_t extent = 0;
    for (size_t i = 0; i < 3 * n; i++) extent = xyz[i] > extent ? xyz[i] : extent;
    uint32_t depth = 2;
    while (depth < 21 && (1u << depth) <= extent) depth++;
    svdag_builder_options o = {.struct_size = sizeof o};
    o.depth = depth;
    o.attribute.channel_count = 4;
    svdag_builder *b = NULL;
    void *file = NULL;
    size_t file_size = 0;
    if (svdag_builder_create(&o, &b) != SVDAG_OK) abort();
    if (svdag_builder_add_voxels(b, 0, xyz, rgba, n) != SVDAG_OK) abort();
    if (svdag_builder_write_memory(b, NULL, &file, &file_size, NULL) != SVDAG_OK) abort();
    svdag_reader *r = NULL;
    if (svdag_reader_open_memory(file, file_size, NULL, &r, NULL) != SVDAG_OK) abort();
    svdag_info info = {.struct_size = sizeof info};
    svdag_reader_info(r, &info);
    if (info.voxel_count != n) abort(); /* the importer merges overlaps already */
    for (size_t i = 0; i < n; i += 1 + n / 64) {
        uint8_t found = 0;
        svdag_reader_contains(r, 0, xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2], &found);
        if (!found) abort();
    }
    svdag_reader_close(r);
    free(file);
    svdag_builder_destroy(b);
    svdag_vox_scene_destroy(scene);
    free(xyz);
    free(rgba);
    return 0;
}
