/* The .vox container: "VOX " magic, int32 version, then one MAIN chunk whose
 * children are all other chunks. Every chunk is
 *   char id[4], uint32 content bytes N, uint32 children bytes M,
 *   N bytes of content, M bytes of child chunks.
 * Models are SIZE/XYZI pairs; RGBA holds the palette. Scene and metadata
 * chunks are handed to scene_nodes.c and metadata_chunks.c. */
#include "vox_internal.h"

#include <string.h>

#define VOX_HEADER_BYTES 8u
#define VOX_CHUNK_HEADER_BYTES 12u

static void describe_chunk_id(const uint8_t *id, char out[5]) {
    /* Ids come from untrusted bytes and go into messages. */
    for (int i = 0; i < 4; i++) out[i] = (id[i] >= 0x20 && id[i] < 0x7f) ? (char)id[i] : '?';
    out[4] = '\0';
}

void vox_file_init(vox_file *file) {
    memset(file, 0, sizeof(*file));
    vox_vec_init(&file->models, sizeof(vox_model));
    vox_vec_init(&file->nodes, sizeof(vox_node));
    vox_vec_init(&file->child_ids, sizeof(int32_t));
    vox_vec_init(&file->layers, sizeof(vox_layer));
}

void vox_file_release(vox_context *ctx, vox_file *file) {
    vox_vec_release(ctx, &file->models);
    vox_vec_release(ctx, &file->nodes);
    vox_vec_release(ctx, &file->child_ids);
    vox_vec_release(ctx, &file->layers);
}

static svdag_result parse_size(vox_context *ctx, vox_file *file, vox_cursor *cur) {
    if (file->size_pending)
        return vox_fail_chunk(ctx, cur, SVDAG_ERR_MALFORMED,
                              "follows the SIZE chunk at offset %zu, which has no XYZI chunk",
                              file->pending_size_offset);
    static const char *const names[3] = {"size x", "size y", "size z"};
    for (int i = 0; i < 3; i++) {
        svdag_result r = vox_read_i32(ctx, cur, names[i], &file->pending_size[i]);
        if (r != SVDAG_OK) return r;
    }
    if (file->pending_size[0] <= 0 || file->pending_size[1] <= 0 || file->pending_size[2] <= 0)
        return vox_fail_chunk(ctx, cur, SVDAG_ERR_MALFORMED, "model size %d %d %d is not positive",
                              (int)file->pending_size[0], (int)file->pending_size[1],
                              (int)file->pending_size[2]);
    file->size_pending = 1;
    file->pending_size_offset = cur->chunk_offset;
    return SVDAG_OK;
}

static svdag_result parse_xyzi(vox_context *ctx, vox_file *file, vox_cursor *cur) {
    if (!file->size_pending)
        return vox_fail_chunk(ctx, cur, SVDAG_ERR_MALFORMED, "has no SIZE chunk before it");
    uint32_t count;
    svdag_result r = vox_read_u32(ctx, cur, "voxel count", &count);
    if (r != SVDAG_OK) return r;
    if (count > vox_cursor_remaining(cur) / 4)
        return vox_fail_chunk(ctx, cur, SVDAG_ERR_MALFORMED,
                              "%u voxels need %llu bytes, the chunk holds %zu", (unsigned)count,
                              4ull + 4ull * count, vox_cursor_remaining(cur) + 4u);
    const uint8_t *entries;
    r = vox_read_bytes(ctx, cur, "voxels", (size_t)count * 4u, &entries);
    if (r != SVDAG_OK) return r;

    uint32_t solid = 0;
    for (uint32_t i = 0; i < count; i++) {
        const uint8_t *e = entries + (size_t)i * 4u;
        /* Coordinates are bytes, so only sizes below 256 can be exceeded. */
        if ((int32_t)e[0] >= file->pending_size[0] || (int32_t)e[1] >= file->pending_size[1] ||
            (int32_t)e[2] >= file->pending_size[2])
            return vox_fail_chunk(ctx, cur, SVDAG_ERR_MALFORMED,
                                  "voxel %u at %u %u %u lies outside the model size %d %d %d",
                                  (unsigned)i, e[0], e[1], e[2], (int)file->pending_size[0],
                                  (int)file->pending_size[1], (int)file->pending_size[2]);
        if (e[3] != 0) solid++;
    }

    vox_model *model;
    r = vox_vec_push(ctx, &file->models, (void **)&model);
    if (r != SVDAG_OK) return r;
    memcpy(model->size, file->pending_size, sizeof(model->size));
    model->entries = entries;
    model->entry_count = count;
    model->solid_count = solid;
    file->size_pending = 0;
    return SVDAG_OK;
}

static svdag_result parse_rgba(vox_context *ctx, vox_file *file, vox_cursor *cur) {
    const uint8_t *colors;
    svdag_result r = vox_read_bytes(ctx, cur, "palette", 256u * 4u, &colors);
    if (r != SVDAG_OK) return r;
    /* Entry k of the chunk is colour index k + 1; the last entry has no
     * index and index 0 means empty. A later RGBA chunk replaces an earlier. */
    memset(file->palette[0], 0, 4);
    for (int index = 1; index < 256; index++)
        memcpy(file->palette[index], colors + (size_t)(index - 1) * 4u, 4);
    file->has_palette = 1;
    return SVDAG_OK;
}

static svdag_result parse_pack(vox_context *ctx, vox_cursor *cur) {
    /* PACK (model count) predates the scene graph; models are counted from
     * their XYZI chunks instead, so only its presence is checked. */
    uint32_t model_count;
    return vox_read_u32(ctx, cur, "model count", &model_count);
}

