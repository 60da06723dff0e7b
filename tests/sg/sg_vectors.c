/* Writes evaluation vectors of shaders/svdag_sg.h for the independent
 * Python model (check_sg_model.py): per case the encoding, the lobe count,
 * the element bytes in hex, and queries with their direction, an
 * environment value and the C results (evaluation and environment term).
 * Usage: sg_vectors OUT.json [CASES] */
#include <math.h>

#include "sg_test_lobes.h"
#include "svdag_sg_pipeline.h"
#include "svdag_testing.h"

int test_failures;

int main(int argc, char **argv) {
    if (argc < 2) {
        fprintf(stderr, "usage: sg_vectors OUT.json [CASES]\n");
        return 1;
    }
    int cases = argc > 2 ? atoi(argv[2]) : 300;
    FILE *f = fopen(argv[1], "w");
    if (!f) {
        perror(argv[1]);
        return 2;
    }
    uint64_t state = 424242;
    const uint32_t encodings[3] = {SVDAG_SG_ENCODING_RGB8, SVDAG_SG_ENCODING_RGB12,
                                   SVDAG_SG_ENCODING_MONO8};
    fprintf(f, "{\"tolerance\": 1e-4, \"cases\": [\n");
    for (int i = 0; i < cases; i++) {
        uint32_t encoding = encodings[i % 3], k = 1 + (uint32_t)(test_rand(&state) % 16);
        uint8_t element[16 * 12];
        uint32_t bytes = sg_test_element(&state, encoding, k, element);
        fprintf(f, "%s{\"encoding\": %u, \"lobes\": %u, \"element\": \"", i ? ",\n" : "", encoding,
                k);
        for (uint32_t b = 0; b < bytes; b++) fprintf(f, "%02x", element[b]);
        fprintf(f, "\", \"queries\": [");
        for (int q = 0; q < 8; q++) {
            float d[3], out[3], env[3];
            sg_test_direction(&state, d);
            for (int c = 0; c < 3; c++) env[c] = (float)(4 * sg_test_uniform(&state));
            svdag_sg_eval_element(encoding, element, k, d, out);
            float v = out[0] < 0 ? 0 : out[0] > 1 ? 1 : out[0];
            fprintf(f, "%s[%.9g, %.9g, %.9g, %.9g, %.9g, %.9g, %.9g, %.9g, %.9g, %.9g, %.9g, %.9g]",
                    q ? ", " : "", (double)d[0], (double)d[1], (double)d[2], (double)env[0],
                    (double)env[1], (double)env[2], (double)out[0], (double)out[1], (double)out[2],
                    (double)(v * env[0]), (double)(v * env[1]), (double)(v * env[2]));
        }
        fprintf(f, "]}");
    }
    fprintf(f, "\n]}\n");
    return fclose(f) == 0 ? 0 : 2;
}
