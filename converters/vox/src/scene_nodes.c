/* Scene graph chunks of the MagicaVoxel extension (file version 150+):
 *   nTRN: int32 node id, DICT attributes (_name, _hidden), int32 child id,
 *         int32 reserved (-1), int32 layer id, int32 frame count,
 *         frame count x DICT (_r rotation, _t translation, _f frame index)
 *   nGRP: int32 node id, DICT, int32 child count, child count x int32 id
 *   nSHP: int32 node id, DICT, int32 model count,
 *         model count x (int32 model id, DICT (_f frame index))
 *   LAYR: int32 layer id, DICT (_name, _hidden), int32 reserved (-1)
 * Only the first frame of an animated node is kept. References between nodes
 * are resolved later (scene_graph.c), as chunks may refer forwards. */
#include "vox_internal.h"

static int value_is_true(const vox_string *value) {
    /* MagicaVoxel writes "0" or "1". */
    return value->length >= 1 && value->bytes[0] == '1';
}

static svdag_result read_node_id(vox_context *ctx, vox_cursor *cur, int32_t *out_id) {
    svdag_result r = vox_read_i32(ctx, cur, "node id", out_id);
    if (r != SVDAG_OK) return r;
    if (*out_id < 0)
        return vox_fail_chunk(ctx, cur, SVDAG_ERR_MALFORMED, "node id %d is negative",
                              (int)*out_id);
    return SVDAG_OK;
}

static svdag_result new_node(vox_context *ctx, vox_file *file, const vox_cursor *cur, int32_t id,
                             vox_node_type type, vox_node **out) {
    svdag_result r = vox_vec_push(ctx, &file->nodes, (void **)out);
    if (r != SVDAG_OK) return r;
    (*out)->id = id;
    (*out)->type = (uint8_t)type;
    (*out)->layer_id = -1;
    (*out)->chunk_offset = cur->chunk_offset;
    vox_transform_identity(&(*out)->transform);
    return SVDAG_OK;
}

static svdag_result read_frame(vox_context *ctx, vox_cursor *cur, vox_transform *transform) {
    vox_dict frame;
    svdag_result r = vox_read_dict(ctx, cur, "frame attributes", &frame);
    if (r != SVDAG_OK) return r;
    vox_string value;
    char preview[48];
    if (vox_dict_find(&frame, "_r", &value) && !vox_parse_rotation(&value, transform)) {
        vox_string_preview(&value, preview, sizeof(preview));
        return vox_fail_chunk(ctx, cur, SVDAG_ERR_MALFORMED,
                              "rotation _r=\"%s\" is not a valid rotation", preview);
    }
    if (vox_dict_find(&frame, "_t", &value) && !vox_parse_translation(&value, transform)) {
        vox_string_preview(&value, preview, sizeof(preview));
        return vox_fail_chunk(ctx, cur, SVDAG_ERR_MALFORMED,
                              "translation _t=\"%s\" is not three 32-bit integers", preview);
    }
    return SVDAG_OK;
}

svdag_result vox_parse_transform_node(vox_context *ctx, vox_file *file, vox_cursor *cur) {
    int32_t id, child_id, reserved, layer_id, frame_count;
    vox_dict attributes;
    svdag_result r = read_node_id(ctx, cur, &id);
    if (r == SVDAG_OK) r = vox_read_dict(ctx, cur, "node attributes", &attributes);
    if (r == SVDAG_OK) r = vox_read_i32(ctx, cur, "child node id", &child_id);
    if (r == SVDAG_OK) r = vox_read_i32(ctx, cur, "reserved id", &reserved);
    if (r == SVDAG_OK) r = vox_read_i32(ctx, cur, "layer id", &layer_id);
    if (r == SVDAG_OK) r = vox_read_i32(ctx, cur, "frame count", &frame_count);
    if (r != SVDAG_OK) return r;
    (void)reserved; /* always -1 in practice; carries no meaning */
    /* Each frame is a DICT of at least 4 bytes; bounding the count first
     * rejects absurd values before looping. */
    if (frame_count < 0 || (size_t)frame_count > vox_cursor_remaining(cur) / 4)
        return vox_fail_chunk(ctx, cur, SVDAG_ERR_MALFORMED,
                              "frame count %d does not fit the %zu bytes left", (int)frame_count,
                              vox_cursor_remaining(cur));

    vox_node *node;
    r = new_node(ctx, file, cur, id, VOX_NODE_TRANSFORM, &node);
    if (r != SVDAG_OK) return r;
    node->child_id = child_id;
    node->layer_id = layer_id;
    vox_string value;
    node->hidden =
        (uint8_t)(vox_dict_find(&attributes, "_hidden", &value) && value_is_true(&value));

    /* A node without frames keeps the identity transform. Later frames
     * are animation keys: checked for structure, then dropped. */
    for (int32_t f = 0; f < frame_count; f++) {
        vox_transform scratch;
        vox_transform_identity(&scratch);
        r = read_frame(ctx, cur, f == 0 ? &node->transform : &scratch);
        if (r != SVDAG_OK) return r;
    }
    return SVDAG_OK;
}

