/*
 * bench_mesh_parts - what merging part DAGs saves (Dolonius et al. 2020,
 * published: a merged DAG 10-15% smaller than one DAG per part).
 *
 * usage: bench_mesh_parts MESH DEPTH [per-mesh|per-material]
 *
 * Voxelizes MESH per part (geometry only: the DAG does not depend on the
 * colors) and hands every part's voxels to two places at once: one builder
 * with all parts (the merged DAG, nodes shared across parts, aligned at the
 * leaf level) and one builder per part (separate DAGs). A third builder
 * gets the whole scene voxelized as one part, for reference. Prints one
 * line:
 *   bench_mesh_parts mesh=NAME depth=D parts=P voxels=N merged_bytes=B
 *     separate_bytes=B saving=PCT single_bytes=B
 * where *_bytes are the DAG's node and leaf words (svdag_build_stats).
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "svdag.h"
#include "svdag_mesh.h"

typedef struct sinks {
    svdag_builder *merged;
    svdag_builder **separate;
    svdag_result result;
} sinks;

static int to_both(void *user, uint32_t part, const uint32_t *xyz, const uint8_t *attributes,
                   size_t count) {
    sinks *s = user;
    (void)attributes;
    s->result = svdag_builder_add_voxels(s->merged, part, xyz, NULL, count);
    if (s->result == SVDAG_OK)
        s->result = svdag_builder_add_voxels(s->separate[part], 0, xyz, NULL, count);
    return s->result != SVDAG_OK;
}

static int to_one(void *user, uint32_t part, const uint32_t *xyz, const uint8_t *attributes,
                  size_t count) {
    (void)part;
    (void)attributes;
    return svdag_builder_add_voxels(user, 0, xyz, NULL, count) != SVDAG_OK;
}

static uint64_t dag_bytes(svdag_builder *b) {
    svdag_build_stats st = {.struct_size = sizeof st};
    if (svdag_builder_build(b) != SVDAG_OK || svdag_builder_stats(b, &st) != SVDAG_OK) return 0;
    return st.dag_bytes;
}

int main(int argc, char **argv) {
    svdag_mesh_scene *scene = NULL;
    svdag_error error;
    svdag_mesh_voxelize_options o;
    svdag_builder_options bo = {.struct_size = sizeof bo};
    svdag_mesh_stats stats;
    sinks s;
    uint32_t parts;
    uint64_t merged, separate = 0, single;
    svdag_builder *one = NULL;
    const char *name;
    if (argc < 3) {
        fprintf(stderr, "usage: bench_mesh_parts MESH DEPTH [per-mesh|per-material]\n");
        return 1;
    }
    memset(&error, 0, sizeof error);
    if (svdag_mesh_load(argv[1], NULL, &scene, &error) != SVDAG_OK) {
        fprintf(stderr, "bench_mesh_parts: %s\n", error.message);
        return 2;
    }
    svdag_mesh_voxelize_options_init(&o);
    o.depth = (uint32_t)atoi(argv[2]);
    o.parts = argc > 3 && strcmp(argv[3], "per-material") == 0 ? SVDAG_MESH_PARTS_PER_MATERIAL
                                                               : SVDAG_MESH_PARTS_PER_MESH;
    o.geometry_only = 1;
    parts = svdag_mesh_part_count(scene, o.parts);
    memset(&bo, 0, sizeof bo);
    bo.struct_size = sizeof bo;
    bo.depth = o.depth;
    bo.thread_count = 2;
    s.separate = calloc(parts, sizeof *s.separate);
    if (!s.separate || svdag_builder_create(&bo, &s.merged) != SVDAG_OK) return 4;
    for (uint32_t p = 0; p < parts; p++) {
        uint32_t index;
        if (svdag_builder_add_part(s.merged, o.depth, &index) != SVDAG_OK ||
            svdag_builder_create(&bo, &s.separate[p]) != SVDAG_OK)
            return 4;
    }
    s.result = SVDAG_OK;
    if (svdag_mesh_voxelize(scene, &o, to_both, &s, &stats, &error) != SVDAG_OK) {
        fprintf(stderr, "bench_mesh_parts: %s\n", error.message);
        return 4;
    }
    merged = dag_bytes(s.merged);
    for (uint32_t p = 0; p < parts; p++) {
        separate += dag_bytes(s.separate[p]);
        svdag_builder_destroy(s.separate[p]);
    }
    o.parts = SVDAG_MESH_PARTS_NONE;
    if (svdag_builder_create(&bo, &one) != SVDAG_OK ||
        svdag_mesh_voxelize(scene, &o, to_one, one, NULL, &error) != SVDAG_OK)
        return 4;
    single = dag_bytes(one);
    name = strrchr(argv[1], '/') ? strrchr(argv[1], '/') + 1 : argv[1];
    printf("bench_mesh_parts mesh=%s depth=%u parts=%u voxels=%llu merged_bytes=%llu "
           "separate_bytes=%llu saving=%.1f%% single_bytes=%llu\n",
           name, o.depth, parts, (unsigned long long)stats.voxel_count, (unsigned long long)merged,
           (unsigned long long)separate,
           separate ? 100.0 * (1.0 - (double)merged / (double)separate) : 0.0,
           (unsigned long long)single);
    svdag_builder_destroy(s.merged);
    svdag_builder_destroy(one);
    free(s.separate);
    svdag_mesh_scene_destroy(scene);
    return 0;
}
