/*
 * scene_check - checks the procedural scene generator against its contract
 * (tools/scene_procedural.h) at small depths. Exits 0 when every check
 * passes, 1 otherwise; suitable for registration as a test.
 *
 *   scene_check [MAX_DEPTH]     (default 8; depths 4..MAX_DEPTH are checked)
 *
 * Checks, per depth:
 *   - the octree traversal emits exactly the voxels (and colors) that the
 *     per-voxel oracle procedural_scene_voxel accepts, over the whole grid;
 *   - the output is in strictly increasing Morton order (no duplicates);
 *   - 1 and 3 threads give identical output;
 *   - watertightness: a 26-connected flood fill of the empty voxels from the
 *     grid's faces never reaches the voxel of a shape's interior point.
 */
#include "scene_procedural.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static int failures;

static void fail(uint32_t depth, const char *what) {
    fprintf(stderr, "scene_check: depth %u: %s\n", depth, what);
    ++failures;
}

static uint64_t morton(uint32_t x, uint32_t y, uint32_t z) {
    uint64_t code = 0;
    for (uint32_t bit = 0; bit < 21; ++bit) {
        code |= (uint64_t)((x >> bit) & 1u) << (3 * bit);
        code |= (uint64_t)((y >> bit) & 1u) << (3 * bit + 1);
        code |= (uint64_t)((z >> bit) & 1u) << (3 * bit + 2);
    }
    return code;
}

static size_t linear(uint32_t depth, uint32_t x, uint32_t y, uint32_t z) {
    return ((size_t)z << (2 * depth)) | ((size_t)y << depth) | x;
}

static void check_against_oracle(uint32_t depth, const procedural_scene_voxels *v) {
    size_t side = (size_t)1 << depth;
    uint8_t *set = calloc(side * side * side, 1);
    size_t oracle_count = 0;
    if (!set) {
        fail(depth, "out of memory");
        return;
    }
    for (size_t i = 0; i < v->count; ++i) {
        const uint32_t *p = v->xyz + 3 * i;
        uint8_t rgb[3];
        if (i > 0 && morton(p[0], p[1], p[2]) <= morton(p[-3], p[-2], p[-1])) {
            fail(depth, "output not in strictly increasing Morton order");
            break;
        }
        set[linear(depth, p[0], p[1], p[2])] = 1;
        if (!procedural_scene_voxel(depth, p[0], p[1], p[2], rgb)) {
            fail(depth, "traversal emitted a voxel the oracle rejects");
            break;
        }
        if (memcmp(rgb, v->rgb + 3 * i, 3) != 0) {
            fail(depth, "traversal color differs from the oracle color");
            break;
        }
    }
    for (uint32_t z = 0; z < side; ++z)
        for (uint32_t y = 0; y < side; ++y)
            for (uint32_t x = 0; x < side; ++x) {
                int accepted = procedural_scene_voxel(depth, x, y, z, NULL);
                oracle_count += (size_t)accepted;
                if (accepted && !set[linear(depth, x, y, z)]) {
                    fail(depth, "traversal missed a voxel the oracle accepts");
                    x = y = z = (uint32_t)side;
                }
            }
    if (oracle_count != v->count) fail(depth, "voxel count differs from the oracle");
    free(set);
}

static void check_threads(uint32_t depth, const procedural_scene_voxels *reference) {
    procedural_scene_options options = {depth, 3, 0};
    procedural_scene_voxels v = {0};
    if (procedural_scene_generate(&options, &v) != PROCEDURAL_SCENE_OK)
        fail(depth, "3-thread generation failed");
    else if (v.count != reference->count ||
             memcmp(v.xyz, reference->xyz, v.count * 3 * sizeof *v.xyz) != 0 ||
             memcmp(v.rgb, reference->rgb, v.count * 3) != 0)
        fail(depth, "3 threads give a different output than 1 thread");
    procedural_scene_voxels_free(&v);
}

