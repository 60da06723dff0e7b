/*
 * bench_sg_gpu - evaluation throughput of spherical-Gaussian lobes
 * (shaders/svdag_sg.h): the C build on one core against the GLSL build on
 * the Vulkan device the environment selects (lavapipe unless a GPU is
 * pinned), the same queries in the same run. On lavapipe the figure is a
 * ratio of two CPU implementations; absolute GPU throughput needs a GPU.
 *
 * usage: bench_sg_gpu [--queries N] [--lobes K] [--elements M]
 * One line: "bench_sg_gpu lobes=K encoding=E queries=N c_mqps=.. gpu_mqps=.. ratio=.. device=..."
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "svdag_gpu.h"
#include "svdag_gpu_sg.h"
#include "svdag_sg_pipeline.h"

static double now(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + (double)t.tv_nsec * 1e-9;
}

static uint64_t state = 1;
static double uniform(void) {
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    return (double)(state >> 11) * (1.0 / 9007199254740992.0);
}
static void direction(float d[3]) {
    double z = 2 * uniform() - 1, phi = 6.283185307 * uniform(), r = sqrt(1 - z * z);
    d[0] = (float)(r * cos(phi));
    d[1] = (float)(r * sin(phi));
    d[2] = (float)z;
}

int main(int argc, char **argv) {
    uint32_t queries = 4u << 20, lobes = 8, elements = 1u << 16;
    for (int i = 1; i + 1 < argc; i += 2) {
        if (!strcmp(argv[i], "--queries"))
            queries = (uint32_t)atoi(argv[i + 1]);
        else if (!strcmp(argv[i], "--lobes"))
            lobes = (uint32_t)atoi(argv[i + 1]);
        else if (!strcmp(argv[i], "--elements"))
            elements = (uint32_t)atoi(argv[i + 1]);
        else {
            fprintf(stderr, "usage: bench_sg_gpu [--queries N] [--lobes K] [--elements M]\n");
            return 2;
        }
    }
    uint32_t encoding = SVDAG_SG_ENCODING_RGB8,
             stride = lobes * svdag_sg_encoding_lobe_bytes(encoding);
    uint8_t *data = malloc((size_t)elements * stride);
    for (uint32_t e = 0; e < elements; e++)
        for (uint32_t k = 0; k < lobes; k++) {
            svdag_sg_lobe_value l;
            direction(l.axis);
            l.sharpness = (float)exp2(6 * uniform());
            for (int c = 0; c < 3; c++) l.amplitude[c] = (float)uniform();
            svdag_sg_encode_lobe(encoding, &l, data + (size_t)e * stride + k * 8);
        }
    svdag_gpu_sg_query *q = malloc((size_t)queries * sizeof *q);
    for (uint32_t i = 0; i < queries; i++) {
        /* Neighbouring queries read nearby elements, as pixels of a render do. */
        q[i].element = (uint32_t)((uint64_t)i * elements / queries);
        direction(q[i].direction);
        q[i].environment[0] = q[i].environment[1] = q[i].environment[2] = 1;
        q[i].pad = 0;
    }
    float *out_c = malloc((size_t)queries * 4 * sizeof *out_c),
          *out_g = malloc((size_t)queries * 4 * sizeof *out_g);
    double t0 = now();
    for (uint32_t i = 0; i < queries; i++)
        svdag_sg_eval_element(encoding, data + (size_t)q[i].element * stride, lobes, q[i].direction,
                              out_c + 4 * i);
    double c_seconds = now() - t0;

    svdag_gpu_options o;
    svdag_gpu_options_init(&o);
    char message[512];
    svdag_gpu *gpu = NULL;
    if (svdag_gpu_create(&o, &gpu, message, sizeof message)) {
        printf("bench_sg_gpu lobes=%u encoding=rgb8 queries=%u c_mqps=%.2f gpu=none (%s)\n", lobes,
               queries, queries / c_seconds * 1e-6, message);
        return 0;
    }
    svdag_gpu_buffer *buffer = NULL;
    svdag_gpu_sg *sg = NULL;
    svdag_gpu_upload(gpu, data, (uint64_t)elements * stride, &buffer);
    svdag_gpu_sg_create(gpu, &sg);
    double warm = 0, gpu_seconds = 0;
    svdag_gpu_sg_run(sg, buffer, stride, lobes, encoding, SVDAG_GPU_SG_EVAL, q, 65536, out_g,
                     &warm);
    double w0 = now();
    svdag_gpu_sg_run(sg, buffer, stride, lobes, encoding, SVDAG_GPU_SG_EVAL, q, queries, out_g,
                     &gpu_seconds);
    double gpu_wall = now() - w0;
    double worst = 0;
    for (uint32_t i = 0; i < queries * 4; i++) {
        double d = fabs((double)out_c[i] - out_g[i]);
        if (d > worst) worst = d;
    }
    printf(
        "bench_sg_gpu lobes=%u encoding=rgb8 queries=%u c_seconds=%.3f c_mqps=%.2f "
        "gpu_dispatch_seconds=%.3f "
        "gpu_mqps=%.2f gpu_wall_seconds=%.3f gpu_over_c=%.2f max_difference=%.3g device=\"%s\"\n",
        lobes, queries, c_seconds, queries / c_seconds * 1e-6, gpu_seconds,
        queries / gpu_seconds * 1e-6, gpu_wall, c_seconds / gpu_seconds, worst,
        svdag_gpu_device_name(gpu));
    svdag_gpu_sg_destroy(sg);
    svdag_gpu_buffer_destroy(buffer);
    svdag_gpu_destroy(gpu);
    free(data);
    free(q);
    free(out_c);
    free(out_g);
    return 0;
}
