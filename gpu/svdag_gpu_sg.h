/*
 * svdag_gpu_sg.h - evaluation of spherical-Gaussian lobes (shaders/svdag_sg.h)
 * on the GPU: the compute shader svdag_sg_eval.comp over a buffer of stream
 * elements, through the runner's programs (svdag_gpu_program_*).
 */
#ifndef SVDAG_GPU_SG_H
#define SVDAG_GPU_SG_H

#include <stddef.h>
#include <stdint.h>

#include "svdag_gpu.h"

/* A query (32 bytes, the shader's SgQuery): element index, unit direction,
 * and for the environment term the pre-convolved environment's RGB. */
typedef struct svdag_gpu_sg_query {
    uint32_t element;
    float direction[3];
    float environment[3];
    uint32_t pad;
} svdag_gpu_sg_query;

#define SVDAG_GPU_SG_EVAL 0u     /* svdag_sg_eval: sum of the lobes */
#define SVDAG_GPU_SG_ENV_TERM 1u /* svdag_sg_env_term: visibility x environment */

typedef struct svdag_gpu_sg svdag_gpu_sg;

svdag_result svdag_gpu_sg_create(svdag_gpu *gpu, svdag_gpu_sg **out_sg);
void svdag_gpu_sg_destroy(svdag_gpu_sg *sg);

/* Evaluates count queries over the elements in `elements` (stride bytes
 * each, lobe_count lobes of `encoding`); out receives 4 floats a query
 * (r, g, b, 0). *out_seconds (may be NULL): time of the dispatches. */
svdag_result svdag_gpu_sg_run(svdag_gpu_sg *sg, const svdag_gpu_buffer *elements, uint32_t stride,
                              uint32_t lobe_count, uint32_t encoding, uint32_t mode,
                              const svdag_gpu_sg_query *queries, size_t count, float *out,
                              double *out_seconds);

#endif
