#version 450
// One invocation evaluates one query of spherical-Gaussian lobes
// (svdag_sg.h): the sum of an element's lobes toward a direction, or the
// visibility-weighted environment term of an element toward a mirror
// direction. The elements are the bytes of an `sg` stream (K lobes of one
// encoding each, `stride` bytes apart), addressed by device address like
// every buffer of these shaders; the GPU runner's svdag_gpu_program_*
// dispatches it (tests/sg/test_sg_vulkan.c, bench/bench_sg_gpu.c).
#extension GL_EXT_shader_explicit_arithmetic_types_int64 : require
#extension GL_EXT_buffer_reference : require
#extension GL_GOOGLE_include_directive : require
#include "svdag_sg.h"

layout(local_size_x = 64) in;

layout(push_constant) uniform Push {
    uint64_t elements;               // stream bytes
    uint64_t queries;                // 32 bytes each, SgQuery below
    uint64_t results;                // vec4 per query (rgb, alpha 0)
    uint count;
    uint lobe_count;
    uint encoding;
    uint stride;                     // bytes per element
    uint mode;                       // 0: svdag_sg_eval, 1: svdag_sg_env_term
} pc;

// element, direction x y z (unit), pre-convolved environment r g b, pad.
layout(buffer_reference, std430, buffer_reference_align = 16) readonly buffer SgQuery {
    uint element;
    float vx, vy, vz;
    float er, eg, eb;
    uint pad;
};
layout(buffer_reference, std430, buffer_reference_align = 16) writeonly buffer SgResult { vec4 v; };

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= pc.count) return;
    SgQuery q = SgQuery(pc.queries + uint64_t(i) * 32ul);
    uint64_t offset = uint64_t(q.element) * uint64_t(pc.stride);
    svdag_sg_rgb c;
    if (pc.mode == 1u)
        c = svdag_sg_env_term(pc.elements, offset, pc.lobe_count, pc.encoding, q.vx, q.vy, q.vz,
                              q.er, q.eg, q.eb);
    else
        c = svdag_sg_eval(pc.elements, offset, pc.lobe_count, pc.encoding, q.vx, q.vy, q.vz);
    SgResult(pc.results + uint64_t(i) * 16ul).v = vec4(c.r, c.g, c.b, 0.0);
}
