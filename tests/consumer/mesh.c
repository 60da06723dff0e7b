/* svdag::mesh from the install: writes a small OBJ (a unit tetrahedron),
 * loads it through Assimp, voxelizes it at 32^3 with its material color
 * and reads the DAG back. */
#include "consumer_util.h"

#include <svdag_mesh.h>

static const char tetrahedron[] = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\n"
                                  "f 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n";

int main(void) {
    char folder[512], path[600];
    if (consumer_scratch(folder, sizeof folder)) {
        perror("mkdtemp");
        return 1;
    }
    snprintf(path, sizeof path, "%s/tetrahedron.obj", folder);
    FILE *file = fopen(path, "w");
    if (!file || fputs(tetrahedron, file) < 0 || fclose(file)) {
        perror(path);
        return 1;
    }

    svdag_mesh_scene *scene = NULL;
    svdag_error error = {0};
    svdag_result result = svdag_mesh_load(path, NULL, &scene, &error);
    int failed = result != SVDAG_OK && consumer_report("svdag_mesh_load", result, &error);
    svdag_builder *builder = NULL;
    if (!failed) {
        svdag_mesh_voxelize_options options;
        svdag_mesh_voxelize_options_init(&options);
        options.depth = 5;
        options.thread_count = 1;
        result = svdag_mesh_build(scene, &options, NULL, "tetrahedron.obj", &builder, NULL, &error);
        failed = result != SVDAG_OK && consumer_report("svdag_mesh_build", result, &error);
    }
    snprintf(path, sizeof path, "%s/tetrahedron.svdag", folder);
    if (!failed) {
        result = svdag_builder_write_file(builder, NULL, path, &error);
        failed = result != SVDAG_OK && consumer_report("svdag_builder_write_file", result, &error);
    }
    long long voxels = failed ? -1 : consumer_file_voxels(path);
    /* The four faces' voxels: more than the edges alone, less than the cube. */
    if (!failed && (voxels < 3 * 32 || voxels >= 32 * 32 * 32)) {
        fprintf(stderr, "the tetrahedron gave %lld voxels at 32^3\n", voxels);
        failed = 1;
    }
    svdag_builder_destroy(builder);
    svdag_mesh_scene_destroy(scene);
    remove(path);
    snprintf(path, sizeof path, "%s/tetrahedron.obj", folder);
    remove(path);
    rmdir(folder);
    printf("svdag mesh consumer: %s (%lld voxels)\n", failed ? "FAILED" : "ok", voxels);
    return failed;
}
