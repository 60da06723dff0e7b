/*
 * svdag_gpu.h - the Vulkan runner of the GLSL decoders (library svdag_gpu).
 *
 * A context picks a Vulkan device (lavapipe when asked, otherwise the best
 * GPU present), optionally with the Khronos validation layer, and runs the
 * compute shaders of shaders/ (built to SPIR-V with glslang at build time
 * and linked in). Data lives in device buffers addressed with buffer device
 * addresses, so no storage-buffer binding limit (maxStorageBufferRange,
 * 128 MiB on lavapipe) applies to a section's size; the shaders use no
 * descriptor sets at all, only push constants.
 *
 * Every function returns libsvdag's svdag_result (svdag_result_string
 * names every code) and, on failure, writes a sentence into the context's
 * message (svdag_gpu_message) or, for create, into the caller's buffer.
 * The runner's own failures are the SVDAG_GPU_ERR_* names below.
 */
#ifndef SVDAG_GPU_H
#define SVDAG_GPU_H

#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "svdag.h"
#include "svdag_decode.h"

/* The runner's failures as svdag_result codes (besides SVDAG_OK,
 * SVDAG_ERR_OUT_OF_MEMORY, and SVDAG_ERR_INVALID_ARGUMENT for unsized
 * options): */
/* No Vulkan driver, or no device of the kind asked for. */
#define SVDAG_GPU_ERR_NO_DEVICE SVDAG_ERR_NOT_FOUND
/* The device lacks shaderInt64 or bufferDeviceAddress, or options of a
 * later header set something this runner lacks. */
#define SVDAG_GPU_ERR_NO_FEATURE SVDAG_ERR_UNSUPPORTED_FEATURE
/* Validation asked for, and the layer is not installed. */
#define SVDAG_GPU_ERR_NO_LAYER SVDAG_ERR_NOT_AVAILABLE
/* A Vulkan call failed (the message names it and its VkResult). */
#define SVDAG_GPU_ERR_VULKAN SVDAG_ERR_IO
/* A buffer above the device's allocation limit. */
#define SVDAG_GPU_ERR_TOO_LARGE SVDAG_ERR_LIMIT_EXCEEDED
/* The image is not one the decoders can read. */
#define SVDAG_GPU_ERR_INVALID_IMAGE SVDAG_ERR_MALFORMED

typedef enum svdag_gpu_device_kind {
    SVDAG_GPU_DEVICE_ANY = 0,      /* discrete, then integrated, virtual, CPU */
    SVDAG_GPU_DEVICE_LAVAPIPE = 1, /* Mesa's llvmpipe (CPU) device */
    SVDAG_GPU_DEVICE_FORCE32 = SVDAG_ENUM_FORCE32
} svdag_gpu_device_kind;

/* Growable, as svdag.h's options structs: struct_size is the caller's
 * sizeof, set by svdag_gpu_options_init with every default (zero: any
 * device, no validation). 0 fails with SVDAG_ERR_INVALID_ARGUMENT; a
 * larger struct is read when its unknown bytes are zero. NULL options mean
 * every default. */
typedef struct svdag_gpu_options {
    uint32_t struct_size;
    svdag_gpu_device_kind device;
    /* Enable VK_LAYER_KHRONOS_validation; every message it reports at
     * warning or error severity is printed to stderr and counted
     * (svdag_gpu_validation_count). */
    int validation;
} svdag_gpu_options;

/* Inline, so that struct_size is the size of the caller's header. */
static inline void svdag_gpu_options_init(svdag_gpu_options *options) {
    memset(options, 0, sizeof *options);
    options->struct_size = (uint32_t)sizeof *options;
}

/* Whether the shaders decode streams of a kind of svdag_decode.h. */
static inline int svdag_gpu_codec_supported(uint32_t kind) {
    return kind == SVDAG_DEC_STREAM_RAW || kind == SVDAG_DEC_STREAM_LEGACY_IB ||
           kind == SVDAG_DEC_STREAM_FIXED_IA || kind == SVDAG_DEC_STREAM_NATIVE;
}

typedef struct svdag_gpu svdag_gpu;
typedef struct svdag_gpu_buffer svdag_gpu_buffer;

/* With device LAVAPIPE and VK_DRIVER_FILES unset, pins the loader to the
 * lavapipe ICD (VK_DRIVER_FILES and VK_ICD_FILENAMES) before creating the
 * instance; a caller's own VK_DRIVER_FILES is respected. */
svdag_result svdag_gpu_create(const svdag_gpu_options *options, svdag_gpu **out_gpu, char *message,
                              size_t message_size);
void svdag_gpu_destroy(svdag_gpu *gpu);

const char *svdag_gpu_device_name(const svdag_gpu *gpu);
const char *svdag_gpu_message(const svdag_gpu *gpu);
uint32_t svdag_gpu_validation_count(const svdag_gpu *gpu);

/* A host-visible device buffer with a device address, mapped for its
 * whole life. */
svdag_result svdag_gpu_buffer_create(svdag_gpu *gpu, uint64_t size, svdag_gpu_buffer **out_buffer);
void *svdag_gpu_buffer_map(svdag_gpu_buffer *buffer);
uint64_t svdag_gpu_buffer_address(const svdag_gpu_buffer *buffer);
uint64_t svdag_gpu_buffer_size(const svdag_gpu_buffer *buffer);
void svdag_gpu_buffer_destroy(svdag_gpu_buffer *buffer);

