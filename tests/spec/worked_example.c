#include "worked_example.h"

const uint32_t worked_example_xyz[WORKED_EXAMPLE_VOXELS][3] = {
    {0, 0, 0}, /* brick 0, brick-local bit 0 */
    {4, 0, 0}, /* brick 1, bit 0: the same leaf mask as brick 0, so shared */
    {5, 6, 7}, /* brick 7, local (1,2,3): bit 53 */
};

const uint8_t worked_example_rgb[WORKED_EXAMPLE_VOXELS][3] = {
    {255, 0, 0},
    {0, 255, 0},
    {0, 0, 255},
};

svdag_result worked_example_build(void **out_data, size_t *out_size) {
    svdag_builder_options o = {.struct_size = sizeof o};
    o.depth = WORKED_EXAMPLE_DEPTH;
    o.counters = SVDAG_COUNTERS_PER_NODE;
    o.attribute_mode = SVDAG_ATTRIBUTES_LEAF;
    o.attribute.channel_count = 3;
    o.attribute.channel_type = SVDAG_CHANNEL_U8;
    o.attribute.semantic = SVDAG_SEMANTIC_COLOR_SRGB;
    svdag_builder *b = NULL;
    svdag_result r = svdag_builder_create(&o, &b);
    if (r) return r;
    /* Reverse order: the file must not depend on the order of addition. */
    uint32_t xyz[3 * WORKED_EXAMPLE_VOXELS];
    uint8_t rgb[3 * WORKED_EXAMPLE_VOXELS];
    for (int i = 0; i < WORKED_EXAMPLE_VOXELS; i++) {
        int from = WORKED_EXAMPLE_VOXELS - 1 - i;
        for (int c = 0; c < 3; c++) {
            xyz[3 * i + c] = worked_example_xyz[from][c];
            rgb[3 * i + c] = worked_example_rgb[from][c];
        }
    }
    r = svdag_builder_add_voxels(b, 0, xyz, rgb, WORKED_EXAMPLE_VOXELS);
    if (!r) r = svdag_builder_set_metadata(b, "svdag.generator", "spec example");
    if (!r) r = svdag_builder_write_memory(b, NULL, out_data, out_size, NULL);
    svdag_builder_destroy(b);
    return r;
}
