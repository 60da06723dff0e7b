/* A .vox model read into voxels (testing_vox.h): the tests that take the
 * shared models through the library share this one reading. */
#include "svdag_vox.h"
#include "testing_vox.h"

#include <stdlib.h>
#include <string.h>

int test_vox_voxels(const char *path, uint32_t **out_xyz, uint8_t **out_rgb, size_t *out_n,
                    uint32_t *out_depth) {
    svdag_vox_scene *scene = NULL;
    svdag_error err;
    if (svdag_vox_load_file(path, NULL, &scene, &err) != 0 || !scene->voxel_count) {
        svdag_vox_scene_destroy(scene);
        return 0;
    }
    size_t n = scene->voxel_count;
    uint32_t *xyz = malloc(12 * n);
    uint8_t *rgba = malloc(4 * n), *rgb = malloc(3 * n);
    svdag_vox_scene_pack(scene, xyz, rgba);
    for (size_t i = 0; i < n; i++) memcpy(rgb + 3 * i, rgba + 4 * i, 3);
    uint32_t extent = 0;
    for (int a = 0; a < 3; a++) {
        uint32_t e = (uint32_t)(scene->bbox_max[a] - scene->bbox_min[a] + 1);
        if (e > extent) extent = e;
    }
    uint32_t depth = 2;
    while ((1u << depth) < extent) depth++;
    free(rgba);
    svdag_vox_scene_destroy(scene);
    *out_xyz = xyz;
    *out_rgb = rgb;
    *out_n = n;
    *out_depth = depth;
    return 1;
}
