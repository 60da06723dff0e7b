// Batched point queries: for each query (part, voxel, level) whether the
// node exists, its file location, child mask, attribute index and count,
// and the stream element at that index ("colour at level"). One invocation
// per query; the host resolved the directory (gpu_context).
#version 450
#extension GL_EXT_shader_explicit_arithmetic_types_int64 : require
#extension GL_EXT_buffer_reference : require
#extension GL_GOOGLE_include_directive : require

// gpu/svdag_gpu.c: batch_push. Declared before the decoder, which reads the
// directory summary the host resolved at pc.context (SVDAG_DAG_ADDRESS).
layout(push_constant) uniform Push {
    uint64_t context;
    uint64_t image;
    uint64_t queries;
    uint64_t results;
    uint64_t first;
    uint64_t count;
    uint64_t total;
    uint stream_kind;
    uint stream_param;
    uint out_channels;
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

// gpu/svdag_gpu.h: svdag_gpu_query, svdag_gpu_query_result
struct Query {
    uint x, y, z, part_level;
};
struct Result {
    uint flags;
    uint child_mask;
    uint64_t index;
    uint64_t count;
    uint file_level;
    uint channel_count;
    uint64_t offset;
    uint c[SVDAG_DEC_MAX_CHANNELS];
};
// One element per reference: runtime arrays cannot take a 64-bit index.
layout(buffer_reference, std430, buffer_reference_align = 16) readonly buffer QueryRef { Query q; };
layout(buffer_reference, std430, buffer_reference_align = 8) writeonly buffer ResultRef { Result r; };

void main() {
    uint dag = 0u; // the decoder reads the summary at SVDAG_DAG_ADDRESS
    uint64_t local = uint64_t(gl_GlobalInvocationID.x);
    if (local >= pc.count) return;
    uint64_t i = pc.first + local;
    Query q = QueryRef(pc.queries + i * 16ul).q;

    uint level = q.part_level >> 24;
    uint with_index = Context(pc.context).dag.counter_mode != SVDAG_DEC_COUNTERS_NONE ? 1u : 0u;
    Result r;
    r.flags = 0u;
    r.child_mask = 0u;
    r.index = 0ul;
    r.count = 0ul;
    r.file_level = 0u;
    r.offset = 0ul;
    r.channel_count = 0u;
    for (uint ch = 0u; ch < SVDAG_DEC_MAX_CHANNELS; ch++) r.c[ch] = 0u;
    if (level == 0xFEu) {
        // An element by index: no geometry.
        r.flags = 1u;
        r.index = uint64_t(q.x) | (uint64_t(q.y) << 32);
    } else {
        svdag_part part = svdag_part_load(pc.image, dag, q.part_level & 0xFFFFFFu);
        if (level == 0xFFu) level = part.depth;
        svdag_node n = svdag_node_at(pc.image, dag, part, q.x, q.y, q.z, level, with_index);
        r.flags = (n.found != 0u ? 1u : 0u) | (n.not_available != 0u ? 2u : 0u) |
                  (part.valid == 0u ? 8u : 0u);
        r.child_mask = n.child_mask;
        r.index = n.index;
        r.count = n.count;
        r.file_level = n.file_level;
        r.offset = n.offset;
        if (with_index == 0u) r.flags &= ~4u;
    }
    if ((r.flags & 1u) != 0u && (with_index != 0u || level == 0xFEu) && pc.stream_kind != 0u) {
        svdag_stream s = Context(pc.context).stream;
        svdag_value v = svdag_stream_decode(pc.image, s, r.index);
        if (v.ok != 0u) {
            r.flags |= 4u;
            r.channel_count = v.channel_count;
            r.c = v.c;
        }
    }
    ResultRef(pc.results + i * 104ul).r = r;
}
