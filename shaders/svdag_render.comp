// Ray caster: one invocation per pixel, svdag_render_pixel of the shared
// header (the C reference renders the same image from the same code).
#version 450
#extension GL_EXT_shader_explicit_arithmetic_types_int64 : require
#extension GL_EXT_buffer_reference : require
#extension GL_GOOGLE_include_directive : require

// gpu/svdag_gpu.c: render_push
layout(push_constant) uniform Push {
    uint64_t context;
    uint64_t image;
    uint64_t out_rgba32f;
    uint64_t out_rgba8;
    uint64_t out_index;
    float eye[3];
    float forward[3];
    float right[3];
    float up[3];
    float light[3];
    uint width;
    uint height;
    uint max_steps;
    uint part;
    uint stream_kind;
    uint stream_param;
} pc;

#define SVDAG_DAG_ADDRESS pc.context
#include "svdag_decode.h"

layout(local_size_x = 8, local_size_y = 8) in;

// gpu/svdag_gpu.c: gpu_context
layout(buffer_reference, std430, buffer_reference_align = 8) readonly buffer Context {
    svdag_dag dag;
    svdag_stream stream;
    svdag_part part;
};

// One element per reference: runtime arrays cannot take a 64-bit index.
layout(buffer_reference, std430, buffer_reference_align = 16) writeonly buffer FloatRef { vec4 v; };
layout(buffer_reference, std430, buffer_reference_align = 4) writeonly buffer WordRef { uint w; };
layout(buffer_reference, std430, buffer_reference_align = 8) writeonly buffer IndexRef { uint64_t i; };

void main() {
    uint px = gl_GlobalInvocationID.x, py = gl_GlobalInvocationID.y;
    if (px >= pc.width || py >= pc.height) return;
    svdag_camera cam;
    for (uint a = 0u; a < 3u; a++) {
        cam.eye[a] = pc.eye[a];
        cam.forward[a] = pc.forward[a];
        cam.right[a] = pc.right[a];
        cam.up[a] = pc.up[a];
        cam.light[a] = pc.light[a];
    }
    cam.width = pc.width;
    cam.height = pc.height;
    cam.max_steps = pc.max_steps;
    uint dag = 0u; // the decoder reads the summary at SVDAG_DAG_ADDRESS
    svdag_part part = Context(pc.context).part;
    svdag_stream s = Context(pc.context).stream;
    svdag_pixel p = svdag_render_pixel(pc.image, dag, part, s, cam, px, py);
    uint64_t at = uint64_t(py) * uint64_t(pc.width) + uint64_t(px);
    FloatRef(pc.out_rgba32f + at * 16ul).v = vec4(p.r, p.g, p.b, 1.0);
    WordRef(pc.out_rgba8 + at * 4ul).w = p.rgba8;
    IndexRef(pc.out_index + at * 8ul).i = p.hit != 0u ? p.index : 0xFFFFFFFFFFFFFFFFul;
}
