/*
 * bench_vdb_convert - the time of svdag_vdb_to_svdag (the OpenVDB
 * converter's library call: OpenVDB's read of the file, voxel selection,
 * DAG build, write) in this process, for bench_openvdb's "convert / read"
 * column: measured in-process like OpenVDB's own read it is compared with,
 * after a warm-up that initializes OpenVDB and brings the file into the
 * page cache. A separate program because linking svdag_openvdb into one
 * that compiles OpenVDB's templates itself breaks openvdb::initialize().
 *
 *   bench_vdb_convert IN.vdb OUT.svdag GRID THREADS REPEATS
 *       prints the best time in seconds; GRID "" for the first grid.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "svdag_openvdb.h"

static double now(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + (double)t.tv_nsec * 1e-9;
}

int main(int argc, char **argv) {
    svdag_vdb_to_svdag_options o;
    svdag_vdb_grid_list *list = NULL;
    svdag_error error;
    double best = 1e30;
    int repeats;
    if (argc != 6) {
        fprintf(stderr, "usage: bench_vdb_convert IN.vdb OUT.svdag GRID THREADS REPEATS\n");
        return 2;
    }
    svdag_vdb_to_svdag_options_init(&o);
    o.grid_name = argv[3][0] ? argv[3] : NULL;
    o.thread_count = (uint32_t)atoi(argv[4]);
    o.attribute = SVDAG_VDB_ATTRIBUTE_NONE; /* topology, as the mask grids compared */
    o.max_memory = UINT64_MAX;
    repeats = atoi(argv[5]);
    if (svdag_vdb_list_grids(argv[1], &list, &error) != SVDAG_OK) {
        fprintf(stderr, "bench_vdb_convert: %s\n", error.message);
        return 1;
    }
    svdag_vdb_grid_list_destroy(list);
    for (int r = 0; r < repeats; ++r) {
        double t0 = now();
        if (svdag_vdb_to_svdag(argv[1], argv[2], &o, NULL, &error) != SVDAG_OK) {
            fprintf(stderr, "bench_vdb_convert: %s\n", error.message);
            return 1;
        }
        if (now() - t0 < best) best = now() - t0;
    }
    printf("%.4f\n", best);
    return 0;
}
