/* Writes the hand-made solid cube of file_patch.h: a valid file of a few
 * KB whose one part is full, 2^(3 depth) voxels (2^63 at depth 21), for the
 * tests of tools that expand a DAG (extract, convert to OpenVDB).
 *
 *   make_solid_cube DEPTH OUTPUT.svdag */
#include "file_patch.h"

#include <stdio.h>
#include <stdlib.h>

int main(int argc, char **argv) {
    size_t size = 0;
    uint8_t *data;
    FILE *out;
    long depth = argc == 3 ? strtol(argv[1], NULL, 10) : 0;
    if (depth < 3 || depth > 21) {
        fprintf(stderr, "usage: make_solid_cube DEPTH(3..21) OUTPUT.svdag\n");
        return 1;
    }
    data = patch_solid_cube((uint32_t)depth, 0, &size);
    out = data ? fopen(argv[2], "wb") : NULL;
    if (!out || fwrite(data, 1, size, out) != size || fclose(out) != 0) {
        fprintf(stderr, "make_solid_cube: cannot write %s\n", argv[2]);
        return 1;
    }
    free(data);
    return 0;
}