static svdag_result parse_child_chunk(vox_context *ctx, vox_file *file, vox_cursor *cur) {
    const char *id = cur->chunk_id;
    if (memcmp(id, "SIZE", 4) == 0) return parse_size(ctx, file, cur);
    if (memcmp(id, "XYZI", 4) == 0) return parse_xyzi(ctx, file, cur);
    if (memcmp(id, "RGBA", 4) == 0) return parse_rgba(ctx, file, cur);
    if (memcmp(id, "nTRN", 4) == 0) return vox_parse_transform_node(ctx, file, cur);
    if (memcmp(id, "nGRP", 4) == 0) return vox_parse_group_node(ctx, file, cur);
    if (memcmp(id, "nSHP", 4) == 0) return vox_parse_shape_node(ctx, file, cur);
    if (memcmp(id, "LAYR", 4) == 0) return vox_parse_layer(ctx, file, cur);
    if (memcmp(id, "PACK", 4) == 0) return parse_pack(ctx, cur);
    if (vox_is_metadata_chunk(id)) return vox_check_metadata_chunk(ctx, cur);
    if (memcmp(id, "MAIN", 4) == 0)
        return vox_fail_chunk(ctx, cur, SVDAG_ERR_MALFORMED, "a MAIN chunk cannot be nested");
    /* Unknown chunks (newer MagicaVoxel versions add some) are skipped by
     * their sizes, which the caller already checked. */
    return SVDAG_OK;
}

/* Reads the chunk header at pos inside [pos, parent_end) and checks that its
 * content and children fit there. */
static svdag_result read_chunk_header(vox_context *ctx, size_t pos, size_t parent_end,
                                      const char *parent, vox_cursor *out, size_t *out_total) {
    const uint8_t *data = ctx->data;
    if (parent_end - pos < VOX_CHUNK_HEADER_BYTES) {
        svdag_result kind = parent_end == ctx->size ? SVDAG_ERR_TRUNCATED : SVDAG_ERR_MALFORMED;
        return vox_fail(ctx, kind, "chunk header at offset %zu needs 12 bytes, %zu remain in %s",
                        pos, parent_end - pos, parent);
    }
    out->data = data;
    describe_chunk_id(data + pos, out->chunk_id);
    out->chunk_offset = pos;
    uint64_t content = vox_load_u32le(data + pos + 4);
    uint64_t children = vox_load_u32le(data + pos + 8);
    uint64_t room = parent_end - pos - VOX_CHUNK_HEADER_BYTES;
    if (content + children > room) {
        /* Past the end of the input it is a truncation; inside the input
         * but past the parent it is an inconsistent size. */
        uint64_t file_room = ctx->size - pos - VOX_CHUNK_HEADER_BYTES;
        svdag_result kind =
            content + children > file_room ? SVDAG_ERR_TRUNCATED : SVDAG_ERR_MALFORMED;
        return vox_fail_chunk(ctx, out, kind,
                              "declares %llu content and %llu children bytes, %llu remain in %s",
                              (unsigned long long)content, (unsigned long long)children,
                              (unsigned long long)room, parent);
    }
    out->pos = pos + VOX_CHUNK_HEADER_BYTES;
    out->end = out->pos + (size_t)content;
    *out_total = VOX_CHUNK_HEADER_BYTES + (size_t)content + (size_t)children;
    return SVDAG_OK;
}

svdag_result vox_parse_chunks(vox_context *ctx, vox_file *file) {
    const uint8_t *data = ctx->data;
    size_t size = ctx->size;
    if (size >= 4 && memcmp(data, "VOX ", 4) != 0)
        return vox_fail(ctx, SVDAG_ERR_MALFORMED, "header: no \"VOX \" magic at offset 0");
    if (size < VOX_HEADER_BYTES)
        return vox_fail(ctx, SVDAG_ERR_TRUNCATED, "header: needs 8 bytes, the input has %zu", size);
    file->version = vox_load_u32le(data + 4);
    if (file->version != 150 && file->version != 200)
        return vox_fail(ctx, SVDAG_ERR_UNSUPPORTED_VERSION,
                        "header: version %u at offset 4 is not 150 or 200",
                        (unsigned)file->version);

    vox_cursor main_chunk;
    size_t main_total;
    svdag_result r =
        read_chunk_header(ctx, VOX_HEADER_BYTES, size, "the input", &main_chunk, &main_total);
    if (r != SVDAG_OK) return r;
    if (memcmp(data + VOX_HEADER_BYTES, "MAIN", 4) != 0)
        return vox_fail_chunk(ctx, &main_chunk, SVDAG_ERR_MALFORMED,
                              "expected the MAIN chunk here");

    /* MAIN's own content is normally empty and has no defined meaning.
     * Bytes after MAIN are ignored: they are not part of the model. */
    size_t pos = main_chunk.end;
    size_t children_end = VOX_HEADER_BYTES + main_total;
    while (pos < children_end) {
        vox_cursor child;
        size_t child_total;
        r = read_chunk_header(ctx, pos, children_end, "the MAIN chunk", &child, &child_total);
        if (r != SVDAG_OK) return r;
        /* Children of child chunks are not defined by the format and skipped. */
        r = parse_child_chunk(ctx, file, &child);
        if (r != SVDAG_OK) return r;
        pos += child_total;
    }
    if (file->size_pending)
        return vox_fail(ctx, SVDAG_ERR_MALFORMED,
                        "SIZE chunk at offset %zu has no XYZI chunk after it",
                        file->pending_size_offset);
    return SVDAG_OK;
}
