/* The builder and every query against the brute-force reference on the
 * real colored voxel sets in ../shared/data/vox/, in each counter and
 * attribute mode. Skips (exit 77) when the shared data is absent. */
#include "testing_reference.h"
#include "svdag_vox.h"

#include <dirent.h>

static int build_and_check(const char *path, svdag_counter_mode cm, svdag_attribute_mode am) {
    svdag_error err_error;
    char *err = err_error.message;
    svdag_vox_scene *scene = NULL;
    if (svdag_vox_load_file(path, NULL, &scene, &err_error) != SVDAG_OK) {
        fprintf(stderr, "%s: %s\n", path, err);
        test_failures++;
        return 0;
    }
    size_t n = scene->voxel_count;
    uint32_t *xyz = malloc((n ? n : 1) * 12);
    uint8_t *rgba = malloc((n ? n : 1) * 4);
    uint8_t *rgb = malloc((n ? n : 1) * 3);
    svdag_vox_scene_pack(scene, xyz, rgba);
    uint32_t extent = 0;
    for (size_t i = 0; i < 3 * n; i++) extent = xyz[i] > extent ? xyz[i] : extent;
    uint32_t depth = 2;
    while ((1u << depth) <= extent) depth++;
    for (size_t i = 0; i < n; i++) memcpy(rgb + 3 * i, rgba + 4 * i, 3);
    int with_rgb = cm != SVDAG_COUNTERS_NONE;
    size_t size = reference_build_and_check(xyz, rgb, n, depth, cm, am, with_rgb, 3);
    printf("     %s: %zu voxels, depth %u, counters %d, attributes %d, %zu bytes\n", path, n, depth,
           (int)cm, (int)am, size);
    svdag_vox_scene_destroy(scene);
    free(xyz);
    free(rgba);
    free(rgb);
    return 1;
}

static int files_checked;

static void every_shared_vox_file_matches_the_reference(void) {
    const char *dir_path = SVDAG_SHARED_DATA "/vox";
    DIR *dir = opendir(dir_path);
    if (!dir) return;
    struct dirent *e;
    while ((e = readdir(dir))) {
        size_t len = strlen(e->d_name);
        if (len < 5 || strcmp(e->d_name + len - 4, ".vox") != 0) continue;
        char path[1024];
        snprintf(path, sizeof path, "%s/%s", dir_path, e->d_name);
        files_checked += build_and_check(path, SVDAG_COUNTERS_PER_NODE, SVDAG_ATTRIBUTES_LEAF);
        build_and_check(path, SVDAG_COUNTERS_PER_POINTER, SVDAG_ATTRIBUTES_LOD);
        build_and_check(path, SVDAG_COUNTERS_NONE, SVDAG_ATTRIBUTES_LEAF);
    }
    closedir(dir);
    CHECK(files_checked >= 1);
}

int main(int argc, char **argv) {
    DIR *dir = opendir(SVDAG_SHARED_DATA "/vox");
    if (!dir) {
        printf("SKIP: %s/vox is absent (the shared test data sits beside the repository)\n",
               SVDAG_SHARED_DATA);
        return 77;
    }
    closedir(dir);
    static const test_case tests[] = {
        {"every_shared_vox_file_matches_the_reference",
         every_shared_vox_file_matches_the_reference},
    };
    return test_main(argc, argv, tests, sizeof tests / sizeof *tests);
}
