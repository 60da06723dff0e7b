/* The GLSL build of shaders/svdag_sg.h (svdag_sg_eval.comp through the GPU
 * runner) against its C build, on the device the environment pins
 * (lavapipe under CTest) with the validation layer on: every evaluation
 * and environment term within the tolerance of spec/sg-draft.md (SG-031),
 * and the layer reporting nothing. Exits 77 without a Vulkan device. */
#include <math.h>

#include "sg_test_lobes.h"
#include "svdag_gpu.h"
#include "svdag_gpu_sg.h"
#include "svdag_sg_pipeline.h"
#include "testing_vulkan.h"

static svdag_gpu *gpu;

/* SG-031: |result - exact| <= 1e-4 * sum of |amplitudes| of the element. */
static double element_scale(uint32_t encoding, const uint8_t *element, uint32_t k, int channel) {
    uint32_t lb = svdag_sg_encoding_lobe_bytes(encoding);
    double s = 0;
    for (uint32_t j = 0; j < k; j++) {
        svdag_sg_lobe_value l;
        svdag_sg_decode_lobe(encoding, element + j * lb, &l);
        s += fabs(l.amplitude[encoding == SVDAG_SG_ENCODING_MONO8 ? 0 : channel]);
    }
    return s;
}

static void run_encoding(svdag_gpu_sg *sg, uint32_t encoding, uint32_t mode) {
    enum {
        ELEMENTS = 512,
        QUERIES = 20000
    };
    uint64_t state = 1000 + encoding * 10 + mode;
    for (uint32_t k = 1; k <= 16; k += (k < 4 ? 1 : 4)) {
        uint32_t stride = k * svdag_sg_encoding_lobe_bytes(encoding);
        uint8_t *elements = calloc(ELEMENTS, stride);
        for (uint32_t e = 0; e < ELEMENTS; e++)
            sg_test_element(&state, encoding, k, elements + (size_t)e * stride);
        svdag_gpu_buffer *buffer = NULL;
        CHECK(svdag_gpu_upload(gpu, elements, (uint64_t)ELEMENTS * stride, &buffer) == SVDAG_OK);
        svdag_gpu_sg_query *q = calloc(QUERIES, sizeof *q);
        float *out = calloc(QUERIES, 4 * sizeof *out);
        for (uint32_t i = 0; i < QUERIES; i++) {
            q[i].element = (uint32_t)(test_rand(&state) % ELEMENTS);
            sg_test_direction(&state, q[i].direction);
            for (int c = 0; c < 3; c++) q[i].environment[c] = (float)(4 * sg_test_uniform(&state));
        }
        CHECK(svdag_gpu_sg_run(sg, buffer, stride, k, encoding, mode, q, QUERIES, out, NULL) ==
              SVDAG_OK);
        double worst = 0;
        for (uint32_t i = 0; i < QUERIES; i++) {
            const uint8_t *element = elements + (size_t)q[i].element * stride;
            float c_rgb[3];
            svdag_sg_eval_element(encoding, element, k, q[i].direction, c_rgb);
            if (mode == SVDAG_GPU_SG_ENV_TERM) {
                float v = c_rgb[0] < 0 ? 0 : c_rgb[0] > 1 ? 1 : c_rgb[0];
                for (int c = 0; c < 3; c++) c_rgb[c] = v * q[i].environment[c];
            }
            for (int c = 0; c < 3; c++) {
                double scale = element_scale(encoding, element, k, c);
                if (mode == SVDAG_GPU_SG_ENV_TERM) scale = q[i].environment[c];
                double err = fabs((double)out[i * 4 + c] - c_rgb[c]);
                double allowed = 1e-4 * scale + 1e-30;
                if (err / allowed > worst) worst = err / allowed;
                if (err > allowed) {
                    if (test_failures < 8)
                        fprintf(stderr,
                                "encoding %u, %u lobes, mode %u, query %u: GPU %.9g, C %.9g\n",
                                encoding, k, mode, i, (double)out[i * 4 + c], (double)c_rgb[c]);
                    test_failures++;
                }
            }
        }
        printf("  encoding %u, %2u lobes, mode %u: worst error %.3f of the tolerance\n", encoding,
               k, mode, worst);
        free(q);
        free(out);
        free(elements);
        svdag_gpu_buffer_destroy(buffer);
    }
}

static void glsl_evaluation_matches_c_for_every_encoding(void) {
    svdag_gpu_sg *sg = NULL;
    CHECK(svdag_gpu_sg_create(gpu, &sg) == SVDAG_OK);
    if (!sg) return;
    run_encoding(sg, SVDAG_SG_ENCODING_RGB8, SVDAG_GPU_SG_EVAL);
    run_encoding(sg, SVDAG_SG_ENCODING_RGB12, SVDAG_GPU_SG_EVAL);
    run_encoding(sg, SVDAG_SG_ENCODING_MONO8, SVDAG_GPU_SG_EVAL);
    svdag_gpu_sg_destroy(sg);
}

static void glsl_environment_term_matches_c(void) {
    svdag_gpu_sg *sg = NULL;
    CHECK(svdag_gpu_sg_create(gpu, &sg) == SVDAG_OK);
    if (!sg) return;
    run_encoding(sg, SVDAG_SG_ENCODING_MONO8, SVDAG_GPU_SG_ENV_TERM);
    svdag_gpu_sg_destroy(sg);
}

int main(int argc, char **argv) {
    static const test_case tests[] = {
        {"glsl_evaluation_matches_c_for_every_encoding",
         glsl_evaluation_matches_c_for_every_encoding},
        {"glsl_environment_term_matches_c", glsl_environment_term_matches_c},
    };
    return test_vulkan_main(argc, argv, tests, sizeof tests / sizeof *tests, &gpu);
}
