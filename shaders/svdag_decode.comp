// Batched attribute decode: elements first .. first+count-1 of one stream
// (raw or a colour codec), out_channels words each, then an "exists" flag
// per element (its index is below the stream's element count).
#version 450
#extension GL_EXT_shader_explicit_arithmetic_types_int64 : require
#extension GL_EXT_buffer_reference : require
#extension GL_GOOGLE_include_directive : require

// gpu/svdag_gpu.c: batch_push; `base` is the first element of the whole
// call (output slot = element - base).
layout(push_constant) uniform Push {
    uint64_t context;
    uint64_t image;
    uint64_t base;
    uint64_t results;
    uint64_t first;
    uint64_t count;
    uint64_t total;
    uint stream_kind;
    uint stream_param;
    uint out_channels;               // channels written per element (1..16)
} pc;

#define SVDAG_DAG_ADDRESS pc.context
#include "svdag_decode.h"

layout(local_size_x = 64) in;

// gpu/svdag_gpu.c: gpu_context
layout(buffer_reference, std430, buffer_reference_align = 8) readonly buffer Context {
    svdag_dag dag;
    svdag_stream stream;
    svdag_part part;
};

// One element per reference: runtime arrays cannot take a 64-bit index.
layout(buffer_reference, std430, buffer_reference_align = 4) writeonly buffer WordRef { uint w; };

void main() {
    uint64_t local = uint64_t(gl_GlobalInvocationID.x);
    if (local >= pc.count) return;
    uint64_t element = pc.first + local;
    uint64_t slot = element - pc.base;
    svdag_stream s = Context(pc.context).stream;
    svdag_value v = svdag_stream_decode(pc.image, s, element);
    uint64_t n = uint64_t(pc.out_channels);
    // A constant trip count, so that v.c stays in registers (a dynamic
    // index would put the array in scratch memory).
    for (uint ch = 0u; ch < SVDAG_DEC_MAX_CHANNELS; ch++)
        if (ch < pc.out_channels) WordRef(pc.results + (slot * n + uint64_t(ch)) * 4ul).w = v.c[ch];
    WordRef(pc.results + (pc.total * n + slot) * 4ul).w = v.ok;
}
