// stream.hpp - a fitted stream (svdag_sg_stream): its description, the
// fitted values before quantization and the stored (quantized) element
// bytes, and, for streams fitted in memory, the map from voxels to the
// elements of each octree level.
#pragma once

#include <vector>

#include "common.hpp"
#include "svdag_sg_pipeline.h"

struct svdag_sg_stream {
    svdag_sg_semantic semantic = SVDAG_SG_SEMANTIC_RADIANCE;
    svdag_sg_basis basis = SVDAG_SG_BASIS_FREE;
    uint32_t lobe_count = 0;        // lobes, or the SH degree
    uint32_t coefficient_count = 0; // values per element and channel
    uint32_t channel_count = 3;
    uint32_t encoding = 0;
    svdag_sg_layout layout = SVDAG_SG_LAYOUT_LEAF;
    uint64_t element_count = 0;
    uint32_t element_bytes = 0;
    uint32_t depth = 0;
    float fixed_sharpness = 0;
    float kernel_sharpness = 0;
    std::vector<float> fixed_axes; // FIXED: coefficient_count x 3
    // Fitted values: FREE 7 floats a lobe (axis, sharpness, r, g, b);
    // FIXED and SH 3 a coefficient (r, g, b). Empty for streams read from
    // a file (their values are the decoded bytes).
    std::vector<float> params;
    std::vector<uint8_t> data;
    // Voxel Morton codes and, per level, node codes (sorted) and their
    // elements: svdag_sg_stream_element_of. Empty for streams from files.
    std::vector<uint64_t> voxel_codes;
    std::vector<std::vector<uint64_t>> level_codes, level_elements;

    uint32_t floats_per_element() const {
        return basis == SVDAG_SG_BASIS_FREE ? 7 * lobe_count : 3 * coefficient_count;
    }
    // Element bytes for the description (FREE: lobes x encoding bytes;
    // FIXED and SH: half floats, channels per coefficient).
    uint32_t stored_element_bytes() const;
    // params -> data.
    void quantize();
    // Evaluation toward the unit direction v.
    void eval_quantized(uint64_t element, const float v[3], float out[3]) const;
    void eval_params(uint64_t element, const float v[3], float out[3]) const;
};

namespace svdag_sg_impl {

// Checks a description read from a file or given by a caller.
bool stream_description_valid(const svdag_sg_stream &s);

} // namespace svdag_sg_impl