/* A buffer holding a copy of `size` bytes (an image, svdag_gpu_image.h). */
svdag_result svdag_gpu_upload(svdag_gpu *gpu, const void *data, uint64_t size,
                              svdag_gpu_buffer **out_buffer);

/* Stream kinds of svdag_decode.h: 1 raw, 2 legacy-ib, 3 fixed-ia, 4 native. */
typedef struct svdag_gpu_stream {
    uint32_t kind;  /* 0: no stream */
    uint32_t param; /* the section param (stream index) */
} svdag_gpu_stream;

/* One point query: the node at part level `level` containing voxel
 * (x, y, z) of part `part`; level SVDAG_GPU_LEVEL_VOXEL is the voxel, and
 * level SVDAG_GPU_LEVEL_ELEMENT asks for stream element x | y << 32 alone
 * (no geometry). */
#define SVDAG_GPU_LEVEL_VOXEL 0xFFu
#define SVDAG_GPU_LEVEL_ELEMENT 0xFEu
typedef struct svdag_gpu_query {
    uint32_t x, y, z;
    uint32_t part_level; /* part in bits 0-23, level in bits 24-31 */
} svdag_gpu_query;

#define SVDAG_GPU_FOUND 1u         /* the node exists */
#define SVDAG_GPU_NOT_AVAILABLE 2u /* needed a level the image lacks (prefix) */
#define SVDAG_GPU_VALUE 4u         /* c holds the stream element at index */
#define SVDAG_GPU_BAD_PART 8u      /* no such part */

/* Layout shared with the query shader (std430: 104 bytes). c holds
 * channel_count channels (at most 16) of the element at index when flags
 * has SVDAG_GPU_VALUE: integers as values, f32 as bit patterns. */
typedef struct svdag_gpu_query_result {
    uint32_t flags;
    uint32_t child_mask;
    uint64_t index;
    uint64_t count;
    uint32_t file_level;
    uint32_t channel_count;
    uint64_t offset;
    uint32_t c[16];
} svdag_gpu_query_result;

/* Runs count queries over the image in `image`; out receives count results.
 * *out_seconds (may be NULL): time of the dispatches alone. */
svdag_result svdag_gpu_run_queries(svdag_gpu *gpu, const svdag_gpu_buffer *image,
                                   svdag_gpu_stream stream, const svdag_gpu_query *queries,
                                   size_t count, svdag_gpu_query_result *out, double *out_seconds);

/* Decodes elements first .. first+count-1 of a stream: `channels` u32 per
 * element into out_channels (channels 0..channels-1 as in
 * svdag_gpu_query_result.c), and one u32 per element into out_ok, 1 when
 * the element exists (index below the element count). Either may be NULL. */
svdag_result svdag_gpu_run_decode(svdag_gpu *gpu, const svdag_gpu_buffer *image,
                                  svdag_gpu_stream stream, uint64_t first, uint64_t count,
                                  uint32_t channels, uint32_t *out_channels, uint32_t *out_ok,
                                  double *out_seconds);

/* Camera in a part's grid coordinates (svdag_camera of svdag_decode.h). */
typedef struct svdag_gpu_camera {
    float eye[3];
    float forward[3];
    float right[3]; /* scaled by tan(fov/2) * aspect */
    float up[3];    /* scaled by tan(fov/2) */
    float light[3]; /* unit vector towards the light */
    uint32_t width, height;
    uint32_t max_steps;
} svdag_gpu_camera;

/* Renders part `part`; out_rgba32f (4 floats a pixel, linear, alpha 1),
 * out_rgba8 (sRGB) and out_index (attribute index of the voxel hit,
 * UINT64_MAX for none) may each be NULL. */
svdag_result svdag_gpu_render(svdag_gpu *gpu, const svdag_gpu_buffer *image, uint32_t part,
                              svdag_gpu_stream stream, const svdag_gpu_camera *camera,
                              float *out_rgba32f, uint8_t *out_rgba8, uint64_t *out_index,
                              double *out_seconds);

/* ---- compute programs of other headers ---------------------------------
 * A compute shader of the caller's, for decoders of headers beside
 * svdag_decode.h (shaders/svdag_sg.h) built outside this library: SPIR-V
 * with entry point "main", no descriptor sets, at most 128 bytes of push
 * constants (the only interface: buffers are passed by device address, as
 * in the shaders here). A dispatch waits for the shader to finish and
 * makes its writes visible in the mapped buffers. Destroy programs before
 * their svdag_gpu. */
typedef struct svdag_gpu_program svdag_gpu_program;

svdag_result svdag_gpu_program_create(svdag_gpu *gpu, const uint32_t *spirv, size_t bytes,
                                      svdag_gpu_program **out_program);
/* groups_x x groups_y work groups, each at most svdag_gpu_max_groups_x.
 * *out_seconds (may be NULL) is increased by the time of the dispatch. */
svdag_result svdag_gpu_program_dispatch(svdag_gpu_program *program, const void *push,
                                        uint32_t push_size, uint32_t groups_x, uint32_t groups_y,
                                        double *out_seconds);
void svdag_gpu_program_destroy(svdag_gpu_program *program);
uint32_t svdag_gpu_max_groups_x(const svdag_gpu *gpu);

#endif