svdag_result vox_parse_group_node(vox_context *ctx, vox_file *file, vox_cursor *cur) {
    int32_t id, child_count;
    vox_dict attributes;
    svdag_result r = read_node_id(ctx, cur, &id);
    if (r == SVDAG_OK) r = vox_read_dict(ctx, cur, "node attributes", &attributes);
    if (r == SVDAG_OK) r = vox_read_i32(ctx, cur, "child count", &child_count);
    if (r != SVDAG_OK) return r;
    if (child_count < 0 || (size_t)child_count > vox_cursor_remaining(cur) / 4)
        return vox_fail_chunk(ctx, cur, SVDAG_ERR_MALFORMED,
                              "child count %d does not fit the %zu bytes left", (int)child_count,
                              vox_cursor_remaining(cur));

    vox_node *node;
    r = new_node(ctx, file, cur, id, VOX_NODE_GROUP, &node);
    if (r != SVDAG_OK) return r;
    node->first_child = file->child_ids.count;
    node->child_count = (uint32_t)child_count;
    for (int32_t i = 0; i < child_count; i++) {
        int32_t *slot;
        r = vox_vec_push(ctx, &file->child_ids, (void **)&slot);
        if (r == SVDAG_OK) r = vox_read_i32(ctx, cur, "child node id", slot);
        if (r != SVDAG_OK) return r;
    }
    return SVDAG_OK;
}

svdag_result vox_parse_shape_node(vox_context *ctx, vox_file *file, vox_cursor *cur) {
    int32_t id, model_count;
    vox_dict attributes;
    svdag_result r = read_node_id(ctx, cur, &id);
    if (r == SVDAG_OK) r = vox_read_dict(ctx, cur, "node attributes", &attributes);
    if (r == SVDAG_OK) r = vox_read_i32(ctx, cur, "model count", &model_count);
    if (r != SVDAG_OK) return r;
    /* Each model entry is an int32 id plus a DICT of at least 4 bytes. */
    if (model_count < 1 || (size_t)model_count > vox_cursor_remaining(cur) / 8)
        return vox_fail_chunk(ctx, cur, SVDAG_ERR_MALFORMED,
                              "model count %d is not between 1 and what the %zu bytes left hold",
                              (int)model_count, vox_cursor_remaining(cur));

    vox_node *node;
    r = new_node(ctx, file, cur, id, VOX_NODE_SHAPE, &node);
    if (r != SVDAG_OK) return r;
    for (int32_t i = 0; i < model_count; i++) {
        int32_t model_id;
        vox_dict model_attributes;
        r = vox_read_i32(ctx, cur, "model id", &model_id);
        if (r == SVDAG_OK) r = vox_read_dict(ctx, cur, "model attributes", &model_attributes);
        if (r != SVDAG_OK) return r;
        if (i == 0) node->model_id = model_id;
    }
    return SVDAG_OK;
}

svdag_result vox_parse_layer(vox_context *ctx, vox_file *file, vox_cursor *cur) {
    int32_t id, reserved;
    vox_dict attributes;
    svdag_result r = vox_read_i32(ctx, cur, "layer id", &id);
    if (r == SVDAG_OK) r = vox_read_dict(ctx, cur, "layer attributes", &attributes);
    if (r == SVDAG_OK) r = vox_read_i32(ctx, cur, "reserved id", &reserved);
    if (r != SVDAG_OK) return r;
    (void)reserved;

    vox_layer *layer;
    r = vox_vec_push(ctx, &file->layers, (void **)&layer);
    if (r != SVDAG_OK) return r;
    layer->id = id;
    layer->chunk_offset = cur->chunk_offset;
    vox_string value;
    layer->hidden =
        (uint8_t)(vox_dict_find(&attributes, "_hidden", &value) && value_is_true(&value));
    return SVDAG_OK;
}
