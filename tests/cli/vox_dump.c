/*
 * vox_dump - print the voxels the .vox importer produces, as the reference
 * that `svdag build` + `svdag extract` must reproduce.
 *
 *   vox_dump FILE.vox [--world]
 *
 * One "x y z r g b" line per voxel position. Coordinates are shifted by the
 * bounding-box minimum (the grid `svdag build` makes; what `svdag extract
 * --grid` prints) unless --world, which keeps the importer's coordinates
 * (what plain `svdag extract` prints). Positions given more than once keep
 * the color of the last one, the builder's rule for duplicates; so the
 * comparison does not depend on whether the importer merged them already.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "svdag_vox.h"

/* qsort has no user pointer. */
static const svdag_vox_scene *sort_scene;

/* Position first, then emission order, so the last duplicate sorts last. */
static int compare_voxels(const void *a, const void *b) {
    size_t i = *(const size_t *)a, j = *(const size_t *)b;
    const svdag_vox_scene *s = sort_scene;
    if (s->x[i] != s->x[j]) return s->x[i] < s->x[j] ? -1 : 1;
    if (s->y[i] != s->y[j]) return s->y[i] < s->y[j] ? -1 : 1;
    if (s->z[i] != s->z[j]) return s->z[i] < s->z[j] ? -1 : 1;
    return i < j ? -1 : (i > j ? 1 : 0);
}

int main(int argc, char **argv) {
    svdag_error message_error;
    char *message = message_error.message;
    svdag_vox_scene *scene = NULL;
    svdag_result result;
    size_t *order;
    int world = argc > 2 && strcmp(argv[2], "--world") == 0;
    int32_t shift[3] = {0, 0, 0};

    if (argc < 2 || argc > 3 || (argc == 3 && !world)) {
        fprintf(stderr, "usage: vox_dump FILE.vox [--world]\n");
        return 1;
    }
    result = svdag_vox_load_file(argv[1], NULL, &scene, &message_error);
    if (result != SVDAG_OK) {
        fprintf(stderr, "vox_dump: %s: %s: %s\n", argv[1], svdag_result_string(result), message);
        return 3;
    }
    order = malloc((scene->voxel_count ? scene->voxel_count : 1) * sizeof *order);
    if (!order) {
        svdag_vox_scene_destroy(scene);
        fprintf(stderr, "vox_dump: out of memory\n");
        return 4;
    }
    for (size_t i = 0; i < scene->voxel_count; ++i) order[i] = i;
    sort_scene = scene;
    qsort(order, scene->voxel_count, sizeof *order, compare_voxels);
    if (!world) memcpy(shift, scene->bbox_min, sizeof shift);
    for (size_t k = 0; k < scene->voxel_count; ++k) {
        size_t i = order[k];
        /* Only the last of a run of equal positions is printed. */
        if (k + 1 < scene->voxel_count) {
            size_t next = order[k + 1];
            if (scene->x[next] == scene->x[i] && scene->y[next] == scene->y[i] &&
                scene->z[next] == scene->z[i])
                continue;
        }
        printf("%ld %ld %ld %u %u %u\n", (long)scene->x[i] - shift[0], (long)scene->y[i] - shift[1],
               (long)scene->z[i] - shift[2], (unsigned)scene->r[i], (unsigned)scene->g[i],
               (unsigned)scene->b[i]);
    }
    free(order);
    svdag_vox_scene_destroy(scene);
    return fflush(stdout) == 0 ? 0 : 2;
}
