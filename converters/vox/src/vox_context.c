/* Error messages and memory for one load call. */
#include "vox_internal.h"

#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static void *default_alloc(void *user, size_t size) {
    (void)user;
    return malloc(size);
}

static void default_free(void *user, void *ptr, size_t size) {
    (void)user;
    (void)size;
    free(ptr);
}

void vox_context_init(vox_context *ctx, const svdag_vox_options *opts, svdag_error *error) {
    memset(ctx, 0, sizeof(*ctx));
    /* A half-set allocator (alloc without free) cannot be used safely, so
     * both callbacks must be given for either to count. */
    if (opts && opts->allocator.alloc && opts->allocator.free) {
        ctx->allocator = opts->allocator;
    } else {
        ctx->allocator.alloc = default_alloc;
        ctx->allocator.free = default_free;
        ctx->allocator.user = NULL;
    }
    if (error) {
        memset(error, 0, sizeof *error);
        error->offset = UINT64_MAX;
        ctx->err = error->message;
        ctx->err_size = sizeof error->message;
    }
}

svdag_result vox_fail(vox_context *ctx, svdag_result result, const char *fmt, ...) {
    if (ctx->err && ctx->err_size > 0) {
        va_list args;
        va_start(args, fmt);
        vsnprintf(ctx->err, ctx->err_size, fmt, args);
        va_end(args);
    }
    return result;
}

void *vox_alloc(vox_context *ctx, size_t size) {
    if (size == 0) return NULL;
    return ctx->allocator.alloc(ctx->allocator.user, size);
}

void *vox_alloc_array(vox_context *ctx, size_t count, size_t elem_size) {
    if (elem_size != 0 && count > SIZE_MAX / elem_size) return NULL;
    return vox_alloc(ctx, count * elem_size);
}

void vox_free(vox_context *ctx, void *ptr, size_t size) {
    if (ptr) ctx->allocator.free(ctx->allocator.user, ptr, size);
}

void vox_vec_init(vox_vec *vec, size_t elem_size) {
    vec->data = NULL;
    vec->count = 0;
    vec->capacity = 0;
    vec->elem_size = elem_size;
}

svdag_result vox_vec_push(vox_context *ctx, vox_vec *vec, void **out_elem) {
    if (vec->count == vec->capacity) {
        size_t new_capacity = vec->capacity ? vec->capacity * 2 : 16;
        if (new_capacity < vec->capacity || new_capacity > SIZE_MAX / vec->elem_size)
            return vox_fail(ctx, SVDAG_ERR_OUT_OF_MEMORY, "array of %zu elements too large",
                            vec->capacity);
        uint8_t *grown = vox_alloc_array(ctx, new_capacity, vec->elem_size);
        if (!grown)
            return vox_fail(ctx, SVDAG_ERR_OUT_OF_MEMORY,
                            "out of memory growing an array to %zu elements", new_capacity);
        if (vec->count) memcpy(grown, vec->data, vec->count * vec->elem_size);
        vox_free(ctx, vec->data, vec->capacity * vec->elem_size);
        vec->data = grown;
        vec->capacity = new_capacity;
    }
    uint8_t *elem = (uint8_t *)vec->data + vec->count * vec->elem_size;
    memset(elem, 0, vec->elem_size);
    vec->count++;
    *out_elem = elem;
    return SVDAG_OK;
}

void vox_vec_release(vox_context *ctx, vox_vec *vec) {
    vox_free(ctx, vec->data, vec->capacity * vec->elem_size);
    vec->data = NULL;
    vec->count = 0;
    vec->capacity = 0;
}