static void check_watertight(uint32_t depth, const procedural_scene_voxels *v) {
    size_t side = (size_t)1 << depth, total = side * side * side, head = 0, tail = 0;
    uint8_t *state = calloc(total, 1); /* 0 empty, 1 set, 2 reached */
    uint32_t *queue = malloc(total * sizeof *queue);
    double points[3 * 64];
    size_t point_count = procedural_scene_interior_points(points, 64), checked = 0;
    if (!state || !queue) {
        fail(depth, "out of memory");
        free(state);
        free(queue);
        return;
    }
    for (size_t i = 0; i < v->count; ++i)
        state[linear(depth, v->xyz[3 * i], v->xyz[3 * i + 1], v->xyz[3 * i + 2])] = 1;
    /* Outside is every empty voxel connected to the grid's faces. */
    for (uint32_t z = 0; z < side; ++z)
        for (uint32_t y = 0; y < side; ++y)
            for (uint32_t x = 0; x < side; ++x) {
                size_t n = linear(depth, x, y, z);
                int on_face =
                    x == 0 || y == 0 || z == 0 || x == side - 1 || y == side - 1 || z == side - 1;
                if (on_face && state[n] == 0) {
                    state[n] = 2;
                    queue[tail++] = (uint32_t)n;
                }
            }
    while (head < tail) {
        uint32_t cell = queue[head++];
        int x = (int)(cell & (side - 1)), y = (int)((cell >> depth) & (side - 1)),
            z = (int)(cell >> (2 * depth));
        for (int dz = -1; dz <= 1; ++dz)
            for (int dy = -1; dy <= 1; ++dy)
                for (int dx = -1; dx <= 1; ++dx) {
                    int nx = x + dx, ny = y + dy, nz = z + dz;
                    size_t n;
                    if (nx < 0 || ny < 0 || nz < 0 || nx >= (int)side || ny >= (int)side ||
                        nz >= (int)side)
                        continue;
                    n = linear(depth, (uint32_t)nx, (uint32_t)ny, (uint32_t)nz);
                    if (state[n] == 0) {
                        state[n] = 2;
                        queue[tail++] = (uint32_t)n;
                    }
                }
    }
    for (size_t i = 0; i < point_count; ++i) {
        uint32_t c[3];
        for (int a = 0; a < 3; ++a) c[a] = (uint32_t)(points[3 * i + a] * (double)side);
        switch (state[linear(depth, c[0], c[1], c[2])]) {
        case 2: fail(depth, "an interior point is reachable from outside: the shell leaks"); break;
        case 0: ++checked; break;
        default: break; /* the interior point's voxel is on the shell itself */
        }
    }
    if (depth >= 7 && checked == 0) fail(depth, "no interior point had an empty voxel to check");
    printf("scene_check depth=%u voxels=%zu interior_points_checked=%zu of %zu\n", depth, v->count,
           checked, point_count);
    free(state);
    free(queue);
}

int main(int argc, char **argv) {
    uint32_t max_depth = 8;
    if (argc > 1) max_depth = (uint32_t)strtoul(argv[1], NULL, 10);
    if (max_depth < PROCEDURAL_SCENE_MIN_DEPTH || max_depth > 9) {
        fprintf(stderr, "usage: scene_check [MAX_DEPTH 4..9]\n");
        return 2;
    }
    for (uint32_t depth = PROCEDURAL_SCENE_MIN_DEPTH; depth <= max_depth; ++depth) {
        procedural_scene_options options = {depth, 1, 0};
        procedural_scene_voxels v = {0};
        if (procedural_scene_generate(&options, &v) != PROCEDURAL_SCENE_OK) {
            fail(depth, "generation failed");
            continue;
        }
        check_against_oracle(depth, &v);
        check_threads(depth, &v);
        check_watertight(depth, &v);
        procedural_scene_voxels_free(&v);
    }
    if (failures) {
        fprintf(stderr, "scene_check: %d failure(s)\n", failures);
        return 1;
    }
    printf("scene_check: all checks passed\n");
    return 0;
}
