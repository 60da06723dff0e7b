/* Prints the worked-example file of spec section 13 as `OFFSET: bytes`
 * lines, 16 bytes each, or writes it to the path given as argv[1]. The spec's
 * annotated dump was made from this output; splitting the lines at field
 * boundaries and annotating them is done by hand so that the annotation is
 * an independent reading of the spec. */
#include "worked_example.h"

#include <stdio.h>

int main(int argc, char **argv) {
    void *data = NULL;
    size_t size = 0;
    svdag_result r = worked_example_build(&data, &size);
    if (r) {
        fprintf(stderr, "make_worked_example: %s\n", svdag_result_string(r));
        return 1;
    }
    const unsigned char *p = data;
    int status = 0;
    if (argc > 1) {
        FILE *f = fopen(argv[1], "wb");
        if (!f || fwrite(p, 1, size, f) != size || fclose(f) != 0) {
            fprintf(stderr, "make_worked_example: cannot write %s\n", argv[1]);
            status = 2;
        }
    } else {
        for (size_t i = 0; i < size; i += 16) {
            printf("%04zx:", i);
            for (size_t k = i; k < i + 16 && k < size; k++) printf(" %02x", p[k]);
            printf("\n");
        }
    }
    svdag_buffer_free(NULL, data, size);
    return status;
}
