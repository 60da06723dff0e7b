/*
 * svdag_gpu_protocol.h - the GLSL decoders as a conformance decoder
 * (conformance/PROTOCOL.md): `svdag gpu query FILE QUERIES OUT`.
 */
#ifndef SVDAG_GPU_PROTOCOL_H
#define SVDAG_GPU_PROTOCOL_H

#include <stddef.h>
#include <stdio.h>

#include "svdag_decode.h"
#include "svdag_gpu.h"

/* The colour codecs the shaders decode, as profile names, and the test for
 * a stream kind of svdag_decode.h. */
#define SVDAG_GPU_CODEC_PROFILES "legacy-ib", "fixed-ia", "native"
static inline int svdag_gpu_codec_supported(uint32_t kind) {
    return kind == SVDAG_DEC_STREAM_RAW || kind == SVDAG_DEC_STREAM_LEGACY_IB ||
           kind == SVDAG_DEC_STREAM_FIXED_IA || kind == SVDAG_DEC_STREAM_NATIVE;
}

/* Prints the profiles the GPU decoders implement, one a line. */
void svdag_gpu_protocol_profiles(FILE *out);

/* Answers the queries of queries_path about file_path into out_path.
 * Returns an exit status of the svdag tool: 0 written, 1 the query file
 * cannot be parsed, 2 I/O error, 4 a Vulkan failure or a validation-layer
 * message, 5 no usable Vulkan device; message says why. */
int svdag_gpu_protocol_run(const svdag_gpu_options *options, const char *file_path,
                           const char *queries_path, const char *out_path, char *message,
                           size_t message_size);

#endif
