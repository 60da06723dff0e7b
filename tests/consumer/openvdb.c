/* svdag::openvdb from the install: writes a small colored DAG, converts it
 * to a .vdb with OpenVDB, lists the grids of that file and converts it back,
 * with the same voxels (zstd-compressed, through the options structs). */
#include "consumer_util.h"

#include <svdag_openvdb.h>

int main(void) {
    char folder[512], dag[600], vdb[600], back[600];
    if (consumer_scratch(folder, sizeof folder)) {
        perror("mkdtemp");
        return 1;
    }
    snprintf(dag, sizeof dag, "%s/voxels.svdag", folder);
    snprintf(vdb, sizeof vdb, "%s/voxels.vdb", folder);
    snprintf(back, sizeof back, "%s/back.svdag", folder);

    svdag_builder *builder = NULL;
    svdag_error error = {0};
    svdag_result result = consumer_builder(&builder);
    if (result == SVDAG_OK) { result = svdag_builder_write_file(builder, NULL, dag, &error); }
    svdag_builder_destroy(builder);
    int failed = result != SVDAG_OK && consumer_report("writing the DAG", result, &error);
    if (!failed) {
        result = svdag_vdb_from_svdag_file(dag, vdb, NULL, NULL, &error);
        failed = result != SVDAG_OK && consumer_report("svdag_vdb_from_svdag_file", result, &error);
    }
    size_t grids = 0;
    if (!failed) {
        svdag_vdb_grid_list *list = NULL;
        result = svdag_vdb_list_grids(vdb, &list, &error);
        failed = result != SVDAG_OK && consumer_report("svdag_vdb_list_grids", result, &error);
        grids = failed ? 0 : svdag_vdb_grid_list_count(list);
        for (size_t i = 0; i < grids; ++i) {
            const svdag_vdb_grid_info *grid = svdag_vdb_grid_list_get(list, i);
            printf("  grid %zu: %s (%s), %llu active voxels\n", i, grid->name, grid->type,
                   (unsigned long long)grid->active_voxel_count);
        }
        svdag_vdb_grid_list_destroy(list);
        if (!failed && grids == 0) {
            fprintf(stderr, "the .vdb holds no grid\n");
            failed = 1;
        }
    }
    if (!failed) {
        /* Sized by the installed header's init; libsvdag's own write
         * options by pointer. */
        svdag_vdb_to_svdag_options options;
        svdag_vdb_to_svdag_options_init(&options);
        svdag_write_options write = {.struct_size = sizeof write, .codec = SVDAG_CODEC_ZSTD};
        options.write = &write;
        result = svdag_vdb_to_svdag(vdb, back, &options, NULL, &error);
        failed = result != SVDAG_OK && consumer_report("svdag_vdb_to_svdag", result, &error);
    }
    long long voxels = failed ? -1 : consumer_file_voxels(back);
    if (!failed && voxels != CONSUMER_VOXELS) {
        fprintf(stderr, "the round trip gave %lld voxels, not %u\n", voxels, CONSUMER_VOXELS);
        failed = 1;
    }
    remove(back);
    remove(vdb);
    remove(dag);
    rmdir(folder);
    printf("svdag openvdb consumer (OpenVDB %s): %s\n", svdag_vdb_openvdb_version(),
           failed ? "FAILED" : "ok");
    return failed;
}
