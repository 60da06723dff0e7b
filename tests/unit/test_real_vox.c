/* The builder and every query against the brute-force reference on the
 * real colored voxel sets in ../shared/data/vox/, in each counter and
 * attribute mode. Skips (exit 77) when the shared data is absent. */
#include "testing_reference.h"
#include "svdag_vox.h"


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

static void check_vox_file(void *user, const char *path, const char *name) {
    (void)user;
    (void)name;
    files_checked += build_and_check(path, SVDAG_COUNTERS_PER_NODE, SVDAG_ATTRIBUTES_LEAF);
    build_and_check(path, SVDAG_COUNTERS_PER_POINTER, SVDAG_ATTRIBUTES_LOD);
    build_and_check(path, SVDAG_COUNTERS_NONE, SVDAG_ATTRIBUTES_LEAF);
}

static void every_shared_vox_file_matches_the_reference(void) {
    CHECK(test_for_each_file(SVDAG_SHARED_DATA "/vox", ".vox", check_vox_file, NULL) >= 1);
    CHECK(files_checked >= 1);
}

int main(int argc, char **argv) {
    int skip = test_skip_without_shared_data(SVDAG_SHARED_DATA "/vox");
    if (skip) return skip;
    static const test_case tests[] = {
        {"every_shared_vox_file_matches_the_reference",
         every_shared_vox_file_matches_the_reference},
    };
    return test_main(argc, argv, tests, sizeof tests / sizeof *tests);
}
