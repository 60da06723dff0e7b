/* svdag_gpu_sg.c - see svdag_gpu_sg.h. */
#include "svdag_gpu_sg.h"

#include <stdlib.h>
#include <string.h>

#include "spirv/svdag_sg_eval_comp.h"

enum {
    SG_LOCAL_SIZE = 64
};

struct svdag_gpu_sg {
    svdag_gpu *gpu;
    svdag_gpu_program *program;
};

/* The push constants of svdag_sg_eval.comp (std430, 44 bytes used). */
typedef struct sg_push {
    uint64_t elements;
    uint64_t queries;
    uint64_t results;
    uint32_t count;
    uint32_t lobe_count;
    uint32_t encoding;
    uint32_t stride;
    uint32_t mode;
    uint32_t pad;
} sg_push;

_Static_assert(sizeof(svdag_gpu_sg_query) == 32, "the shader's SgQuery is 32 bytes");

svdag_result svdag_gpu_sg_create(svdag_gpu *gpu, svdag_gpu_sg **out) {
    *out = NULL;
    svdag_gpu_sg *sg = calloc(1, sizeof *sg);
    if (!sg) return SVDAG_ERR_OUT_OF_MEMORY;
    sg->gpu = gpu;
    svdag_result s =
        svdag_gpu_program_create(gpu, svdag_sg_eval_comp, sizeof svdag_sg_eval_comp, &sg->program);
    if (s) {
        free(sg);
        return s;
    }
    *out = sg;
    return SVDAG_OK;
}

void svdag_gpu_sg_destroy(svdag_gpu_sg *sg) {
    if (!sg) return;
    svdag_gpu_program_destroy(sg->program);
    free(sg);
}

svdag_result svdag_gpu_sg_run(svdag_gpu_sg *sg, const svdag_gpu_buffer *elements, uint32_t stride,
                              uint32_t lobe_count, uint32_t encoding, uint32_t mode,
                              const svdag_gpu_sg_query *queries, size_t count, float *out,
                              double *out_seconds) {
    if (count == 0) return SVDAG_OK;
    svdag_gpu_buffer *q = NULL, *r = NULL;
    svdag_result s = svdag_gpu_upload(sg->gpu, queries, (uint64_t)count * sizeof *queries, &q);
    if (!s) s = svdag_gpu_buffer_create(sg->gpu, (uint64_t)count * 16, &r);
    uint64_t per = (uint64_t)svdag_gpu_max_groups_x(sg->gpu) * SG_LOCAL_SIZE;
    for (uint64_t done = 0; !s && done < count;) {
        uint64_t n = count - done < per ? count - done : per;
        sg_push push;
        memset(&push, 0, sizeof push);
        push.elements = svdag_gpu_buffer_address(elements);
        push.queries = svdag_gpu_buffer_address(q) + done * sizeof *queries;
        push.results = svdag_gpu_buffer_address(r) + done * 16;
        push.count = (uint32_t)n;
        push.lobe_count = lobe_count;
        push.encoding = encoding;
        push.stride = stride;
        push.mode = mode;
        s = svdag_gpu_program_dispatch(sg->program, &push, (uint32_t)sizeof push,
                                       (uint32_t)((n + SG_LOCAL_SIZE - 1) / SG_LOCAL_SIZE), 1,
                                       out_seconds);
        done += n;
    }
    if (!s) memcpy(out, svdag_gpu_buffer_map(r), count * 16);
    svdag_gpu_buffer_destroy(q);
    svdag_gpu_buffer_destroy(r);
    return s;
}
