/* Public entry points: argument checks, limits, and the order of the steps
 * (chunks -> instances -> voxels). */
#include "vox_internal.h"

#include <errno.h>
#include <stdio.h>
#include <string.h>

#define DEFAULT_MAX_VOXELS ((uint64_t)1 << 26)
#define HARD_MAX_VOXELS ((uint64_t)UINT32_MAX - 1u)
#define DEFAULT_MAX_INSTANCES ((uint64_t)1 << 20)
#define DEFAULT_MAX_FILE_SIZE ((uint64_t)1 << 30)

static svdag_result load_file(const char *path, const svdag_vox_options *opts,
                              svdag_vox_scene **out_scene, svdag_error *out_error);

/* The result in *error too (the message is already there). */
static svdag_result finish(svdag_error *error, svdag_result r) {
    if (error) error->result = r;
    return r;
}

/* The caller's options sized by its header (svdag_vox.h): copied into
 * *out, which holds every default when user is NULL. */
static svdag_result options_in(const svdag_vox_options *user, svdag_vox_options *out) {
    /* Options 1.0 are the whole struct of this header. */
    return svdag_options_copy_in(user, sizeof *out, sizeof *out, out);
}

/* The error of options_in, with its reason. */
static svdag_result options_error(vox_context *ctx, svdag_result r, const char *function,
                                  const svdag_vox_options *user) {
    if (r == SVDAG_ERR_INVALID_ARGUMENT)
        return vox_fail(ctx, r,
                        "%s: svdag_vox_options.struct_size is %u, not set "
                        "(svdag_vox_options_init)",
                        function, (unsigned)user->struct_size);
    return vox_fail(ctx, r,
                    "%s: svdag_vox_options of a later version set options this library lacks",
                    function);
}

static void resolve_limits(const svdag_vox_options *opts, vox_limits *out) {
    out->max_voxels = opts && opts->max_voxels ? opts->max_voxels : DEFAULT_MAX_VOXELS;
    if (out->max_voxels > HARD_MAX_VOXELS) out->max_voxels = HARD_MAX_VOXELS;
    out->max_instances = opts && opts->max_instances ? opts->max_instances : DEFAULT_MAX_INSTANCES;
    /* Instances are counted in a uint32 field of the scene. */
    if (out->max_instances > UINT32_MAX) out->max_instances = UINT32_MAX;
    out->include_hidden = opts ? opts->include_hidden : 0;
}

svdag_result svdag_vox_load_memory(const void *data, size_t size,
                                   const svdag_vox_options *user_opts, svdag_vox_scene **out_scene,
                                   svdag_error *out_error) {
    vox_context ctx;
    svdag_vox_options options;
    svdag_result valid = options_in(user_opts, &options);
    const svdag_vox_options *opts = &options;
    vox_context_init(&ctx, valid == SVDAG_OK ? opts : NULL, out_error);
    if (out_scene) *out_scene = NULL;
    if (valid != SVDAG_OK)
        return finish(out_error, options_error(&ctx, valid, "svdag_vox_load_memory", user_opts));
    if (!out_scene || (!data && size > 0))
        return finish(out_error,
                      vox_fail(&ctx, SVDAG_ERR_INVALID_ARGUMENT,
                               "svdag_vox_load_memory: out_scene and data must not be NULL"));
    ctx.data = data ? data : (const uint8_t *)"";
    ctx.size = size;

    vox_limits limits;
    resolve_limits(opts, &limits);

    vox_file file;
    vox_file_init(&file);
    memcpy(file.palette, svdag_vox_default_palette, sizeof(file.palette));
    vox_vec instances;
    vox_vec_init(&instances, sizeof(vox_instance));

    svdag_result r = vox_parse_chunks(&ctx, &file);
    if (r == SVDAG_OK) r = vox_collect_instances(&ctx, &file, &limits, &instances);
    if (r == SVDAG_OK) r = vox_build_scene(&ctx, &file, &instances, &limits, out_scene);

    vox_vec_release(&ctx, &instances);
    vox_file_release(&ctx, &file);
    return finish(out_error, r);
}

svdag_result svdag_vox_load_file(const char *path, const svdag_vox_options *opts,
                                 svdag_vox_scene **out_scene, svdag_error *out_error) {
    return finish(out_error, load_file(path, opts, out_scene, out_error));
}

static svdag_result load_file(const char *path, const svdag_vox_options *user_opts,
                              svdag_vox_scene **out_scene, svdag_error *out_error) {
    vox_context ctx;
    svdag_vox_options options;
    svdag_result valid = options_in(user_opts, &options);
    const svdag_vox_options *opts = &options;
    vox_context_init(&ctx, valid == SVDAG_OK ? opts : NULL, out_error);
    if (out_scene) *out_scene = NULL;
    if (valid != SVDAG_OK) return options_error(&ctx, valid, "svdag_vox_load_file", user_opts);
    if (!path || !out_scene)
        return vox_fail(&ctx, SVDAG_ERR_INVALID_ARGUMENT,
                        "svdag_vox_load_file: path and out_scene must not be NULL");
    uint64_t max_file_size =
        opts && opts->max_file_size ? opts->max_file_size : DEFAULT_MAX_FILE_SIZE;

    FILE *f = fopen(path, "rb");
    if (!f) return vox_fail(&ctx, SVDAG_ERR_IO, "%s: cannot open: %s", path, strerror(errno));
    long length = -1;
    if (fseek(f, 0, SEEK_END) == 0) length = ftell(f);
    if (length < 0 || fseek(f, 0, SEEK_SET) != 0) {
        int e = errno;
        fclose(f);
        return vox_fail(&ctx, SVDAG_ERR_IO, "%s: cannot determine the size: %s", path, strerror(e));
    }
    if ((uint64_t)length > max_file_size || (uint64_t)length > SIZE_MAX) {
        fclose(f);
        return vox_fail(&ctx, SVDAG_ERR_LIMIT_EXCEEDED,
                        "%s: %ld bytes is above the limit of %llu (max_file_size)", path, length,
                        (unsigned long long)max_file_size);
    }
    size_t size = (size_t)length;
    uint8_t *buffer = NULL;
    if (size > 0) {
        buffer = vox_alloc(&ctx, size);
        if (!buffer) {
            fclose(f);
            return vox_fail(&ctx, SVDAG_ERR_OUT_OF_MEMORY, "%s: out of memory for %zu bytes", path,
                            size);
        }
        if (fread(buffer, 1, size, f) != size) {
            int e = ferror(f) ? errno : 0;
            fclose(f);
            vox_free(&ctx, buffer, size);
            return vox_fail(&ctx, SVDAG_ERR_IO, "%s: read failed: %s", path,
                            e ? strerror(e) : "the file shrank while reading");
        }
    }
    fclose(f);

    svdag_result r = svdag_vox_load_memory(buffer, size, opts, out_scene, out_error);
    vox_free(&ctx, buffer, size);
    return r;
}
