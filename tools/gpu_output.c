/* Cameras and image files for the GPU ray caster (gpu_output.h). */
#include "gpu_output.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <openexr.h>

#define STB_IMAGE_WRITE_STATIC
#define STB_IMAGE_WRITE_IMPLEMENTATION
#include <stb/stb_image_write.h>

static void normalize3(float *v) {
    float l = sqrtf(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    if (l > 0) {
        v[0] /= l;
        v[1] /= l;
        v[2] /= l;
    }
}

static void cross3(const float *a, const float *b, float *out) {
    out[0] = a[1] * b[2] - a[2] * b[1];
    out[1] = a[2] * b[0] - a[0] * b[2];
    out[2] = a[0] * b[1] - a[1] * b[0];
}

void gpu_orbit_camera(uint32_t depth, float yaw, float pitch, float distance, float fov,
                      uint32_t up_axis, uint32_t width, uint32_t height, svdag_gpu_camera *cam) {
    float lo[3] = {0, 0, 0}, hi[3];
    hi[0] = hi[1] = hi[2] = (float)(1u << depth);
    gpu_frame_camera(lo, hi, depth, yaw, pitch, distance, fov, up_axis, width, height, cam);
}

void gpu_frame_camera(const float lo[3], const float hi[3], uint32_t depth, float yaw, float pitch,
                      float distance, float fov, uint32_t up_axis, uint32_t width, uint32_t height,
                      svdag_gpu_camera *cam) {
    memset(cam, 0, sizeof *cam);
    float extent = 0;
    float centre3[3];
    for (int i = 0; i < 3; i++) {
        centre3[i] = 0.5f * (lo[i] + hi[i]);
        if (hi[i] - lo[i] > extent) extent = hi[i] - lo[i];
    }
    float y = yaw * 3.14159265f / 180.0f, p = pitch * 3.14159265f / 180.0f;
    /* Offset from the centre in a frame where axis `up` is vertical. */
    uint32_t up = up_axis == 2 ? 2 : 1;
    uint32_t a0 = 0, a1 = up == 1 ? 2 : 1;
    float off[3] = {0, 0, 0};
    off[a0] = cosf(p) * sinf(y);
    off[a1] = cosf(p) * cosf(y);
    off[up] = sinf(p);
    for (int i = 0; i < 3; i++) {
        cam->eye[i] = centre3[i] + off[i] * distance * extent;
        cam->forward[i] = -off[i];
    }
    normalize3(cam->forward);
    float world_up[3] = {0, 0, 0};
    world_up[up] = 1;
    cross3(cam->forward, world_up, cam->right);
    if (up == 2) { /* z up with x, y the ground: keep a right-handed view. */
    }
    normalize3(cam->right);
    cross3(cam->right, cam->forward, cam->up);
    normalize3(cam->up);
    float t = tanf(fov * 0.5f * 3.14159265f / 180.0f);
    float aspect = height ? (float)width / (float)height : 1.0f;
    for (int i = 0; i < 3; i++) {
        cam->right[i] *= t * aspect;
        cam->up[i] *= t;
    }
    /* Light from the upper front left of the view. */
    for (int i = 0; i < 3; i++)
        cam->light[i] =
            -0.45f * cam->forward[i] + 0.7f * world_up[i] - 0.35f * cam->right[i] / (t * aspect);
    normalize3(cam->light);
    cam->width = width;
    cam->height = height;
    cam->max_steps = 16u * (depth + 1u) * 8u;
}

static int finish_atomic(const char *tmp, const char *path, int ok) {
    if (!ok || rename(tmp, path) != 0) {
        remove(tmp);
        return -1;
    }
    return 0;
}

int gpu_write_png(const char *path, const uint8_t *rgba8, uint32_t width, uint32_t height) {
    size_t n = strlen(path) + 16;
    char *tmp = malloc(n);
    if (!tmp) return -1;
    snprintf(tmp, n, "%s.tmp%ld", path, (long)getpid());
    int ok = stbi_write_png(tmp, (int)width, (int)height, 4, rgba8, (int)(width * 4)) != 0;
    int r = finish_atomic(tmp, path, ok);
    free(tmp);
    return r;
}

int gpu_write_exr(const char *path, const float *rgba32f, uint32_t width, uint32_t height,
                  char *message, size_t message_size) {
    size_t n = strlen(path) + 16;
    char *tmp = malloc(n);
    if (!tmp) return -1;
    snprintf(tmp, n, "%s.tmp%ld", path, (long)getpid());
    exr_context_t f = NULL;
    exr_context_initializer_t init = EXR_DEFAULT_CONTEXT_INITIALIZER;
    exr_result_t rv = exr_start_write(&f, tmp, EXR_WRITE_FILE_DIRECTLY, &init);
    int part = 0;
    if (rv == EXR_ERR_SUCCESS) rv = exr_add_part(f, "render", EXR_STORAGE_SCANLINE, &part);
    if (rv == EXR_ERR_SUCCESS)
        rv = exr_initialize_required_attr_simple(f, part, (int32_t)width, (int32_t)height,
                                                 EXR_COMPRESSION_ZIP);
    static const char *const names[] = {"R", "G", "B", "A"};
    for (int c = 0; c < 4 && rv == EXR_ERR_SUCCESS; c++)
        rv =
            exr_add_channel(f, part, names[c], EXR_PIXEL_FLOAT, EXR_PERCEPTUALLY_LOGARITHMIC, 1, 1);
    if (rv == EXR_ERR_SUCCESS) rv = exr_write_header(f);
    int32_t lines = 1;
    if (rv == EXR_ERR_SUCCESS) rv = exr_get_scanlines_per_chunk(f, part, &lines);
    exr_encode_pipeline_t encoder;
    memset(&encoder, 0, sizeof encoder);
    int have_encoder = 0;
    for (int32_t y = 0; rv == EXR_ERR_SUCCESS && y < (int32_t)height; y += lines) {
        exr_chunk_info_t chunk;
        rv = exr_write_scanline_chunk_info(f, part, y, &chunk);
        if (rv != EXR_ERR_SUCCESS) break;
        rv = have_encoder ? exr_encoding_update(f, part, &chunk, &encoder)
                          : exr_encoding_initialize(f, part, &chunk, &encoder);
        if (rv != EXR_ERR_SUCCESS) break;
        for (int16_t c = 0; c < encoder.channel_count; c++) {
            exr_coding_channel_info_t *ch = &encoder.channels[c];
            int index = 0;
            for (int k = 0; k < 4; k++)
                if (strcmp(ch->channel_name, names[k]) == 0) index = k;
            ch->encode_from_ptr =
                (const uint8_t *)(rgba32f + (size_t)y * width * 4 + (size_t)index);
            ch->user_pixel_stride = 16;
            ch->user_line_stride = (int32_t)(width * 16);
            ch->user_bytes_per_element = 4;
            ch->user_data_type = EXR_PIXEL_FLOAT;
        }
        if (!have_encoder) {
            rv = exr_encoding_choose_default_routines(f, part, &encoder);
            have_encoder = 1;
        }
        if (rv == EXR_ERR_SUCCESS) rv = exr_encoding_run(f, part, &encoder);
    }
    if (have_encoder) exr_encoding_destroy(f, &encoder);
    exr_result_t finish = f ? exr_finish(&f) : EXR_ERR_SUCCESS;
    if (rv == EXR_ERR_SUCCESS) rv = finish;
    if (rv != EXR_ERR_SUCCESS && message && message_size)
        snprintf(message, message_size, "OpenEXR: %s", exr_get_default_error_message(rv));
    int r = finish_atomic(tmp, path, rv == EXR_ERR_SUCCESS);
    free(tmp);
    return r;
}
